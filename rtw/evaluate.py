"""The evaluation protocol: every controller, the same held-out instances, the paper's metrics.

RL policies act deterministically (:class:`rtw.controllers.PolicyController`); planners get the
envs' privileged planner views. Each held-out instance (map or terrain of the ``eval`` split) is
played exactly once; the per-episode ``info["metrics"]`` are kept and summarised into the columns
of Table II:

- nav: success rate (%), traversal time of successful trials (s), final distance to goal of all
  trials (m), average speed of all trials (m/s);
- offroad: success rate (%), traversal time of successful trials (s), mean and variance of the
  absolute roll and pitch angles (degrees), pooled over every step of every trial.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from rtw import envs
from rtw.controllers import Controller, PolicyController


def run_episodes(venv: VecEnv, controller: Controller, episodes_per_env: Sequence[int]) -> list[list[dict]]:
    """Step ``venv`` with ``controller`` until env ``j`` has finished ``episodes_per_env[j]`` episodes.

    :return: for each env, the ``info["metrics"]`` of its first ``episodes_per_env[j]`` episodes.
    """
    n = venv.num_envs
    if len(episodes_per_env) != n:
        raise ValueError(f"episodes_per_env has {len(episodes_per_env)} entries for {n} envs")
    controller.reset(n)
    results: list[list[dict]] = [[] for _ in range(n)]
    obs = venv.reset()
    for j in range(n):
        controller.episode_start(j)
    remaining = np.asarray(episodes_per_env, dtype=np.int64).copy()
    while np.any(remaining > 0):
        views = venv.env_method("planner_view") if controller.needs_planner_view else None
        actions = controller.act(obs, views)
        obs, _, dones, infos = venv.step(actions)
        for j in np.flatnonzero(dones):
            if remaining[j] > 0:
                metrics = dict(infos[j].get("metrics", {}))
                metrics.setdefault("success", float(infos[j].get("is_success", False)))
                results[j].append(metrics)
                remaining[j] -= 1
            controller.episode_start(j)
    return results


def evaluate_controller(
    task: str,
    controller: Controller,
    instances: Sequence[int],
    env_overrides: dict[str, Any] | None = None,
    max_envs: int = 100,
    seed: int = 0,
) -> list[dict[str, float]]:
    """Play each held-out instance of ``task`` once with ``controller``; metrics in instance order."""
    instances = list(instances)
    if not instances:
        raise ValueError("evaluate_controller needs at least one instance")
    n_envs = min(len(instances), max_envs)
    venv = envs.make(task, n_envs, seed, split="eval", instances=instances, **(env_overrides or {}))
    try:
        counts = [len(instances[j::n_envs]) for j in range(n_envs)]
        per_env = run_episodes(venv, controller, counts)
    finally:
        venv.close()
    episodes: list[dict[str, float]] = [{} for _ in instances]
    for j in range(n_envs):
        for k, metrics in enumerate(per_env[j]):
            episodes[j + k * n_envs] = {**metrics, "instance": float(instances[j + k * n_envs])}
    return episodes


def summarize(task: str, episodes: Sequence[dict[str, float]]) -> dict[str, float]:
    """The Table II columns of ``task`` from per-episode metrics (NaN where undefined)."""
    if not episodes:
        raise ValueError("no episodes to summarise")
    succ = np.array([e["success"] for e in episodes], dtype=float)
    ok = succ > 0.5

    def mean_of(key: str, mask: np.ndarray | None = None) -> float:
        vals = np.array([e.get(key, np.nan) for e in episodes], dtype=float)
        if mask is not None:
            vals = vals[mask]
        vals = vals[np.isfinite(vals)]
        return float(vals.mean()) if vals.size else float("nan")

    out = {
        "n_episodes": float(len(episodes)),
        "success_rate": float(succ.mean()),
        "time_s": mean_of("time_s", ok),
    }
    if task == "offroad":
        n = np.array([e.get("n_steps", 0.0) for e in episodes], dtype=float)
        for angle in ("roll", "pitch"):
            m = np.array([e.get(f"abs_{angle}_deg_mean", np.nan) for e in episodes], dtype=float)
            v = np.array([e.get(f"abs_{angle}_deg_var", np.nan) for e in episodes], dtype=float)
            good = np.isfinite(m) & np.isfinite(v) & (n > 0)
            if good.any():
                w = n[good] / n[good].sum()
                pooled_mean = float(np.sum(w * m[good]))
                # pooled variance of all samples = mean of within-variances + variance of the means
                pooled_var = float(np.sum(w * (v[good] + (m[good] - pooled_mean) ** 2)))
            else:
                pooled_mean = pooled_var = float("nan")
            out[f"abs_{angle}_deg"] = pooled_mean
            out[f"abs_{angle}_deg_var"] = pooled_var
        out["rollover_rate"] = mean_of("rollover")
        out["stuck_rate"] = mean_of("stuck")
    else:
        out["dist_to_goal_m"] = mean_of("dist_to_goal_m")
        out["avg_speed_mps"] = mean_of("avg_speed_mps")
        if task == "nav":
            out["collision_rate"] = mean_of("collision")
    return out


class PeriodicEvaluator:
    """Deterministic evaluation of the student on the first held-out instances every few iterations.

    :param task: task name.
    :param every: period in iterations (the last iteration is always evaluated).
    :param instances: the held-out instances used.
    :param env_overrides: task config overrides (as in training).
    :param max_envs: parallel eval envs.
    """

    def __init__(
        self, task: str, every: int, instances: Sequence[int], env_overrides: dict[str, Any], max_envs: int
    ) -> None:
        self.task, self.every, self.instances = task, every, list(instances)
        self.env_overrides, self.max_envs = env_overrides, max_envs

    def due(self, iteration: int, n_iterations: int) -> bool:
        return iteration % self.every == 0 or iteration == n_iterations - 1

    def __call__(self, model: Any, env: VecEnv) -> dict[str, float]:
        from rtw.training import obs_normalizer

        controller = PolicyController(model, obs_normalizer=obs_normalizer(env))
        episodes = evaluate_controller(self.task, controller, self.instances, self.env_overrides, self.max_envs)
        return {f"eval_{k}": v for k, v in summarize(self.task, episodes).items()}


def periodic_evaluator(cfg: Any) -> PeriodicEvaluator | None:
    """The periodic evaluator of a :class:`rtw.training.RunConfig`, or ``None`` if disabled."""
    e = cfg.eval
    if e.every_iterations <= 0 or e.periodic_instances <= 0:
        return None
    return PeriodicEvaluator(cfg.task, e.every_iterations, range(e.periodic_instances), cfg.env, e.max_envs)


def final_evaluation(
    cfg: Any, model: Any, env: VecEnv | None = None, checkpoint: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Final evaluation of a trained student on the full held-out set: summary and every episode.

    :param env: the training env (for its frozen observation normalisation, if any).
    :param checkpoint: a loaded checkpoint, for the normalisation when ``env`` is not given.
    """
    from rtw.training import obs_normalizer

    controller = PolicyController(model, obs_normalizer=obs_normalizer(env, checkpoint))
    episodes = evaluate_controller(cfg.task, controller, range(cfg.eval.final_instances), cfg.env, cfg.eval.max_envs)
    return {
        "task": cfg.task,
        "method": cfg.method,
        "seed": cfg.seed,
        "timesteps": int(model.num_timesteps),
        "summary": summarize(cfg.task, episodes),
        "episodes": episodes,
    }


def evaluate_run(run_dir: Path) -> dict[str, Any]:
    """Re-run the final evaluation of a run folder from its checkpoint; (re)writes ``eval.json``."""
    import io
    import json

    from stable_baselines3 import PPO

    from rtw.training import RunConfig, load_checkpoint, write_json

    run_dir = Path(run_dir)
    config_path, ckpt_path = run_dir / "config.json", run_dir / "checkpoint.pt"
    if not config_path.exists() or not ckpt_path.exists():
        raise FileNotFoundError(f"{run_dir} is not a run folder (needs config.json and checkpoint.pt)")
    cfg = RunConfig(**json.loads(config_path.read_text()))
    checkpoint = load_checkpoint(ckpt_path)
    model = PPO.load(io.BytesIO(checkpoint["student"]), device="cpu")
    result = final_evaluation(cfg, model, checkpoint=checkpoint)
    write_json(run_dir / "eval.json", result)
    return result
