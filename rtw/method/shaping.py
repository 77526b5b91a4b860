"""Rebuild each step's reward from the reported terms with the weights RTW currently holds."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from rtw.method.rewards import RewardSpec


@dataclass(frozen=True)
class IterationStats:
    """What the student did during one rollout (one iteration of Algorithm 1).

    Term means are per environment step, unweighted (the raw ``reward_<term>`` values), so they are
    comparable across iterations whatever the weights were.

    :param primary_mean: mean primary reward per step.
    :param aux_means: mean of each auxiliary term per step, shape (K,).
    :param n_steps: environment steps in the rollout (all envs together).
    :param n_episodes: episodes that ended during the rollout.
    :param success_rate: fraction of those episodes with ``info["is_success"]``; NaN if none ended.
    :param primary_per_episode: total primary reward divided by ``n_episodes``; NaN if none ended.
    :param expert_return_mean: mean expert-weighted episode return of the ended episodes; NaN if none.
    """

    primary_mean: float
    aux_means: np.ndarray
    n_steps: int
    n_episodes: int
    success_rate: float
    primary_per_episode: float
    expert_return_mean: float


class RewardWeighting(VecEnvWrapper):
    """Replace the env's reward by ``p + sum_k w_k r_k`` at step time, from the terms in ``info``.

    The shaped reward is what PPO's rollout buffer stores, so advantages see the current weights.
    Put ``VecMonitor`` *inside* this wrapper: the monitor then records the env's own (expert-weighted)
    return, comparable across methods, while the learner sees the shaped one.

    The wrapper accumulates per-iteration sums of every term and the outcomes of ended episodes;
    :meth:`pop_stats` returns them as :class:`IterationStats` and starts a new iteration.

    :param venv: the vectorized env; its ``info`` dicts must carry ``reward_<term>`` for every term.
    :param spec: which terms are primary and auxiliary (and the key map for other conventions).
    :param weights: initial auxiliary weights, shape (K,); defaults to the spec's expert weights.
    """

    def __init__(self, venv: VecEnv, spec: RewardSpec, weights: np.ndarray | None = None) -> None:
        super().__init__(venv)
        self.spec = spec
        self.weights = spec.validate_weights(spec.expert_weights if weights is None else weights)
        self._reset_accumulators()

    def set_weights(self, weights: np.ndarray) -> None:
        """Use ``weights`` (shape (K,), in [0, 1]) for every following step."""
        self.weights = self.spec.validate_weights(weights)

    def _reset_accumulators(self) -> None:
        self._term_sums = np.zeros(1 + self.spec.n_aux)
        self._n_steps = 0
        self._n_episodes = 0
        self._n_successes = 0
        self._return_sum = 0.0
        self._n_returns = 0

    def reset(self) -> np.ndarray:
        return self.venv.reset()

    def step_wait(self) -> VecEnvStepReturn:
        obs, _, dones, infos = self.venv.step_wait()
        terms = self.spec.terms_from_infos(infos)
        rewards = (terms[:, 0] + terms[:, 1:] @ self.weights).astype(np.float32)
        self._term_sums += terms.sum(axis=0)
        self._n_steps += len(infos)
        for i in np.flatnonzero(dones):
            info = infos[i]
            self._n_episodes += 1
            self._n_successes += bool(info.get("is_success", False))
            if "episode" in info:
                self._return_sum += float(info["episode"]["r"])
                self._n_returns += 1
        return obs, rewards, dones, infos

    def pop_stats(self) -> IterationStats:
        """Statistics since the last call, then start accumulating a new iteration."""
        n = max(self._n_steps, 1)
        means = self._term_sums / n
        eps = self._n_episodes
        stats = IterationStats(
            primary_mean=float(means[0]),
            aux_means=means[1:].copy(),
            n_steps=self._n_steps,
            n_episodes=eps,
            success_rate=self._n_successes / eps if eps else float("nan"),
            primary_per_episode=float(self._term_sums[0] / eps) if eps else float("nan"),
            expert_return_mean=self._return_sum / self._n_returns if self._n_returns else float("nan"),
        )
        self._reset_accumulators()
        return stats
