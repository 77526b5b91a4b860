"""The navigation task as one NumPy ``VecEnv``: every robot steps at once (see :mod:`rtw.envs.navigation`).

The only per-env Python code runs at resets and when building the ``info`` dicts SB3 needs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices

from rtw.envs.navigation import maps
from rtw.envs.navigation.config import EVAL_INSTANCES, REWARD_SPEC, NavConfig
from rtw.envs.navigation.footprint import footprint_hits
from rtw.envs.navigation.lidar import cast_rays
from rtw.envs.navigation.view import NavPlannerView, NavSensorView

_INFO_KEYS = tuple(f"reward_{t}" for t in REWARD_SPEC.terms)  # the four per-step info entries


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
    :param user_maps: optional list of :class:`rtw.envs.navigation.maps.NavMap` (e.g. from
        :func:`rtw.envs.navigation.maps.load_grid`); when given, ``instances`` index into this list.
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
        cfg = NavConfig.from_overrides(config, **overrides)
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

    def _install_map(self, i: int, index: int) -> maps.NavMap:
        """Put map ``index`` into env ``i``'s slot of the stacked occupancy and ray-casting tables."""
        m = self._load_map(index)
        if m.shape != (self.ny, self.nx) or m.cell_size != self.cell_size:
            raise ValueError(
                f"map {index} has shape {m.shape} / cell {m.cell_size} m; this env's world is "
                f"{(self.ny, self.nx)} / {self.cell_size} m"
            )
        n_cells = self.ny * self.nx
        sl = slice(i * n_cells, (i + 1) * n_cells)
        self._occ[sl] = m.occupancy.ravel()
        sq = m.forward_squares().reshape(4, n_cells)
        for q in range(4):
            self._squares[q * self._qstride + sl.start : q * self._qstride + sl.stop] = sq[q]
        self._maps[i] = m
        return m

    def _reset_envs(self, idx: np.ndarray) -> None:
        """Start new episodes in envs ``idx`` (the only per-env Python loop)."""
        for i in idx:
            index = self._next_index(int(i))
            m = self._install_map(int(i), index)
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
            self.cfg.range_max_m,
        )

    def _start_ranges(self, idx: np.ndarray) -> np.ndarray:
        """Lidar at the start pose of each env's map, cast once per map and beam layout, then cached."""
        cfg = self.cfg
        key = (cfg.n_beams, cfg.fov_deg, cfg.range_max_m)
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
        g = np.stack([c * gx + s * gy, -s * gx + c * gy], axis=1) / cfg.goal_scale_m
        o = self._obs
        o[idx, : cfg.n_beams] = self.ranges[idx] / cfg.range_max_m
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

    def restart(self, indices: Sequence[int]) -> np.ndarray:
        """Abandon the running episodes of envs ``indices`` and start their next ones, as an episode end
        would (next instance of each env's stream, no episode-end ``info``); their observations."""
        idx = np.asarray(indices, dtype=np.int64)
        self._reset_envs(idx)
        self._observe(idx, at_start=True)
        return self._obs[idx].copy()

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
        th = yaw[:, None] + w[:, None] * cfg.control_dt * frac[None, :]
        # exact unicycle arcs (straight line when omega ~ 0)
        small = np.abs(w) < 1e-6
        w_safe = np.where(small, 1.0, w)[:, None]
        xs = np.where(
            small[:, None],
            x[:, None] + v[:, None] * cfg.control_dt * frac * np.cos(yaw)[:, None],
            x[:, None] + v[:, None] / w_safe * (np.sin(th) - np.sin(yaw)[:, None]),
        )
        ys = np.where(
            small[:, None],
            y[:, None] + v[:, None] * cfg.control_dt * frac * np.sin(yaw)[:, None],
            y[:, None] - v[:, None] / w_safe * (np.cos(th) - np.cos(yaw)[:, None]),
        )
        hits, clear = footprint_hits(
            self._occ,
            self.cell_size,
            self.origin,
            xs,
            ys,
            th,
            0.5 * cfg.length_m,
            0.5 * cfg.width_m,
            cfg.safety_distance_m,
            env_offset=np.repeat(self._offsets, k).reshape(-1, k),
            grid_shape=(self.ny, self.nx),
        )
        collided = hits.any(axis=1)
        self.pose[:, 0], self.pose[:, 1] = xs[:, -1], ys[:, -1]
        self.pose[:, 2] = (th[:, -1] + np.pi) % (2 * np.pi) - np.pi
        self.path_len += v * cfg.control_dt
        self.steps += 1
        self.last_action[:] = a
        self.path[np.arange(self.num_envs), np.minimum(self.steps, cfg.max_steps)] = self.pose[:, :2]
        d_prev = self.dist
        d = np.hypot(self.goal[:, 0] - self.pose[:, 0], self.goal[:, 1] - self.pose[:, 1])
        self.dist = d
        reached = (d <= cfg.goal_radius_m) & ~collided
        safe = (clear.min(axis=1) >= cfg.safety_distance_m) & ~collided
        if cfg.safety_mode == "progress":
            safety = cfg.safety_coef * np.maximum(self.best_dist - d, 0.0) * safe
        else:
            safety = cfg.safety_coef * cfg.control_dt * safe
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
        t = float(self.steps[i] * cfg.control_dt)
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

    _STATE_ARRAYS = "pose goal last_action steps path_len dist best_dist instance episodes ranges path _obs".split()

    def state_dict(self) -> dict[str, Any]:
        """Everything the next steps depend on (robots, episode counters, map-index stream), for exact
        resume; the maps themselves are rebuilt from ``instance``."""
        state: dict[str, Any] = {k: getattr(self, k).copy() for k in self._STATE_ARRAYS}
        state["rng"] = self._rng.bit_generator.state
        state["seed"], state["seeds"] = self._seed, list(self._seeds)
        state["num_envs"] = self.num_envs
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`state_dict` of an env built with the same arguments."""
        if state["num_envs"] != self.num_envs:
            raise ValueError(f"env state of {state['num_envs']} envs cannot load into {self.num_envs} envs")
        for k in self._STATE_ARRAYS:
            getattr(self, k)[...] = state[k]
        self._seed, self._seeds = state["seed"], list(state["seeds"])
        self._rng = np.random.default_rng()
        self._rng.bit_generator.state = state["rng"]
        for i in range(self.num_envs):
            self._install_map(i, int(self.instance[i]))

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

    _ENV_METHODS = ("planner_view", "sensor_view", "render_rgb", "map_of")

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list:
        """Per-env methods: ``planner_view``, ``sensor_view``, ``render_rgb``, ``map_of`` (each takes the env
        index first)."""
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

    def _robot_fields(self, i: int) -> dict[str, Any]:
        """The fields both views share: env ``i``'s pose and goal, and the robot's size and limits."""
        cfg = self.cfg
        return {
            "pose": tuple(float(v) for v in self.pose[i]),
            "goal": tuple(float(v) for v in self.goal[i]),
            "goal_radius": cfg.goal_radius_m,
            "robot_radius": cfg.robot_radius,
            "v_max": cfg.v_max,
            "omega_max": cfg.omega_max,
            "dt": cfg.control_dt,
        }

    def sensor_view(self, i: int) -> NavSensorView:
        """Env ``i``'s current lidar scan, pose, goal and limits, without the map (:class:`NavSensorView`)."""
        return NavSensorView(
            ranges=self.ranges[i].copy(),
            beam_angles=self.beam_angles.copy(),
            range_max=self.cfg.range_max_m,
            **self._robot_fields(i),
        )

    def planner_view(self, i: int) -> NavPlannerView:
        """Privileged map, distance field, pose, goal and limits of env ``i`` (:class:`NavPlannerView`)."""
        m = self._maps[i]
        cfg = self.cfg
        return NavPlannerView(
            distance_field=m.distance_field(),
            df_resolution=m.df_resolution,
            df_origin=m.df_origin,
            **self._robot_fields(i),
            occupancy=m.occupancy,
            cell_size=m.cell_size,
            origin=m.origin,
            length=cfg.length_m,
            width=cfg.width_m,
            instance=int(self.instance[i]),
        )

    def render_rgb(self, i: int, px_per_cell: int = 12) -> np.ndarray:
        """(H, W, 3) uint8 image of env ``i``: map, path so far, lidar rays, robot footprint, goal."""
        from rtw.envs.navigation.render import top_down

        return top_down(self, i, px_per_cell)


def make_vec(
    n_envs: int,
    seed: int,
    split: str = "train",
    instances: Sequence[int] | None = None,
    **overrides: Any,
) -> NavigationVecEnv:
    """The registry entry point (see :func:`rtw.envs.make`): ``overrides`` are :class:`NavConfig` fields."""
    return NavigationVecEnv(n_envs=n_envs, seed=seed, split=split, instances=instances, **overrides)
