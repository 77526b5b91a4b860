"""Reward Training Wheels (RTW): a PPO teacher that sets auxiliary-reward weights for a PPO student.

The method lives in three small pieces: :mod:`rtw.method.rewards` (what the reward terms are),
:mod:`rtw.method.weights` / :mod:`rtw.method.teacher` (who picks the weights), and :mod:`rtw.method.shaping` /
:mod:`rtw.train.loop` (how the weights reach Stable-Baselines3). ``import rtw`` registers the tasks'
Gymnasium ids (``rtw/Navigation-v0``, ``rtw/Offroad-v0``, ``rtw/TinyCorridor-v0``).
"""

from rtw.envs import registration as _registration  # noqa: F401  (Gymnasium ids: rtw/Navigation-v0, ...)
from rtw.method.rewards import RewardSpec

__all__ = ["RewardSpec"]
__version__ = "0.1.0"
