"""Gymnasium ids for the tasks: ``gymnasium.make("rtw/Navigation-v0")`` after ``import rtw``.

=========================  ==============================================  ===========================
id                         env                                             ``make`` kwargs
=========================  ==============================================  ===========================
``rtw/Navigation-v0``      :class:`rtw.envs.navigation.NavigationEnv`      :class:`NavConfig` fields
``rtw/Offroad-v0``         :class:`rtw.envs.offroad.OffroadEnv`            :class:`OffroadConfig` fields
``rtw/TinyCorridor-v0``    :class:`TinyCorridorEnv` (one tiny corridor)    :class:`TinyConfig` fields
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
import numpy as np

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
    "rtw/TinyCorridor-v0": "rtw.envs.registration:TinyCorridorEnv",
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
    """One :class:`rtw.envs.offroad.OffroadEnv`, with ``overrides`` laid on ``config`` (default
    :class:`OffroadConfig`) field by field.

    :param seed: seed of the terrain stream until the first ``reset(seed=...)``.
    :param gui: open a PyBullet GUI window instead of ``p.DIRECT``.
    """
    from rtw.envs.offroad import OffroadConfig, OffroadEnv

    cfg = OffroadConfig.from_overrides(config, **overrides)
    return OffroadEnv(cfg, split=split, instances=instances, seed=seed, gui=gui, render_mode=render_mode)


class TinyCorridorEnv(gym.Env):
    """The tiny corridor task (:mod:`rtw.envs.tiny`) as one ``gymnasium.Env``.

    One :class:`rtw.envs.tiny.TinyVecEnv` with a single corridor inside: ``reset(seed=s)`` rebuilds it
    with seed ``s`` (the split's offset applied), ``step`` returns the episode's last observation
    (not the vector env's auto-reset one), ``terminated`` at the goal and ``truncated`` at the timeout.
    ``info`` carries ``reward_goal``, ``reward_progress``, ``reward_lure`` and, at the end of an
    episode, ``is_success`` and ``metrics``.

    :param split: ``"train"`` or ``"eval"`` seed range.
    :param overrides: :class:`rtw.envs.tiny.TinyConfig` fields.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, split: str = "train", render_mode: str | None = None, **overrides: Any) -> None:
        from rtw.envs import tiny

        if split not in ("train", "eval"):
            raise ValueError(f"unknown split {split!r}; use 'train' or 'eval'")
        self._split, self._overrides = split, overrides
        self._venv = tiny.make_vec(1, seed=0, split=split, **overrides)  # validates the overrides
        self.observation_space = self._venv.observation_space
        self.action_space = self._venv.action_space
        self.render_mode = render_mode
        self._started = False

    @property
    def config(self) -> Any:
        """The task's :class:`rtw.envs.tiny.TinyConfig`."""
        return self._venv.config

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        from rtw.envs import tiny

        super().reset(seed=seed)
        if seed is not None or not self._started:
            s = seed if seed is not None else int(self.np_random.integers(2**31))
            self._venv = tiny.make_vec(1, seed=s, split=self._split, **self._overrides)
        self._started = True
        return self._venv.reset()[0].copy(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        obs, reward, done, infos = self._venv.step(np.asarray(action, dtype=np.float64).reshape(1, 1))
        info = {k: (float(v) if isinstance(v, np.floating) else v) for k, v in infos[0].items()}
        terminated = truncated = False
        if done[0]:
            truncated = bool(info.pop("TimeLimit.truncated"))
            terminated = not truncated
            return info.pop("terminal_observation"), float(reward[0]), terminated, truncated, info
        return obs[0].copy(), float(reward[0]), terminated, truncated, info


def register_envs() -> None:
    """Register every id of :data:`IDS` with Gymnasium (idempotent: ids already there are kept)."""
    for env_id, entry_point in _ENTRY_POINTS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point)


register_envs()
