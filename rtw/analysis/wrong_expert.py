"""Choosing a wrong expert by a rule written down before any run (docs/decisions.md, "A wrong expert that
leaves the student something to learn").

The informative wrong expert hurts ER but leaves it learning: a teacher rewarded by the primary term can
only turn a wrong term down if the student still earns some primary reward. So, from ER runs alone (never
RTW), each candidate mis-weighting of a task is scored by ER's mean final score over its seeds, as a
fraction of the correct expert's ER on the same seeds:

- it **hurts** if that fraction is at most :data:`HURT_MAX`;
- it **leaves ER learning** if the fraction is at least :data:`LEARN_MIN`;
- of the candidates that do both, the one with the lowest fraction is chosen (ties: the first listed).
  None qualifying chooses none: the candidates, not the rule, are then changed and probed again.

The score is the task's primary measure: held-out success for navigation, the forward term's return per
episode (``primary_return``) for a Gymnasium walker.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from rtw.analysis.results import final_table

HURT_MAX = 0.75
LEARN_MIN = 0.25


@dataclass(frozen=True)
class WrongExpertStudy:
    """The candidates of one task: ER runs of each ``candidates`` profile (``data/<profile>/<task>/er/``)
    against the correct expert's ER in ``data/<correct>/<task>/er/``, scored by ``metric``."""

    task: str
    metric: str
    correct: str
    candidates: tuple[tuple[str, str], ...]
    """(profile, what it mis-weights), in the order ties are broken."""


STUDIES: dict[str, WrongExpertStudy] = {
    "nav": WrongExpertStudy(
        "nav",
        "success_rate",
        "quick",
        (
            ("calibration/nav_wrong_safety_time1", "safety per safe second, x1"),
            ("calibration/nav_wrong_safety_time2", "safety per safe second, x2"),
            ("calibration/nav_wrong_safety_time4", "safety per safe second, x4"),
        ),
    ),
    "walker": WrongExpertStudy(
        "walker",
        "primary_return",
        "walker",
        (
            ("calibration/walker_wrong_ctrl30", "control cost x30"),
            ("calibration/walker_wrong_ctrl100", "control cost x100"),
            ("calibration/walker_wrong_survive3", "survive reward x3"),
            ("calibration/walker_wrong_survive10", "survive reward x10"),
        ),
    ),
}
"""The candidates declared before any of them ran (docs/decisions.md)."""


def _er_scores(root: Path, profile: str, task: str, metric: str) -> pd.Series:
    """ER's final ``metric`` per seed in ``data/<profile>/<task>/er/`` (empty if there are none)."""
    if not (root / profile).is_dir():
        return pd.Series(dtype=float)
    fin = final_table(root, profile)
    if fin.empty or metric not in fin:
        return pd.Series(dtype=float)
    g = fin[(fin["task"] == task) & (fin["method"] == "er")]
    return g.set_index("seed")[metric].astype(float).sort_index()


def choose_wrong_expert(data_dir: str | Path, study: WrongExpertStudy) -> pd.DataFrame:
    """One row per candidate: its seeds (those the correct ER has too), ER's mean score with it and with the
    correct expert on those seeds, their ratio, ``hurts``, ``learns`` and ``chosen`` (at most one row)."""
    root = Path(data_dir)
    correct = _er_scores(root, study.correct, study.task, study.metric)
    rows = []
    for profile, change in study.candidates:
        wrong = _er_scores(root, profile, study.task, study.metric)
        seeds = sorted(set(wrong.index) & set(correct.index))
        w = float(wrong.loc[seeds].mean()) if seeds else np.nan
        c = float(correct.loc[seeds].mean()) if seeds else np.nan
        ratio = w / c if seeds and c > 0 else np.nan
        rows.append(
            {
                "task": study.task,
                "profile": profile,
                "change": change,
                "metric": study.metric,
                "seeds": " ".join(map(str, seeds)),
                "wrong_er": w,
                "correct_er": c,
                "ratio": ratio,
                "hurts": bool(np.isfinite(ratio) and ratio <= HURT_MAX),
                "learns": bool(np.isfinite(ratio) and ratio >= LEARN_MIN),
            }
        )
    table = pd.DataFrame(rows)
    table["chosen"] = False
    ok = table[table["hurts"] & table["learns"]]
    if len(ok):
        table.loc[ok["ratio"].idxmin(), "chosen"] = True
    return table
