"""Throughput of the off-road env and flat-ground tilt noise.

Control steps per second (wall clock, and per CPU-second of the env processes) of the whole env
(physics, observation, reward, resets) driven by the straight-at-goal heuristic at 3 m/s on the
default terrain, for one env in this process and for two envs in two subprocesses
(``SubprocVecEnv``); the ratio is the 2-process scaling. It also prints the cost of the pipe round trip
(1 env in 1 subprocess against 1 env in-process) and the scaling of 2 independent processes with one
env each (how a sweep uses two cores), and where one env's time goes (steps against resets) with the
ceiling that lockstep resets put on 2-worker scaling, and SubprocVecEnv's scaling on a stand-in env of
the same step time without resets (the ceiling IPC puts on it). Then the roll/pitch noise of the car
driving at 4 m/s on flat terrain (difficulty 0): the 99th percentile of max(|roll|, |pitch|) over
steps after the first 0.5 s of each episode (acceleration excluded).

    python benchmarks/offroad_env.py [--steps 3000]

Last stdout line: JSON ``{"steps_per_s_with_resets", "scaling_2proc", "flat_tilt_deg", "physics_hz", ...}``;
``steps_per_s_with_resets`` (= ``steps_per_s_1proc``) is one env in this process on the default
task, resets included; ``..._fresh_terrains`` the same without terrain replays, ``..._paper_task`` the
env of the task as the paper specifies it (``rtw/profiles/offroad_paper.toml``'s env settings: the body
collides, terms per step) and ``..._v1_task`` the first task's env (hills_v1, 11 x 11 patch), measured in
the same run.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import time
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

from rtw.envs.offroad.config import OffroadConfig  # noqa: E402
from rtw.envs.offroad.env import make_vec
from rtw.evaluation.controllers import StraightAtGoalController  # noqa: E402
from rtw.sweep.profiles import load_profile  # noqa: E402


def _proc_cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` (Linux /proc)."""
    with open(f"/proc/{pid}/stat") as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


V1_TASK = dict(
    terrain="hills_v1",
    difficulty=0.7,
    max_time_s=30.0,
    patch_forward_m=(-1.0, 3.0),
    patch_lateral_m=(-2.0, 2.0),
    patch_shape=(11, 11),
    terrain_repeats=1,
)
"""The first off-road task (rtw/profiles/offroad_v1.toml), the baseline of the same run."""


def throughput(n_envs: int, vec: str, steps: int, cfg: OffroadConfig, **overrides: Any) -> tuple[float, float, int]:
    """Control steps per wall-clock second and per CPU second of the env processes, and episodes done."""
    venv = make_vec(n_envs, seed=0, split="train", vec=vec, **overrides)
    pids = [proc.pid for proc in venv.processes] if vec == "subproc" else [os.getpid()]
    drive = StraightAtGoalController(3.0, cfg)
    obs = venv.reset()
    for _ in range(20):  # warm-up
        obs, _, _, _ = venv.step(drive.act(obs))
    cpu0 = sum(_proc_cpu_s(pid) for pid in pids)
    t0, episodes = time.perf_counter(), 0
    n_iter = steps // n_envs
    for _ in range(n_iter):
        obs, _, dones, _ = venv.step(drive.act(obs))
        episodes += int(dones.sum())
    wall = time.perf_counter() - t0
    cpu = sum(_proc_cpu_s(pid) for pid in pids) - cpu0
    venv.close()
    return n_iter * n_envs / wall, n_iter * n_envs / max(cpu, 1e-9), episodes


def step_reset_split(steps: int, cfg: OffroadConfig) -> dict[str, float]:
    """Where one env's time goes: mean ms per step (physics, observation, reward) and per reset
    (terrain generation, PyBullet heightfield swap, settling), and resets per step.

    Under SB3's lockstep vector envs a reset in one worker stalls the other, so resets do not run in
    parallel: with step time ``s``, reset time ``R`` and ``q`` resets per step, 2 workers with free
    IPC reach at most ``2 (s + q R) / (s + 2 q R)`` (Amdahl, reset share ``q R / (s + q R)`` serial).
    """
    from rtw.envs.offroad.env import OffroadEnv

    env = OffroadEnv(cfg, split="train", seed=0)
    drive = StraightAtGoalController(3.0, cfg)
    obs, _ = env.reset()
    t_step = t_reset = 0.0
    resets = 0
    for _ in range(steps):
        t0 = time.perf_counter()
        obs, _, term, trunc, _ = env.step(drive.act(obs)[0])
        t1 = time.perf_counter()
        t_step += t1 - t0
        if term or trunc:
            obs, _ = env.reset()
            t_reset += time.perf_counter() - t1
            resets += 1
    env.close()
    s, r, q = 1e3 * t_step / steps, 1e3 * t_reset / max(resets, 1), resets / steps
    return {"step_ms": s, "reset_ms": r, "resets_per_step": q, "ceiling": 2 * (s + q * r) / (s + 2 * q * r)}


class _BusyEnv(gym.Env):
    """A stand-in env that busy-waits ``step_ms`` per step and never resets: SubprocVecEnv's
    scaling on it is the ceiling that IPC alone puts on 2 workers (same observation size)."""

    def __init__(self, step_ms: float, obs_dim: int) -> None:
        self.step_ms = step_ms
        self.observation_space = gym.spaces.Box(-1, 1, (obs_dim,), np.float32)
        self.action_space = gym.spaces.Box(-1, 1, (2,), np.float32)
        self._obs = np.zeros(obs_dim, np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        return self._obs, {}

    def step(self, action):
        end = time.perf_counter() + self.step_ms / 1e3
        while time.perf_counter() < end:
            pass
        return self._obs, 0.0, False, False, {f"reward_{k}": 0.0 for k in ("progress", "speed", "stall", "tilt")}


def ipc_ceiling(step_ms: float, obs_dim: int, steps: int) -> float:
    """Wall scaling of 2 ``_BusyEnv`` in 2 SubprocVecEnv workers against 1 in-process."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    def rate(venv, n: int) -> float:
        venv.reset()
        actions = np.zeros((n, 2), np.float32)
        for _ in range(20):
            venv.step(actions)
        t0 = time.perf_counter()
        for _ in range(steps):
            venv.step(actions)
        wall = time.perf_counter() - t0
        venv.close()
        return n * steps / wall

    fn = functools.partial(_BusyEnv, step_ms, obs_dim)
    return rate(SubprocVecEnv([fn, fn]), 2) / rate(DummyVecEnv([fn]), 1)


def _independent_worker(steps: int, queue) -> None:
    cfg = OffroadConfig()
    queue.put(throughput(1, "dummy", steps, cfg)[0])


def independent(steps: int) -> float:
    """Total control steps/s of 2 independent processes, each stepping 1 env in-process (how a sweep
    uses the 2 cores: one run per core)."""
    import multiprocessing as mp

    ctx = mp.get_context("forkserver")
    queue = ctx.Queue()
    procs = [ctx.Process(target=_independent_worker, args=(steps, queue)) for _ in range(2)]
    for p in procs:
        p.start()
    rates = [queue.get() for _ in procs]
    for p in procs:
        p.join()
    return sum(rates)


def flat_tilt(episodes: int, cfg: OffroadConfig) -> tuple[float, float]:
    """p99 and max of max(|roll|, |pitch|) (degrees) at 4 m/s on flat terrain, after 0.5 s."""
    venv = make_vec(1, seed=0, split="eval", instances=list(range(episodes)), difficulty=0.0)
    drive = StraightAtGoalController(4.0, cfg)
    obs = venv.reset()
    tilts, done_eps, t = [], 0, 0
    k = cfg.patch_shape[0] * cfg.patch_shape[1]
    while done_eps < episodes:
        obs, _, dones, _ = venv.step(drive.act(obs))
        t += 1
        if dones[0]:
            done_eps, t = done_eps + 1, 0
        elif t > 5:
            tilts.append(np.rad2deg(np.max(np.abs(obs[0, k + 2 : k + 4]))))
    venv.close()
    return float(np.percentile(tilts, 99)), float(np.max(tilts))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000)
    args = ap.parse_args()
    cfg = OffroadConfig()
    print(f"load before: {os.getloadavg()}")
    print(
        f"physics {cfg.physics_hz} Hz, {cfg.substeps} substeps per 0.1 s control step, "
        f"solver iterations {cfg.solver_iterations}, soft wheel contacts k={cfg.contact_stiffness:g}, "
        f"d={cfg.contact_damping:g}"
    )
    r1, c1, e1 = throughput(1, "dummy", args.steps, cfg)
    print(f"1 env, 1 process: {r1:.0f} control steps/s wall, {c1:.0f} per CPU-second ({e1} episodes)")
    r_fresh, _, e_fresh = throughput(1, "dummy", args.steps, cfg, terrain_repeats=1)
    print(f"  the same, a fresh terrain every episode (terrain_repeats=1): {r_fresh:.0f} steps/s ({e_fresh} episodes)")
    paper_env = load_profile("offroad_paper").env("offroad")
    r_paper, _, e_paper = throughput(1, "dummy", args.steps, OffroadConfig.from_overrides(**paper_env), **paper_env)
    print(
        f"  the task as the paper specifies it (offroad_paper.toml, {paper_env}): "
        f"{r_paper:.0f} steps/s ({e_paper} episodes)"
    )
    v1 = OffroadConfig.from_overrides(**V1_TASK)
    r_v1, _, e_v1 = throughput(1, "dummy", args.steps, v1, **V1_TASK)
    print(f"  the first task (hills_v1, offroad_v1.toml), same code: {r_v1:.0f} steps/s ({e_v1} episodes)")
    r2, c2, e2 = throughput(2, "subproc", 2 * args.steps, cfg)
    print(
        f"2 envs, 2 subprocesses: {r2:.0f} control steps/s wall total, {c2:.0f} per CPU-second of the workers "
        f"({e2} episodes); wall scaling {r2 / r1:.2f}x (2.0x at best; the 2 cores are shared, see load)"
    )
    r1s, _, _ = throughput(1, "subproc", args.steps, cfg)
    ipc_ms = 1e3 * (1 / r1s - 1 / r1)
    print(f"1 env in 1 subprocess: {r1s:.0f} control steps/s: {ipc_ms:.2f} ms per step in pipe round trips")
    sp = step_reset_split(args.steps, cfg)
    share = sp["resets_per_step"] * sp["reset_ms"] / (sp["step_ms"] + sp["resets_per_step"] * sp["reset_ms"])
    print(
        f"1 env: {sp['step_ms']:.2f} ms per step, {sp['reset_ms']:.1f} ms per reset, a reset every "
        f"{1 / max(sp['resets_per_step'], 1e-9):.0f} steps: resets are {100 * share:.0f} % of its time; "
        f"lockstep 2-worker ceiling with free IPC {sp['ceiling']:.2f}x"
    )
    ipc = ipc_ceiling(sp["step_ms"], cfg.obs_dim, args.steps)
    print(
        f"SubprocVecEnv on a stand-in env that busy-waits {sp['step_ms']:.2f} ms per step and never resets: "
        f"{ipc:.2f}x with 2 workers (the ceiling IPC alone puts on lockstep scaling here)"
    )
    ri = independent(args.steps)
    print(f"2 independent processes, 1 env each: {ri:.0f} control steps/s total, scaling {ri / r1:.2f}x")
    p99, mx = flat_tilt(10, cfg)
    print(f"flat ground at 4 m/s: |tilt| p99 {p99:.2f} deg, max {mx:.2f} deg")
    print(f"load after: {os.getloadavg()}")
    print(
        json.dumps(
            {
                "steps_per_s_with_resets": round(r1, 1),
                "steps_per_s_with_resets_fresh_terrains": round(r_fresh, 1),
                "steps_per_s_with_resets_paper_task": round(r_paper, 1),
                "steps_per_s_with_resets_v1_task": round(r_v1, 1),
                "steps_per_s_1proc": round(r1, 1),
                "scaling_2proc": round(r2 / r1, 3),
                "flat_tilt_deg": round(p99, 3),
                "physics_hz": cfg.physics_hz,
                "steps_per_cpu_s_1proc": round(c1, 1),
                "ipc_ms_per_step": round(ipc_ms, 3),
                "scaling_2proc_independent": round(ri / r1, 3),
                "step_ms": round(sp["step_ms"], 3),
                "reset_ms": round(sp["reset_ms"], 2),
                "reset_share": round(share, 3),
                "ceiling_2proc_lockstep": round(sp["ceiling"], 3),
                "scaling_2proc_busy_env": round(ipc, 3),
                "load_1min": round(os.getloadavg()[0], 2),
            }
        )
    )


if __name__ == "__main__":
    main()
