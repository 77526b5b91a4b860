"""The off-road task's calibration targets (docs/decisions.md, "The rock-field terrain"), computed from a
result set's run folders.

A task that a fixed rule solves does not test reward shaping, so the off-road task is calibrated
against baselines that do not learn and against ER, never against RTW:

- the straight-at-goal heuristic at its best fixed speed succeeds on at most ``HEURISTIC_MAX`` of the
  held-out terrains;
- the privileged MPPI (whole heightfield, identified vehicle model) on at least ``MPPI_MIN``;
- ER beats the heuristic by at least ``ER_MARGIN`` (mean over seeds, paired by terrain);
- ER has converged: its periodic held-out success, averaged over seeds, changes by at most
  ``CONVERGED_MAX`` between the last fifth of training and the fifth before it;
- a run takes at most ``RUN_MINUTES_MAX`` minutes (median, two runs at a time on 2 cores).

:func:`offroad_calibration` reads ``data/<profile>/offroad/{heuristic,mppi,er}/seed*/`` and returns
every figure with its target and verdict. Success rates are fractions in [0, 1]; times in seconds.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from rtw.analysis.results import episode_table, final_table, mean_ci, paired_by_instance, progress_table
from rtw.runs.files import read_json

HEURISTIC_MAX = 0.30
MPPI_MIN = 0.45
ER_MARGIN = 0.15
CONVERGED_MAX = 0.05
RUN_MINUTES_MAX = 15.0


def _success_by_terrain(episodes: pd.DataFrame, method: str) -> pd.DataFrame:
    """Success (0/1) per seed (rows) and held-out terrain (columns) of ``method``."""
    sel = episodes[episodes["method"] == method]
    return sel.pivot_table(index="seed", columns="instance", values="success", aggfunc="mean")


def last_two_fifths(run: pd.DataFrame) -> tuple[float, float, int]:
    """Mean periodic held-out success of one run (its ``progress.csv`` rows with an evaluation) over the
    last fifth of training and over the fifth before it, by timesteps, and the evaluations in the two."""
    frac = run["timesteps"] / run["timesteps"].max()
    last = run.loc[frac > 0.8, "eval_success_rate"].mean()
    before = run.loc[(frac > 0.6) & (frac <= 0.8), "eval_success_rate"].mean()
    return float(last), float(before), int(run.loc[frac > 0.6, "eval_success_rate"].notna().sum())


def convergence(progress: pd.DataFrame, method: str = "er") -> dict[str, Any]:
    """Mean periodic held-out success of ``method`` in the last fifth of training and the fifth
    before it (by timesteps, each run's own total), averaged over seeds, with a t CI of the
    difference over seeds (:func:`rtw.analysis.results.mean_ci`)."""
    rows = progress[(progress["method"] == method) & progress["eval_success_rate"].notna()]
    per_seed = [last_two_fifths(run) for _, run in rows.groupby("seed")]
    if not per_seed:
        return {"n_seeds": 0}
    last, before, evals = (np.array(v, dtype=float) for v in zip(*per_seed, strict=True))
    diff = last - before
    lo, hi = mean_ci(diff)
    return {
        "n_seeds": len(per_seed),
        "last_fifth": float(np.nanmean(last)),
        "fifth_before": float(np.nanmean(before)),
        "difference": float(np.nanmean(diff)),
        "difference_ci95": [lo, hi],
        "evaluations_per_seed_in_last_two_fifths": float(evals.mean()),
    }


def offroad_calibration(
    data: str | Path, profile: str = "quick", run_minutes_max: float = RUN_MINUTES_MAX
) -> dict[str, Any]:
    """Every calibration figure of the off-road task in ``data/<profile>`` with its target and verdict
    (``None`` where the result set lacks the runs it needs); ``run_minutes_max``: the target for one run."""
    root = Path(data) / profile / "offroad"
    if not root.exists():
        raise FileNotFoundError(f"no off-road results in {root}")
    final = final_table(Path(data) / profile, "offroad")
    episodes = episode_table(Path(data) / profile, "offroad")
    progress = progress_table(Path(data) / profile, "offroad")
    out: dict[str, Any] = {"profile": profile, "targets": {}}

    def rate(method: str) -> float | None:
        sel = final[final["method"] == method] if len(final) else final
        return float(sel["success_rate"].mean()) if len(sel) else None

    heuristic, mppi = rate("heuristic"), rate("mppi")
    out["heuristic_success"], out["mppi_success"] = heuristic, mppi
    heur_json = root / "heuristic" / "seed0" / "eval.json"
    if heur_json.exists():
        ev = read_json(heur_json)
        out["heuristic_speed_mps"] = ev.get("speed_mps")
        out["heuristic_success_by_speed"] = ev.get("success_by_speed")
    out["targets"]["heuristic"] = _verdict(
        heuristic, f"<= {HEURISTIC_MAX:.0%}", heuristic is not None and heuristic <= HEURISTIC_MAX
    )
    out["targets"]["mppi"] = _verdict(mppi, f">= {MPPI_MIN:.0%}", mppi is not None and mppi >= MPPI_MIN)

    pair = paired_by_instance(episodes, "er", "heuristic", common_seeds=False)
    if pair["instances"]:
        margin = pair["difference"]
        er = _success_by_terrain(episodes, "er")
        out["er_seeds"] = len(pair["seeds_a"])
        out["er_success"] = float(er.to_numpy().mean())
        out["er_success_per_seed"] = [float(v) for v in er.mean(axis=1)]
        out["er_minus_heuristic"] = margin
        out["er_minus_heuristic_ci95"] = pair["ci95"]
        out["targets"]["er_margin"] = _verdict(margin, f">= +{100 * ER_MARGIN:.0f} points", margin >= ER_MARGIN)
    else:
        out["targets"]["er_margin"] = _verdict(None, f">= +{100 * ER_MARGIN:.0f} points", False)

    conv = convergence(progress) if len(progress) else {"n_seeds": 0}
    out["er_convergence"] = conv
    d = conv.get("difference")
    out["targets"]["er_converged"] = _verdict(
        d, f"within ±{100 * CONVERGED_MAX:.0f} points", d is not None and abs(d) <= CONVERGED_MAX
    )

    learners = progress[~progress["method"].isin(["heuristic", "mppi"])] if len(progress) else progress
    if len(learners):
        minutes = learners.groupby(["method", "seed"])["wall_s"].max() / 60.0
        out["run_minutes_median"] = float(minutes.median())
        out["run_minutes_range"] = [float(minutes.min()), float(minutes.max())]
        out["n_runs_timed"] = int(len(minutes))
        ok = out["run_minutes_median"] <= run_minutes_max
        out["targets"]["run_minutes"] = _verdict(out["run_minutes_median"], f"<= {run_minutes_max:.0f} min", ok)
    return out


def _verdict(value: float | None, target: str, met: bool) -> dict[str, Any]:
    return {"value": value, "target": target, "met": bool(met) if value is not None else None}
