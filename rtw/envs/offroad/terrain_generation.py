"""Procedural terrain generators and their configuration (heights only; :mod:`rtw.envs.offroad.terrain`
wraps them in a :class:`~rtw.envs.offroad.terrain.Terrain`).

Generation (:meth:`~rtw.envs.offroad.terrain.Terrain.generate`), all relief amplitudes scaled by ``difficulty``
(0 = flat, 1 = the default terrain). Two generators, chosen by ``TerrainConfig.generator``:

``"rock_fields"`` (the default, ``TerrainConfig()``; docs/decisions.md, "The rock-field terrain"):
mostly gentle ground with fields of steep-sided boulders that a 1/10 car cannot climb (the wheel
radius is 5 cm) and that flip it when it hits them fast, with gaps and detours between the fields,
on a course long enough that a successful traversal takes well over 10 s:

- layout: start and goal on opposite sides of the map, ``goal_distance_m`` apart (24-28 m);
- hills: band-limited noise (wavelengths ~ 5-20 m) with median slope ``hill_slope_deg * difficulty``
  (6 deg), plus roughness bands of RMS ``rough_rms_m`` and ``fine_rms_m``;
- boulder fields: discs of radius ``field_radius_m`` scattered with ``field_density`` per square
  metre, each filled with ``field_rock_density`` boulders per square metre; with probability
  ``block_probability`` one field sits on the straight start-goal line (the calibration knob: a
  straight line at a fixed speed usually meets a field, a route around it exists);
- boulders: flat-topped mesas (radii ``rock_radius_m``, heights ``rock_height_m`` times difficulty)
  whose sides fall over the outer ``rock_edge`` fraction of their radius (side slopes 60-80 deg);
  a few also lie alone in the open (``scatter_density`` per square metre);
- flat pads around start and goal (no boulder within ``pad_radius_m + rock radius`` of either).

``"hills_v1"`` (the first off-road task, ``TerrainConfig.preset("hills_v1")``; kept so those results
stay reproducible, ``data/offroad_v1/``): steep hills and smooth domes on which, at difficulty 0.7,
driving straight at the goal at 3 m/s succeeds 88 % of the time:

- layout: start within ``start_radius_m`` of the map centre, goal ``goal_distance_m`` (8-10 m) away;
- hills: band-limited noise (wavelengths ~ 4-16 m) scaled so that its *median* slope is
  ``hill_slope_deg * difficulty``;
- multi-scale roughness: two finer noise bands (wavelengths ~ 1-2.5 m and ~ 0.45-0.9 m) with RMS
  heights ``rough_rms_m * difficulty`` and ``fine_rms_m * difficulty``;
- rocks: elliptic domes (radii 0.3-0.9 m, heights up to ``rock_height_m[1] * difficulty``), scattered
  with density ``rock_density * difficulty`` per square metre.

Both have a flat spawn pad around the start and a rim that rises at the map border so the car cannot
leave the map; two far corners are pinned at ``±pin_height_m`` so every terrain has the same vertical
range (PyBullet centres a heightfield on its height range, and keeps the first one's centre when the
data are replaced).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from rtw.checks import check_fields

GENERATORS = ("rock_fields", "hills_v1")


@dataclass(frozen=True)
class TerrainConfig:
    """Parameters of the procedural terrain generator (lengths in metres, angles in degrees).

    The defaults are the ``"rock_fields"`` generator's; :meth:`preset` gives the defaults of either
    generator. Fields marked with one generator's name are read by that generator only.
    """

    generator: str = "rock_fields"
    """``"rock_fields"`` (boulder fields on gentle ground) or ``"hills_v1"`` (the first task's)."""
    size_m: float = 36.0
    """Side of the square map; the map is centred on the world origin."""
    resolution_m: float = 0.2
    """Grid spacing."""
    difficulty: float = 1.0
    """Scales every relief amplitude and hazard density: 0 is flat, 1 the default terrain."""
    hill_slope_deg: float = 6.0
    """Median slope of the hill component at difficulty 1."""
    rough_rms_m: float = 0.02
    """RMS height of the mid-scale roughness (wavelengths ~ 1-2.5 m) at difficulty 1."""
    fine_rms_m: float = 0.01
    """RMS height of the fine roughness (wavelengths ~ 0.45-0.9 m) at difficulty 1."""
    rock_height_m: tuple[float, float] = (0.2, 0.5)
    """Boulder heights at difficulty 1 (uniform in the range); ``hills_v1``: dome heights are uniform in
    [0.25, 1] times the upper end."""
    rock_radius_m: tuple[float, float] = (0.2, 0.45)
    """rock_fields: range of the boulders' two semi-axes."""
    rock_edge: float = 0.3
    """rock_fields: the boulder's side falls from its flat top to the ground over this outer fraction
    of its radius."""
    field_radius_m: tuple[float, float] = (1.5, 3.0)
    """rock_fields: range of the boulder fields' radii."""
    field_density: float = 0.01
    """rock_fields: boulder fields per square metre of the playable area at difficulty 1."""
    field_rock_density: float = 1.0
    """rock_fields: boulders per square metre inside a field at difficulty 1."""
    block_fields: int = 2
    """rock_fields: fields that may sit on the start-goal line (one in each of as many equal stretches
    of its middle 60 %), each with probability ``block_probability``."""
    block_probability: float = 0.75
    """rock_fields: probability (times min(difficulty, 1)) that a blocking field is placed."""
    scatter_density: float = 0.01
    """rock_fields: lone boulders per square metre outside the fields at difficulty 1."""
    rock_density: float = 0.1
    """hills_v1: rocks per square metre at difficulty 1."""
    goal_distance_m: tuple[float, float] = (24.0, 28.0)
    """Range of the straight-line start-to-goal distance."""
    start_radius_m: float = 1.0
    """rock_fields: the midpoint of start and goal lies within this distance of the map centre;
    hills_v1: the start does."""
    start_heading_noise_deg: float = 30.0
    """Start heading = direction to the goal plus a uniform offset within ± this."""
    pad_radius_m: float = 1.2
    """Radius of the flattened spawn pad (blended out over another radius)."""
    rim_width_m: float = 2.5
    """Width of the border band in which the rim rises."""
    rim_height_m: float = 2.5
    """Height the rim adds at the map edge."""
    pin_height_m: float = 8.0
    """Two far corners are pinned at -pin and +pin; all other heights are clipped inside."""

    def __post_init__(self) -> None:
        if self.generator not in GENERATORS:
            raise ValueError(f"unknown terrain generator {self.generator!r}; known generators are {GENERATORS}")
        if self.size_m <= 0 or self.resolution_m <= 0 or self.size_m / self.resolution_m < 8:
            raise ValueError(f"terrain needs size_m > 8 * resolution_m > 0, got {self.size_m}, {self.resolution_m}")
        if not np.isfinite(self.difficulty) or self.difficulty < 0:
            raise ValueError(f"difficulty must be finite and >= 0, got {self.difficulty}")
        for name in ("rock_height_m", "rock_radius_m", "field_radius_m", "goal_distance_m"):
            lo, hi = getattr(self, name)
            if not 0 <= lo <= hi:
                raise ValueError(f"TerrainConfig.{name} must be a range 0 <= lo <= hi, got {getattr(self, name)}")
        if not 0 < self.rock_edge <= 1 or not 0 <= self.block_probability <= 1:
            raise ValueError("rock_edge must be in (0, 1] and block_probability in [0, 1]")
        lo, hi = self.goal_distance_m
        reach = self.start_radius_m + (hi / 2 if self.generator == "rock_fields" else hi) + self.rim_width_m
        if not 0 < lo or reach >= self.size_m / 2:
            raise ValueError(
                f"goal_distance_m {self.goal_distance_m} + start_radius_m + rim_width_m must fit in half the map "
                f"({self.size_m / 2} m)"
            )

    @classmethod
    def preset(cls, generator: str = "rock_fields", **overrides) -> TerrainConfig:
        """The defaults of ``generator`` with ``overrides`` (field names) replaced."""
        if generator not in GENERATORS:
            raise ValueError(f"unknown terrain generator {generator!r}; known generators are {GENERATORS}")
        check_fields(cls, overrides)
        base = dict(_HILLS_V1) if generator == "hills_v1" else {}
        return cls(**{**base, **overrides, "generator": generator})


_HILLS_V1 = dict(
    size_m=30.0,
    hill_slope_deg=25.0,
    rough_rms_m=0.075,
    fine_rms_m=0.025,
    rock_density=0.1,
    rock_height_m=(0.125, 0.5),
    goal_distance_m=(8.0, 10.0),
    start_radius_m=1.5,
    start_heading_noise_deg=45.0,
)
"""The ``hills_v1`` generator's defaults where they differ from the dataclass defaults."""


def build_heights(cfg: TerrainConfig, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Heights (n, n), start (2,), goal (2,) and start yaw (rad) of one terrain of ``cfg``'s generator,
    drawn from ``rng``."""
    return (_hills_v1 if cfg.generator == "hills_v1" else _rock_fields)(cfg, rng)


# --------------------------------------------------------------------- generators
def _grid(cfg: TerrainConfig) -> tuple[int, np.ndarray, np.ndarray]:
    """Number of grid points per side and the world coordinates ``X, Y`` (n, n) of the grid."""
    n = int(round(cfg.size_m / cfg.resolution_m)) + 1
    c = (np.arange(n) - (n - 1) / 2) * cfg.resolution_m
    X, Y = np.meshgrid(c, c, indexing="ij")
    return n, X, Y


def _noise_bands(rng: np.random.Generator, n: int, res: float) -> Callable[[float, float], np.ndarray]:
    """``band(lam_lo, lam_hi)``: unit-RMS noise (n, n) with wavelengths in [lam_lo, lam_hi] metres, all
    bands cut from one white-noise spectrum."""
    m = 1 << int(np.ceil(np.log2(n + 32)))  # periodic FFT grid (power of 2), cropped to n
    white = np.fft.rfft2(rng.standard_normal((m, m)))
    k = np.hypot(np.fft.fftfreq(m, d=res)[:, None], np.fft.rfftfreq(m, d=res)[None, :])  # cycles per metre

    def band(lam_lo: float, lam_hi: float) -> np.ndarray:
        mask = (k >= 1 / lam_hi) & (k <= 1 / lam_lo)
        field = np.fft.irfft2(white * mask, s=(m, m))[:n, :n]
        return field / (field.std() + 1e-12)

    return band


def _scaled_hills(band: np.ndarray, res: float, slope_deg: float) -> np.ndarray:
    """``band`` scaled so that its median slope is ``slope_deg`` (0 gives flat ground)."""
    if slope_deg <= 0:
        return band * 0.0
    gx, gy = np.gradient(band, res)
    return band * (np.tan(np.deg2rad(slope_deg)) / np.median(np.hypot(gx, gy)))


def _stamp_rocks(
    n: int,
    res: float,
    centre: np.ndarray,
    radii: np.ndarray,
    theta: np.ndarray,
    height: np.ndarray,
    profile: Callable[[np.ndarray, np.ndarray], np.ndarray],
    window_m: float,
) -> np.ndarray:
    """Height field (n, n) of rocks (the maximum where they overlap), each an ellipse with semi-axes
    ``radii[r]`` (m, at most ``window_m``) turned by ``theta[r]`` (rad), its height
    ``height[r] * profile(u2, v2)`` at the squared normalised elliptic coordinates ``u2, v2`` (the
    profile is 0 where ``u2 + v2 >= 1``)."""
    rocks = np.zeros(n * n)
    if len(centre) == 0:
        return rocks.reshape(n, n)
    w = int(np.ceil(window_m / res))
    off = np.arange(-w, w + 1)
    ic = np.rint((centre + (n - 1) / 2 * res) / res).astype(int)
    ii = ic[:, 0, None, None] + off[None, :, None]  # (R, W, 1)
    jj = ic[:, 1, None, None] + off[None, None, :]  # (R, 1, W)
    dx = (ii - (n - 1) / 2) * res - centre[:, 0, None, None]
    dy = (jj - (n - 1) / 2) * res - centre[:, 1, None, None]
    c_, s_ = np.cos(theta)[:, None, None], np.sin(theta)[:, None, None]
    u = (dx * c_ + dy * s_) / radii[:, 0, None, None]
    v = (-dx * s_ + dy * c_) / radii[:, 1, None, None]
    h = height[:, None, None] * profile(u**2, v**2)
    flat_idx = np.broadcast_to(np.clip(ii, 0, n - 1) * n + np.clip(jj, 0, n - 1), h.shape)
    np.maximum.at(rocks, flat_idx.ravel(), h.ravel())
    return rocks.reshape(n, n)


def _pad_and_rim(
    cfg: TerrainConfig, X: np.ndarray, Y: np.ndarray, z: np.ndarray, pads: list[np.ndarray], level: float
) -> np.ndarray:
    """Blend flat pads (height ``level``) around ``pads`` points, add the border rim, set the height at
    ``pads[0]`` to 0, clip and pin two corners (see the module docstring)."""
    for centre in pads:
        rs = np.hypot(X - centre[0], Y - centre[1])
        w = np.clip(2 - rs / cfg.pad_radius_m, 0, 1)
        w = w * w * (3 - 2 * w)
        z = (1 - w) * z + w * level
    n, res = z.shape[0], cfg.resolution_m
    i_s, j_s = (np.rint((pads[0] + (n - 1) / 2 * res) / res)).astype(int)
    edge = np.minimum(cfg.size_m / 2 - np.abs(X), cfg.size_m / 2 - np.abs(Y))
    t = np.clip(1 - edge / cfg.rim_width_m, 0, 1)
    z = z - z[i_s, j_s] + cfg.rim_height_m * t**2
    z = np.clip(z, -cfg.pin_height_m + 0.5, cfg.pin_height_m - 0.5)
    z[0, 0], z[-1, -1] = -cfg.pin_height_m, cfg.pin_height_m
    return z


def _layout(cfg: TerrainConfig, rng: np.random.Generator) -> tuple[np.ndarray, float, np.ndarray, float]:
    """A point within ``start_radius_m`` of the centre, the start-goal distance, the unit vector from
    start to goal and the start yaw (rad), drawn in this order (both generators' first draws)."""
    r0 = cfg.start_radius_m * np.sqrt(rng.uniform())
    a0 = rng.uniform(-np.pi, np.pi)
    point = np.array([r0 * np.cos(a0), r0 * np.sin(a0)])
    dist = rng.uniform(*cfg.goal_distance_m)
    to_goal = rng.uniform(-np.pi, np.pi)
    yaw = to_goal + np.deg2rad(rng.uniform(-1, 1) * cfg.start_heading_noise_deg)
    return point, dist, np.array([np.cos(to_goal), np.sin(to_goal)]), yaw


def _rock_fields(cfg: TerrainConfig, rng: np.random.Generator):
    """Heights, start, goal and start yaw of a ``"rock_fields"`` terrain (see the module docstring)."""
    res, d = cfg.resolution_m, cfg.difficulty
    n, X, Y = _grid(cfg)

    # Layout: start and goal on opposite sides of a midpoint near the centre.
    mid, dist, u, yaw = _layout(cfg, rng)
    start, goal = mid - 0.5 * dist * u, mid + 0.5 * dist * u

    band = _noise_bands(rng, n, res)
    hills = _scaled_hills(band(5.0, 20.0), res, cfg.hill_slope_deg * d)
    z = hills + cfg.rough_rms_m * d * band(1.0, 2.5) + cfg.fine_rms_m * d * band(0.45, 0.9)

    # Boulder fields: one on the start-goal line with probability block_probability, others anywhere.
    half = cfg.size_m / 2 - cfg.rim_width_m
    n_fields = rng.poisson(cfg.field_density * d * (2 * half) ** 2)
    f_centre = rng.uniform(-half, half, size=(n_fields, 2))
    for b in range(cfg.block_fields):
        at = 0.2 + 0.6 * (b + rng.uniform()) / cfg.block_fields
        on_line = start + at * dist * u + rng.uniform(-1.0, 1.0) * np.array([-u[1], u[0]])
        if rng.uniform() < cfg.block_probability * min(d, 1.0):
            f_centre = np.vstack([on_line[None], f_centre])
    f_radius = rng.uniform(*cfg.field_radius_m, size=len(f_centre))
    counts = rng.poisson(cfg.field_rock_density * d * np.pi * f_radius**2)
    k = np.repeat(np.arange(len(f_centre)), counts)
    rr = f_radius[k] * np.sqrt(rng.uniform(size=len(k)))
    aa = rng.uniform(-np.pi, np.pi, size=len(k))
    centre = f_centre[k] + np.c_[rr * np.cos(aa), rr * np.sin(aa)]
    n_scatter = rng.poisson(cfg.scatter_density * d * (2 * half) ** 2)
    centre = np.vstack([centre, rng.uniform(-half, half, size=(n_scatter, 2))])
    radii = rng.uniform(*cfg.rock_radius_m, size=(len(centre), 2))
    theta = rng.uniform(0, np.pi, size=len(centre))
    height = d * rng.uniform(*cfg.rock_height_m, size=len(centre))
    # no boulder on the pads or in the rim
    keep = np.all(np.abs(centre) < half, axis=1)
    for pad in (start, goal):
        keep &= np.hypot(*(centre - pad).T) > 2 * cfg.pad_radius_m + radii.max(axis=1)
    edge = cfg.rock_edge

    def mesa(u2: np.ndarray, v2: np.ndarray) -> np.ndarray:
        return np.clip((1.0 - np.sqrt(u2 + v2)) / edge, 0.0, 1.0)

    rocks = _stamp_rocks(n, res, centre[keep], radii[keep], theta[keep], height[keep], mesa, cfg.rock_radius_m[1])
    z = z + rocks
    i_s, j_s = (np.rint((start + (n - 1) / 2 * res) / res)).astype(int)
    i_g, j_g = (np.rint((goal + (n - 1) / 2 * res) / res)).astype(int)
    level = 0.5 * (hills[i_s, j_s] + hills[i_g, j_g])
    return _pad_and_rim(cfg, X, Y, z, [start, goal], level), start, goal, yaw


def _hills_v1(cfg: TerrainConfig, rng: np.random.Generator):
    """Heights, start, goal and start yaw of a ``"hills_v1"`` terrain (see the module docstring)."""
    res, d = cfg.resolution_m, cfg.difficulty
    n, X, Y = _grid(cfg)

    # Layout first (it only needs the rng), so that the relief does not depend on it.
    start, dist, u, yaw = _layout(cfg, rng)
    goal = start + dist * u

    band = _noise_bands(rng, n, res)
    hills = _scaled_hills(band(4.0, 16.0), res, cfg.hill_slope_deg * d)
    z = hills + cfg.rough_rms_m * d * band(1.0, 2.5) + cfg.fine_rms_m * d * band(0.45, 0.9)

    # Rocks: elliptic domes added on top of the relief.
    n_rocks = rng.poisson(cfg.rock_density * d * cfg.size_m**2)
    half = cfg.size_m / 2 - cfg.rim_width_m
    centre = rng.uniform(-half, half, size=(n_rocks, 2))
    radii = rng.uniform(0.3, 0.9, size=(n_rocks, 2))
    th = rng.uniform(0, np.pi, size=n_rocks)
    hgt = cfg.rock_height_m[1] * d * rng.uniform(0.25, 1.0, size=n_rocks)

    def dome(u2: np.ndarray, v2: np.ndarray) -> np.ndarray:
        return np.sqrt(np.clip(1 - u2 - v2, 0, None))

    z = z + _stamp_rocks(n, res, centre, radii, th, hgt, dome, 0.9)
    i_s, j_s = (np.rint((start + (n - 1) / 2 * res) / res)).astype(int)
    return _pad_and_rim(cfg, X, Y, z, [start], hills[i_s, j_s]), start, goal, yaw
