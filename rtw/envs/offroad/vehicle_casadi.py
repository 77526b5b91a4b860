"""A 2.5D kinematic bicycle model of the off-road car on a terrain (any :class:`GriddedHeightMap`).

State ``(x, y, yaw, v)``: the rear-axle ground point in the world (metres; the PyBullet base origin
of ``racecar.urdf``), heading (rad) and signed forward speed (m/s). Input ``(steer, speed_cmd)``:
front-wheel steering angle (rad) and commanded wheel speed (m/s). One step of ``dt`` seconds:

- forward slope ``g = (h(front axle) - h(rear axle)) / wheelbase`` from the terrain's bilinear surface;
- speed: exact first-order lag towards ``speed_gain * speed_cmd`` with time constant ``tau_speed``,
  minus ``slope_gain * g * dt`` (gravity on slopes, m/s² per unit rise over run);
- yaw rate ``v_m * tan(steer_gain * steer) / (wheelbase * (1 + understeer * v_m**2))`` with the
  mean speed ``v_m`` of the step (``understeer`` in s²/m² models tyre slip at speed);
- position: midpoint rule along the mean heading, with horizontal speed ``v_m / sqrt(1 + g**2)``.

Roll and pitch are read from the surface under the car's footprint (wheelbase × track), see
:func:`roll_pitch_numpy`. The CasADi model (:func:`casadi_model`) is the same step in symbols, using
``casadi.interpolant(..., 'linear')`` on the terrain grid, so the two agree to round-off.
:func:`identify` fits the parameters to logged PyBullet drives with ``nlpsol('ipopt')``;
``benchmarks/vehicle_identification.py`` produced the defaults of :class:`VehicleParams`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import casadi as ca
import numpy as np

from rtw.envs.offroad.vehicle_numpy import (
    FIT_BOUNDS,
    FIT_NAMES,
    HeightMap,
    VehicleParams,
    roll_pitch_numpy,
    rollout_numpy,
    step_numpy,
)


class GriddedHeightMap(HeightMap, Protocol):
    """A :class:`HeightMap` that also names its grid lines and bounds (m), for CasADi's interpolant
    (the off-road task's :class:`rtw.envs.offroad.terrain.Terrain` is one)."""

    x_grid: np.ndarray
    y_grid: np.ndarray
    x_min: float
    x_max: float
    y_min: float
    y_max: float


__all__ = [
    "FIT_BOUNDS",
    "GriddedHeightMap",
    "HeightMap",
    "FIT_NAMES",
    "VehicleParams",
    "roll_pitch_numpy",
    "rollout_numpy",
    "step_numpy",
    "casadi_height",
    "casadi_model",
    "casadi_step",
    "DriveLog",
    "identify",
    "open_loop_error",
]


def casadi_height(terrain: GriddedHeightMap) -> ca.Function:
    """The terrain's bilinear surface as a CasADi function ``h(x, y)`` (clamped to the map)."""
    interp = ca.interpolant("terrain_h", "linear", [terrain.x_grid, terrain.y_grid], terrain.heights.ravel(order="F"))
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    xc = ca.fmin(ca.fmax(x, terrain.x_min), terrain.x_max)
    yc = ca.fmin(ca.fmax(y, terrain.y_min), terrain.y_max)
    mx, my = ca.MX.sym("x"), ca.MX.sym("y")
    clamp = ca.Function("clamp", [x, y], [xc, yc])
    cx, cy = clamp(mx, my)
    return ca.Function("h", [mx, my], [interp(ca.vertcat(cx, cy))])


def casadi_model(terrain: GriddedHeightMap, dt: float, wheelbase: float = VehicleParams.wheelbase) -> ca.Function:
    """One model step in CasADi: ``F(state[4], control[2], theta[5]) -> state[4]``.

    ``theta`` holds the fitted parameters in :data:`FIT_NAMES` order; identical to :func:`step_numpy`.
    """
    h = casadi_height(terrain)
    st, u, th = ca.MX.sym("state", 4), ca.MX.sym("control", 2), ca.MX.sym("theta", len(FIT_NAMES))
    x, y, yaw, v = st[0], st[1], st[2], st[3]
    tau, k_v, k_g, k_d, k_us = th[0], th[1], th[2], th[3], th[4]
    L = wheelbase
    c, s = ca.cos(yaw), ca.sin(yaw)
    g = (h(x + L * c, y + L * s) - h(x, y)) / L
    target = k_v * u[1]
    v1 = target + (v - target) * ca.exp(-dt / tau) - k_g * g * dt
    vm = 0.5 * (v + v1)
    rate = vm * ca.tan(k_d * u[0]) / (L * (1.0 + k_us * vm * vm))
    ym = yaw + 0.5 * dt * rate
    vh = vm / ca.sqrt(1.0 + g * g) * dt
    nxt = ca.vertcat(x + vh * ca.cos(ym), y + vh * ca.sin(ym), yaw + dt * rate, v1)
    return ca.Function("vehicle_step", [st, u, th], [nxt], ["state", "control", "theta"], ["next"])


def casadi_step(terrain: GriddedHeightMap, params: VehicleParams, dt: float) -> ca.Function:
    """The model step with fixed parameters: ``f(state[4], control[2]) -> state[4]``."""
    F = casadi_model(terrain, dt, params.wheelbase)
    st, u = ca.MX.sym("state", 4), ca.MX.sym("control", 2)
    return ca.Function("vehicle_step_fixed", [st, u], [F(st, u, params.fit_vector())])


# ---------------------------------------------------------------------------- identification
@dataclass
class DriveLog:
    """One logged drive at a fixed control period.

    :param terrain: the terrain driven on.
    :param states: (T + 1, 4) measured ``(x, y, yaw, v)`` at each control step (rear axle, m/s).
    :param controls: (T, 2) applied ``(steer rad, speed_cmd m/s)``.
    :param dt: control period (s).
    """

    terrain: GriddedHeightMap
    states: np.ndarray
    controls: np.ndarray
    dt: float

    def __post_init__(self) -> None:
        self.states = np.asarray(self.states, dtype=np.float64)
        self.controls = np.asarray(self.controls, dtype=np.float64)
        if self.states.ndim != 2 or self.states.shape[1] != 4:
            raise ValueError(f"DriveLog.states must be (T + 1, 4), got {self.states.shape}")
        if self.controls.shape != (self.states.shape[0] - 1, 2):
            raise ValueError(
                f"DriveLog.controls must be ({self.states.shape[0] - 1}, 2) for {self.states.shape[0]} states, "
                f"got {self.controls.shape}"
            )
        if not (np.all(np.isfinite(self.states)) and np.all(np.isfinite(self.controls))):
            raise ValueError("DriveLog holds NaN or inf")


def _windows(log: DriveLog, horizon: int, stride: int) -> list[int]:
    return list(range(0, log.controls.shape[0] - horizon + 1, stride))


def identify(
    logs: Sequence[DriveLog],
    init: VehicleParams | None = None,
    horizon: int = 10,
    stride: int = 2,
    yaw_weight: float = 0.3,
    speed_weight: float = 0.1,
    fit: Sequence[str] = FIT_NAMES,
    verbose: bool = False,
) -> tuple[VehicleParams, dict]:
    """Fit the model parameters to logged drives with ``casadi.nlpsol('ipopt')``.

    Multi-window single shooting: from every ``stride``-th logged state, the model is rolled out for
    ``horizon`` steps under the logged controls; the cost is the mean over windows and steps of the
    squared position error (m²) + ``yaw_weight`` * 2(1 - cos yaw error) + ``speed_weight`` * speed
    error² ((m/s)²). Parameters not in ``fit`` stay at ``init``.

    :returns: the fitted parameters and a dict with the final cost, ipopt status and window count.
    """
    if not logs:
        raise ValueError("identify needs at least one DriveLog")
    dts = {round(log.dt, 12) for log in logs}
    if len(dts) != 1:
        raise ValueError(f"all logs must share one control period, got {sorted(dts)}")
    unknown = set(fit) - set(FIT_NAMES)
    if unknown:
        raise ValueError(f"unknown parameters to fit {sorted(unknown)}; choose from {FIT_NAMES}")
    init = init or VehicleParams()
    dt = logs[0].dt
    free = [n in fit for n in FIT_NAMES]
    z = ca.MX.sym("z", sum(free))
    theta0 = init.fit_vector()
    parts, k = [], 0
    for n, is_free in zip(FIT_NAMES, free, strict=True):
        parts.append(z[k] if is_free else ca.MX(theta0[FIT_NAMES.index(n)]))
        k += int(is_free)
    theta = ca.vertcat(*parts)

    cost, count, n_windows = 0, 0, 0
    models: dict[int, ca.Function] = {}
    for log in logs:
        starts = _windows(log, horizon, stride)
        if not starts:
            continue
        key = id(log.terrain)
        if key not in models:
            models[key] = casadi_model(log.terrain, dt, init.wheelbase)
        Fm = models[key].map(len(starts))
        idx = np.array(starts)
        X = ca.DM(log.states[idx].T)
        Th = ca.repmat(theta, 1, len(starts))
        for t in range(horizon):
            X = Fm(X, ca.DM(log.controls[idx + t].T), Th)
            ref = log.states[idx + t + 1].T
            e = X - ca.DM(ref)
            cost += (
                ca.sumsqr(e[0:2, :]) + yaw_weight * 2 * ca.sum2(1 - ca.cos(e[2, :])) + speed_weight * ca.sumsqr(e[3, :])
            )
            count += len(starts)
        n_windows += len(starts)
    if n_windows == 0:
        raise ValueError(f"no log is longer than the fit horizon ({horizon} steps)")
    cost = cost / count
    lb = [FIT_BOUNDS[n][0] for n, f in zip(FIT_NAMES, free, strict=True) if f]
    ub = [FIT_BOUNDS[n][1] for n, f in zip(FIT_NAMES, free, strict=True) if f]
    x0 = np.clip(theta0[np.array(free)], lb, ub)
    opts = {
        "ipopt.print_level": 5 if verbose else 0,
        "print_time": verbose,
        "ipopt.hessian_approximation": "limited-memory",
        "ipopt.max_iter": 300,
        "ipopt.tol": 1e-8,
        "ipopt.acceptable_tol": 1e-6,
    }
    solver = ca.nlpsol("identify", "ipopt", {"x": z, "f": cost}, opts)
    sol = solver(x0=x0, lbx=lb, ubx=ub)
    fitted = theta0.copy()
    fitted[np.array(free)] = np.asarray(sol["x"]).ravel()
    stats = solver.stats()
    return init.with_fit_vector(fitted), {
        "cost": float(sol["f"]),
        "status": stats.get("return_status"),
        "iterations": stats.get("iter_count"),
        "windows": n_windows,
    }


def open_loop_error(logs: Sequence[DriveLog], params: VehicleParams, horizon: int, stride: int = 5) -> dict:
    """Position error (m) of ``horizon``-step open-loop predictions against the logs: mean, median, p90."""
    errs = []
    for log in logs:
        starts = np.array(_windows(log, horizon, stride))
        if starts.size == 0:
            continue
        X = log.states[starts]
        for t in range(horizon):
            X = step_numpy(X, log.controls[starts + t], log.terrain, params, log.dt)
        errs.append(np.hypot(*(X[:, :2] - log.states[starts + horizon, :2]).T))
    if not errs:
        raise ValueError(f"no log is longer than {horizon} steps")
    e = np.concatenate(errs)
    return {
        "mean": float(e.mean()),
        "median": float(np.median(e)),
        "p90": float(np.percentile(e, 90)),
        "n": int(e.size),
    }
