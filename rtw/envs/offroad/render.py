"""Pictures of the off-road task: a hill-shaded top-down map and a chase camera (PyBullet's TinyRenderer).

Each function draws one :class:`rtw.envs.offroad.env.OffroadEnv` after its ``reset()`` (the env's
``render_rgb`` and ``render_chase`` call them).
"""

from __future__ import annotations

from collections.abc import Sequence

import gymnasium as gym
import numpy as np
import pybullet as p


def top_down(env: gym.Env) -> np.ndarray:
    """Top-down image ``(S, S, 3) uint8`` of the map: hill-shaded terrain, trail, car (red), goal (green)."""
    if env.terrain is None:
        raise RuntimeError(f"offroad env {env.env_index}: call reset() before render_rgb()")
    t, S = env.terrain, env.cfg.render_size
    if env._shade is None:
        gx, gy = np.gradient(t.heights, t.resolution)
        light = np.array([-1.0, -1.0, 1.5]) / np.sqrt(4.25)
        shade = (-gx * light[0] - gy * light[1] + light[2]) / np.sqrt(1 + gx**2 + gy**2)
        h = np.clip(
            (t.heights - np.percentile(t.heights, 2)) / (np.ptp(np.percentile(t.heights, [2, 98])) + 1e-9), 0, 1
        )
        base = np.stack([0.55 + 0.35 * h, 0.45 + 0.25 * h, 0.30 + 0.15 * h], axis=-1)
        env._shade = np.clip(base * np.clip(shade, 0.2, 1.0)[..., None], 0, 1)
    ii = np.linspace(0, t.shape[0] - 1, S).astype(int)
    jj = np.linspace(t.shape[1] - 1, 0, S).astype(int)
    img = env._shade[ii[None, :], jj[:, None]].copy()  # rows: y from top (north up), cols: x

    def px(x: float, y: float) -> tuple[int, int]:
        col = int((x - t.x_min) / (t.x_max - t.x_min) * (S - 1))
        row = int((t.y_max - y) / (t.y_max - t.y_min) * (S - 1))
        return row, col

    def disc(x: float, y: float, r: int, color: Sequence[float]) -> None:
        row, col = px(x, y)
        rr, cc = np.ogrid[:S, :S]
        img[(rr - row) ** 2 + (cc - col) ** 2 <= r * r] = color

    for x, y in env._trail[::2]:
        disc(x, y, 1, (0.1, 0.3, 0.9))
    disc(*t.goal_xy, max(2, int(env.cfg.goal_radius_m / (t.x_max - t.x_min) * S)), (0.1, 0.8, 0.1))
    disc(env._pos[0], env._pos[1], 3, (0.9, 0.1, 0.1))
    return (img * 255).astype(np.uint8)


def chase(
    env: gym.Env,
    width: int = 256,
    height: int = 192,
    yaw: float | None = None,
    distance_m: float = 2.2,
    height_m: float = 1.2,
    fov_deg: float = 60.0,
) -> np.ndarray:
    """Chase-camera image ``(height, width, 3) uint8``: PyBullet's TinyRenderer (no screen or GPU
    needed) from ``distance_m`` behind and ``height_m`` above the car, looking at a point 1 m ahead of
    it; terrain in earth tones, the goal as a green disc of ``goal_radius_m`` with a post.

    :param yaw: heading of the camera (rad, world frame); the car's heading when ``None`` (pass a
        smoothed heading for a steadier picture).
    :param fov_deg: vertical field of view (degrees).

    The first call adds a visual-only goal marker (no collision shape: the physics are unchanged).
    """
    if env.terrain is None:
        raise RuntimeError(f"offroad env {env.env_index}: call reset() before render_chase()")
    if width < 1 or height < 1:
        raise ValueError(f"render_chase: width and height must be >= 1 pixel, got {width} x {height}")
    pc, t = env._p, env.terrain
    pc.changeVisualShape(env._hf_body, -1, rgbaColor=[0.72, 0.60, 0.44, 1.0])
    gx, gy = t.goal_xy
    gz = float(t.height(gx, gy)) + env.cfg.terrain_margin_m
    if env._goal_marker is None:
        r = env.cfg.goal_radius_m
        disc = pc.createVisualShape(p.GEOM_CYLINDER, radius=r, length=0.04, rgbaColor=[0.15, 0.75, 0.2, 0.6])
        post = pc.createVisualShape(p.GEOM_CYLINDER, radius=0.03, length=1.0, rgbaColor=[0.1, 0.6, 0.15, 1.0])
        env._goal_marker = (
            pc.createMultiBody(0, -1, disc, basePosition=[gx, gy, gz]),
            pc.createMultiBody(0, -1, post, basePosition=[gx, gy, gz + 0.5]),
        )
    pc.resetBasePositionAndOrientation(env._goal_marker[0], [gx, gy, gz], [0, 0, 0, 1])
    pc.resetBasePositionAndOrientation(env._goal_marker[1], [gx, gy, gz + 0.5], [0, 0, 0, 1])
    x, y, z = env._pos
    heading = env._yaw if yaw is None else float(yaw)
    c, s = np.cos(heading), np.sin(heading)
    eye = [x - distance_m * c, y - distance_m * s, z + height_m]
    target = [x + 1.0 * c, y + 1.0 * s, z + 0.1]
    view = pc.computeViewMatrix(eye, target, [0.0, 0.0, 1.0])
    proj = pc.computeProjectionMatrixFOV(fov_deg, width / height, 0.05, 40.0)
    _, _, rgba, _, _ = pc.getCameraImage(
        width, height, view, proj, lightDirection=[-1.0, -1.0, 2.0], renderer=p.ER_TINY_RENDERER
    )
    return np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))[..., :3].copy()
