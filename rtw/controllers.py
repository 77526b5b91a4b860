"""One interface for everything that drives a robot in evaluation: trained RL policies and planners.

A :class:`Controller` maps a batch of observations (and, for planners, the envs' privileged
planner views) to a batch of normalized actions in the env's action space. The evaluation protocol
(:mod:`rtw.evaluate`) calls every controller the same way on the same held-out instances.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Controller(Protocol):
    """Drives ``n_envs`` environments at once.

    ``needs_planner_view`` tells the evaluator to pass ``venv.env_method("planner_view")`` (a list
    with one view per env) to :meth:`act`; RL policies leave it ``False`` and get ``views=None``.
    """

    needs_planner_view: bool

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

    needs_planner_view = False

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
