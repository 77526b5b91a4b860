"""The paper's tables from a result set: settings, results, proxy, thresholds, ablations, compute.

Table I (settings), Table II (results), the Table III proxy, steps to the success threshold, the
teacher ablations and the measured compute cost.

Each ``<table>(...)`` returns the tidy numbers (written as CSV), each ``<table>_display(...)`` the
table as shown (Markdown, LaTeX).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from rtw import envs
from rtw.analysis import results
from rtw.analysis.results import diff_ci, mean_ci
from rtw.evaluation.protocol import summarize
from rtw.report.format import fmt, fmt_pm, pct_ci
from rtw.report.paper import (
    METHOD_LABELS,
    METHOD_ORDER,
    PAPER_TABLE1,
    PAPER_TABLE2,
    PAPER_TABLE3,
    PAPER_TASKS,
    TABLE1_LABELS,
    TASK_LABELS,
    THRESHOLDS,
    our_method,
    paper_method,
    task_metrics,
)
from rtw.report.resultset import ResultSet


def config_values(cfg: Any) -> dict[str, Any]:
    """The Table I fields of a :class:`rtw.runs.config.RunConfig`."""
    k = envs.reward_spec(cfg.task).n_aux
    s, t = cfg.student, cfg.teacher
    return {
        "teacher.learning_rate": t.learning_rate,
        "teacher.n_epochs": t.n_epochs,
        "teacher.state_size": t.history * (2 * k + 1),
        "teacher.action_size": k,
        "teacher.n_steps": t.n_steps,
        "student.learning_rate": s.learning_rate,
        "student.n_epochs": s.n_epochs,
        "student.batch_size": s.batch_size,
        "student.n_steps": s.n_steps,
        "student.net_arch (policy)": list(s.net_arch),
        "student.net_arch (value)": list(s.net_arch),
        "student.n_envs": s.n_envs,
    }


def _profile_values(profile: str | Path, task: str) -> tuple[dict[str, Any] | None, str]:
    from rtw.sweep import profiles  # not at the top: the report reads profiles only for these tables

    try:
        cfg = profiles.load_profile(profile).run_config(task, "rtw", 0)
    except ValueError as exc:
        return None, f"profile {profile!r}: {exc}"
    return config_values(cfg), ""


def _matches(a: Any, b: Any) -> bool:
    if isinstance(a, list) or isinstance(b, list):
        return list(a or []) == list(b or [])
    try:
        return bool(np.isclose(float(a), float(b), rtol=1e-9))
    except (TypeError, ValueError):
        return a == b


def table1(data_profile: str | None = None, paper_profile: str | Path = "paper") -> tuple[pd.DataFrame, list[str]]:
    """Table I: ``task, field, parameter, paper, paper_profile, matches`` (+ ``<data_profile>_profile``).

    :param data_profile: also list the settings of this profile (the one the shown data came from).
    :param paper_profile: the profile meant to hold Table I (name or ``.toml`` path).
    :return: the tidy table and notes on what could not be read.
    """
    rows, notes = [], []
    for task in PAPER_TASKS:
        ours, note = _profile_values(paper_profile, task)
        if note:
            notes.append(f"{task}: {note}")
        data_vals, data_note = _profile_values(data_profile, task) if data_profile else (None, "")
        for key, paper_value in PAPER_TABLE1[task].items():
            row = {
                "task": task,
                "field": key,
                "parameter": TABLE1_LABELS[key],
                "paper": paper_value,
                "paper_profile": None if ours is None else ours[key],
                "matches": None if ours is None else _matches(ours[key], paper_value),
            }
            if data_profile:
                row[f"{data_profile}_profile"] = None if data_vals is None else data_vals[key]
            rows.append(row)
    return pd.DataFrame(rows), notes


def table1_display(t1: pd.DataFrame, data_profile: str | None) -> pd.DataFrame:
    def cell(v: Any) -> str:
        if v is None or (isinstance(v, float) and not np.isfinite(v)):
            return "n/a"
        return str(list(v)) if isinstance(v, (list, tuple)) else f"{v:g}" if isinstance(v, float) else str(v)

    out = []
    for key in PAPER_TABLE1["nav"]:
        row = {"Parameter": TABLE1_LABELS[key]}
        for task, name in (("nav", "Navigation"), ("offroad", "Mobility")):
            r = t1[(t1["task"] == task) & (t1["field"] == key)].iloc[0]
            mark = "" if r["matches"] is None else " ✓" if r["matches"] else " ✗"
            row[f"{name}: paper"] = cell(r["paper"])
            row[f"{name}: paper profile"] = cell(r["paper_profile"]) + mark
            if data_profile:
                row[f"{name}: {data_profile}"] = cell(r[f"{data_profile}_profile"])
        out.append(row)
    return pd.DataFrame(out)


def table2(rs: ResultSet) -> pd.DataFrame:
    """Table II, tidy: one row per task x method x metric with seed statistics in display units.

    Columns: ``profile, task, method, metric, scale, n_seeds, mean, std, iqm, ci_low, ci_high`` (the
    IQM's 95 % bootstrap CI, :func:`rtw.analysis.results.aggregate`), ``mean_ci_low, mean_ci_high`` (CI of the
    mean) and ``paper_mean, paper_std``. ``mean``/``std`` etc. are the raw statistic times ``scale``.
    """
    rows = []
    for task in rs.tasks:
        metrics = task_metrics(task)
        fin = rs.final[rs.final["task"] == task]
        if fin.empty:
            continue
        agg = results.aggregate(fin, [m for m, *_ in metrics])
        for _, a in agg.iterrows():
            g = fin[fin["method"] == a["method"]]
            for metric, _, scale, _ in metrics:
                if f"{metric}_mean" not in a:
                    continue
                lo, hi = mean_ci(g[metric].to_numpy(float))
                paper = PAPER_TABLE2.get((task, paper_method(task, a["method"])), {}).get(metric, (np.nan, np.nan))
                rows.append(
                    {
                        "profile": rs.profile,
                        "task": task,
                        "method": a["method"],
                        "metric": metric,
                        "scale": scale,
                        "n_seeds": int(a["n_seeds"]),
                        "mean": a[f"{metric}_mean"] * scale,
                        "std": a[f"{metric}_std"] * scale,
                        "iqm": a[f"{metric}_iqm"] * scale,
                        "ci_low": a[f"{metric}_ci_low"] * scale,
                        "ci_high": a[f"{metric}_ci_high"] * scale,
                        "mean_ci_low": lo * scale,
                        "mean_ci_high": hi * scale,
                        "paper_mean": paper[0],
                        "paper_std": paper[1],
                    }
                )
    cols = ["profile", "task", "method", "metric", "scale", "n_seeds", "mean", "std", "iqm", "ci_low", "ci_high"]
    return pd.DataFrame(rows, columns=[*cols, "mean_ci_low", "mean_ci_high", "paper_mean", "paper_std"])


def table2_display(t2: pd.DataFrame, rs: ResultSet) -> tuple[list[tuple[str, pd.DataFrame]], str]:
    """One display table per task (paper tasks always, with "no data" rows) and a note on what is missing."""
    tables, missing = [], []
    for task in (*PAPER_TASKS, *[t for t in rs.tasks if t not in PAPER_TASKS]):
        sub = t2[t2["task"] == task]
        methods = [m for m in METHOD_ORDER if m in set(sub["method"])]
        if task in PAPER_TASKS:
            paper_rows = {our_method(task, m) for m in ("er", "rr", "mppi", "rtw")}
            methods = [m for m in METHOD_ORDER if m in methods or m in paper_rows]
        if sub.empty:
            missing.append(f"no {task} results yet")
        rows = []
        for method in methods:
            row = {"Method": METHOD_LABELS.get(method, method), "Seeds": 0}
            for metric, header, _, better in task_metrics(task):
                arrow = "↑" if better == "up" else "↓"
                r = sub[(sub["method"] == method) & (sub["metric"] == metric)]
                paper = PAPER_TABLE2.get((task, paper_method(task, method)), {}).get(metric)
                if len(r):
                    row["Seeds"] = int(r.iloc[0]["n_seeds"])
                    row[f"{header} {arrow} ours"] = fmt_pm(r.iloc[0]["mean"], r.iloc[0]["std"])
                else:
                    row[f"{header} {arrow} ours"] = "no data"
                if task in PAPER_TASKS:
                    row[f"{header} {arrow} paper"] = "–" if paper is None else fmt_pm(*paper)
            rows.append(row)
        tables.append((TASK_LABELS.get(task, task), pd.DataFrame(rows)))
    return tables, "".join(f"- **{m}**\n" for m in missing)


def table3(rs: ResultSet) -> pd.DataFrame:
    """Table III: the off-road proxy trials pooled over seeds per method, next to the paper's robot."""
    eps = results.episode_table(rs.root, rs.profile) if len(rs.proxy) else pd.DataFrame(columns=["task", "method"])
    eps = eps[eps["task"] == "offroad_proxy"]
    rows = []
    for method in ("rtw", "er", "rr", *sorted(set(eps["method"]) - {"rtw", "er", "rr"})):
        g = eps[eps["method"] == method]
        paper = PAPER_TABLE3.get(method, {})
        row: dict[str, Any] = {"profile": rs.profile, "method": method, "n_trials": len(g)}
        if len(g):
            s = summarize("offroad", g.to_dict("records"))
            ok = g["success"].to_numpy(float) > 0.5
            t_ok = g.loc[ok, "time_s"].to_numpy(float) if "time_s" in g else np.array([])
            row.update(
                successes=int(ok.sum()),
                time_s_mean=s["time_s"],
                time_s_std=float(np.std(t_ok, ddof=1)) if t_ok.size > 1 else float("nan"),
                abs_roll_deg_mean=s.get("abs_roll_deg", float("nan")),
                abs_roll_deg_std=math.sqrt(s["abs_roll_deg_var"])
                if np.isfinite(s.get("abs_roll_deg_var", np.nan))
                else float("nan"),
                abs_pitch_deg_mean=s.get("abs_pitch_deg", float("nan")),
                abs_pitch_deg_std=math.sqrt(s["abs_pitch_deg_var"])
                if np.isfinite(s.get("abs_pitch_deg_var", np.nan))
                else float("nan"),
            )
        for key in ("successes", "time_s", "abs_roll_deg", "abs_pitch_deg"):
            v = paper.get(key, (np.nan, np.nan))
            row[f"paper_{key}"] = f"{v[0]:g}/{v[1]:g}" if key == "successes" and paper else v[0]
            if key != "successes":
                row[f"paper_{key}_std"] = v[1]
        rows.append(row)
    return pd.DataFrame(rows)


def table3_display(t3: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for _, r in t3.iterrows():
        has = r["n_trials"] > 0
        rows.append(
            {
                "Method": METHOD_LABELS.get(r["method"], r["method"]),
                "Success proxy (sim)": f"{int(r['successes'])}/{int(r['n_trials'])}" if has else "no data",
                "Success paper (robot)": r["paper_successes"] if isinstance(r["paper_successes"], str) else "–",
                "Time proxy (s)": fmt_pm(r.get("time_s_mean", np.nan), r.get("time_s_std", np.nan)) if has else "–",
                "Time paper (s)": fmt_pm(r["paper_time_s"], r["paper_time_s_std"]),
                "Roll proxy (deg)": fmt_pm(r.get("abs_roll_deg_mean", np.nan), r.get("abs_roll_deg_std", np.nan))
                if has
                else "–",
                "Roll paper (deg)": fmt_pm(r["paper_abs_roll_deg"], r["paper_abs_roll_deg_std"]),
                "Pitch proxy (deg)": fmt_pm(r.get("abs_pitch_deg_mean", np.nan), r.get("abs_pitch_deg_std", np.nan))
                if has
                else "–",
                "Pitch paper (deg)": fmt_pm(r["paper_abs_pitch_deg"], r["paper_abs_pitch_deg_std"]),
            }
        )
    return pd.DataFrame(rows)


ABLATION_DIR = Path(__file__).resolve().parent.parent / "profiles" / "ablations"


def ablation_table(data_dir: str | Path, base: str) -> pd.DataFrame:
    """Final success of every teacher ablation in ``data_dir`` (profiles of ``rtw/profiles/ablations``),
    beside the base profile's RTW, ER and w = 0.5 on the same seeds: one row per ablation and reference.

    Columns: ``variant``, ``profile``, ``change`` (the setting it changes), ``task``, ``method``,
    ``n_seeds``, ``seeds``, ``success_mean``, ``ci_low``, ``ci_high`` (fractions) and
    ``diff_vs_rtw`` with its 95 % Welch-t CI (this variant minus the base RTW on the seeds both have).
    """
    from rtw.sweep import profiles  # not at the top: the report reads profiles only for these tables

    root = Path(data_dir)
    base_final = results.final_table(root, base) if (root / base).exists() else pd.DataFrame()
    ref = profiles.load_profile(base) if base in profiles.PROFILES else None

    def base_runs(task: str, method: str, seeds: Sequence[int]) -> pd.DataFrame:
        if base_final.empty:
            return pd.DataFrame(columns=["seed", "success_rate"])
        g = base_final[(base_final["task"] == task) & (base_final["method"] == method)]
        return g[g["seed"].isin(seeds)].sort_values("seed")

    def row(
        variant: str,
        profile: str,
        change: str,
        task: str,
        method: str,
        g: pd.DataFrame,
        diff: Sequence[float] | None = None,
    ) -> dict:
        x = g["success_rate"].to_numpy(float)
        lo, hi = mean_ci(x)
        d = diff if diff is not None else (float("nan"),) * 3
        return {
            "variant": variant,
            "profile": profile,
            "change": change,
            "task": task,
            "method": method,
            "n_seeds": len(x),
            "seeds": " ".join(map(str, g["seed"])),
            "success_mean": float(x.mean()) if len(x) else float("nan"),
            "ci_low": lo,
            "ci_high": hi,
            "diff_vs_rtw": d[0],
            "diff_ci_low": d[1],
            "diff_ci_high": d[2],
        }

    rows, seeds_of_task = [], {}
    for path in sorted(ABLATION_DIR.glob("*.toml")):
        prof = profiles.load_profile(path)  # its results: data/ablations/<name>
        exists = (root / prof.result_set).exists()
        final = results.final_table(root, prof.result_set) if exists else pd.DataFrame()
        if final.empty:
            continue
        for (task, method), g in final.groupby(["task", "method"]):
            g = g.sort_values("seed")
            seeds = g["seed"].tolist()
            cfg = prof.run_config(task, method, 0)
            ref_cfg = ref.run_config(task, method, 0) if ref is not None else cfg
            if (cfg.student, cfg.total_timesteps, cfg.env) != (ref_cfg.student, ref_cfg.total_timesteps, ref_cfg.env):
                continue  # an ablation of another base profile (offroad_paper's): not beside this one's RTW
            seeds_of_task.setdefault(task, set()).update(seeds)
            mine, theirs = vars(cfg.teacher), vars(ref_cfg.teacher)
            change = ", ".join(f"{k} = {v}" for k, v in mine.items() if v != theirs[k])
            twins = base_runs(task, method, seeds)
            same = g[g["seed"].isin(twins["seed"])]["success_rate"].to_numpy(float)  # the seeds both sides have
            diff = diff_ci(same, twins["success_rate"].to_numpy(float)) if len(twins) else None
            rows.append(row(path.stem, prof.result_set, change, task, method, g, diff))
    if not rows:
        return pd.DataFrame()
    refs = [
        row(f"{base}: {method}", base, "(reference)", task, method, g)
        for task, seeds in seeds_of_task.items()
        for method in ("rtw", "er", "half")
        if len(g := base_runs(task, method, sorted(seeds)))
    ]
    return pd.DataFrame(refs + rows)


def ablation_display(ab: pd.DataFrame) -> pd.DataFrame:
    pct = lambda v: fmt(100 * v, 1)  # noqa: E731
    return pd.DataFrame(
        {
            "Variant": ab["variant"],
            "Change from the base profile": ab["change"],
            "Task": ab["task"],
            "Seeds": ab["seeds"],
            "Success % (mean [95 % CI])": pct_ci(ab),
            "Minus base RTW, points [95 % CI]": [
                "" if not np.isfinite(d) else f"{pct(d)} [{pct(lo)}, {pct(hi)}]"
                for d, lo, hi in zip(ab["diff_vs_rtw"], ab["diff_ci_low"], ab["diff_ci_high"], strict=True)
            ],
        }
    )


def threshold_hits(rs: ResultSet) -> pd.DataFrame:
    """Per run: first training step at which held-out success reaches :data:`THRESHOLDS` of its task,
    and the run's last step (``max_steps``, the censoring point when it never does)."""
    frames = []
    prog = rs.progress
    if prog.empty or "eval_success_rate" not in prog:
        return pd.DataFrame(columns=["task", "method", "seed", "threshold", "steps", "max_steps"])
    for task in rs.tasks:
        p = prog[prog["task"] == task]
        if p.empty or p["eval_success_rate"].notna().sum() == 0:
            continue
        hits = results.steps_to_threshold(p, THRESHOLDS.get(task, 0.5))
        last = p.groupby(["task", "method", "seed"])["timesteps"].max().rename("max_steps").reset_index()
        frames.append(hits.merge(last, on=["task", "method", "seed"]))
    if not frames:
        return pd.DataFrame(columns=["task", "method", "seed", "threshold", "steps", "max_steps"])
    return pd.concat(frames, ignore_index=True)


def threshold_table(rs: ResultSet, hits: pd.DataFrame) -> pd.DataFrame:
    """:func:`rtw.analysis.results.threshold_summary` of ``hits`` with the profile."""
    if hits.empty:
        cols = ["task", "method", "threshold", "n_reached", "n_seeds", "steps_mean", "steps_ci_low", "steps_ci_high"]
        return pd.DataFrame(columns=["profile", *cols])
    t = results.threshold_summary(hits)
    t.insert(0, "profile", rs.profile)
    return t


def compute_table(data_dir: str | Path = "data") -> pd.DataFrame:
    """Measured cost of the training runs of every result set in ``data_dir``: per profile and task, the
    number of runs, the median and range of wall-clock minutes per run (from the last ``progress.csv``
    row; training plus periodic evaluation, two runs at a time on this machine), the median CPU minutes
    where recorded, and the sum of wall-clock hours."""
    prog = results.progress_table(data_dir)
    if prog.empty or "wall_s" not in prog:
        return pd.DataFrame()
    last = prog.groupby(["profile", "task", "method", "seed"], sort=False).tail(1)
    rows = []
    for (profile, task), g in last.groupby(["profile", "task"], sort=True):
        wall = g["wall_s"].to_numpy(float) / 60
        cpu = g["cpu_s"].dropna().to_numpy(float) / 60 if "cpu_s" in g else np.array([])
        rows.append(
            {
                "profile": profile,
                "task": task,
                "runs": len(g),
                "steps_per_run": int(g["timesteps"].median()),
                "wall_min_median": float(np.median(wall)),
                "wall_min_low": float(wall.min()),
                "wall_min_high": float(wall.max()),
                "cpu_min_median": float(np.median(cpu)) if cpu.size else float("nan"),
                "wall_h_total": float(wall.sum() / 60),
            }
        )
    return pd.DataFrame(rows)


def compute_display(ct: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "Profile": ct["profile"],
            "Task": ct["task"],
            "Runs": ct["runs"],
            "Steps per run": [f"{s:,}" for s in ct["steps_per_run"]],
            "Wall min per run (median [min, max])": [
                f"{m:.1f} [{lo:.1f}, {hi:.1f}]"
                for m, lo, hi in zip(ct["wall_min_median"], ct["wall_min_low"], ct["wall_min_high"], strict=True)
            ],
            "CPU min per run (median)": [fmt(c, 1) for c in ct["cpu_min_median"]],
            "Wall h, all runs": [f"{h:.1f}" for h in ct["wall_h_total"]],
        }
    )
