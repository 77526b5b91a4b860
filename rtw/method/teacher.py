"""The RTW teacher (paper, section III-B): a PPO agent whose one step is one student iteration.

State ``s_t = (w, p, r)`` over the last ``H`` iterations: the weights used, the student's mean
primary reward per step and its mean auxiliary rewards per step (raw, unweighted). For H = 1 the
state has ``2K + 1`` entries (7 for navigation, 9 for off-road, Table I). Action: ``w in [0, 1]^K``.
Reward: the student's primary reward.

Choices the paper leaves open are explicit fields of :class:`TeacherConfig` (in :mod:`rtw.method.teacher_config`; see
``docs/decisions.md`` for why the defaults are what they are):

- ``w = clip((a + 1) / 2, 0, 1)`` with the policy's initial mean ``a ~ 0`` (``w ~ 0.5``;
  ``initial_weight`` moves it) and
  ``log_std_init = -1`` (``sigma_w ~ 0.18``; SB3's default 0 clips a third of the samples to 0 or 1).
- Teacher reward, ``reward``: ``"primary_per_step"`` (the paper's words: mean primary reward per
  step), ``"primary_per_episode"`` (total primary reward / episodes ended; with a goal bonus this is
  ``bonus * success rate``) or ``"success_rate"``; multiplied by the fixed ``reward_scale`` (no
  running normalisation, which drifts). An iteration in which no episode ended repeats the previous
  value.
- ``reward_lag = 1`` credits the weights ``w_t`` with the primary reward of iteration ``t + 1``:
  the rollout of iteration ``t`` is collected by a policy that has not yet been trained with ``w_t``,
  so its reward cannot depend on ``w_t``. ``reward_lag = 0`` is the literal reading of Algorithm 1.
- ``n_steps`` teacher transitions per PPO update (Table I "episodes per update"), one minibatch,
  advantage normalisation off (a 2–10 sample minibatch normalised to unit variance is a ranking of
  noise).

The teacher is driven by ask/tell through its policy and rollout buffer; it never calls ``learn()``.
"""

from __future__ import annotations

import copy
from collections import deque
from dataclasses import asdict
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import DummyVecEnv

from rtw.method.ppo import SpacesOnlyEnv, make_ppo
from rtw.method.shaping import IterationStats
from rtw.method.teacher_config import TEACHER_REWARDS, TeacherConfig
from rtw.method.weights import WeightSource

__all__ = ["TEACHER_REWARDS", "Teacher", "TeacherConfig", "action_to_weights", "teacher_drift"]


def action_to_weights(action: np.ndarray) -> np.ndarray:
    """Map the teacher's action in [-1, 1]^K to weights ``clip((a + 1) / 2, 0, 1)``."""
    return np.clip((np.asarray(action, dtype=np.float64) + 1.0) / 2.0, 0.0, 1.0)


class Teacher(WeightSource):
    """RTW's teacher: a Stable-Baselines3 PPO over the student's training iterations.

    :param n_aux: number of auxiliary terms K.
    :param config: teacher hyperparameters.
    :param seed: seed of the teacher's network initialisation.
    """

    def __init__(self, n_aux: int, config: TeacherConfig | None = None, seed: int = 0) -> None:
        super().__init__(n_aux)
        self.config = cfg = config or TeacherConfig()
        self.frame_size = 2 * n_aux + 1
        self.state_size = cfg.history * self.frame_size
        spaces = SpacesOnlyEnv(
            gym.spaces.Box(-10.0, 10.0, (self.state_size,), np.float32), gym.spaces.Box(-1.0, 1.0, (n_aux,), np.float32)
        )
        self.model = make_ppo(
            DummyVecEnv([lambda: spaces]),
            cfg,
            seed=seed,
            batch_size=cfg.batch_size or cfg.n_steps,
            normalize_advantage=cfg.normalize_advantage,
        )
        self.model.set_logger(configure(None, []))
        with th.no_grad():
            self.model.policy.action_net.bias.fill_(2.0 * cfg.initial_weight - 1.0)
        # initial history: weights at their initial mean, no reward yet
        self._w_offset = 0.5 if cfg.center_weights else 0.0
        first = np.concatenate([np.full(n_aux, cfg.initial_weight - self._w_offset), np.zeros(n_aux + 1)])
        self.frames: deque[np.ndarray] = deque([first] * cfg.history, maxlen=cfg.history)
        self.pending: dict[str, Any] | None = None  # transition waiting for its reward
        self.current: dict[str, Any] | None = None  # the decision not yet told its first iteration
        self.held: np.ndarray | None = None  # the weights of the running decision
        self.hold_left = 0  # iterations of the running decision still to be told
        self.pending_start_reward = 0.0  # the teacher reward at the pending decision's first iteration
        self.last_reward = 0.0
        self.n_updates = 0
        self.episode_step = 0
        self.episode_start = True
        self.last_train_stats: dict[str, float] = {}

    # --- state ----------------------------------------------------------------------------------
    def observation(self) -> np.ndarray:
        """The teacher's current state, shape (H * (2K + 1),), float32."""
        return np.clip(np.concatenate(self.frames), -10.0, 10.0).astype(np.float32)

    def teacher_reward(self, stats: IterationStats) -> float:
        """The teacher's reward for one iteration's statistics (see ``TeacherConfig.reward``)."""
        raw = {
            "primary_per_step": stats.primary_mean,
            "primary_per_episode": stats.primary_per_episode,
            "success_rate": stats.success_rate,
        }[self.config.reward]
        if np.isfinite(raw):
            self.last_reward = float(raw) * self.config.reward_scale
        return self.last_reward

    # --- ask / tell -----------------------------------------------------------------------------
    def ask(self) -> np.ndarray:
        if self.current is None and self.hold_left > 0:  # a told decision held for more iterations
            return self.held.copy()
        obs = self.observation()
        with th.no_grad():
            obs_t = th.as_tensor(obs[None], device=self.model.device)
            action, value, log_prob = self.model.policy(obs_t)
        action_np = action.cpu().numpy()[0]
        self.current = {
            "obs": obs,
            "action": action_np,
            "value": value,
            "log_prob": log_prob,
            "episode_start": self.episode_start,
        }
        self.episode_start = False
        self.held, self.hold_left = action_to_weights(action_np), self.config.hold_iterations
        return self.held.copy()

    def tell(self, stats: IterationStats) -> dict[str, float]:
        if self.hold_left <= 0:
            raise RuntimeError("Teacher.tell() called before ask()")
        if np.shape(stats.aux_means) != (self.n_aux,):
            raise ValueError(
                f"the teacher has {self.n_aux} auxiliary terms, got aux_means of shape {np.shape(stats.aux_means)}"
            )
        super().tell(stats)
        cfg = self.config
        reward = self.teacher_reward(stats)
        frame = np.concatenate([self.held, [stats.primary_mean], stats.aux_means]).astype(np.float64)
        frame[self.n_aux :] *= cfg.state_scale
        frame[: self.n_aux] -= self._w_offset
        self.frames.append(frame)
        self.hold_left -= 1
        if self.current is None:  # a later iteration of a held decision: no transition ends here
            return self._log_values(reward)
        self.episode_step += 1
        if cfg.episode_length is not None and self.episode_step >= cfg.episode_length:
            self.episode_step = 0
            self.episode_start = True
            self.frames.extend([self.frames[-1]] * cfg.history)
        # with lag 1 the reward of this iteration belongs to the previous iteration's weights, whose
        # successor state is the running iteration's (not the state after it)
        if cfg.reward_lag == 0:
            self._store(self.current, reward, self.observation(), self.episode_start)
        else:
            if self.pending is not None:
                credited = reward - self.pending_start_reward if cfg.hold_reward == "change" else reward
                self._store(self.pending, credited, self.current["obs"], self.current["episode_start"])
            self.pending, self.pending_start_reward = self.current, reward
        self.current = None
        return self._log_values(reward)

    def _store(self, transition: dict[str, Any], reward: float, next_obs: np.ndarray, next_start: bool) -> None:
        """Add one rewarded transition; a full buffer triggers an update that bootstraps from
        ``next_obs``, the transition's successor state (``next_start``: it begins a new episode)."""
        buf = self.model.rollout_buffer
        buf.add(
            transition["obs"][None],
            transition["action"][None],
            np.array([reward], dtype=np.float32),
            np.array([transition["episode_start"]]),
            transition["value"],
            transition["log_prob"],
        )
        if buf.full:
            self._update(next_obs, next_start)

    def _update(self, next_obs: np.ndarray, next_start: bool) -> None:
        """One PPO update of the teacher on its ``n_steps`` stored transitions; the last one's
        successor is ``next_obs`` (no bootstrap when ``next_start``: a new teacher episode)."""
        model, buf = self.model, self.model.rollout_buffer
        with th.no_grad():
            last_value = model.policy.predict_values(th.as_tensor(next_obs[None], device=model.device))
        buf.compute_returns_and_advantage(last_values=last_value, dones=np.array([next_start]))
        model._current_progress_remaining = 1.0
        model.train()
        buf.reset()
        self.n_updates += 1
        self.last_train_stats = {
            k.split("/")[-1]: float(v) for k, v in model.logger.name_to_value.items() if k.startswith("train/")
        }

    def _log_values(self, reward: float) -> dict[str, float]:
        policy = self.model.policy
        with th.no_grad():
            dist = policy.get_distribution(th.as_tensor(self.observation()[None], device=self.model.device))
            mean = action_to_weights(dist.distribution.mean.cpu().numpy()[0])
        out = {
            "reward": reward,
            "std": float(th.exp(policy.log_std.detach()).mean()),
            "n_updates": float(self.n_updates),
        }
        out.update({f"mean_w{k}": float(m) for k, m in enumerate(mean)})
        for key in ("value_loss", "policy_gradient_loss", "approx_kl", "explained_variance"):
            if key in self.last_train_stats:
                out[key] = self.last_train_stats[key]
        return out

    # --- checkpoint -----------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        buf = self.model.rollout_buffer
        buffer_state = {
            k: getattr(buf, k).copy()
            for k in ("observations", "actions", "rewards", "episode_starts", "values", "log_probs")
        }
        buffer_state.update(pos=buf.pos, full=buf.full)
        return copy.deepcopy(
            {
                **super().state_dict(),
                "config": asdict(self.config),
                "policy": self.model.policy.state_dict(),
                "optimizer": self.model.policy.optimizer.state_dict(),
                "buffer": buffer_state,
                "frames": list(self.frames),
                "pending": self.pending,
                "current": self.current,
                "last_reward": self.last_reward,
                "n_updates": self.n_updates,
                "model_n_updates": self.model._n_updates,
                "episode_step": self.episode_step,
                "episode_start": self.episode_start,
                "last_train_stats": self.last_train_stats,
                "held": self.held,
                "hold_left": self.hold_left,
                "pending_start_reward": self.pending_start_reward,
            }
        )

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        self.model.policy.load_state_dict(state["policy"])
        self.model.policy.optimizer.load_state_dict(state["optimizer"])
        buf = self.model.rollout_buffer
        for k, v in state["buffer"].items():
            setattr(buf, k, v.copy() if isinstance(v, np.ndarray) else v)
        self.frames = deque(state["frames"], maxlen=self.config.history)
        self.pending = copy.deepcopy(state["pending"])
        self.current = copy.deepcopy(state["current"])
        self.last_reward = state["last_reward"]
        self.n_updates = state["n_updates"]
        self.model._n_updates = state["model_n_updates"]
        self.episode_step = state["episode_step"]
        self.episode_start = state["episode_start"]
        self.last_train_stats = state["last_train_stats"]
        # checkpoints written before holds existed: taken at an iteration boundary, the next ask decides
        self.held = copy.deepcopy(state.get("held"))
        self.hold_left = state.get("hold_left", 0)
        self.pending_start_reward = state.get("pending_start_reward", 0.0)


def teacher_drift(
    n_aux: int = 3,
    seed: int = 0,
    decisions: int = 400,
    reward: str = "constant",
    hide_weights: bool = False,
    level: float = 0.7,
    noise: float = 0.036,
    **config: Any,
) -> np.ndarray:
    """Drift of the teacher's mean weights on a success rate that ignores them (a diagnostic).

    The success rate is ``level`` (``reward="constant"``) or rises 0.3 -> 0.9 (``"rising"``), plus
    Gaussian noise of std ``noise`` (the defaults: the nav success rate's); auxiliary means 0.1 ± 0.01.
    ``hide_weights`` sets the weight entries of every state to 0 (the critic cannot see them).
    ``config``: :class:`TeacherConfig` fields over Table I's nav teacher. Returns, per weight, the mean
    weight of the last tenth of decisions minus the first's.
    """
    if reward not in ("constant", "rising"):
        raise ValueError(f"reward must be 'constant' or 'rising', got {reward!r}")
    base = dict(n_steps=10, learning_rate=3e-4, n_epochs=10, gamma=0.9, reward="success_rate", reward_scale=1.0)
    teacher = Teacher(n_aux, TeacherConfig(**{**base, **config}), seed=seed)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 4242]))
    means = []
    for i in range(decisions):
        teacher.ask()
        if hide_weights and teacher.current is not None:  # a new decision (not a held one)
            teacher.current["obs"][:n_aux] = 0.0
        success = (level if reward == "constant" else 0.3 + 0.6 * i / decisions) + rng.normal(0, noise)
        aux = 0.1 + rng.normal(0, 0.01, n_aux)
        teacher.tell(IterationStats(0.0, aux, 100, 4, float(success), 0.0, 1.0))
        if hide_weights:
            teacher.frames[-1][:n_aux] = 0.0
        with th.no_grad():
            dist = teacher.model.policy.get_distribution(th.as_tensor(teacher.observation()[None]))
            means.append(action_to_weights(dist.distribution.mean.numpy()[0]))
    m = np.array(means)
    tenth = max(decisions // 10, 1)
    return m[-tenth:].mean(0) - m[:tenth].mean(0)
