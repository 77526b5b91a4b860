"""Wrong experts: ER and RTW trained with the same mis-weighted terms, beside both with the correct ones.

Two kinds of study, one table and one figure each:

- **The first, on navigation** (:data:`NAV_X10`; docs/decisions.md, "Navigation baselines and open
  questions"): ``data/misspecified/nav_misspecified/nav/{er,rtw}/`` (``rtw/profiles/misspecified/
  nav_misspecified.toml``: safety per safe second at 10x) beside the shown profile's ER and RTW.
- **The wrong expert chosen by the declared rule** (:mod:`rtw.analysis.wrong_expert`; one per task once it has
  chosen, :func:`chosen_studies`): ``data/<study>/<task>/{er,rtw,half}/`` beside the correct expert's ER and
  RTW, by the task's primary measure (held-out success, or the forward term's return for a Gymnasium task).

Each table: the final measure with its 95 % CI over seeds, and on the wrong expert's RTW row RTW minus ER
on the seeds both have; each figure: RTW's weight on the wrong term over training, and below it the
teacher's reward (the student's training success, or its primary reward per step).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure  # no pyplot: headless (Agg canvas)

from rtw.analysis import results, wrong_expert
from rtw.analysis.results import diff_ci, mean_ci
from rtw.report.format import fmt, fmt_ci, pct_ci
from rtw.sweep import parking


@dataclass(frozen=True)
class Study:
    """A wrong expert's runs (result set ``profile``) beside the correct expert's (``base``) on ``task``.

    :param term: the auxiliary term the wrong expert mis-weights (the figure draws RTW's weight on it).
    :param expert: what is wrong, for labels (``"safety per second, x10"``).
    :param metric: the summary key compared (``eval.json``): a success fraction or a return per episode.
    :param methods: the wrong expert's methods shown (the correct expert's ER and RTW are shown beside).
    """

    profile: str
    task: str
    term: str
    expert: str
    base: str
    metric: str = "success_rate"
    methods: tuple[str, ...] = ("er", "rtw")

    @property
    def signal(self) -> str:
        """The ``progress.csv`` column of the teacher's reward, drawn below the weight (:data:`SIGNAL_OF`)."""
        return SIGNAL_OF[self.metric]

    def shown_with(self, base: str) -> Study:
        """The study as shown beside ``base``: the first navigation study is compared with the result set
        shown (``quick`` by default); a chosen wrong expert keeps its own correct expert."""
        return replace(self, base=base) if self.profile == PROFILE else self

    @property
    def stem(self) -> str:
        """The file stem of its table and figure in ``figures/``."""
        return "misspecified_expert" if self.profile == PROFILE else f"wrong_expert_{self.task}"


PROFILE = "misspecified/nav_misspecified"
"""The result set of the first wrong expert: ``data/misspecified/nav_misspecified/`` (its profile's group and name)."""
NAV_X10 = Study(PROFILE, "nav", "safety", "safety per second, x10", "quick")
SIGNAL_OF = {"success_rate": "success_rate", "primary_return": "primary_mean"}
"""A study's measure -> the ``progress.csv`` column of the teacher's reward during training."""
MEASURE_NOTES = {
    "success_rate": "final success on the held-out instances",
    "primary_return": "the forward term's return per held-out episode (the primary term)",
}
SIGNALS = {
    "success_rate": "student's training\nsuccess (teacher's reward)",
    "primary_mean": "student's primary\nreward per step (teacher's)",
}


def chosen_studies(data_dir: str | Path) -> list[Study]:
    """The study of every task whose wrong expert the declared rule has chosen on the results in ``data_dir``."""
    out = []
    for s in wrong_expert.STUDIES.values():
        c = wrong_expert.chosen_candidate(data_dir, s)
        if c is not None:
            out.append(Study(s.study, s.task, c.term, c.change, s.correct, s.metric, wrong_expert.STUDY_METHODS))
    return out


def misspecified_table(data_dir: str | Path, base: str = "quick", study: Study = NAV_X10) -> pd.DataFrame:
    """One row per (result set, method): the wrong expert's ``study.methods`` and the correct one's ER and
    RTW (``base`` for :data:`NAV_X10`, the study's own otherwise): seeds, the mean of ``study.metric`` and its
    95 % CI; on the wrong expert's RTW row, RTW minus ER over the seeds both have."""
    root = Path(data_dir)
    study = study.shown_with(base)
    rows = []
    finals = {}
    for profile, expert, methods in (
        (study.profile, f"mis-specified ({study.expert})", study.methods),
        (study.base, f"correct ({study.base})", ("er", "rtw")),
    ):
        fin = results.final_table(root, profile) if (root / profile).exists() else pd.DataFrame()
        fin = fin[fin["task"] == study.task] if len(fin) else fin
        finals[profile] = fin
        for method in methods:
            g = fin[fin["method"] == method].sort_values("seed") if len(fin) else fin
            if g.empty or study.metric not in g:
                continue
            x = g[study.metric].to_numpy(float)
            lo, hi = mean_ci(x)
            rows.append(
                {
                    "expert": expert,
                    "profile": profile,
                    "task": study.task,
                    "method": method,
                    "metric": study.metric,
                    "n_seeds": len(x),
                    "seeds": " ".join(map(str, g["seed"])),
                    "mean": float(x.mean()),
                    "ci_low": lo,
                    "ci_high": hi,
                    "rtw_minus_er": np.nan,
                    "diff_ci_low": np.nan,
                    "diff_ci_high": np.nan,
                }
            )
    fin = finals[study.profile]
    if len(fin) and {"er", "rtw"} <= set(fin["method"]):
        er = fin[fin["method"] == "er"].set_index("seed")[study.metric]
        rtw = fin[fin["method"] == "rtw"].set_index("seed")[study.metric]
        shared = sorted(set(er.index) & set(rtw.index))
        if shared:
            d = diff_ci(rtw.loc[shared].to_numpy(float), er.loc[shared].to_numpy(float))
            for r in rows:
                if r["profile"] == study.profile and r["method"] == "rtw":
                    r["rtw_minus_er"], r["diff_ci_low"], r["diff_ci_high"] = d
    return pd.DataFrame(rows)


def source_folders(data_dir: str | Path, table: pd.DataFrame) -> list[Path]:
    """The run folders of :func:`misspecified_table`'s rows (its figure draws the RTW ones among them)."""
    root = Path(data_dir)
    return [
        root / profile / task / method / f"seed{seed}"
        for profile, task, method, seeds in zip(
            table["profile"], table["task"], table["method"], table["seeds"], strict=True
        )
        for seed in str(seeds).split()
    ]


def misspecified_display(table: pd.DataFrame) -> pd.DataFrame:
    """The table as shown: success in percent (differences in points), a return as it is."""
    success = bool(len(table)) and table["metric"].iloc[0] == "success_rate"
    scale, measure, diff = (100, "Success %", "points") if success else (1, "Forward return", "return")

    def signed(d: float, lo: float, hi: float) -> str:
        if not np.isfinite(d):
            return ""
        return fmt_ci(scale * d, scale * lo, scale * hi, 1, signed=True)

    means = (
        pct_ci(table, "mean")
        if success
        else [fmt_ci(m, lo, hi, 0) for m, lo, hi in zip(table["mean"], table["ci_low"], table["ci_high"], strict=True)]
    )
    return pd.DataFrame(
        {
            "Expert": table["expert"],
            "Method": table["method"].map(lambda m: "w = 0.5" if m == "half" else m.upper()),
            "Seeds": table["n_seeds"],
            f"{measure} [95 % CI]": means,
            f"RTW − ER ({diff}) [95 % CI]": [
                signed(d, lo, hi)
                for d, lo, hi in zip(table["rtw_minus_er"], table["diff_ci_low"], table["diff_ci_high"], strict=True)
            ],
        }
    )


SMOOTHING = 30
"""The figure's bold lines are centred running means over 1/30 of the iterations (as Fig. 4's)."""


def plot_wrong_term_weight(data_dir: str | Path, base: str = "quick", study: Study = NAV_X10) -> Figure:
    """RTW's weight on the wrong term over training, with the wrong expert and with the correct one;
    below it, the teacher's reward (``study.signal``: the fraction of the student's episodes that reach the
    goal, or its primary reward per step). Bold: the mean over seeds, smoothed by a centred running mean
    over 1/:data:`SMOOTHING` of the iterations; faint: each seed, per iteration. The legend sits in the
    lower panel's empty middle, off the curves."""
    root = Path(data_dir)
    study = study.shown_with(base)
    fig = Figure(figsize=(6.5, 5.4))
    ax, ax_signal = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    drawn = False
    for profile, color, label in (
        (study.profile, "tab:red", f"mis-specified {study.expert}"),
        (study.base, "0.3", f"correct terms ({study.base})"),
    ):
        prog = results.progress_table(root, profile) if (root / profile).exists() else pd.DataFrame()
        col = f"w_{study.term}"
        if prog.empty or col not in prog or study.signal not in prog:
            continue
        prog = prog[(prog["task"] == study.task) & (prog["method"] == "rtw")]
        if prog.empty:
            continue
        for axis, column in ((ax, col), (ax_signal, study.signal)):
            for _, g in prog.groupby("seed"):
                axis.plot(g["timesteps"] / 1e6, g[column], color=color, alpha=0.12, lw=0.5)
            mean = prog.groupby("timesteps")[column].mean()
            window = max(1, len(mean) // SMOOTHING)
            smooth = mean.rolling(window, center=True, min_periods=1).mean()
            axis.plot(
                mean.index / 1e6,
                smooth.to_numpy(),
                color=color,
                lw=2.0,
                label=f"{label}, {prog['seed'].nunique()} seeds",
            )
        drawn = True
    if drawn:
        ax_signal.legend(fontsize=7, loc="center right", title="RTW's teacher, with:", title_fontsize=7)
    else:
        text = f"no RTW runs yet under data/{study.profile}/"
        ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes)
    ax.set_ylim(-0.02, 1.02)
    if study.signal == "success_rate":
        ax_signal.set_ylim(-0.02, 1.02)
    ax.set_ylabel(f"RTW weight on {study.term}")
    ax_signal.set_ylabel(SIGNALS.get(study.signal, study.signal), fontsize=8)
    ax_signal.set_xlabel("environment steps (M)")
    ax.set_title(
        f"A wrong expert ({study.task}): does the teacher turn the wrong term down?\n"
        f"bold: mean over seeds, running mean over 1/{SMOOTHING} of training; faint: each seed",
        fontsize=9,
    )
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig


WRONG_EXPERT_NOTE = (
    "Each candidate mis-weighting scored by ER alone (never RTW), on the seeds the correct expert's ER has "
    "too: ER's mean final score with it over ER's with the correct expert. Rule (declared before the runs, "
    f"`rtw.analysis.wrong_expert`): it hurts if the ratio is at most {wrong_expert.HURT_MAX:g}, leaves ER "
    f"learning if at least {wrong_expert.LEARN_MIN:g}; of those doing both the lowest ratio is chosen, once "
    "every candidate and the correct expert have every declared seed. Score: held-out success (nav), the "
    "forward term's return per episode (Walker2d, HalfCheetah). The correct expert's ER runs are the result set's own "
    "(their commits may be older than the candidates').\n\n"
)


def parked_er_seeds(data_dir: str | Path, study: wrong_expert.WrongExpertStudy) -> dict[str, set[int]]:
    """By candidate profile of ``study``, the seeds of its ER runs parked in training (``rtw park``)."""
    return {
        c.profile: {
            seed for task, method, seed in parking.parked(c.profile, data_dir) if (task, method) == (study.task, "er")
        }
        for c in study.candidates
    }


def wrong_expert_choice(data_dir: str | Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every study's candidates (:func:`rtw.analysis.wrong_expert.choose_wrong_expert`) as one tidy table,
    and its display (``–`` for what a candidate not yet run cannot say)."""
    studies = wrong_expert.STUDIES.values()
    table = pd.concat(
        [wrong_expert.choose_wrong_expert(data_dir, s, parked_er_seeds(data_dir, s)) for s in studies],
        ignore_index=True,
    )
    ran = table["ratio"].notna()

    def yes_no(column: str) -> list[str]:
        return [("yes" if v else "no") if run else "–" for v, run in zip(table[column], ran, strict=True)]

    display = pd.DataFrame(
        {
            "Task": table["task"],
            "Candidate": table["change"],
            "Result set": "data/" + table["profile"],
            "Seeds": table["seeds"],
            "Status": table["status"],
            "ER, wrong expert": table["wrong_er"].map(lambda v: fmt(v, 3)),
            "ER, correct expert": table["correct_er"].map(lambda v: fmt(v, 3)),
            "Ratio": table["ratio"].map(lambda v: fmt(v, 2)),
            "Hurts": yes_no("hurts"),
            "Learns": yes_no("learns"),
            "Chosen": table["chosen"].map({True: "**chosen**", False: ""}),
        }
    )
    return table, display


def wrong_expert_folders(root: Path) -> list[Path]:
    """The ER run folders :func:`wrong_expert_choice` reads that exist (candidates and correct experts)."""
    folders = {
        root / profile / study.task / "er" / f"seed{k}"
        for study in wrong_expert.STUDIES.values()
        for profile in (study.correct, *(c.profile for c in study.candidates))
        for k in study.seeds
    }
    return sorted(f for f in folders if (f / "eval.json").exists())
