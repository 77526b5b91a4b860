"""The paper's two figures from a result set: Fig. 3 (learning curves) and Fig. 4 (RTW's weights)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure  # no pyplot: headless (Agg canvas), safe to import in notebooks
from matplotlib.legend import Legend
from matplotlib.ticker import FuncFormatter, MaxNLocator

from rtw.analysis.results import mean_band
from rtw.report.paper import METHOD_COLORS, METHOD_LABELS, PAPER_TASKS, TASK_LABELS, THRESHOLDS
from rtw.report.resultset import ResultSet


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


PNG_METADATA: dict[str, str | None] = {"Software": None}
"""PNG text chunks: none (matplotlib writes its version by default), so the bytes depend on the data only."""
PDF_METADATA: dict[str, str | None] = {"CreationDate": None, "Creator": None, "Producer": None}
"""PDF info: no creation date and no software version, so ``make figures`` twice gives the same bytes."""


def to_png(fig: Figure, dpi: int = 110) -> bytes:
    """The PNG bytes of ``fig`` (notebooks show them with ``IPython.display.Image``)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata=PNG_METADATA)
    return buf.getvalue()


def _panel_note(ax: Axes, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=10, color="0.35", wrap=True)
    ax.set_xticks([])
    ax.set_yticks([])


def _plot_tasks(rs: ResultSet) -> list[str]:
    """Panel order of Fig. 3 and Fig. 4: navigation, off-road, then any other task."""
    return list(PAPER_TASKS) + [t for t in rs.tasks if t not in PAPER_TASKS]


def steps_axis(ax: Axes, max_steps: float) -> None:
    """Label the x axis "environment steps (millions)" or "(thousands)" with plain tick numbers, so that no
    ``1e6`` offset text stands in for the unit, and span it from 0 to ``max_steps`` (if any)."""
    if max_steps <= 0:
        ax.set_xlabel("environment steps")
        return
    scale, unit = (1e6, "millions") if max_steps >= 1e6 else (1e3, "thousands")
    ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _pos: f"{x / scale:g}"))
    ax.set_xlabel(f"environment steps ({unit})")
    ax.set_xlim(0, max_steps)


def _style(ax: Axes) -> None:
    ax.grid(True, color="0.9", lw=0.6)
    ax.set_axisbelow(True)
    ax.tick_params(labelsize=9)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)


def _seed_range(counts: list[int]) -> str:
    if not counts:
        return ""
    lo, hi = min(counts), max(counts)
    return f"{lo} seed{'s' if lo > 1 else ''}" if lo == hi else f"{lo}–{hi} seeds"


def save_figure(fig: Figure, out: Path, stem: str, label: str) -> list[Path]:
    fig.text(0.005, 0.005, f"Data: {label}", fontsize=6.5, color="0.3", ha="left", va="bottom", wrap=True)
    paths = [out / f"{stem}.png", out / f"{stem}.pdf"]
    fig.savefig(paths[0], dpi=130, metadata=PNG_METADATA)
    fig.savefig(paths[1], metadata=PDF_METADATA)
    return paths


def _shared_legend(fig: Figure, axes: list[Axes]) -> Legend | None:
    """One legend for the figure, below the panels (it covers no line), one entry per label; returned so
    that the layout can leave room for it."""
    entries: dict[str, object] = {}
    for ax in axes:
        for handle, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            entries.setdefault(lab, handle)
    if not entries:
        return None
    return fig.legend(
        list(entries.values()),
        list(entries),
        loc="lower center",
        bbox_to_anchor=(0.5, 0.03),
        ncol=min(len(entries), 4),
        fontsize=8.5,
        frameon=False,
        handlelength=2.6,
        columnspacing=1.5,
    )


CURVE_STYLES: dict[str, tuple[object, float]] = {
    "rtw": ("-", 2.4),
    "er": ("-", 1.7),
    "rr": ((0, (5, 1.5)), 1.3),
    "schedule": ((0, (5, 1.5, 1, 1.5)), 1.3),
    "half": ((0, (1, 1.2)), 1.6),
    "primary_only": ((0, (6, 1.5, 1, 1.5, 1, 1.5)), 1.3),
}
"""Fig. 3's line style and width per trained method: RTW and ER (the paper's comparison) solid and bold,
the others thinner and dashed so that seven curves on one panel can be told apart in print too."""
KEY_METHODS = ("rtw", "er")
"""Methods whose 95 % band Fig. 3 shades clearly; the others' bands are fainter."""
ZOOM_FROM = 0.5
"""Fig. 3's inset zooms on the curves after this fraction of training (where they crowd together)."""


Panel = tuple[ResultSet, str, str]
"""One panel of Fig. 3 or Fig. 4: a result set, the task shown from it and the panel's title."""


def task_panels(rs: ResultSet) -> list[Panel]:
    """One panel per task of ``rs``, in :func:`_plot_tasks`' order, titled by the task."""
    return [(rs, task, TASK_LABELS.get(task, task)) for task in _plot_tasks(rs)]


BAND_MIN_SEEDS = 3
"""Fewest seeds at a step for Figs. 3 and 4 to draw a band there: with 2, t's 12.7 standard errors span most of
the axis and hide the other methods' curves (the line is drawn all the same)."""


def plot_learning_curves(rs: ResultSet, hits: pd.DataFrame | None = None, panels: list[Panel] | None = None) -> Figure:
    """Fig. 3: held-out success rate vs environment steps per task; mean over seeds with a pointwise 95 % Student-t
    band (:func:`rtw.analysis.results.mean_band`), MPPI and the heuristic as horizontal levels, the success threshold
    dotted; one legend below the panels.

    The steps to the threshold are not drawn (on off-road every method reaches 20 % within the first few
    iterations, so markers pile up on one spot): they are in ``steps_to_threshold.*``. ``hits`` is accepted
    for callers of the earlier signature and not used. ``panels`` (default: :func:`task_panels` of ``rs``)
    puts tasks of several result sets side by side.
    """
    del hits
    panels = task_panels(rs) if panels is None else panels
    fig = Figure(figsize=(4.8 * len(panels), 5.0))
    axes = fig.subplots(1, len(panels), squeeze=False)
    thresholds: list[str] = []
    for ax, (panel_rs, task, title) in zip(axes[0], panels, strict=True):
        prog = panel_rs.progress[panel_rs.progress["task"] == task] if len(panel_rs.progress) else panel_rs.progress
        has_curve = len(prog) and "eval_success_rate" in prog and prog["eval_success_rate"].notna().any()
        fin = panel_rs.final[panel_rs.final["task"] == task] if len(panel_rs.final) else panel_rs.final
        if not has_curve and fin.empty:
            ax.set_title(title, fontsize=11)
            _panel_note(ax, f"no {task} results yet")
            continue
        _style(ax)
        thr = THRESHOLDS.get(task, 0.5)
        seeds: list[int] = []
        curves: list[tuple] = []
        max_steps = 0.0
        for method in panel_rs.methods(task):
            color = METHOD_COLORS.get(method, None)
            name = METHOD_LABELS.get(method, method)
            if method in ("mppi", "mppi_local", "heuristic"):  # no training: a level, not a curve
                s = fin.loc[fin["method"] == method, "success_rate"].to_numpy(float)
                if s.size:
                    planner = method != "heuristic"
                    label = f"{name}, planner" if planner else name
                    ax.axhline(100 * s.mean(), color=color, ls="--" if planner else ":", lw=1.4, label=label)
                continue
            if not has_curve:
                continue
            grid, vals = seed_curves(prog[prog["method"] == method], "eval_success_rate")
            if grid.size == 0:
                continue
            mean, lo, hi = mean_band(vals, min_n=BAND_MIN_SEEDS)
            seeds.append(vals.shape[0])
            max_steps = max(max_steps, float(grid.max()))
            ls, lw = CURVE_STYLES.get(method, ("-", 1.4))
            z = 3 if method in KEY_METHODS else 2
            ax.plot(grid, 100 * mean, color=color, ls=ls, lw=lw, label=name, zorder=z)
            curves.append((grid, 100 * mean, color, ls, lw, z))
            if np.isfinite(lo).any():
                alpha = 0.15 if method in KEY_METHODS else 0.06
                ax.fill_between(grid, 100 * lo, 100 * hi, color=color, alpha=alpha, lw=0)
        ax.axhline(100 * thr, color="0.45", lw=0.9, ls=(0, (1, 2)), label="success threshold")
        threshold = f"{100 * thr:.0f} % {'navigation' if task == 'nav' else task}"
        thresholds += [threshold] if threshold not in thresholds else []
        ax.set_title(f"{title} ({_seed_range(seeds)})" if seeds else title, fontsize=11)
        steps_axis(ax, max_steps)
        ax.set_ylabel("held-out success rate (%)", fontsize=10)
        ax.set_ylim(-3, 103)
        if len(curves) > 2:
            _zoom_inset(ax, curves, max_steps, thr)
    legend = _shared_legend(fig, list(axes[0]))
    fig.suptitle(
        f"Fig. 3: learning curves, mean over seeds with 95 % t CI (where ≥ {BAND_MIN_SEEDS} seeds)\n"
        f"success threshold {', '.join(thresholds)} (steps to it: steps_to_threshold.md)",
        fontsize=10,
    )
    # the panels end above the legend (its measured height), so that it touches no axis label
    bottom = 0.03 + (legend.get_window_extent().height / fig.bbox.height if legend is not None else 0.0) + 0.02
    fig.tight_layout(rect=(0, bottom, 1, 1))  # the suptitle is laid out too
    return fig


def _zoom_inset(ax: Axes, curves: list[tuple], max_steps: float, threshold: float) -> None:
    """An inset in the panel's empty lower right: the mean curves over the last ``1 - ZOOM_FROM`` of
    training, where they crowd together, on a y range that fits them (bands left out)."""
    x0 = ZOOM_FROM * max_steps
    late = np.concatenate([y[(g >= x0) & np.isfinite(y)] for g, y, *_ in curves])
    if late.size == 0 or max_steps <= 0:
        return
    lo, hi = np.floor(late.min() / 5) * 5 - 1, min(101.0, np.ceil(late.max() / 5) * 5 + 1)
    if lo < 40:  # the curves do not crowd at the top: no room for an inset, nothing to zoom on
        return
    inset = ax.inset_axes((0.42, 0.07, 0.55, 0.5))
    for g, y, color, ls, lw, z in curves:
        keep = g >= x0
        inset.plot(g[keep], y[keep], color=color, ls=ls, lw=lw, zorder=z)
    inset.axhline(100 * threshold, color="0.45", lw=0.9, ls=(0, (1, 2)))
    inset.set_xlim(x0, max_steps)
    inset.set_ylim(lo, hi)
    inset.xaxis.set_major_formatter(ax.xaxis.get_major_formatter())
    inset.xaxis.set_major_locator(MaxNLocator(4))
    inset.tick_params(labelsize=7)
    inset.grid(True, color="0.9", lw=0.5)
    inset.set_title("zoom: second half of training", fontsize=7, pad=2)
    ax.indicate_inset_zoom(inset, edgecolor="0.5", alpha=0.6)


def weight_columns(prog: pd.DataFrame) -> list[str]:
    return [c for c in prog.columns if c.startswith("w_") and prog[c].notna().any()]


WEIGHT_SMOOTHING = 30
"""Fig. 4 smooths the weights with a centred running mean over 1/30 of the iterations."""


def plot_weight_evolution(rs: ResultSet, panels: list[Panel] | None = None) -> Figure:
    """Fig. 4: RTW's auxiliary weights vs environment steps per task (panels in Fig. 3's order, or
    ``panels``), mean over seeds with a pointwise 95 % t CI (:func:`rtw.analysis.results.mean_band`, as
    Fig. 3), both smoothed with a centred running mean; a dashed line at the expert's weight w = 1."""
    panels = task_panels(rs) if panels is None else panels
    fig = Figure(figsize=(max(4.8 * len(panels), 8.0), 4.6))  # room for the title over one panel
    axes = fig.subplots(1, len(panels), squeeze=False)
    for ax, (panel_rs, task, panel_title) in zip(axes[0], panels, strict=True):
        title = f"{panel_title}: RTW weights"
        prog = panel_rs.progress
        prog = prog[(prog["task"] == task) & (prog["method"] == "rtw")] if len(prog) else prog
        if prog.empty:
            ax.set_title(title, fontsize=11)
            _panel_note(ax, f"no {task} RTW results yet")
            continue
        _style(ax)
        n_seeds = prog["seed"].nunique()
        ax.set_title(f"{title} ({_seed_range([n_seeds])})", fontsize=11)
        ax.axhline(1.0, color="0.2", lw=1.1, ls="--", label="expert's weight (w = 1)")
        max_steps = 0.0
        for i, col in enumerate(weight_columns(prog)):
            grid, vals = seed_curves(prog, col)
            if grid.size == 0:
                continue
            max_steps = max(max_steps, float(grid.max()))
            mean, lo, hi = mean_band(vals, min_n=BAND_MIN_SEEDS)
            # the sampled weights jitter with the teacher's exploration: show a centred running mean
            window = max(1, len(grid) // WEIGHT_SMOOTHING)

            def smooth(v: np.ndarray, w: int = window) -> np.ndarray:
                return pd.Series(v).rolling(w, center=True, min_periods=1).mean().to_numpy()

            color = f"C{i}"
            ax.plot(grid, smooth(mean), color=color, lw=1.6, label=col.removeprefix("w_"))
            band = np.isfinite(lo)  # smoothing fills gaps from neighbours: no band where the seeds are too few
            if band.any():
                ax.fill_between(grid, smooth(lo), smooth(hi), where=band, color=color, alpha=0.15, lw=0)
        steps_axis(ax, max_steps)
        ax.set_ylabel("auxiliary reward weight w", fontsize=10)
        ax.set_ylim(-0.02, 1.08)
        handles, labels = ax.get_legend_handles_labels()
        ax.legend(
            handles,
            labels,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.2),
            ncol=min(len(labels), 3),
            fontsize=9,
            frameon=False,
        )
    fig.suptitle(
        "Fig. 4: auxiliary reward weights chosen by the RTW teacher, mean over seeds with 95 % t CI\n"
        f"(where ≥ {BAND_MIN_SEEDS} seeds; running mean over 1/{WEIGHT_SMOOTHING} of training)",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.04, 1, 0.93))
    return fig
