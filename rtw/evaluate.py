"""Evaluation after training: the final evaluation of a run folder, again, from its checkpoint.

The protocol itself (every controller on the same held-out instances, the paper's metrics) is
:mod:`rtw.episodes`; a student's evaluation during and at the end of training is :mod:`rtw.student`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rtw.checkpoints import load_policy
from rtw.runfiles import read_config, write_json
from rtw.student import final_evaluation

DEFAULT_INSTANCES = 100
"""Held-out instances played by :func:`evaluate_trained` when neither the student's config nor the
caller names a number (the quick and paper profiles' final evaluation set)."""


def evaluate_run(run_dir: Path) -> dict[str, Any]:
    """Re-run the final evaluation of a run folder from its checkpoint; (re)writes ``eval.json``."""
    run_dir = Path(run_dir)
    config_path, ckpt_path = run_dir / "config.json", run_dir / "checkpoint.pt"
    if not config_path.exists() or not ckpt_path.exists():
        raise FileNotFoundError(f"{run_dir} is not a run folder (needs config.json and checkpoint.pt)")
    result = final_evaluation(read_config(run_dir), load_policy(ckpt_path))
    write_json(run_dir / "eval.json", result)
    return result


def evaluate_trained(
    path: Path,
    task: str | None = None,
    instances: int | None = None,
    grids: str | Path | None = None,
    cell_size: float = 0.15,
    transpose: bool = False,
) -> dict[str, Any]:
    """Evaluate a shipped student folder, an SB3 ``.zip`` or a run folder without writing into it.

    The task and its env overrides come from the ``config.json`` beside the policy; ``task`` is needed
    (and only the task's defaults are used) when there is none. ``grids``: a ``.npy`` / ``.npz`` of
    navigation occupancy grids (:func:`rtw.policies.read_grids`) played instead of held-out maps, the
    first ``instances`` of them when it is given. Returns ``{"task", "source", "summary", "episodes"}``.
    """
    from rtw.policies import evaluate_student, load_student, read_grids

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no trained student at {path}")
    folder = path if path.is_dir() else path.parent
    env: dict[str, Any] = {}
    final = DEFAULT_INSTANCES
    if (folder / "config.json").exists():
        cfg = read_config(folder)
        if task is not None and task != cfg.task:
            raise ValueError(f"--task {task} contradicts the student's config.json (task {cfg.task!r})")
        task, env, final = cfg.task, dict(cfg.env), cfg.eval.final_instances
    if task is None:
        raise ValueError(f"{path} has no config.json beside it: name the task with --task")
    user_grids = None
    if grids is not None:
        user_grids = read_grids(grids)
        if instances is not None and instances > len(user_grids):
            raise ValueError(f"--instances {instances}: the grids file {grids} holds {len(user_grids)} grids")
        user_grids = user_grids[:instances]
    controller = load_student(path)
    result = evaluate_student(controller, task, env, instances or final, user_grids, cell_size, transpose)
    return {"task": task, "source": str(path), **result}
