"""Confined-space navigation (paper, section IV-A): a lidar robot crosses BARN-style maps.

:class:`NavigationVecEnv` is a Stable-Baselines3 ``VecEnv`` that steps all environments at once in
NumPy (the only per-env Python code runs at resets and when building the ``info`` dicts SB3 needs).
The robot is a Clearpath-Jackal-sized differential drive (0.42 m x 0.33 m rectangle), commanded with
``v in [0, v_max]`` m/s and ``omega in [-omega_max, omega_max]`` rad/s every ``dt`` s. Its 2-D lidar
spans 270 degrees centred on the heading, ``n_beams`` beams, ranges clipped at ``range_max``.

Lidar: exact ray casting on the map's square cells. Each ray jumps across the largest fully free
square of cells that starts at its current cell and extends in its direction (per-map tables), landing
exactly on the square's far boundary, until it enters an occupied cell; near obstacles this is an
exact cell-by-cell (Amanatides-Woo style) traversal, in open space it skips many cells at once. The
hit distance is the ray's entry into the occupied square, exact up to float round-off.

Collision: the footprint rectangle against every occupied square near the robot, by the separating
axis theorem (exact), at ``collision_substeps`` points along each control period.

Reward terms (``info["reward_<term>"]``, coefficients in :class:`NavConfig`; ER = their sum):

- ``goal``: +20 on the step the robot centre comes within ``goal_radius`` of the goal without a
  collision (episode ends, success).
- ``collision``: -2 on the step the footprint touches an obstacle (episode ends).
- ``progress``: +2 per metre the distance to the goal decreased this step (negative when it grows);
  it telescopes, so it cannot be farmed by moving back and forth.
- ``safety``: +1 per metre of *new* progress (the distance to the goal falling below its best value so
  far in the episode) made while the robot centre is at least ``safety_distance`` from every obstacle.
  Why per metre and not per second: a per-second bonus (+1 x dt per step) is worth ~10 at gamma = 0.99
  over a 40 s episode, as much as the goal, and teaches the robot to loiter in open space; a tiny
  per-step bonus (0.01) is dominated by the progress term and the robot learns to rush and crash. Tied
  to new progress, the safety bonus is bounded by ``safety_coef x`` the start-goal distance (8 per
  episode at most), cannot be collected by standing still or oscillating, and still pays the robot
  to make its progress along routes that keep a margin. ``safety_mode="time"`` selects the plain
  per-second form (``safety_coef x dt`` per safe step) for comparison. Measured (PPO [64, 64],
  64 envs x 128 steps, 72 beams, 5 min on a shared 2-core machine, one seed each): 81 % held-out
  success with the per-metre form, 83 % with the per-second form, so on maps with a guaranteed
  clearance the loitering reported for the per-second form did not appear; the per-metre form is kept
  as the default because it is bounded and cannot be farmed by any policy.

Episode metrics (``info["metrics"]`` at episode end): :data:`METRICS`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices

from rtw.envs import maps
from rtw.rewards import RewardSpec

REWARD_SPEC = RewardSpec("goal", ("collision", "progress", "safety"))
_INFO_KEYS = tuple(f"reward_{t}" for t in REWARD_SPEC.terms)  # the four per-step info entries
METRICS: tuple[str, ...] = (
    "success",
    "time_s",
    "dist_to_goal_m",
    "avg_speed_mps",
    "collision",
    "timeout",
    "instance",
    "clearance_m",
    "path_length_m",
    "dist_closest_obstacle_m",
    "tortuosity",
    "dispersion",
    "optimal_time_s",
)
EVAL_INSTANCES = 100
_MAX_RAY_STEPS = 10_000  # guard of the lidar loop (a ray needs at most ~2 steps per cell crossed)
_RAY_BLOCK = 16_384  # rays per block in the lidar's first iterations (cache-sized)
_TAIL_RAYS = 64  # below this many live rays, the lidar finishes them by one full boundary traversal


@dataclass(frozen=True)
class NavConfig:
    """Everything that defines the navigation task (units in brackets).

    :param n_beams: lidar beams over the field of view (720 in the paper profile).
    :param fov_deg: lidar field of view [deg], centred on the heading.
    :param range_max: lidar range clip [m]; observations are ranges / range_max.
    :param length: robot footprint length along the heading [m] (Jackal 0.42).
    :param width: robot footprint width [m] (Jackal 0.33).
    :param v_max: top forward speed [m/s]; v = (a0 + 1) / 2 * v_max, so v in [0, v_max].
    :param omega_max: top turn rate [rad/s]; omega = a1 * omega_max.
    :param dt: control period [s].
    :param collision_substeps: footprint checks per control period (poses along the motion).
    :param time_limit: episode timeout [s] (truncation, ``TimeLimit.truncated``).
    :param goal_radius: success when the robot centre is this close to the goal [m].
    :param goal_reward: primary term on success.
    :param collision_reward: collision term (episode ends).
    :param progress_coef: progress term per metre of distance to goal gained [1/m].
    :param safety_coef: safety term per metre of new progress made while safe [1/m] (or per second
        of safe time with ``safety_mode="time"`` [1/s]).
    :param safety_distance: the robot is "safe" while its centre is at least this far from every
        obstacle surface [m]; the default is the circumscribed radius (0.27 m) plus 0.08 m.
    :param safety_mode: ``"progress"`` (default, see module docstring) or ``"time"``.
    :param goal_obs_scale: goal position in the robot frame is divided by this [m] in the observation.
    :param train_maps: size of the training map pool; each reset without fixed instances draws an
        index uniformly from it (maps are generated on first use and cached).
    :param min_clearance: generated maps keep a start-goal path at least this far from obstacles [m].
    :param fill_low: lowest initial fill fraction of the cellular automaton.
    :param fill_high: highest initial fill fraction.
    :param smooth_low: fewest smoothing passes.
    :param smooth_high: most smoothing passes.
    :param map_seed: base entropy of the map streams (same maps for every caller with this value).
    """

    n_beams: int = 72
    fov_deg: float = 270.0
    range_max: float = 5.0
    length: float = 0.42
    width: float = 0.33
    v_max: float = 2.0
    omega_max: float = math.pi
    dt: float = 0.1
    collision_substeps: int = 2
    time_limit: float = 40.0
    goal_radius: float = 0.5
    goal_reward: float = 20.0
    collision_reward: float = -2.0
    progress_coef: float = 2.0
    safety_coef: float = 1.0
    safety_distance: float = 0.35
    safety_mode: str = "progress"
    goal_obs_scale: float = 8.0
    train_maps: int = 2000
    min_clearance: float = 0.30
    fill_low: float = 0.15
    fill_high: float = 0.30
    smooth_low: int = 2
    smooth_high: int = 4
    map_seed: int = 20250101

    def __post_init__(self) -> None:
        positive = ("n_beams", "range_max", "length", "width", "v_max", "omega_max", "dt", "time_limit")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"NavConfig.{name} must be > 0, got {getattr(self, name)}")
        if not 0 < self.fov_deg <= 360:
            raise ValueError(f"NavConfig.fov_deg must be in (0, 360], got {self.fov_deg}")
        if self.collision_substeps < 1:
            raise ValueError(f"NavConfig.collision_substeps must be >= 1, got {self.collision_substeps}")
        if self.safety_mode not in ("progress", "time"):
            raise ValueError(f"NavConfig.safety_mode must be 'progress' or 'time', got {self.safety_mode!r}")
        if self.train_maps < 1:
            raise ValueError(f"NavConfig.train_maps must be >= 1, got {self.train_maps}")

    @property
    def robot_radius(self) -> float:
        """Circumscribed radius of the footprint [m]."""
        return 0.5 * math.hypot(self.length, self.width)

    @property
    def max_steps(self) -> int:
        return int(round(self.time_limit / self.dt))

    @property
    def map_config(self) -> maps.MapConfig:
        return maps.MapConfig(
            fill_range=(self.fill_low, self.fill_high),
            smooth_range=(self.smooth_low, self.smooth_high),
            min_clearance=self.min_clearance,
            seed=self.map_seed,
        )

    @classmethod
    def from_overrides(cls, **overrides: Any) -> NavConfig:
        """A config with ``overrides`` applied; unknown names raise ``TypeError`` naming them."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(overrides) - names)
        if unknown:
            raise TypeError(f"unknown NavConfig field(s) {unknown}; fields are {sorted(names)}")
        return cls(**overrides)


# ---------------------------------------------------------------------------------------------------
# geometry shared by the env and the planner view


@functools.cache
def _window(m: int) -> tuple[np.ndarray, np.ndarray]:
    """Flat (dy, dx) cell offsets of the (2m+1) x (2m+1) window around a cell."""
    o = np.arange(-m, m + 1)
    return tuple(a.ravel() for a in np.meshgrid(o, o, indexing="ij"))


def footprint_hits(
    occ: np.ndarray,
    cell_size: float,
    origin: tuple[float, float],
    x: np.ndarray,
    y: np.ndarray,
    yaw: np.ndarray,
    half_length: float,
    half_width: float,
    safety_distance: float = 0.0,
    env_offset: np.ndarray | None = None,
    grid_shape: tuple[int, int] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Exact footprint collision and centre clearance against square obstacle cells.

    :param occ: flat or 2-D bool occupancy; with ``env_offset`` a flat stack of equally shaped grids.
    :param x: robot centre x [m], any shape (broadcast with ``y`` and ``yaw``).
    :param yaw: heading [rad].
    :param safety_distance: centre clearances are exact up to at least this distance [m] (larger
        values are reported as the search radius).
    :param env_offset: per-pose offset of its grid in the flat ``occ`` (same shape as ``x``).
    :param grid_shape: (ny, nx) of each grid when ``occ`` is flat.
    :return: ``(collides, clearance)``: bool and float64 arrays of the poses' shape; clearance is the
        distance [m] from the centre to the nearest obstacle surface (0 inside an obstacle).
    """
    if occ.ndim == 2:
        ny, nx = occ.shape
        flat = occ.ravel()
    elif grid_shape is None:
        raise ValueError("footprint_hits needs grid_shape for a flat occupancy stack")
    else:
        ny, nx = grid_shape
        flat = occ
    x, y, yaw = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float), np.asarray(yaw, float))
    shape = x.shape
    x, y, yaw = x.ravel(), y.ravel(), yaw.ravel()
    off = np.zeros(x.shape, dtype=np.int64) if env_offset is None else np.asarray(env_offset).ravel()
    h = 0.5 * cell_size
    reach = max(math.hypot(half_length, half_width), safety_distance) + h
    m = int(math.ceil(reach / cell_size))
    oy, ox = _window(m)
    ix = np.rint((x - origin[0]) * (1.0 / cell_size)).astype(np.int64)
    iy = np.rint((y - origin[1]) * (1.0 / cell_size)).astype(np.int64)
    if x.size and ix.min() >= m and iy.min() >= m and ix.max() < nx - m and iy.max() < ny - m:
        occupied = flat[(off + iy * nx + ix)[:, None] + (oy * nx + ox)]  # all windows inside the grid
    else:
        cx_all, cy_all = ix[:, None] + ox, iy[:, None] + oy
        inside = (cx_all >= 0) & (cx_all < nx) & (cy_all >= 0) & (cy_all < ny)
        idx = off[:, None] + np.clip(cy_all, 0, ny - 1) * nx + np.clip(cx_all, 0, nx - 1)
        occupied = flat[idx] | ~inside  # outside the world counts as occupied
    # only occupied cells can collide or bound the clearance: test those (pose pi, window cell ci)
    pi, ci = np.nonzero(occupied)
    dx = (ix[pi] + ox[ci]) * cell_size + (origin[0] - x[pi])  # cell centre relative to robot centre [m]
    dy = (iy[pi] + oy[ci]) * cell_size + (origin[1] - y[pi])
    c, s = np.cos(yaw), np.sin(yaw)
    ac, as_ = np.abs(c), np.abs(s)
    ex = h + half_length * ac + half_width * as_  # footprint + cell extents along the world axes
    ey = h + half_length * as_ + half_width * ac
    eh = h * (ac + as_)  # cell extent along the body axes
    adx, ady = np.abs(dx), np.abs(dy)
    c, s = c[pi], s[pi]
    # separating axis theorem: overlap on the two world axes and the two body axes
    touch = (adx <= ex[pi]) & (ady <= ey[pi])
    touch &= np.abs(dx * c + dy * s) <= half_length + eh[pi]
    touch &= np.abs(dy * c - dx * s) <= half_width + eh[pi]
    collides = np.zeros(x.shape, dtype=bool)
    collides[pi[touch]] = True
    gap = np.hypot(np.maximum(adx - h, 0.0), np.maximum(ady - h, 0.0))
    clearance = np.full(x.shape, (m - 0.5) * cell_size)
    if pi.size:  # pi is sorted (row-major nonzero): a segmented minimum, faster than np.minimum.at
        starts = np.flatnonzero(np.diff(pi, prepend=-1))
        clearance[pi[starts]] = np.minimum(clearance[pi[starts]], np.minimum.reduceat(gap, starts))
    return collides.reshape(shape), clearance.reshape(shape)


def cast_rays(
    squares: np.ndarray,
    quadrant_stride: int,
    nx: int,
    cell_size: float,
    corner: tuple[float, float],
    ox: np.ndarray,
    oy: np.ndarray,
    dir_x: np.ndarray,
    dir_y: np.ndarray,
    env_offset: np.ndarray,
    range_max: float,
) -> np.ndarray:
    """Exact ranges [m] of rays through square cells, clipped at ``range_max``.

    Each iteration moves every live ray to the far boundary of the largest free square of cells that
    starts at its current cell and extends in its direction (:meth:`rtw.envs.maps.NavMap.forward_squares`),
    plus a nudge of 1e-6 cell (0.15 um at 0.15 m cells). A ray therefore stops exactly where it enters
    an occupied cell: near obstacles this is a cell-by-cell (Amanatides-Woo) traversal, in open space it
    crosses many cells per step. Float64 in cell units; only a ray passing within the nudge of an
    obstacle corner may slip past it. (Float32 is not safe here: at ~60 cells from the grid corner a
    nudge along a steep ray can fall below the float32 spacing and stall the ray on a cell boundary.)

    Implementation: the ray state is one (13, R) float64 array (so that dropping finished rays is one
    ``take``), positions are recomputed from the ray parameter ``t`` each iteration, and the first
    iterations, where nearly all rays are alive, run in blocks of ``_RAY_BLOCK`` rays to stay in cache.

    :param squares: flat forward-square tables: quadrant ``q`` of the grid at ``env_offset`` starts at
        ``q * quadrant_stride + env_offset``; the world must be closed by occupied cells.
    :param quadrant_stride: offset between the quadrant tables in ``squares``.
    :param nx: grid width (cells).
    :param corner: (x, y) [m] of the lower-left corner of cell [0, 0].
    :param ox: ray origins x [m]; ``oy`` likewise.
    :param dir_x: unit ray directions, x component; ``dir_y`` likewise. (Directions, not angles: a
        float64 ``cos`` of 10 k angles costs ~0.2 ms, as much as a third of the march.)
    :param env_offset: offset of each ray's grid in its quadrant table.
    :return: ranges [m] in the broadcast shape of all the array arguments.
    """
    shape = np.broadcast_shapes(*(np.shape(a) for a in (ox, oy, dir_x, dir_y, env_offset)))
    n = int(np.prod(shape))
    out = np.full(n, float(range_max))
    inv_cs = 1.0 / cell_size
    # ray state rows: t, px0, py0, dx, dy, cx0, cy0, sx, sy, 1/dx, 1/dy, table offset, ray index;
    # positions and t in cells, the table offset kept in floats (exact below 2**53)
    st = np.empty((13, n))
    rows = st.reshape((13, *shape))  # the same memory in the rays' shape, for broadcast inputs
    rows[3], rows[4] = dir_x, dir_y
    dx, dy = st[3], st[4]
    np.copysign(1.0, st[3:5], out=st[7:9])
    sx, sy = st[7], st[8]
    for d, sd in ((dx, sx), (dy, sy)):  # axis-parallel rays: no division by zero
        tiny = np.abs(d) < 1e-9
        if tiny.any():  # (a masked copyto costs ~10x this test)
            d[tiny] = sd[tiny] * 1e-9
    # quadrant (sx > 0) + 2 (sy > 0) = 1.5 + sx / 2 + sy
    off = np.multiply(sx, 0.5, out=st[11])
    off += sy
    off += 1.5
    off *= quadrant_stride
    rows[11] += env_offset
    np.divide(1.0, st[3:5], out=st[9:11])
    np.subtract(ox, corner[0], out=rows[1])
    np.subtract(oy, corner[1], out=rows[2])
    st[1:3] *= inv_cs
    st[0] = 0.0
    # far boundary of a square of side k along x = cell index + (0.5 - 0.5 sx) + sx * k; cx0 folds in -px0
    c0 = np.multiply(st[7:9], -0.5, out=st[5:7])
    c0 += 0.5
    c0 -= st[1:3]
    st[12] = np.arange(n)
    rmax = range_max * inv_cs
    eps = 1e-6

    def march(st: np.ndarray, max_iter: int) -> np.ndarray:
        """Advance the rays in ``st`` up to ``max_iter`` times; returns the state of the live ones."""
        m = st.shape[1]
        ixy, txy, lin = np.empty((2, m)), np.empty((2, m)), np.empty(m)
        for _ in range(max_iter):
            if m == 0:
                break
            t, off, ray = st[0], st[11], st[12]
            # x and y in one (2, m) pass each: the cell of every ray ...
            np.multiply(t, st[3:5], out=ixy)
            ixy += st[1:3]
            np.floor(ixy, out=ixy)
            np.multiply(ixy[1], nx, out=lin)
            lin += ixy[0]
            lin += off
            k = squares.take(lin.astype(np.int64)).astype(np.float64)
            hit = k == 0
            # ... and its parameter at the square's far boundary, whichever axis comes first, plus the nudge
            ixy += st[5:7]
            np.multiply(st[7:9], k, out=txy)
            txy += ixy
            txy *= st[9:11]
            tx = txy[0]
            np.minimum(tx, txy[1], out=tx)
            tx += eps
            done = tx >= rmax
            done |= hit
            n_done = np.count_nonzero(done)
            if n_done:
                if hit.any():
                    out[ray[hit].astype(np.int64)] = t[hit] * cell_size  # idempotent for frozen rays
                if n_done == m:
                    return st[:, :0]
                if 4 * n_done > m or m < 256:  # drop the finished rays
                    t[:] = tx
                    keep = np.flatnonzero(~done)
                    st = st.take(keep, axis=1)
                    m = keep.size
                    if m <= _TAIL_RAYS:  # a long tail of few rays costs more in call overhead than work
                        return st
                    ixy, txy, lin = ixy[:, :m], txy[:, :m], lin[:m]
                    continue
                np.copyto(tx, t, where=done)  # else freeze them until the next compaction
            t[:] = tx
        return st

    def traverse(st: np.ndarray) -> None:
        """Finish the few rays in ``st`` at once: every cell boundary they cross up to ``rmax``, sorted."""
        t, px0, py0, dx, dy, cx0, cy0, sx, sy, isx, isy, off, ray = st[:, :, None]
        j = np.arange(1, int(np.ceil(rmax - t.min())) + 2)
        # parameters just past each x and y boundary ahead, and the current one (not yet looked up)
        tx = (np.floor(px0 + t * dx) + cx0 + sx * j) * isx + eps
        ty = (np.floor(py0 + t * dy) + cy0 + sy * j) * isy + eps
        ts = np.sort(np.concatenate([t, tx, ty], axis=1), axis=1)
        cells = np.floor(py0 + ts * dy) * nx + np.floor(px0 + ts * dx) + off
        # cells beyond the first hit may lie off the grid: clipped, they never count (world is closed)
        hit = (squares.take(cells.astype(np.int64), mode="clip") == 0) & (ts < rmax)
        first = hit.argmax(axis=1)
        found = hit[np.arange(len(first)), first]
        out[ray[found, 0].astype(np.int64)] = ts[found, first[found]] * cell_size

    if n > _RAY_BLOCK:
        st = np.concatenate([march(st[:, i : i + _RAY_BLOCK], 4) for i in range(0, n, _RAY_BLOCK)], axis=1)
    st = march(st, _MAX_RAY_STEPS)
    if st.shape[1]:
        traverse(st)
    return out.reshape(shape)


def map_ranges(m: maps.NavMap, x: np.ndarray, y: np.ndarray, ang: np.ndarray, range_max: float) -> np.ndarray:
    """Exact lidar ranges [m] on one map from points (x, y) [m] along angles ``ang`` [rad] (1-D arrays)."""
    ny, nx = m.shape
    corner = (m.origin[0] - m.cell_size / 2, m.origin[1] - m.cell_size / 2)
    ang = np.asarray(ang, float)
    sq = m.forward_squares().ravel()
    return cast_rays(sq, ny * nx, nx, m.cell_size, corner, x, y, np.cos(ang), np.sin(ang), 0, range_max)


# ---------------------------------------------------------------------------------------------------
# planner view


@dataclass(frozen=True)
class NavPlannerView:
    """Privileged state of one env for planners (MPPI): the map, its distance field, pose and limits.

    :param distance_field: (ny, nx) float32, distance [m] from each cell centre to the nearest obstacle
        surface (0 inside obstacles).
    :param df_resolution: distance-field cell size [m].
    :param df_origin: (x, y) [m] of the centre of distance-field cell [0, 0].
    :param pose: (x, y, yaw) of the robot [m, m, rad].
    :param goal: (x, y) of the goal [m].
    :param goal_radius: success radius around the goal [m].
    :param robot_radius: circumscribed radius of the footprint [m].
    :param v_max: top speed [m/s]; ``omega_max`` top turn rate [rad/s]; ``dt`` control period [s].
    :param occupancy: (ny, nx) bool world grid (True = occupied), cells of ``cell_size`` [m], centre of
        cell [0, 0] at ``origin`` [m].
    :param length: footprint length [m]; ``width`` footprint width [m].
    :param instance: map index in its split (-1 for a user map).
    """

    distance_field: np.ndarray
    df_resolution: float
    df_origin: tuple[float, float]
    pose: tuple[float, float, float]
    goal: tuple[float, float]
    goal_radius: float
    robot_radius: float
    v_max: float
    omega_max: float
    dt: float
    occupancy: np.ndarray
    cell_size: float
    origin: tuple[float, float]
    length: float = 0.42
    width: float = 0.33
    instance: int = -1

    def clearance(self, xy: np.ndarray) -> np.ndarray:
        """Bilinear distance-field lookup [m] at points ``xy`` (..., 2); 0 outside the world."""
        xy = np.asarray(xy, dtype=np.float64)
        if xy.shape[-1] != 2:
            raise ValueError(f"xy must end in an axis of size 2, got shape {xy.shape}")
        df = self.distance_field
        ny, nx = df.shape
        gx = (xy[..., 0] - self.df_origin[0]) / self.df_resolution
        gy = (xy[..., 1] - self.df_origin[1]) / self.df_resolution
        inside = (gx >= 0) & (gx <= nx - 1) & (gy >= 0) & (gy <= ny - 1)
        gx = np.clip(gx, 0, nx - 1)
        gy = np.clip(gy, 0, ny - 1)
        x0 = np.minimum(np.floor(gx).astype(np.int64), nx - 2)
        y0 = np.minimum(np.floor(gy).astype(np.int64), ny - 2)
        fx, fy = gx - x0, gy - y0
        v = (
            df[y0, x0] * (1 - fx) * (1 - fy)
            + df[y0, x0 + 1] * fx * (1 - fy)
            + df[y0 + 1, x0] * (1 - fx) * fy
            + df[y0 + 1, x0 + 1] * fx * fy
        )
        return np.where(inside, v, 0.0)

    def in_collision(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """The env's own exact footprint check at poses (x, y, yaw) of any broadcastable shape."""
        hits, _ = footprint_hits(
            self.occupancy, self.cell_size, self.origin, x, y, yaw, 0.5 * self.length, 0.5 * self.width
        )
        return hits


# ---------------------------------------------------------------------------------------------------
# the vectorized env


class NavigationVecEnv(VecEnv):
    """``n_envs`` navigation robots stepped together in NumPy (see the module docstring).

    :param n_envs: number of environments.
    :param seed: seed of the map-index stream (``instances=None``) and nothing else: the dynamics are
        deterministic.
    :param split: ``"train"`` or ``"eval"`` map stream (disjoint seed ranges).
    :param instances: fixed map indices; env ``j`` plays ``instances[j], instances[j + n_envs], ...``
        cycling. ``None``: each reset draws an index uniformly from the split's pool (``train_maps``
        for train, :data:`EVAL_INSTANCES` for eval).
    :param config: the task config; ``overrides`` are applied on top of it.
    :param user_maps: optional list of :class:`rtw.envs.maps.NavMap` (e.g. from
        :func:`rtw.envs.maps.load_grid`); when given, ``instances`` index into this list.
    """

    render_mode = "rgb_array"

    def __init__(
        self,
        n_envs: int,
        seed: int = 0,
        split: str = "train",
        instances: Sequence[int] | None = None,
        config: NavConfig | None = None,
        user_maps: Sequence[maps.NavMap] | None = None,
        **overrides: Any,
    ) -> None:
        if n_envs < 1:
            raise ValueError(f"n_envs must be >= 1, got {n_envs}")
        if split not in maps.SPLIT_IDS:
            raise ValueError(f"unknown split {split!r}; use one of {tuple(maps.SPLIT_IDS)}")
        base = config or NavConfig()
        cfg = NavConfig.from_overrides(**{**dataclasses.asdict(base), **overrides})
        self.cfg = cfg
        self.split = split
        self.user_maps = list(user_maps) if user_maps is not None else None
        if self.user_maps:
            self.pool_size = len(self.user_maps)
        else:
            self.pool_size = cfg.train_maps if split == "train" else EVAL_INSTANCES
        if instances is not None:
            instances = [int(i) for i in instances]
            if not instances:
                raise ValueError("instances must be a non-empty sequence of map indices or None")
            if min(instances) < 0 or (self.user_maps is not None and max(instances) >= len(self.user_maps)):
                raise ValueError(f"instances out of range: {instances}")
        self.instances = instances
        self._map_cfg = cfg.map_config
        # the world grid shape is fixed by the layout; all maps share it
        proto = self._load_map(0 if instances is None else instances[0])
        self.ny, self.nx = proto.shape
        self.cell_size = proto.cell_size
        self.origin = proto.origin
        self.corner = (proto.origin[0] - proto.cell_size / 2, proto.origin[1] - proto.cell_size / 2)
        n_cells = self.ny * self.nx
        self._offsets = np.arange(n_envs, dtype=np.int64) * n_cells
        self._occ = np.zeros(n_envs * n_cells, dtype=bool)
        self._squares = np.zeros(4 * n_envs * n_cells, dtype=np.uint8)  # 4 quadrant tables
        self._qstride = n_envs * n_cells
        self._maps: list[maps.NavMap] = [proto] * n_envs
        nb = cfg.n_beams
        fov = math.radians(cfg.fov_deg)
        if cfg.fov_deg < 360:
            self.beam_angles = np.linspace(-fov / 2, fov / 2, nb)
        else:
            self.beam_angles = np.linspace(-np.pi, np.pi, nb, endpoint=False)
        self._beam_cos, self._beam_sin = np.cos(self.beam_angles), np.sin(self.beam_angles)
        obs_dim = nb + 4
        g = 2.0
        low = np.concatenate([np.zeros(nb), [-g, -g, -1.0, -1.0]]).astype(np.float32)
        high = np.concatenate([np.ones(nb), [g, g, 1.0, 1.0]]).astype(np.float32)
        observation_space = spaces.Box(low, high, (obs_dim,), np.float32)
        action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        super().__init__(n_envs, observation_space, action_space)
        n = n_envs
        self.pose = np.zeros((n, 3))
        self.goal = np.zeros((n, 2))
        self.last_action = np.zeros((n, 2))
        self.steps = np.zeros(n, dtype=np.int64)
        self.path_len = np.zeros(n)
        self.dist = np.zeros(n)
        self.best_dist = np.zeros(n)
        self.instance = np.zeros(n, dtype=np.int64)
        self.episodes = np.zeros(n, dtype=np.int64)  # episodes started per env (for fixed instances)
        self.ranges = np.zeros((n, nb))
        self.path = np.zeros((n, cfg.max_steps + 1, 2))
        self._actions: np.ndarray | None = None
        self.seed(seed)
        self._obs = np.zeros((n, obs_dim), dtype=np.float32)

    # ----- maps --------------------------------------------------------------------------------------

    def _load_map(self, index: int) -> maps.NavMap:
        if self.user_maps is not None:
            return self.user_maps[index]
        return maps.get_map(self.split, index, self._map_cfg, self.cfg.robot_radius)

    def _next_index(self, i: int) -> int:
        if self.instances is not None:
            k = i + int(self.episodes[i]) * self.num_envs
            return self.instances[k % len(self.instances)]
        return int(self._rng.integers(self.pool_size))

    def _reset_envs(self, idx: np.ndarray) -> None:
        """Start new episodes in envs ``idx`` (the only per-env Python loop)."""
        n_cells = self.ny * self.nx
        for i in idx:
            index = self._next_index(int(i))
            m = self._load_map(index)
            if m.shape != (self.ny, self.nx) or m.cell_size != self.cell_size:
                raise ValueError(
                    f"map {index} has shape {m.shape} / cell {m.cell_size} m; this env's world is "
                    f"{(self.ny, self.nx)} / {self.cell_size} m"
                )
            sl = slice(int(i) * n_cells, (int(i) + 1) * n_cells)
            self._occ[sl] = m.occupancy.ravel()
            sq = m.forward_squares().reshape(4, n_cells)
            for q in range(4):
                self._squares[q * self._qstride + sl.start : q * self._qstride + sl.stop] = sq[q]
            self._maps[int(i)] = m
            self.instance[i] = index
            self.episodes[i] += 1
            self.pose[i] = m.start
            self.goal[i] = m.goal
        self.last_action[idx] = 0.0
        self.steps[idx] = 0
        self.path_len[idx] = 0.0
        d = np.hypot(self.goal[idx, 0] - self.pose[idx, 0], self.goal[idx, 1] - self.pose[idx, 1])
        self.dist[idx] = d
        self.best_dist[idx] = d
        self.path[idx, 0] = self.pose[idx, :2]

    # ----- observation -------------------------------------------------------------------------------

    def _lidar(self, idx: np.ndarray) -> np.ndarray:
        p = self.pose[idx]
        c, s = np.cos(p[:, 2:3]), np.sin(p[:, 2:3])
        cb, sb = self._beam_cos, self._beam_sin  # beam directions by the angle-sum identities
        return cast_rays(
            self._squares,
            self._qstride,
            self.nx,
            self.cell_size,
            self.corner,
            p[:, 0:1],
            p[:, 1:2],
            c * cb - s * sb,
            s * cb + c * sb,
            self._offsets[idx, None],
            self.cfg.range_max,
        )

    def _start_ranges(self, idx: np.ndarray) -> np.ndarray:
        """Lidar at the start pose of each env's map, cast once per map and beam layout, then cached."""
        cfg = self.cfg
        key = (cfg.n_beams, cfg.fov_deg, cfg.range_max)
        missing = [int(i) for i in idx if key not in self._maps[i].start_ranges]
        if missing:
            cast = self._lidar(np.asarray(missing))
            for i, r in zip(missing, cast, strict=True):
                self._maps[i].start_ranges[key] = r
        return np.stack([self._maps[i].start_ranges[key] for i in idx])

    def _observe(self, idx: np.ndarray, at_start: bool = False) -> None:
        cfg = self.cfg
        self.ranges[idx] = self._start_ranges(idx) if at_start else self._lidar(idx)
        yaw = self.pose[idx, 2]
        gx = self.goal[idx, 0] - self.pose[idx, 0]
        gy = self.goal[idx, 1] - self.pose[idx, 1]
        c, s = np.cos(yaw), np.sin(yaw)
        g = np.stack([c * gx + s * gy, -s * gx + c * gy], axis=1) / cfg.goal_obs_scale
        o = self._obs
        o[idx, : cfg.n_beams] = self.ranges[idx] / cfg.range_max
        o[idx, cfg.n_beams : cfg.n_beams + 2] = np.clip(g, -2.0, 2.0)
        o[idx, cfg.n_beams + 2 :] = self.last_action[idx]

    # ----- VecEnv API --------------------------------------------------------------------------------

    def reset(self) -> np.ndarray:
        """Start a new episode in every env; returns observations (n_envs, obs_dim) float32."""
        if self._seeds[0] is not None:
            self.seed(self._seeds[0])
        self._reset_seeds()
        self.episodes[:] = 0
        idx = np.arange(self.num_envs)
        self._reset_envs(idx)
        self._observe(idx)
        self.reset_infos = [{"instance": int(k)} for k in self.instance]
        return self._obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def _check_actions(self, actions: np.ndarray | None) -> np.ndarray:
        if actions is None:
            raise RuntimeError("step_wait called without step_async")
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, 2):
            a = a.reshape(self.num_envs, 2) if a.size == 2 * self.num_envs else a
        if a.shape != (self.num_envs, 2):
            raise ValueError(f"actions must have shape ({self.num_envs}, 2), got {np.shape(actions)}")
        bad = ~np.all(np.isfinite(a), axis=1)
        if bad.any():
            raise ValueError(f"non-finite action for env index {np.flatnonzero(bad).tolist()}: {a[bad].tolist()}")
        return np.clip(a, -1.0, 1.0)

    def _advance(self, a: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray, np.ndarray]:
        """Move every robot one control period; returns (reward, terms, terminated, truncated)."""
        cfg = self.cfg
        v = (a[:, 0] + 1.0) * 0.5 * cfg.v_max
        w = a[:, 1] * cfg.omega_max
        x, y, yaw = self.pose[:, 0], self.pose[:, 1], self.pose[:, 2]
        k = cfg.collision_substeps
        frac = np.arange(1, k + 1) / k  # substep fractions of dt
        th = yaw[:, None] + w[:, None] * cfg.dt * frac[None, :]
        # exact unicycle arcs (straight line when omega ~ 0)
        small = np.abs(w) < 1e-6
        w_safe = np.where(small, 1.0, w)[:, None]
        xs = np.where(
            small[:, None],
            x[:, None] + v[:, None] * cfg.dt * frac * np.cos(yaw)[:, None],
            x[:, None] + v[:, None] / w_safe * (np.sin(th) - np.sin(yaw)[:, None]),
        )
        ys = np.where(
            small[:, None],
            y[:, None] + v[:, None] * cfg.dt * frac * np.sin(yaw)[:, None],
            y[:, None] - v[:, None] / w_safe * (np.cos(th) - np.cos(yaw)[:, None]),
        )
        hits, clear = footprint_hits(
            self._occ,
            self.cell_size,
            self.origin,
            xs,
            ys,
            th,
            0.5 * cfg.length,
            0.5 * cfg.width,
            cfg.safety_distance,
            env_offset=np.repeat(self._offsets, k).reshape(-1, k),
            grid_shape=(self.ny, self.nx),
        )
        collided = hits.any(axis=1)
        self.pose[:, 0], self.pose[:, 1] = xs[:, -1], ys[:, -1]
        self.pose[:, 2] = (th[:, -1] + np.pi) % (2 * np.pi) - np.pi
        self.path_len += v * cfg.dt
        self.steps += 1
        self.last_action[:] = a
        self.path[np.arange(self.num_envs), np.minimum(self.steps, cfg.max_steps)] = self.pose[:, :2]
        d_prev = self.dist
        d = np.hypot(self.goal[:, 0] - self.pose[:, 0], self.goal[:, 1] - self.pose[:, 1])
        self.dist = d
        reached = (d <= cfg.goal_radius) & ~collided
        safe = (clear.min(axis=1) >= cfg.safety_distance) & ~collided
        if cfg.safety_mode == "progress":
            safety = cfg.safety_coef * np.maximum(self.best_dist - d, 0.0) * safe
        else:
            safety = cfg.safety_coef * cfg.dt * safe
        self.best_dist = np.minimum(self.best_dist, d)
        terms = {
            "goal": cfg.goal_reward * reached,
            "collision": cfg.collision_reward * collided,
            "progress": cfg.progress_coef * (d_prev - d),
            "safety": safety.astype(np.float64),
        }
        reward = terms["goal"] + terms["collision"] + terms["progress"] + terms["safety"]
        terminated = collided | reached
        truncated = (self.steps >= cfg.max_steps) & ~terminated
        self._collided, self._reached = collided, reached
        return reward, terms, terminated, truncated

    def _episode_metrics(self, i: int) -> dict[str, float]:
        m = self._maps[i]
        cfg = self.cfg
        t = float(self.steps[i] * cfg.dt)
        diff = m.difficulty()
        return {
            "success": float(self._reached[i]),
            "time_s": t,
            "dist_to_goal_m": float(self.dist[i]),
            "avg_speed_mps": float(self.path_len[i] / t) if t > 0 else 0.0,
            "collision": float(self._collided[i]),
            "timeout": float(not (self._reached[i] or self._collided[i])),
            "instance": float(self.instance[i]),
            "clearance_m": diff["clearance_m"],
            "path_length_m": diff["path_length_m"],
            "dist_closest_obstacle_m": diff["dist_closest_obstacle_m"],
            "tortuosity": diff["tortuosity"],
            "dispersion": diff["dispersion"],
            "optimal_time_s": diff["path_length_m"] / cfg.v_max,
        }

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        a = self._check_actions(self._actions)
        self._actions = None
        reward, terms, terminated, truncated = self._advance(a)
        done = terminated | truncated
        all_idx = np.arange(self.num_envs)
        self._observe(all_idx)
        k0, k1, k2, k3 = _INFO_KEYS
        cols = [terms[t].tolist() for t in REWARD_SPEC.terms]
        # dict displays: ~6x faster than dict(zip(...)) per env
        infos: list[dict[str, Any]] = [{k0: a, k1: b, k2: c, k3: d} for a, b, c, d in zip(*cols, strict=True)]
        ended = np.flatnonzero(done)
        if ended.size:
            for i in ended:
                info = infos[i]
                info["terminal_observation"] = self._obs[i].copy()
                info["TimeLimit.truncated"] = bool(truncated[i])
                info["is_success"] = bool(self._reached[i])
                info["metrics"] = self._episode_metrics(int(i))
            self._reset_envs(ended)
            self._observe(ended, at_start=True)
        return self._obs.copy(), reward.astype(np.float32), done, infos

    def seed(self, seed: int | None = None) -> list[int | None]:
        """Reseed the map-index stream; takes effect at the next resets."""
        self._seed = seed
        self._rng = np.random.default_rng(seed)
        return [seed] * self.num_envs

    def close(self) -> None:
        pass

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Attributes of the vec env; per-env arrays (first axis ``n_envs``) are indexed per env."""
        value = getattr(self, attr_name)
        idx = self._indices(indices)
        if isinstance(value, np.ndarray) and value.ndim >= 1 and value.shape[0] == self.num_envs:
            return [value[i] for i in idx]
        return [value for _ in idx]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute; per-env arrays are set for ``indices`` only, anything else for all envs."""
        current = getattr(self, attr_name, None)
        if isinstance(current, np.ndarray) and current.ndim >= 1 and current.shape[0] == self.num_envs:
            current[self._indices(indices)] = value
        else:
            setattr(self, attr_name, value)

    _ENV_METHODS = ("planner_view", "render_rgb", "map_of")

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list:
        """Per-env methods: ``planner_view``, ``render_rgb``, ``map_of`` (each takes the env index first)."""
        if method_name not in self._ENV_METHODS:
            raise AttributeError(f"unknown env method {method_name!r}; available: {self._ENV_METHODS}")
        fn = getattr(self, method_name)
        return [fn(i, *method_args, **method_kwargs) for i in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False] * len(self._indices(indices))

    def get_images(self) -> list[np.ndarray]:
        return [self.render_rgb(i) for i in range(self.num_envs)]

    # ----- per-env views -----------------------------------------------------------------------------

    def map_of(self, i: int) -> maps.NavMap:
        """The map env ``i`` is playing."""
        return self._maps[i]

    def planner_view(self, i: int) -> NavPlannerView:
        """Privileged map, distance field, pose, goal and limits of env ``i`` (:class:`NavPlannerView`)."""
        m = self._maps[i]
        cfg = self.cfg
        return NavPlannerView(
            distance_field=m.distance_field(),
            df_resolution=m.df_resolution,
            df_origin=m.df_origin,
            pose=tuple(float(v) for v in self.pose[i]),
            goal=tuple(float(v) for v in self.goal[i]),
            goal_radius=cfg.goal_radius,
            robot_radius=cfg.robot_radius,
            v_max=cfg.v_max,
            omega_max=cfg.omega_max,
            dt=cfg.dt,
            occupancy=m.occupancy,
            cell_size=m.cell_size,
            origin=m.origin,
            length=cfg.length,
            width=cfg.width,
            instance=int(self.instance[i]),
        )

    def render_rgb(self, i: int, px_per_cell: int = 12) -> np.ndarray:
        """(H, W, 3) uint8 image of env ``i``: map, path so far, lidar rays, robot footprint, goal."""
        cfg = self.cfg
        m = self._maps[i]
        s = px_per_cell / m.cell_size  # pixels per metre
        occ = np.kron(m.occupancy, np.ones((px_per_cell, px_per_cell), dtype=bool))
        img = np.where(occ[..., None], np.uint8(40), np.uint8(235)).repeat(3, axis=2).astype(np.uint8)
        h, w = occ.shape

        def to_px(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            cx = ((np.asarray(x) - self.corner[0]) * s).astype(int)
            cy = ((np.asarray(y) - self.corner[1]) * s).astype(int)
            ok = (cx >= 0) & (cx < w) & (cy >= 0) & (cy < h)
            return cy[ok], cx[ok]

        # goal disc
        gy, gx = np.mgrid[0:h, 0:w]
        wx = self.corner[0] + (gx + 0.5) / s
        wy = self.corner[1] + (gy + 0.5) / s
        img[np.hypot(wx - self.goal[i, 0], wy - self.goal[i, 1]) <= cfg.goal_radius] = (120, 200, 120)
        # lidar rays
        x, y, yaw = self.pose[i]
        t = np.linspace(0, 1, 60)
        ang = yaw + self.beam_angles
        rx = x + np.cos(ang)[:, None] * self.ranges[i][:, None] * t
        ry = y + np.sin(ang)[:, None] * self.ranges[i][:, None] * t
        img[to_px(rx.ravel(), ry.ravel())] = (250, 160, 60)
        # path so far
        n = int(min(self.steps[i], cfg.max_steps)) + 1
        p = self.path[i, :n]
        if n > 1:
            seg = np.linspace(0, 1, 10)
            px_ = (p[:-1, None, 0] + (p[1:, None, 0] - p[:-1, None, 0]) * seg).ravel()
            py_ = (p[:-1, None, 1] + (p[1:, None, 1] - p[:-1, None, 1]) * seg).ravel()
            img[to_px(px_, py_)] = (60, 90, 220)
        # footprint
        c, sn = math.cos(yaw), math.sin(yaw)
        lx = (wx - x) * c + (wy - y) * sn
        ly = -(wx - x) * sn + (wy - y) * c
        img[(np.abs(lx) <= cfg.length / 2) & (np.abs(ly) <= cfg.width / 2)] = (200, 40, 40)
        return img[::-1].copy()  # y up


def make_vec(
    n_envs: int,
    seed: int,
    split: str = "train",
    instances: Sequence[int] | None = None,
    **overrides: Any,
) -> NavigationVecEnv:
    """The registry entry point (see :func:`rtw.envs.make`): ``overrides`` are :class:`NavConfig` fields."""
    return NavigationVecEnv(n_envs=n_envs, seed=seed, split=split, instances=instances, **overrides)


class NavigationEnv(gym.Env):
    """A single navigation robot as a ``gymnasium.Env`` (one :class:`NavigationVecEnv` instance inside).

    ``reset(seed=...)`` reseeds the map stream; episodes end with ``terminated`` (goal or collision) or
    ``truncated`` (timeout). ``info`` carries the same ``reward_<term>`` and end-of-episode entries.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        split: str = "train",
        instances: Sequence[int] | None = None,
        render_mode: str | None = None,
        **overrides: Any,
    ) -> None:
        self._venv = NavigationVecEnv(1, seed=0, split=split, instances=instances, **overrides)
        self.observation_space = self._venv.observation_space
        self.action_space = self._venv.action_space
        self.render_mode = render_mode
        self._started = False

    @property
    def cfg(self) -> NavConfig:
        return self._venv.cfg

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        v = self._venv
        if seed is not None:
            v.seed(seed)
            v.episodes[:] = 0
        elif not self._started:
            v.seed(int(self.np_random.integers(2**31)))
        self._started = True
        idx = np.arange(1)
        v._reset_envs(idx)
        v._observe(idx)
        return v._obs[0].copy(), {"instance": int(v.instance[0])}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        v = self._venv
        a = v._check_actions(np.asarray(action, dtype=np.float64).reshape(1, 2))
        reward, terms, terminated, truncated = v._advance(a)
        idx = np.arange(1)
        v._observe(idx)
        info: dict[str, Any] = {f"reward_{t}": float(terms[t][0]) for t in REWARD_SPEC.terms}
        if terminated[0] or truncated[0]:
            info["is_success"] = bool(v._reached[0])
            info["metrics"] = v._episode_metrics(0)
        return v._obs[0].copy(), float(reward[0]), bool(terminated[0]), bool(truncated[0]), info

    def render(self) -> np.ndarray:
        return self._venv.render_rgb(0)

    def planner_view(self) -> NavPlannerView:
        return self._venv.planner_view(0)
