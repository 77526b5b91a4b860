"""Choosing a wrong expert by a rule written down before any run (docs/decisions.md, "A wrong expert that
leaves the student something to learn").

The informative wrong expert hurts ER but leaves it learning: a teacher rewarded by the primary term can
only turn a wrong term down if the student still earns some primary reward. So, from ER runs alone (never
RTW), each candidate mis-weighting of a task is scored by ER's mean final score over its seeds, as a
fraction of the correct expert's ER on the same seeds:

- it **hurts** if that fraction is at most :data:`HURT_MAX`;
- it **leaves ER learning** if the fraction is at least :data:`LEARN_MIN`;
- of the candidates that do both, the one with the lowest fraction is chosen (ties: the first listed).
  None qualifying chooses none: the candidates, not the rule, are then changed and probed again;
- nothing is chosen before every candidate and the correct expert have every declared seed (a partial
  sweep would otherwise pick from the candidates that happened to finish first).

The thresholds are compared with a tolerance of :data:`TOLERANCE`, so that a ratio of exactly 0.75 of
two means of rates (0.7500000000000001 in floating point) counts as 0.75.

The score is the task's primary measure: held-out success for navigation, the forward term's return per
episode (``primary_return``) for a Gymnasium task (Walker2d, HalfCheetah).

The chosen expert then gets a study of its own (``rtw/profiles/<study>.toml``, written once the rule has
chosen; :func:`rtw.sweep.wrong_expert.check_study_profile` holds it to the declaration): ER, RTW and w = 0.5
(:data:`STUDY_METHODS`) with the chosen candidate's terms, on the fresh seeds :data:`STUDY_SEEDS`.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd

from rtw.analysis.results import scores_by_seed

HURT_MAX = 0.75
LEARN_MIN = 0.25
TOLERANCE = 1e-9
STUDY_SEEDS = (5, 6, 7, 8, 9)
"""The chosen expert's study seeds: not the candidates' (0, 1). Training is deterministic, so on those seeds
the study's ER would repeat the very runs the rule picked for scoring lowest, and wrong-ER would look worse
than it is."""
STUDY_METHODS = ("er", "rtw", "half")
"""ER and RTW with the chosen wrong terms, and w = 0.5 on them. The teacher's weights scale the wrong terms and
start near 0.5 (half the wrong multiple) where ER has 1 (all of it): w = 0.5 tells what RTW's starting
point does from what its teacher learns."""


class Candidate(NamedTuple):
    """One mis-weighting to probe: its ER profile, what it changes (``"... xN"``) and the auxiliary term."""

    profile: str
    change: str
    term: str


@dataclass(frozen=True)
class WrongExpertStudy:
    """The candidates of one task: ER runs of each ``candidates`` profile (``data/<profile>/<task>/er/``)
    against the correct expert's ER in ``data/<correct>/<task>/er/``, scored by ``metric``; the chosen
    one's runs go to the result set ``study`` (``data/<study>/``)."""

    task: str
    metric: str
    correct: str
    candidates: tuple[Candidate, ...]
    """In the order ties are broken."""
    study: str = ""
    """The result set (and built-in profile name) of the chosen expert's ER, RTW and w = 0.5 runs."""
    seeds: tuple[int, ...] = (0, 1)
    """The seeds every candidate runs (its profile's ``[sweep] seeds``, a test checks) and compares on."""


STUDIES: dict[str, WrongExpertStudy] = {
    "nav": WrongExpertStudy(
        "nav",
        "success_rate",
        "quick",
        (
            Candidate("calibration/nav_wrong_safety_time2", "safety per safe second, x2", "safety"),
            Candidate("calibration/nav_wrong_safety_time4", "safety per safe second, x4", "safety"),
            Candidate("calibration/nav_wrong_safety_time6", "safety per safe second, x6", "safety"),
            # the second round, declared 2026-12-24 after x2-x6 all drove ER to 0 % and before it ran
            Candidate("calibration/nav_wrong_safety_time1p25", "safety per safe second, x1.25", "safety"),
            Candidate("calibration/nav_wrong_safety_time1p5", "safety per safe second, x1.5", "safety"),
            Candidate("calibration/nav_wrong_safety_time1p75", "safety per safe second, x1.75", "safety"),
        ),
        study="misspecified/nav_wrong",
    ),
    "walker": WrongExpertStudy(
        "walker",
        "primary_return",
        "walker",
        (
            Candidate("calibration/walker_wrong_ctrl30", "control cost x30", "ctrl"),
            Candidate("calibration/walker_wrong_ctrl100", "control cost x100", "ctrl"),
            Candidate("calibration/walker_wrong_survive3", "survive reward x3", "survive"),
            Candidate("calibration/walker_wrong_survive10", "survive reward x10", "survive"),
            # the second round, declared 2026-12-24 before the first round's last run finished (x10 seed 1)
            Candidate("calibration/walker_wrong_survive20", "survive reward x20", "survive"),
            Candidate("calibration/walker_wrong_survive30", "survive reward x30", "survive"),
        ),
        study="misspecified/walker_wrong",
    ),
    # declared 2026-12-24, before any HalfCheetah run (its correct expert's ER included)
    "halfcheetah": WrongExpertStudy(
        "halfcheetah",
        "primary_return",
        "halfcheetah",
        (
            Candidate("calibration/halfcheetah_wrong_ctrl10", "control cost x10", "ctrl"),
            Candidate("calibration/halfcheetah_wrong_ctrl30", "control cost x30", "ctrl"),
            Candidate("calibration/halfcheetah_wrong_ctrl100", "control cost x100", "ctrl"),
            # the second round, declared 2026-12-25 before the first round's last runs finished (x100 seeds 0-1)
            Candidate("calibration/halfcheetah_wrong_ctrl40", "control cost x40", "ctrl"),
            Candidate("calibration/halfcheetah_wrong_ctrl55", "control cost x55", "ctrl"),
            Candidate("calibration/halfcheetah_wrong_ctrl75", "control cost x75", "ctrl"),
        ),
        study="misspecified/halfcheetah_wrong",
    ),
}
"""The candidates declared before any of them ran (docs/decisions.md)."""


def _status(wrong: pd.Series, correct: pd.Series, seeds: tuple[int, ...], parked: list[int]) -> str:
    missing_wrong = [k for k in seeds if k not in wrong.index]
    missing_correct = [k for k in seeds if k not in correct.index]
    in_training = "parked in training: seeds " + " ".join(map(str, parked)) if parked else ""
    if len(missing_wrong) == len(seeds):
        return in_training or "not run yet"
    if missing_wrong:
        return "; ".join(filter(None, ("seeds missing: " + " ".join(map(str, missing_wrong)), in_training)))
    if missing_correct:
        return "correct expert's ER missing seeds: " + " ".join(map(str, missing_correct))
    if not correct.loc[list(seeds)].mean() > 0:
        return "correct expert's ER scores 0 or less: no ratio"
    return "ok"


def choose_wrong_expert(
    data_dir: str | Path, study: WrongExpertStudy, parked: Mapping[str, Collection[int]] | None = None
) -> pd.DataFrame:
    """One row per candidate: ``status`` (``ok`` once it and the correct expert have every declared seed),
    ER's mean score with it and with the correct expert on the declared seeds, their ratio, ``hurts``,
    ``learns`` and ``chosen`` (at most one row, and none until every candidate's status is ``ok``).
    ``parked``: by candidate profile, the seeds of its ER runs parked in training
    (:func:`rtw.sweep.parking.parked`), which its status names; they are not results and count for nothing."""
    root = Path(data_dir)
    correct = scores_by_seed(root, study.correct, study.task, "er", study.metric)
    rows = []
    for profile, change, _ in study.candidates:
        wrong = scores_by_seed(root, profile, study.task, "er", study.metric)
        in_training = (parked or {}).get(profile, ())
        status = _status(wrong, correct, study.seeds, [k for k in study.seeds if k in in_training])
        ok = status == "ok"
        w = float(wrong.loc[list(study.seeds)].mean()) if ok else np.nan
        c = float(correct.loc[list(study.seeds)].mean()) if ok else np.nan
        ratio = w / c if ok else np.nan
        rows.append(
            {
                "task": study.task,
                "profile": profile,
                "change": change,
                "metric": study.metric,
                "seeds": " ".join(map(str, study.seeds)),
                "status": status,
                "wrong_er": w,
                "correct_er": c,
                "ratio": ratio,
                "hurts": bool(ok and ratio <= HURT_MAX + TOLERANCE),
                "learns": bool(ok and ratio >= LEARN_MIN - TOLERANCE),
            }
        )
    table = pd.DataFrame(rows)
    table["chosen"] = False
    qualify = table[table["hurts"] & table["learns"]]
    if table["status"].eq("ok").all() and len(qualify):
        table.loc[qualify["ratio"].idxmin(), "chosen"] = True
    return table


def chosen_candidate(data_dir: str | Path, study: WrongExpertStudy) -> Candidate | None:
    """The candidate :func:`choose_wrong_expert` chooses on the results in ``data_dir``, if any yet."""
    table = choose_wrong_expert(data_dir, study)
    picked = table.index[table["chosen"]]
    return study.candidates[int(picked[0])] if len(picked) else None
