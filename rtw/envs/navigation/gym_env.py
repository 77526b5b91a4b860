"""One navigation robot as a ``gymnasium.Env``, on the public interface of :class:`NavigationVecEnv`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from rtw.envs.navigation.config import REWARD_SPEC, NavConfig
from rtw.envs.navigation.vec_env import NavigationVecEnv
from rtw.envs.navigation.view import NavPlannerView


class NavigationEnv(gym.Env):
    """A single navigation robot as a ``gymnasium.Env`` (a one-env :class:`NavigationVecEnv` inside).

    ``reset(seed=...)`` reseeds the map stream; episodes end with ``terminated`` (goal or collision) or
    ``truncated`` (timeout). ``info`` carries the same ``reward_<term>`` and end-of-episode entries
    (``is_success``, ``metrics``) as the vector env's. The vector env starts the next episode as soon as
    one ends; ``reset()`` then returns that episode's first observation.

    :param split: ``"train"`` or ``"eval"`` map stream.
    :param instances: fixed map indices, played in turn; ``None`` draws from the seeded stream.
    :param render_mode: ``"rgb_array"`` or ``None``.
    :param overrides: :class:`NavConfig` fields.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        split: str = "train",
        instances: Sequence[int] | None = None,
        render_mode: str | None = None,
        **overrides: Any,
    ) -> None:
        self._venv = NavigationVecEnv(1, seed=0, split=split, instances=instances, **overrides)
        self.observation_space = self._venv.observation_space
        self.action_space = self._venv.action_space
        self.render_mode = render_mode
        self._started = False
        self._next_obs: np.ndarray | None = None  # first observation of the episode the vec env started

    @property
    def cfg(self) -> NavConfig:
        return self._venv.cfg

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        v = self._venv
        if seed is not None or not self._started:
            v.seed(seed if seed is not None else int(self.np_random.integers(2**31)))
            obs = v.reset()[0]
        elif self._next_obs is not None:
            obs = self._next_obs
        else:
            obs = v.restart([0])[0]
        self._started, self._next_obs = True, None
        return obs, {"instance": int(v.instance[0])}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        obs, _, done, infos = self._venv.step(np.asarray(action, dtype=np.float64).reshape(1, 2))
        info = infos[0]
        reward = sum(info[f"reward_{t}"] for t in REWARD_SPEC.terms)  # the ER sum, in float64
        if not done[0]:
            return obs[0], reward, False, False, info
        self._next_obs = obs[0]
        truncated = info.pop("TimeLimit.truncated")
        return info.pop("terminal_observation"), reward, not truncated, truncated, info

    def render(self) -> np.ndarray:
        return self._venv.render_rgb(0)

    def planner_view(self) -> NavPlannerView:
        return self._venv.planner_view(0)
