"""Procedural vertically challenging terrain: a seeded heightfield with slopes, roughness and rocks.

A :class:`Terrain` is a regular grid of heights (metres) with a bilinear surface between the grid
points. The same object serves the PyBullet env (which builds its heightfield collision shape from
the grid), the MPPI cost and the vehicle model (:mod:`rtw.envs.offroad.vehicle_casadi`), so all three see the same
surface: :meth:`Terrain.height` is exact bilinear interpolation of the grid, the surface PyBullet's
heightfield triangles approximate to within the cell diagonal.

Conventions: world frame x, y on the ground plane, z up, metres. ``heights[i, j]`` is the height at
``x = x0 + i * resolution``, ``y = y0 + j * resolution``. Roll and pitch are the ZYX Euler angles
(the convention of ``pybullet.getEulerFromQuaternion``) of a body whose x axis points along the
heading ``yaw`` and whose z axis is the surface normal: uphill along the heading gives *negative*
pitch (nose up), terrain rising to the vehicle's left gives *positive* roll.

Instances are deterministic from ``(split, index)`` only: the generator seeds NumPy from
``SeedSequence([TERRAIN_SEED_TAG, split_id, index])``, so the ``"train"`` and ``"eval"`` splits
are disjoint streams, and instance ``i`` of a split is the same terrain for every caller.

Generation: :mod:`rtw.envs.offroad.terrain_generation` (the ``rock_fields`` and ``hills_v1`` generators and
:class:`TerrainConfig`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from rtw.checks import check_fields
from rtw.envs.offroad.terrain_generation import GENERATORS, TerrainConfig, build_heights

TERRAIN_SEED_TAG = 0x7E44A1
SPLIT_IDS = {"train": 0, "eval": 1}


class Terrain:
    """A heightfield on a regular grid with a bilinear surface, and the instance layout on it.

    :param heights: array (nx, ny) of heights in metres; ``heights[i, j]`` is at
        ``(x0 + i * resolution, y0 + j * resolution)``.
    :param resolution: grid spacing in metres.
    :param origin: world position ``(x0, y0)`` of ``heights[0, 0]``; default centres the grid on 0.
    :param start_xy: spawn position (metres), default the map centre.
    :param start_yaw: spawn heading (rad).
    :param goal_xy: goal position (metres), default 5 m ahead of the start along ``start_yaw``.
    :param name: a label (``"train/17"``) for logs.
    :param difficulty: the difficulty the terrain was generated with (informational).
    """

    def __init__(
        self,
        heights: np.ndarray,
        resolution: float,
        origin: tuple[float, float] | None = None,
        start_xy: tuple[float, float] | None = None,
        start_yaw: float = 0.0,
        goal_xy: tuple[float, float] | None = None,
        name: str = "custom",
        difficulty: float = float("nan"),
    ) -> None:
        h = np.ascontiguousarray(heights, dtype=np.float64)
        if h.ndim != 2 or min(h.shape) < 2:
            raise ValueError(f"heights must be a 2D array of at least 2 x 2, got shape {h.shape}")
        if not np.all(np.isfinite(h)):
            raise ValueError("heights contain NaN or inf")
        if not resolution > 0:
            raise ValueError(f"resolution must be > 0, got {resolution}")
        self.heights = h
        self.heights.flags.writeable = False
        self.resolution = float(resolution)
        nx, ny = h.shape
        if origin is None:
            origin = (-(nx - 1) * resolution / 2, -(ny - 1) * resolution / 2)
        self.origin = (float(origin[0]), float(origin[1]))
        self.start_xy = (
            (0.5 * (self.x_max + self.x_min), 0.5 * (self.y_max + self.y_min)) if start_xy is None else start_xy
        )
        self.start_xy = (float(self.start_xy[0]), float(self.start_xy[1]))
        self.start_yaw = float(start_yaw)
        if goal_xy is None:
            goal_xy = (self.start_xy[0] + 5 * np.cos(start_yaw), self.start_xy[1] + 5 * np.sin(start_yaw))
        self.goal_xy = (float(goal_xy[0]), float(goal_xy[1]))
        self.name = name
        self.difficulty = float(difficulty)
        self._flat = self.heights.ravel()

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_function(
        cls, f: Callable[[np.ndarray, np.ndarray], np.ndarray], size_m: float, resolution_m: float, **kwargs
    ) -> Terrain:
        """Sample ``f(x, y)`` (vectorized, metres) on a square grid of side ``size_m`` centred on 0."""
        n = int(round(size_m / resolution_m)) + 1
        c = (np.arange(n) - (n - 1) / 2) * resolution_m
        X, Y = np.meshgrid(c, c, indexing="ij")
        return cls(np.asarray(f(X, Y), dtype=np.float64) * np.ones_like(X), resolution_m, **kwargs)

    @classmethod
    def generate(cls, split: str, index: int, config: TerrainConfig | None = None, **overrides) -> Terrain:
        """Instance ``index`` of ``split`` (``"train"`` or ``"eval"``), deterministic from both only.

        :param config: generator parameters; ``overrides`` replace single fields (e.g. ``difficulty=0.5``).
        """
        if split not in SPLIT_IDS:
            raise ValueError(f"unknown split {split!r}; use one of {tuple(SPLIT_IDS)}")
        if int(index) != index or index < 0:
            raise ValueError(f"terrain index must be a non-negative integer, got {index!r}")
        cfg = config or TerrainConfig()
        if overrides:
            check_fields(TerrainConfig, overrides)
            cfg = dataclasses.replace(cfg, **overrides)
        rng = np.random.default_rng(np.random.SeedSequence([TERRAIN_SEED_TAG, SPLIT_IDS[split], int(index)]))
        z, start, goal, yaw = build_heights(cfg, rng)
        return cls(
            z,
            cfg.resolution_m,
            start_xy=(start[0], start[1]),
            start_yaw=float(np.arctan2(np.sin(yaw), np.cos(yaw))),
            goal_xy=(goal[0], goal[1]),
            name=f"{split}/{int(index)}",
            difficulty=cfg.difficulty,
        )

    # ----------------------------------------------------------------- geometry
    @property
    def shape(self) -> tuple[int, int]:
        return self.heights.shape

    @property
    def x_min(self) -> float:
        return self.origin[0]

    @property
    def y_min(self) -> float:
        return self.origin[1]

    @property
    def x_max(self) -> float:
        return self.origin[0] + (self.heights.shape[0] - 1) * self.resolution

    @property
    def y_max(self) -> float:
        return self.origin[1] + (self.heights.shape[1] - 1) * self.resolution

    @property
    def x_grid(self) -> np.ndarray:
        """Grid x coordinates (metres), shape (nx,)."""
        return self.origin[0] + np.arange(self.heights.shape[0]) * self.resolution

    @property
    def y_grid(self) -> np.ndarray:
        """Grid y coordinates (metres), shape (ny,)."""
        return self.origin[1] + np.arange(self.heights.shape[1]) * self.resolution

    def inside(self, x: np.ndarray, y: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """True where ``(x, y)`` lies at least ``margin`` metres inside the map."""
        x, y = np.asarray(x), np.asarray(y)
        return (
            (x >= self.x_min + margin)
            & (x <= self.x_max - margin)
            & (y >= self.y_min + margin)
            & (y <= self.y_max - margin)
        )

    def _cells(self, x: np.ndarray, y: np.ndarray):
        """Lower-left flat index and fractional offsets of the cells holding (x, y) (clamped to the map)."""
        nx, ny = self.heights.shape
        inv = 1.0 / self.resolution
        fx = np.clip((np.asarray(x, dtype=np.float64) - self.origin[0]) * inv, 0.0, nx - 1.0)
        fy = np.clip((np.asarray(y, dtype=np.float64) - self.origin[1]) * inv, 0.0, ny - 1.0)
        i = np.minimum(fx.astype(np.intp), nx - 2)
        j = np.minimum(fy.astype(np.intp), ny - 2)
        return i * ny + j, fx - i, fy - j

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Surface height (metres) at world points, bilinear in the grid; clamped to the map edge."""
        k, tx, ty = self._cells(x, y)
        ny = self.heights.shape[1]
        h = self._flat
        h00, h01 = h.take(k), h.take(k + 1)
        h10, h11 = h.take(k + ny), h.take(k + (ny + 1))
        a = h00 + (h01 - h00) * ty
        return a + (h10 + (h11 - h10) * ty - a) * tx

    def gradient(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Surface gradient ``(dh/dx, dh/dy)`` (dimensionless) of the bilinear surface at world points."""
        k, tx, ty = self._cells(x, y)
        ny = self.heights.shape[1]
        h = self._flat
        h00, h01, h10, h11 = h[k], h[k + 1], h[k + ny], h[k + ny + 1]
        gx = ((h10 - h00) * (1 - ty) + (h11 - h01) * ty) / self.resolution
        gy = ((h01 - h00) * (1 - tx) + (h11 - h10) * tx) / self.resolution
        return gx, gy

    def normal(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Unit surface normal (pointing up) at world points, shape ``x.shape + (3,)``."""
        gx, gy = self.gradient(x, y)
        n = np.stack([-gx, -gy, np.ones_like(gx)], axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def slopes_along(
        self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, length: float = 0.0, width: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """Surface slope ``(forward, left)`` (rise over run) along the heading ``yaw`` and to its left.

        With ``length``/``width`` > 0 they are finite differences between the footprint's front and
        rear (left and right) edge midpoints, centred on ``(x, y)`` — the tilt of a vehicle of that
        size resting on the surface; with 0 they are the surface gradient at the point.
        """
        c, s = np.cos(yaw), np.sin(yaw)
        if length > 0 and width > 0:  # one batched lookup of the four edge midpoints
            fc, fs, wc, ws = 0.5 * length * c, 0.5 * length * s, 0.5 * width * c, 0.5 * width * s
            h = self.height(np.stack([x + fc, x - fc, x - ws, x + ws]), np.stack([y + fs, y - fs, y + wc, y - wc]))
            return (h[0] - h[1]) / length, (h[2] - h[3]) / width
        if length > 0:
            g_f = (
                self.height(x + 0.5 * length * c, y + 0.5 * length * s)
                - self.height(x - 0.5 * length * c, y - 0.5 * length * s)
            ) / length
        else:
            gx, gy = self.gradient(x, y)
            g_f = gx * c + gy * s
        if width > 0:
            g_l = (
                self.height(x - 0.5 * width * s, y + 0.5 * width * c)
                - self.height(x + 0.5 * width * s, y - 0.5 * width * c)
            ) / width
        else:
            gx, gy = self.gradient(x, y)
            g_l = -gx * s + gy * c
        return g_f, g_l

    def roll_pitch(
        self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, length: float = 0.0, width: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """Roll and pitch (rad, ZYX Euler as PyBullet reports them) of a body resting on the surface.

        The body's x axis points along ``yaw`` (its Euler yaw), its z axis along the surface normal;
        see :meth:`slopes_along` for ``length``/``width`` (a footprint) versus a point contact.
        Closed form: ``pitch = -atan(g_f)``, ``roll = atan(g_l / sqrt(1 + g_f**2))`` with the forward
        and left slopes ``g_f``, ``g_l``.
        """
        g_f, g_l = self.slopes_along(x, y, yaw, length, width)
        return np.arctan(g_l / np.sqrt(1.0 + g_f**2)), -np.arctan(g_f)

    def patch(
        self,
        x: float,
        y: float,
        yaw: float,
        forward: tuple[float, float] = (-1.0, 3.0),
        lateral: tuple[float, float] = (-2.0, 2.0),
        shape: tuple[int, int] = (11, 11),
        relative: bool = True,
    ) -> np.ndarray:
        """Elevation patch in the vehicle frame, shape ``shape`` = (n_forward, n_lateral), metres.

        Entry ``[a, b]`` is the height at body-frame point ``(forward[0] + a * df, lateral[0] + b * dl)``
        (x ahead, y to the left) on a regular grid spanning the two ranges; ``relative`` subtracts the
        height under ``(x, y)``.
        """
        u = np.linspace(forward[0], forward[1], shape[0])[:, None]
        v = np.linspace(lateral[0], lateral[1], shape[1])[None, :]
        c, s = np.cos(yaw), np.sin(yaw)
        h = self.height(x + u * c - v * s, y + u * s + v * c)
        if relative:
            h = h - self.height(x, y)
        return h

    def slope_deg_percentiles(self, q: Sequence[float] = (50, 90), margin: float | None = None) -> np.ndarray:
        """Percentiles of the grid slope (degrees) inside the playable area (rim excluded)."""
        gx, gy = np.gradient(self.heights, self.resolution)
        slope = np.rad2deg(np.arctan(np.hypot(gx, gy)))
        m = int((3.0 if margin is None else margin) / self.resolution)
        return np.percentile(slope[m:-m, m:-m], q)

    def __repr__(self) -> str:
        return (
            f"Terrain({self.name}, {self.shape[0]}x{self.shape[1]} @ {self.resolution} m, "
            f"difficulty={self.difficulty}, start={self.start_xy}, goal={self.goal_xy})"
        )


__all__ = ["GENERATORS", "SPLIT_IDS", "TERRAIN_SEED_TAG", "Terrain", "TerrainConfig"]
