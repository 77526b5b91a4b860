"""The one constructor of Stable-Baselines3 PPO in the package (the student and the teacher use it), and
the placeholder env that carries only spaces, for SB3 objects built without a real env."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnv
from torch import nn

PPO_FIELDS = ("learning_rate", "n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda", "clip_range", "ent_coef")
"""PPO's own arguments that both agents' configs hold under these names."""
ACTIVATION_FNS = {"tanh": nn.Tanh, "relu": nn.ReLU}
"""A student's ``activation`` (:data:`rtw.runs.config.ACTIVATIONS`) -> its torch class."""


def make_ppo(env: VecEnv, config: Any, *, seed: int, **overrides: Any) -> PPO:
    """SB3 ``PPO("MlpPolicy")`` on CPU, silent, whose policy and value networks both have the hidden
    layers ``config.net_arch`` and whose Gaussian policy starts at ``config.log_std_init``; a config with
    ``activation`` and ``ortho_init`` (the student's) sets those too, else SB3's defaults (Tanh, orthogonal).

    :param config: the agent's config (:class:`rtw.runs.config.StudentConfig` or
        :class:`rtw.method.teacher_config.TeacherConfig`): its :data:`PPO_FIELDS` are passed to PPO.
    :param overrides: PPO arguments that replace or add to those (``vf_coef``, ``normalize_advantage``, ...).
    """
    hyperparameters = {k: getattr(config, k) for k in PPO_FIELDS} | overrides
    policy_kwargs = {
        "net_arch": {"pi": list(config.net_arch), "vf": list(config.net_arch)},
        "log_std_init": config.log_std_init,
    }
    if getattr(config, "activation", "tanh") != "tanh":  # SB3's defaults are left unsaid: old runs' zips unchanged
        policy_kwargs["activation_fn"] = ACTIVATION_FNS[config.activation]
    if not getattr(config, "ortho_init", True):
        policy_kwargs["ortho_init"] = False
    return PPO("MlpPolicy", env, policy_kwargs=policy_kwargs, seed=seed, device="cpu", verbose=0, **hyperparameters)


class SpacesOnlyEnv(gym.Env):
    """An env that only has spaces: what SB3 needs to build a PPO or a ``VecNormalize`` that is never
    stepped (the teacher's PPO, a student's normalisation saved offline)."""

    def __init__(self, observation_space: gym.Space, action_space: gym.Space) -> None:
        self.observation_space, self.action_space = observation_space, action_space

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple:  # pragma: no cover
        raise RuntimeError("a spaces-only env is not meant to be stepped")

    def step(self, action: np.ndarray) -> tuple:  # pragma: no cover
        raise RuntimeError("a spaces-only env is not meant to be stepped")
