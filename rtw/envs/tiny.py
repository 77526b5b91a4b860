"""A tiny task whose best auxiliary weights are known, for tests and notebooks (seconds to train).

A point drives along a 1-D corridor from ``x = 0`` towards a goal at ``x = L``, with the goal
distance ``L ~ U(length_min_m, length_max_m)`` drawn per episode and observed. Action ``a in [-1, 1]``
moves the point by ``a * max_step_m`` metres per step.

- primary ``goal``: ``+goal_bonus`` when ``x >= L`` (episode ends, success); timeout after
  ``max_steps`` steps;
- auxiliary ``progress`` (helpful): ``+progress_coef`` per metre gained towards the goal;
- auxiliary ``lure`` (harmful): ``-lure_coef * a^2`` per step, an effort penalty that lures the
  student into driving slowly.

Per step the weighted reward ``w_p * progress_coef * a * max_step_m - w_l * lure_coef * a^2`` is
maximised by the speed ``a* = w_p * progress_coef * max_step_m / (2 * w_l * lure_coef)``: the more the
lure weighs, the slower the student drives, and the fewer episodes reach their goal in time. Success
therefore falls smoothly as ``w_lure`` grows and rises with ``w_progress``: the best weights are
progress high and lure low, and a working teacher must drive the lure weight below the progress one.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvStepReturn

from rtw.checks import check_fields
from rtw.method.rewards import RewardSpec

REWARD_SPEC = RewardSpec("goal", ("progress", "lure"))
METRICS = ("success", "time_s", "dist_to_goal_m", "instance")
EVAL_INSTANCES = 32
RENAMED = {
    "length_min": "length_min_m",
    "length_max": "length_max_m",
    "max_step": "max_step_m",
    "dt": "control_dt",
    "start_noise": "start_noise_m",
}
"""Former :class:`TinyConfig` field names -> their names now (rejected with a message naming the new one)."""
REFERENCE_RUN = {
    "total_timesteps": 100_000,
    "student": {
        "n_envs": 16,
        "n_steps": 32,
        "batch_size": 128,
        "n_epochs": 4,
        "net_arch": [32, 32],
        "learning_rate": 1e-3,
    },
    "teacher": {"n_steps": 5, "reward": "primary_per_episode", "reward_scale": 0.1, "learning_rate": 1e-3},
    "eval": {"every_iterations": 0, "final_instances": 16, "max_envs": 16},
    "checkpoint_every": 1000,
}
"""The tiny task's reference RTW run (:class:`rtw.runs.config.RunConfig` fields): a student that learns the
task in 100 k steps and a teacher (reward scale 1 / goal bonus) that learns the known best weights, low on
the lure and high on progress (``tests/test_training.py``; ``benchmarks/teacher_variants.py`` varies its
teacher)."""


@dataclass
class TinyConfig:
    """Parameters of the tiny corridor task (time in steps of ``control_dt`` seconds)."""

    length_min_m: float = 6.0
    """Shortest goal distance (m)."""
    length_max_m: float = 19.0
    """Longest goal distance (m)."""
    max_step_m: float = 0.5
    """Displacement per step at full action (m)."""
    max_steps: int = 40
    """Episode length limit (steps); a timeout truncates."""
    control_dt: float = 0.1
    """Duration of one step (s), for the ``time_s`` metric."""
    goal_bonus: float = 10.0
    """Primary reward on reaching the goal."""
    progress_coef: float = 1.0
    """Auxiliary reward per metre gained towards the goal."""
    lure_coef: float = 1.0
    """Effort penalty per step at full action (``-lure_coef * a^2``)."""
    start_noise_m: float = 0.2
    """Uniform noise on the start position (m)."""

    @classmethod
    def from_overrides(cls, base: TinyConfig | None = None, **overrides: Any) -> TinyConfig:
        """``base`` (default config) with fields replaced; unknown names raise ``TypeError`` naming them."""
        check_fields(cls, overrides, renamed=RENAMED)
        return dataclasses.replace(base or cls(), **overrides)


class TinyVecEnv(VecEnv):
    """``n_envs`` corridors stepped together in NumPy; follows the ``reward_<term>`` convention.

    :param n_envs: number of corridors.
    :param seed: seed of the start-position noise.
    :param config: task parameters.
    """

    def __init__(self, n_envs: int, seed: int = 0, config: TinyConfig | None = None) -> None:
        self.config = config or TinyConfig()
        self.render_mode = None
        obs_space = gym.spaces.Box(0.0, 1.0, (3,), np.float32)
        act_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        super().__init__(n_envs, obs_space, act_space)
        self.rng = np.random.default_rng(seed)
        self.x = np.zeros(n_envs)
        self.t = np.zeros(n_envs, dtype=np.int64)
        self.length = np.zeros(n_envs)
        self.episode = np.zeros(n_envs, dtype=np.int64)
        self._actions = np.zeros((n_envs, 1))

    def _obs(self) -> np.ndarray:
        c = self.config
        cols = [np.clip(self.x / c.length_max_m, 0, 1), self.t / c.max_steps, self.length / c.length_max_m]
        return np.stack(cols, axis=1).astype(np.float32)

    def _start(self, idx: np.ndarray) -> None:
        self.x[idx] = self.rng.uniform(0.0, self.config.start_noise_m, size=len(idx))
        self.t[idx] = 0
        self.length[idx] = self.rng.uniform(self.config.length_min_m, self.config.length_max_m, size=len(idx))

    def reset(self) -> np.ndarray:
        self._start(np.arange(self.num_envs))
        return self._obs()

    def step_async(self, actions: np.ndarray) -> None:
        a = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, 1)
        bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
        if bad.size:
            raise ValueError(f"NaN or inf action for env {int(bad[0])}: {a[bad[0]].tolist()}")
        self._actions = np.clip(a, -1.0, 1.0)

    def step_wait(self) -> VecEnvStepReturn:
        c = self.config
        x_old = self.x.copy()
        a = self._actions[:, 0]
        self.x = np.clip(self.x + a * c.max_step_m, 0.0, None)
        self.t += 1
        at_goal = self.x >= self.length
        timeout = (self.t >= c.max_steps) & ~at_goal
        goal = np.where(at_goal, c.goal_bonus, 0.0)
        progress = c.progress_coef * (np.minimum(self.x, self.length) - np.minimum(x_old, self.length))
        lure = -c.lure_coef * a**2
        rewards = (goal + progress + lure).astype(np.float32)
        dones = at_goal | timeout
        obs = self._obs()
        infos: list[dict[str, Any]] = [
            {"reward_goal": goal[i], "reward_progress": progress[i], "reward_lure": lure[i]}
            for i in range(self.num_envs)
        ]
        done_idx = np.flatnonzero(dones)
        for i in done_idx:
            info = infos[i]
            info["terminal_observation"] = obs[i].copy()
            info["TimeLimit.truncated"] = bool(timeout[i])
            info["is_success"] = bool(at_goal[i])
            info["metrics"] = {
                "success": float(at_goal[i]),
                "time_s": float(self.t[i] * c.control_dt),
                "dist_to_goal_m": float(max(self.length[i] - self.x[i], 0.0)),
                "instance": float(self.episode[i]),
            }
        if done_idx.size:
            self.episode[done_idx] += 1
            self._start(done_idx)
            obs[done_idx] = self._obs()[done_idx]
        return obs, rewards, dones, infos

    def state_dict(self) -> dict[str, Any]:
        """The full simulator state, for exact resume."""
        return {
            "rng": self.rng.bit_generator.state,
            "x": self.x.copy(),
            "t": self.t.copy(),
            "length": self.length.copy(),
            "episode": self.episode.copy(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.rng.bit_generator.state = state["rng"]
        self.x, self.t = state["x"].copy(), state["t"].copy()
        self.length, self.episode = state["length"].copy(), state["episode"].copy()

    # --- VecEnv plumbing ---------------------------------------------------------------------------
    def close(self) -> None:
        pass

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        return [indices] if isinstance(indices, int) else list(indices)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self, attr_name) for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        return [getattr(self, method_name)(*method_args, **method_kwargs) for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def seed(self, seed: int | None = None) -> Sequence[None]:
        self.rng = np.random.default_rng(seed)
        return [None] * self.num_envs


def make_vec(
    n_envs: int, seed: int, split: str = "train", instances: Sequence[int] | None = None, **overrides: Any
) -> TinyVecEnv:
    """The tiny task as a ``VecEnv``; ``overrides`` are :class:`TinyConfig` fields.

    The corridor is the same for every instance, so ``split`` and ``instances`` only offset the seed.
    """
    offset = 1_000_000 if split == "eval" else 0
    return TinyVecEnv(n_envs, seed + offset, TinyConfig.from_overrides(None, **overrides))


class TinyCorridorEnv(gym.Env):
    """The tiny corridor task as one ``gymnasium.Env``.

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
        if split not in ("train", "eval"):
            raise ValueError(f"unknown split {split!r}; use 'train' or 'eval'")
        self._split, self._overrides = split, overrides
        self._venv = make_vec(1, seed=0, split=split, **overrides)  # validates the overrides
        self.observation_space = self._venv.observation_space
        self.action_space = self._venv.action_space
        self.render_mode = render_mode
        self._started = False

    @property
    def config(self) -> Any:
        """The task's :class:`rtw.envs.tiny.TinyConfig`."""
        return self._venv.config

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        if seed is not None or not self._started:
            s = seed if seed is not None else int(self.np_random.integers(2**31))
            self._venv = make_vec(1, seed=s, split=self._split, **self._overrides)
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
