"""The paper's two figures from a result set: Fig. 3 (learning curves) and Fig. 4 (RTW's weights)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure  # no pyplot: headless (Agg canvas), safe to import in notebooks

from rtw.report.paper import METHOD_COLORS, METHOD_LABELS, PAPER_TASKS, TASK_LABELS, THRESHOLDS
from rtw.report.resultset import ResultSet
from rtw.results import bootstrap_band, ignore_nan_warnings, mean_ci


def seed_curves(prog: pd.DataFrame, column: str) -> tuple[np.ndarray, np.ndarray]:
    """``(grid, values)``: each seed's ``column`` vs timesteps, linearly interpolated onto the union of
    their timesteps (NaN outside a seed's range); ``values`` has shape (n_seeds, len(grid))."""
    p = prog.dropna(subset=[column])
    if p.empty:
        return np.array([]), np.zeros((0, 0))
    grid = np.unique(p["timesteps"].to_numpy(float))
    rows = []
    for _, run in p.groupby("seed", sort=True):
        run = run.sort_values("timesteps")
        x, y = run["timesteps"].to_numpy(float), run[column].to_numpy(float)
        v = np.interp(grid, x, y)
        v[(grid < x[0]) | (grid > x[-1])] = np.nan
        rows.append(v)
    return grid, np.vstack(rows)


def to_png(fig: Figure, dpi: int = 110) -> bytes:
    """The PNG bytes of ``fig`` (notebooks show them with ``IPython.display.Image``)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def _panel_note(ax: Axes, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=10, color="0.35", wrap=True)
    ax.set_xticks([])
    ax.set_yticks([])


def _plot_tasks(rs: ResultSet) -> list[str]:
    return list(PAPER_TASKS) + [t for t in rs.tasks if t not in PAPER_TASKS]


def save_figure(fig: Figure, out: Path, stem: str, label: str) -> list[Path]:
    fig.text(0.005, 0.005, f"Data: {label}", fontsize=6.5, color="0.3", ha="left", va="bottom", wrap=True)
    paths = [out / f"{stem}.png", out / f"{stem}.pdf"]
    fig.savefig(paths[0], dpi=130)
    fig.savefig(paths[1], metadata={"CreationDate": None})
    return paths


def plot_learning_curves(rs: ResultSet, hits: pd.DataFrame) -> Figure:
    """Fig. 3: held-out success rate vs training steps per task; mean over seeds, bootstrap band,
    MPPI as a horizontal line, steps-to-threshold markers (mean and CI over the seeds that reached it)."""
    tasks = _plot_tasks(rs)
    fig = Figure(figsize=(4.6 * len(tasks), 3.8))
    axes = fig.subplots(1, len(tasks), squeeze=False)
    for ax, task in zip(axes[0], tasks, strict=True):
        ax.set_title(TASK_LABELS.get(task, task), fontsize=10)
        prog = rs.progress[rs.progress["task"] == task] if len(rs.progress) else rs.progress
        has_curve = len(prog) and "eval_success_rate" in prog and prog["eval_success_rate"].notna().any()
        fin = rs.final[rs.final["task"] == task] if len(rs.final) else rs.final
        if not has_curve and fin.empty:
            _panel_note(ax, f"no {task} results yet")
            continue
        thr = THRESHOLDS.get(task, 0.5)
        for method in rs.methods(task):
            color = METHOD_COLORS.get(method, None)
            name = METHOD_LABELS.get(method, method)
            if method in ("mppi", "heuristic"):  # no training: a level, not a curve
                s = fin.loc[fin["method"] == method, "success_rate"].to_numpy(float)
                if s.size:
                    label = f"{name} (planner)" if method == "mppi" else name
                    ax.axhline(100 * s.mean(), color=color, ls="--" if method == "mppi" else ":", lw=1.2, label=label)
                continue
            if not has_curve:
                continue
            grid, vals = seed_curves(prog[prog["method"] == method], "eval_success_rate")
            if grid.size == 0:
                continue
            with ignore_nan_warnings():
                mean = np.nanmean(vals, axis=0)
            lo, hi = bootstrap_band(vals)
            ax.plot(grid, 100 * mean, color=color, lw=1.6, label=f"{name} ({vals.shape[0]} seeds)")
            if np.isfinite(lo).any():
                ax.fill_between(grid, 100 * lo, 100 * hi, color=color, alpha=0.18, lw=0)
            h = hits[(hits["task"] == task) & (hits["method"] == method)] if len(hits) else hits
            s = h["steps"].to_numpy(float) if len(h) else np.array([])
            ok = s[np.isfinite(s)]
            if ok.size:
                lo_s, hi_s = mean_ci(ok)
                err = None if not np.isfinite(lo_s) else [[ok.mean() - lo_s], [hi_s - ok.mean()]]
                ax.errorbar([ok.mean()], [100 * thr], xerr=err, fmt="v", color=color, ms=7, capsize=3, zorder=5)
        ax.axhline(100 * thr, color="0.5", lw=0.8, ls=":", label=f"threshold {100 * thr:.0f} %")
        ax.set_xlabel("training steps")
        ax.set_ylabel("held-out success rate (%)")
        ax.set_ylim(-3, 103)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle("Fig. 3: learning curves (mean over seeds, 95 % bootstrap band; ▼ steps to threshold)", fontsize=10)
    fig.tight_layout(rect=(0, 0.05, 1, 0.95))
    return fig


def weight_columns(prog: pd.DataFrame) -> list[str]:
    return [c for c in prog.columns if c.startswith("w_") and prog[c].notna().any()]


WEIGHT_SMOOTHING = 30
"""Fig. 4 smooths the weights with a centred running mean over 1/30 of the iterations."""


def plot_weight_evolution(rs: ResultSet) -> Figure:
    """Fig. 4: RTW's auxiliary weights vs training steps per task, mean ± std over seeds."""
    tasks = ["offroad", "nav"] + [t for t in rs.tasks if t not in PAPER_TASKS]
    fig = Figure(figsize=(4.6 * len(tasks), 3.8))
    axes = fig.subplots(1, len(tasks), squeeze=False)
    for ax, task in zip(axes[0], tasks, strict=True):
        ax.set_title(f"{TASK_LABELS.get(task, task)}: RTW weights", fontsize=10)
        prog = rs.progress
        prog = prog[(prog["task"] == task) & (prog["method"] == "rtw")] if len(prog) else prog
        if prog.empty:
            _panel_note(ax, f"no {task} RTW results yet")
            continue
        cols = [c for c in weight_columns(prog)]
        n_seeds = prog["seed"].nunique()
        for i, col in enumerate(cols):
            grid, vals = seed_curves(prog, col)
            with ignore_nan_warnings():
                mean, std = np.nanmean(vals, axis=0), np.nanstd(vals, axis=0, ddof=1 if n_seeds > 1 else 0)
            # the sampled weights jitter with the teacher's exploration: show a centred running mean
            window = max(1, len(grid) // WEIGHT_SMOOTHING)
            mean = pd.Series(mean).rolling(window, center=True, min_periods=1).mean().to_numpy()
            std = pd.Series(std).rolling(window, center=True, min_periods=1).mean().to_numpy()
            color = f"C{i}"
            ax.plot(grid, mean, color=color, lw=1.6, label=col.removeprefix("w_"))
            if n_seeds > 1:
                ax.fill_between(grid, mean - std, mean + std, color=color, alpha=0.18, lw=0)
        ax.set_xlabel("training steps")
        ax.set_ylabel("weight w")
        ax.set_ylim(-0.02, 1.02)
        ax.legend(fontsize=7, title=f"{n_seeds} seeds, ± std", title_fontsize=7)
    fig.suptitle(
        "Fig. 4: auxiliary reward weights chosen by the RTW teacher "
        f"(running mean over 1/{WEIGHT_SMOOTHING} of training)",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.05, 1, 0.95))
    return fig
