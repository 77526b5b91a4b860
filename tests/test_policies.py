"""Shipped students: checkpoint -> policy.zip (+ vecnormalize.pkl) -> evaluation, in rtw and in plain SB3."""

import json
import pickle
import re

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from rtw.cli import main
from rtw.evaluation.policies import (
    evaluate_student,
    export_student,
    load_policy,
    load_student,
    read_grids,
    rollout_nav,
    shipped_students,
)
from rtw.evaluation.student import evaluate_trained
from rtw.runs.files import strict_json
from rtw.sweep.collect import collect
from rtw.sweep.profiles import load_profile
from rtw.train.loop import train


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    cfg = load_profile("smoke").run_config("tiny", "rtw", 0)
    cfg.student.normalize_obs = cfg.student.normalize_reward = True
    cfg.total_timesteps = 4 * cfg.iteration_steps
    return train(cfg, tmp_path_factory.mktemp("runs") / "smoke" / "tiny" / "rtw" / "seed0")


def test_exported_student_acts_as_the_checkpoint_and_replays_its_final_evaluation(tiny_run, tmp_path):
    files = export_student(tiny_run.dir / "checkpoint.pt", tmp_path)
    assert sorted(f.name for f in files) == ["policy.zip", "vecnormalize.pkl"]
    obs = np.random.default_rng(0).normal(size=(32, *tiny_run.env.observation_space.shape)).astype(np.float32)
    np.testing.assert_array_equal(load_student(tmp_path).act(obs), load_policy(tiny_run.dir / "checkpoint.pt").act(obs))
    (tmp_path / "config.json").write_text((tiny_run.dir / "config.json").read_text())
    result = evaluate_trained(tmp_path)
    final = json.loads((tiny_run.dir / "eval.json").read_text())["summary"]
    assert json.loads(strict_json(result["summary"])) == final  # undefined (NaN) values are null in the file
    mtime = (tmp_path / "policy.zip").stat().st_mtime_ns
    export_student(tiny_run.dir / "checkpoint.pt", tmp_path)  # same student: the file is left alone
    assert (tmp_path / "policy.zip").stat().st_mtime_ns == mtime


def test_shipped_files_load_in_plain_sb3(tiny_run, tmp_path):
    export_student(tiny_run.dir / "checkpoint.pt", tmp_path)
    model = PPO.load(tmp_path / "policy.zip", device="cpu")
    venv = VecNormalize.load(str(tmp_path / "vecnormalize.pkl"), DummyVecEnv([lambda: gym.make("rtw/TinyCorridor-v0")]))
    venv.training, venv.norm_reward = False, False
    obs = venv.reset()
    action, _ = model.predict(obs, deterministic=True)
    np.testing.assert_array_equal(action, load_student(tmp_path).act(venv.get_original_obs()))


def test_collect_ships_seed0_students_only(tiny_run, tmp_path):
    out = tiny_run.dir.parents[3]
    collect(out, "smoke", tmp_path / "data")
    shipped = tmp_path / "data" / "smoke" / "tiny" / "rtw" / "seed0"
    assert (shipped / "policy.zip").exists() and (shipped / "vecnormalize.pkl").exists()
    assert not (shipped / "checkpoint.pt").exists()
    (row,) = shipped_students(tmp_path / "data")
    assert (row["profile"], row["task"], row["method"], row["seed"], row["normalized"]) == (
        "smoke",
        "tiny",
        "rtw",
        0,
        True,
    )


def test_read_grids_takes_npy_stacks_and_npz(tmp_path):
    a, b = np.zeros((20, 30), dtype=np.uint8), np.zeros((24, 24), dtype=np.uint8)
    np.save(tmp_path / "one.npy", a)
    np.save(tmp_path / "stack.npy", np.stack([a, a]))
    np.savez(tmp_path / "many.npz", first=a, rest=np.stack([b, b]))
    assert len(read_grids(tmp_path / "one.npy")) == 1
    assert len(read_grids(tmp_path / "stack.npy")) == 2
    assert [g.shape for g in read_grids(tmp_path / "many.npz")] == [(20, 30), (24, 24), (24, 24)]
    np.save(tmp_path / "bad.npy", np.zeros(5))
    with pytest.raises(ValueError, match="2-D grids or 3-D stacks"):
        read_grids(tmp_path / "bad.npy")
    with pytest.raises(ValueError, match=".npy or .npz"):
        read_grids(tmp_path / "grids.txt")


def test_grids_files_that_are_not_numbers_are_refused_by_name(tmp_path):
    rng = np.random.default_rng(0)
    (tmp_path / "noise.npy").write_bytes(rng.bytes(500))
    (tmp_path / "noise.npz").write_bytes(rng.bytes(500))
    np.save(tmp_path / "objects.npy", np.array([{"a": 1}], dtype=object))  # pickled: refused, never unpickled
    for name in ("noise.npy", "noise.npz", "objects.npy"):
        with pytest.raises(ValueError, match=f"grids file .*{name} is not a valid .np. grid file") as info:
            read_grids(tmp_path / name)
        assert "pickle" not in str(info.value)
    with pytest.raises(FileNotFoundError, match="grids file .*none.npy does not exist"):
        read_grids(tmp_path / "none.npy")
    with pytest.raises(ValueError, match="cell_size must be a finite number of metres > 0, got nan"):
        evaluate_student(None, "nav", grids=[np.zeros((30, 30))], cell_size=float("nan"))


def test_a_student_without_the_normalisation_its_config_names_is_refused(tiny_run, tmp_path, capsys):
    export_student(tiny_run.dir / "checkpoint.pt", tmp_path)
    (tmp_path / "config.json").write_text((tiny_run.dir / "config.json").read_text())  # normalize_obs = true
    pkl = tmp_path / "vecnormalize.pkl"
    saved = pkl.read_bytes()
    pkl.unlink()
    with pytest.raises(FileNotFoundError, match=f"{tmp_path} lacks vecnormalize.pkl: its config.json says"):
        load_student(tmp_path)
    assert main(["evaluate", str(tmp_path)]) == 2  # it was evaluated on raw observations, rc 0
    assert len(capsys.readouterr().err.splitlines()) == 1
    for content, text in [(saved[:40], "is corrupt: not a VecNormalize"), (pickle.dumps({}), "is not a VecNormalize")]:
        pkl.write_bytes(content)  # cut short, or another object: it said "invalid literal for int()"
        with pytest.raises(ValueError, match=re.escape(f"{pkl} {text} saved by Stable-Baselines3")):
            load_student(tmp_path)
    pkl.write_bytes(saved)
    (tmp_path / "config.json").write_text('{"task": "tiny",')
    assert main(["evaluate", str(tmp_path)]) == 2
    assert capsys.readouterr().err.startswith(f"rtw evaluate: error: {tmp_path}/config.json is corrupt: not valid JSON")
    (tmp_path / "config.json").write_text('{"task": "tiny", "bogus": 1}')
    with pytest.raises(ValueError, match=f"{tmp_path}/config.json is not the config of an rtw run .*'bogus'"):
        evaluate_trained(tmp_path)


def test_cli_evaluates_a_nav_student_on_user_grids(tmp_path, capsys):
    cfg = load_profile("smoke").run_config("nav", "er", 0)
    run = train(cfg, tmp_path / "run")
    export_student(run.dir / "checkpoint.pt", tmp_path / "student")
    (tmp_path / "student" / "config.json").write_text((run.dir / "config.json").read_text())
    free = np.zeros((30, 30), dtype=np.uint8)
    post = free.copy()
    post[13:17, 12:16] = 1
    np.savez(tmp_path / "grids.npz", free=free, post=post, wide=np.zeros((36, 30), dtype=np.uint8))
    report = tmp_path / "report.json"
    args = ["evaluate", str(tmp_path / "student"), "--grids", str(tmp_path / "grids.npz"), "--json-out", str(report)]
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert 0.0 <= summary["success_rate"] <= 1.0
    episodes = json.loads(report.read_text())["episodes"]
    assert [e["instance"] for e in episodes] == [0.0, 1.0, 2.0]
    blocked = free.copy()
    blocked[:, 10] = 1
    np.save(tmp_path / "blocked.npy", blocked)
    assert main(["evaluate", str(tmp_path / "student"), "--grids", str(tmp_path / "blocked.npy")]) == 2
    assert "grid 0" in capsys.readouterr().err
    assert main(["evaluate", str(tmp_path / "student" / "policy.zip"), "--task", "offroad"]) == 2
    assert "contradicts" in capsys.readouterr().err
    grids = ["evaluate", str(tmp_path / "student"), "--grids", str(tmp_path / "grids.npz")]
    assert main([*grids, "--instances", "2", "--json-out", str(report)]) == 0  # the first two grids
    assert [e["instance"] for e in json.loads(report.read_text())["episodes"]] == [0.0, 1.0]
    assert main([*grids, "--instances", "4"]) == 2
    assert capsys.readouterr().err == f"rtw evaluate: error: --instances 4: the grids file {grids[-1]} holds 3 grids\n"
    for size in ("nan", "inf", "0", "-1"):
        with pytest.raises(SystemExit):
            main([*grids, "--cell-size", size])
        assert f"--cell-size: must be a finite number > 0, got {size}" in capsys.readouterr().err
    student = load_student(tmp_path / "student")
    frame, metrics = rollout_nav(student, grid=post, env=cfg.env)
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    assert metrics["success"] + metrics["collision"] + metrics["timeout"] == 1.0
    # the same episode as the CLI's second grid (up to float rounding: a batch of 1, not of 2, in the policy)
    assert metrics == pytest.approx(episodes[1] | {"instance": 0.0}, rel=1e-6)
