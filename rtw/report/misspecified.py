"""A wrong expert on navigation (docs/decisions.md, "Navigation baselines and open questions"): ER and RTW with
the same mis-specified safety term.

Reads ``data/misspecified/nav_misspecified/nav/{er,rtw}/`` (profile ``rtw/profiles/misspecified/nav_misspecified.toml``)
beside the base profile's ER and RTW with the correct terms: final success with 95 % CIs, RTW minus ER
on the shared seeds, and RTW's weight on the wrong term over training.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure  # no pyplot: headless (Agg canvas)

from rtw.analysis import results, wrong_expert
from rtw.analysis.results import diff_ci, mean_ci
from rtw.report.format import fmt, pct_ci

PROFILE = "misspecified/nav_misspecified"
"""The result set of the wrong expert: ``data/misspecified/nav_misspecified/`` (its profile's group and name)."""
WRONG_TERM = "safety"


def misspecified_table(data_dir: str | Path, base: str = "quick") -> pd.DataFrame:
    """One row per (result set, method) of ER and RTW, wrong expert and correct one: seeds, success mean
    and 95 % CI (fractions); on the wrong expert's rows, RTW minus ER over the seeds both have."""
    root = Path(data_dir)
    rows = []
    finals = {}
    for profile, expert in ((PROFILE, "mis-specified (safety per second, x10)"), (base, "correct (quick)")):
        fin = results.final_table(root, profile) if (root / profile).exists() else pd.DataFrame()
        fin = fin[fin["task"] == "nav"] if len(fin) else fin
        finals[profile] = fin
        for method in ("er", "rtw"):
            g = fin[fin["method"] == method].sort_values("seed") if len(fin) else fin
            if g.empty:
                continue
            x = g["success_rate"].to_numpy(float)
            lo, hi = mean_ci(x)
            rows.append(
                {
                    "expert": expert,
                    "profile": profile,
                    "method": method,
                    "n_seeds": len(x),
                    "seeds": " ".join(map(str, g["seed"])),
                    "success_mean": float(x.mean()),
                    "ci_low": lo,
                    "ci_high": hi,
                    "rtw_minus_er": np.nan,
                    "diff_ci_low": np.nan,
                    "diff_ci_high": np.nan,
                }
            )
    fin = finals[PROFILE]
    if len(fin) and {"er", "rtw"} <= set(fin["method"]):
        er = fin[fin["method"] == "er"].set_index("seed")["success_rate"]
        rtw = fin[fin["method"] == "rtw"].set_index("seed")["success_rate"]
        shared = sorted(set(er.index) & set(rtw.index))
        if shared:
            d = diff_ci(rtw.loc[shared].to_numpy(float), er.loc[shared].to_numpy(float))
            for r in rows:
                if r["profile"] == PROFILE and r["method"] == "rtw":
                    r["rtw_minus_er"], r["diff_ci_low"], r["diff_ci_high"] = d
    return pd.DataFrame(rows)


def source_folders(data_dir: str | Path, table: pd.DataFrame) -> list[Path]:
    """The run folders of :func:`misspecified_table`'s rows (its figure draws the RTW ones among them)."""
    root = Path(data_dir)
    return [
        root / profile / "nav" / method / f"seed{seed}"
        for profile, method, seeds in zip(table["profile"], table["method"], table["seeds"], strict=True)
        for seed in str(seeds).split()
    ]


def misspecified_display(table: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "Expert": table["expert"],
            "Method": table["method"].str.upper(),
            "Seeds": table["n_seeds"],
            "Success % [95 % CI]": pct_ci(table),
            "RTW − ER (points) [95 % CI]": [
                "" if not np.isfinite(d) else f"{100 * d:+.1f} [{100 * lo:+.1f}, {100 * hi:+.1f}]"
                for d, lo, hi in zip(table["rtw_minus_er"], table["diff_ci_low"], table["diff_ci_high"], strict=True)
            ],
        }
    )


SMOOTHING = 30
"""The figure's bold lines are centred running means over 1/30 of the iterations (as Fig. 4's)."""


def plot_wrong_term_weight(data_dir: str | Path, base: str = "quick") -> Figure:
    """RTW's weight on the safety term over training, with the wrong expert and with the correct one;
    below it, the student's training success (the fraction of its episodes that reach the goal), whose
    goal reward is the teacher's reward. Bold: the mean over seeds, smoothed by a centred running mean
    over 1/:data:`SMOOTHING` of the iterations; faint: each seed, per iteration. The legend sits in the
    lower panel's empty middle, off the curves."""
    root = Path(data_dir)
    fig = Figure(figsize=(6.5, 5.4))
    ax, ax_success = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    drawn = False
    for profile, color, label in (
        (PROFILE, "tab:red", "mis-specified safety (x10 per second)"),
        (base, "0.3", "correct terms (quick)"),
    ):
        prog = results.progress_table(root, profile) if (root / profile).exists() else pd.DataFrame()
        col = f"w_{WRONG_TERM}"
        if prog.empty or col not in prog:
            continue
        prog = prog[(prog["task"] == "nav") & (prog["method"] == "rtw")]
        if prog.empty:
            continue
        for axis, column in ((ax, col), (ax_success, "success_rate")):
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
        ax_success.legend(fontsize=7, loc="center right", title="RTW's teacher, with:", title_fontsize=7)
    else:
        ax.text(0.5, 0.5, f"no RTW runs yet under data/{PROFILE}/", ha="center", va="center", transform=ax.transAxes)
    for axis in (ax, ax_success):
        axis.set_ylim(-0.02, 1.02)
    ax.set_ylabel(f"RTW weight on {WRONG_TERM}")
    ax_success.set_ylabel("student's training\nsuccess (teacher's reward)", fontsize=8)
    ax_success.set_xlabel("environment steps (M)")
    ax.set_title(
        "A wrong expert: does the teacher turn the wrong term down?\n"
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
    "forward term's return per episode (walker). The correct expert's ER runs are the result set's own "
    "(their commits may be older than the candidates').\n\n"
)


def wrong_expert_choice(data_dir: str | Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every study's candidates (:func:`rtw.analysis.wrong_expert.choose_wrong_expert`) as one tidy table,
    and its display (``–`` for what a candidate not yet run cannot say)."""
    studies = wrong_expert.STUDIES.values()
    table = pd.concat([wrong_expert.choose_wrong_expert(data_dir, s) for s in studies], ignore_index=True)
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
        for profile in (study.correct, *(c for c, _ in study.candidates))
        for k in study.seeds
    }
    return sorted(f for f in folders if (f / "eval.json").exists())
