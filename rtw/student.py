"""The student of a run: its env, its PPO, and its evaluation during and after training.

The env is the task's, ``VecMonitor`` inside the reward weighting, ``VecNormalize`` outside it when
asked; the evaluation is deterministic, on held-out instances (:mod:`rtw.episodes`).
"""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import nullcontext
from typing import Any

from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnv, VecMonitor, VecNormalize

from rtw import envs, interrupt
from rtw.checkpoints import obs_normalizer
from rtw.controllers import PolicyController
from rtw.episodes import eval_record, evaluate_controller, summarize
from rtw.ppo import make_ppo
from rtw.runconfig import RunConfig
from rtw.shaping import RewardWeighting


def make_student_env(cfg: RunConfig) -> tuple[VecEnv, RewardWeighting, VecEnv]:
    """``(outer, weighting, raw)``: the raw task env, ``VecMonitor`` inside the weighting wrapper,
    and ``VecNormalize`` outside it if ``normalize_reward`` or ``normalize_obs``."""
    extra = {"vec": cfg.student.vec} if cfg.task == "offroad" else {}
    # env processes (vec="subproc") leave Ctrl-C to the run, which stops them (rtw.interrupt)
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
    return make_ppo(
        env,
        seed=cfg.seed,
        net_arch=s.net_arch,
        log_std_init=s.log_std_init,
        learning_rate=s.learning_rate,
        n_steps=s.n_steps,
        batch_size=s.batch_size,
        n_epochs=s.n_epochs,
        gamma=s.gamma,
        gae_lambda=s.gae_lambda,
        clip_range=s.clip_range,
        ent_coef=s.ent_coef,
        vf_coef=s.vf_coef,
        max_grad_norm=s.max_grad_norm,
    )


class PeriodicEvaluator:
    """Deterministic evaluation of the student on the first held-out instances every few iterations.

    :param task: task name.
    :param every: period in iterations (the last iteration is always evaluated).
    :param instances: the held-out instances used.
    :param env_overrides: task config overrides (as in training).
    :param max_envs: parallel eval envs.
    """

    def __init__(
        self, task: str, every: int, instances: Sequence[int], env_overrides: dict[str, Any], max_envs: int
    ) -> None:
        self.task, self.every, self.instances = task, every, list(instances)
        self.env_overrides, self.max_envs = env_overrides, max_envs

    def due(self, iteration: int, n_iterations: int) -> bool:
        return iteration % self.every == 0 or iteration == n_iterations - 1

    def __call__(self, model: Any, env: VecEnv) -> dict[str, float]:
        """``eval_<metric>`` of the student ``model`` (normalised as the training env ``env`` does now)."""
        controller = PolicyController(model, obs_normalizer=obs_normalizer(env))
        episodes = evaluate_controller(self.task, controller, self.instances, self.env_overrides, self.max_envs)
        return {f"eval_{k}": v for k, v in summarize(self.task, episodes).items()}


def periodic_evaluator(cfg: RunConfig) -> PeriodicEvaluator | None:
    """The periodic evaluator of a run, or ``None`` if disabled."""
    e = cfg.eval
    if e.every_iterations <= 0 or e.periodic_instances <= 0:
        return None
    return PeriodicEvaluator(cfg.task, e.every_iterations, range(e.periodic_instances), cfg.env, e.max_envs)


def final_evaluation(cfg: RunConfig, policy: PolicyController) -> dict[str, Any]:
    """Final evaluation of a trained student on the full held-out set: what ``eval.json`` holds.

    :param policy: the student as a controller (:func:`rtw.checkpoints.load_policy`, or
        ``PolicyController(model, obs_normalizer(env))`` for a live run); ``policy.model`` is its PPO.
    """
    episodes = evaluate_controller(cfg.task, policy, range(cfg.eval.final_instances), cfg.env, cfg.eval.max_envs)
    return eval_record(cfg.task, cfg.method, cfg.seed, policy.model.num_timesteps, episodes)
