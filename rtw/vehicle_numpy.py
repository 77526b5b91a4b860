"""The NumPy twin of the 2.5D vehicle model (CasADi-free: MPPI imports it on its hot path).

See :mod:`rtw.vehicle` for the model, its CasADi version and the parameter identification.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace

import numpy as np

from rtw.envs.terrain import Terrain

FIT_NAMES = ("tau_speed", "speed_gain", "slope_gain", "steer_gain", "understeer")
"""The identified parameters, in the order of the CasADi parameter vector."""
FIT_BOUNDS = {
    "tau_speed": (0.02, 3.0),
    "speed_gain": (0.3, 2.0),
    "slope_gain": (-5.0, 30.0),
    "steer_gain": (0.2, 2.0),
    "understeer": (0.0, 2.0),
}


@dataclass(frozen=True)
class VehicleParams:
    """Parameters of the bicycle model.

    The defaults of the fitted fields were identified by ``python benchmarks/vehicle_identification.py``
    (10 random PyBullet drives, 1436 steps, difficulty-0.6 terrain); on 5 held-out drives the mean
    open-loop position error is 0.48 m after 1 s and 1.17 m after 2 s (0.80 m / 1.87 m before the fit).
    """

    wheelbase: float = 0.325
    """Rear-to-front axle distance (m), from ``racecar.urdf`` (not fitted)."""
    track: float = 0.245
    """Left-to-right wheel distance (m), from ``racecar.urdf``; used for roll (not fitted)."""
    tau_speed: float = 0.3708
    """Time constant of the first-order speed response (s)."""
    speed_gain: float = 0.8102
    """Steady-state speed per commanded speed on flat ground (dimensionless)."""
    slope_gain: float = 4.2038
    """Deceleration per unit forward slope (m/s² per rise/run); ~g for a free-rolling car."""
    steer_gain: float = 0.9151
    """Effective steering angle per commanded steering angle (dimensionless)."""
    understeer: float = 0.1181
    """Yaw-rate reduction with speed: yaw rate is divided by ``1 + understeer * v**2`` (s²/m²)."""

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not np.isfinite(value):
                raise ValueError(f"VehicleParams.{name} must be finite, got {value}")
        if self.wheelbase <= 0 or self.track <= 0 or self.tau_speed <= 0:
            raise ValueError("VehicleParams wheelbase, track and tau_speed must be > 0")

    def fit_vector(self) -> np.ndarray:
        """The fitted parameters as an array in :data:`FIT_NAMES` order."""
        return np.array([getattr(self, n) for n in FIT_NAMES], dtype=np.float64)

    def with_fit_vector(self, theta: Sequence[float]) -> VehicleParams:
        """A copy with the fitted parameters replaced by ``theta`` (:data:`FIT_NAMES` order)."""
        return replace(self, **{n: float(v) for n, v in zip(FIT_NAMES, theta, strict=True)})


def _check_batch(state: np.ndarray, control: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    state = np.asarray(state, dtype=np.float64)
    control = np.asarray(control, dtype=np.float64)
    if state.ndim != 2 or state.shape[1] != 4:
        raise ValueError(f"state must have shape (N, 4) = (x, y, yaw, v), got {state.shape}")
    if control.shape != (state.shape[0], 2):
        raise ValueError(f"control must have shape ({state.shape[0]}, 2) = (steer, speed_cmd), got {control.shape}")
    return state, control


def step_numpy(
    state: np.ndarray, control: np.ndarray, terrain: Terrain, params: VehicleParams, dt: float
) -> np.ndarray:
    """Advance a batch of states by ``dt`` seconds; ``state`` (N, 4), ``control`` (N, 2) -> (N, 4).

    This is the MPPI hot path: two bilinear height lookups and a few array operations per call.
    """
    state, control = _check_batch(state, control)
    x, y, yaw, v = state.T
    steer, cmd = control.T
    L = params.wheelbase
    c, s = np.cos(yaw), np.sin(yaw)
    h = terrain.height(np.stack([x + L * c, x]), np.stack([y + L * s, y]))  # front and rear axle
    g = (h[0] - h[1]) / L
    target = params.speed_gain * cmd
    v1 = target + (v - target) * np.exp(-dt / params.tau_speed) - params.slope_gain * g * dt
    vm = 0.5 * (v + v1)
    rate = vm * np.tan(params.steer_gain * steer) / (L * (1.0 + params.understeer * vm * vm))
    ym = yaw + 0.5 * dt * rate
    vh = vm / np.sqrt(1.0 + g * g) * dt
    return np.stack([x + vh * np.cos(ym), y + vh * np.sin(ym), yaw + dt * rate, v1], axis=1)


def rollout_numpy(
    state0: np.ndarray, controls: np.ndarray, terrain: Terrain, params: VehicleParams, dt: float
) -> np.ndarray:
    """Roll out ``controls`` (N, T, 2) from ``state0`` (N, 4); returns states (N, T + 1, 4)."""
    controls = np.asarray(controls, dtype=np.float64)
    if controls.ndim != 3 or controls.shape[2] != 2:
        raise ValueError(f"controls must have shape (N, T, 2), got {controls.shape}")
    out = np.empty((controls.shape[0], controls.shape[1] + 1, 4))
    out[:, 0] = state0
    for t in range(controls.shape[1]):
        out[:, t + 1] = step_numpy(out[:, t], controls[:, t], terrain, params, dt)
    return out


def roll_pitch_numpy(state: np.ndarray, terrain: Terrain, params: VehicleParams) -> tuple[np.ndarray, np.ndarray]:
    """Roll and pitch (rad) of the car resting on the terrain at ``state`` (N, >= 3), from its footprint."""
    state = np.asarray(state, dtype=np.float64)
    x, y, yaw = state[:, 0], state[:, 1], state[:, 2]
    h = 0.5 * params.wheelbase
    return terrain.roll_pitch(
        x + h * np.cos(yaw), y + h * np.sin(yaw), yaw, length=params.wheelbase, width=params.track
    )


# ---------------------------------------------------------------------------- CasADi model
