"""BARN-style obstacle maps for the confined-space navigation task, with a guaranteed clearance.

A map is a 30 x 30 grid of 0.15 m cells (a 4.5 m x 4.5 m obstacle field) grown by a cellular automaton
in the style of the BARN benchmark (Perille et al., 2020): random fill, then smoothing passes where a
cell becomes occupied with >= ``birth`` occupied neighbours (of 8) and free with <= ``death``.

World layout (metres, x is the direction of travel)::

    y = 4.5  +--wall---------------------------------------------------+
             |  start (-2.25, 2.25) ->   [ 4.5 m x 4.5 m field ]   goal (5.75, 2.25)
    y = 0    +--wall---------------------------------------------------+
            x=-3.0                    x=0           x=4.5               x=6.6

The field spans the full width between the side walls, so the robot has to cross it. A generated map
is kept only if start and goal are connected by a path whose centre line stays at least
``min_clearance_m`` metres from every obstacle surface. A bare flood fill at the robot's radius accepts
maps with millimetres to spare, which no learned policy crosses; the clearance makes every kept map
feasible with a margin, and each map records its own clearance (the widest path's narrowest point)
and BARN's difficulty metrics so results can be reported per difficulty band.

Maps are deterministic in ``(split, index)`` (and the generation parameters): training and evaluation
maps come from disjoint ``numpy.random.SeedSequence`` streams. ``load_grid`` places a user's own
occupancy grid (e.g. a BARN ``.npy`` file) into the same layout.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from scipy import ndimage
from scipy.sparse.csgraph import dijkstra

from rtw.envs.navigation.gridpaths import grid_graph, trace_path

SPLIT_IDS = {"train": 0, "eval": 1}
_FINE = 3  # distance-field sub-cells per map cell (0.15 m / 3 = 0.05 m)


@dataclass(frozen=True)
class MapConfig:
    """Generation parameters of BARN-style maps and of the world around them."""

    field_cells: int = 30
    """Obstacle field size in cells (square), 30 in BARN."""
    cell_size_m: float = 0.15
    """Cell edge length, 0.15 m in BARN."""
    fill_range: tuple[float, float] = (0.15, 0.30)
    """(low, high) initial fill fraction of the cellular automaton, drawn uniformly per map."""
    smooth_range: tuple[int, int] = (2, 4)
    """(low, high) number of smoothing passes, inclusive, drawn per map."""
    birth: int = 5
    """A cell becomes occupied with at least this many occupied neighbours (of 8)."""
    death: int = 1
    """A cell becomes free with at most this many occupied neighbours."""
    min_clearance_m: float = 0.30
    """A map is kept only if a start-goal path exists whose points all lie at least this far from every
    obstacle surface (robot centre to obstacle)."""
    start_offset_m: float = 2.25
    """Distance from the start to the field's near edge."""
    goal_distance_m: float = 8.0
    """Distance from start to goal, straight ahead."""
    back_margin_m: float = 0.75
    """Free space behind the start before the back wall."""
    goal_margin_m: float = 0.85
    """Free space beyond the goal before the far wall."""
    max_tries: int = 1000
    """Rejection-sampling attempts per map before giving up with an error."""
    seed: int = 20250101
    """Base entropy of the map streams (shared by all users of a split)."""

    def __post_init__(self) -> None:
        lo, hi = self.fill_range
        if not 0.0 <= lo <= hi < 1.0:
            raise ValueError(f"fill_range must satisfy 0 <= low <= high < 1, got {self.fill_range}")
        if not 0 <= self.smooth_range[0] <= self.smooth_range[1]:
            raise ValueError(f"smooth_range must satisfy 0 <= low <= high, got {self.smooth_range}")
        if self.cell_size_m <= 0 or self.field_cells < 1:
            raise ValueError(
                f"cell_size_m and field_cells must be positive, got {self.cell_size_m}, {self.field_cells}"
            )
        if self.min_clearance_m < 0:
            raise ValueError(f"min_clearance_m must be >= 0, got {self.min_clearance_m}")


@dataclass
class NavMap:
    """One world: the obstacle field framed by walls, with start, goal and difficulty metrics.

    Grids are indexed ``[iy, ix]``; cell ``[iy, ix]`` has its centre at
    ``origin + (ix * cell_size, iy * cell_size)``.

    :param occupancy: (ny, nx) bool, True = occupied (walls included).
    :param cell_size: cell edge (m).
    :param origin: (x, y) of the centre of cell [0, 0] (m).
    :param start: (x, y, yaw) start pose (m, m, rad).
    :param goal: (x, y) goal position (m).
    :param split: ``"train"``, ``"eval"`` or ``"user"``.
    :param index: index within the split (-1 for user maps).
    :param clearance_m: the widest start-goal path's narrowest point: distance (m) from the path to the
        nearest obstacle surface, on the 0.05 m distance-field grid.
    :param path_length_m: shortest start-goal path length (m) for a point kept ``path_clearance`` away
        from obstacles (the lower of ``clearance_m`` and the robot's circumscribed radius).
    :param metrics: BARN difficulty metrics: ``dist_closest_obstacle_m`` (mean distance to the nearest
        obstacle along the shortest path), ``tortuosity`` (path length / straight start-goal distance),
        ``dispersion`` (mean number of free/occupied alternations along 16 rays of 1.5 m from path
        points), ``fill`` (occupied fraction of the field), plus the generation draw.
    """

    occupancy: np.ndarray
    cell_size: float
    origin: tuple[float, float]
    start: tuple[float, float, float]
    goal: tuple[float, float]
    split: str
    index: int
    clearance_m: float = 0.0
    path_length_m: float = 0.0
    metrics: dict[str, float] = field(default_factory=dict)
    _df: np.ndarray | None = field(default=None, repr=False)
    _fsq: np.ndarray | None = field(default=None, repr=False)
    start_ranges: dict = field(default_factory=dict, repr=False)  # lidar at the start, per beam layout

    @property
    def shape(self) -> tuple[int, int]:
        return self.occupancy.shape

    @property
    def df_resolution(self) -> float:
        """Resolution (m) of :meth:`distance_field`."""
        return self.cell_size / _FINE

    @property
    def df_origin(self) -> tuple[float, float]:
        """(x, y) of the centre of distance-field cell [0, 0] (m)."""
        r = self.df_resolution
        return (self.origin[0] - self.cell_size / 2 + r / 2, self.origin[1] - self.cell_size / 2 + r / 2)

    def distance_field(self) -> np.ndarray:
        """(ny * 3, nx * 3) float32: distance (m) from each 0.05 m sub-cell centre to the nearest obstacle
        surface (0 inside obstacles). Computed once, then cached."""
        if self._df is None:
            self._df = _distance_field(self.occupancy, self.cell_size)
        return self._df

    def forward_squares(self) -> np.ndarray:
        """(4, ny, nx) uint8: per direction quadrant ``q = (dx >= 0) + 2 * (dy >= 0)``, the side (cells)
        of the largest fully free square that has this cell at its back corner and extends in the
        quadrant's direction (0 = occupied). A ray heading into quadrant ``q`` crosses it in one step."""
        if self._fsq is None:
            free = ~self.occupancy
            out = np.zeros((4,) + free.shape, dtype=np.uint8)
            for q in range(4):
                sx, sy = (1 if q & 1 else -1), (1 if q & 2 else -1)
                cur = free[::sy, ::sx].copy()  # oriented so that forward is +index on both axes
                total = cur.astype(np.uint8)
                while cur.any():  # a square of side s+1 = four overlapping squares of side s
                    nxt = np.zeros_like(cur)
                    nxt[:-1, :-1] = cur[:-1, :-1] & cur[1:, :-1] & cur[:-1, 1:] & cur[1:, 1:]
                    cur = nxt
                    total += cur
                out[q] = total[::sy, ::sx]
            self._fsq = out
        return self._fsq

    def difficulty(self) -> dict[str, float]:
        """The map's clearance, path length and difficulty metrics, as flat floats."""
        return {"clearance_m": self.clearance_m, "path_length_m": self.path_length_m, **self.metrics}


def seed_sequence(split: str, index: int, cfg: MapConfig) -> np.random.SeedSequence:
    """The entropy of map ``index`` of ``split``; train and eval streams are disjoint by construction."""
    if split not in SPLIT_IDS:
        raise ValueError(f"unknown split {split!r}; use one of {tuple(SPLIT_IDS)}")
    if index < 0:
        raise ValueError(f"map index must be >= 0, got {index}")
    return np.random.SeedSequence([cfg.seed, SPLIT_IDS[split], int(index)])


def cellular_automaton(rng: np.random.Generator, cfg: MapConfig) -> tuple[np.ndarray, dict[str, float]]:
    """One BARN-style field: (n, n) bool occupancy, and the draw (fill fraction, smoothing passes)."""
    n = cfg.field_cells
    fill = rng.uniform(*cfg.fill_range)
    passes = int(rng.integers(cfg.smooth_range[0], cfg.smooth_range[1] + 1))
    occ = rng.random((n, n)) < fill
    kernel = np.ones((3, 3), dtype=np.int32)
    kernel[1, 1] = 0
    for _ in range(passes):
        neigh = ndimage.convolve(occ.astype(np.int32), kernel, mode="constant", cval=0)
        occ = np.where(neigh >= cfg.birth, True, np.where(neigh <= cfg.death, False, occ))
    return occ, {"fill_draw": float(fill), "smooth_passes": float(passes)}


def build_world(field_occ: np.ndarray, cfg: MapConfig, split: str = "user", index: int = -1) -> NavMap:
    """Frame a field grid (ny, nx bool, ``cfg.cell_size_m`` cells, x = columns = travel direction) by walls.

    The field's lower-left corner is at (0, 0). Side walls run along the whole world; the start is
    ``start_offset_m`` before the field on its centre line, facing +x; the goal is ``goal_distance_m``
    ahead of the start.
    """
    field_occ = np.asarray(field_occ, dtype=bool)
    if field_occ.ndim != 2:
        raise ValueError(f"field grid must be 2-D, got shape {field_occ.shape}")
    cs = cfg.cell_size_m
    fy, fx = field_occ.shape
    pre = int(math.ceil((cfg.start_offset_m + cfg.back_margin_m) / cs - 1e-9))
    goal_x = -cfg.start_offset_m + cfg.goal_distance_m
    post_len = goal_x + cfg.goal_margin_m - fx * cs
    if goal_x <= fx * cs:
        raise ValueError(
            f"goal at x = {goal_x:.2f} m lies inside the {fx * cs:.2f} m long field; "
            "increase goal_distance_m or shorten the field"
        )
    post = int(math.ceil(post_len / cs - 1e-9))
    nx, ny = 1 + pre + fx + post + 1, fy + 2
    occ = np.zeros((ny, nx), dtype=bool)
    occ[0, :] = occ[-1, :] = True
    occ[:, 0] = occ[:, -1] = True
    occ[1 : 1 + fy, 1 + pre : 1 + pre + fx] = field_occ
    # cell [0, 0] is the back-left wall cell; the field's lower-left corner is at (0, 0)
    origin = (-(pre + 0.5) * cs, -0.5 * cs)
    y_mid = fy * cs / 2
    return NavMap(
        occupancy=occ,
        cell_size=cs,
        origin=(float(origin[0]), float(origin[1])),
        start=(-cfg.start_offset_m, y_mid, 0.0),
        goal=(goal_x, y_mid),
        split=split,
        index=index,
    )


def _distance_field(occ: np.ndarray, cs: float) -> np.ndarray:
    """Distance (m) from each sub-cell centre to the nearest occupied sub-cell's square (0 inside)."""
    fine = np.kron(occ, np.ones((_FINE, _FINE), dtype=bool))
    r = cs / _FINE
    if not fine.any():
        return np.full(fine.shape, np.inf, dtype=np.float32)
    _, (iy, ix) = ndimage.distance_transform_edt(~fine, return_indices=True)
    gy, gx = np.indices(fine.shape)
    # point-to-square distance to the nearest occupied sub-cell (by centre); exact to a few mm
    dx = np.maximum(np.abs(gx - ix) * r - r / 2, 0.0)
    dy = np.maximum(np.abs(gy - iy) * r - r / 2, 0.0)
    df = np.hypot(dx, dy)
    df[fine] = 0.0
    return df.astype(np.float32)


def _fine_index(m: NavMap, xy: tuple[float, float]) -> tuple[int, int]:
    ox, oy = m.df_origin
    r = m.df_resolution
    return int(round((xy[1] - oy) / r)), int(round((xy[0] - ox) / r))


def _bottleneck(df: np.ndarray, a: tuple[int, int], b: tuple[int, int]) -> float:
    """Largest t such that a and b are 4-connected through sub-cells with df >= t (widest path)."""
    levels = np.unique(df[df > 0])
    hi_cap = min(df[a], df[b])
    levels = levels[levels <= hi_cap]
    lo, hi = 0, len(levels) - 1
    best = 0.0
    while lo <= hi:
        mid = (lo + hi) // 2
        lab, _ = ndimage.label(df >= levels[mid])
        if lab[a] != 0 and lab[a] == lab[b]:
            best = float(levels[mid])
            lo = mid + 1
        else:
            hi = mid - 1
    return best


def _shortest_path(free: np.ndarray, a: tuple[int, int], b: tuple[int, int], r: float) -> np.ndarray:
    """8-connected shortest path over ``free`` sub-cells; returns (n, 2) [iy, ix] indices (empty if none)."""
    nx = free.shape[1]
    src_id, dst_id = a[0] * nx + a[1], b[0] * nx + b[1]
    _, pred = dijkstra(grid_graph(free, r, cut_corners=False), indices=src_id, return_predecessors=True)
    path = trace_path(pred, src_id, dst_id)
    return np.stack([path // nx, path % nx], axis=1)


def _dispersion(occ_fine: np.ndarray, pts: np.ndarray, r: float, n_rays: int = 16, length: float = 1.5) -> float:
    """Mean number of free/occupied alternations along ``n_rays`` rays of ``length`` m from each point."""
    ang = np.linspace(0, 2 * np.pi, n_rays, endpoint=False)
    steps = np.arange(1, int(length / r) + 1) * r
    ys = pts[:, None, None, 0] + np.sin(ang)[None, :, None] * steps / r
    xs = pts[:, None, None, 1] + np.cos(ang)[None, :, None] * steps / r
    iy = np.clip(np.round(ys).astype(int), 0, occ_fine.shape[0] - 1)
    ix = np.clip(np.round(xs).astype(int), 0, occ_fine.shape[1] - 1)
    samples = occ_fine[iy, ix]
    return float(np.mean(np.sum(samples[..., 1:] != samples[..., :-1], axis=-1)))


def analyse(m: NavMap, robot_radius: float) -> NavMap:
    """Fill in ``clearance_m``, ``path_length_m`` and ``metrics`` of ``m`` (in place) and return it.

    :param robot_radius: the shortest path keeps this far (m) from obstacles where the map allows
        (the robot's circumscribed radius), otherwise as far as the map's clearance.
    """
    df = m.distance_field()
    r = m.df_resolution
    a, b = _fine_index(m, m.start[:2]), _fine_index(m, m.goal)
    m.clearance_m = _bottleneck(df, a, b)
    path_clear = min(m.clearance_m, robot_radius)
    path = _shortest_path(df >= path_clear - 1e-6, a, b, r) if m.clearance_m > 0 else np.zeros((0, 2), int)
    if len(path) > 1:
        seg = np.hypot(*np.diff(path, axis=0).T) * r
        length = float(seg.sum())
        sub = path[::_FINE]
        fine_occ = df <= 0
        m.metrics = {
            "dist_closest_obstacle_m": float(np.mean(df[path[:, 0], path[:, 1]])),
            "tortuosity": length / float(np.hypot(m.goal[0] - m.start[0], m.goal[1] - m.start[1])),
            "dispersion": _dispersion(fine_occ, sub, r),
        }
        m.path_length_m = length
    else:
        m.metrics = {"dist_closest_obstacle_m": 0.0, "tortuosity": float("inf"), "dispersion": 0.0}
        m.path_length_m = float("inf")
    return m


def generate(split: str, index: int, cfg: MapConfig, robot_radius: float = 0.27) -> NavMap:
    """Map ``index`` of ``split``: the first cellular-automaton draw of its seed stream whose
    clearance is at least ``cfg.min_clearance_m``. Deterministic in ``(split, index, cfg)``."""
    rng = np.random.default_rng(seed_sequence(split, index, cfg))
    for attempt in range(cfg.max_tries):
        field_occ, draw = cellular_automaton(rng, cfg)
        m = build_world(field_occ, cfg, split, index)
        # cheap pre-check: is there a path at the clearance at all?
        df = m.distance_field()
        a, b = _fine_index(m, m.start[:2]), _fine_index(m, m.goal)
        lab, _ = ndimage.label(df >= cfg.min_clearance_m)
        if lab[a] == 0 or lab[a] != lab[b]:
            continue
        analyse(m, robot_radius)
        m.metrics.update(draw)
        m.metrics["fill"] = float(field_occ.mean())
        m.metrics["attempts"] = float(attempt + 1)
        m.forward_squares()  # the lidar's tables, built with the map (cached in it)
        return m
    raise RuntimeError(
        f"no {split} map {index} with clearance >= {cfg.min_clearance_m} m in {cfg.max_tries} tries; "
        "lower min_clearance_m or fill_range"
    )


_CACHE: dict[tuple, NavMap] = {}


def get_map(split: str, index: int, cfg: MapConfig, robot_radius: float = 0.27) -> NavMap:
    """Cached :func:`generate`: every caller in the process shares one copy of each map."""
    key = (cfg, robot_radius, split, int(index))
    m = _CACHE.get(key)
    if m is None:
        m = _CACHE[key] = generate(split, index, cfg, robot_radius)
    return m


def load_grid(
    path: str | Path | np.ndarray,
    cell_size: float = 0.15,
    cfg: MapConfig | None = None,
    robot_radius: float = 0.27,
    transpose: bool = False,
    min_clearance: float | None = None,
) -> NavMap:
    """Load a user's occupancy grid (``.npy`` file or array; 0 free, 1 occupied) as the obstacle field.

    Columns are the direction of travel (pass ``transpose=True`` for grids whose rows are). The grid is
    framed and laid out as generated maps are, with ``cell_size`` cells (m); its clearance and
    difficulty metrics are computed. Raises ``ValueError`` if the grid is not 2-D binary or if start and
    goal are not connected with at least ``min_clearance`` m (default: the robot's half width 0.165 m).
    """
    grid = np.load(path) if isinstance(path, (str, Path)) else np.asarray(path)
    if grid.ndim != 2:
        raise ValueError(f"occupancy grid must be 2-D, got shape {grid.shape}")
    if not np.all(np.isin(grid, (0, 1))):
        raise ValueError("occupancy grid must hold only 0 (free) and 1 (occupied)")
    if transpose:
        grid = grid.T
    base = cfg or MapConfig()
    cfg = MapConfig(**{**asdict(base), "cell_size_m": float(cell_size), "field_cells": int(grid.shape[1])})
    m = analyse(build_world(grid.astype(bool), cfg, "user", -1), robot_radius)
    m.metrics["fill"] = float(grid.mean())
    need = 0.165 if min_clearance is None else min_clearance
    if m.clearance_m < need:
        raise ValueError(
            f"start and goal of the loaded grid are connected with only {m.clearance_m:.3f} m clearance "
            f"(need >= {need:.3f} m for the robot to pass)"
        )
    return m
