"""A simulation proxy for the paper's physical experiment (Table III) — **not** a physical result.

The paper deployed ER, RR and RTW policies on a 1/10-scale Verti-4-Wheeler on a rock testbed
(5 trials each). We cannot. Instead each trained off-road policy drives ``n_trials`` times on
harder terrains it never saw (eval-split instances far beyond the held-out set, at a higher
difficulty) under domain randomisation drawn per trial: body mass, wheel friction, motor strength,
sensor noise on the observation and actuation latency. Everything that shows these numbers must
call them a simulation proxy.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv

from rtw.evaluation.controllers import Controller
from rtw.evaluation.protocol import run_episodes, summarize

if TYPE_CHECKING:
    from rtw.envs.offroad.view import OffroadPlannerView


@dataclass
class ProxyConfig:
    """The proxy experiment: unseen harder terrain and per-trial domain randomisation."""

    n_trials: int = 5
    """Trials per policy (the paper: 5)."""
    difficulty: float = 1.3
    """Terrain difficulty of the proxy's rock garden (training default 1.0)."""
    first_instance: int = 5000
    """First eval-split terrain index used (far past the 30 held-out ones: unseen)."""
    mass_scale: tuple[float, float] = (0.8, 1.25)
    """Uniform range of the factor on the chassis mass."""
    friction_scale: tuple[float, float] = (0.7, 1.1)
    """Uniform range of the factor on the tyre-terrain friction (set on the wheels; the terrain keeps its own)."""
    motor_scale: tuple[float, float] = (0.75, 1.1)
    """Uniform range of the factor on the wheel motor torque limit."""
    obs_noise: float = 0.02
    """Std of Gaussian noise added to every observation entry (m on heights, rad on angles)."""
    latency_steps: tuple[int, int] = (0, 2)
    """Actuation latency in control steps (0.1 s each), uniform over this inclusive range."""
    seed: int = 0
    """Seed of the randomisation draws (the same draws for every policy)."""
    env: dict[str, Any] = field(default_factory=dict)
    """Further OffroadConfig overrides (e.g. those of the training profile)."""


class DomainRandomization(gym.Wrapper):
    """Per-episode physics randomisation, observation noise and action latency for ``OffroadEnv``.

    :param env: an :class:`rtw.envs.offroad.env.OffroadEnv`.
    :param config: ranges of the randomisation.
    :param rng: source of the draws.
    """

    def __init__(self, env: gym.Env, config: ProxyConfig, rng: np.random.Generator) -> None:
        super().__init__(env)
        self.config, self.rng = config, rng
        self._queue: list[np.ndarray] = []
        self.draw: dict[str, float] = {}
        self._base_cfg = env.unwrapped.cfg

    def _randomise(self) -> None:
        c, base, env = self.config, self._base_cfg, self.env.unwrapped
        u = self.rng.uniform
        self.draw = {
            "mass_scale": float(u(*c.mass_scale)),
            "friction_scale": float(u(*c.friction_scale)),
            "motor_scale": float(u(*c.motor_scale)),
            "latency_steps": int(self.rng.integers(c.latency_steps[0], c.latency_steps[1] + 1)),
        }
        # the terrain keeps the base friction: scaling it too (as before 2026-12-22) left it at the first
        # trial's draw, the heightfield being built once per env (docs/decisions.md, "Table III proxy")
        env.cfg = dataclasses.replace(base, wheel_torque_nm=base.wheel_torque_nm * self.draw["motor_scale"])
        env.set_dynamics(self.draw["mass_scale"], base.wheel_friction * self.draw["friction_scale"])

    def _noisy(self, obs: np.ndarray) -> np.ndarray:
        noise = self.rng.normal(0.0, self.config.obs_noise, size=obs.shape)
        return np.clip(obs + noise, self.observation_space.low, self.observation_space.high).astype(np.float32)

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        self._randomise()
        obs, info = self.env.reset(**kwargs)
        self._queue = [np.zeros(self.action_space.shape, np.float32)] * self.draw["latency_steps"]
        return self._noisy(obs), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self._queue.append(np.asarray(action, dtype=np.float32))
        obs, reward, terminated, truncated, info = self.env.step(self._queue.pop(0))
        if terminated or truncated:
            info = {**info, "metrics": {**info.get("metrics", {}), **self.draw}}
        return self._noisy(obs), reward, terminated, truncated, info

    def planner_view(self) -> OffroadPlannerView:
        return self.env.unwrapped.planner_view()


def make_proxy_env(config: ProxyConfig) -> DummyVecEnv:
    """One randomised off-road env playing the proxy's terrains in order, as a ``VecEnv``."""
    from rtw.envs.offroad.config import OffroadConfig
    from rtw.envs.offroad.env import OffroadEnv

    cfg = OffroadConfig.from_overrides(**{**config.env, "difficulty": config.difficulty})
    instances = list(range(config.first_instance, config.first_instance + config.n_trials))
    rng = np.random.default_rng(config.seed)
    return DummyVecEnv(
        [lambda: DomainRandomization(OffroadEnv(cfg, split="eval", instances=instances, seed=config.seed), config, rng)]
    )


TERRAIN_FRICTION = "base"
"""``eval.json``'s ``terrain_friction`` of a proxy run: the terrain keeps the base friction and each trial's draw
scales the tyre-terrain contact. Proxy results without it were measured before 2026-12-22, when the terrain
kept the first trial's draw for every later trial (:func:`friction_fixed`)."""


def friction_fixed(result: dict[str, Any]) -> bool:
    """Whether a proxy run's ``eval.json`` was measured with each trial's friction draw reaching the contact."""
    return result.get("terrain_friction") == TERRAIN_FRICTION


def run_proxy(controller: Controller, config: ProxyConfig | None = None) -> dict[str, Any]:
    """Drive ``controller`` through the proxy's trials; summary (Table III columns) and every trial."""
    config = config or ProxyConfig()
    venv = make_proxy_env(config)
    try:
        episodes = run_episodes(venv, controller, [config.n_trials])[0]
    finally:
        venv.close()
    return {
        "label": "simulation proxy of the physical experiment (Table III), not a physical result",
        "proxy": dataclasses.asdict(config),
        "terrain_friction": TERRAIN_FRICTION,
        "summary": summarize("offroad", episodes),
        "episodes": episodes,
    }
