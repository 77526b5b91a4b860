"""Pictures of the navigation task: a top-down image of one robot's map, path, lidar and footprint, drawn from a
:class:`rtw.envs.navigation.vec_env.NavigationVecEnv` (its ``render_rgb`` calls it)."""

from __future__ import annotations

import math

import numpy as np
from stable_baselines3.common.vec_env import VecEnv


def top_down(env: VecEnv, i: int, px_per_cell: int = 12) -> np.ndarray:
    """(H, W, 3) uint8 image of env ``i``: map, path so far, lidar rays, robot footprint, goal."""
    cfg = env.cfg
    m = env._maps[i]
    s = px_per_cell / m.cell_size  # pixels per metre
    occ = np.kron(m.occupancy, np.ones((px_per_cell, px_per_cell), dtype=bool))
    img = np.where(occ[..., None], np.uint8(40), np.uint8(235)).repeat(3, axis=2).astype(np.uint8)
    h, w = occ.shape

    def to_px(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        cx = ((np.asarray(x) - env.corner[0]) * s).astype(int)
        cy = ((np.asarray(y) - env.corner[1]) * s).astype(int)
        ok = (cx >= 0) & (cx < w) & (cy >= 0) & (cy < h)
        return cy[ok], cx[ok]

    # goal disc
    gy, gx = np.mgrid[0:h, 0:w]
    wx = env.corner[0] + (gx + 0.5) / s
    wy = env.corner[1] + (gy + 0.5) / s
    img[np.hypot(wx - env.goal[i, 0], wy - env.goal[i, 1]) <= cfg.goal_radius_m] = (120, 200, 120)
    # lidar rays
    x, y, yaw = env.pose[i]
    t = np.linspace(0, 1, 60)
    ang = yaw + env.beam_angles
    rx = x + np.cos(ang)[:, None] * env.ranges[i][:, None] * t
    ry = y + np.sin(ang)[:, None] * env.ranges[i][:, None] * t
    img[to_px(rx.ravel(), ry.ravel())] = (250, 160, 60)
    # path so far
    n = int(min(env.steps[i], cfg.max_steps)) + 1
    p = env.path[i, :n]
    if n > 1:
        seg = np.linspace(0, 1, 10)
        px_ = (p[:-1, None, 0] + (p[1:, None, 0] - p[:-1, None, 0]) * seg).ravel()
        py_ = (p[:-1, None, 1] + (p[1:, None, 1] - p[:-1, None, 1]) * seg).ravel()
        img[to_px(px_, py_)] = (60, 90, 220)
    # footprint
    c, sn = math.cos(yaw), math.sin(yaw)
    lx = (wx - x) * c + (wy - y) * sn
    ly = -(wx - x) * sn + (wy - y) * c
    img[(np.abs(lx) <= cfg.length_m / 2) & (np.abs(ly) <= cfg.width_m / 2)] = (200, 40, 40)
    return img[::-1].copy()  # y up
