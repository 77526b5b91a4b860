"""``figures/teacher_signal.*``: why Table I's teacher cannot learn here, as a power analysis
(docs/decisions.md, "The teacher's signal").

Per task of the result set shown: the transitions the teacher gets, the effect one of its decisions has on
the student's success (a 95 % bound), its reward's noise, and the transitions it would need to detect that
effect (:mod:`rtw.analysis.teacher_signal` computes them from the RTW runs' ``progress.csv``).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure  # no pyplot: headless (Agg canvas)

from rtw.analysis.teacher_signal import (
    ALPHA,
    LAGS,
    POOLED,
    POWER,
    policy_drift,
    rtw_run_folders,
    rtw_runs,
    teacher_signal,
    transitions_needed,
)
from rtw.report.format import fmt, write_table
from rtw.report.paper import TASK_LABELS
from rtw.report.plots import save_figure
from rtw.report.resultset import bootstrap_footer, folders_label

STEM = "teacher_signal"
TASK_COLORS = {"nav": "tab:blue", "offroad": "tab:orange"}


def paper_transitions(task: str, profile: str = "paper") -> float:
    """Rewarded teacher transitions per run at ``profile``'s budget (the paper states no total steps: the
    ``paper`` profile's are ours), NaN if the profile lacks the task."""
    from rtw.sweep.profiles import load_profile

    try:
        cfg = load_profile(profile).run_config(task, "rtw", 0)
    except (KeyError, ValueError, FileNotFoundError):
        return float("nan")
    return float(max(cfg.n_iterations - cfg.teacher.reward_lag, 0))


def detectable_effect(n: float, sigma: float, alpha: float = ALPHA, power: float = POWER) -> float:
    """The smallest effect ``n`` transitions of noise ``sigma`` detect (inverse of ``transitions_needed``)."""
    if not (np.isfinite(n) and n > 0 and np.isfinite(sigma)):
        return float("nan")
    return float(np.sqrt(transitions_needed(1.0, sigma, alpha, power) / n))


def signal_summary(data_dir: str | Path, profile: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    """:func:`rtw.analysis.teacher_signal.teacher_signal` of ``profile``, with ``paper_transitions`` (per run at the
    paper profile's budget) and ``detectable`` (the smallest effect a run's transitions detect)."""
    summary, detail = teacher_signal(data_dir, profile)
    if len(summary):
        summary["paper_transitions"] = [paper_transitions(t) for t in summary["task"]]
        summary["detectable"] = [
            detectable_effect(n, s) for n, s in zip(summary["transitions"], summary["sigma_r"], strict=True)
        ]
    return summary, detail


def _n(x: float) -> str:
    return "–" if not np.isfinite(x) else f"{x:,.0f}"


def _x(v: float) -> str:
    return f"{v:.1f}x" if np.isfinite(v) else "–"


def budget_display(summary: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "Task": summary["task"].map(lambda t: TASK_LABELS.get(t, t)),
            "RTW runs": summary["n_runs"],
            "Weights K": summary["K"],
            "Rewarded transitions per run": summary["transitions"].map(_n),
            "Teacher updates per run": summary["updates"].map(_n),
            "Transitions at the paper profile's budget": summary["paper_transitions"].map(_n),
            "Exploration noise std σ_e": summary["sigma_e"].map(lambda v: fmt(v, 3)),
            "Reward noise σ_r (std of s_t+1 − s_t)": summary["sigma_r"].map(lambda v: fmt(v, 3)),
        }
    )


def power_display(summary: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "Task": summary["task"].map(lambda t: TASK_LABELS.get(t, t)),
            "Decisions at lag 1 (all seeds)": summary["n_lag1"].map(_n),
            "Pooled r, lags 1–10": [
                f"{a:+.3f} to {b:+.3f}" for a, b in zip(summary["r_min"], summary["r_max"], strict=True)
            ],
            "Largest z in absolute value (pooled)": [
                f"{z:.2f} of {n} tests" for z, n in zip(summary["max_abs_z"], summary["n_tests"], strict=True)
            ],
            "Per-weight tests beyond z = ±2": [
                f"{k} of {n} ({0.0455 * n:.1f} expected by chance)"
                for k, n in zip(summary["n_position_z2"], summary["n_tests_position"], strict=True)
            ],
            "Effect bound, pooled (lag)": [
                f"{fmt(b, 4)} ({lag})" for b, lag in zip(summary["bound"], summary["bound_lag"], strict=True)
            ],
            "Worst per-weight bound": summary["bound_position"].map(lambda v: fmt(v, 4)),
            "Smallest effect a run detects": summary["detectable"].map(lambda v: fmt(v, 4)),
            "Transitions needed": summary["needed"].map(_n),
            "Needed / given": summary["needed_over_given"].map(_x),
        }
    )


def lag_display(detail: pd.DataFrame) -> pd.DataFrame:
    pooled = detail[detail["position"] == POOLED]
    return pd.DataFrame(
        {
            "Task": pooled["task"].map(lambda t: TASK_LABELS.get(t, t)),
            "Lag k": pooled["lag"],
            "Samples (decisions x K)": pooled["n"].map(_n),
            "Effect of one typical perturbation [95 % CI]": [
                f"{e:+.4f} [{lo:+.4f}, {hi:+.4f}]" if np.isfinite(e) else "–"
                for e, lo, hi in zip(pooled["effect"], pooled["effect_low"], pooled["effect_high"], strict=True)
            ],
            "r": pooled["r"].map(lambda v: f"{v:+.3f}" if np.isfinite(v) else "–"),
            "z": pooled["z"].map(lambda v: f"{v:+.2f}" if np.isfinite(v) else "–"),
            "Bound": pooled["bound"].map(lambda v: fmt(v, 4)),
        }
    )


CENTRED_TEACHER = {
    "quick": {"nav": "ablations/nav_rtw_signal"},
    "offroad_paper": {"offroad": "ablations/offroad_rtw_signal"},
}
"""Result set -> task -> the result set of the centred-weights teacher (issue 26.4, beyond the paper) at that
set's settings, whose drift the drift table shows beside Table I's teacher's."""


def drift_sources(profile: str, tasks: Sequence[str]) -> list[tuple[str, str, str]]:
    """``(task, teacher, result set)`` of the drift table: per task, Table I's teacher in ``profile``, then
    the centred-weights teacher where :data:`CENTRED_TEACHER` has it at ``profile``'s settings."""
    centred = CENTRED_TEACHER.get(profile, {})
    sources = []
    for task in tasks:
        sources.append((task, "Table I's teacher", profile))
        if task in centred:
            sources.append((task, "centred weights, beyond the paper", centred[task]))
    return sources


def drift_display(data_dir: str | Path, sources: Sequence[tuple[str, str, str]]) -> pd.DataFrame:
    """Per ``(task, teacher, result set)`` of ``sources`` (:func:`drift_sources`) and weight: the teacher's
    policy mean, first tenth of the iterations -> last tenth, and the drift (last minus first) as mean ± std
    over seeds (ddof 1) and seeds up (:func:`rtw.analysis.teacher_signal.policy_drift`); a result set without
    such runs gives no rows."""
    rows = []
    for task, teacher, source in sources:
        found = rtw_runs(data_dir, source, task)
        d = policy_drift([p for _, p, _ in found])
        for (_, term), g in d.groupby(["position", "term"], sort=True):
            drift = g["drift"].to_numpy(float)
            sd = float(np.std(drift, ddof=1)) if len(drift) > 1 else float("nan")
            rows.append(
                {
                    "Task": TASK_LABELS.get(task, task),
                    "Teacher (result set)": f"{teacher} (data/{source})",
                    "Weight": term,
                    "Policy mean, first tenth → last tenth (mean over seeds)": (
                        f"{g['first'].mean():.2f} → {g['last'].mean():.2f}"
                    ),
                    "Drift ± std over seeds": f"{round(drift.mean(), 2) + 0.0:+.2f} ± {fmt(sd, 2)}",  # no "-0.00"
                    "Seeds up": f"{int((drift > 0).sum())} of {len(drift)}",
                }
            )
    return pd.DataFrame(rows)


DRIFT_NOTE = (
    "The teacher's drift: its policy's mean weight (`teacher_mean_w<k>`) over the last tenth of the "
    "iterations minus the first tenth, per run. The teacher alone, on a reward that ignores `w`, drifts too "
    "(`python benchmarks/teacher_drift.py`: Table I's nav teacher on a success rate of 0.7 for 400 decisions; "
    "Table I's off-road teacher at `offroad_paper`'s own decision count, reward level and noise; "
    'docs/decisions.md, "The teacher\'s drift"): a drift here is not by itself a sign of learning. Beside '
    "Table I's teacher the table shows, where it was trained at this result set's settings, the teacher with "
    "its weights centred in its state (issue 26.4, beyond the paper; on that benchmark it drifts least).\n\n"
)


NOTE = (
    "Can Table I's teacher see what its decisions do? Per task, from the RTW runs' `progress.csv` "
    "(`rtw.analysis.teacher_signal`): the exploration noise `e_t = w_t − μ_t` (the weights used minus the teacher's "
    "policy mean for that decision) regressed on the change in success `s_t+k − s_t` from the iteration that "
    "used `w_t` to `k` = 1..10 iterations later, centred per run and weight, pooled over seeds and over the "
    "weight positions (one common slope). The effect of one typical perturbation is the slope times the "
    "noise's std σ_e; its bound is the far end of its 95 % CI in absolute value, `(|slope| + 1.96 SE) σ_e`, "
    "the largest over the lags. The teacher's reward is the iteration's success rate; its noise σ_r is the "
    "std of consecutive differences. Transitions needed to detect the bound effect `b` for one weight, "
    f"two-sided test at α = {ALPHA:g} with {100 * POWER:.0f} % power: `n = ((z_0.975 + z_0.8) σ_r / b)² = "
    "7.85 (σ_r / b)²`, a lower bound (the true effect may be smaller than `b`). The smallest effect a run "
    "detects is `2.80 σ_r / √(transitions per run)`. Transitions per run: the teacher's rewarded "
    "transitions, iterations minus the reward lag; at the paper profile's budget (the paper states no total "
    "steps: `rtw/profiles/paper.toml`'s are ours).\n\n"
)


def _verdict(summary: pd.DataFrame) -> str:
    lines = []
    for r in summary.itertuples(index=False):
        lines.append(
            f"- {TASK_LABELS.get(r.task, r.task)}: one decision moves success by at most {fmt(r.bound, 4)} "
            f"(95 % bound); a run's {_n(r.transitions)} transitions detect effects of {fmt(r.detectable, 4)} "
            f"or more against a reward noise of {fmt(r.sigma_r, 3)}; detecting the bound effect needs "
            f"{_n(r.needed)} transitions ({_x(r.needed_over_given)} a run's, "
            f"{_x(r.needed / r.paper_transitions)} at the paper profile's budget).\n"
        )
    return "".join(lines) + "\n" if lines else ""


def plot_teacher_signal(summary: pd.DataFrame, detail: pd.DataFrame) -> Figure:
    """Left: the effect of one typical perturbation per lag (pooled, 95 % CI; dots: each weight alone),
    with the smallest effect a run's transitions detect (dashed). Right: transitions per run, at the paper
    profile's budget, and needed, on a log scale."""
    fig = Figure(figsize=(9.0, 3.9))
    ax, ax_n = fig.subplots(1, 2, width_ratios=(3, 2))
    ax.axhline(0, color="0.5", lw=0.8)
    tasks = list(summary["task"]) if len(summary) else []
    width = 0.8 / max(len(tasks), 1)
    for i, task in enumerate(tasks):
        color = TASK_COLORS.get(task, f"C{i}")
        d = detail[detail["task"] == task]
        pooled, per = d[d["position"] == POOLED], d[d["position"] != POOLED]
        shift = (i - (len(tasks) - 1) / 2) * width
        ax.scatter(per["lag"] + shift, per["effect"], s=9, color=color, alpha=0.5, lw=0)
        ax.errorbar(
            pooled["lag"] + shift,
            pooled["effect"],
            yerr=[pooled["effect"] - pooled["effect_low"], pooled["effect_high"] - pooled["effect"]],
            fmt="o",
            ms=4,
            color=color,
            capsize=2,
            label=f"{TASK_LABELS.get(task, task)}: pooled, 95 % CI (dots: each weight)",
        )
        det = float(summary.loc[summary["task"] == task, "detectable"].iloc[0])
        for sign in (1, -1):
            ax.axhline(
                sign * det,
                color=color,
                ls="--",
                lw=0.9,
                label="_" if sign < 0 else f"smallest effect a run detects ({task})",
            )
    if len(summary) and np.isfinite(summary["detectable"]).any():
        top = float(np.nanmax(summary["detectable"]))
        ax.set_ylim(-1.25 * top, 2.0 * top)  # room above the lines for the legend
    ax.set_xticks(list(LAGS))
    ax.set_xlabel("lag k (student iterations after the decision)")
    ax.set_ylabel("effect on success at t + k\nof one typical perturbation")
    if tasks:
        ax.legend(fontsize=6.5, loc="upper left", ncol=1, frameon=False)
    ax.set_title("What one decision of the teacher does to success", fontsize=9)
    if not tasks:
        ax.text(
            0.5, 0.5, "no RTW runs with the teacher's mean logged", ha="center", va="center", transform=ax.transAxes
        )
    kinds = (("transitions", "per run (measured)", "0.65"), ("paper_transitions", "paper profile's budget", "0.4"))
    kinds += (("needed", "needed to detect the bound", "tab:red"),)
    bar_w = 0.8 / len(kinds)
    for j, (col, label, color) in enumerate(kinds):
        vals = summary[col].to_numpy(float) if len(summary) else np.zeros(0)
        xs = np.arange(len(tasks)) + (j - 1) * bar_w
        ax_n.bar(xs, vals, bar_w, color=color, label=label)
        for x, v in zip(xs, vals, strict=True):
            if np.isfinite(v):
                ax_n.text(x, v * 1.1, f"{v:,.0f}", ha="center", va="bottom", fontsize=6.5)
    ax_n.set_yscale("log")
    ax_n.set_ylim(10, 10**5)
    ax_n.set_xticks(np.arange(len(tasks)), [TASK_LABELS.get(t, t) for t in tasks], fontsize=8)
    ax_n.set_ylabel("teacher transitions")
    ax_n.legend(fontsize=6.5, loc="upper left", frameon=False)
    ax_n.set_title("Transitions the teacher gets and needs", fontsize=9)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig


def compact_display(summary: pd.DataFrame) -> pd.DataFrame:
    """One row per task: transitions given, reward noise, effect bound, transitions needed (REPRODUCTION)."""
    return pd.DataFrame(
        {
            "Task": summary["task"].map(lambda t: TASK_LABELS.get(t, t)),
            "Transitions per run (paper profile)": [
                f"{_n(a)} ({_n(b)})" for a, b in zip(summary["transitions"], summary["paper_transitions"], strict=True)
            ],
            "Reward noise σ_r": summary["sigma_r"].map(lambda v: fmt(v, 3)),
            "Pooled r, lags 1–10": [
                f"{a:+.3f} to {b:+.3f}" for a, b in zip(summary["r_min"], summary["r_max"], strict=True)
            ],
            "Largest z (absolute)": summary["max_abs_z"].map(lambda v: fmt(v, 2)),
            "Effect bound (95 %)": summary["bound"].map(lambda v: fmt(v, 4)),
            "Transitions needed": summary["needed"].map(_n),
            "Needed / given": summary["needed_over_given"].map(_x),
        }
    )


def write_teacher_signal(
    data_dir: str | Path, out: Path, profile: str, stem: str = STEM, title: str = "The teacher's signal"
) -> tuple[list[Path], pd.DataFrame]:
    """``<stem>.{csv,md,tex}`` (the tidy CSV holds every lag and weight) and ``<stem>.{png,pdf}`` of
    ``profile``'s RTW runs; returns the files written and the summary (:func:`signal_summary`)."""
    summary, detail = signal_summary(data_dir, profile)
    root = Path(data_dir)
    tasks = list(summary.get("task", []))
    sources = drift_sources(profile, tasks)
    # the runs the tables draw from: the profile's RTW runs, then the centred teacher's of the drift table
    folders = [f for task in tasks for f in rtw_run_folders(root, profile, task)]
    folders += [f for task, _, source in sources if source != profile for f in rtw_run_folders(root, source, task)]
    label = folders_label(root, folders) if folders else f"data/{profile} (no RTW runs with the teacher's mean)"
    per_task = summary.rename(columns={c: f"task_{c}" for c in summary.columns if c != "task"})
    tidy = detail.merge(per_task, on="task", how="left") if len(summary) else detail
    if len(summary):
        parts = [
            ("The teacher's budget and its reward's noise", budget_display(summary)),
            (
                "The signal (pooled over seeds and weights, lags 1–10) and the transitions it needs",
                power_display(summary),
            ),
            ("Per lag (pooled)", lag_display(detail)),
            (
                "The teacher's drift over training",
                drift_display(data_dir, sources),
            ),
        ]
        note = NOTE + _verdict(summary) + DRIFT_NOTE
    else:
        parts = [("", pd.DataFrame())]
        note = NOTE + f"- **no RTW runs with the teacher's mean logged under data/{profile}/**\n\n"
    written = write_table(out, stem, tidy, parts, title, label, note, bootstrap_footer(root, folders))
    return written + save_figure(plot_teacher_signal(summary, detail), out, stem, label), summary
