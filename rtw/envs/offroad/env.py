"""Off-road mobility on vertically challenging terrain (paper, section IV-B), on PyBullet.

A 1/10-scale car (:mod:`rtw.envs.offroad.racecar`) drives from a spawn pad to a goal 24-28 m away (the
rock-field terrain; 8-10 m on ``hills_v1``) across a procedural heightfield (:mod:`rtw.envs.offroad.terrain`)
without rolling over or getting stuck. With ``body_collision`` its chassis collides too (~2 cm ground
clearance); without it only the wheels and the sensor boxes on top do. One PyBullet client per env
in ``p.DIRECT`` mode (GUI only on request).

Control at 10 Hz (``control_dt`` = 0.1 s) over ``physics_hz`` physics steps; action
``Box(-1, 1, (2,))``: ``steer = a0 * max_steer`` (rad, front wheels, position-controlled) and
``speed_cmd = (a1 + 1) * v_max / 2`` (m/s, all four wheels velocity-controlled with a torque limit).
Actions are clipped to [-1, 1]; a NaN or inf action raises ``ValueError`` naming the env index.

Observation (float32, flat): the elevation patch in the vehicle frame (heights relative to the
ground under the car, metres, clipped to ``±patch_clip_m``; ``patch_shape`` points over
``patch_forward_m`` × ``patch_lateral_m``, then the optional far patch), goal position in the
vehicle's heading frame / ``goal_scale_m`` (clipped to ±4), roll and pitch (rad), forward speed /
``v_max``, last action, and with ``obs_body_rates`` the body rates and lateral/vertical velocity.

Reward terms (``info["reward_<term>"]``, the paper's values; the env's reward is their sum):

- ``goal``: +1000 on the step that reaches the goal (within ``goal_radius_m``);
- ``progress``: +5 per metre of distance to the goal gained during the step (negative when receding);
- ``speed``: +1 × (forward speed clipped to [0, v_max]) / v_max;
- ``stall``: -0.5 while the step's progress rate is below ``stall_speed_mps``;
- ``tilt``: -0.5 while |roll| or |pitch| exceeds ``tilt_threshold_deg``;

speed, stall and tilt on every control step (``aux_per = "step"``) or per second of driving
(``"second"``, × 0.1 s per step: the rock-field quick runs). See ``docs/decisions.md``.

Episode ends at the goal (success), at a rollover (body up-axis tilted beyond ``rollover_deg``),
when stuck (the best distance to the goal has not improved by ``stuck_progress_m`` for
``stuck_time_s``), when the car leaves the map, or at the timeout ``max_time_s`` (truncation:
``info["TimeLimit.truncated"] = True``).

Physics: 100 Hz (10 substeps per control step, 10 solver iterations), wheels with soft contacts
(stiffness 1e4 N/m, damping 2e2 N·s/m) and smooth implicit cylinders (``URDF_USE_IMPLICIT_CYLINDER``;
the default mesh wheels are polygons), and a 5 cm collision margin on the heightfield, which rounds
its triangle edges. Measured (``benchmarks/offroad_env.py``, ``docs/benchmarks.md``): at 4 m/s on flat
terrain the p99 tilt noise is ~1.3 deg, against ~4 deg without the margin and 7-8 deg with mesh
wheels; 240 Hz would cost ~2.4x the CPU time. The contact surface lies ``terrain_margin_m`` above
the NumPy terrain; slopes, roll and pitch are unaffected.
"""

from __future__ import annotations

import functools
from collections import OrderedDict
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import pybullet as p
import pybullet_data
from pybullet_utils import bullet_client
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

from rtw.envs.offroad.config import OffroadConfig
from rtw.envs.offroad.racecar import STEERING, WHEEL_RADIUS, WHEELS, c_stdout_silenced, racecar_urdf
from rtw.envs.offroad.terrain import Terrain
from rtw.envs.offroad.vehicle_numpy import VehicleParams
from rtw.envs.offroad.view import OffroadPlannerView
from rtw.method.rewards import RewardSpec

REWARD_SPEC = RewardSpec("goal", ("progress", "speed", "stall", "tilt"))
METRICS: tuple[str, ...] = (
    "success",
    "time_s",
    "abs_roll_deg_mean",
    "abs_pitch_deg_mean",
    "abs_roll_deg_var",
    "abs_pitch_deg_var",
    "n_steps",
    "rollover",
    "stuck",
    "timeout",
    "instance",
    "dist_to_goal_m",
    "out_of_bounds",
)
EVAL_INSTANCES = 30
EVAL_POOL = 10_000
"""Instances of the eval split drawn when ``instances=None`` (the full held-out set is the first 30)."""


class OffroadEnv(gym.Env):
    """One car on one PyBullet client; see the module docstring for the task.

    :param config: task configuration (default :class:`OffroadConfig`).
    :param split: ``"train"`` or ``"eval"`` terrain split.
    :param instances: terrain indices to play in turn (cycling); ``None`` draws from the seeded stream.
    :param seed: seed of the instance stream.
    :param env_index: index of this env in its vector env (named in error messages).
    :param gui: open a PyBullet GUI instead of ``p.DIRECT``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        config: OffroadConfig | None = None,
        split: str = "train",
        instances: Sequence[int] | None = None,
        seed: int = 0,
        env_index: int = 0,
        gui: bool = False,
        render_mode: str | None = None,
    ) -> None:
        super().__init__()
        if split not in ("train", "eval"):
            raise ValueError(f"unknown split {split!r}; use 'train' or 'eval'")
        if instances is not None:
            instances = [int(i) for i in instances]
            if not instances or min(instances) < 0:
                raise ValueError(f"env {env_index}: instances must be a non-empty list of indices >= 0")
        self.cfg = config or OffroadConfig()
        self.split, self.instances, self.env_index = split, instances, env_index
        self.render_mode = render_mode
        self._rng = np.random.default_rng(np.random.SeedSequence([seed, env_index]))
        self._next_instance = 0
        self._terrain_cfg = self.cfg.terrain_config()
        self.terrain: Terrain | None = None
        self.instance = -1

        c = self.cfg
        rates = [-10, -10, -10, -1, -1] if c.obs_body_rates else []
        low = [np.full(c.n_patch, -c.patch_clip_m), [-4, -4, -np.pi, -np.pi, -1, -1, -1], rates]
        low = np.concatenate(low).astype(np.float32)
        self.observation_space = gym.spaces.Box(low, -low, dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)

        with c_stdout_silenced():  # PyBullet's C code prints "argv[0]=" on every connect
            self._p = bullet_client.BulletClient(connection_mode=p.GUI if gui else p.DIRECT)
        self._cid = self._p._client  # raw client id for the hot path (BulletClient wraps every call)
        self._p.setAdditionalSearchPath(pybullet_data.getDataPath())
        self._p.setGravity(0, 0, -9.81)
        self._p.setTimeStep(1.0 / c.physics_hz)
        self._p.setPhysicsEngineParameter(numSolverIterations=c.solver_iterations, numSubSteps=0)
        self._hf_shape = -1
        self._hf_body = -1
        self._hf_key: tuple = ()
        self._cache: OrderedDict[int, tuple[Terrain, list[float]]] = OrderedDict()  # least recent first
        # URDF_MERGE_FIXED_LINKS would save ~15 % of the physics time but drops the chassis' inertial
        # offset in pybullet 3.2 (centre of mass moves 14 cm back to the rear axle): not used.
        urdf = racecar_urdf(c.body_collision)
        self._car = self._p.loadURDF(urdf, [0, 0, 0.2], flags=p.URDF_USE_IMPLICIT_CYLINDER)
        joints = {self._p.getJointInfo(self._car, j)[1].decode(): j for j in range(self._p.getNumJoints(self._car))}
        if c.body_collision:  # PyBullet derives a link's inertia from its collision shapes: keep the original
            chassis = next(j for j in joints.values() if self._p.getJointInfo(self._car, j)[12] == b"chassis")
            self._p.changeDynamics(self._car, chassis, localInertiaDiagonal=[0.0, 0.0, 0.0])
        self._base_mass = float(self._p.getDynamicsInfo(self._car, -1)[0])  # kg, the URDF's base link
        self.wheel_joints = [joints[name] for name in WHEELS]
        self.steering_joints = [joints[name] for name in STEERING]
        grids = [(c.patch_forward_m, c.patch_lateral_m, c.patch_shape)]
        if c.far_patch_forward_m is not None:
            grids.append((c.far_patch_forward_m, c.far_patch_lateral_m, c.far_patch_shape))
        us, vs = [], []
        for fwd, lat, shape in grids:
            u = np.linspace(fwd[0], fwd[1], shape[0])[:, None]
            v = np.linspace(lat[0], lat[1], shape[1])[None, :]
            us.append(np.broadcast_to(u, shape).ravel())
            vs.append(np.broadcast_to(v, shape).ravel())
        self._patch_uv = (np.concatenate([*us, [0.0]]), np.concatenate([*vs, [0.0]]))
        for j in self.wheel_joints:
            self._p.changeDynamics(
                self._car,
                j,
                lateralFriction=c.wheel_friction,
                contactStiffness=c.contact_stiffness,
                contactDamping=c.contact_damping,
            )
        self._closed = False
        self._last_action = np.zeros(2)
        self._trail: list[tuple[float, float]] = []
        self._goal_marker: tuple[int, int] | None = None  # visual-only bodies, made by render_chase

    # ------------------------------------------------------------------ terrain
    def _pick_instance(self) -> int:
        if self.instances is not None:
            i = self.instances[self._next_instance % len(self.instances)]
            self._next_instance += 1
            return i
        if self.split == "eval":
            return int(self._rng.integers(0, EVAL_POOL))
        cached = sorted(self._cache)
        if self.cfg.terrain_repeats > 1 and cached and self._rng.uniform() >= 1.0 / self.cfg.terrain_repeats:
            return int(cached[self._rng.integers(0, len(cached))])
        return int(self._rng.integers(0, self.cfg.train_pool or 2**31 - 1))

    def _load_terrain(self, index: int, terrain: Terrain | None = None) -> None:
        """Make instance ``index`` of this env's split (or a given ``terrain``, index -1) the ground."""
        if terrain is None and self.terrain is not None and index == self.instance:
            return
        if terrain is not None:
            t, data = terrain, terrain.heights.ravel(order="F").tolist()
        elif index in self._cache:
            self._cache.move_to_end(index)
            t, data = self._cache[index]
        else:
            t = Terrain.generate(self.split, index, self._terrain_cfg)
            data = t.heights.ravel(order="F").tolist()  # PyBullet: x index fastest; a list parses faster
            self._cache[index] = (t, data)
            while len(self._cache) > self.cfg.terrain_cache:
                self._cache.popitem(last=False)
        nx, ny = t.shape
        # PyBullet centres a heightfield on its grid and its height range; a replaced one keeps the
        # first one's centre, so the data are replaced in place only when the centre is unchanged
        # (always, for generated terrains: their corners are pinned to the same height range).
        centre = (0.5 * (t.x_min + t.x_max), 0.5 * (t.y_min + t.y_max), 0.5 * (t.heights.min() + t.heights.max()))
        key = (nx, ny, t.resolution, *np.round(centre, 9))
        kw = dict(meshScale=[t.resolution, t.resolution, 1.0], heightfieldData=data)
        kw.update(numHeightfieldRows=nx, numHeightfieldColumns=ny)
        if self._hf_shape >= 0 and key == self._hf_key:
            self._p.createCollisionShape(p.GEOM_HEIGHTFIELD, replaceHeightfieldIndex=self._hf_shape, **kw)
        else:
            if self._hf_body >= 0:
                self._p.removeBody(self._hf_body)
            self._hf_shape = self._p.createCollisionShape(p.GEOM_HEIGHTFIELD, **kw)
            self._hf_body = self._p.createMultiBody(0, self._hf_shape, basePosition=list(centre))
            self._p.changeDynamics(self._hf_body, -1, lateralFriction=self.cfg.wheel_friction)
            self._hf_key = key
        self._p.changeDynamics(self._hf_body, -1, collisionMargin=self.cfg.terrain_margin_m)
        self.terrain, self.instance = t, index
        self._shade = None

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode on the next instance; ``options`` may name ``{"instance": i}`` of this
        env's split or give ``{"terrain": Terrain}`` (its own start, heading and goal; instance -1)."""
        super().reset(seed=seed)
        if seed is not None:  # the instance stream restarts from the seed alone: no replays of earlier terrains
            self._rng = np.random.default_rng(np.random.SeedSequence([seed, self.env_index]))
            self._cache.clear()
        self._check_open()
        options = options or {}
        if "terrain" in options:
            if not isinstance(options["terrain"], Terrain):
                raise TypeError(f"offroad env {self.env_index}: options['terrain'] must be a Terrain")
            index = -1
            self._load_terrain(index, options["terrain"])
        else:
            index = int(options["instance"]) if "instance" in options else self._pick_instance()
            self._load_terrain(index)
        t = self.terrain
        sx, sy = t.start_xy
        roll, pitch = t.roll_pitch(
            sx + 0.16 * np.cos(t.start_yaw), sy + 0.16 * np.sin(t.start_yaw), t.start_yaw, 0.325, 0.245
        )
        z = float(t.height(sx, sy)) + self.cfg.terrain_margin_m + 0.01
        orn = self._p.getQuaternionFromEuler([float(roll), float(pitch), t.start_yaw])
        self._p.resetBasePositionAndOrientation(self._car, [sx, sy, z], orn)
        self._p.resetBaseVelocity(self._car, [0, 0, 0], [0, 0, 0])
        for j in (*self.wheel_joints, *self.steering_joints):
            self._p.resetJointState(self._car, j, 0.0, 0.0)
        self._apply(0.0, 0.0)
        for _ in range(self.cfg.settle_steps):
            self._p.stepSimulation()
        self._read_state()
        self._last_action = np.array([0.0, -1.0])
        self._dist = self._goal_dist()
        self._best = self._dist
        self._t = 0.0
        self._t_best = 0.0
        self._steps = 0
        self._rolls: list[float] = []
        self._pitches: list[float] = []
        self._trail = [(self._pos[0], self._pos[1])]
        return self._obs(), {"instance": index}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self._check_open()
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (2,):
            raise ValueError(f"offroad env {self.env_index}: action must have 2 entries, got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"offroad env {self.env_index}: action contains NaN or inf: {a.tolist()}")
        a = np.clip(a, -1.0, 1.0)
        c = self.cfg
        self._apply(a[0] * c.max_steer, (a[1] + 1.0) * c.v_max / 2)
        for _ in range(c.substeps):
            p.stepSimulation(physicsClientId=self._cid)
        self._read_state()
        self._last_action = a
        self._steps += 1
        self._t += c.control_dt
        self._trail.append((self._pos[0], self._pos[1]))

        d = self._goal_dist()
        progress = self._dist - d
        self._dist = d
        if d < self._best - c.stuck_progress_m:
            self._best, self._t_best = d, self._t
        roll_deg, pitch_deg = np.rad2deg(self._roll), np.rad2deg(self._pitch)
        self._rolls.append(abs(roll_deg))
        self._pitches.append(abs(pitch_deg))

        reached = d < c.goal_radius_m
        rollover = self._up_z < np.cos(np.deg2rad(c.rollover_deg))
        out = not bool(self.terrain.inside(self._pos[0], self._pos[1], margin=0.5))
        stuck = (self._t - self._t_best) >= c.stuck_time_s - 1e-9
        terminated = bool(reached or rollover or out or stuck)
        truncated = bool(not terminated and self._t >= c.max_time_s - 1e-9)
        tilted = max(abs(roll_deg), abs(pitch_deg)) > c.tilt_threshold_deg

        terms = {
            "goal": c.goal_bonus if reached else 0.0,
            "progress": c.progress_coef * progress,
            "speed": c.speed_coef * float(np.clip(self._speed, 0.0, c.v_max)) / c.v_max * c.aux_scale,
            "stall": -c.stall_penalty * c.aux_scale if progress < c.stall_speed_mps * c.control_dt else 0.0,
            "tilt": -c.tilt_penalty * c.aux_scale if tilted else 0.0,
        }
        info: dict[str, Any] = {f"reward_{k}": float(v) for k, v in terms.items()}
        reward = float(sum(terms.values()))
        if terminated or truncated:
            rolls, pitches = np.array(self._rolls), np.array(self._pitches)
            info["is_success"] = bool(reached)
            info["metrics"] = {
                "success": float(reached),
                "time_s": self._t,
                "abs_roll_deg_mean": float(rolls.mean()),
                "abs_pitch_deg_mean": float(pitches.mean()),
                "abs_roll_deg_var": float(rolls.var()),
                "abs_pitch_deg_var": float(pitches.var()),
                "n_steps": float(self._steps),
                "rollover": float(rollover and not reached),
                "stuck": float(stuck and not (reached or rollover or out)),
                "timeout": float(truncated),
                "instance": float(self.instance),
                "dist_to_goal_m": float(d),
                "out_of_bounds": float(out and not (reached or rollover)),
            }
            if truncated:
                info["TimeLimit.truncated"] = True
        return self._obs(), reward, terminated, truncated, info

    # ------------------------------------------------------------------ internals
    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError(f"offroad env {self.env_index} is closed")

    def _apply(self, steer: float, speed_cmd: float) -> None:
        c = self.cfg
        p.setJointMotorControlArray(
            self._car,
            self.wheel_joints,
            p.VELOCITY_CONTROL,
            targetVelocities=[speed_cmd / WHEEL_RADIUS] * 4,
            forces=[c.wheel_torque_nm] * 4,
            physicsClientId=self._cid,
        )
        p.setJointMotorControlArray(
            self._car,
            self.steering_joints,
            p.POSITION_CONTROL,
            targetPositions=[steer] * 2,
            forces=[c.steer_force] * 2,
            physicsClientId=self._cid,
        )

    def _read_state(self) -> None:
        cid = self._cid
        pos, orn = p.getBasePositionAndOrientation(self._car, physicsClientId=cid)
        lin, ang = p.getBaseVelocity(self._car, physicsClientId=cid)
        m = p.getMatrixFromQuaternion(orn)  # row-major 3x3: its columns are the body axes in the world
        self._pos = pos
        self._roll, self._pitch, self._yaw = p.getEulerFromQuaternion(orn)
        self._speed = lin[0] * m[0] + lin[1] * m[3] + lin[2] * m[6]  # along body x
        self._up_z = m[8]
        if self.cfg.obs_body_rates:
            R = np.array(m).reshape(3, 3)
            self._body_lin = R.T @ lin  # (forward, lateral, vertical) m/s
            self._body_ang = R.T @ ang  # (roll, pitch, yaw) rate about the body axes, rad/s

    def _goal_dist(self) -> float:
        g = self.terrain.goal_xy
        return float(np.hypot(g[0] - self._pos[0], g[1] - self._pos[1]))

    def _obs(self) -> np.ndarray:
        c = self.cfg
        x, y, yaw = self._pos[0], self._pos[1], self._yaw
        cy, sy = np.cos(yaw), np.sin(yaw)
        u, v = self._patch_uv  # body-frame patch points, the last one the rear axle itself
        h = self.terrain.height(x + u * cy - v * sy, y + u * sy + v * cy)
        patch = h[:-1] - h[-1]  # as Terrain.patch(..., relative=True), in one lookup
        gx, gy = self.terrain.goal_xy[0] - x, self.terrain.goal_xy[1] - y
        goal = np.array([cy * gx + sy * gy, -sy * gx + cy * gy]) / c.goal_scale_m
        tail = [
            *np.clip(goal, -4, 4),
            self._roll,
            np.clip(self._pitch, -np.pi, np.pi),
            np.clip(self._speed / c.v_max, -1, 1),
            *self._last_action,
        ]
        if c.obs_body_rates:
            tail.extend(np.clip(self._body_ang, -10.0, 10.0))
            tail.extend(np.clip(self._body_lin[1:] / c.v_max, -1.0, 1.0))
        return np.concatenate([np.clip(patch.ravel(), -c.patch_clip_m, c.patch_clip_m), tail]).astype(np.float32)

    # ------------------------------------------------------------------ planner view and rendering
    def planner_view(self) -> OffroadPlannerView:
        """Privileged terrain, pose and limits for planners (call after ``reset``)."""
        if self.terrain is None:
            raise RuntimeError(f"offroad env {self.env_index}: call reset() before planner_view()")
        c = self.cfg
        return OffroadPlannerView(
            terrain=self.terrain,
            pose=(*map(float, self._pos), float(self._roll), float(self._pitch), float(self._yaw)),
            speed=float(self._speed),
            goal=self.terrain.goal_xy,
            goal_radius=c.goal_radius_m,
            max_steer=c.max_steer,
            v_max=c.v_max,
            dt=c.control_dt,
            tilt_threshold_rad=float(np.deg2rad(c.tilt_threshold_deg)),
            vehicle_params=VehicleParams(),
            body_collision=c.body_collision,
        )

    def set_dynamics(self, mass_scale: float = 1.0, wheel_friction: float | None = None) -> None:
        """Change the car's physics between episodes (domain randomisation): its base link's mass to
        ``mass_scale`` times the URDF's (kg), and, if given, the wheels' lateral friction coefficient. The
        terrain keeps ``cfg.wheel_friction`` as its own (PyBullet multiplies the two), so a wheel friction of
        ``f · cfg.wheel_friction`` scales the tyre-terrain friction by ``f``; the motor limit is
        ``cfg.wheel_torque_nm``."""
        if mass_scale <= 0:
            raise ValueError(f"offroad env: mass_scale must be > 0, got {mass_scale}")
        self._p.changeDynamics(self._car, -1, mass=self._base_mass * mass_scale)
        if wheel_friction is not None:
            for j in self.wheel_joints:
                self._p.changeDynamics(self._car, j, lateralFriction=wheel_friction)

    def render_rgb(self) -> np.ndarray:
        """Top-down image ``(S, S, 3) uint8`` of the map: hill-shaded terrain, trail, car (red), goal (green)."""
        from rtw.envs.offroad.render import top_down

        return top_down(self)

    def render_chase(self, width: int = 256, height: int = 192, **camera: Any) -> np.ndarray:
        """Chase-camera image ``(height, width, 3) uint8`` from behind the car (PyBullet's TinyRenderer, no
        screen or GPU); ``camera``: ``yaw``, ``distance_m``, ``height_m``, ``fov_deg`` of
        :func:`rtw.envs.offroad.render.chase`."""
        from rtw.envs.offroad.render import chase

        return chase(self, width, height, **camera)

    def render(self) -> np.ndarray:
        return self.render_rgb()

    def close(self) -> None:
        if not self._closed:
            try:
                self._p.disconnect()
            except p.error:
                pass
            self._closed = True

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass


def _make_env(config: OffroadConfig, split: str, instances: list[int] | None, seed: int, index: int) -> OffroadEnv:
    return OffroadEnv(config, split=split, instances=instances, seed=seed, env_index=index)


def make_vec(
    n_envs: int,
    seed: int,
    split: str = "train",
    instances: Sequence[int] | None = None,
    vec: str = "dummy",
    **overrides: Any,
) -> VecEnv:
    """``n_envs`` off-road envs as one SB3 ``VecEnv`` (``vec="dummy"`` in-process, ``"subproc"`` one process each).

    :param instances: env ``j`` plays ``instances[j], instances[j + n_envs], ...`` in turn.
    :param overrides: fields of :class:`OffroadConfig`.
    """
    if vec not in ("dummy", "subproc"):
        raise ValueError(f"vec must be 'dummy' or 'subproc', got {vec!r}")
    if n_envs < 1:
        raise ValueError(f"n_envs must be >= 1, got {n_envs}")
    cfg = OffroadConfig.from_overrides(**overrides)
    if instances is not None:
        instances = [int(i) for i in instances]
        if len(instances) < n_envs:
            raise ValueError(f"{len(instances)} instances for {n_envs} envs: each env needs at least one")
    fns = [
        functools.partial(_make_env, cfg, split, None if instances is None else instances[j::n_envs], seed, j)
        for j in range(n_envs)
    ]
    return DummyVecEnv(fns) if vec == "dummy" else SubprocVecEnv(fns)
