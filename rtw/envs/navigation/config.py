"""What the navigation task is: its reward terms, episode metrics, held-out set and :class:`NavConfig`."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from rtw.checks import check_fields
from rtw.envs.navigation.maps import MapConfig
from rtw.method.rewards import RewardSpec

REWARD_SPEC = RewardSpec("goal", ("collision", "progress", "safety"))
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

RENAMED = {
    "range_max": "range_max_m",
    "length": "length_m",
    "width": "width_m",
    "dt": "control_dt",
    "time_limit": "max_time_s",
    "goal_radius": "goal_radius_m",
    "safety_distance": "safety_distance_m",
    "goal_obs_scale": "goal_scale_m",
    "min_clearance": "map_config.min_clearance_m",
    "fill_low": "map_config.fill_range",
    "fill_high": "map_config.fill_range",
    "smooth_low": "map_config.smooth_range",
    "smooth_high": "map_config.smooth_range",
    "map_seed": "map_config.seed",
}
"""Former :class:`NavConfig` field names -> their names now (unit suffixes; the map generation fields
live in ``map_config`` only). Old names are rejected with a message that names the new one."""


@dataclass(frozen=True)
class NavConfig:
    """Everything that defines the navigation task."""

    n_beams: int = 72
    """Lidar beams over the field of view (720 in the paper profile)."""
    fov_deg: float = 270.0
    """Lidar field of view, centred on the heading."""
    range_max_m: float = 5.0
    """Lidar range clip; observations are ranges / range_max_m."""
    length_m: float = 0.42
    """Robot footprint length along the heading (Jackal 0.42 m)."""
    width_m: float = 0.33
    """Robot footprint width (Jackal 0.33 m)."""
    v_max: float = 2.0
    """Top forward speed (m/s); v = (a0 + 1) / 2 * v_max, so v in [0, v_max]."""
    omega_max: float = math.pi
    """Top turn rate (rad/s); omega = a1 * omega_max."""
    control_dt: float = 0.1
    """Control period (s)."""
    collision_substeps: int = 2
    """Footprint checks per control period (poses along the motion)."""
    max_time_s: float = 40.0
    """Episode timeout (truncation, ``TimeLimit.truncated``)."""
    goal_radius_m: float = 0.5
    """Success when the robot centre is this close to the goal."""
    goal_reward: float = 20.0
    """Primary term on success."""
    collision_reward: float = -2.0
    """Collision term (the episode ends)."""
    progress_coef: float = 2.0
    """Progress term per metre of distance to goal gained (1/m)."""
    safety_coef: float = 1.0
    """Safety term per metre of new progress made while safe (1/m), or per second of safe time with
    ``safety_mode="time"`` (1/s)."""
    safety_distance_m: float = 0.35
    """The robot is "safe" while its centre is at least this far from every obstacle surface; the
    default is the circumscribed radius (0.27 m) plus 0.08 m."""
    safety_mode: str = "progress"
    """``"progress"`` (default, see :mod:`rtw.envs.navigation`) or ``"time"``."""
    goal_scale_m: float = 8.0
    """The goal position in the robot frame is divided by this in the observation."""
    train_maps: int = 2000
    """Size of the training map pool; each reset without fixed instances draws an index uniformly from
    it (maps are generated on first use and cached)."""
    map_config: MapConfig = MapConfig()
    """How the maps are generated and laid out (fill, smoothing, guaranteed clearance, seed)."""

    def __post_init__(self) -> None:
        positive = ("n_beams", "range_max_m", "length_m", "width_m", "v_max", "omega_max", "control_dt", "max_time_s")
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
        if not isinstance(self.map_config, MapConfig):
            raise TypeError(f"NavConfig.map_config must be a MapConfig, got {type(self.map_config).__name__}")

    @property
    def robot_radius(self) -> float:
        """Circumscribed radius of the footprint (m)."""
        return 0.5 * math.hypot(self.length_m, self.width_m)

    @property
    def max_steps(self) -> int:
        return int(round(self.max_time_s / self.control_dt))

    @classmethod
    def from_overrides(cls, base: NavConfig | None = None, **overrides: Any) -> NavConfig:
        """``base`` (default config) with fields replaced; unknown names raise ``TypeError`` naming them.

        ``map_config`` may be a :class:`MapConfig` or a table of its fields (as in a profile or a saved
        ``config.json``), laid over the base's map config.
        """
        check_fields(cls, overrides, renamed=RENAMED)
        base = base or cls()
        table = overrides.get("map_config")
        if isinstance(table, Mapping):
            check_fields(MapConfig, table, prefix="map_config: ")
            values = {k: tuple(v) if isinstance(v, list) else v for k, v in table.items()}
            overrides["map_config"] = dataclasses.replace(base.map_config, **values)
        return dataclasses.replace(base, **overrides)
