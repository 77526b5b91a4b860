"""Success rate of the MPPI baseline on the held-out instances of both tasks (paper, Table II, "MPPI").

MPPI runs through the tasks' own vector envs on ``rtw.envs.make(task, n_envs, seed=0, split="eval",
instances=range(n))``, each instance played once, and the envs' ``info["metrics"]`` are averaged.

Privileged information MPPI uses (through ``venv.env_method("planner_view")``, which RL policies
never see):

- nav: the whole map's distance field (and the geodesic cost-to-go computed from it), the exact pose
  and the goal position; dynamics: the exact unicycle at the env's limits.
- offroad: the whole terrain heightfield (heights, roll and pitch of its surface), the exact pose and
  speed, the goal, and the identified vehicle-model parameters; dynamics: the NumPy bicycle twin of
  :mod:`rtw.envs.offroad.vehicle_casadi` (the PyBullet car is the plant, so the model is approximate).

Usage: ``python benchmarks/mppi_success.py [--nav N] [--offroad N] [--n-envs E] [--straight-line-goal]``
(defaults: the full held-out sets, 100 maps and 30 terrains, 4 envs). ``--straight-line-goal`` runs the
nav MPPI without the geodesic cost-to-go (local planning only). The last stdout line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from rtw.evaluation.controllers import Controller  # noqa: E402
from rtw.evaluation.protocol import evaluate_controller, summarize  # noqa: E402
from rtw.mppi import make_controller  # noqa: E402


def default_controller(task: str, seed: int = 0, straight_line_goal: bool = False) -> Controller:
    """The MPPI baseline of ``task`` (see :func:`rtw.mppi.make_controller`)."""
    return make_controller(task, seed=seed, straight_line_goal=straight_line_goal)


class _Timed:
    """A controller proxy that measures the wall time of ``act`` (ms per env and step)."""

    def __init__(self, inner: Controller) -> None:
        self.inner, self.seconds, self.env_steps = inner, 0.0, 0
        self.view = inner.view

    def reset(self, n_envs: int) -> None:
        self.inner.reset(n_envs)

    def episode_start(self, env_index: int) -> None:
        self.inner.episode_start(env_index)

    def act(self, obs: np.ndarray, views: Any) -> np.ndarray:
        t0 = time.perf_counter()
        actions = self.inner.act(obs, views)
        self.seconds += time.perf_counter() - t0
        self.env_steps += len(actions)
        return actions


def evaluate_mppi(
    task: str,
    n_instances: int,
    n_envs: int = 4,
    controller: Controller | None = None,
    seed: int = 0,
    **overrides: Any,
) -> dict[str, Any]:
    """Play each of the first ``n_instances`` held-out instances of ``task`` once with ``controller``
    (default: the task's MPPI) through :func:`rtw.evaluation.protocol.evaluate_controller`.

    :param task: ``"nav"`` or ``"offroad"``.
    :param n_instances: eval instances ``0 .. n_instances - 1``, each played once.
    :param n_envs: parallel envs (the controller plans for each in turn).
    :param controller: any :class:`rtw.evaluation.controllers.Controller`; MPPI by default.
    :param seed: env seed and controller seed.
    :param overrides: task config fields passed to ``rtw.envs.make``.
    :returns: ``{"task", "n", "success_rate", "summary" (Table II columns, rtw.evaluation.protocol.summarize),
        "means" (mean of every episode metric), "episodes", "wall_s", "ms_per_plan"}``.
    """
    if n_instances < 1:
        raise ValueError(f"n_instances must be >= 1, got {n_instances}")
    timed = _Timed(controller if controller is not None else default_controller(task, seed))
    t0 = time.perf_counter()
    episodes = evaluate_controller(task, timed, range(n_instances), overrides, max_envs=n_envs, seed=seed)
    wall = time.perf_counter() - t0
    keys = [k for k in episodes[0] if k != "instance"]
    means = {k: float(np.mean([e.get(k, np.nan) for e in episodes])) for k in keys}
    return {
        "task": task,
        "n": len(episodes),
        "success_rate": means["success"],
        "summary": summarize(task, episodes),
        "means": means,
        "episodes": episodes,
        "wall_s": wall,
        "ms_per_plan": 1000.0 * timed.seconds / max(timed.env_steps, 1),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--nav", type=int, default=100, help="held-out nav maps (0 to skip)")
    parser.add_argument("--offroad", type=int, default=30, help="held-out terrains (0 to skip)")
    parser.add_argument("--n-envs", type=int, default=4)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--straight-line-goal", action="store_true", help="nav: straight-line goal cost instead of geodesic"
    )
    args = parser.parse_args()
    out: dict[str, Any] = {"load_avg_1min": os.getloadavg()[0]}
    for task, n in (("nav", args.nav), ("offroad", args.offroad)):
        if n <= 0:
            continue
        ctrl = default_controller(task, args.seed, args.straight_line_goal)
        res = evaluate_mppi(task, n, n_envs=args.n_envs, controller=ctrl, seed=args.seed)
        print(
            f"{task}: MPPI success {res['success_rate']:.3f} on {res['n']} held-out instances "
            f"({res['wall_s']:.1f} s wall, {res['ms_per_plan']:.2f} ms per plan)"
        )
        for k, v in res["summary"].items():
            print(f"  {k:24s} {v:.4f}")
        failed = [int(e["instance"]) for e in res["episodes"] if e["success"] < 0.5]
        print(f"  failed instances: {failed}")
        out[f"{task}_n"] = res["n"]
        out[f"{task}_success_rate"] = res["success_rate"]
        out[f"{task}_summary"] = res["summary"]
        out[f"{task}_ms_per_plan"] = res["ms_per_plan"]
    print(json.dumps(out))


if __name__ == "__main__":
    main()
