"""Gymnasium ids for the tasks: ``gymnasium.make("rtw/Navigation-v0")`` after ``import rtw``.

=========================  ==============================================  ===========================
id                         env                                             ``make`` kwargs
=========================  ==============================================  ===========================
``rtw/Navigation-v0``      :class:`rtw.envs.navigation.NavigationEnv`      :class:`NavConfig` fields
``rtw/Offroad-v0``         :class:`rtw.envs.offroad.env.OffroadEnv`            :class:`OffroadConfig` fields
``rtw/TinyCorridor-v0``    :class:`rtw.envs.tiny.TinyCorridorEnv`          :class:`TinyConfig` fields
=========================  ==============================================  ===========================

The Gymnasium tasks of :data:`rtw.envs.GYM_TASKS` (``walker``, ``halfcheetah``) are Gymnasium's own ids
(``Walker2d-v5``, ...), registered by Gymnasium: :data:`IDS` names them, nothing is registered here.

Every id also takes ``split`` (``"train"`` or ``"eval"``, disjoint instance streams) and
``render_mode``; navigation and off-road take ``instances`` (fixed instance indices played in turn),
off-road ``gui``. Config fields are passed through unchanged to the task's config, so a field added
there is a ``make`` kwarg at once; an unknown name raises ``TypeError`` listing the known fields.

Entry points are strings, so registering imports neither PyBullet nor Stable-Baselines3. Gymnasium
1.x has no plugin entry points; ``gymnasium.make("rtw:rtw/Navigation-v0")`` imports ``rtw`` itself
(for tools that take only an id string, e.g. SB3's ``make_vec_env`` or rl-zoo3's ``--gym-packages rtw``).
The tasks end their own episodes (timeouts included, as ``truncated``), so no ``TimeLimit`` is added.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from rtw.envs.gym_tasks import GYM_TASKS

IDS: dict[str, str] = {
    "nav": "rtw/Navigation-v0",
    "offroad": "rtw/Offroad-v0",
    "tiny": "rtw/TinyCorridor-v0",
    **{name: task.gym_id for name, task in GYM_TASKS.items()},
}
"""Gymnasium id of each task of :data:`rtw.envs.TASKS`."""

_ENTRY_POINTS = {
    "rtw/Navigation-v0": "rtw.envs.navigation:NavigationEnv",
    "rtw/Offroad-v0": "rtw.envs.registration:make_offroad",
    "rtw/TinyCorridor-v0": "rtw.envs.tiny:TinyCorridorEnv",
}


def make_offroad(
    split: str = "train",
    instances: Any = None,
    seed: int = 0,
    gui: bool = False,
    render_mode: str | None = None,
    config: Any = None,
    **overrides: Any,
) -> gym.Env:
    """One :class:`rtw.envs.offroad.env.OffroadEnv`, with ``overrides`` laid on ``config`` (default
    :class:`OffroadConfig`) field by field.

    :param seed: seed of the terrain stream until the first ``reset(seed=...)``.
    :param gui: open a PyBullet GUI window instead of ``p.DIRECT``.
    """
    from rtw.envs.offroad.config import OffroadConfig
    from rtw.envs.offroad.env import OffroadEnv

    cfg = OffroadConfig.from_overrides(config, **overrides)
    return OffroadEnv(cfg, split=split, instances=instances, seed=seed, gui=gui, render_mode=render_mode)


def register_envs() -> None:
    """Register every id of :data:`IDS` with Gymnasium (idempotent: ids already there are kept)."""
    for env_id, entry_point in _ENTRY_POINTS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point)


register_envs()
