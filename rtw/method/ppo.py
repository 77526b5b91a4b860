"""The one constructor of Stable-Baselines3 PPO in the package (the student and the teacher use it)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnv


def make_ppo(
    env: VecEnv, *, seed: int, net_arch: Sequence[int] = (64, 64), log_std_init: float = 0.0, **hyperparameters: Any
) -> PPO:
    """SB3 ``PPO("MlpPolicy")`` on CPU, silent, whose policy and value networks both have the hidden
    layers ``net_arch``; ``hyperparameters`` are PPO's own arguments (``learning_rate``, ``n_steps``, ...).

    :param log_std_init: initial log standard deviation of the Gaussian policy.
    """
    policy_kwargs = {"net_arch": {"pi": list(net_arch), "vf": list(net_arch)}, "log_std_init": log_std_init}
    return PPO("MlpPolicy", env, policy_kwargs=policy_kwargs, seed=seed, device="cpu", verbose=0, **hyperparameters)
