"""The student of a run: its env and its PPO.

The env is the task's, ``VecMonitor`` inside the reward weighting, ``VecNormalize`` outside it when
asked. Its evaluation during and after training is :mod:`rtw.evaluation.student`.
"""

from __future__ import annotations

from contextlib import nullcontext

from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnv, VecMonitor, VecNormalize

from rtw import envs
from rtw.method.ppo import make_ppo
from rtw.method.shaping import RewardWeighting
from rtw.runs import interrupt
from rtw.runs.config import RunConfig


def make_student_env(cfg: RunConfig) -> tuple[VecEnv, RewardWeighting, VecEnv]:
    """``(outer, weighting, raw)``: the raw task env, ``VecMonitor`` inside the weighting wrapper,
    and ``VecNormalize`` outside it if ``normalize_reward`` or ``normalize_obs``."""
    extra = {"vec": cfg.student.vec} if cfg.task == "offroad" else {}
    # env processes (vec="subproc") leave Ctrl-C to the run, which stops them (rtw.runs.interrupt)
    with interrupt.children_ignore_signals() if cfg.student.vec == "subproc" else nullcontext():
        raw = envs.make(cfg.task, cfg.student.n_envs, cfg.seed, split="train", **cfg.env, **extra)
    weighting = RewardWeighting(VecMonitor(raw), envs.reward_spec(cfg.task))
    outer: VecEnv = weighting
    if cfg.student.normalize_reward or cfg.student.normalize_obs:
        outer = VecNormalize(
            weighting,
            norm_obs=cfg.student.normalize_obs,
            norm_reward=cfg.student.normalize_reward,
            gamma=cfg.student.gamma,
            clip_reward=cfg.student.clip_reward,
        )
    return outer, weighting, raw


def make_student(cfg: RunConfig, env: VecEnv) -> PPO:
    """The student's untrained PPO (Table I, "Student") on ``env``, seeded with the run's seed."""
    s = cfg.student
    return make_ppo(env, s, seed=cfg.seed, vf_coef=s.vf_coef, max_grad_norm=s.max_grad_norm)
