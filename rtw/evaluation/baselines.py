"""The baselines that do not learn, evaluated like a trained student: MPPI (privileged and local), the
off-road straight-at-goal heuristic, and the Table III proxy driven by a trained off-road student."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rtw.envs.offroad.config import OffroadConfig
from rtw.evaluation.controllers import StraightAtGoalController
from rtw.evaluation.policies import load_student
from rtw.evaluation.protocol import eval_record, evaluate_controller
from rtw.evaluation.proxy import ProxyConfig, run_proxy
from rtw.mppi import make_controller
from rtw.mppi.local import NavLocalMPPIController
from rtw.runs.config import RunConfig
from rtw.runs.files import write_json

HEURISTIC_SPEEDS_MPS = (1.0, 2.0, 3.0, 4.0)
"""Speeds (m/s) of the off-road straight-at-goal heuristic; its row is the best of them on the held-out
set (chosen on the evaluation terrains themselves: an optimistic floor for the learners)."""


def evaluate_baseline(task: str, method: str, seed: int, cfg: RunConfig, folder: Path) -> dict[str, Any]:
    """Evaluate a controller that does not learn (``method``: ``mppi``, ``mppi_local`` or ``heuristic``)
    on the task's full held-out set of ``cfg`` (a run config of the task: its env overrides and eval
    set), written to ``folder/eval.json``."""
    instances = range(cfg.eval.final_instances)
    # dummy (in-process) envs: planner views carry whole maps/terrains
    if method == "mppi":
        controller = make_controller(task, seed=seed)
        note: dict[str, Any] = {
            "privileged": "the whole map/terrain, exact pose, goal (nav: geodesic cost-to-go from the distance field)"
        }
        episodes = evaluate_controller(task, controller, instances, cfg.env, max_envs=4)
    elif method == "mppi_local":
        controller = NavLocalMPPIController(seed=seed)
        note = {
            "privileged": None,
            "sees": "its own lidar scans (the last 10, as a local costmap), pose, goal; straight-line goal cost",
        }
        episodes = evaluate_controller(task, controller, instances, cfg.env, max_envs=4)
    elif method == "heuristic" and task == "offroad":
        task_cfg = OffroadConfig.from_overrides(**cfg.env)
        by_speed = {
            v: evaluate_controller(task, StraightAtGoalController(v, task_cfg), instances, cfg.env, max_envs=4)
            for v in HEURISTIC_SPEEDS_MPS
        }
        success = {v: sum(e["success"] for e in eps) / len(eps) for v, eps in by_speed.items()}
        best = max(success, key=lambda v: (success[v], -v))
        note = {
            "controller": f"steer at the goal, {best} m/s, the best of {list(HEURISTIC_SPEEDS_MPS)} (no learning)",
            "speed_mps": best,
            "success_by_speed": {str(v): s for v, s in success.items()},
        }
        episodes = by_speed[best]
    else:
        raise ValueError(f"no {method!r} controller for task {task!r}")
    result = eval_record(task, method, seed, 0, episodes, **note)
    write_json(folder / "eval.json", result)
    return result


def evaluate_proxy(
    task: str, method: str, seed: int, student: Path, config: ProxyConfig, folder: Path
) -> dict[str, Any]:
    """Run the Table III proxy (``config``) with the trained off-road student ``student`` (of ``method``,
    ``seed``: a run folder or its ``checkpoint.pt``, or a shipped student folder with ``policy.zip``),
    written to ``folder/eval.json`` (its ``task``: the proxy's result name)."""
    controller = load_student(student)
    result = {
        "task": task,
        "method": method,
        "seed": seed,
        "timesteps": int(controller.model.num_timesteps),
    }
    result.update(run_proxy(controller, config))
    write_json(folder / "eval.json", result)
    return result
