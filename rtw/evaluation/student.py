"""A student's evaluation: every few iterations during training, at its end (``eval.json``), again
from a run folder's checkpoint, and of a shipped student.

All of them are deterministic and play held-out instances by the protocol of
:mod:`rtw.evaluation.protocol` (every controller on the same instances, the paper's metrics).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from stable_baselines3.common.vec_env import VecEnv

from rtw.evaluation.controllers import PolicyController
from rtw.evaluation.policies import load_policy
from rtw.evaluation.protocol import eval_record, evaluate_controller, summarize
from rtw.runs.checkpoints import obs_normalizer
from rtw.runs.config import RunConfig
from rtw.runs.files import read_config, write_json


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
        """``eval_<metric>`` of the student ``model`` (normalised as the training env ``env`` does now)."""
        controller = PolicyController(model, obs_normalizer=obs_normalizer(env))
        episodes = evaluate_controller(self.task, controller, self.instances, self.env_overrides, self.max_envs)
        return {f"eval_{k}": v for k, v in summarize(self.task, episodes).items()}


def periodic_evaluator(cfg: RunConfig) -> PeriodicEvaluator | None:
    """The periodic evaluator of a run, or ``None`` if disabled."""
    e = cfg.eval
    if e.every_iterations <= 0 or e.periodic_instances <= 0:
        return None
    return PeriodicEvaluator(cfg.task, e.every_iterations, range(e.periodic_instances), cfg.env, e.max_envs)


def final_evaluation(cfg: RunConfig, policy: PolicyController) -> dict[str, Any]:
    """Final evaluation of a trained student on the full held-out set: what ``eval.json`` holds.

    :param policy: the student as a controller (:func:`rtw.evaluation.policies.load_policy`, or
        ``PolicyController(model, obs_normalizer(env))`` for a live run); ``policy.model`` is its PPO.
    """
    episodes = evaluate_controller(cfg.task, policy, range(cfg.eval.final_instances), cfg.env, cfg.eval.max_envs)
    return eval_record(cfg.task, cfg.method, cfg.seed, policy.model.num_timesteps, episodes)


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
    navigation occupancy grids (:func:`rtw.evaluation.policies.read_grids`) played instead of held-out maps, the
    first ``instances`` of them when it is given. Returns ``{"task", "source", "summary", "episodes"}``.
    """
    from rtw.evaluation.policies import evaluate_student, load_student, read_grids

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
