"""The teacher's signal (docs/decisions.md, "The teacher's signal"): how far one decision of RTW's teacher
moves the student's success, against the noise of the reward the teacher learns from, and how many decisions
it would need to see it.

Read from the ``progress.csv`` of RTW runs (one row per student iteration ``t``):

- **exploration noise** ``e_t = w_t - mu_t`` per weight position: the weights used in iteration ``t``
  (``w_<term>``) minus the teacher's policy mean for that decision. The teacher logs its mean after
  ``tell``, on the state of the *next* decision, so ``mu_t`` is the ``teacher_mean_w<k>`` of row ``t - 1``
  (row 0 has none and is dropped);
- **response** ``y_t,k = s_t+k - s_t``: the change in the iteration's success rate ``s`` from iteration
  ``t`` to ``k`` iterations later. Iteration ``t``'s rollout is collected before the student is trained
  with ``w_t``, so ``s_t`` cannot depend on ``e_t``: the slope of ``y_t,k`` on ``e_t`` is the effect of
  the decision on the success ``k`` iterations later;
- **the regression**, per lag ``k`` (1..10): ``y`` on ``e``, both centred within each run (and weight
  position), pooled over seeds, and over weight positions too (``position = "pooled"``: one common slope,
  every (iteration, position) a sample; the noises of the positions are independent, so the usual
  standard error holds) or per position. The effect of **one typical perturbation** is the slope times
  the noise's std ``sigma_e``; its **95 % bound** is ``(|slope| + 1.96 SE) sigma_e``, the far end of the
  95 % CI in absolute value; ``z = slope / SE``;
- **the teacher reward's noise** ``sigma_r``: the std of consecutive differences of the success rate
  (``s_t+1 - s_t``, within runs, pooled), the noise a one-step comparison of rewards carries;
- **transitions needed** to detect an effect ``b`` with a two-sided test at level ``alpha`` and power
  ``1 - beta``: ``n = ((z_1-alpha/2 + z_1-beta) sigma_r / b)^2`` (for one weight; 80 % power, alpha 0.05:
  ``n = 7.85 (sigma_r / b)^2``). With ``b`` the bound, ``n`` is a lower bound on what the teacher needs;
- **transitions given**: rewarded teacher transitions per run, iterations minus ``reward_lag``.

:func:`teacher_signal` computes all of it for one result set's tasks; :mod:`rtw.report.teacher_signal`
writes ``figures/teacher_signal.*``. Success rates are fractions in [0, 1]; weights in [0, 1].
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats as sps

from rtw.analysis.results import run_folders
from rtw.runs.files import read_json

LAGS = tuple(range(1, 11))
"""Lags ``k`` (student iterations after the decision) at which the effect is tested."""
ALPHA, POWER = 0.05, 0.8
Z95 = float(sps.norm.ppf(0.975))
POOLED = "pooled"
"""``position`` of the rows pooled over the weight positions."""


def weight_terms(run: pd.DataFrame) -> list[str]:
    """The auxiliary terms of a run's ``progress.csv``, in the order of its ``w_<term>`` columns (the order
    of the teacher's action and of its ``teacher_mean_w<k>`` columns)."""
    return [c.removeprefix("w_") for c in run.columns if c.startswith("w_") and run[c].notna().any()]


def mean_columns(n_weights: int) -> list[str]:
    """The ``progress.csv`` columns of the teacher's policy mean, one per weight position."""
    return [f"teacher_mean_w{k}" for k in range(n_weights)]


def exploration_noise(run: pd.DataFrame, terms: Sequence[str] | None = None) -> np.ndarray:
    """``(T, K)``: ``w_t - mu_t`` per iteration and weight position, ``mu_t`` the ``teacher_mean_w<k>`` of
    row ``t - 1`` (the mean logged after iteration ``t - 1``'s ``tell`` is the one iteration ``t`` was asked
    from). Row 0 is NaN, as is every row of a run without ``teacher_mean_w<k>`` columns."""
    terms = list(terms) if terms is not None else weight_terms(run)
    w = run[[f"w_{t}" for t in terms]].to_numpy(float)
    cols = mean_columns(len(terms))
    noise = np.full_like(w, np.nan)
    if set(cols) <= set(run.columns):
        mean = run[cols].to_numpy(float)
        noise[1:] = w[1:] - mean[:-1]
    return noise


def success_change(success: np.ndarray, lag: int) -> np.ndarray:
    """``s_t+lag - s_t`` for ``t = 0 .. T - lag - 1`` (NaN where either is missing)."""
    s = np.asarray(success, dtype=float)
    return s[lag:] - s[: len(s) - lag] if lag < len(s) else np.zeros(0)


def slope_test(x: np.ndarray, y: np.ndarray, n_groups: int = 1) -> dict[str, float]:
    """Least-squares slope of ``y`` on ``x`` (both already centred within their ``n_groups`` groups):
    slope, its standard error, ``z``, Pearson ``r``, ``n`` and ``sigma_x`` (the std of ``x``)."""
    n = len(x)
    sxx, syy = float(x @ x), float(y @ y)
    dof = n - n_groups - 1
    if n < 3 or sxx <= 0 or dof < 1:
        return {"n": n, "slope": np.nan, "se": np.nan, "z": np.nan, "r": np.nan, "sigma_x": np.nan}
    slope = float(x @ y) / sxx
    resid = y - slope * x
    se = float(np.sqrt(float(resid @ resid) / dof / sxx))
    r = float(x @ y) / np.sqrt(sxx * syy) if syy > 0 else np.nan
    z = slope / se if se > 0 else np.nan
    return {"n": n, "slope": slope, "se": se, "z": z, "r": r, "sigma_x": float(np.sqrt(sxx / (n - n_groups)))}


def _centred(a: np.ndarray) -> np.ndarray:
    return a - a.mean(axis=0) if len(a) else a


def signal_table(runs: Sequence[pd.DataFrame], lags: Iterable[int] = LAGS) -> pd.DataFrame:
    """Per lag and weight position (and ``position = "pooled"``): the regression of the success change on
    the exploration noise over ``runs`` (the ``progress.csv`` of one task's RTW runs, same terms).

    Columns: ``lag``, ``position``, ``n`` (samples; pooled rows count each position), ``n_transitions``
    (decisions), ``slope`` (success per unit of weight), ``se``, ``z``, ``r``, ``sigma_e`` (noise std),
    ``effect`` (``slope * sigma_e``), ``effect_low``, ``effect_high`` (95 % CI) and ``bound``
    (``(|slope| + 1.96 se) * sigma_e``)."""
    runs = [r for r in runs if len(r)]
    terms = weight_terms(runs[0]) if runs else []
    rows = []
    for lag in lags:
        per_position: list[list[tuple[np.ndarray, np.ndarray]]] = [[] for _ in terms]
        n_transitions = 0
        for run in runs:
            noise = exploration_noise(run, terms)
            y = success_change(run["success_rate"].to_numpy(float), lag)
            x = noise[: len(y)]
            ok = np.isfinite(y) & np.isfinite(x).all(axis=1)
            if ok.sum() < 3:
                continue
            n_transitions += int(ok.sum())
            xc, yc = _centred(x[ok]), _centred(y[ok])
            for j in range(len(terms)):
                per_position[j].append((xc[:, j], yc))
        groups = {t: per_position[j] for j, t in enumerate(terms)}
        groups[POOLED] = [pair for pos in per_position for pair in pos]
        for position, pairs in groups.items():
            if pairs:
                x = np.concatenate([p[0] for p in pairs])
                y = np.concatenate([p[1] for p in pairs])
                fit = slope_test(x, y, n_groups=len(pairs))
            else:
                fit = slope_test(np.zeros(0), np.zeros(0))
            sig = fit["sigma_x"]
            rows.append(
                {
                    "lag": lag,
                    "position": position,
                    "n": fit["n"],
                    "n_transitions": n_transitions,
                    "slope": fit["slope"],
                    "se": fit["se"],
                    "z": fit["z"],
                    "r": fit["r"],
                    "sigma_e": sig,
                    "effect": fit["slope"] * sig,
                    "effect_low": (fit["slope"] - Z95 * fit["se"]) * sig,
                    "effect_high": (fit["slope"] + Z95 * fit["se"]) * sig,
                    "bound": (abs(fit["slope"]) + Z95 * fit["se"]) * sig,
                }
            )
    return pd.DataFrame(
        rows,
        columns=[
            "lag",
            "position",
            "n",
            "n_transitions",
            "slope",
            "se",
            "z",
            "r",
            "sigma_e",
            "effect",
            "effect_low",
            "effect_high",
            "bound",
        ],
    )


def reward_noise(runs: Sequence[pd.DataFrame]) -> float:
    """Std of the consecutive differences ``s_t+1 - s_t`` of the success rate, within runs, pooled."""
    diffs = [success_change(r["success_rate"].to_numpy(float), 1) for r in runs if len(r) > 1]
    d = np.concatenate(diffs) if diffs else np.zeros(0)
    d = d[np.isfinite(d)]
    return float(np.std(d, ddof=1)) if d.size > 1 else float("nan")


def transitions_needed(effect: float, sigma: float, alpha: float = ALPHA, power: float = POWER) -> float:
    """Transitions a two-sided test at level ``alpha`` needs to detect ``effect`` with probability ``power``
    when each carries noise ``sigma``: ``((z_1-alpha/2 + z_power) * sigma / effect)^2``."""
    if not (np.isfinite(effect) and np.isfinite(sigma)) or effect <= 0:
        return float("nan")
    k = float(sps.norm.ppf(1 - alpha / 2) + sps.norm.ppf(power))
    return (k * sigma / effect) ** 2


def rtw_run_folders(root: str | Path, profile: str, task: str, method: str = "rtw") -> list[Path]:
    """Every ``method`` run folder of ``task`` in ``root/profile`` with a non-empty ``progress.csv``, by path."""
    base = Path(root) / profile / task / method
    if not base.exists():
        return []
    return [
        f
        for f in run_folders(root, profile)
        if f.parent == base and (f / "progress.csv").exists() and (f / "progress.csv").stat().st_size > 0
    ]


def rtw_runs(root: str | Path, profile: str, task: str, method: str = "rtw") -> list[tuple[int, pd.DataFrame, dict]]:
    """``(seed, progress, config)`` of every run of :func:`rtw_run_folders`, by seed."""
    out = []
    for folder in rtw_run_folders(root, profile, task, method):
        config = read_json(folder / "config.json") if (folder / "config.json").exists() else {}
        out.append((int(folder.name.removeprefix("seed")), pd.read_csv(folder / "progress.csv"), config))
    return sorted(out, key=lambda r: r[0])


def rewarded_transitions(progress: pd.DataFrame, config: dict) -> int:
    """Rewarded teacher transitions of one run: its iterations minus the reward lag (with lag 1 the last
    decision's reward would come from the iteration after the run)."""
    lag = int(config.get("teacher", {}).get("reward_lag", 1))
    return max(len(progress) - lag, 0)


def policy_drift(runs: Sequence[pd.DataFrame]) -> pd.DataFrame:
    """Per run and weight position: the teacher's policy mean (``teacher_mean_w<k>``) over the last tenth of
    the iterations minus the first tenth, the measure :func:`rtw.method.teacher.teacher_drift` takes of the
    teacher alone. Columns ``run`` (index in ``runs``), ``position``, ``term``, ``first``, ``last``, ``drift``;
    runs without the columns, or with a tenth that logged no mean, are left out."""
    rows = []
    for i, run in enumerate(runs):
        terms = weight_terms(run)
        cols = mean_columns(len(terms))
        if not set(cols) <= set(run.columns) or len(run) < 2:
            continue
        mean = run[cols].to_numpy(float)
        tenth = max(len(mean) // 10, 1)
        head, tail = mean[:tenth], mean[-tenth:]
        if not (np.isfinite(head).any(axis=0).all() and np.isfinite(tail).any(axis=0).all()):
            continue
        first, last = np.nanmean(head, axis=0), np.nanmean(tail, axis=0)
        for k, term in enumerate(terms):
            rows.append(
                {"run": i, "position": k, "term": term, "first": first[k], "last": last[k], "drift": last[k] - first[k]}
            )
    return pd.DataFrame(rows, columns=["run", "position", "term", "first", "last", "drift"])


def drift_setting(found: Sequence[tuple[int, pd.DataFrame, dict]]) -> dict[str, Any]:
    """The keyword arguments of :func:`rtw.method.teacher.teacher_drift` that replay a task's committed RTW
    runs (:func:`rtw_runs`) with a reward that ignores the weights: ``n_aux`` (K), ``n_steps`` (the
    teacher's transitions per update), ``decisions`` (median iterations per run, one decision each),
    ``level`` (the mean teacher reward) and ``noise`` (its consecutive-difference std over √2, the white
    noise that gives it). ``ValueError`` if the runs' teachers differ in K, ``n_steps`` or ``reward_lag``, or
    hold a decision for more than one iteration (``teacher_drift`` then no longer replays them)."""
    kept = [(p, c.get("teacher", {})) for _, p, c in found if "teacher_reward" in p.columns and len(p) > 1]
    if not kept:
        raise ValueError("no RTW run with a teacher_reward column to take a drift setting from")
    common = {
        "weights K": {len(weight_terms(p)) for p, _ in kept},
        "n_steps": {int(t.get("n_steps", 10)) for _, t in kept},
        "reward_lag": {int(t.get("reward_lag", 1)) for _, t in kept},
    }
    for what, values in common.items():
        if len(values) != 1:
            raise ValueError(f"the runs' teachers differ in {what} ({sorted(values)}): one setting cannot replay them")
    holds = {int(t.get("hold_iterations", 1)) for _, t in kept}
    if holds != {1}:
        raise ValueError(f"the runs' teachers hold each decision for {sorted(holds)} iterations: only 1 is replayed")
    reward = [p["teacher_reward"].to_numpy(float) for p, _ in kept]
    diffs = np.concatenate([np.diff(r) for r in reward])
    return {
        "n_aux": next(iter(common["weights K"])),
        "n_steps": next(iter(common["n_steps"])),
        "decisions": round(float(np.median([len(p) for p, _ in kept]))),
        "level": float(np.nanmean(np.concatenate(reward))),
        "noise": float(np.nanstd(diffs, ddof=1) / np.sqrt(2)),
    }


def teacher_signal(
    root: str | Path, profile: str, tasks: Sequence[str] = ("nav", "offroad"), lags: Iterable[int] = LAGS
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The power analysis of one result set: ``(summary, detail)``.

    ``detail``: :func:`signal_table` of each task (a ``task`` column added). ``summary``: one row per task
    with RTW runs that log the teacher's mean: ``n_runs``, ``K``, ``transitions`` (rewarded per run,
    median), ``updates`` (teacher updates per run, median), ``sigma_e``, ``sigma_r``
    (:func:`reward_noise`), ``r_min`` / ``r_max`` and ``max_abs_z`` over the pooled lags, ``n_tests``
    (pooled) and ``n_tests_position`` / ``n_position_z2`` (per-position tests and those with ``|z| > 2``),
    ``bound`` (the largest pooled bound over the lags) at ``bound_lag``, ``bound_position`` (the largest
    per-position bound), ``needed`` (:func:`transitions_needed` of ``bound`` at ``sigma_r``) and
    ``needed_over_given``."""
    lags = tuple(lags)
    summary, details = [], []
    for task in tasks:
        found = rtw_runs(root, profile, task)
        runs = [p for _, p, _ in found if {*mean_columns(1), "success_rate"} <= set(p.columns)]
        if not runs:
            continue
        detail = signal_table(runs, lags)
        if detail["n"].max() < 3:
            continue
        details.append(detail.assign(task=task))
        pooled = detail[detail["position"] == POOLED]
        per_pos = detail[detail["position"] != POOLED]
        best = pooled.loc[pooled["bound"].idxmax()] if pooled["bound"].notna().any() else None
        bound = float(best["bound"]) if best is not None else float("nan")
        sigma_r = reward_noise(runs)
        given = float(np.median([rewarded_transitions(p, c) for _, p, c in found if p is not None]))
        updates = [p["teacher_n_updates"].max() for p in runs if "teacher_n_updates" in p]
        needed = transitions_needed(bound, sigma_r)
        summary.append(
            {
                "task": task,
                "profile": profile,
                "n_runs": len(runs),
                "K": len(weight_terms(runs[0])),
                "transitions": given,
                "updates": float(np.median(updates)) if updates else float("nan"),
                "n_lag1": int(pooled["n_transitions"].iloc[0]) if len(pooled) else 0,
                "sigma_e": float(pooled["sigma_e"].iloc[0]) if len(pooled) else float("nan"),
                "sigma_r": sigma_r,
                "r_min": float(pooled["r"].min()),
                "r_max": float(pooled["r"].max()),
                "max_abs_z": float(pooled["z"].abs().max()),
                "n_tests": int(pooled["z"].notna().sum()),
                "n_tests_position": int(per_pos["z"].notna().sum()),
                "n_position_z2": int((per_pos["z"].abs() > 2).sum()),
                "bound": bound,
                "bound_lag": int(best["lag"]) if best is not None else 0,
                "bound_position": float(per_pos["bound"].max()),
                "needed": needed,
                "needed_over_given": needed / given if given > 0 else float("nan"),
            }
        )
    empty = pd.DataFrame(columns=["task", *signal_table([], ()).columns])
    detail_all = pd.concat(details, ignore_index=True) if details else empty
    detail_all = detail_all[["task", *[c for c in detail_all.columns if c != "task"]]]
    return pd.DataFrame(summary), detail_all
