"""What a planner (MPPI) may see of one navigation env: everything (:class:`NavPlannerView`: the map,
its distance field, pose and limits) or what the robot senses (:class:`NavSensorView`: its lidar scan,
pose, goal and limits, no map)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rtw.envs.navigation.footprint import footprint_hits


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


@dataclass(frozen=True)
class NavSensorView:
    """What the robot itself knows at one step of one env: its lidar scan, pose, goal and limits. No map.

    A planner given only this (:class:`rtw.mppi.local.NavLocalMPPIController`) cannot read the map:
    the view holds none of it.

    :param ranges: (n_beams,) lidar ranges [m], ``range_max`` where a beam hit nothing.
    :param beam_angles: (n_beams,) beam directions [rad] in the robot frame (0 = straight ahead).
    :param range_max: lidar range [m].
    :param pose: (x, y, yaw) of the robot [m, m, rad] (odometry / localisation).
    :param goal: (x, y) of the goal [m]; ``goal_radius`` success radius [m].
    :param robot_radius: circumscribed radius of the footprint [m].
    :param v_max: top speed [m/s]; ``omega_max`` top turn rate [rad/s]; ``dt`` control period [s].
    """

    ranges: np.ndarray
    beam_angles: np.ndarray
    range_max: float
    pose: tuple[float, float, float]
    goal: tuple[float, float]
    goal_radius: float
    robot_radius: float
    v_max: float
    omega_max: float
    dt: float

    def hits(self) -> np.ndarray:
        """(n_hits, 2) world positions [m] of the scan's returns (beams that hit something)."""
        x, y, yaw = self.pose
        ranges = np.asarray(self.ranges, dtype=np.float64)
        hit = ranges < self.range_max - 1e-6
        ang = yaw + np.asarray(self.beam_angles, dtype=np.float64)[hit]
        return np.stack([x + ranges[hit] * np.cos(ang), y + ranges[hit] * np.sin(ang)], axis=1)
