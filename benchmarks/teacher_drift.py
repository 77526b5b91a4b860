"""The RTW teacher alone, on a reward that ignores its weights: does its policy drift anyway?

Drives :class:`rtw.method.teacher.Teacher` through ``ask`` / ``tell`` with synthetic iteration statistics:
a success rate of 0.7 (``constant``) or rising 0.3 -> 0.9 over the run (``rising``), plus Gaussian
noise of std 0.036 (the nav success rate's residual noise), auxiliary means 0.1 ± 0.01, whatever the
weights; Table I's nav teacher (10 transitions per update, 10 epochs, lr 3e-4, γ 0.9, reward lag 1)
for 400 decisions, and Table I's off-road teacher (2 per update) at ``offroad_paper``'s own reward
level, noise and decision count, read from its committed RTW runs (``--data``). Drift = the policy's
mean weight over the last tenth minus the first tenth, per weight position, mean ± std (ddof 1) over
the seeds, and how many seeds rose. Settings: the paper's state, the weights held centred
(``center_weights``), the weights hidden from the state (a diagnostic: set to a constant in every
frame), and γ = 0 (no bootstrap).

    python benchmarks/teacher_drift.py [--seeds 16] [--decisions 400] [--settings "offroad_paper K=4" ...] [--data data]

Last stdout line: JSON ``{setting: {"drift_mean": [...], "drift_std": [...], "seeds_up": [...]}}``.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from rtw.analysis.teacher_signal import drift_setting, rtw_runs  # noqa: E402
from rtw.method.teacher import teacher_drift  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def offroad_paper_setting(data: Path) -> dict:
    """offroad_paper's teacher (2 transitions per update) at its committed RTW runs' own decision count,
    teacher-reward level and noise (:func:`rtw.analysis.teacher_signal.drift_setting`)."""
    return drift_setting(rtw_runs(data, "offroad_paper", "offroad"))


SETTINGS = {
    "paper K=3": dict(n_aux=3),
    "paper K=4": dict(n_aux=4),
    "paper K=3, rising reward": dict(n_aux=3, reward="rising"),
    "center_weights K=3": dict(n_aux=3, center_weights=True),
    "center_weights K=4": dict(n_aux=4, center_weights=True),
    "center_weights K=3, rising reward": dict(n_aux=3, reward="rising", center_weights=True),
    "weights hidden K=3": dict(n_aux=3, hide_weights=True),
    "gamma 0 K=3": dict(n_aux=3, gamma=0.0),
    "offroad_paper K=4": {},
    "offroad_paper center_weights K=4": {"center_weights": True},
}
FROM_DATA = {name for name in SETTINGS if name.startswith("offroad_paper")}  # read from its runs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=16)
    ap.add_argument("--decisions", type=int, default=400, help="decisions per run, where a setting sets none")
    ap.add_argument("--settings", nargs="+", choices=list(SETTINGS), metavar="NAME", help="only these settings")
    ap.add_argument("--data", type=Path, default=ROOT / "data", help="result root of the offroad_paper runs")
    args = ap.parse_args()
    out = {}
    for name, kw in SETTINGS.items():
        if args.settings and name not in args.settings:
            continue
        if name in FROM_DATA:
            kw = {**offroad_paper_setting(args.data), **kw}
            print(f"{name}: setting from {args.data}/offroad_paper: {kw}", flush=True)
        kw = {"decisions": args.decisions, **kw}
        d = np.array([teacher_drift(seed=s, **kw) for s in range(args.seeds)])
        out[name] = {
            "drift_mean": d.mean(0).round(3).tolist(),
            "drift_std": d.std(0, ddof=1).round(3).tolist(),
            "seeds_up": (d > 0).sum(0).tolist(),
        }
        print(
            f"{name}: drift {out[name]['drift_mean']} ± {out[name]['drift_std']}, "
            f"seeds up {out[name]['seeds_up']} of {args.seeds}",
            flush=True,
        )
    print(json.dumps(out))


if __name__ == "__main__":
    main()
