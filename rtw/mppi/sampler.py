"""The MPPI sampler (Williams et al. 2017), batched in NumPy, and the per-env controller built on it.

:class:`MPPI` samples ``K`` perturbations ``eps ~ N(0, diag(sigma^2))`` of the nominal control
sequence ``U`` (horizon ``T``), rolls the batched dynamics out, scores every sample by its trajectory
cost plus the control cost ``lambda * sum_t U_t^T Sigma^-1 eps_t``, and moves ``U`` by the
softmin-weighted mean of the perturbations (temperature ``lambda``). The plan is warm-started by
shifting it one step after each command; an optional Savitzky-Golay or moving-average filter smooths
it. Noise comes from a seeded ``numpy.random.Generator``: same seed, same plans.

:class:`MPPIController` runs one :class:`MPPI` per environment as a :class:`rtw.evaluation.controllers.Controller`;
each task's module (:mod:`rtw.mppi.nav`, :mod:`rtw.mppi.offroad`) says how to build it from a planner view.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

Dynamics = Callable[[np.ndarray, np.ndarray], np.ndarray]
"""``dynamics(state (K, nx), control (K, nu)) -> next state (K, nx)``, one control period."""
TrajectoryCost = Callable[[np.ndarray, np.ndarray], np.ndarray]
"""``cost(states (K, T, nx), controls (K, T, nu)) -> (K,)``; ``states[:, t]`` follows ``controls[:, t]``."""


@dataclass
class MPPIConfig:
    """Sampling and update settings of :class:`MPPI`."""

    n_samples: int = 800
    """K, number of sampled control sequences per command."""
    horizon: int = 20
    """T, number of control periods planned ahead (20 x 0.1 s = 2.0 s, the paper's horizon)."""
    temperature: float = 0.1
    """lambda, softmin temperature in cost units; smaller follows the best samples more greedily."""
    noise_sigma: tuple[float, ...] = (0.2, 0.5)
    """Standard deviation of the control noise per input, in the inputs' own units."""
    control_cost_weight: float = 1.0
    """Scale of the information-theoretic control cost ``lambda U^T Sigma^-1 eps`` (1 = Williams et al.)."""
    smoothing: str = "none"
    """Filter applied to the updated plan along time: ``"none"``, ``"savgol"`` or ``"moving_average"``."""
    smoothing_window: int = 5
    """Window length of the smoothing filter in control periods (odd for ``"savgol"``)."""
    smoothing_polyorder: int = 2
    """Polynomial order of the Savitzky-Golay filter."""
    seed: int = 0
    """Seed of the noise generator."""
    dtype: str = "float32"
    """Floating type of the sampled controls, rollouts and trajectory costs: ``"float32"`` (the fast
    path: SIMD trigonometry, half the memory traffic, Box-Muller noise) or ``"float64"`` (NumPy's
    ziggurat normals). The plan and the softmin weights are float64 either way."""

    def __post_init__(self) -> None:
        self.noise_sigma = tuple(float(s) for s in self.noise_sigma)
        if self.n_samples < 1:
            raise ValueError(f"MPPIConfig.n_samples must be >= 1, got {self.n_samples}")
        if self.horizon < 1:
            raise ValueError(f"MPPIConfig.horizon must be >= 1, got {self.horizon}")
        if not self.temperature > 0:
            raise ValueError(f"MPPIConfig.temperature must be > 0, got {self.temperature}")
        if not self.noise_sigma or not all(s > 0 for s in self.noise_sigma):
            raise ValueError(f"MPPIConfig.noise_sigma must be positive per input, got {self.noise_sigma}")
        if self.control_cost_weight < 0:
            raise ValueError(f"MPPIConfig.control_cost_weight must be >= 0, got {self.control_cost_weight}")
        if self.dtype not in ("float32", "float64"):
            raise ValueError(f"MPPIConfig.dtype must be 'float32' or 'float64', got {self.dtype!r}")
        if self.smoothing not in ("none", "savgol", "moving_average"):
            raise ValueError(
                f"MPPIConfig.smoothing must be 'none', 'savgol' or 'moving_average', got {self.smoothing!r}"
            )
        if self.smoothing != "none" and self.smoothing_window < 2:
            raise ValueError(f"MPPIConfig.smoothing_window must be >= 2, got {self.smoothing_window}")
        if self.smoothing == "savgol":
            if self.smoothing_window % 2 == 0 or self.smoothing_window > self.horizon:
                raise ValueError(
                    "MPPIConfig.smoothing_window must be odd and <= horizon for 'savgol', "
                    f"got {self.smoothing_window} (horizon {self.horizon})"
                )
            if not 0 <= self.smoothing_polyorder < self.smoothing_window:
                raise ValueError(
                    f"MPPIConfig.smoothing_polyorder must be in [0, window), got {self.smoothing_polyorder}"
                )


class MPPI:
    """Information-theoretic MPPI over batched NumPy dynamics and trajectory cost.

    :param dynamics: ``dynamics(state (K, nx), control (K, nu)) -> (K, nx)``, one control period.
    :param cost: ``cost(states (K, T, nx), controls (K, T, nu)) -> (K,)``, the trajectory cost of each
        sample; ``states[:, t]`` is the state after applying ``controls[:, t]``.
    :param u_min: lower input bounds, shape (nu,), in the inputs' units.
    :param u_max: upper input bounds, shape (nu,).
    :param config: sampling settings (defaults: K = 800, T = 20, lambda = 0.1, sigma = [0.2, 0.5]).
    :param u_init: control that fills the plan at reset and the tail after each shift (default: the
        middle of the bounds).
    :param rollout: optional ``rollout(state (nx,), controls (K, T, nu)) -> states (K, T, nx)`` computing
        the same trajectories as stepping ``dynamics`` T times, but at once (e.g. in closed form).

    Sampled controls reach ``dynamics``, ``rollout`` and ``cost`` in ``config.dtype`` and, for speed,
    laid out component-major: ``controls[..., i]`` is a contiguous (K, T) array (the (K, T, nu) array is
    a transposed view); the built-in step-loop rollout returns states laid out the same way.
    """

    def __init__(
        self,
        dynamics: Dynamics,
        cost: TrajectoryCost,
        u_min: Sequence[float],
        u_max: Sequence[float],
        config: MPPIConfig | None = None,
        u_init: Sequence[float] | None = None,
        rollout: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
    ) -> None:
        self.config = config if config is not None else MPPIConfig()
        self.dynamics = dynamics
        self._rollout = rollout
        self.cost = cost
        self.u_min = np.asarray(u_min, dtype=np.float64).reshape(-1)
        self.u_max = np.asarray(u_max, dtype=np.float64).reshape(-1)
        self.nu = self.u_min.size
        if self.u_max.size != self.nu:
            raise ValueError(f"u_min has {self.nu} inputs but u_max has {self.u_max.size}")
        if not np.all(self.u_max > self.u_min):
            raise ValueError(f"every u_max must exceed u_min, got u_min={self.u_min}, u_max={self.u_max}")
        self.sigma = np.asarray(self.config.noise_sigma, dtype=np.float64)
        if self.sigma.size != self.nu:
            raise ValueError(f"noise_sigma has {self.sigma.size} entries for {self.nu} inputs")
        u0 = 0.5 * (self.u_min + self.u_max) if u_init is None else np.asarray(u_init, dtype=np.float64)
        if u0.shape != (self.nu,):
            raise ValueError(f"u_init must have shape ({self.nu},), got {u0.shape}")
        self.u_init = np.clip(u0, self.u_min, self.u_max)
        self.dtype = np.dtype(self.config.dtype)
        self._lo = self.u_min.astype(self.dtype)[:, None, None]  # (nu, 1, 1) for component-major arrays
        self._hi = self.u_max.astype(self.dtype)[:, None, None]
        self._sig = self.sigma.astype(self.dtype)[:, None, None]
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        """Clear the warm start (plan = ``u_init``) and reseed the noise (``config.seed`` by default)."""
        self.rng = np.random.default_rng(self.config.seed if seed is None else seed)
        self.plan = np.tile(self.u_init, (self.config.horizon, 1))
        self.last_costs: np.ndarray | None = None
        self.last_weights: np.ndarray | None = None
        self.last_states: np.ndarray | None = None
        self.last_command: np.ndarray | None = None

    def rollout(self, state: np.ndarray, controls: np.ndarray) -> np.ndarray:
        """States (K, T, nx) reached from ``state`` (nx,) under ``controls`` (K, T, nu)."""
        if self._rollout is not None:
            return self._rollout(state, controls)
        k, horizon, _ = controls.shape
        dtype = controls.dtype if controls.dtype in (np.float32, np.float64) else np.dtype(np.float64)
        x = np.broadcast_to(np.asarray(state, dtype=dtype), (k, state.shape[-1]))
        states = np.empty((x.shape[-1], k, horizon), dtype).transpose(1, 2, 0)  # component-major
        for t in range(horizon):
            x = self.dynamics(x, controls[:, t])
            states[:, t] = x
        return states

    def _standard_normal(self, shape: tuple[int, ...]) -> np.ndarray:
        """Standard normal samples of ``shape`` in ``config.dtype`` from the seeded generator."""
        if self.dtype == np.float64:
            return self.rng.standard_normal(shape)
        n = int(np.prod(shape))
        m = (n + 1) // 2
        u = self.rng.random((2, m), dtype=np.float32)  # Box-Muller: twice as fast as float32 ziggurat
        r = np.sqrt(-2.0 * np.log1p(-u[0]))  # 1 - u in (0, 1]: finite log
        a = np.float32(2.0 * np.pi) * u[1]
        z = np.empty((2, m), np.float32)
        np.multiply(r, np.cos(a), out=z[0])
        np.multiply(r, np.sin(a), out=z[1])
        return z.reshape(-1)[:n].reshape(shape)

    def optimize(self, state: np.ndarray) -> np.ndarray:
        """One MPPI update of the plan from ``state`` (nx,); returns the new plan (T, nu), not shifted."""
        cfg = self.config
        state = np.asarray(state, dtype=np.float64).reshape(-1)
        if not np.all(np.isfinite(state)):
            raise ValueError(f"MPPI state must be finite, got {state}")
        k, horizon, nu = cfg.n_samples, cfg.horizon, self.nu
        # component-major (nu, K, T): every input's samples are one contiguous (K, T) block
        noise = self._standard_normal((nu, k, horizon))
        noise *= self._sig
        plan_t = self.plan.T.astype(self.dtype)[:, None, :]  # (nu, 1, T)
        controls = noise + plan_t
        np.maximum(controls, self._lo, out=controls)  # (np.clip is slower)
        np.minimum(controls, self._hi, out=controls)
        np.subtract(controls, plan_t, out=noise)  # the bounded perturbation is the one that was applied
        states = self.rollout(state, controls.transpose(1, 2, 0))
        costs = np.asarray(self.cost(states, controls.transpose(1, 2, 0)), dtype=np.float64).reshape(k)
        if cfg.control_cost_weight > 0:
            gain = (cfg.control_cost_weight * cfg.temperature * self.plan / self.sigma**2).astype(self.dtype)
            for i in range(nu):  # lambda * sum_t U_t^T Sigma^-1 eps_t
                costs += noise[i] @ gain[:, i]
        costs = np.where(np.isfinite(costs), costs, np.inf)
        if not np.any(np.isfinite(costs)):
            raise FloatingPointError("MPPI: every sampled trajectory has a non-finite cost")
        weights = np.exp(-(costs - costs.min()) / cfg.temperature)
        weights /= weights.sum()
        w = weights.astype(self.dtype)
        step = np.stack([w @ noise[i] for i in range(nu)], axis=1)  # (T, nu)
        plan = np.clip(self._smooth(self.plan + step), self.u_min, self.u_max)
        self.plan = plan
        self.last_costs, self.last_weights, self.last_states = costs, weights, states
        return plan

    def command(self, state: np.ndarray) -> np.ndarray:
        """The control (nu,) to apply now from ``state``; the plan is then shifted one step (warm start)."""
        plan = self.optimize(state)
        u = plan[0].copy()
        self.last_command = u
        self.plan = np.concatenate([plan[1:], self.u_init[None]], axis=0)
        return u

    def _smooth(self, plan: np.ndarray) -> np.ndarray:
        cfg = self.config
        if cfg.smoothing == "none":
            return plan
        if cfg.smoothing == "savgol":
            from scipy.signal import savgol_filter

            return savgol_filter(plan, cfg.smoothing_window, cfg.smoothing_polyorder, axis=0, mode="nearest")
        w = min(cfg.smoothing_window, plan.shape[0])
        padded = np.concatenate([np.repeat(plan[:1], w // 2, 0), plan, np.repeat(plan[-1:], w - 1 - w // 2, 0)])
        csum = np.cumsum(np.concatenate([np.zeros((1, self.nu)), padded]), axis=0)
        return (csum[w:] - csum[:-w]) / w


class MPPIController:
    """Shared machinery: one :class:`MPPI` per env index, built from that env's planner view at the
    first step of each episode, warm start cleared by :meth:`episode_start`."""

    view = "planner_view"

    def __init__(self, config: MPPIConfig, seed: int) -> None:
        self.config = config
        self.seed = int(seed)
        self._planners: list[MPPI | None] = []
        self._episodes: list[int] = []

    def reset(self, n_envs: int) -> None:
        if n_envs < 1:
            raise ValueError(f"n_envs must be >= 1, got {n_envs}")
        self._planners = [None] * n_envs
        self._episodes = [0] * n_envs

    def episode_start(self, env_index: int) -> None:
        if not 0 <= env_index < len(self._planners):
            raise IndexError(f"env_index {env_index} out of range for {len(self._planners)} envs; call reset")
        self._planners[env_index] = None
        self._episodes[env_index] += 1

    def act(self, obs: np.ndarray, views: Sequence[Any] | None) -> np.ndarray:
        if views is None:
            raise ValueError(
                f"{type(self).__name__} needs the envs' {self.view.removesuffix('_view')} views ({self.view})"
            )
        views = list(views)
        if len(self._planners) != len(views):
            self.reset(len(views))
        actions = np.empty((len(views), 2), dtype=np.float32)
        for i, view in enumerate(views):
            if self._planners[i] is None:
                seed = np.random.SeedSequence([self.seed, i, self._episodes[i]]).generate_state(1)[0]
                self._planners[i] = self._build(view, replace(self.config, seed=int(seed)))
            planner = self._planners[i]
            self._update(planner, view)
            u = planner.command(self._state(view))
            actions[i] = np.clip(self._normalize(u, view), -1.0, 1.0)
        return actions

    def _update(self, planner: MPPI, view: Any) -> None:
        """Hook run before each command (e.g. to refresh per-step quantities of the cost)."""

    def _build(self, view: Any, config: MPPIConfig) -> MPPI:
        raise NotImplementedError

    def _state(self, view: Any) -> np.ndarray:
        raise NotImplementedError

    def _normalize(self, u: np.ndarray, view: Any) -> np.ndarray:
        raise NotImplementedError
