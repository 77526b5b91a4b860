"""Choose a teacher with a fair chance (issue 26, item 4) where the answer is known: the tiny task and a
reward that ignores the weights.

Each variant of the RTW teacher (the paper's, holds of ``k`` iterations rewarded by the success level or
its change over the hold, centred weights, γ = 0) is scored twice:

- **tiny task** (``rtw.envs.tiny``: the progress term helps, the lure term hurts): its reference run
  (:data:`rtw.envs.tiny.REFERENCE_RUN`, as ``tests/test_training.py``'s tiny-task test), ``--steps`` env
  steps per run, ``--seeds`` seeds; the score
  is the teacher's mean weight on progress minus its weight on the lure over the last 40 iterations
  (higher is better, the untrained teacher's is 0), how many seeds order them right, and the student's
  final success;
- **drift** (:func:`rtw.method.teacher.teacher_drift`, no student): a success rate of 0.7 + noise whatever
  the weights, 400 iterations, K = 3, ``--drift-seeds`` seeds; the score is the mean absolute drift of
  the weights (lower is better: a teacher should not move on a reward that holds no information).

Run it on idle cores (one run per process; about 10-20 s per tiny run here):

    python benchmarks/teacher_variants.py [--seeds 10] [--steps 100000] [--drift-seeds 8] [--only paper hold5_change]

Last stdout line: JSON ``{variant: {"gap_mean", "gap_ci95", "seeds_right", "success_mean", "drift_abs_mean"}}``.
"""

from __future__ import annotations

import argparse
import copy
import os
import tempfile
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from rtw.analysis.results import mean_ci  # noqa: E402
from rtw.envs.tiny import REFERENCE_RUN  # noqa: E402
from rtw.method.teacher import teacher_drift  # noqa: E402
from rtw.runs.config import RunConfig  # noqa: E402
from rtw.runs.files import strict_json  # noqa: E402
from rtw.train.loop import Run  # noqa: E402

VARIANTS: dict[str, dict] = {
    "paper": {},
    "hold3_level": {"hold_iterations": 3},
    "hold3_change": {"hold_iterations": 3, "hold_reward": "change"},
    "hold5_level": {"hold_iterations": 5},
    "hold5_change": {"hold_iterations": 5, "hold_reward": "change"},
    "hold10_change": {"hold_iterations": 10, "hold_reward": "change"},
    "center_weights": {"center_weights": True},
    "gamma0": {"gamma": 0.0},
}
"""Teacher settings laid over the tiny task's reference teacher (:data:`rtw.envs.tiny.REFERENCE_RUN`)."""


def tiny_run(variant: dict, seed: int, steps: int, folder: Path) -> tuple[float, float]:
    """``(w_progress - w_lure, final success)`` of one RTW run on the tiny task."""
    ref = copy.deepcopy(REFERENCE_RUN)
    ref.update(total_timesteps=steps, teacher={**ref["teacher"], **variant})
    cfg = RunConfig(task="tiny", method="rtw", seed=seed, **ref)
    run = Run(cfg, folder)
    run.train()
    last = pd.read_csv(folder / "progress.csv").tail(40)
    return float(last["teacher_mean_w0"].mean() - last["teacher_mean_w1"].mean()), float(last["success_rate"].mean())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--drift-seeds", type=int, default=8)
    ap.add_argument("--only", nargs="*", choices=sorted(VARIANTS), help="these variants only")
    args = ap.parse_args()
    out: dict[str, dict] = {}
    for name in args.only or VARIANTS:
        variant = VARIANTS[name]
        with tempfile.TemporaryDirectory() as tmp:
            runs = [tiny_run(variant, s, args.steps, Path(tmp) / f"s{s}") for s in range(args.seeds)]
        gaps, success = (np.array(v) for v in zip(*runs, strict=True))
        lo, hi = mean_ci(gaps)
        drift = [teacher_drift(n_aux=3, seed=s, decisions=400, **variant) for s in range(args.drift_seeds)]
        out[name] = {
            "gap_mean": float(gaps.mean()),
            "gap_ci95": [lo, hi],
            "seeds_right": int((gaps > 0).sum()),
            "seeds": len(gaps),
            "success_mean": float(success.mean()),
            "drift_abs_mean": float(np.abs(np.array(drift)).mean()),
        }
        r = out[name]
        print(
            f"{name:15s} gap {r['gap_mean']:+.3f} [{lo:+.3f}, {hi:+.3f}], {r['seeds_right']}/{r['seeds']} seeds right, "
            f"success {r['success_mean']:.2f}, |drift| {r['drift_abs_mean']:.3f}",
            flush=True,
        )
    print(strict_json(out))  # NaN (one seed: no CI) as null


if __name__ == "__main__":
    main()
