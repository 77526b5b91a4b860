"""Run folders -> tidy pandas tables, and the statistics the paper's claims need.

Layout read here (both ``runs/`` and the committed ``data/``)::

    <root>/[<group>/]<profile>/<task>/<method>/seed<k>/{config.json, progress.csv, eval.json, provenance.json}

Statistics: mean ± std over seeds (the paper's format) and a Student-t 95 % CI of the mean over seeds
(Welch for a difference of two methods' means: :func:`mean_ci`, :func:`diff_ci`); the interquartile mean
(IQM, the mean of the middle 50 % of seeds) with a percentile-bootstrap 95 % confidence interval from
``scipy.stats.bootstrap`` (``rliable`` would be the field's choice, but its ``arch`` dependency does
not import with pandas 3; see ``docs/decisions.md``); steps-to-threshold per run with a t CI of the mean
over the seeds that reached it; paired-by-instance differences with bootstrap CIs over the instances.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats as sps

from rtw.runs.files import read_json

RUN_FILES = ("config.json", "progress.csv", "eval.json", "provenance.json")


def run_folders(root: str | Path, profile: str | None = None) -> list[Path]:
    """Every run folder (holding ``eval.json`` or ``progress.csv``) under ``root[/profile]``, except the
    unfinished runs parked in ``_inflight/`` (:data:`rtw.sweep.parking.INFLIGHT`) and the shipped students copied
    to ``_shipped/`` for their proxies (:data:`rtw.sweep.jobs.SHIPPED`): they are not results."""
    base = Path(root) / profile if profile else Path(root)
    if not base.exists():
        raise FileNotFoundError(f"no results folder {base}")
    found = {p.parent for name in ("eval.json", "progress.csv") for p in base.glob(f"**/seed*/{name}")}
    return sorted(f for f in found if not {"_inflight", "_shipped"} & set(f.relative_to(base).parts))


def _key(folder: Path) -> dict[str, object]:
    seed, method, task, profile = folder.parts[-1], folder.parts[-2], folder.parts[-3], folder.parts[-4]
    return {"profile": profile, "task": task, "method": method, "seed": int(seed.removeprefix("seed"))}


def progress_table(root: str | Path, profile: str | None = None) -> pd.DataFrame:
    """One row per run x iteration: the run's key columns plus every ``progress.csv`` column."""
    frames = []
    for folder in run_folders(root, profile):
        path = folder / "progress.csv"
        if path.exists() and path.stat().st_size > 0:
            df = pd.read_csv(path)
            for k, v in _key(folder).items():
                df.insert(0, k, v)
            frames.append(df)
    if not frames:
        return pd.DataFrame(columns=["profile", "task", "method", "seed", "iteration", "timesteps"])
    return pd.concat(frames, ignore_index=True)


def final_table(root: str | Path, profile: str | None = None) -> pd.DataFrame:
    """One row per finished run: key columns and the summary metrics of its ``eval.json``."""
    rows = []
    for folder in run_folders(root, profile):
        path = folder / "eval.json"
        if path.exists():
            ev = read_json(path)
            rows.append({**_key(folder), "timesteps": ev.get("timesteps", 0), **ev["summary"]})
    return pd.DataFrame(rows)


def scores_by_seed(root: str | Path, profile: str, task: str, method: str, metric: str) -> pd.Series:
    """``metric`` of ``eval.json``'s summary per seed (index) of the finished ``task``/``method`` runs in
    ``root/profile``; empty if the result set, the runs or the metric are missing."""
    if not (Path(root) / profile).is_dir():
        return pd.Series(dtype=float)
    fin = final_table(root, profile)
    if fin.empty or metric not in fin:
        return pd.Series(dtype=float)
    g = fin[(fin["task"] == task) & (fin["method"] == method)]
    return g.set_index("seed")[metric].astype(float).sort_index()


def episode_table(root: str | Path, profile: str | None = None) -> pd.DataFrame:
    """One row per evaluation episode of every finished run."""
    rows = []
    for folder in run_folders(root, profile):
        path = folder / "eval.json"
        if path.exists():
            key = _key(folder)
            rows.extend({**key, **ep} for ep in read_json(path)["episodes"])
    return pd.DataFrame(rows)


def iqm(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """Interquartile mean: the mean of the middle 50 % (``scipy.stats.trim_mean(x, 0.25)``)."""
    return sps.trim_mean(x, 0.25, axis=axis)


def bootstrap_ci(
    x: Sequence[float],
    statistic: Callable[[np.ndarray], float] = np.mean,
    confidence: float = 0.95,
    n_resamples: int = 2000,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile-bootstrap confidence interval of ``statistic`` over the finite values of ``x``.

    With fewer than two values the interval is ``(nan, nan)``; with identical values it is that value.
    """
    vals = np.asarray(x, dtype=float)
    vals = vals[np.isfinite(vals)]
    if vals.size < 2:
        return float("nan"), float("nan")
    if np.all(vals == vals[0]):
        return float(vals[0]), float(vals[0])
    res = sps.bootstrap(
        (vals,),
        lambda a, axis=-1: statistic(a, axis=axis),
        n_resamples=n_resamples,
        confidence_level=confidence,
        method="percentile",
        rng=np.random.default_rng(seed),
    )
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


CI_RESAMPLES = 2000


def mean_ci(x: Sequence[float], confidence: float = 0.95) -> tuple[float, float]:
    """Student-t CI of the mean of the finite values of ``x`` (NaN if < 2 values).

    Not a percentile bootstrap: over 3-10 seeds that covers 81-91 % for a nominal 95 % (it divides the spread
    by ``n`` rather than ``n - 1`` and uses normal quantiles); ``docs/decisions.md``, "Confidence intervals
    over seeds".
    """
    vals = np.asarray(x, dtype=float)
    vals = vals[np.isfinite(vals)]
    if vals.size < 2:
        return float("nan"), float("nan")
    m, se = float(vals.mean()), float(vals.std(ddof=1) / math.sqrt(vals.size))
    h = float(sps.t.ppf(0.5 + confidence / 2, vals.size - 1)) * se
    return m - h, m + h


def wilson_ci(successes: float, n: float, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a success fraction (for single-seed runs: the episodes' spread)."""
    if n <= 0:
        return float("nan"), float("nan")
    p = successes / n
    d = 1 + z**2 / n
    c = (p + z**2 / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / d
    return max(0.0, c - h), min(1.0, c + h)


def ratio_ci(num: Sequence[float], den: Sequence[float], confidence: float = 0.95) -> tuple[float, float, float]:
    """``mean(num) / mean(den)`` of the finite values and its Fieller CI: the ratios ``r`` that Welch's t test of
    ``mean(num) = r · mean(den)`` (the samples ``num`` and ``r · den``, independent) does not reject. A side with
    one value counts as exact, as in :func:`diff_ci`; NaN if neither side has two values; ``-inf`` / ``inf``
    where ``mean(den)`` is not itself distinguishable from 0 (the set is then unbounded).

    Not a percentile bootstrap of the ratio, which covers 80 / 88 / 94 % at 3 / 5 / 10 seeds for a nominal
    95 % (``tests/test_intervals.py``).
    """
    a, b = np.asarray(num, float), np.asarray(den, float)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size == 0 or b.size == 0 or b.mean() == 0:
        return float("nan"), float("nan"), float("nan")
    ma, mb = float(a.mean()), float(b.mean())
    point = ma / mb
    if a.size < 2 and b.size < 2:
        return point, float("nan"), float("nan")
    va = float(a.var(ddof=1) / a.size) if a.size > 1 else 0.0
    vb = float(b.var(ddof=1) / b.size) if b.size > 1 else 0.0
    if va == 0 and vb == 0:
        return point, point, point

    def roots(r: float) -> tuple[float, float] | None:  # (ma - x mb)^2 = t^2 (va + x^2 vb), t at r's df
        parts = [(q, n - 1) for q, n in ((va, a.size), (r * r * vb, b.size)) if n > 1 and q > 0]
        t2 = float(sps.t.ppf(0.5 + confidence / 2, _welch_df(parts))) ** 2
        lead = mb * mb - t2 * vb
        if lead <= 0:
            return None
        h = math.sqrt(t2 * (va * lead + vb * ma * ma))
        return (ma * mb - h) / lead, (ma * mb + h) / lead

    ends = []
    for side in (0, 1):  # the df depends on the ratio tested: iterate to the fixed point at each end
        r = point
        for _ in range(100):
            found = roots(r)
            if found is None:
                r = -math.inf if side == 0 else math.inf
                break
            r, previous = found[side], r
            if abs(r - previous) <= 1e-12 * max(1.0, abs(previous)):
                break
        ends.append(r)
    return point, float(ends[0]), float(ends[1])


def _welch_df(parts: Sequence[tuple[float, int]]) -> float:
    """Welch-Satterthwaite degrees of freedom of a sum of independent variances ``(variance, dof)``; infinite
    (normal quantiles) if the sum is 0."""
    var = sum(q for q, _ in parts)
    return var**2 / sum(q**2 / dof for q, dof in parts if q > 0) if var > 0 else math.inf


def diff_ci(a: Sequence[float], b: Sequence[float], confidence: float = 0.95) -> tuple[float, float, float]:
    """``mean(a) - mean(b)`` of the finite values and its Welch-t CI (the two sides independent; a side with
    one value counts as exact, so the CI is then the other side's one-sample t interval; NaN if neither side
    has two). See :func:`mean_ci` for why not a percentile bootstrap."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size == 0 or b.size == 0:
        return float("nan"), float("nan"), float("nan")
    point = float(a.mean() - b.mean())
    parts = [(v.var(ddof=1) / v.size, v.size - 1) for v in (a, b) if v.size > 1]
    if not parts:
        return point, float("nan"), float("nan")
    var = sum(q for q, _ in parts)
    if var == 0:
        return point, point, point
    h = float(sps.t.ppf(0.5 + confidence / 2, _welch_df(parts))) * math.sqrt(var)
    return point, point - h, point + h


def paired_by_instance(
    episodes: pd.DataFrame, a: str, b: str, common_seeds: bool = True, metric: str = "success"
) -> dict[str, Any]:
    """``a`` minus ``b`` in ``metric`` paired by held-out instance (a map or terrain): per instance the mean
    over each method's seeds, then the mean of the per-instance differences.

    ``episodes`` is :func:`episode_table`'s (columns ``method``, ``seed``, ``instance``, ``metric``). With
    ``common_seeds`` only the seeds both methods have are used (two learners at the same number of training
    runs); without, each method's own seeds (a learner against a baseline evaluated once). Only instances
    that every seed used has are paired. Two 95 % bootstrap CIs: ``ci95`` over the instances (the seeds
    fixed: with few seeds it understates how uncertain a method's mean is) and ``ci95_seeds_instances``
    resampling each side's seeds, then the instances (NaN when neither side has two seeds: nothing to
    resample). Returns ``seeds_a``, ``seeds_b``, ``instances``,
    ``difference`` and both CIs (NaN where nothing pairs).
    """
    tables = {}
    for m in (a, b):
        sel = episodes[episodes["method"] == m] if len(episodes) else episodes
        tables[m] = (
            sel.pivot_table(index="seed", columns="instance", values=metric, aggfunc="mean")
            if len(sel)
            else pd.DataFrame()
        )
    ta, tb = tables[a], tables[b]
    if common_seeds:
        seeds = ta.index.intersection(tb.index)
        ta, tb = ta.loc[seeds], tb.loc[seeds]
    instances = ta.dropna(axis=1).columns.intersection(tb.dropna(axis=1).columns)
    nan2 = [float("nan"), float("nan")]
    out: dict[str, Any] = {
        "seeds_a": [int(s) for s in ta.index],
        "seeds_b": [int(s) for s in tb.index],
        "instances": int(len(instances)) if len(ta) and len(tb) else 0,
    }
    if not out["instances"]:
        return {**out, "difference": float("nan"), "ci95": nan2, "ci95_seeds_instances": nan2}
    va, vb = ta[instances].to_numpy(float), tb[instances].to_numpy(float)
    diff = va.mean(axis=0) - vb.mean(axis=0)
    lo, hi = bootstrap_ci(diff)
    return {
        **out,
        "difference": float(diff.mean()),
        "ci95": [lo, hi],
        "ci95_seeds_instances": _two_level_ci(va, vb) if len(instances) > 1 and max(len(va), len(vb)) > 1 else nan2,
    }


def _two_level_ci(a: np.ndarray, b: np.ndarray, n_resamples: int = CI_RESAMPLES, seed: int = 0) -> list[float]:
    """95 % CI of ``mean(a) - mean(b)`` (seeds × instances each, the same instances): every resample draws
    each side's seeds, then the instances, with replacement."""
    rng = np.random.default_rng(seed)
    ia = rng.integers(0, a.shape[0], (n_resamples, a.shape[0]))
    ib = rng.integers(0, b.shape[0], (n_resamples, b.shape[0]))
    it = rng.integers(0, a.shape[1], (n_resamples, a.shape[1]))
    per_instance = a[ia].mean(axis=1) - b[ib].mean(axis=1)
    d = np.take_along_axis(per_instance, it, axis=1).mean(axis=1)
    lo, hi = np.percentile(d, [2.5, 97.5])
    return [float(lo), float(hi)]


def mean_band(
    values: np.ndarray, confidence: float = 0.95, min_n: int = 2
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pointwise mean over seeds (rows) at each column and its Student-t CI, on the finite values of each
    column (:func:`mean_ci` column by column): ``(mean, lo, hi)``. The mean is NaN where a column has no finite
    value, the bounds where it has fewer than ``min_n`` (≥ 2)."""
    vals = np.asarray(values, dtype=float)
    finite = np.isfinite(vals)
    vals = np.where(finite, vals, np.nan)
    n = finite.sum(axis=0)
    with np.errstate(all="ignore"), ignore_nan_warnings():
        mean = np.nanmean(vals, axis=0)
        se = np.nanstd(vals, axis=0, ddof=1) / np.sqrt(n)
        h = sps.t.ppf(0.5 + confidence / 2, np.maximum(n - 1, 1)) * se
    h = np.where(n >= max(2, min_n), h, np.nan)
    return mean, mean - h, mean + h


@contextlib.contextmanager
def ignore_nan_warnings() -> Iterator[None]:
    """Silence NumPy's RuntimeWarnings ("Mean of empty slice") for statistics over columns that may be all NaN."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        yield


def aggregate(final: pd.DataFrame, metrics: Sequence[str], by: Sequence[str] = ("task", "method")) -> pd.DataFrame:
    """Per group: number of seeds, and for each metric mean, std (ddof=1), IQM and its 95 % CI."""
    rows = []
    for key, group in final.groupby(list(by), sort=True):
        row = dict(zip(by, key if isinstance(key, tuple) else (key,), strict=True))
        row["n_seeds"] = int(group["seed"].nunique())
        for m in metrics:
            if m not in group:
                continue
            v = group[m].to_numpy(dtype=float)
            v = v[np.isfinite(v)]
            row[f"{m}_mean"] = float(v.mean()) if v.size else float("nan")
            row[f"{m}_std"] = float(v.std(ddof=1)) if v.size > 1 else float("nan")
            row[f"{m}_iqm"] = float(iqm(v)) if v.size else float("nan")
            row[f"{m}_ci_low"], row[f"{m}_ci_high"] = bootstrap_ci(v, iqm)
        rows.append(row)
    return pd.DataFrame(rows)


def steps_to_threshold(
    progress: pd.DataFrame, threshold: float, column: str = "eval_success_rate", smooth: int = 1
) -> pd.DataFrame:
    """Per run, the first ``timesteps`` at which ``column`` (rolling mean over ``smooth`` points)
    reaches ``threshold``; NaN if it never does."""
    rows = []
    for key, run in progress.groupby(["task", "method", "seed"], sort=True):
        curve = run.dropna(subset=[column]).sort_values("timesteps")
        vals = curve[column].rolling(smooth, min_periods=1).mean().to_numpy()
        hit = np.flatnonzero(vals >= threshold)
        steps = float(curve["timesteps"].to_numpy()[hit[0]]) if hit.size else float("nan")
        rows.append({"task": key[0], "method": key[1], "seed": key[2], "threshold": threshold, "steps": steps})
    return pd.DataFrame(rows)


def threshold_summary(hits: pd.DataFrame) -> pd.DataFrame:
    """Per task x method: how many seeds reached the threshold and the mean steps with a 95 % CI."""
    rows = []
    for (task, method), g in hits.groupby(["task", "method"], sort=True):
        s = g["steps"].to_numpy(dtype=float)
        ok = s[np.isfinite(s)]
        low, high = mean_ci(ok)
        rows.append(
            {
                "task": task,
                "method": method,
                "threshold": float(g["threshold"].iloc[0]),
                "n_reached": int(ok.size),
                "n_seeds": int(s.size),
                "steps_mean": float(ok.mean()) if ok.size else float("nan"),
                "steps_ci_low": low,
                "steps_ci_high": high,
            }
        )
    return pd.DataFrame(rows)


NAV_BANDS = {"clearance_m": (0.0, 0.35, 0.40, 0.50, np.inf), "tortuosity": (0.0, 1.05, 1.15, np.inf)}
"""Difficulty bands of the navigation maps: narrowest passage (m) and path tortuosity (-)."""


def success_by_band(episodes: pd.DataFrame, bands: dict[str, Sequence[float]] | None = None) -> pd.DataFrame:
    """Success rate per method and difficulty band, pooled over seeds (one row per method x band).

    :param episodes: rows of :func:`episode_table` for one task (needs ``method``, ``success`` and the
        band columns, e.g. the nav maps' ``clearance_m`` and ``tortuosity``).
    """
    rows = []
    for column, edges in (bands or NAV_BANDS).items():
        if column not in episodes:
            continue
        cut = pd.cut(episodes[column], list(edges), right=False)
        for (method, band), g in episodes.groupby(["method", cut], observed=True, sort=True):
            rows.append(
                {
                    "method": method,
                    "difficulty": column,
                    "band": f"[{band.left:g}, {band.right:g})",
                    "n_episodes": len(g),
                    "n_maps": int(g["instance"].nunique()) if "instance" in g else len(g),
                    "success_rate": float(g["success"].mean()),
                }
            )
    return pd.DataFrame(rows)
