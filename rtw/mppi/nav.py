"""The navigation MPPI baseline: unicycle dynamics at the env's limits, cost from the map.

:class:`NavMPPIController` plans on the env's privileged :class:`rtw.envs.navigation.NavPlannerView`:
the map's distance field (collision, clearance) and, by default, the geodesic cost-to-go to the goal on
it (:func:`geodesic_cost_to_go`, a privileged global plan); ``geodesic=False`` uses the straight line.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy.sparse.csgraph import dijkstra

from rtw.envs.navigation.gridpaths import grid_graph
from rtw.mppi.sampler import MPPI, MPPIConfig, MPPIController


def unicycle_step(state: np.ndarray, control: np.ndarray, dt: float) -> np.ndarray:
    """Unicycle (differential drive) one period ahead: state (K, 3) [x, y, yaw] m/rad, control (K, 2)
    [v m/s, omega rad/s]; position is integrated with the heading at the middle of the period.
    Computed in float32 if both inputs are float32, else float64."""
    dtype = np.result_type(state, control, np.float32)
    yaw_mid = state[:, 2] + 0.5 * dt * control[:, 1]
    ds = dt * control[:, 0]
    out = np.empty(state.shape, dtype=dtype)
    out[:, 0] = state[:, 0] + ds * np.cos(yaw_mid)
    out[:, 1] = state[:, 1] + ds * np.sin(yaw_mid)
    out[:, 2] = state[:, 2] + dt * control[:, 1]
    return out


def unicycle_rollout(state: np.ndarray, controls: np.ndarray, dt: float) -> np.ndarray:
    """:func:`unicycle_step` applied T times at once: state (3,), controls (K, T, 2) -> states (K, T, 3),
    in the controls' float type (float32 stays float32; anything else is float64). The result is a
    component-major view (``states[..., i]`` contiguous)."""
    dtype = controls.dtype if controls.dtype in (np.float32, np.float64) else np.dtype(np.float64)
    x0, y0, yaw0 = (float(v) for v in np.asarray(state).reshape(-1)[:3])  # Python floats keep the dtype
    v, w = controls[..., 0], controls[..., 1]
    out = np.empty((3,) + controls.shape[:2], dtype)
    w_dt = (dt * w).astype(dtype, copy=False)
    yaw = np.cumsum(w_dt, axis=1, out=out[2])
    yaw += yaw0
    yaw_mid = yaw - 0.5 * w_dt
    ds = (dt * v).astype(dtype, copy=False)
    np.cumsum(ds * np.cos(yaw_mid), axis=1, out=out[0])
    np.cumsum(ds * np.sin(yaw_mid), axis=1, out=out[1])
    out[0] += x0
    out[1] += y0
    return out.transpose(1, 2, 0)


def grid_bilinear(grid: np.ndarray, resolution: float, origin: Sequence[float], xy: np.ndarray) -> np.ndarray:
    """Bilinear interpolation of ``grid`` (ny, nx) at world points ``xy`` (..., 2), values clamped at the
    border. Cell ``(i, j)`` holds the value at world ``origin + (j, i) * resolution``."""
    ny, nx = grid.shape
    gx = np.clip((xy[..., 0] - origin[0]) / resolution, 0.0, nx - 1.0)
    gy = np.clip((xy[..., 1] - origin[1]) / resolution, 0.0, ny - 1.0)
    j0 = np.minimum(gx.astype(np.int64), nx - 2) if nx > 1 else np.zeros(gx.shape, np.int64)
    i0 = np.minimum(gy.astype(np.int64), ny - 2) if ny > 1 else np.zeros(gy.shape, np.int64)
    fx, fy = gx - j0, gy - i0
    flat = grid.ravel()
    base = i0 * nx + j0
    dx = 1 if nx > 1 else 0
    dy = nx if ny > 1 else 0
    v00, v01 = flat[base], flat[base + dx]
    v10, v11 = flat[base + dy], flat[base + dy + dx]
    return (v00 + fx * (v01 - v00)) * (1 - fy) + (v10 + fx * (v11 - v10)) * fy


def geodesic_cost_to_go(view: Any, inflation: float = 0.0) -> np.ndarray:
    """Shortest-path length (m) from every cell of the view's distance-field grid to the goal.

    Paths move 8-connected through cells whose clearance exceeds ``robot_radius + inflation``; the goal
    is joined to every free cell within ``max(goal_radius, resolution)`` of it. Cells that cannot reach
    the goal get the straight-line distance plus the largest reachable cost; blocked cells add 2 m per
    metre of missing clearance. The view's own :meth:`clearance` is sampled at the cell centres, so the
    grid convention is the env's (cell ``(i, j)`` at ``df_origin + (j, i) * df_resolution``).
    """
    ny, nx = np.asarray(view.distance_field).shape
    res = float(view.df_resolution)
    jj, ii = np.meshgrid(np.arange(nx), np.arange(ny))
    centres = np.stack([view.df_origin[0] + jj * res, view.df_origin[1] + ii * res], axis=-1)
    clear = np.asarray(view.clearance(centres), dtype=np.float64)
    need = float(view.robot_radius) + inflation
    free = (clear >= need).ravel()
    gdist = np.hypot(centres[..., 0] - view.goal[0], centres[..., 1] - view.goal[1])
    goal_node = ny * nx
    near = free & (gdist.ravel() <= max(float(view.goal_radius), res))
    if not near.any() and free.any():
        near = free & (gdist.ravel() <= gdist.ravel()[free].min() + 1e-9)
    graph = grid_graph(free.reshape(ny, nx), res, hub=(np.flatnonzero(near), gdist.ravel()[near] + 1e-9))
    dist = dijkstra(graph, indices=goal_node)[:goal_node].reshape(ny, nx)
    finite = np.isfinite(dist)
    if not finite.any():
        return gdist
    dist = np.where(finite, dist, gdist + float(dist[finite].max()))
    return dist + 2.0 * np.clip(need - clear, 0.0, None)


@dataclass
class NavCostWeights:
    """Terms of the navigation MPPI cost, per control period unless noted."""

    goal: float = 1.0
    """Per metre of (geodesic or straight-line) distance to the goal, summed over the horizon."""
    terminal_goal: float = 5.0
    """Per metre of distance to the goal at the end of the horizon."""
    collision: float = 1000.0
    """Per step spent at or after a collision (clearance below the robot radius)."""
    clearance: float = 20.0
    """Per square metre of clearance missing below ``safe_margin`` (beyond the robot radius)."""
    safe_margin: float = 0.15
    """Clearance beyond the robot radius (m) below which the clearance cost grows."""
    collision_margin: float = 0.02
    """Extra clearance (m) counted as a collision in the plan, absorbing model and grid error."""
    geodesic: bool = True
    """Measure goal distance as the shortest collision-free path on the map (privileged global plan)
    instead of the straight line; the straight line leaves MPPI stuck behind concave obstacles."""
    geodesic_inflation: float = 0.0
    """Extra clearance (m) beyond the robot radius required of cells on the geodesic path (the nav maps
    guarantee a path with 0.30 m clearance for a 0.27 m robot, so keep this below 0.03 m)."""


class NavCost:
    """Trajectory cost of the navigation MPPI over one planner view (map, goal, robot size).

    The robot is a disc of ``robot_radius`` (the footprint's circumscribed circle). Clearance is the
    bilinear lookup of the view's distance field, 0 outside the grid, exactly as
    ``NavPlannerView.clearance`` (cell ``[iy, ix]`` centred at ``df_origin + (ix, iy) * df_resolution``);
    the geodesic cost-to-go lives on the same grid, so both are read with one index computation.

    :param view: the nav env's ``NavPlannerView`` (uses ``distance_field``, ``df_resolution``,
        ``df_origin``, ``goal``, ``goal_radius``, ``robot_radius``, and ``clearance`` for the geodesic).
    :param weights: cost weights.
    """

    def __init__(self, view: Any, weights: NavCostWeights | None = None) -> None:
        self.view = view
        self.w = weights if weights is not None else NavCostWeights()
        self.goal = np.asarray(view.goal, dtype=np.float64)[:2]
        self.goal_radius = float(view.goal_radius)
        self.robot_radius = float(view.robot_radius)
        df = np.asarray(view.distance_field, dtype=np.float64)
        self.shape = df.shape
        if min(self.shape) < 2:
            raise ValueError(f"NavCost needs a distance field of at least 2 x 2 cells, got {self.shape}")
        self.res = float(view.df_resolution)
        self.origin = (float(view.df_origin[0]), float(view.df_origin[1]))
        self._df = df.ravel()
        self.cost_to_go = geodesic_cost_to_go(view, self.w.geodesic_inflation) if self.w.geodesic else None
        self._ctg = None if self.cost_to_go is None else self.cost_to_go.ravel()
        # per cell (i, j): bilinear coefficients [v00, v01 - v00, v10 - v00, v11 - v10 - v01 + v00] of the
        # distance field (and the cost-to-go), so that one row gather serves a whole lookup
        grids = [df] if self.cost_to_go is None else [df, self.cost_to_go]
        coef = []
        for g in grids:
            v00, v01, v10, v11 = g[:-1, :-1], g[:-1, 1:], g[1:, :-1], g[1:, 1:]
            c = np.stack([v00, v01 - v00, v10 - v00, v11 - v10 - v01 + v00], axis=-1)
            coef.append(np.pad(c, ((0, 1), (0, 1), (0, 0))))  # the last row/column are never a cell's base
        table = np.concatenate(coef, axis=-1).reshape(df.size, -1)
        self._tables = {np.dtype(np.float64): table, np.dtype(np.float32): table.astype(np.float32)}

    def lookup(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Clearance (m; 0 outside the grid), goal distance (m; geodesic or straight) and straight-line
        goal distance (m) at points ``xy`` (..., 2), in ``xy``'s float type (float32 or float64)."""
        xy = np.asarray(xy)
        if xy.dtype not in (np.float32, np.float64):
            xy = xy.astype(np.float64)
        return self._lookup(xy[..., 0], xy[..., 1])

    def _lookup(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        ny, nx = self.shape
        inv = 1.0 / self.res  # Python floats: float32 arrays stay float32
        gx = (x - self.origin[0]) * inv
        gy = (y - self.origin[1]) * inv
        inside = (gx >= 0) & (gx <= nx - 1) & (gy >= 0) & (gy <= ny - 1)
        np.minimum(np.maximum(gx, 0.0, out=gx), nx - 1.0, out=gx)  # ufuncs: np.clip is slower
        np.minimum(np.maximum(gy, 0.0, out=gy), ny - 1.0, out=gy)
        jf = np.minimum(np.floor(gx), nx - 2.0)
        i_f = np.minimum(np.floor(gy), ny - 2.0)
        fx, fy = gx - jf, gy - i_f
        i_f *= nx
        i_f += jf
        rows = self._tables[x.dtype].take(i_f.astype(np.intp), axis=0)  # (..., 4 or 8)

        def interp(c: int) -> np.ndarray:
            return rows[..., c] + fx * rows[..., c + 1] + fy * (rows[..., c + 2] + fx * rows[..., c + 3])

        clear = interp(0)
        clear *= inside
        dx, dy = x - float(self.goal[0]), y - float(self.goal[1])
        straight = np.sqrt(dx * dx + dy * dy)
        if self._ctg is None:
            return clear, straight, straight
        geo = interp(4)
        if not inside.all():  # beyond the grid the clamped lookup is wrong: add the distance to it
            lo = self.origin
            hi = (lo[0] + (nx - 1) * self.res, lo[1] + (ny - 1) * self.res)
            ox = np.maximum(lo[0] - x, 0.0) + np.maximum(x - hi[0], 0.0)
            oy = np.maximum(lo[1] - y, 0.0) + np.maximum(y - hi[1], 0.0)
            geo += np.sqrt(ox * ox + oy * oy)
        return clear, np.where(straight <= self.goal_radius, straight, geo), straight

    def __call__(self, states: np.ndarray, controls: np.ndarray) -> np.ndarray:
        w = self.w
        x, y = states[..., 0], states[..., 1]
        if x.dtype not in (np.float32, np.float64):
            x, y = x.astype(np.float64), y.astype(np.float64)
        clear, dist, straight = self._lookup(x, y)
        horizon = x.shape[1]
        t = np.arange(horizon)
        reach = straight <= self.goal_radius
        first_reach = np.where(reach.any(axis=1), reach.argmax(axis=1), horizon)  # steps before: active
        clear -= self.robot_radius
        hit = clear < w.collision_margin
        first_hit = np.where(hit.any(axis=1), hit.argmax(axis=1), horizon)
        active = t < first_reach[:, None]
        shortfall = np.maximum(w.safe_margin - clear, 0.0)
        step = w.goal * dist + w.clearance * shortfall * shortfall
        step *= active
        n_collided = np.maximum(first_reach - first_hit, 0)  # steps from the first collision on, while active
        return (
            step.sum(axis=1, dtype=np.float64)
            + w.collision * n_collided
            + w.terminal_goal * dist[:, -1].astype(np.float64) * active[:, -1]
        )


NAV_MPPI_CONFIG = MPPIConfig(noise_sigma=(0.5, 1.5), temperature=0.1, control_cost_weight=0.0, smoothing="none")
"""Tuned defaults for navigation: inputs [v m/s, omega rad/s]."""


class NavMPPIController(MPPIController):
    """The navigation MPPI baseline: unicycle at the env's limits, cost :class:`NavCost`.

    Privileged information used (from ``NavPlannerView``): the map's distance field (and the geodesic
    cost-to-go derived from it), the exact pose, the goal position. Inputs are ``[v, omega]`` in m/s and
    rad/s, bounded by ``[0, v_max]`` and ``[-omega_max, omega_max]``; actions are normalized as the env
    expects (``a0 = 2 v / v_max - 1``, ``a1 = omega / omega_max``).

    :param config: MPPI settings (default :data:`NAV_MPPI_CONFIG`; ``noise_sigma`` in [m/s, rad/s]).
    :param weights: cost weights.
    :param seed: base seed; env ``i``'s ``e``-th episode draws noise from ``SeedSequence([seed, i, e])``.
    """

    def __init__(self, config: MPPIConfig | None = None, weights: NavCostWeights | None = None, seed: int = 0) -> None:
        super().__init__(config if config is not None else replace(NAV_MPPI_CONFIG), seed)
        self.weights = weights if weights is not None else NavCostWeights()

    def _build(self, view: Any, config: MPPIConfig) -> MPPI:
        dt = float(view.dt)
        v_max, w_max = float(view.v_max), float(view.omega_max)
        return MPPI(
            lambda s, u: unicycle_step(s, u, dt),
            NavCost(view, self.weights),
            u_min=[0.0, -w_max],
            u_max=[v_max, w_max],
            config=config,
            u_init=[0.5 * v_max, 0.0],
            rollout=lambda s, u: unicycle_rollout(s, u, dt),
        )

    def _state(self, view: Any) -> np.ndarray:
        return np.asarray(view.pose, dtype=np.float64)[:3]

    def _normalize(self, u: np.ndarray, view: Any) -> np.ndarray:
        return np.array([2.0 * u[0] / float(view.v_max) - 1.0, u[1] / float(view.omega_max)])
