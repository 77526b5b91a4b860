"""``figures/walker.*``: Walker2d-v5 with its own reward terms (issue 25, beyond the paper): each method's
held-out returns, distance and falls beside rl-zoo3's published PPO score, and ``figures/fig4_walker.*``:
the weights RTW chose over training, with the correct terms and with the wrong expert.

The result sets are ``data/walker`` (ER, RTW, RR, primary-only on the env's own terms) and, once the
declared rule has chosen the wrong expert (:func:`rtw.report.misspecified.chosen_studies`), its study
(ER, RTW and w = 0.5 on the mis-weighted terms).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure  # no pyplot: headless (Agg canvas)

from rtw.report.format import fmt, write_table
from rtw.report.misspecified import chosen_studies
from rtw.report.paper import GYM_METRICS, METHOD_LABELS, METHOD_ORDER
from rtw.report.plots import plot_weight_evolution, save_figure
from rtw.report.resultset import ResultSet, load
from rtw.report.tables import table2

PROFILE = "walker"
TASK = "walker"
STEM = "walker"

RL_ZOO_PPO = {
    "env_return": 3478.798,
    "env_return_std": 821.708,
    "env": "Walker2d-v3",
    "timesteps": 1_000_000,
    "episodes": 171,
    "source": "DLR-RM/rl-baselines3-zoo, benchmark.md (commit 0088472)",
}
"""rl-zoo3's published score of PPO on Walker2d: the mean env return of one trained agent over 171
deterministic evaluation episodes (its std is over those episodes, not over seeds); v3, not v5, and no
per-term returns or distance."""

NOTE = (
    "Walker2d-v5 (Gymnasium MuJoCo), beyond the paper: the forward term is the primary reward, control "
    "cost and survive bonus the auxiliary terms RTW weights; ER takes the env's own weights (w = 1), "
    "primary-only w = 0 (`rtw/profiles/walker.toml`: rl-zoo3's tuned PPO for Walker2d at its 1 M steps). "
    "Each run is scored on held-out episodes by its deterministic policy: the forward term's return, the env "
    "return with the env's own weights (what rl-zoo3 reports), the distance travelled and the share of "
    "episodes that reach the 1000-step limit (the others fall); mean ± std over seeds [95 % t CI]. The wrong "
    "expert's rows train on the mis-weighted terms (a changed env coefficient), so their env return counts "
    "those terms too: compare them with the others by the forward return and distance. rl-zoo3's row is one "
    f"agent ({RL_ZOO_PPO['env']}, {RL_ZOO_PPO['source']}), its ± the std over its {RL_ZOO_PPO['episodes']} "
    "episodes.\n\n"
)


def walker_sets(data_dir: str | Path) -> list[tuple[ResultSet, str]]:
    """``(result set, row prefix)``: ``data/walker``, then the chosen wrong expert's study, each if it has
    walker runs."""
    root = Path(data_dir)
    profiles = [(PROFILE, "")] + [(s.profile, "wrong expert: ") for s in chosen_studies(root) if s.task == TASK]
    return [(load(root, p), prefix) for p, prefix in profiles if (root / p / TASK).is_dir()]


def walker_table(sets: list[tuple[ResultSet, str]]) -> pd.DataFrame:
    """Table II's tidy rows (:func:`rtw.report.tables.table2`: per method and metric of
    :data:`~rtw.report.paper.GYM_METRICS`, mean, std and t CI of the mean over seeds) of the walker task of
    each of ``sets`` (:func:`walker_sets`), with ``label`` (the row's name) and ``seeds``."""
    parts = []
    for rs, prefix in sets:
        t2 = table2(rs)
        t2 = t2[t2["task"] == TASK]
        seeds = (
            rs.final[rs.final["task"] == TASK].groupby("method")["seed"].agg(lambda s: " ".join(map(str, sorted(s))))
        )
        labels = {m: prefix + METHOD_LABELS.get(m, m) for m in t2["method"].unique()}
        parts.append(t2.assign(label=t2["method"].map(labels), seeds=t2["method"].map(seeds)))
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def _cell(r: pd.Series, metric: str) -> str:
    digits = 1 if metric == "distance_m" else 0
    if not np.isfinite(r["std"]):
        return f"{fmt(r['mean'], digits)} (1 seed)"
    ci = f"[{fmt(r['mean_ci_low'], digits)}, {fmt(r['mean_ci_high'], digits)}]"
    return f"{fmt(r['mean'], digits)} ± {fmt(r['std'], digits)} {ci}"


def walker_display(table: pd.DataFrame) -> pd.DataFrame:
    """One row per (result set, method) of :func:`walker_table` in the sets' and :data:`METHOD_ORDER`'s order,
    a column per metric; rl-zoo3's published PPO score is the last row."""
    rows = []
    for profile in table["profile"].unique() if len(table) else []:
        sub = table[table["profile"] == profile]
        for method in [m for m in METHOD_ORDER if m in set(sub["method"])]:
            g = sub[sub["method"] == method].set_index("metric")
            row = {"Method": g["label"].iloc[0], "Seeds": g["seeds"].iloc[0]}
            rows.append(row | {name: _cell(g.loc[m], m) for m, name, *_ in GYM_METRICS})
    z = RL_ZOO_PPO
    columns = {m: name for m, name, *_ in GYM_METRICS}
    zoo = dict.fromkeys(columns.values(), "–") | {
        columns["env_return"]: f"{z['env_return']:.0f} ± {z['env_return_std']:.0f} (over {z['episodes']} episodes)"
    }
    rows.append({"Method": f"PPO, rl-zoo3 ({z['env']}, one agent)", "Seeds": "–"} | zoo)
    return pd.DataFrame(rows)


def weights_figure(sets: list[tuple[ResultSet, str]]) -> Figure:
    """Fig. 4 of the walker: RTW's weights over training, one panel per set of :func:`walker_sets`."""
    panels = [(rs, TASK, "Walker2d-v5" + (", the wrong expert" if prefix else "")) for rs, prefix in sets]
    return plot_weight_evolution(sets[0][0], panels=panels)


def write_walker(data_dir: str | Path, out: Path) -> list[Path]:
    """``walker.{csv,md,tex}`` and ``fig4_walker.{png,pdf}``, if ``data_dir`` holds any walker run."""
    sets = walker_sets(data_dir)
    table = walker_table(sets)
    if table.empty:
        return []
    label = "; ".join(rs.label() for rs, _ in sets)
    written = write_table(out, STEM, table, walker_display(table), "Walker2d-v5 (beyond the paper)", label, NOTE)
    return written + save_figure(weights_figure(sets), out, "fig4_walker", label)
