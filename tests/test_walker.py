"""The Gymnasium tasks (``walker``: Walker2d-v5, ``halfcheetah``: HalfCheetah-v5; rtw.envs.gym_tasks): their
reward is the sum of their terms, the held-out split is its own, and the registry, the profiles, ``rtw
train``, ``rtw sweep``, ``rtw status``, ``collect`` and the report take them as they take the paper's tasks."""

import numpy as np
import pandas as pd
import pytest

from rtw import envs
from rtw.analysis import results
from rtw.cli import main
from rtw.envs.gym_tasks import EVAL_SEED_BASE, GYM_TASKS, stream_seed
from rtw.report.paper import task_metrics
from rtw.sweep.plan import plan_sweep
from rtw.sweep.profiles import Job, load_profile
from rtw.train.loop import make_weight_source

RL_ZOO3_WALKER2D_PPO = {  # rl-baselines3-zoo hyperparams/ppo.yml, Walker2d-v4 (no policy_kwargs: SB3 defaults)
    "n_envs": 1,
    "batch_size": 32,
    "n_steps": 512,
    "gamma": 0.99,
    "learning_rate": 5.05041e-05,
    "ent_coef": 0.000585045,
    "clip_range": 0.1,
    "n_epochs": 20,
    "gae_lambda": 0.95,
    "max_grad_norm": 1.0,
    "vf_coef": 0.871923,
    "net_arch": [64, 64],
    "log_std_init": 0.0,
    "normalize_obs": True,
    "normalize_reward": True,
}


@pytest.mark.parametrize("task", sorted(GYM_TASKS))
def test_the_reward_is_the_sum_of_the_terms(task):
    spec = envs.reward_spec(task)
    env = envs.make(task, 1, seed=3).envs[0]  # the task's own env (TermEpisodes), float64 rewards
    rng = np.random.default_rng(0)
    env.reset()
    ends = 0
    for _ in range(400):
        _, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        terms = {t: info[spec.info_key(t)] for t in spec.terms}
        assert reward == pytest.approx(float(spec.combine(terms, np.ones(spec.n_aux))), abs=1e-6)
        if terminated or truncated:
            m = info["metrics"]
            assert m["env_return"] == pytest.approx(sum(m[f"return_{t}"] for t in spec.terms), abs=1e-6)
            assert m["primary_return"] == m[f"return_{spec.primary}"]
            assert info["is_success"] == (truncated and not terminated)
            # the forward reward is the x velocity: its sum times dt is the distance travelled
            assert m["distance_m"] == pytest.approx(m["primary_return"] * env.unwrapped.dt, rel=1e-6, abs=1e-9)
            ends += 1
            env.reset()
    assert ends >= 1 or task == "halfcheetah"  # the walker falls under random actions; the cheetah never ends


def test_weights_have_one_entry_per_auxiliary_term_and_er_is_the_envs_own_reward():
    spec = envs.reward_spec("walker")
    assert (spec.primary, spec.auxiliary, spec.n_aux) == ("forward", ("ctrl", "survive"), 2)
    assert envs.reward_spec("halfcheetah").auxiliary == ("ctrl",)
    profile = load_profile("walker")
    weights = {m: make_weight_source(profile.run_config("walker", m, 0), spec).ask() for m in profile.methods}
    assert all(np.shape(w) == (2,) for w in weights.values())
    np.testing.assert_array_equal(weights["er"], [1.0, 1.0])
    np.testing.assert_array_equal(weights["primary_only"], [0.0, 0.0])
    assert all(0 <= x <= 1 for w in weights.values() for x in w)


def test_the_held_out_split_differs_from_training():
    train = [envs.make("walker", 2, seed=s).reset() for s in (0, 1)]
    held_out = envs.make("walker", 2, seed=0, split="eval", instances=[0, 1]).reset()
    again = envs.make("walker", 2, seed=7, split="eval", instances=[0, 1]).reset()
    np.testing.assert_array_equal(held_out, again)  # a held-out instance is one fixed episode, whatever the run
    assert not np.array_equal(train[0], train[1])  # runs of other seeds start elsewhere
    assert not any(np.array_equal(t[i], held_out[j]) for t in train for i in range(2) for j in range(2))
    # disjoint seed ranges: training streams start below 2**31, held-out instance k is episode seed 2**31 + k
    assert all(0 <= stream_seed(s, i) < EVAL_SEED_BASE for s in (0, 1, 2**32 - 1) for i in range(64))
    venv = envs.make("walker", 1, seed=0, split="eval", instances=[5])
    venv.reset()
    assert venv.envs[0]._seeds == [EVAL_SEED_BASE + 5]


def test_env_overrides_reach_the_env_and_unknown_ones_are_named():
    venv = envs.make("walker", 1, seed=0, healthy_reward=5.0, max_episode_steps=7)
    venv.reset()
    for _ in range(7):
        _, _, done, infos = venv.step(np.zeros((1, 6)))
    assert done[0] and infos[0]["reward_survive"] == 5.0 and infos[0]["metrics"]["n_steps"] == 7
    with pytest.raises(TypeError, match=r"no_such_kwarg.*healthy_reward"):
        envs.task_config("walker", no_such_kwarg=1)
    with pytest.raises(ValueError, match="Walker2d-v5 refuses"):
        envs.task_config("walker", xml_file="no_such_model.xml")


def test_the_walker_profile_is_rl_zoo3s_ppo_at_its_budget(tmp_path):
    profile = load_profile("walker")
    assert (profile.tasks, profile.seeds) == (["walker"], [0, 1, 2, 3, 4])
    assert profile.methods == ["er", "rtw", "rr", "primary_only"]
    cfg = profile.run_config("walker", "rtw", 0)
    assert cfg.total_timesteps == 1_000_000 and cfg.eval.final_instances >= 20
    assert {k: getattr(cfg.student, k) for k in RL_ZOO3_WALKER2D_PPO} == RL_ZOO3_WALKER2D_PPO
    jobs = profile.jobs()
    assert len(jobs) == 20 and {j.task for j in jobs} == {"walker"}  # no mppi, heuristic nor proxy
    (plan,) = plan_sweep("walker", tmp_path, data=None, echo=lambda _: None)
    assert plan.todo == jobs and list(tmp_path.iterdir()) == []  # planned, nothing written


RL_ZOO3_HALFCHEETAH_PPO = {  # rl-baselines3-zoo hyperparams/ppo.yml, HalfCheetah-v4 (its policy_kwargs included)
    "n_envs": 1,
    "batch_size": 64,
    "n_steps": 512,
    "gamma": 0.98,
    "learning_rate": 2.0633e-05,
    "ent_coef": 0.000401762,
    "clip_range": 0.1,
    "n_epochs": 20,
    "gae_lambda": 0.92,
    "max_grad_norm": 0.8,
    "vf_coef": 0.58096,
    "net_arch": [256, 256],
    "log_std_init": -2.0,
    "activation": "relu",
    "ortho_init": False,
    "normalize_obs": True,
    "normalize_reward": True,
}


def test_the_halfcheetah_profile_builds_rl_zoo3s_ppo(tmp_path):
    """Its student is rl-zoo3's HalfCheetah entry, policy_kwargs too: the SB3 policy built from it has ReLU
    layers of 256, std e^-2 and no orthogonal init (SB3's default init would be orthogonal)."""
    import torch
    from stable_baselines3.common.vec_env import DummyVecEnv

    from rtw.method.ppo import SpacesOnlyEnv, make_ppo
    from rtw.runs.config import StudentConfig

    profile = load_profile("halfcheetah")
    assert (profile.tasks, profile.methods, profile.seeds) == (["halfcheetah"], ["er", "rtw"], [0, 1, 2, 3, 4])
    cfg = profile.run_config("halfcheetah", "rtw", 0)
    assert cfg.total_timesteps == 1_000_000 and cfg.eval.final_instances >= 20
    assert {k: getattr(cfg.student, k) for k in RL_ZOO3_HALFCHEETAH_PPO} == RL_ZOO3_HALFCHEETAH_PPO
    spaces = envs.make("halfcheetah", 1, seed=0)
    env = DummyVecEnv([lambda: SpacesOnlyEnv(spaces.observation_space, spaces.action_space)])
    policy = make_ppo(env, cfg.student, seed=0).policy
    layers = list(policy.mlp_extractor.policy_net)
    assert [type(m) for m in layers] == [torch.nn.Linear, torch.nn.ReLU, torch.nn.Linear, torch.nn.ReLU]
    assert [m.out_features for m in layers[::2]] == [256, 256]
    assert torch.allclose(policy.log_std, torch.full_like(policy.log_std, -2.0))
    tanh = make_ppo(env, load_profile("walker").run_config("walker", "er", 0).student, seed=0).policy
    assert isinstance(list(tanh.mlp_extractor.policy_net)[1], torch.nn.Tanh)
    # SB3's orthogonal init gives the action layer gain 0.01 (weights' std ~0.01 / sqrt(width)); torch's own
    # init ~1 / sqrt(3 width): ~0.036 for 256 inputs
    assert policy.action_net.weight.std() > 0.02 and tanh.action_net.weight.std() < 0.005
    from rtw.method.ppo import ACTIVATION_FNS
    from rtw.runs.config import ACTIVATIONS

    assert set(ACTIVATION_FNS) == set(ACTIVATIONS)
    with pytest.raises(ValueError, match="activation must be one of"):
        StudentConfig(activation="gelu")


def test_status_lists_the_walker_sweep(tmp_path, capsys):
    assert main(["status", "--profile", "walker", "--out", str(tmp_path), "--data", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[-2] == "missing=20" and lines[-1].startswith("training left: 20 runs, not timed")
    assert {line.split()[1] for line in lines[:-2]} == {
        f"walker/{m}/seed{s}" for m in ("er", "rtw", "rr", "primary_only") for s in range(5)
    }


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """``rtw train --task walker --method rtw --profile smoke`` and an ``rtw sweep`` of ER and primary-only
    on both Gymnasium tasks (smoke settings, a few hundred steps each), then ``rtw collect``."""
    root = tmp_path_factory.mktemp("gym_tasks")
    out, data = root / "runs", root / "data"
    train = ["train", "--task", "walker", "--method", "rtw", "--profile", "smoke", "--out", str(out)]
    assert main([*train, "--no-progress"]) == 0
    profile = root / "gym_smoke.toml"
    profile.write_text(
        'extends = "smoke"\n[sweep]\ntasks = ["walker", "halfcheetah"]\nmethods = ["er", "primary_only"]\n'
        "seeds = [0]\nproxy = false\n"
    )
    argv = ["--out", str(out), "--data", str(data)]
    assert main(["sweep", "--profile", str(profile), "--workers", "1", "--progress-every", "0", *argv]) == 0
    assert main(["collect", "--profile", "smoke", str(profile), *argv]) == 0
    return out, data


def test_rtw_train_runs_a_walker_smoke_run(trained, capsys):
    out, _ = trained
    folder = Job("walker", "rtw", 0).folder(out, "smoke")
    summary = results.read_json(folder / "eval.json")["summary"]
    assert summary["n_episodes"] == 4
    for key in ("primary_return", "env_return", "distance_m", "return_ctrl", "return_survive", "success_rate"):
        assert np.isfinite(summary[key]), key
    progress = pd.read_csv(folder / "progress.csv")
    assert progress["timesteps"].iloc[-1] == 512 and {"w_ctrl", "w_survive", "eval_primary_return"} <= set(progress)
    assert progress["teacher_n_updates"].iloc[-1] >= 1  # the teacher learned from the walker's forward reward


def test_the_sweep_collect_and_report_take_the_gym_tasks(trained):
    out, data = trained
    log = (out / "gym_smoke" / "sweep.log").read_text()
    assert "done walker/primary_only/seed0: success" in log and "primary return" in log
    progress = results.progress_table(data, "gym_smoke")
    for method, w in (("er", 1.0), ("primary_only", 0.0)):
        rows = progress[progress["method"] == method]
        assert set(rows["task"]) == {"walker", "halfcheetah"}
        assert (rows["w_ctrl"] == w).all() and (rows.loc[rows["task"] == "walker", "w_survive"] == w).all()
    final = results.final_table(data)
    assert len(final) == 5  # 1 rtw train + 4 sweep runs
    metrics = [m for m, *_ in task_metrics("walker")]
    assert {"primary_return", "env_return", "distance_m"} <= set(metrics) <= set(final)
    agg = results.aggregate(final[final["task"] == "walker"], metrics)
    assert set(agg["method"]) == {"er", "rtw", "primary_only"}


def test_a_missing_env_package_is_named_before_any_folder_is_made(tmp_path, monkeypatch, capsys):
    import gymnasium.envs.registration as registration

    def missing(entry_point):
        raise ModuleNotFoundError("No module named 'mujoco'")

    monkeypatch.setattr(registration, "load_env_creator", missing)
    argv = ["train", "--task", "walker", "--method", "er", "--profile", "smoke", "--out", str(tmp_path)]
    assert main([*argv, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "No module named 'mujoco'" in err and "pip install -e '.[mujoco]'" in err
    assert list(tmp_path.iterdir()) == []


def test_a_killed_walker_run_resumes_to_the_uninterrupted_one(tmp_path):
    """The checkpoint holds every env's episode in progress (MuJoCo's integration state, the random
    stream, the wrapper's sums): a run killed after iteration 8 (last checkpoint at 6) resumes step for
    step, episodes spanning the iteration boundaries included."""
    from rtw.runs.checkpoints import load_checkpoint
    from rtw.train.loop import Run, train

    cfg = load_profile("smoke").run_config("walker", "rtw", 0)
    cfg.total_timesteps, cfg.checkpoint_every = 10 * 128, 3
    full = train(cfg, tmp_path / "full")
    Run(cfg, tmp_path / "killed").train(stop_after_iterations=8)
    state = load_checkpoint(tmp_path / "killed" / "checkpoint.pt")["env"]
    assert state["num_envs"] == len(state["envs"]) == 2
    assert any(s["terms"]["_steps"] > 0 for s in state["envs"])  # saved mid-episode
    resumed = train(cfg, tmp_path / "killed")
    times = ["wall_s", "rollout_s", "cpu_s"]
    pf = pd.read_csv(full.dir / "progress.csv").drop(columns=times)
    pr = pd.read_csv(resumed.dir / "progress.csv").drop(columns=times)
    pd.testing.assert_frame_equal(pf, pr)
    assert (
        results.read_json(full.dir / "eval.json")["summary"] == results.read_json(resumed.dir / "eval.json")["summary"]
    )


def test_the_walker_table_scores_each_method_over_seeds_beside_rl_zoo3(trained, tmp_path, monkeypatch):
    import shutil
    from types import SimpleNamespace

    from rtw.analysis.results import mean_ci
    from rtw.report import gym_benchmarks as gb

    out, data = trained
    sources = {  # two different runs as RTW's two seeds, so that the spread is not 0
        ("walker", "rtw", 0): Job("walker", "rtw", 0).folder(out, "smoke"),
        ("walker", "rtw", 1): Job("walker", "primary_only", 0).folder(data, "gym_smoke"),
        ("walker", "er", 0): Job("walker", "er", 0).folder(data, "gym_smoke"),
        ("misspecified/walker_wrong", "er", 5): Job("walker", "er", 0).folder(data, "gym_smoke"),
    }
    for (profile, method, seed), src in sources.items():
        shutil.copytree(src, Job("walker", method, seed).folder(tmp_path, profile))
    # the wrong expert's study is shown once the declared rule has chosen it
    bench = gb.BENCHMARKS["walker"]
    assert [rs.profile for rs, _ in gb.result_sets(tmp_path, bench)] == ["walker"]
    chosen = [SimpleNamespace(task="walker", profile="misspecified/walker_wrong")]
    monkeypatch.setattr(gb, "chosen_studies", lambda root: chosen)
    table = gb.benchmark_table(gb.result_sets(tmp_path, bench), "walker")
    runs = [results.read_json(sources[("walker", "rtw", s)] / "eval.json")["summary"] for s in (0, 1)]
    for metric in ("primary_return", "env_return", "distance_m"):
        row = table[(table["profile"] == "walker") & (table["method"] == "rtw") & (table["metric"] == metric)].iloc[0]
        vals = [r[metric] for r in runs]
        assert row["n_seeds"] == 2 and row["seeds"] == "0 1"
        assert row["mean"] == pytest.approx(np.mean(vals)) and row["std"] == pytest.approx(np.std(vals, ddof=1))
        assert (row["mean_ci_low"], row["mean_ci_high"]) == pytest.approx(mean_ci(vals))
    shown = gb.benchmark_display(table, bench)
    assert list(shown["Method"]) == ["ER", "RTW", "wrong expert: ER", "PPO, rl-zoo3 (Walker2d-v3, one agent)"]
    assert "3479 ± 822 (over 171 episodes)" in shown.iloc[-1, 3]
    figs = tmp_path / "figs"
    figs.mkdir()
    assert {"walker.md", "walker.csv", "fig4_walker.png"} <= {p.name for p in gb.write_benchmark(tmp_path, figs, bench)}
    assert gb.write_benchmark(tmp_path / "empty", tmp_path, bench) == []


def test_every_gym_task_has_a_report_and_halfcheetahs_runs_get_their_own_table(trained, tmp_path):
    import shutil

    from rtw.report import gym_benchmarks as gb

    assert set(gb.BENCHMARKS) == set(GYM_TASKS)
    _, data = trained
    for seed, method in enumerate(("er", "primary_only")):  # two runs as ER's two seeds
        shutil.copytree(
            Job("halfcheetah", method, 0).folder(data, "gym_smoke"),
            Job("halfcheetah", "er", seed).folder(tmp_path, "halfcheetah"),
        )
    (tmp_path / "figs").mkdir()
    written = {p.name for p in gb.write_benchmarks(tmp_path, tmp_path / "figs")}
    assert {"halfcheetah.md", "fig4_halfcheetah.png"} <= written and not any(n.startswith("walker") for n in written)
    text = (tmp_path / "figs" / "halfcheetah.md").read_text()
    assert "| ER | 0 1 |" in text
    assert "| PPO, rl-zoo3 (HalfCheetah-v3, one agent) | – | – | 5819 ± 664 (over 150 episodes) |" in text
    assert "`rtw/profiles/halfcheetah.toml`: rl-zoo3's tuned PPO for HalfCheetah at its 1 M steps" in text
