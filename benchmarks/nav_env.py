"""Throughput and exactness of the navigation env.

Measures env-steps per CPU-second of this (single-threaded) process, and per wall-second,
of the whole ``step`` (dynamics, collision, lidar, reward, info, resets) for
128 envs with random actions at 72 and 720 beams on one core, and the lidar's error against a
brute-force march (1 mm steps; 10 um where the two disagree by > 5 mm, since a 1 mm march can
skip a corner the ray clips) from poses visited in those runs. Maps come from a pool of 200
training maps generated before timing (generation is a one-off ~10 ms per map, cached).
For scale under CPU contention, it also times a bare fixed-step lidar (samples every 0.15 m, no
exactness) in the same run: the prototype of the issue measured 116 k / 14 k env-steps/s for it.
CPU-seconds are the fair figure on a shared machine (the wall figure is lower when other processes
compete for the cores). Last stdout line:
``{"steps_per_s_72": ..., "steps_per_s_720": ..., "lidar_p99_error_m": ...}`` (steps per CPU-second).
"""

from __future__ import annotations

import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from rtw.envs import navigation as nav

N_ENVS = 128
POOL = 200


def throughput(n_beams: int, seconds: float, rng: np.random.Generator) -> tuple[float, float, np.ndarray, list]:
    """(env-steps per wall second, per CPU second of this process, visited poses, their maps)."""
    env = nav.make_vec(N_ENVS, seed=0, split="train", train_maps=POOL, n_beams=n_beams)
    for i in range(POOL):  # warm the map cache (and each map's start-pose lidar)
        env._maps[0] = env._load_map(i)
        env._start_ranges(np.array([0]))
    env.reset()
    poses, envs_maps = [], []
    for _ in range(20):  # warm-up
        env.step(rng.uniform(-1, 1, (N_ENVS, 2)).astype(np.float32))
    n, t0, c0 = 0, time.perf_counter(), time.process_time()
    while time.process_time() - c0 < seconds:
        env.step(rng.uniform(-1, 1, (N_ENVS, 2)).astype(np.float32))
        n += 1
        if n % 10 == 0:
            poses.append(env.pose[:8].copy())
            envs_maps.append([env.map_of(i) for i in range(8)])
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return n * N_ENVS / wall, n * N_ENVS / cpu, np.concatenate(poses), sum(envs_maps, [])


def bare_lidar(n_beams: int, seconds: float) -> float:
    """Env-steps per CPU second of a plain fixed-step lidar (0.15 m samples to 5 m) for 128 envs."""
    env = nav.make_vec(N_ENVS, seed=0, split="train", train_maps=POOL, n_beams=n_beams)
    env.reset()
    occ = env._occ
    s = np.arange(1, 34) * 0.15
    n, c0 = 0, time.process_time()
    while time.process_time() - c0 < seconds:
        ang = env.pose[:, 2:3] + env.beam_angles[None, :]
        c, sn = np.cos(ang)[..., None], np.sin(ang)[..., None]
        px = ((env.pose[:, 0, None, None] + c * s - env.corner[0]) / env.cell_size).astype(np.int64)
        py = ((env.pose[:, 1, None, None] + sn * s - env.corner[1]) / env.cell_size).astype(np.int64)
        px, py = np.clip(px, 0, env.nx - 1), np.clip(py, 0, env.ny - 1)
        hit = occ[env._offsets[:, None, None] + py * env.nx + px]
        first = np.where(hit.any(-1), hit.argmax(-1), 32)
        _ = s[first]
        n += 1
    return n * N_ENVS / (time.process_time() - c0)


def brute(m, x: float, y: float, ang: np.ndarray, rmax: float = 5.0, step: float = 1e-3) -> np.ndarray:
    t = np.arange(0.0, rmax + step, step)
    px = x + np.cos(ang)[:, None] * t
    py = y + np.sin(ang)[:, None] * t
    cx = np.clip(np.floor((px - m.origin[0]) / m.cell_size + 0.5).astype(int), 0, m.shape[1] - 1)
    cy = np.clip(np.floor((py - m.origin[1]) / m.cell_size + 0.5).astype(int), 0, m.shape[0] - 1)
    hit = m.occupancy[cy, cx]
    first = np.where(hit.any(axis=1), hit.argmax(axis=1), len(t) - 1)
    return np.minimum(t[first], rmax)


def lidar_error(poses: np.ndarray, ms: list, n_beams: int = 72, n_poses: int = 300) -> np.ndarray:
    rng = np.random.default_rng(1)
    pick = rng.choice(len(poses), size=min(n_poses, len(poses)), replace=False)
    env = nav.make_vec(1, seed=0, split="train", n_beams=n_beams)
    errs = []
    for j in pick:
        m, (x, y, yaw) = ms[j], poses[j]
        ang = yaw + env.beam_angles
        r = nav.map_ranges(m, np.full(n_beams, x), np.full(n_beams, y), ang, 5.0)
        ref = brute(m, x, y, ang)
        # a 1 mm march can step over an obstacle corner that a ray clips by < 1 mm: re-march those
        # rays (any disagreement > 5 mm) at 10 um
        for b in np.flatnonzero(np.abs(r - ref) > 5e-3):
            ref[b] = brute(m, x, y, ang[b : b + 1], step=1e-5)[0]
        errs.append(np.abs(r - ref))
    return np.concatenate(errs)


def main() -> None:
    rng = np.random.default_rng(0)
    print(f"load before: {os.getloadavg()[0]:.2f}")
    wall72, sps72, poses, ms = throughput(72, 8.0, rng)
    print(f"128 envs x 72 beams : {sps72:9.0f} env-steps per CPU-s ({wall72:.0f} per wall-s; whole step)")
    wall720, sps720, _, _ = throughput(720, 8.0, rng)
    print(f"128 envs x 720 beams: {sps720:9.0f} env-steps per CPU-s ({wall720:.0f} per wall-s)")
    bare72, bare720 = bare_lidar(72, 3.0), bare_lidar(720, 3.0)
    print(f"bare 0.15 m-step lidar only, same run: {bare72:9.0f} (x72)  {bare720:9.0f} (x720) env-steps/s")
    print(f"env / bare lidar ratio: {sps72 / bare72:.2f} (x72)  {sps720 / bare720:.2f} (x720)")
    err = lidar_error(poses, ms)
    p99 = float(np.percentile(err, 99))
    print(
        f"lidar vs 1 mm march on {err.size} rays: p50 {np.median(err) * 1e3:.2f} mm, p99 {p99 * 1e3:.2f} mm, "
        f"max {err.max() * 1e3:.1f} mm, >1 cm {np.mean(err > 0.01) * 100:.3f} %"
    )
    print(f"load after: {os.getloadavg()[0]:.2f}")
    print(
        json.dumps(
            {
                "steps_per_s_72": round(sps72),
                "steps_per_s_720": round(sps720),
                "lidar_p99_error_m": p99,
                "lidar_max_error_m": float(err.max()),
                "wall_steps_per_s_72": round(wall72),
                "wall_steps_per_s_720": round(wall720),
                "bare_lidar_steps_per_s_72": round(bare72),
                "bare_lidar_steps_per_s_720": round(bare720),
                "loadavg_1min": os.getloadavg()[0],
            }
        )
    )


if __name__ == "__main__":
    main()
