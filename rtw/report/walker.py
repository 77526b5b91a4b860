"""``figures/walker.*``: Walker2d-v5 with its own reward terms (issue 25, beyond the paper): each method's
held-out returns and distance beside rl-zoo3's published PPO score, and ``figures/fig4_walker.*``: the
weights RTW chose over training, with the correct terms and with the wrong expert.

The result sets are ``data/walker`` (ER, RTW, RR, primary-only on the env's own terms) and the wrong
expert's study (``data/misspecified/walker_wrong``: ER, RTW and w = 0.5 on the mis-weighted terms), once
the declared rule has chosen it (:mod:`rtw.analysis.wrong_expert`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from rtw.analysis.results import mean_ci
from rtw.analysis.wrong_expert import STUDIES
from rtw.report.format import fmt, write_table
from rtw.report.paper import METHOD_LABELS
from rtw.report.plots import plot_weight_evolution, save_figure
from rtw.report.resultset import load

PROFILE = "walker"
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

MEASURES = [
    ("env_return", "Env return (all terms, env's weights)"),
    ("primary_return", "Forward return (the primary term)"),
    ("distance_m", "Distance (m)"),
]

NOTE = (
    "Walker2d-v5 (Gymnasium MuJoCo), beyond the paper: the forward term is the primary reward, control "
    "cost and survive bonus the auxiliary terms RTW weights; ER takes the env's own weights (w = 1), "
    "primary-only w = 0 (`rtw/profiles/walker.toml`: rl-zoo3's tuned PPO for Walker2d at its 1 M steps). "
    "Each run is scored on held-out episodes by its deterministic policy: the env return with the env's own "
    "weights (what rl-zoo3 reports), the forward term's return and the distance travelled; mean ± std over "
    "seeds, 95 % t CI. Falls: the share of held-out episodes that end before 1000 steps. The wrong expert's "
    "rows train on the mis-weighted terms (a changed env coefficient), so their env return counts those "
    "terms too: compare them with the others by the forward return and distance. rl-zoo3's row is one agent "
    f"({RL_ZOO_PPO['env']}, {RL_ZOO_PPO['source']}), its ± the std over its {RL_ZOO_PPO['episodes']} "
    "episodes.\n\n"
)


def _sources(data_dir: Path) -> list[tuple[str, str]]:
    """``(result set, row prefix)``: the walker set, then the chosen wrong expert's study if it has runs."""
    study = STUDIES["walker"].study
    return [(PROFILE, "")] + ([(study, "wrong expert: ")] if (data_dir / study / "walker").is_dir() else [])


def walker_table(data_dir: str | Path) -> pd.DataFrame:
    """One row per (result set, method) with walker runs: ``n_seeds``, ``seeds`` and per measure of
    :data:`MEASURES` its mean, std (ddof 1) and t CI over seeds, and ``fall_rate`` (mean over seeds)."""
    root = Path(data_dir)
    rows = []
    for rank, (profile, prefix) in enumerate(_sources(root)):
        if not (root / profile / "walker").is_dir():
            continue
        final = load(root, profile).final
        final = final[final["task"] == "walker"] if len(final) else final
        for method, g in final.groupby("method", sort=False) if len(final) else []:
            row = {
                "_order": (rank, list(METHOD_LABELS).index(method) if method in METHOD_LABELS else 99),
                "result_set": profile,
                "method": method,
                "label": prefix + METHOD_LABELS.get(method, method),
                "n_seeds": len(g),
                "seeds": " ".join(str(s) for s in sorted(g["seed"])),
                "fall_rate": float((1 - g["success_rate"]).mean()),
            }
            for col, _ in MEASURES:
                vals = g[col].to_numpy(float)
                lo, hi = mean_ci(vals)
                row |= {
                    f"{col}_mean": float(vals.mean()),
                    f"{col}_std": float(vals.std(ddof=1)) if len(vals) > 1 else float("nan"),
                    f"{col}_ci_low": lo,
                    f"{col}_ci_high": hi,
                }
            rows.append(row)
    rows.sort(key=lambda r: r.pop("_order"))
    return pd.DataFrame(rows)


def _cell(r: pd.Series, col: str) -> str:
    mean, std, lo, hi = (r[f"{col}_{k}"] for k in ("mean", "std", "ci_low", "ci_high"))
    digits = 1 if col == "distance_m" else 0
    spread = f" ± {fmt(std, digits)} [{fmt(lo, digits)}, {fmt(hi, digits)}]" if np.isfinite(std) else " (1 seed)"
    return fmt(mean, digits) + spread


def walker_display(table: pd.DataFrame) -> pd.DataFrame:
    """The display table of :func:`walker_table`, rl-zoo3's published PPO score as its last row."""
    rows = [
        {
            "Method": r["label"],
            "Seeds": r["seeds"],
            **{name: _cell(r, col) for col, name in MEASURES},
            "Falls": f"{100 * r['fall_rate']:.0f} %",
        }
        for _, r in table.iterrows()
    ]
    z = RL_ZOO_PPO
    rows.append(
        {
            "Method": f"PPO, rl-zoo3 ({z['env']}, one agent)",
            "Seeds": "–",
            MEASURES[0][1]: f"{z['env_return']:.0f} ± {z['env_return_std']:.0f} (over {z['episodes']} episodes)",
            MEASURES[1][1]: "–",
            MEASURES[2][1]: "–",
            "Falls": "–",
        }
    )
    return pd.DataFrame(rows)


def write_walker(data_dir: str | Path, out: Path) -> list[Path]:
    """``walker.{csv,md,tex}`` and ``fig4_walker.{png,pdf}``, if ``data_dir`` holds any walker run."""
    root = Path(data_dir)
    table = walker_table(root)
    if table.empty:
        return []
    sets = [load(root, p) for p, _ in _sources(root) if (root / p / "walker").is_dir()]
    label = "; ".join(rs.label() for rs in sets)
    written = write_table(out, STEM, table, walker_display(table), "Walker2d-v5 (beyond the paper)", label, NOTE)
    titles = {PROFILE: "Walker2d-v5", STUDIES["walker"].study: "Walker2d-v5, the wrong expert"}
    panels = [(rs, "walker", titles.get(rs.profile, rs.profile)) for rs in sets]
    return written + save_figure(plot_weight_evolution(sets[0], panels=panels), out, "fig4_walker", label)
