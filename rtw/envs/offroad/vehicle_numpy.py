"""The NumPy twin of the 2.5D vehicle model (CasADi-free: MPPI imports it on its hot path).

See :mod:`rtw.envs.offroad.vehicle_casadi` for the model, its CasADi version and the parameter identification. The model
drives on any :class:`HeightMap`: the off-road task's :class:`rtw.envs.offroad.terrain.Terrain` is one, but the
model knows nothing of the envs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from typing import Protocol

import numpy as np


class HeightMap(Protocol):
    """What the vehicle model needs of the ground: a gridded surface ``z = h(x, y)`` (metres).

    ``heights[i, j]`` is the height at ``origin + (i, j) * resolution``; :meth:`height` interpolates it
    bilinearly (clamped to the grid) and :meth:`roll_pitch` gives the tilt of a rectangle resting on it.
    """

    heights: np.ndarray
    origin: tuple[float, float]
    resolution: float

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Surface height (m) at world points ``x``, ``y`` (m)."""
        ...

    def roll_pitch(
        self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, length: float, width: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Roll and pitch (rad) of a ``length`` x ``width`` rectangle centred at (x, y), heading ``yaw``."""
        ...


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
    state: np.ndarray, control: np.ndarray, terrain: HeightMap, params: VehicleParams, dt: float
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
    state0: np.ndarray, controls: np.ndarray, terrain: HeightMap, params: VehicleParams, dt: float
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


def roll_pitch_numpy(state: np.ndarray, terrain: HeightMap, params: VehicleParams) -> tuple[np.ndarray, np.ndarray]:
    """Roll and pitch (rad) of the car resting on the terrain at ``state`` (N, >= 3), from its footprint."""
    state = np.asarray(state, dtype=np.float64)
    x, y, yaw = state[:, 0], state[:, 1], state[:, 2]
    h = 0.5 * params.wheelbase
    return terrain.roll_pitch(
        x + h * np.cos(yaw), y + h * np.sin(yaw), yaw, length=params.wheelbase, width=params.track
    )


class HeightTable:
    """A terrain's bilinear surface as per-cell coefficients, for fast batched height lookups.

    The same surface as :meth:`HeightMap.height` (bilinear in the grid, clamped to the map edge), but one
    row gather of four coefficients per point instead of four gathers, in ``dtype`` (float32 by
    default: the MPPI hot path). Heights in metres, coordinates in the terrain's world frame (m).
    """

    def __init__(self, terrain: HeightMap, dtype: type | np.dtype = np.float32) -> None:
        self.dtype = np.dtype(dtype)
        if self.dtype not in (np.float32, np.float64):
            raise ValueError(f"HeightTable dtype must be float32 or float64, got {self.dtype}")
        h = np.asarray(terrain.heights, dtype=np.float64)  # h[i, j] at origin + (i, j) * resolution
        if h.ndim != 2 or min(h.shape) < 2:
            raise ValueError(f"terrain heights must be a 2-D grid of at least 2 x 2, got {h.shape}")
        self.shape = h.shape
        h00, h01, h10, h11 = h[:-1, :-1], h[:-1, 1:], h[1:, :-1], h[1:, 1:]
        coef = np.stack([h00, h01 - h00, h10 - h00, h11 - h10 - h01 + h00], axis=-1)
        coef = np.pad(coef, ((0, 1), (0, 1), (0, 0)))  # the last row/column are never a cell's base
        self.table = coef.reshape(h.size, 4).astype(self.dtype)
        self.origin = (float(terrain.origin[0]), float(terrain.origin[1]))
        self.inv_resolution = 1.0 / float(terrain.resolution)

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Surface height (m) at world points ``x``, ``y`` (same shape), in the table's dtype."""
        nx, ny = self.shape
        fx = (np.asarray(x, dtype=self.dtype) - self.origin[0]) * self.inv_resolution  # Python floats:
        fy = (np.asarray(y, dtype=self.dtype) - self.origin[1]) * self.inv_resolution  # dtype is kept
        np.minimum(np.maximum(fx, 0.0, out=fx), nx - 1.0, out=fx)  # ufuncs: np.clip is slower
        np.minimum(np.maximum(fy, 0.0, out=fy), ny - 1.0, out=fy)
        i = np.minimum(np.floor(fx), nx - 2.0)
        j = np.minimum(np.floor(fy), ny - 2.0)
        fx -= i
        fy -= j
        i *= ny
        i += j
        r = self.table.take(i.astype(np.intp), axis=0)
        return r[..., 0] + fy * r[..., 1] + fx * (r[..., 2] + fy * r[..., 3])


def rollout_table(
    state0: np.ndarray, controls: np.ndarray, table: HeightTable, params: VehicleParams, dt: float
) -> np.ndarray:
    """:func:`step_numpy` applied T times from one state, in the table's dtype: ``state0`` (4,),
    ``controls`` (K, T, 2) [steer rad, speed_cmd m/s] -> states (K, T, 4) after each control.

    The MPPI hot path: the per-step work is one batched height lookup of the front and rear axles and
    a few in-place array operations; inputs that do not depend on the state are computed for all T at
    once. The result is a component-major view (``states[..., i]`` is contiguous).
    """
    controls = np.asarray(controls)
    if controls.ndim != 3 or controls.shape[2] != 2:
        raise ValueError(f"controls must have shape (K, T, 2) = (steer, speed_cmd), got {controls.shape}")
    s0 = np.asarray(state0, dtype=np.float64).reshape(-1)
    if s0.shape != (4,):
        raise ValueError(f"state0 must have shape (4,) = (x, y, yaw, v), got {s0.shape}")
    dtype = table.dtype
    k, horizon, _ = controls.shape
    L = float(params.wheelbase)
    # (T, K) contiguous per-step inputs
    target = np.ascontiguousarray((params.speed_gain * controls[..., 1]).T, dtype=dtype)
    tan_l = np.ascontiguousarray((np.tan(params.steer_gain * controls[..., 0]) / L).T, dtype=dtype)
    decay = float(np.exp(-dt / params.tau_speed))
    slope_dt = float(params.slope_gain * dt)
    und = float(params.understeer)
    out = np.empty((4, k, horizon), dtype)
    x, y, yaw, v = (np.full(k, s0[i], dtype) for i in range(4))
    px = np.empty((2, k), dtype)  # front and rear axle points
    py = np.empty((2, k), dtype)
    for t in range(horizon):
        np.multiply(np.cos(yaw), L, out=px[0])
        px[0] += x
        px[1] = x
        np.multiply(np.sin(yaw), L, out=py[0])
        py[0] += y
        py[1] = y
        h = table.height(px, py)
        g = h[0] - h[1]
        g *= 1.0 / L
        tg = target[t]
        v1 = v - tg
        v1 *= decay
        v1 += tg
        v1 -= slope_dt * g
        vm = v + v1
        vm *= 0.5
        rate = vm * tan_l[t]
        rate /= 1.0 + und * vm * vm
        ym = 0.5 * dt * rate
        ym += yaw
        g *= g
        g += 1.0
        vh = vm * dt
        vh /= np.sqrt(g)
        x = x + vh * np.cos(ym)
        y = y + vh * np.sin(ym)
        yaw = yaw + dt * rate
        v = v1
        out[0, :, t], out[1, :, t], out[2, :, t], out[3, :, t] = x, y, yaw, v
    return out.transpose(1, 2, 0)


def roll_pitch_table(state: np.ndarray, table: HeightTable, params: VehicleParams) -> tuple[np.ndarray, np.ndarray]:
    """:func:`roll_pitch_numpy` on a :class:`HeightTable`, in its dtype: roll and pitch (rad) of the car
    resting on the terrain at ``state`` (N, >= 3) [x, y, yaw], from its footprint's edge midpoints."""
    x, y, yaw = state[:, 0], state[:, 1], state[:, 2]
    L, W = float(params.wheelbase), float(params.track)
    c, s = np.cos(yaw.astype(table.dtype, copy=False)), np.sin(yaw.astype(table.dtype, copy=False))
    n = x.shape[0]
    px, py = np.empty((4, n), table.dtype), np.empty((4, n), table.dtype)
    # footprint centre (x, y) + L/2 (c, s): front axle, rear axle, left and right edge midpoints
    lc, ls, wc, ws = L * c, L * s, 0.5 * W * c, 0.5 * W * s
    np.add(x, lc, out=px[0])
    px[1] = x
    np.add(y, ls, out=py[0])
    py[1] = y
    np.multiply(lc, 0.5, out=px[2])
    px[2] += x
    np.multiply(ls, 0.5, out=py[2])
    py[2] += y
    px[3] = px[2]
    py[3] = py[2]
    px[2] -= ws
    py[2] += wc
    px[3] += ws
    py[3] -= wc
    h = table.height(px, py)
    g_f = (h[0] - h[1]) * (1.0 / L)
    g_l = (h[2] - h[3]) * (1.0 / W)
    return np.arctan(g_l / np.sqrt(1.0 + g_f * g_f)), -np.arctan(g_f)


# ---------------------------------------------------------------------------- CasADi model
