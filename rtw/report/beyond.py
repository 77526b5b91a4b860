"""Verdicts of the studies beyond the paper (``figures/README.md``, "Beyond the paper"): each a comparison of
one method of one result set with another on the same task, on the seeds both sides have, by the task's
primary measure (held-out success for the paper's tasks; the forward term's return per episode,
``primary_return``, for a Gymnasium walker, whose "success" only means it did not fall): the difference of
the means over those seeds with its 95 % Welch-t CI (the two sides independent, as Table II's RTW - ER).

A study that has not been run (no runs of either side in ``data/``) is listed as such, not left out, so
the README says what is still open. Success rates are fractions in [0, 1] (differences shown in points);
returns are per episode.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from rtw.analysis import results, wrong_expert
from rtw.envs import GYM_TASKS

BEYOND_VERDICTS = ("better", "worse", "no difference detected", "too few seeds", "no common seeds yet", "not run yet")
MIN_SEEDS = 3
"""Seeds each side needs for a verdict: with fewer a CI of a mean over seeds rests on one or two degrees of
freedom (one seed has none)."""


@dataclass(frozen=True)
class Side:
    """One side of a comparison: ``method`` of ``task`` in the result set ``profile`` (``data/<profile>/``)."""

    profile: str
    method: str
    label: str


@dataclass(frozen=True)
class Comparison:
    """``a`` minus ``b`` on ``task`` by ``metric`` (a summary key of ``eval.json``); ``note`` says what else
    differs between the two."""

    study: str
    task: str
    a: Side
    b: Side
    note: str = ""
    metric: str = "success_rate"


WRONG_EXPERT_LABELS = {task: g.gym_id.split("-")[0] for task, g in GYM_TASKS.items()}
"""A wrong-expert study's task as its verdict rows name it (else the task's name)."""
WRONG_EXPERT_SIDES = {"rtw": "wrong-RTW", "er": "wrong-ER", "half": "w = 0.5 on the wrong terms"}
"""A wrong-expert study's methods as its verdict rows name them."""
SIGNAL = Side("ablations/nav_rtw_signal", "rtw", "RTW, centred weights (fixed bootstrap)")
OFFROAD_SIGNAL = Side("ablations/offroad_rtw_signal", "rtw", "RTW, centred weights")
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
        "10 seeds each: seeds 5-9 were added, as the issue's rule asks, when the CIs overlapped at 5",
    ),
    *(
        Comparison("A teacher with a fair chance (off-road as the paper specifies it)", "offroad", OFFROAD_SIGNAL, b)
        for b in (
            Side("offroad_paper", "er", "ER"),
            Side("offroad_paper", "half", "w = 0.5"),
            Side("offroad_paper", "rtw", "RTW, paper's teacher (fixed bootstrap)"),
        )
    ),
    *(
        Comparison(
            f"{g.gym_id}, the env's own terms",
            task,
            Side(task, "rtw", "RTW"),
            Side(task, "er", "ER"),
            metric="primary_return",
        )
        for task, g in GYM_TASKS.items()
    ),
    *(
        Comparison(
            f"The wrong expert the declared rule chose ({WRONG_EXPERT_LABELS.get(s.task, s.task)})",
            s.task,
            Side(s.study, a, WRONG_EXPERT_SIDES[a]),
            Side(s.study, b, WRONG_EXPERT_SIDES[b]),
            metric=s.metric,
        )
        for s in wrong_expert.STUDIES.values()
        for a, b in (("rtw", "er"), ("rtw", "half"), ("half", "er"))  # the last: what RTW's starting point gains
    ),
)
"""The studies beyond the paper, in the order the README lists them."""


def source_folders(data_dir: str | Path, table: pd.DataFrame) -> list[Path]:
    """The run folders :func:`beyond_table` compared (both sides, the common seeds of each row)."""
    root = Path(data_dir)
    return [
        root / profile / task / method / f"seed{seed}"
        for task, seeds, *sides in zip(
            table["task"],
            table["seeds"],
            table["a_profile"],
            table["a_method"],
            table["b_profile"],
            table["b_method"],
            strict=True,
        )
        for profile, method in (sides[:2], sides[2:])
        for seed in str(seeds).split()
    ]


def verdict(diff: float, low: float, high: float) -> str:
    """``better`` if the CI of ``a - b`` is above 0, ``worse`` if below, else ``no difference detected``."""
    if np.isfinite(low) and low > 0:
        return "better"
    if np.isfinite(high) and high < 0:
        return "worse"
    return "no difference detected" if np.isfinite(diff) else "not run yet"


def _verdict(d: tuple[float, float, float], n: int, ran: bool) -> str:
    if not n:
        return "no common seeds yet" if ran else "not run yet"
    return verdict(*d) if n >= MIN_SEEDS else "too few seeds"


def beyond_table(data_dir: str | Path, comparisons: tuple[Comparison, ...] = COMPARISONS) -> pd.DataFrame:
    """One row per comparison, on the seeds both sides have (``seeds``, ``n_seeds``): each side's mean
    ``metric``, ``diff`` (``a - b``) with its CI, and the verdict (:data:`BEYOND_VERDICTS`: ``not run yet``
    while a side has no finished run, ``too few seeds`` under :data:`MIN_SEEDS` common ones). ``note`` adds
    when both sides sit at 0 on every seed: then there is nothing to compare."""
    root = Path(data_dir)
    rows = []
    for c in comparisons:
        sa = results.scores_by_seed(root, c.a.profile, c.task, c.a.method, c.metric)
        sb = results.scores_by_seed(root, c.b.profile, c.task, c.b.method, c.metric)
        seeds = sorted(set(sa.index) & set(sb.index))
        a, b = sa.loc[seeds].to_numpy(float), sb.loc[seeds].to_numpy(float)
        d = results.diff_ci(a, b) if seeds else (np.nan, np.nan, np.nan)
        floor = bool(seeds) and not (a.any() or b.any())
        note = "; ".join(n for n in (c.note, "both 0 on every seed: nothing to compare" if floor else "") if n)
        rows.append(
            {
                "study": c.study,
                "task": c.task,
                "metric": c.metric,
                "seeds": " ".join(map(str, seeds)),
                "n_seeds": len(seeds),
                "a": c.a.label,
                "a_profile": c.a.profile,
                "a_method": c.a.method,
                "a_mean": float(a.mean()) if seeds else np.nan,
                "b": c.b.label,
                "b_profile": c.b.profile,
                "b_method": c.b.method,
                "b_mean": float(b.mean()) if seeds else np.nan,
                "diff": d[0],
                "diff_ci_low": d[1],
                "diff_ci_high": d[2],
                "verdict": _verdict(d, len(seeds), bool(len(sa) and len(sb))),
                "note": note,
            }
        )
    return pd.DataFrame(rows)


def _value(x: float, metric: str, signed: bool = False) -> str:
    """A success fraction as percent (points when ``signed``), a return as it is."""
    if not np.isfinite(x):
        return "–"
    if metric == "success_rate":
        return f"{100 * x:+.1f}" if signed else f"{100 * x:.1f} %"
    return f"{x:+.0f}" if signed else f"{x:.0f}"


def beyond_display(table: pd.DataFrame) -> pd.DataFrame:
    """The README's table: the comparison and measure, the common seeds, both sides' means, A − B with its CI
    (points of success, or the return's units), the verdict and its note."""
    diffs = []
    for r in table.itertuples(index=False):
        if not np.isfinite(r.diff):
            diffs.append("–")
            continue
        ci = (
            ""
            if r.verdict == "too few seeds"
            else (f" [{_value(r.diff_ci_low, r.metric, True)}, {_value(r.diff_ci_high, r.metric, True)}]")
        )
        diffs.append(_value(r.diff, r.metric, True) + ci)
    return pd.DataFrame(
        {
            "Study": table["study"],
            "Measure": table["metric"].map(MEASURES).fillna(table["metric"]),
            "A": [f"{x} (data/{p})" for x, p in zip(table["a"], table["a_profile"], strict=True)],
            "B": [f"{x} (data/{p})" for x, p in zip(table["b"], table["b_profile"], strict=True)],
            "Seeds (both)": table["seeds"].replace("", "–"),
            "A, B": [
                f"{_value(a, m)}, {_value(b, m)}"
                for a, b, m in zip(table["a_mean"], table["b_mean"], table["metric"], strict=True)
            ],
            "A − B [95 % CI]": diffs,
            "Verdict": [v + (f" ({n})" if n else "") for v, n in zip(table["verdict"], table["note"], strict=True)],
        }
    )


MEASURES = {"success_rate": "held-out success", "primary_return": "forward return per episode"}
"""The measure's name in the README's table."""


NOTE = (
    "Studies this project added (issues 22, 25, 26; `docs/decisions.md`), each A minus B on the seeds both "
    "sides have, by the task's primary measure (held-out success; on a Gymnasium task, Walker2d or "
    "HalfCheetah, the forward term's return per episode), 95 % Welch-t CI over those seeds (the two sides "
    "independent). Verdict: *better* / *worse* when "
    f"the CI excludes 0, else *no difference detected*, given {MIN_SEEDS} common seeds at least (else *too few "
    "seeds*); *not run yet* while a side has no finished run (`rtw.report.beyond`).\n\n"
)
"""What the table shows and the rule of its verdicts (``beyond_paper.md`` and ``figures/README.md``)."""
