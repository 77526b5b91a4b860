"""Wall time per training iteration, RTW vs ER, same task, config and seed, in one run.

RTW adds one teacher forward pass per iteration and a teacher PPO update every ``n_steps``
iterations; this measures what that costs relative to the student's own iteration.

    python benchmarks/teacher_overhead.py [--task nav] [--profile quick] [--iterations 30]

Last line: ``{"rtw_over_er_time_ratio": ...}`` (target <= 1.02).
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

from rtw.experiments import load_profile  # noqa: E402
from rtw.training import Run  # noqa: E402


def per_iteration_seconds(task: str, method: str, profile: str, iterations: int, seed: int) -> np.ndarray:
    cfg = load_profile(profile).run_config(task, method, seed)
    cfg.total_timesteps = iterations * cfg.iteration_steps
    cfg.eval.every_iterations = 0
    cfg.checkpoint_every = 10**9
    with tempfile.TemporaryDirectory() as d:
        Run(cfg, d).train()
        wall = pd.read_csv(os.path.join(d, "progress.csv"))["wall_s"].to_numpy()
    return np.diff(wall)[2:]  # drop warm-up iterations


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--task", default="nav")
    p.add_argument("--profile", default="quick")
    p.add_argument("--iterations", type=int, default=30)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    times = {"er": [], "rtw": []}
    t0 = time.perf_counter()
    for _ in range(2):  # interleave to cancel drift of the machine's load
        for method in ("er", "rtw"):
            times[method].append(per_iteration_seconds(a.task, method, a.profile, a.iterations, a.seed))
    er, rtw = np.concatenate(times["er"]), np.concatenate(times["rtw"])
    ratio = float(np.median(rtw) / np.median(er))
    print(
        f"task {a.task}, profile {a.profile}, {a.iterations} iterations x 2 per method, load {os.getloadavg()[0]:.2f}"
    )
    print(f"ER : median {1000 * np.median(er):.1f} ms per iteration")
    print(f"RTW: median {1000 * np.median(rtw):.1f} ms per iteration")
    print(f"RTW / ER time per iteration: {ratio:.4f} (target <= 1.02), total {time.perf_counter() - t0:.0f} s")
    print(
        json.dumps(
            {
                "rtw_over_er_time_ratio": round(ratio, 4),
                "er_ms_per_iteration": round(1000 * float(np.median(er)), 2),
                "rtw_ms_per_iteration": round(1000 * float(np.median(rtw)), 2),
                "task": a.task,
            }
        )
    )


if __name__ == "__main__":
    main()
