"""Every checked claim of the paper, with our number, its confidence interval and a computed verdict.

A verdict (``confirmed``, ``not confirmed``, ``not testable with this data``) follows from the data by
the rule stated beside it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd

from rtw.analysis.results import diff_ci, mean_ci, ratio_ci, wilson_ci
from rtw.report.format import fmt
from rtw.report.paper import (
    METHOD_LABELS,
    PAPER_FIG4,
    PAPER_SPEEDUP,
    PAPER_TABLE2,
    PAPER_TASKS,
    THRESHOLDS,
    our_method,
    task_metrics,
)
from rtw.report.resultset import ResultSet

VERDICTS = ("confirmed", "not confirmed", "not testable with this data")


def _claim(claim: str, paper: str, ours: str, verdict: str, rule: str) -> dict[str, str]:
    assert verdict in VERDICTS, verdict
    return {"claim": claim, "paper": paper, "ours": ours, "verdict": verdict, "rule": rule}


def _row(t2: pd.DataFrame, task: str, method: str, metric: str) -> pd.Series | None:
    r = t2[(t2["task"] == task) & (t2["method"] == method) & (t2["metric"] == metric)]
    return None if r.empty else r.iloc[0]


def _success_ci(rs: ResultSet, task: str, method: str) -> tuple[float, float, float, int]:
    """Mean success (%) over seeds and its 95 % CI (Wilson over episodes when there is one seed)."""
    g = rs.final[(rs.final["task"] == task) & (rs.final["method"] == method)]
    if g.empty:
        return float("nan"), float("nan"), float("nan"), 0
    v = g["success_rate"].to_numpy(float)
    if len(g) == 1:
        lo, hi = wilson_ci(v[0] * g["n_episodes"].iloc[0], g["n_episodes"].iloc[0])
    else:
        lo, hi = mean_ci(v)
    return 100 * v.mean(), 100 * lo, 100 * hi, len(g)


def _table2_claims(rs: ResultSet, t2: pd.DataFrame) -> list[dict[str, str]]:
    out = []
    ci_rule = "paper's mean lies inside our 95 % CI of the mean over seeds (Wilson interval over episodes for 1 seed)"
    for task in PAPER_TASKS:
        for paper in ("er", "rr", "mppi", "rtw"):
            method = our_method(task, paper)
            pm, ps = PAPER_TABLE2[(task, paper)]["success_rate"]
            claim = f"Table II {task}: {METHOD_LABELS[method]} success rate"
            m, lo, hi, n = _success_ci(rs, task, method)
            if n == 0:
                out.append(
                    _claim(claim, f"{pm:.2f} ± {ps:.2f} %", f"no {task}/{method} results yet", VERDICTS[2], ci_rule)
                )
                continue
            ours = f"{m:.2f} % [{fmt(lo)}, {fmt(hi)}] ({n} seed{'s' if n > 1 else ''})"
            v = VERDICTS[2] if not np.isfinite(lo) else VERDICTS[0] if lo <= pm <= hi else VERDICTS[1]
            out.append(_claim(claim, f"{pm:.2f} ± {ps:.2f} %", ours, v, ci_rule))
        # ranking: RTW best on every metric
        rule = "RTW's mean is the best of ER/RR/MPPI/RTW and its 95 % CI of the mean does not overlap the runner-up's"
        for metric, header, _, better in task_metrics(task):
            claim = f"Table II {task}: RTW best in {header}"
            paper_best = max if better == "up" else min
            pvals = {m: PAPER_TABLE2[(task, m)][metric][0] for m in ("er", "rr", "mppi", "rtw")}
            pb = paper_best(pvals, key=pvals.get)
            paper_txt = f"RTW {pvals['rtw']:g}; paper's best: {METHOD_LABELS[our_method(task, pb)]} {pvals[pb]:g}"
            rows = {m: _row(t2, task, m, metric) for m in (our_method(task, p) for p in ("er", "rr", "mppi", "rtw"))}
            rows = {m: r for m, r in rows.items() if r is not None and np.isfinite(r["mean"])}
            if "rtw" not in rows or len(rows) < 2:
                out.append(_claim(claim, paper_txt, f"no {task} results for RTW and a baseline yet", VERDICTS[2], rule))
                continue
            sign = 1 if better == "up" else -1
            ranked = sorted(rows, key=lambda m: -sign * rows[m]["mean"])
            best, runner = ranked[0], ranked[1] if ranked[0] == "rtw" else ranked[0]
            r, o = rows["rtw"], rows[runner]
            ours = (
                f"RTW {r['mean']:.2f} [{fmt(r['mean_ci_low'])}, {fmt(r['mean_ci_high'])}] vs "
                f"{METHOD_LABELS[runner]} {o['mean']:.2f} [{fmt(o['mean_ci_low'])}, {fmt(o['mean_ci_high'])}]"
            )
            if best != "rtw":
                v = VERDICTS[1]
            elif not (np.isfinite(r["mean_ci_low"]) and np.isfinite(o["mean_ci_low"])):
                # a single-seed runner-up (MPPI): compare with RTW's CI only
                lim = r["mean_ci_low"] if sign > 0 else r["mean_ci_high"]
                sep = np.isfinite(lim) and (lim > o["mean"] if sign > 0 else lim < o["mean"])
                v = VERDICTS[0] if sep else VERDICTS[1]
            else:
                sep = r["mean_ci_low"] > o["mean_ci_high"] if sign > 0 else r["mean_ci_high"] < o["mean_ci_low"]
                v = VERDICTS[0] if sep else VERDICTS[1]
            out.append(_claim(claim, paper_txt, ours, v, rule))
    # headline numbers of the abstract: +2.35 points nav, +122.62 % off-road, RTW vs ER
    for task, paper_txt, relative in (
        ("nav", "RTW +2.35 points of success over ER", False),
        ("offroad", "RTW +122.62 % success over ER (relative)", True),
    ):
        claim = f"Abstract: RTW improves {task} success over ER"
        rule = (
            "RTW - ER success with a 95 % Welch-t CI over seeds (RTW/ER - 1: Fieller's CI from Welch's test); "
            "confirmed if the CI is > 0"
        )
        a = rs.final[(rs.final["task"] == task) & (rs.final["method"] == "rtw")]["success_rate"].to_numpy(float)
        b = rs.final[(rs.final["task"] == task) & (rs.final["method"] == "er")]["success_rate"].to_numpy(float)
        if a.size == 0 or b.size == 0:
            out.append(_claim(claim, paper_txt, f"no {task} RTW and ER results yet", VERDICTS[2], rule))
            continue
        if min(a.size, b.size) < 2:  # a learner's one seed is no exact value: its seed-to-seed spread is unknown
            ours = f"RTW {a.size} seed(s), ER {b.size}: two of each needed"
            out.append(_claim(claim, paper_txt, ours, VERDICTS[2], rule))
            continue
        if relative:
            point, lo, hi = ratio_ci(a, b)
            point, lo, hi = point - 1, lo - 1, hi - 1
            ours = f"{100 * point:+.1f} % " + _interval(lo, hi, lambda x: f"{100 * x:+.1f}")
        else:
            point, lo, hi = diff_ci(a, b)
            ours = f"{100 * point:+.2f} points [{100 * lo:+.2f}, {100 * hi:+.2f}]"
        v = VERDICTS[2] if np.isnan(lo) else VERDICTS[0] if lo > 0 else VERDICTS[1]
        out.append(_claim(claim, paper_txt, ours, v, rule))
    return out


def _speed_claims(hits: pd.DataFrame) -> list[dict[str, str]]:
    out = []
    for task, (kind, paper_value) in PAPER_SPEEDUP.items():
        thr = THRESHOLDS[task]
        if kind == "fraction":
            claim = f"Fig. 3 {task}: RTW reaches {100 * thr:.0f} % success {100 * paper_value:.0f} % faster than ER"
            paper_txt = f"{100 * paper_value:.0f} % fewer steps than ER"
        else:
            claim = f"Fig. 3 {task}: RTW reaches the threshold ({100 * thr:.0f} %) {paper_value:g}x faster than ER"
            paper_txt = f"{paper_value:g}x fewer steps than ER"
        rule = (
            "steps to threshold per seed, ER's seeds that never reached it counted at their budget (a lower bound, "
            "so the ratio and its CI's lower end are too; the upper end then bounds nothing), ER/RTW ratio of the "
            "means with a 95 % Fieller CI (Welch's test); confirmed if every RTW seed reached it and the CI's lower "
            "end is above 1 (the paper's magnitude is shown beside, not tested)"
        )
        h = hits[hits["task"] == task] if len(hits) else hits
        r = h[h["method"] == "rtw"] if len(h) else h
        e = h[h["method"] == "er"] if len(h) else h
        if r.empty or e.empty:
            out.append(_claim(claim, paper_txt, f"no {task} learning curves for RTW and ER yet", VERDICTS[2], rule))
            continue
        rs_, es_ = r["steps"].to_numpy(float), e["steps"].to_numpy(float)
        n_r, n_e = int(np.isfinite(rs_).sum()), int(np.isfinite(es_).sum())
        reach = f"RTW {n_r}/{rs_.size}, ER {n_e}/{es_.size} seeds reached"
        if n_r < rs_.size:  # an unfinished RTW seed's steps are unknown: no lower bound on the speed-up
            out.append(
                _claim(claim, paper_txt, f"RTW did not reach the threshold on every seed ({reach})", VERDICTS[1], rule)
            )
            continue
        censored = np.where(np.isfinite(es_), es_, e["max_steps"].to_numpy(float))
        ratio, lo, hi = ratio_ci(censored, rs_)  # ER steps / RTW steps: > 1 means RTW is faster
        if n_e < es_.size:
            reach += "; ER's others counted at their budget"
        if kind == "fraction":
            ours = f"{100 * (1 - 1 / ratio):.0f} % fewer steps {_interval(lo, hi, _pct_faster)} ({reach})"
        else:
            ours = f"{ratio:.2f}x {_interval(lo, hi, fmt)} ({reach})"
        v = VERDICTS[2] if np.isnan(lo) else VERDICTS[0] if lo > 1 else VERDICTS[1]
        out.append(_claim(claim, paper_txt, ours, v, rule))
    # "RR fails to reach this threshold" (nav)
    claim = "Fig. 3 nav: RR fails to reach 80 % success"
    rule = "no RR seed reaches the threshold on the held-out curve"
    h = hits[(hits["task"] == "nav") & (hits["method"] == "rr")] if len(hits) else hits
    if h.empty:
        out.append(_claim(claim, "RR never reaches 80 %", "no nav learning curves for RR yet", VERDICTS[2], rule))
    else:
        n_ok = int(np.isfinite(h["steps"].to_numpy(float)).sum())
        v = VERDICTS[0] if n_ok == 0 else VERDICTS[1]
        out.append(_claim(claim, "RR never reaches 80 %", f"{n_ok}/{len(h)} RR seeds reached it", v, rule))
    return out


def _interval(lo: float, hi: float, show: Callable[[float], str]) -> str:
    """``[lo, hi]`` as ``show`` writes them, or ``[unbounded]`` where a ratio's denominator is not told from 0."""
    return "[unbounded]" if np.isinf(lo) or np.isinf(hi) else f"[{show(lo)}, {show(hi)}]"


def _pct_faster(ratio: float) -> str:
    return "–" if not np.isfinite(ratio) else f"{100 * (1 - 1 / ratio):.0f} %"


def weight_phases(prog: pd.DataFrame, column: str) -> pd.DataFrame:
    """Per seed: mean of ``column`` in the early (first 25 % of steps), middle and late (last 25 %)
    phases of its run, and the late-minus-early and middle-minus-ends changes."""
    rows = []
    for seed, run in prog.dropna(subset=[column]).groupby("seed"):
        frac = run["timesteps"].to_numpy(float) / run["timesteps"].max()
        w = run[column].to_numpy(float)
        early, mid, late = w[frac <= 0.25], w[(frac > 0.25) & (frac <= 0.75)], w[frac > 0.75]
        if min(early.size, mid.size, late.size) == 0:
            continue
        e, m, lt = early.mean(), mid.mean(), late.mean()
        rows.append(
            {"seed": seed, "early": e, "middle": m, "late": lt, "late_minus_early": lt - e, "hump": min(m - e, m - lt)}
        )
    return pd.DataFrame(rows, columns=["seed", "early", "middle", "late", "late_minus_early", "hump"])


def _weight_claims(rs: ResultSet) -> list[dict[str, str]]:
    out = []
    prog = rs.progress
    prog = prog[(prog["task"] == "offroad") & (prog["method"] == "rtw")] if len(prog) else prog
    specs: list[tuple[str, str, str, Callable[[float], bool]]] = [
        ("progress", "late_minus_early", "late-phase mean minus early-phase mean < 0", lambda hi: hi < 0),
        ("tilt", "hump", "middle phase above both early and late (min of the two gaps) > 0", lambda lo: lo > 0),
        ("speed", "late_minus_early", "late-phase mean minus early-phase mean > 0", lambda lo: lo > 0),
        ("stall", "late_minus_early", "late-phase mean minus early-phase mean > 0", lambda lo: lo > 0),
    ]
    for name, stat, rule_txt, test in specs:
        claim = f"Fig. 4 offroad: {name} weight pattern"
        rule = f"per seed, phases = first 25 % / middle / last 25 % of steps; {rule_txt} with its 95 % CI over seeds"
        col = f"w_{name}"
        if prog.empty or col not in prog:
            out.append(_claim(claim, PAPER_FIG4[name], "no offroad RTW results yet", VERDICTS[2], rule))
            continue
        ph = weight_phases(prog, col)
        if len(ph) < 2:
            out.append(_claim(claim, PAPER_FIG4[name], f"{len(ph)} usable seed(s); need 2", VERDICTS[2], rule))
            continue
        vals = ph[stat].to_numpy(float)
        lo, hi = mean_ci(vals)
        ours = (
            f"{ph['early'].mean():.2f} -> {ph['middle'].mean():.2f} -> {ph['late'].mean():.2f} (early/middle/late); "
            f"{stat} {vals.mean():+.3f} [{lo:+.3f}, {hi:+.3f}]"
        )
        ok = test(hi) if name == "progress" else test(lo)
        out.append(_claim(claim, PAPER_FIG4[name], ours, VERDICTS[0] if ok else VERDICTS[1], rule))
    claim = "Fig. 4 offroad: speed and stall weights move together"
    rule = "Pearson correlation of w_speed and w_stall over iterations, per seed; confirmed if its 95 % CI is > 0"
    if prog.empty or not {"w_speed", "w_stall"} <= set(prog.columns):
        out.append(_claim(claim, "remarkably similar trajectories", "no offroad RTW results yet", VERDICTS[2], rule))
    else:
        cors = [
            float(np.corrcoef(g["w_speed"], g["w_stall"])[0, 1])
            for _, g in prog.dropna(subset=["w_speed", "w_stall"]).groupby("seed")
            if len(g) > 2
        ]
        cors = [c for c in cors if np.isfinite(c)]
        if len(cors) < 2:
            out.append(
                _claim(claim, "remarkably similar trajectories", f"{len(cors)} usable seed(s)", VERDICTS[2], rule)
            )
        else:
            lo, hi = mean_ci(cors)
            ours = f"r = {np.mean(cors):+.2f} [{lo:+.2f}, {hi:+.2f}] ({len(cors)} seeds)"
            out.append(
                _claim(claim, "remarkably similar trajectories", ours, VERDICTS[0] if lo > 0 else VERDICTS[1], rule)
            )
    return out


def claims(rs: ResultSet, t2: pd.DataFrame, hits: pd.DataFrame) -> pd.DataFrame:
    """Every checked claim of the paper: ``claim, paper, ours, verdict, rule`` (verdicts from the data)."""
    return smoke_verdicts(rs, pd.DataFrame(_table2_claims(rs, t2) + _speed_claims(hits) + _weight_claims(rs)))


def smoke_verdicts(rs: ResultSet, df: pd.DataFrame) -> pd.DataFrame:
    """``df`` of claims with the profile column; on smoke data every verdict is "not testable"."""
    if rs.is_smoke and len(df):
        # smoke runs last seconds: a verdict from them would be noise dressed as a finding
        df["verdict"] = VERDICTS[2]
        df["rule"] = "smoke data: seconds-long runs test the pipeline, not the method (rule not applied)"
    if "profile" not in df:
        df.insert(0, "profile", rs.profile)
    return df


def proxy_claims(t3: pd.DataFrame) -> list[dict[str, str]]:
    """The Table III claim, from the proxy table (:func:`rtw.report.tables.table3`)."""
    rule = "RTW has more successes than ER and RR on the proxy trials (a simulation proxy, not the robot)"
    got = t3.set_index("method")
    if not {"rtw", "er", "rr"} <= set(got.index) or (got.loc[["rtw", "er", "rr"], "n_trials"] == 0).any():
        return [
            _claim(
                "Table III: RTW succeeds most often (physical)",
                "RTW 5/5, ER 2/5, RR 1/5",
                "no proxy results yet",
                VERDICTS[2],
                rule,
            )
        ]
    s = {m: int(got.loc[m, "successes"]) for m in ("rtw", "er", "rr")}
    n = {m: int(got.loc[m, "n_trials"]) for m in ("rtw", "er", "rr")}
    ours = ", ".join(f"{METHOD_LABELS[m]} {s[m]}/{n[m]}" for m in s)
    ok = s["rtw"] / n["rtw"] > max(s["er"] / n["er"], s["rr"] / n["rr"])
    return [
        _claim(
            "Table III: RTW succeeds most often (proxy)",
            "RTW 5/5, ER 2/5, RR 1/5",
            ours,
            VERDICTS[0] if ok else VERDICTS[1],
            rule,
        )
    ]
