"""The navigation MPPI as the paper ran it: a local planner that sees only what the robot senses.

:class:`NavLocalMPPIController` gets each env's :class:`rtw.envs.navigation.NavSensorView` (lidar scan,
pose, goal, limits; no map). Like a ROS local costmap, :class:`LocalCostmap` keeps the returns of the
last ``memory_steps`` scans in the world frame and rasterises them, every control step, into a grid
centred on the robot and large enough for the whole horizon; its Euclidean distance transform is the
clearance that :class:`rtw.mppi.nav.NavCost` reads (space never seen counts as free), and the goal cost is
the straight-line distance. Dynamics, sampler and the other cost terms are the privileged planner's
(:mod:`rtw.mppi.nav`): same K = 800, T = 20 (2.0 s).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy.ndimage import distance_transform_edt

from rtw.mppi.nav import NAV_MPPI_CONFIG, NavCost, NavCostWeights, unicycle_rollout, unicycle_step
from rtw.mppi.sampler import MPPI, MPPIConfig, MPPIController


@dataclass(frozen=True)
class LocalCostmapConfig:
    """The rolling obstacle memory of :class:`LocalCostmap`."""

    memory_steps: int = 10
    """Scans remembered, the current one included (1: the current scan only; 10 = 1 s at 10 Hz)."""
    resolution: float = 0.15
    """Cell size of the local grid (m; the nav maps' own cell size)."""
    margin: float = 0.5
    """Extent of the grid beyond the farthest point the horizon can reach at top speed (m)."""


@dataclass(frozen=True)
class _LocalGrid:
    """The local grid as :class:`NavCost` reads a planner view (duck-typed: no map, only scan returns)."""

    distance_field: np.ndarray
    df_resolution: float
    df_origin: tuple[float, float]
    goal: tuple[float, float]
    goal_radius: float
    robot_radius: float


class LocalCostmap:
    """Scan returns of the last ``memory_steps`` steps, rasterised around the robot into a distance field.

    :param half_extent: half the side of the square grid (m), centred on the robot at each update.
    """

    def __init__(self, config: LocalCostmapConfig, half_extent: float) -> None:
        if config.memory_steps < 1:
            raise ValueError(f"memory_steps must be >= 1, got {config.memory_steps}")
        self.config = config
        self.n = 2 * int(np.ceil(half_extent / config.resolution)) + 1  # odd: the robot's cell is the centre
        self._scans: deque[np.ndarray] = deque(maxlen=config.memory_steps)

    def update(self, view: Any) -> _LocalGrid:
        """Add the scan of ``view`` (a :class:`rtw.envs.navigation.view.NavSensorView`) and return the grid
        around its pose."""
        self._scans.append(view.hits())
        res, n = self.config.resolution, self.n
        x, y = view.pose[0], view.pose[1]
        cx, cy = np.round(x / res) * res, np.round(y / res) * res  # grid snapped to world multiples of res
        origin = (cx - (n // 2) * res, cy - (n // 2) * res)
        occupied = np.zeros((n, n), dtype=bool)
        pts = np.concatenate(self._scans) if self._scans else np.zeros((0, 2))
        if len(pts):
            ix = np.round((pts[:, 0] - origin[0]) / res).astype(np.int64)
            iy = np.round((pts[:, 1] - origin[1]) / res).astype(np.int64)
            keep = (ix >= 0) & (ix < n) & (iy >= 0) & (iy < n)
            occupied[iy[keep], ix[keep]] = True
        if occupied.any():
            df = distance_transform_edt(~occupied) * res
        else:
            df = np.full((n, n), n * res)
        return _LocalGrid(
            distance_field=df.astype(np.float32),
            df_resolution=res,
            df_origin=origin,
            goal=tuple(view.goal),
            goal_radius=float(view.goal_radius),
            robot_radius=float(view.robot_radius),
        )


class _LocalCost:
    """:class:`NavCost` on the latest local grid, rebuilt at every :meth:`update`."""

    def __init__(self, costmap: LocalCostmap, weights: NavCostWeights) -> None:
        self.costmap, self.weights = costmap, weights
        self._cost: NavCost | None = None

    def update(self, view: Any) -> None:
        self._cost = NavCost(self.costmap.update(view), self.weights)

    def __call__(self, states: np.ndarray, controls: np.ndarray) -> np.ndarray:
        if self._cost is None:
            raise RuntimeError("the local cost has no scan yet: call update(view) first")
        return self._cost(states, controls)


class NavLocalMPPIController(MPPIController):
    """Sensor-only navigation MPPI: obstacle cost from the robot's recent lidar scans, straight-line goal.

    Information used (from :class:`~rtw.envs.navigation.view.NavSensorView`): the current scan, the pose
    (odometry), the goal
    position and the robot's limits. Never the map. Inputs and action normalisation are those of
    :class:`rtw.mppi.nav.NavMPPIController`.

    :param config: MPPI settings (default :data:`rtw.mppi.nav.NAV_MPPI_CONFIG`).
    :param weights: cost weights (``geodesic`` is forced off: there is no map to plan on).
    :param costmap: the scan memory and local grid.
    :param seed: base seed, as :class:`rtw.mppi.nav.NavMPPIController`.
    """

    view = "sensor_view"

    def __init__(
        self,
        config: MPPIConfig | None = None,
        weights: NavCostWeights | None = None,
        costmap: LocalCostmapConfig | None = None,
        seed: int = 0,
    ) -> None:
        super().__init__(config if config is not None else replace(NAV_MPPI_CONFIG), seed)
        self.weights = replace(weights if weights is not None else NavCostWeights(), geodesic=False)
        self.costmap = costmap if costmap is not None else LocalCostmapConfig()

    def _build(self, view: Any, config: MPPIConfig) -> MPPI:
        dt = float(view.dt)
        v_max, w_max = float(view.v_max), float(view.omega_max)
        reach = v_max * dt * config.horizon + self.costmap.margin
        cost = _LocalCost(LocalCostmap(self.costmap, reach), self.weights)
        return MPPI(
            lambda s, u: unicycle_step(s, u, dt),
            cost,
            u_min=[0.0, -w_max],
            u_max=[v_max, w_max],
            config=config,
            u_init=[0.5 * v_max, 0.0],
            rollout=lambda s, u: unicycle_rollout(s, u, dt),
        )

    def _update(self, planner: MPPI, view: Any) -> None:
        planner.cost.update(view)

    def _state(self, view: Any) -> np.ndarray:
        return np.asarray(view.pose, dtype=np.float64)[:3]

    def _normalize(self, u: np.ndarray, view: Any) -> np.ndarray:
        return np.array([2.0 * u[0] / float(view.v_max) - 1.0, u[1] / float(view.omega_max)])
