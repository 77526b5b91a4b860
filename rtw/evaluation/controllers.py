"""One interface for everything that drives a robot in evaluation: trained RL policies and planners.

A :class:`Controller` maps a batch of observations (and, for planners, the envs' privileged
planner views) to a batch of normalized actions in the env's action space. The evaluation protocol
(:mod:`rtw.evaluation.protocol`) calls every controller the same way on the same held-out instances.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Controller(Protocol):
    """Drives ``n_envs`` environments at once.

    ``view`` names the env method whose per-env results the evaluator passes to :meth:`act` (a list
    with one view per env, ``venv.env_method(view)``): ``"planner_view"`` (privileged: the whole map or
    terrain) or ``"sensor_view"`` (navigation: the robot's own scan, no map); RL policies leave it
    ``None`` and get ``views=None``.
    """

    view: str | None

    def reset(self, n_envs: int) -> None:
        """Forget all internal state before an evaluation over ``n_envs`` environments."""

    def episode_start(self, env_index: int) -> None:
        """Env ``env_index`` has just started a new episode (clear warm starts etc.)."""

    def act(self, obs: np.ndarray, views: Sequence[Any] | None) -> np.ndarray:
        """Actions of shape (n_envs, act_dim), normalized to the env's action space ([-1, 1])."""


class PolicyController:
    """A trained Stable-Baselines3 policy, acting deterministically (the evaluation protocol).

    :param model: any SB3 algorithm or policy with ``predict(obs, deterministic=...)``.
    :param deterministic: use the mean action (default, as in the paper's evaluation).
    :param obs_normalizer: optional callable applied to observations first (e.g. a ``VecNormalize``'s
        ``normalize_obs``) when the policy was trained on normalized observations.
    """

    view = None

    def __init__(self, model: Any, deterministic: bool = True, obs_normalizer: Any = None) -> None:
        self.model = model
        self.deterministic = deterministic
        self.obs_normalizer = obs_normalizer

    def reset(self, n_envs: int) -> None:
        pass

    def episode_start(self, env_index: int) -> None:
        pass

    def act(self, obs: np.ndarray, views: Sequence[Any] | None = None) -> np.ndarray:
        if self.obs_normalizer is not None:
            obs = self.obs_normalizer(obs)
        action, _ = self.model.predict(obs, deterministic=self.deterministic)
        return np.asarray(action, dtype=np.float32)


class StraightAtGoalController:
    """The off-road task's no-learning baseline: steer at the goal, hold a fixed speed.

    Steering is proportional to the goal's bearing in the vehicle frame (read from the observation),
    saturating at the steering limit; the speed command is constant.

    :param speed_mps: the speed command (m/s), within ``[0, config.v_max]``.
    :param config: the off-road task's :class:`rtw.envs.offroad.config.OffroadConfig` (observation layout and
        limits); its default when ``None``.
    """

    view = None

    def __init__(self, speed_mps: float, config: Any = None) -> None:
        from rtw.envs.offroad.config import OffroadConfig

        self.cfg = config if config is not None else OffroadConfig()
        if not 0.0 <= speed_mps <= self.cfg.v_max:
            raise ValueError(f"speed_mps must be in [0, {self.cfg.v_max}], got {speed_mps}")
        self.speed_mps = float(speed_mps)

    def reset(self, n_envs: int) -> None:
        pass

    def episode_start(self, env_index: int) -> None:
        pass

    def act(self, obs: np.ndarray, views: Sequence[Any] | None = None) -> np.ndarray:
        obs = np.atleast_2d(obs)
        k = self.cfg.n_patch  # the goal (x, y) follows the elevation patches
        bearing = np.arctan2(obs[:, k + 1], obs[:, k])
        actions = np.empty((obs.shape[0], 2), dtype=np.float32)
        actions[:, 0] = np.clip(bearing / self.cfg.max_steer, -1.0, 1.0)
        actions[:, 1] = 2.0 * self.speed_mps / self.cfg.v_max - 1.0
        return actions
