"""The evaluation protocol: every controller, the same held-out instances, the paper's metrics.

RL policies act deterministically (:class:`rtw.evaluation.controllers.PolicyController`); planners get the
envs' views they name (privileged planner views, or the navigation robot's own sensor view). Each
held-out instance (map or terrain of the ``eval`` split) is played exactly once; the per-episode
``info["metrics"]`` are kept and summarised into the columns of Table II:

- nav: success rate (%), traversal time of successful trials (s), final distance to goal of all
  trials (m), average speed of all trials (m/s);
- offroad: success rate (%), traversal time of successful trials (s), mean and variance of the
  absolute roll and pitch angles (degrees), pooled over every step of every trial;
- a Gymnasium task (``walker``, ...; :mod:`rtw.envs.gym_tasks`): the mean over episodes of its
  ``METRICS`` (primary return, the env's own return, each term's return, distance travelled, ...) and
  the share of episodes that reached the time limit (``success_rate``).

Training evaluates its student with it (:mod:`rtw.train.student`), and so do the controllers that do not
learn (MPPI, the off-road heuristic). An ``eval.json`` holds :func:`eval_record`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from rtw import envs
from rtw.evaluation.controllers import Controller
from rtw.runs import interrupt

if TYPE_CHECKING:
    from stable_baselines3.common.vec_env import VecEnv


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
        interrupt.check()  # a requested stop (rtw.runs.interrupt) ends an evaluation at once
        views = venv.env_method(controller.view) if controller.view else None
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
    elif task in envs.GYM_TASKS:
        out.update({key: mean_of(key) for key in envs.GYM_TASKS[task].METRICS if key not in ("success", "time_s")})
    else:
        out["dist_to_goal_m"] = mean_of("dist_to_goal_m")
        out["avg_speed_mps"] = mean_of("avg_speed_mps")
        if task == "nav":
            out["collision_rate"] = mean_of("collision")
    return out


def eval_record(
    task: str, method: str, seed: int, timesteps: int, episodes: list[dict[str, float]], **extra: Any
) -> dict[str, Any]:
    """What ``eval.json`` holds: the run's key, its training steps, :func:`summarize` of the episodes,
    every episode, and ``extra`` entries (e.g. the information a planner was given)."""
    return {
        "task": task,
        "method": method,
        "seed": seed,
        "timesteps": int(timesteps),
        "summary": summarize(task, episodes),
        "episodes": episodes,
        **extra,
    }
