"""The tasks, behind one registry: ``make(task, n_envs, seed, split, instances, **overrides)``.

Every task module exposes ``REWARD_SPEC`` (its :class:`rtw.method.rewards.RewardSpec`), ``METRICS`` (the
episode-metric names it writes to ``info["metrics"]`` at episode end, Table II columns first),
``EVAL_INSTANCES`` (size of the full held-out set) and ``make_vec(...)`` returning an SB3 ``VecEnv``.
Modules are imported lazily so that ``import rtw.envs`` does not load PyBullet (nor torch). The
Gymnasium ids (``rtw/Navigation-v0`` ...) are registered by :mod:`rtw.envs.registration`.

Gymnasium envs that report their reward terms in ``info`` (``walker``: ``Walker2d-v5``,
``halfcheetah``: ``HalfCheetah-v5``) are tasks too, each one entry of :data:`GYM_TASKS`
(:mod:`rtw.envs.gym_tasks`): its :class:`~rtw.envs.gym_tasks.GymTask` exposes the same names.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from types import ModuleType
from typing import TYPE_CHECKING, Any

from rtw.envs.gym_tasks import GYM_TASKS, GymTask
from rtw.method.rewards import RewardSpec

if TYPE_CHECKING:  # importing SB3 loads torch: ``import rtw`` (Gymnasium ids) stays light
    from stable_baselines3.common.vec_env import VecEnv

TASKS: dict[str, str] = {
    "nav": "rtw.envs.navigation",
    "offroad": "rtw.envs.offroad.env",
    "tiny": "rtw.envs.tiny",
    **{name: "rtw.envs.gym_tasks" for name in GYM_TASKS},
}
"""Task name -> the module implementing it (the Gymnasium tasks share :mod:`rtw.envs.gym_tasks`)."""
SPLITS = ("train", "eval")
_CONFIGS = {
    "nav": ("rtw.envs.navigation.config", "NavConfig"),
    "offroad": ("rtw.envs.offroad.config", "OffroadConfig"),
    "tiny": ("rtw.envs.tiny", "TinyConfig"),
}


def task_module(task: str) -> ModuleType | GymTask:
    """The module implementing ``task`` (a Gymnasium task: its :class:`GymTask`, which exposes the same
    names); raises ``ValueError`` for an unknown task name."""
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; known tasks are {sorted(TASKS)}")
    if task in GYM_TASKS:
        return GYM_TASKS[task]
    return importlib.import_module(TASKS[task])


def reward_spec(task: str) -> RewardSpec:
    """The reward terms of ``task`` (primary, auxiliary, expert weights)."""
    return task_module(task).REWARD_SPEC


def task_config(task: str, **overrides: Any) -> Any:
    """The config dataclass of ``task`` with ``overrides`` laid on its defaults, as :func:`make` builds
    it, without building an env: an unknown name raises ``TypeError``, a bad value ``ValueError``. A
    Gymnasium task's config is the dict of its ``make`` kwargs (:meth:`GymTask.config`, which builds the
    env once to check the values)."""
    if task in GYM_TASKS:
        return GYM_TASKS[task].config(**overrides)
    if task not in _CONFIGS:
        raise ValueError(f"unknown task {task!r}; known tasks are {sorted(TASKS)}")
    module, name = _CONFIGS[task]
    return getattr(importlib.import_module(module), name).from_overrides(None, **overrides)


def make(
    task: str,
    n_envs: int,
    seed: int,
    split: str = "train",
    instances: Sequence[int] | None = None,
    **overrides: Any,
) -> VecEnv:
    """Build ``n_envs`` copies of ``task`` as one SB3 ``VecEnv``.

    :param task: ``"nav"``, ``"offroad"``, ``"tiny"`` or a Gymnasium task of :data:`GYM_TASKS`.
    :param n_envs: number of parallel environments.
    :param seed: seed of the instance stream (maps/terrains) and of the envs' noise.
    :param split: ``"train"`` or ``"eval"``; the two draw instances from disjoint seed ranges.
    :param instances: fixed instance indices within ``split``; env ``i`` plays
        ``instances[i], instances[i + n_envs], ...`` in turn (used by evaluation). ``None`` draws a
        fresh instance from the seeded stream at every reset.
    :param overrides: fields of the task's config dataclass.
    """
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; use one of {SPLITS}")
    if n_envs < 1:
        raise ValueError(f"n_envs must be >= 1, got {n_envs}")
    return task_module(task).make_vec(n_envs=n_envs, seed=seed, split=split, instances=instances, **overrides)
