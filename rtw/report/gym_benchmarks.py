"""``figures/<task>.*`` for each Gymnasium benchmark task (issue 25, beyond the paper): each method's
held-out returns, distance and time-limit share beside rl-zoo3's published PPO score, and
``figures/fig4_<task>.*``: the weights RTW chose over training, with the correct terms and with the wrong
expert.

A task's result sets are ``data/<task>`` (the profile named after it, on the env's own terms) and, once the
declared rule has chosen its wrong expert (:func:`rtw.report.misspecified.chosen_studies`), that study (ER,
RTW and w = 0.5 on the mis-weighted terms).
Every task of :data:`rtw.envs.gym_tasks.GYM_TASKS` has an entry in :data:`BENCHMARKS`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure  # no pyplot: headless (Agg canvas)

from rtw.envs import GYM_TASKS
from rtw.report.format import fmt, fmt_interval, fmt_pm, write_table
from rtw.report.misspecified import chosen_studies
from rtw.report.paper import GYM_METRICS, METHOD_LABELS, METHOD_ORDER
from rtw.report.plots import plot_weight_evolution, save_figure
from rtw.report.resultset import ResultSet, load
from rtw.report.tables import table2
from rtw.sweep.profiles import load_profile


@dataclass(frozen=True)
class PublishedScore:
    """rl-zoo3's published score of PPO on a task: the mean env return of one trained agent over
    ``episodes`` deterministic evaluation episodes (its std is over those episodes, not over seeds)."""

    env_return: float
    env_return_std: float
    env: str
    timesteps: int
    episodes: int
    source: str


@dataclass(frozen=True)
class Benchmark:
    """One Gymnasium task's report: its runs are ``data/<task>/<task>/...`` (profile ``<task>``), its files
    ``<task>.*`` and ``fig4_<task>.*``.

    :param terms: the auxiliary terms in words, for the note (``"<terms> the auxiliary terms RTW weights"``).
    :param limit: what reaching the time limit means on this task, for the note.
    :param published: rl-zoo3's score, the table's last row.
    """

    task: str
    terms: str
    limit: str
    published: PublishedScore

    @property
    def name(self) -> str:
        """The env in titles: its Gymnasium id (``"Walker2d-v5"``)."""
        return GYM_TASKS[self.task].gym_id

    @property
    def profile(self) -> str:
        return self.task

    @property
    def stem(self) -> str:
        return self.task

    def note(self) -> str:
        """The note under the table."""
        z = self.published
        primary_only = ", primary-only w = 0" if "primary_only" in load_profile(self.profile).methods else ""
        return (
            f"{self.name} (Gymnasium MuJoCo), beyond the paper: the forward term is the primary reward, {self.terms}; "
            f"ER takes the env's own weights (w = 1){primary_only} "
            f"(`rtw/profiles/{self.profile}.toml`: rl-zoo3's tuned PPO for {z.env.split('-')[0]} "
            f"at its {z.timesteps / 1e6:g} M steps). "
            "Each run is scored on held-out episodes by its deterministic policy: the forward term's return, the env "
            "return with the env's own weights (what rl-zoo3 reports), the distance travelled and the share of "
            f"episodes that reach the 1000-step limit ({self.limit}); mean ± std over seeds [95 % t CI]. The wrong "
            "expert's rows train on the mis-weighted terms (a changed env coefficient), so their env return counts "
            "those terms too: compare them with the others by the forward return and distance. rl-zoo3's row is one "
            f"agent ({z.env}, {z.source}), its ± the std over its {z.episodes} episodes.\n\n"
        )


ZOO = "DLR-RM/rl-baselines3-zoo"
"""Where rl-zoo3's published scores are (its ``benchmark.md``)."""
BENCHMARKS: dict[str, Benchmark] = {
    "walker": Benchmark(
        "walker",
        "control cost and survive bonus the auxiliary terms RTW weights",
        "the others fall",
        PublishedScore(3478.798, 821.708, "Walker2d-v3", 1_000_000, 171, f"{ZOO}, benchmark.md (commit 0088472)"),
    ),
    "halfcheetah": Benchmark(
        "halfcheetah",
        "the control cost the one auxiliary term RTW weights",
        "the cheetah cannot fall: all do",
        PublishedScore(5819.099, 663.530, "HalfCheetah-v3", 1_000_000, 150, f"{ZOO}, benchmark.md (commit 22e3ff2)"),
    ),
}
"""Task -> its report; rl-zoo3 publishes v3 scores, not v5, and no per-term returns or distance."""


def result_sets(data_dir: str | Path, bench: Benchmark) -> list[tuple[ResultSet, str]]:
    """``(result set, row prefix)``: ``data/<task>``, then the chosen wrong expert's study of the task, each
    if it has runs of the task."""
    root = Path(data_dir)
    studies = [(s.profile, "wrong expert: ") for s in chosen_studies(root) if s.task == bench.task]
    profiles = [(bench.profile, ""), *studies]
    return [(load(root, p), prefix) for p, prefix in profiles if (root / p / bench.task).is_dir()]


def benchmark_table(sets: list[tuple[ResultSet, str]], task: str) -> pd.DataFrame:
    """Table II's tidy rows (:func:`rtw.report.tables.table2`: per method and metric of
    :data:`~rtw.report.paper.GYM_METRICS`, mean, std and t CI of the mean over seeds) of ``task`` in each of
    ``sets`` (:func:`result_sets`), with ``label`` (the row's name) and ``seeds``."""
    parts = []
    for rs, prefix in sets:
        t2 = table2(rs)
        t2 = t2[t2["task"] == task]
        seeds = (
            rs.final[rs.final["task"] == task].groupby("method")["seed"].agg(lambda s: " ".join(map(str, sorted(s))))
        )
        labels = {m: prefix + METHOD_LABELS.get(m, m) for m in t2["method"].unique()}
        parts.append(t2.assign(label=t2["method"].map(labels), seeds=t2["method"].map(seeds)))
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def _cell(r: pd.Series, metric: str) -> str:
    digits = 1 if metric == "distance_m" else 0
    if not np.isfinite(r["std"]):
        return f"{fmt(r['mean'], digits)} (1 seed)"
    ci = fmt_interval(r["mean_ci_low"], r["mean_ci_high"], digits)
    return f"{fmt_pm(r['mean'], r['std'], digits=digits)} {ci}"


def benchmark_display(table: pd.DataFrame, bench: Benchmark) -> pd.DataFrame:
    """One row per (result set, method) of :func:`benchmark_table` in the sets' and :data:`METHOD_ORDER`'s
    order, a column per metric; rl-zoo3's published PPO score is the last row."""
    rows = []
    for profile in table["profile"].unique() if len(table) else []:
        sub = table[table["profile"] == profile]
        for method in [m for m in METHOD_ORDER if m in set(sub["method"])]:
            g = sub[sub["method"] == method].set_index("metric")
            row = {"Method": g["label"].iloc[0], "Seeds": g["seeds"].iloc[0]}
            rows.append(row | {name: _cell(g.loc[m], m) for m, name, *_ in GYM_METRICS})
    z = bench.published
    columns = {m: name for m, name, *_ in GYM_METRICS}
    zoo = dict.fromkeys(columns.values(), "–") | {
        columns["env_return"]: f"{z.env_return:.0f} ± {z.env_return_std:.0f} (over {z.episodes} episodes)"
    }
    rows.append({"Method": f"PPO, rl-zoo3 ({z.env}, one agent)", "Seeds": "–"} | zoo)
    return pd.DataFrame(rows)


def weights_figure(sets: list[tuple[ResultSet, str]], bench: Benchmark) -> Figure:
    """Fig. 4 of the task: RTW's weights over training, one panel per set of :func:`result_sets`."""
    panels = [(rs, bench.task, bench.name + (", the wrong expert" if prefix else "")) for rs, prefix in sets]
    return plot_weight_evolution(sets[0][0], panels=panels)


def write_benchmark(data_dir: str | Path, out: Path, bench: Benchmark) -> list[Path]:
    """``<task>.{csv,md,tex}`` and ``fig4_<task>.{png,pdf}``, if ``data_dir`` holds any run of the task."""
    sets = result_sets(data_dir, bench)
    table = benchmark_table(sets, bench.task)
    if table.empty:
        return []
    label = "; ".join(rs.label() for rs, _ in sets)
    title = f"{bench.name} (beyond the paper)"
    written = write_table(out, bench.stem, table, benchmark_display(table, bench), title, label, bench.note())
    return written + save_figure(weights_figure(sets, bench), out, f"fig4_{bench.stem}", label)


def write_benchmarks(data_dir: str | Path, out: Path) -> list[Path]:
    """:func:`write_benchmark` of every task of :data:`BENCHMARKS` that has runs."""
    return [p for bench in BENCHMARKS.values() for p in write_benchmark(data_dir, out, bench)]
