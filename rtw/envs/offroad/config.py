"""The off-road task's configuration: every coefficient, threshold and limit (:class:`OffroadConfig`),
re-exported by :mod:`rtw.envs.offroad.env`."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from rtw.checks import check_fields
from rtw.envs.offroad.terrain import TerrainConfig


@dataclass(frozen=True)
class OffroadConfig:
    """Every coefficient, threshold and limit of the off-road task (SI units unless named)."""

    # terrain
    terrain: str = "rock_fields"
    """Terrain generator: ``"rock_fields"`` (boulder fields on gentle ground, the default) or
    ``"hills_v1"`` (the first task's hills and domes); see :mod:`rtw.envs.offroad.terrain`."""
    difficulty: float = 1.0
    """Terrain difficulty (0 flat, 1 the default terrain); see :class:`TerrainConfig`."""
    goal_distance_m: tuple[float, float] | None = None
    """Range of the start-to-goal straight-line distance; ``None``: the generator's default
    (rock_fields 24-28 m, hills_v1 8-10 m)."""
    terrain_params: dict[str, Any] | None = None
    """Other :class:`TerrainConfig` fields to change (e.g. ``{"field_radius_m": [1, 2]}``)."""
    train_pool: int | None = None
    """Train instances are drawn from ``[0, train_pool)``; ``None`` = an unbounded stream."""
    terrain_repeats: int = 4
    """Training draws a fresh train terrain with probability ``1 / terrain_repeats`` and otherwise
    replays one of the terrains in the env's cache (uniformly), so each is played ~this many times
    and its generation (~6 ms) is paid once per that many episodes. 1: a fresh terrain every reset."""
    terrain_cache: int = 8
    """Generated terrains (and their PyBullet height lists) an env keeps, least recently used dropped
    first. The heightfield upload (~7 ms) is paid on every change of terrain: several heightfield
    bodies in one client would avoid it, but switching between them changes PyBullet's contact
    ordering and so the physics (measured), which a replay must not."""
    # control and physics
    control_dt: float = 0.1
    """Control period (s): 10 Hz."""
    physics_hz: int = 100
    """Physics steps per second (``control_dt * physics_hz`` must be an integer)."""
    solver_iterations: int = 10
    """PyBullet constraint-solver iterations per physics step."""
    v_max: float = 4.0
    """Largest speed command (m/s)."""
    max_steer: float = 0.5
    """Largest steering angle (rad)."""
    wheel_torque_nm: float = 2.5
    """Torque limit of each wheel's velocity motor (N·m)."""
    steer_force: float = 10.0
    """Force limit of the steering position motors."""
    wheel_friction: float = 0.8
    """Lateral friction coefficient of wheels and ground."""
    contact_stiffness: float = 1e4
    """Wheel contact stiffness (N/m)."""
    contact_damping: float = 2e2
    """Wheel contact damping (N·s/m)."""
    terrain_margin_m: float = 0.05
    """Collision margin of the heightfield: the contact surface is the grid inflated by this, which
    rounds the triangle edges (without it the car bounces on them: 4 deg tilt noise at 4 m/s)."""
    settle_steps: int = 20
    """Physics steps at zero command after a reset, to let the car settle on its wheels."""
    body_collision: bool = False
    """Give the chassis a collision box (0.405 × 0.20 × 0.06 m, the chassis mesh's bounds; mass and
    inertia unchanged), so the body hits rocks taller than its ~2 cm ground clearance (the box's
    underside is 3 cm below the 5 cm wheel axles). Off: only the wheels and the two sensor boxes on
    top (12.5 cm above the ground) collide, as in the rock-field quick runs."""
    # episode
    goal_radius_m: float = 1.0
    """The goal is reached within this distance of the rear axle."""
    max_time_s: float = 60.0
    """Timeout (truncation)."""
    rollover_deg: float = 70.0
    """Rollover when the body's up-axis is tilted more than this from vertical."""
    stuck_time_s: float = 5.0
    """Stuck when the best distance to the goal has not improved by ``stuck_progress_m`` this long."""
    stuck_progress_m: float = 0.5
    """See ``stuck_time_s``."""
    # reward
    aux_per: str = "second"
    """How the speed, stall and tilt terms are paid: ``"step"``, the paper's listed values on every
    control step (+1 · v / v_max, -0.5, -0.5), or ``"second"``, those values per second of driving
    (× ``control_dt`` on each step: 10× smaller at 10 Hz; the rock-field quick runs)."""
    goal_bonus: float = 1000.0
    """Primary term on the goal step."""
    progress_coef: float = 5.0
    """Reward per metre gained towards the goal."""
    speed_coef: float = 1.0
    """Reward per step (or second, ``aux_per``) at ``v_max`` (scaled by speed / v_max)."""
    stall_penalty: float = 0.5
    """Penalty per step (or second) while not progressing (reported negative)."""
    stall_speed_mps: float = 0.3
    """Progress rate below which the stall term fires."""
    tilt_penalty: float = 0.5
    """Penalty per step (or second) while tilted beyond ``tilt_threshold_deg`` (reported negative)."""
    tilt_threshold_deg: float = 35.0
    """Roll/pitch threshold of the tilt term."""
    # observation
    patch_forward_m: tuple[float, float] = (-1.0, 4.0)
    """Range ahead of the rear axle covered by the elevation patch."""
    patch_lateral_m: tuple[float, float] = (-2.5, 2.5)
    """Range to the left (positive) covered by the elevation patch."""
    patch_shape: tuple[int, int] = (21, 21)
    """Patch points (forward, lateral): 0.25 m apart by default, finer than the smallest boulder."""
    patch_clip_m: float = 2.0
    """Relative heights are clipped to ± this."""
    far_patch_forward_m: tuple[float, float] | None = None
    """Range ahead of the rear axle of a second, coarser elevation patch (e.g. ``(4.5, 8.0)``) whose
    points follow the first patch's in the observation; ``None`` (or an empty list in a profile,
    which TOML needs to unset it): no far patch."""
    far_patch_lateral_m: tuple[float, float] = (-3.5, 3.5)
    """Lateral range of the far patch."""
    far_patch_shape: tuple[int, int] = (8, 15)
    """Far patch points (forward, lateral): 0.5 m apart by default."""
    obs_body_rates: bool = False
    """Append the body-frame angular rates (roll, pitch, yaw rate; rad/s, clipped to ±10) and the
    lateral and vertical body velocities (/ ``v_max``, clipped to ±1) to the observation."""
    goal_scale_m: float = 10.0
    """The goal in the vehicle frame is divided by this (and clipped to ±4)."""
    render_size: int = 256
    """Side (pixels) of :meth:`rtw.envs.offroad.env.OffroadEnv.render_rgb` images."""

    def __post_init__(self) -> None:
        n_sub = self.control_dt * self.physics_hz
        if self.control_dt <= 0 or self.physics_hz <= 0 or abs(n_sub - round(n_sub)) > 1e-9 or round(n_sub) < 1:
            raise ValueError(f"control_dt * physics_hz must be a positive integer, got {n_sub}")
        for name in ("v_max", "max_steer", "wheel_torque_nm", "goal_radius_m", "max_time_s", "stuck_time_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"OffroadConfig.{name} must be > 0, got {getattr(self, name)}")
        if not 0 < self.tilt_threshold_deg < 90 or not 0 < self.rollover_deg <= 180:
            raise ValueError("tilt_threshold_deg must be in (0, 90) and rollover_deg in (0, 180]")
        if self.train_pool is not None and self.train_pool < 1:
            raise ValueError(f"train_pool must be None or >= 1, got {self.train_pool}")
        if self.terrain_repeats < 1 or self.terrain_cache < 1:
            raise ValueError(
                f"terrain_repeats and terrain_cache must be >= 1, got {self.terrain_repeats}, {self.terrain_cache}"
            )
        if self.aux_per not in ("step", "second"):
            raise ValueError(f"OffroadConfig.aux_per must be 'step' or 'second', got {self.aux_per!r}")
        self.terrain_config()

    @property
    def substeps(self) -> int:
        """Physics steps per control step."""
        return int(round(self.control_dt * self.physics_hz))

    @property
    def n_patch(self) -> int:
        """Elevation points at the head of the observation (near patch, then far patch)."""
        n = self.patch_shape[0] * self.patch_shape[1]
        if self.far_patch_forward_m is not None:
            n += self.far_patch_shape[0] * self.far_patch_shape[1]
        return n

    @property
    def aux_scale(self) -> float:
        """Factor on the paper's speed, stall and tilt values per control step (``aux_per``)."""
        return 1.0 if self.aux_per == "step" else self.control_dt

    @property
    def obs_dim(self) -> int:
        return self.n_patch + 7 + (5 if self.obs_body_rates else 0)

    def terrain_config(self) -> TerrainConfig:
        """The terrain generator's configuration of this task."""
        extra = {k: tuple(v) if isinstance(v, list) else v for k, v in (self.terrain_params or {}).items()}
        if self.goal_distance_m is not None:
            extra["goal_distance_m"] = tuple(self.goal_distance_m)
        return TerrainConfig.preset(self.terrain, difficulty=self.difficulty, **extra)

    @classmethod
    def from_overrides(cls, base: OffroadConfig | None = None, **overrides: Any) -> OffroadConfig:
        """``base`` (default config) with fields replaced; unknown names raise ``TypeError``."""
        check_fields(cls, overrides)
        for k in (
            "goal_distance_m",
            "patch_forward_m",
            "patch_lateral_m",
            "patch_shape",
            "far_patch_forward_m",
            "far_patch_lateral_m",
            "far_patch_shape",
        ):
            if overrides.get(k) is not None:
                overrides[k] = tuple(overrides[k])
        if overrides.get("far_patch_forward_m") == ():
            overrides["far_patch_forward_m"] = None
        return replace(base or cls(), **overrides)
