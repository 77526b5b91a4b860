"""The navigation weight landscape (docs/decisions.md, "Navigation baselines and open questions"): which fixed
weighting of the auxiliary terms is best?

The 2-level factorial over (collision, progress, safety) in {0, 1}: the corners (1, 1, 1) and
(0, 0, 0) are the base profile's ``er`` and ``primary_only`` runs, the centre 0.5 its ``half`` runs, and
the other six corners the ``nav_landscape_*`` profiles (``rtw/profiles/landscape/``: ER with
``fixed_weights``). Effects use the +-1 coding of a 2^3 design on seeds present at all eight corners:
for each seed, the mean success where a contrast is +1 minus where it is -1; the effect is the mean of
these over seeds, with a t CI over seeds. RTW's final weights (its last iteration) are placed
beside them.
"""

from __future__ import annotations

import tomllib
from itertools import combinations, product
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure  # no pyplot: headless (Agg canvas)

from rtw.analysis import results
from rtw.analysis.results import mean_ci
from rtw.report.format import fmt, pct_ci

LANDSCAPE_DIR = Path(__file__).resolve().parent.parent / "profiles" / "landscape"
TERMS = ("collision", "progress", "safety")
"""The navigation task's auxiliary terms, in weight order."""
METRICS = ("success_rate", "time_s", "dist_to_goal_m", "avg_speed_mps")


def _weights_label(w: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{v:g}" for v in w) + ")"


def landscape_runs(data_dir: str | Path, base: str = "quick") -> pd.DataFrame:
    """One row per finished nav run of the landscape: ``weights`` (tuple), ``source`` (result set and
    method), ``seed`` and the final metrics."""
    root = Path(data_dir)
    frames = []
    if (root / base).exists():
        fin = results.final_table(root, base)
        if len(fin):
            fin = fin[fin["task"] == "nav"]
            for method, w in (("er", (1.0,) * 3), ("primary_only", (0.0,) * 3), ("half", (0.5,) * 3)):
                g = fin[fin["method"] == method]
                if len(g):
                    frames.append(g.assign(weights=[w] * len(g), source=f"{base}/nav/{method}"))
    for path in sorted(LANDSCAPE_DIR.glob("nav_landscape_*.toml")):
        result_set = f"{LANDSCAPE_DIR.name}/{path.stem}"  # data/landscape/<name>, as the profiles are grouped
        if not (root / result_set).exists():
            continue
        fin = results.final_table(root, result_set)
        if fin.empty:
            continue
        w = tuple(float(v) for v in tomllib.loads(path.read_text())["nav"]["fixed_weights"])
        g = fin[(fin["task"] == "nav") & (fin["method"] == "er")]
        frames.append(g.assign(weights=[w] * len(g), source=f"{result_set}/nav/er"))
    if not frames:
        return pd.DataFrame(columns=["weights", "source", "seed", *METRICS])
    return pd.concat(frames, ignore_index=True)[["weights", "source", "seed", *METRICS]]


def landscape_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Per weighting: seeds, mean and 95 % CI of success (fractions), means of Table II's other columns."""
    rows = []
    for w, g in runs.groupby("weights", sort=True):
        x = g["success_rate"].to_numpy(float)
        lo, hi = mean_ci(x)
        row = {"weights": _weights_label(w), **dict(zip([f"w_{t}" for t in TERMS], w, strict=True))}
        row |= {"source": g["source"].iloc[0], "n_seeds": len(g), "seeds": " ".join(map(str, sorted(g["seed"])))}
        row |= {"success_mean": float(x.mean()), "ci_low": lo, "ci_high": hi}
        row |= {f"{m}_mean": float(g[m].mean()) for m in METRICS[1:]}
        rows.append(row)
    if not rows:
        return pd.DataFrame()
    return pd.DataFrame(rows).sort_values(["success_mean", "weights"], ascending=[False, True], ignore_index=True)


def factorial_effects(runs: pd.DataFrame) -> pd.DataFrame:
    """Main effects and interactions of the 2^3 factorial on success (fractions), over the seeds that
    every corner has; empty while a corner is missing."""
    corners = [tuple(float(v) for v in c) for c in product((0, 1), repeat=len(TERMS))]
    cube = runs[runs["weights"].isin(corners)]
    if cube.empty or cube["weights"].nunique() < len(corners):
        return pd.DataFrame()
    pivot = cube.pivot_table(index="seed", columns="weights", values="success_rate").dropna()
    if pivot.empty:
        return pd.DataFrame()
    signs = {c: np.where(np.asarray(c) > 0, 1.0, -1.0) for c in corners}
    rows = []
    for order in (1, 2, 3):
        for idx in combinations(range(len(TERMS)), order):
            contrast = np.array([np.prod(signs[c][list(idx)]) for c in pivot.columns])
            per_seed = pivot.to_numpy(float)[:, contrast > 0].mean(1) - pivot.to_numpy(float)[:, contrast < 0].mean(1)
            lo, hi = mean_ci(per_seed)
            rows.append(
                {
                    "effect": " x ".join(TERMS[i] for i in idx),
                    "order": order,
                    "n_seeds": len(per_seed),
                    "effect_mean": float(per_seed.mean()),
                    "ci_low": lo,
                    "ci_high": hi,
                }
            )
    return pd.DataFrame(rows)


def rtw_final_weights(data_dir: str | Path, base: str = "quick") -> pd.DataFrame:
    """RTW's weights at its last iteration, one row per nav seed (columns ``seed`` and ``w_<term>``)."""
    root = Path(data_dir)
    if not (root / base).exists():
        return pd.DataFrame()
    prog = results.progress_table(root, base)
    prog = prog[(prog["task"] == "nav") & (prog["method"] == "rtw")] if len(prog) else prog
    if prog.empty:
        return pd.DataFrame()
    last = prog.sort_values("iteration").groupby("seed").tail(1).sort_values("seed")
    return last[["seed", *[f"w_{t}" for t in TERMS]]].reset_index(drop=True)


def landscape_display(table: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "Weights (collision, progress, safety)": table["weights"],
            "Runs": table["source"],
            "Seeds": table["n_seeds"],
            "Success % [95 % CI]": pct_ci(table),
            "Time (s)": table["time_s_mean"].map(lambda v: fmt(v, 2)),
            "Dist. to goal (m)": table["dist_to_goal_m_mean"].map(lambda v: fmt(v, 2)),
            "Avg. speed (m/s)": table["avg_speed_mps_mean"].map(lambda v: fmt(v, 2)),
        }
    )


def effects_display(effects: pd.DataFrame) -> pd.DataFrame:
    pts = lambda v: fmt(100 * v, 1)  # noqa: E731
    return pd.DataFrame(
        {
            "Effect on success": effects["effect"],
            "Seeds": effects["n_seeds"],
            "Points [95 % CI]": [
                f"{pts(m)} [{pts(lo)}, {pts(hi)}]"
                for m, lo, hi in zip(effects["effect_mean"], effects["ci_low"], effects["ci_high"], strict=True)
            ],
        }
    )


def landscape_note(table: pd.DataFrame, effects: pd.DataFrame, rtw_w: pd.DataFrame) -> str:
    """The findings in plain words, from the numbers (or what is still missing)."""
    if table.empty:
        return "- **no landscape results yet** (expected under data/landscape/nav_landscape_*/ and data/quick/nav/)\n\n"
    missing = [
        _weights_label(c)
        for c in (tuple(float(v) for v in c) for c in product((0, 1), repeat=3))
        if _weights_label(c) not in set(table["weights"])
    ]
    lines = []
    best = table.iloc[0]
    line = (
        f"- Best fixed weighting{' so far' if missing else ''}: {best['weights']} at "
        f"{100 * best['success_mean']:.1f} % [{100 * best['ci_low']:.1f}, {100 * best['ci_high']:.1f}] "
        f"({best['n_seeds']} seeds)"
    )
    if len(table) > 1:
        nxt = table.iloc[1]
        line += f"; next {nxt['weights']} at {100 * nxt['success_mean']:.1f} %"
        if np.isfinite([best["ci_low"], nxt["ci_high"]]).all():  # one seed has no CI
            line += f" (their CIs {'overlap' if nxt['ci_high'] >= best['ci_low'] else 'do not overlap'})"
    lines.append(line + ".")
    if missing:
        lines.append(f"- Corners without runs yet: {', '.join(missing)} (the effects need all eight).")
    if len(effects):
        main = effects[effects["order"] == 1]
        lines.append(
            "- Main effects (success with the term on minus off, points): "
            + "; ".join(
                f"{r.effect} {100 * r.effect_mean:+.1f} [{100 * r.ci_low:+.1f}, {100 * r.ci_high:+.1f}]"
                for r in main.itertuples()
            )
            + "."
        )
        inter = effects[effects["order"] > 1]
        top = inter.iloc[int(np.argmax(np.abs(inter["effect_mean"].to_numpy())))]
        lines.append(f"- Largest interaction: {top['effect']} {100 * top['effect_mean']:+.1f} points.")
    if len(rtw_w):
        w = rtw_w[[f"w_{t}" for t in TERMS]].to_numpy(float)
        lines.append(
            f"- RTW's final weights ({len(rtw_w)} seeds, mean [min, max]): "
            + "; ".join(
                f"{t} {w[:, i].mean():.2f} [{w[:, i].min():.2f}, {w[:, i].max():.2f}]" for i, t in enumerate(TERMS)
            )
            + "."
        )
    return "\n".join(lines) + "\n\n"


def source_folders(data_dir: str | Path, runs: pd.DataFrame, rtw_seeds: list[int], base: str = "quick") -> list[Path]:
    """The run folders the landscape is drawn from: every fixed weighting's runs (``runs``, from
    :func:`landscape_runs`) and the base profile's RTW runs of ``rtw_seeds``."""
    root = Path(data_dir)
    folders = [root / src / f"seed{int(seed)}" for src, seed in zip(runs["source"], runs["seed"], strict=True)]
    return folders + [root / base / "nav" / "rtw" / f"seed{int(s)}" for s in sorted(set(rtw_seeds))]


BAR_COLORS = {
    "(1, 1, 1)": ("tab:blue", "(1, 1, 1): ER (expert's weights)"),
    "(0.5, 0.5, 0.5)": ("tab:purple", "(0.5, 0.5, 0.5): Half"),
    "(0, 0, 0)": ("tab:olive", "(0, 0, 0): primary only"),
}
"""Bar colour and legend entry of the landscape's named weightings; the other corners are grey."""
OTHER_CORNERS = ("0.6", "other corners: ER, fixed weights")


def plot_landscape(table: pd.DataFrame, effects: pd.DataFrame, rtw_w: pd.DataFrame, rtw_success: pd.Series) -> Figure:
    """Left: success per fixed weighting (bars from 0, 95 % CI, each bar's mean written in it), RTW's final
    success as a line with its CI as a band; a legend above the panel names the bar colours and gives RTW's
    final weights. Right: the factorial's effects with 95 % CIs."""
    from matplotlib.patches import Patch

    fig = Figure(figsize=(12.5, 5.0))
    ax, bx = fig.subplots(1, 2, gridspec_kw={"width_ratios": [2, 1]})
    handles: list = []
    if len(table):
        t = table.sort_values(["w_collision", "w_progress", "w_safety"], ignore_index=True)
        y = 100 * t["success_mean"].to_numpy(float)
        err = np.abs(100 * t[["ci_low", "ci_high"]].to_numpy(float).T - y)
        colors = [BAR_COLORS.get(w, OTHER_CORNERS)[0] for w in t["weights"]]
        ax.bar(range(len(t)), y, color=colors, yerr=np.nan_to_num(err), capsize=3, error_kw={"lw": 1.2})
        for i, v in enumerate(y):
            ax.text(i, 3, f"{v:.1f}", ha="center", va="bottom", fontsize=7, color="white", fontweight="bold")
        ax.set_xticks(
            range(len(t)), [f"{w}\n{n} seeds" for w, n in zip(t["weights"], t["n_seeds"], strict=True)], fontsize=7
        )
        shown = set(t["weights"])
        handles += [Patch(color=c, label=lab) for w, (c, lab) in BAR_COLORS.items() if w in shown]
        if shown - set(BAR_COLORS):
            handles.append(Patch(color=OTHER_CORNERS[0], label=OTHER_CORNERS[1]))
    if len(rtw_success):
        m = 100 * rtw_success.mean()
        lo, hi = mean_ci(100 * rtw_success.to_numpy(float))
        ax.axhspan(lo if np.isfinite(lo) else m, hi if np.isfinite(hi) else m, color="tab:red", alpha=0.15)
        label = f"RTW's final success, 95 % CI ({len(rtw_success)} seeds)"
        if len(rtw_w):
            w = rtw_w[[f"w_{t}" for t in TERMS]].to_numpy(float).mean(0)
            label += "\nRTW's final weights (mean): " + _weights_label(tuple(float(f"{v:.2f}") for v in w))
        handles.append(ax.axhline(m, color="tab:red", lw=1.2, label=label))
    if handles:  # above the panel, outside the layout: it covers no bar and leaves the panels their width
        legend = ax.legend(
            handles=handles,
            loc="lower center",
            bbox_to_anchor=(0.5, 1.01),
            ncol=3,
            fontsize=7,
            frameon=False,
            borderaxespad=0.0,
        )
        legend.set_in_layout(False)
    ax.set_ylabel("held-out success (%)")
    ax.set_xlabel("fixed weights (collision, progress, safety)", fontsize=8)
    ax.set_ylim(0, 100)
    if len(effects):
        e = effects.iloc[::-1]
        x = 100 * e["effect_mean"].to_numpy(float)
        xerr = np.abs(100 * e[["ci_low", "ci_high"]].to_numpy(float).T - x)
        bx.barh(range(len(e)), x, xerr=np.nan_to_num(xerr), color="0.55", capsize=3)
        bx.set_yticks(range(len(e)), e["effect"], fontsize=7)
        bx.axvline(0, color="k", lw=0.8)
        bx.set_xlabel("effect on success (points)")
    else:
        bx.text(
            0.5, 0.5, "effects need all eight corners\n(rtw/profiles/landscape/)", ha="center", va="center", fontsize=8
        )
        bx.set_axis_off()
    bx.set_title("2^3 factorial effects (95 % CI over seeds)", fontsize=9)
    fig.tight_layout(rect=(0, 0.04, 1, 0.9))
    return fig
