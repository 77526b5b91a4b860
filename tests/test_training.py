import copy
import json

import numpy as np
import pandas as pd
import pytest

from rtw.envs import tiny
from rtw.runs.checkpoints import load_checkpoint
from rtw.runs.config import RunConfig
from rtw.sweep.profiles import load_profile
from rtw.train.loop import Run, train

TIME_COLUMNS = ["wall_s", "rollout_s", "cpu_s"]


def tiny_cfg(method="rtw", seed=0, **kw):
    cfg = load_profile("smoke").run_config("tiny", method, seed)
    cfg.total_timesteps = kw.pop("total_timesteps", 16 * 256)
    cfg.checkpoint_every = kw.pop("checkpoint_every", 3)
    for k, v in kw.items():
        setattr(cfg, k, v)
    return cfg


def progress(folder):
    return pd.read_csv(folder / "progress.csv").drop(columns=TIME_COLUMNS)


@pytest.mark.parametrize("method", ["rtw", "rr"])
def test_same_seed_same_progress(tmp_path, method):
    a = train(tiny_cfg(method), tmp_path / "a")
    b = train(tiny_cfg(method), tmp_path / "b")
    pa, pb = progress(a.dir), progress(b.dir)
    assert len(pa) == 16
    pd.testing.assert_frame_equal(pa, pb)
    w = pa[[c for c in pa.columns if c.startswith("w_")]].to_numpy()
    assert np.all((w >= 0) & (w <= 1))
    if method == "rr":
        assert w.std(axis=0).min() > 0.1
    c = train(tiny_cfg(method, seed=1), tmp_path / "c")
    assert not progress(c.dir)[[c for c in pa.columns if c.startswith("w_")]].equals(pa.filter(like="w_"))
    for folder in (a.dir, b.dir):
        ev = json.loads((folder / "eval.json").read_text())
        assert set(ev["summary"]) >= {"success_rate", "time_s", "dist_to_goal_m"}
        assert json.loads((folder / "config.json").read_text())["method"] == method
        assert "git_commit" in json.loads((folder / "provenance.json").read_text())


def test_kill_and_resume_equals_uninterrupted(tmp_path):
    full = train(tiny_cfg(), tmp_path / "full")
    killed = Run(tiny_cfg(), tmp_path / "killed")
    killed.train(stop_after_iterations=8)  # dies after iteration 8; last checkpoint at 6
    assert len(pd.read_csv(tmp_path / "killed" / "progress.csv")) == 8
    assert len(load_checkpoint(tmp_path / "killed" / "checkpoint.pt")["rows"]) == 6
    resumed = train(tiny_cfg(), tmp_path / "killed")
    pf, pr = progress(full.dir), progress(resumed.dir)
    pd.testing.assert_frame_equal(pf, pr)
    assert pr["timesteps"].iloc[-1] == 16 * 256
    ef = json.loads((full.dir / "eval.json").read_text())["summary"]
    er = json.loads((resumed.dir / "eval.json").read_text())["summary"]
    assert ef == er


@pytest.mark.parametrize("where", ["rollout", "evaluation", "keyboard_interrupt", "short_iteration"])
def test_a_stop_mid_iteration_checkpoints_the_last_boundary_and_resumes_exactly(tmp_path, monkeypatch, where):
    """A stop requested (Ctrl-C, SIGTERM: rtw.runs.interrupt) in iteration 7's rollout, or in iteration 8's
    periodic evaluation, or a KeyboardInterrupt mid-rollout (a notebook): the run saves the state of that
    iteration's start (not the periodic checkpoint of iteration 6) and resumes to the uninterrupted run.
    Iterations too short to keep a snapshot of their start (short_iteration) run to their end first."""
    from rtw.evaluation import protocol as episodes
    from rtw.runs import interrupt
    from rtw.train import loop as training
    from rtw.train.loop import WeightCallback

    full = train(tiny_cfg(), tmp_path / "full")
    monkeypatch.setattr(training, "SNAPSHOT_MIN_S", 1e9 if where == "short_iteration" else 0.0)
    if where == "evaluation":  # evaluations at iterations 0, 4, 8: the third one
        calls, run_episodes = [], episodes.run_episodes

        def stop_in_third(*args, **kwargs):
            calls.append(1)
            if len(calls) == 3:
                interrupt.request(2)
            return run_episodes(*args, **kwargs)

        monkeypatch.setattr(episodes, "run_episodes", stop_in_third)
    else:
        on_step = WeightCallback._on_step

        def stop_mid_rollout(self):
            if self.num_timesteps == 7 * 256 + 128:
                if where == "keyboard_interrupt":
                    raise KeyboardInterrupt
                interrupt.request(2)
            return on_step(self)

        monkeypatch.setattr(WeightCallback, "_on_step", stop_mid_rollout)
    boundary = 8 if where in ("evaluation", "short_iteration") else 7
    try:
        with pytest.raises(KeyboardInterrupt if where == "keyboard_interrupt" else interrupt.Interrupted) as caught:
            Run(tiny_cfg(), tmp_path / "stopped").train()
    finally:
        interrupt.clear()
    assert caught.value.checkpoint["iterations"] == boundary and caught.value.checkpoint["n_iterations"] == 16
    assert len(load_checkpoint(tmp_path / "stopped" / "checkpoint.pt")["rows"]) == boundary
    assert len(pd.read_csv(tmp_path / "stopped" / "progress.csv")) == boundary
    monkeypatch.undo()
    resumed = train(tiny_cfg(), tmp_path / "stopped")
    pd.testing.assert_frame_equal(progress(full.dir), progress(resumed.dir))
    ef = json.loads((full.dir / "eval.json").read_text())["summary"]
    assert json.loads((resumed.dir / "eval.json").read_text())["summary"] == ef


def test_killed_pybullet_run_resumes_and_finishes(tmp_path):
    """PyBullet envs cannot restore their state: a resumed off-road run resets them and carries on."""
    cfg = load_profile("smoke").run_config("offroad", "rtw", 0)
    cfg.total_timesteps, cfg.checkpoint_every = 6 * 32, 2
    Run(cfg, tmp_path / "r").train(stop_after_iterations=3)  # last checkpoint after iteration 2
    resumed = train(cfg, tmp_path / "r")
    p = pd.read_csv(resumed.dir / "progress.csv")
    assert p["iteration"].tolist() == list(range(6)) and p["timesteps"].iloc[-1] == 6 * 32
    assert (resumed.dir / "eval.json").exists()


def test_finished_run_is_not_retrained(tmp_path):
    run = train(tiny_cfg("er"), tmp_path / "r")
    mtime = (run.dir / "eval.json").stat().st_mtime_ns
    train(tiny_cfg("er"), tmp_path / "r")
    assert (run.dir / "eval.json").stat().st_mtime_ns == mtime


def test_changed_config_in_same_folder_is_refused(tmp_path):
    Run(tiny_cfg(), tmp_path / "r").train(stop_after_iterations=1)
    with pytest.raises(ValueError, match="different config"):
        Run(tiny_cfg(seed=3), tmp_path / "r").train()


def test_extending_a_finished_run_equals_training_longer(tmp_path):
    longer = train(tiny_cfg(total_timesteps=16 * 256), tmp_path / "longer")
    short = train(tiny_cfg(total_timesteps=10 * 256), tmp_path / "ext")
    with pytest.raises(ValueError, match="--extend"):
        train(tiny_cfg(total_timesteps=16 * 256), tmp_path / "ext")
    extended = train(tiny_cfg(total_timesteps=16 * 256), tmp_path / "ext", extend=True)
    pl, pe = progress(longer.dir), progress(extended.dir)
    training_columns = [c for c in pl.columns if not c.startswith("eval_")]  # the short run's last eval is extra
    pd.testing.assert_frame_equal(pl[training_columns], pe[training_columns])
    assert (
        json.loads((longer.dir / "eval.json").read_text())["summary"]
        == json.loads((extended.dir / "eval.json").read_text())["summary"]
    )
    kept = json.loads((short.dir / "eval_2560.json").read_text())
    assert kept["timesteps"] == 10 * 256
    assert json.loads((extended.dir / "provenance.json").read_text())["extensions"] == [
        {"from_total_timesteps": 2560, "to_total_timesteps": 4096}
    ]
    with pytest.raises(ValueError, match="differs in \\['seed', 'total_timesteps'\\]"):
        train(tiny_cfg(seed=4, total_timesteps=20 * 256), tmp_path / "ext", extend=True)
    with pytest.raises(ValueError, match="fewer steps"):
        train(tiny_cfg(total_timesteps=8 * 256), tmp_path / "ext", extend=True)
    train(tiny_cfg("schedule", total_timesteps=4 * 256), tmp_path / "sched")
    with pytest.raises(ValueError, match="schedule"):
        train(tiny_cfg("schedule", total_timesteps=8 * 256), tmp_path / "sched", extend=True)


def test_corrupt_checkpoint_is_named(tmp_path):
    bad = tmp_path / "checkpoint.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="corrupt"):
        load_checkpoint(bad)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"method": "xx"}, "unknown method"),
        ({"task": "moon"}, "unknown task"),
        ({"total_timesteps": 0}, "total_timesteps"),
    ],
)
def test_bad_run_config(kwargs, match):
    with pytest.raises(ValueError, match=match):
        RunConfig(**kwargs)


def test_bad_student_config():
    with pytest.raises(ValueError, match="batch_size"):
        RunConfig(student={"n_envs": 2, "n_steps": 8, "batch_size": 64})
    with pytest.raises(TypeError):
        RunConfig(student={"n_envz": 2})


def test_teacher_learns_known_best_weights_on_tiny_task(tmp_path):
    """On the tiny task the lure term is harmful and progress helpful: RTW must learn that, on at least
    four of the first five seeds and clearly on average (one seed alone is at the mercy of the CPU's
    float rounding: the same seed ends elsewhere on another machine; measured with the fixed
    bootstrap, seeds 0-4: w_lure 0.30 vs w_progress 0.64 on average, seed 0 a tie at 0.47)."""
    finals = []
    for seed in range(5):
        cfg = RunConfig(task="tiny", method="rtw", seed=seed, **copy.deepcopy(tiny.REFERENCE_RUN))
        Run(cfg, tmp_path / f"rtw{seed}").train()
        last = pd.read_csv(tmp_path / f"rtw{seed}" / "progress.csv").tail(40)
        finals.append((last["teacher_mean_w0"].mean(), last["teacher_mean_w1"].mean()))  # progress, lure
    w_prog, w_lure = np.array(finals).T
    assert (w_lure < w_prog).sum() >= 4, finals
    assert (w_prog - w_lure).mean() > 0.15 and w_lure.mean() < 0.4, finals  # the initial mean is 0.5


@pytest.mark.parametrize(("method", "expected"), [("er", 1.0), ("half", 0.5), ("primary_only", 0.0)])
def test_fixed_methods_hold_their_weights(tmp_path, method, expected):
    run = train(tiny_cfg(method, total_timesteps=4 * 256), tmp_path / method)
    weights = pd.read_csv(run.dir / "progress.csv").filter(regex="^w_")
    assert weights.shape[1] == 2 and np.allclose(weights.to_numpy(), expected)


def test_nav_run_killed_with_sigkill_resumes_to_the_uninterrupted_run(tmp_path):
    """A real ``kill -9`` of a training process (between or inside checkpoint writes), then resume."""
    import os
    import signal
    import subprocess
    import sys
    import time

    profile = tmp_path / "killtest.toml"
    profile.write_text('extends = "smoke"\n[nav]\ntotal_timesteps = 1792\ncheckpoint_every = 3\n')
    cfg = load_profile(profile).run_config("nav", "rtw", 0)
    assert cfg.n_iterations == 14
    full = train(cfg, tmp_path / "full")
    cmd = [sys.executable, "-m", "rtw", "train", "--task", "nav", "--method", "rtw", "--profile", str(profile)]
    cmd += ["--out", str(tmp_path / "out"), "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    folder = tmp_path / "out" / "killtest" / "nav" / "rtw" / "seed0"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if (folder / "progress.csv").exists() and len(pd.read_csv(folder / "progress.csv")) >= 7:
            break
        time.sleep(0.01)
    assert proc.poll() is None, proc.stderr.read().decode()
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    rows_at_kill = len(pd.read_csv(folder / "progress.csv"))
    assert 7 <= rows_at_kill < 14 and not (folder / "eval.json").exists()
    assert load_checkpoint(folder / "checkpoint.pt")["env"]["num_envs"] == cfg.student.n_envs
    resumed = train(cfg, folder)
    pd.testing.assert_frame_equal(progress(full.dir), progress(resumed.dir))
    ef = json.loads((full.dir / "eval.json").read_text())["summary"]
    assert json.loads((resumed.dir / "eval.json").read_text())["summary"] == ef


def test_nav_env_state_round_trip_continues_step_for_step():
    from rtw.envs.navigation import NavigationVecEnv

    kw = {"n_envs": 4, "seed": 3, "n_beams": 36, "train_maps": 8, "max_time_s": 2.0}
    a, b = NavigationVecEnv(**kw), NavigationVecEnv(**kw)
    a.reset()
    rng = np.random.default_rng(0)
    for _ in range(30):  # past episode ends: new maps drawn from the index stream
        a.step(rng.uniform(-1, 1, (4, 2)))
    b.load_state_dict(a.state_dict())
    for _ in range(40):
        act = rng.uniform(-1, 1, (4, 2))
        oa, ra, da, _ = a.step(act)
        ob, rb, db, _ = b.step(act)
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ra, rb)
        np.testing.assert_array_equal(da, db)
    np.testing.assert_array_equal(a.instance, b.instance)
    with pytest.raises(ValueError, match="cannot load into"):
        NavigationVecEnv(**{**kw, "n_envs": 2}).load_state_dict(a.state_dict())


def test_a_run_made_before_a_config_field_existed_still_matches_at_its_default():
    """A field added to rtw later (e.g. StudentConfig.clip_reward) is absent from an older run's
    config.json: at its default it still matches, so parked and partial runs resume; another value
    does not."""
    from rtw.runs.files import config_as_saved, same_config

    cfg = RunConfig(task="tiny", method="er", seed=0, total_timesteps=1000)
    saved = config_as_saved(cfg)
    del saved["student"]["clip_reward"], saved["teacher"]["center_weights"]
    assert same_config(saved, config_as_saved(cfg))
    changed = RunConfig(task="tiny", method="er", seed=0, total_timesteps=1000, student={"clip_reward": 5.0})
    assert not same_config(saved, config_as_saved(changed))
    assert not same_config({"task": "tiny", "bogus": 1}, config_as_saved(cfg))
