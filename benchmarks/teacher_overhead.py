"""Time per training iteration, RTW vs ER, same task, config and seed, in one run.

Two figures, both from the training process's CPU time (``time.process_time``), which other processes
on the machine do not inflate (wall time is printed beside it):

- ``rtw_over_er_time_ratio``: median CPU time per iteration of an RTW run over that of an ER run
  (after a discarded warm-up run that fills the map cache; the methods alternate). The two students
  behave differently (different weights, different resets), so this ratio also carries that noise.
- ``teacher_overhead_fraction``: the CPU time spent inside the teacher's ``ask``/``tell`` (its
  forward pass and its PPO updates) per iteration, over ER's iteration time: the teacher's own cost.

    python benchmarks/teacher_overhead.py [--task nav] [--profile quick] [--iterations 30]

Last line: ``{"rtw_over_er_time_ratio": ..., "teacher_overhead_fraction": ..., ...}`` (target ratio <= 1.02).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import rtw.train.loop  # noqa: E402
from rtw.method.teacher import Teacher  # noqa: E402
from rtw.sweep.profiles import load_profile  # noqa: E402


class TimedTeacher(Teacher):
    """The RTW teacher, counting the CPU time of its ask/tell calls."""

    cpu_s = 0.0

    def ask(self):
        t0 = time.process_time()
        try:
            return super().ask()
        finally:
            TimedTeacher.cpu_s += time.process_time() - t0

    def tell(self, stats):
        t0 = time.process_time()
        try:
            return super().tell(stats)
        finally:
            TimedTeacher.cpu_s += time.process_time() - t0


def per_iteration_seconds(
    task: str, method: str, profile: str, iterations: int, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """CPU and wall seconds of each iteration (warm-up iterations dropped)."""
    cfg = load_profile(profile).run_config(task, method, seed)
    cfg.total_timesteps = iterations * cfg.iteration_steps
    cfg.eval.every_iterations = 0
    cfg.checkpoint_every = 10**9
    with tempfile.TemporaryDirectory() as d:
        rtw.train.loop.Run(cfg, d).train()
        df = pd.read_csv(os.path.join(d, "progress.csv"))
    return np.diff(df["cpu_s"].to_numpy())[2:], np.diff(df["wall_s"].to_numpy())[2:]


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--task", default="nav")
    p.add_argument("--profile", default="quick")
    p.add_argument("--iterations", type=int, default=30)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    rtw.train.loop.Teacher = TimedTeacher  # the training loop builds this class for method "rtw"
    t0 = time.perf_counter()
    per_iteration_seconds(a.task, "er", a.profile, a.iterations, a.seed)  # warm-up: map cache, imports
    cpu = {"er": [], "rtw": []}
    wall = {"er": [], "rtw": []}
    n_rtw_iterations = 0
    for order in (("er", "rtw"), ("rtw", "er")):
        for method in order:
            c, w = per_iteration_seconds(a.task, method, a.profile, a.iterations, a.seed)
            cpu[method].append(c)
            wall[method].append(w)
            n_rtw_iterations += a.iterations if method == "rtw" else 0
    er, rtw_ = np.concatenate(cpu["er"]), np.concatenate(cpu["rtw"])
    ratio = float(np.median(rtw_) / np.median(er))
    overhead = TimedTeacher.cpu_s / n_rtw_iterations / float(np.median(er))
    print(
        f"task {a.task}, profile {a.profile}, {a.iterations} iterations x 2 per method, load {os.getloadavg()[0]:.2f}"
    )
    for name, m in (("ER ", "er"), ("RTW", "rtw")):
        print(
            f"{name}: median {1000 * np.median(np.concatenate(cpu[m])):.1f} ms CPU, "
            f"{1000 * np.median(np.concatenate(wall[m])):.1f} ms wall per iteration"
        )
    print(f"teacher ask+tell: {1000 * TimedTeacher.cpu_s / n_rtw_iterations:.2f} ms CPU per iteration")
    print(f"RTW / ER CPU time per iteration: {ratio:.4f} (target <= 1.02); teacher's own share {overhead:.4f}")
    print(f"total {time.perf_counter() - t0:.0f} s")
    out = {
        "rtw_over_er_time_ratio": round(ratio, 4),
        "teacher_overhead_fraction": round(overhead, 5),
        "er_ms_per_iteration": round(1000 * float(np.median(er)), 2),
        "rtw_ms_per_iteration": round(1000 * float(np.median(rtw_)), 2),
        "task": a.task,
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
