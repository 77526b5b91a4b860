"""What a planner of the off-road task may see: the privileged state MPPI plans with."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rtw.envs.offroad.terrain import Terrain
from rtw.envs.offroad.vehicle_numpy import VehicleParams


@dataclass(frozen=True)
class OffroadPlannerView:
    """Privileged state for planners (MPPI): the terrain, the car's pose and limits.

    ``pose`` is the rear-axle ground point (PyBullet base origin) ``(x, y, z)`` in metres and the
    ZYX Euler angles ``(roll, pitch, yaw)`` in rad; ``speed`` the signed forward speed (m/s);
    ``goal`` ``(x, y)`` metres; the car reaches it within ``goal_radius`` metres. Actions map to
    ``steer = a0 * max_steer`` (rad) and ``speed_cmd = (a1 + 1) * v_max / 2`` (m/s), applied for
    ``dt`` seconds. ``vehicle_params`` are the identified defaults of :mod:`rtw.envs.offroad.vehicle_casadi`;
    ``body_collision`` whether the chassis collides (~2 cm clearance), as the env's config says.
    """

    terrain: Terrain
    pose: tuple[float, float, float, float, float, float]
    speed: float
    goal: tuple[float, float]
    goal_radius: float
    max_steer: float
    v_max: float
    dt: float
    tilt_threshold_rad: float
    vehicle_params: VehicleParams = field(default_factory=VehicleParams)
    body_collision: bool = False

    @property
    def state(self) -> np.ndarray:
        """The vehicle-model state ``(x, y, yaw, v)`` of :mod:`rtw.envs.offroad.vehicle_casadi`, shape (4,)."""
        return np.array([self.pose[0], self.pose[1], self.pose[5], self.speed])
