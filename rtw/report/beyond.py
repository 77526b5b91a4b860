"""Verdicts of the studies beyond the paper (``figures/README.md``, "Beyond the paper"): each a comparison of
one method of one result set with another on the same task, final held-out success, the difference of the
means over seeds with its 95 % bootstrap CI (independent resampling, as Table II's RTW - ER).

A study that has not been run (no runs of either side in ``data/``) is listed as such, not left out, so
the README says what is still open. Success rates are fractions in [0, 1]; differences are shown in points.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from rtw.analysis import results

BEYOND_VERDICTS = ("better", "worse", "no difference detected", "too few seeds", "not run yet")
MIN_SEEDS = 3
"""Seeds each side needs for a verdict: with fewer the bootstrap CI of a mean over seeds is too narrow to
mean anything (one seed has none)."""


@dataclass(frozen=True)
class Side:
    """One side of a comparison: ``method`` of ``task`` in the result set ``profile`` (``data/<profile>/``)."""

    profile: str
    method: str
    label: str


@dataclass(frozen=True)
class Comparison:
    """``a`` minus ``b`` on ``task``; ``note`` says what else differs between the two."""

    study: str
    task: str
    a: Side
    b: Side
    note: str = ""


SIGNAL = Side("ablations/nav_rtw_signal", "rtw", "RTW, centred weights (fixed bootstrap)")
QUICK_RTW_NOTE = "the quick RTW runs predate the teacher's bootstrap fix: the difference holds both changes"
COMPARISONS: tuple[Comparison, ...] = (
    Comparison("A teacher with a fair chance (nav)", "nav", SIGNAL, Side("quick", "er", "ER")),
    Comparison("A teacher with a fair chance (nav)", "nav", SIGNAL, Side("quick", "half", "w = 0.5")),
    Comparison(
        "A teacher with a fair chance (nav)",
        "nav",
        SIGNAL,
        Side("quick", "rtw", "RTW, paper's teacher"),
        QUICK_RTW_NOTE,
    ),
    Comparison(
        "A mis-specified expert (nav, safety x10 per second)",
        "nav",
        Side("misspecified/nav_misspecified", "rtw", "wrong-RTW"),
        Side("misspecified/nav_misspecified", "er", "wrong-ER"),
    ),
    Comparison(
        "Off-road as the paper specifies it (Table I's student, 3 M steps)",
        "offroad",
        Side("offroad_paper", "rtw", "RTW"),
        Side("offroad_paper", "er", "ER"),
        "the sweep is in progress: the seeds finished so far",
    ),
    Comparison("Walker2d-v5, the env's own terms", "walker", Side("walker", "rtw", "RTW"), Side("walker", "er", "ER")),
)
"""The studies beyond the paper, in the order the README lists them."""


def _success(root: Path, side: Side, task: str) -> np.ndarray:
    if not (root / side.profile).is_dir():
        return np.zeros(0)
    fin = results.final_table(root, side.profile)
    if fin.empty:
        return np.zeros(0)
    g = fin[(fin["task"] == task) & (fin["method"] == side.method)]
    return g.sort_values("seed")["success_rate"].to_numpy(float)


def verdict(diff: float, low: float, high: float) -> str:
    """``better`` if the CI of ``a - b`` is above 0, ``worse`` if below, else ``no difference detected``."""
    if np.isfinite(low) and low > 0:
        return "better"
    if np.isfinite(high) and high < 0:
        return "worse"
    return "no difference detected" if np.isfinite(diff) else "not run yet"


def _verdict(d: tuple[float, float, float], n_a: int, n_b: int) -> str:
    if not (n_a and n_b):
        return "not run yet"
    return verdict(*d) if min(n_a, n_b) >= MIN_SEEDS else "too few seeds"


def beyond_table(data_dir: str | Path, comparisons: tuple[Comparison, ...] = COMPARISONS) -> pd.DataFrame:
    """One row per comparison: seeds and mean success of each side, ``diff`` (``a - b``) with its CI, and
    the verdict (:data:`BEYOND_VERDICTS`: ``not run yet`` while either side has no finished run, ``too few
    seeds`` while one has fewer than :data:`MIN_SEEDS`)."""
    root = Path(data_dir)
    rows = []
    for c in comparisons:
        a, b = _success(root, c.a, c.task), _success(root, c.b, c.task)
        d = results.diff_ci(a, b) if a.size and b.size else (np.nan, np.nan, np.nan)
        rows.append(
            {
                "study": c.study,
                "task": c.task,
                "a": c.a.label,
                "a_profile": c.a.profile,
                "a_seeds": a.size,
                "a_success": float(a.mean()) if a.size else np.nan,
                "b": c.b.label,
                "b_profile": c.b.profile,
                "b_seeds": b.size,
                "b_success": float(b.mean()) if b.size else np.nan,
                "diff": d[0],
                "diff_ci_low": d[1],
                "diff_ci_high": d[2],
                "verdict": _verdict(d, a.size, b.size),
                "note": c.note,
            }
        )
    return pd.DataFrame(rows)


SIDE_COLUMNS = ("", "_profile", "_seeds", "_success")


def _pts(x: float) -> str:
    return "–" if not np.isfinite(x) else f"{100 * x:+.1f}"


def beyond_display(table: pd.DataFrame) -> pd.DataFrame:
    """The README's table: the comparison, both sides' success (% and seeds), the difference in points."""

    def side(label: str, profile: str, n: int, s: float) -> str:
        seeds = f"{n} seed" + ("s" if n != 1 else "")
        return f"{label} (data/{profile}): " + (f"{100 * s:.1f} % ({seeds})" if n else "no runs")

    return pd.DataFrame(
        {
            "Study": table["study"],
            "A": [side(*r) for r in zip(*(table[f"a{k}"] for k in SIDE_COLUMNS), strict=True)],
            "B": [side(*r) for r in zip(*(table[f"b{k}"] for k in SIDE_COLUMNS), strict=True)],
            "A − B, points [95 % CI]": [
                "–"
                if not np.isfinite(d)
                else f"{_pts(d)}" + ("" if v == "too few seeds" else f" [{_pts(lo)}, {_pts(hi)}]")
                for d, lo, hi, v in zip(
                    table["diff"], table["diff_ci_low"], table["diff_ci_high"], table["verdict"], strict=True
                )
            ],
            "Verdict": [v + (f" ({n})" if n else "") for v, n in zip(table["verdict"], table["note"], strict=True)],
        }
    )
