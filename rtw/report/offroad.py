"""The off-road task's own tables: its calibration against baselines that do not learn (docs/decisions.md,
"The rock-field terrain"), and beside the current set the other two off-road tasks: the task as the paper
specifies it (``data/offroad_paper``, calibration and Table II) and the first task (``hills_v1``,
``data/offroad_v1``, Table II)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from rtw.analysis.calibration import RUN_MINUTES_MAX, last_two_fifths, offroad_calibration
from rtw.analysis.results import (
    episode_table,
    final_table,
    mean_ci,
    paired_by_instance,
    progress_table,
    run_folders,
)
from rtw.report import tables
from rtw.report.format import fmt, fmt_interval, write_table
from rtw.report.resultset import bootstrap_footer, folders_label, load, proxy_friction_note

V1_PROFILE = "offroad_v1"
PAPER_PROFILE = "offroad_paper"
ROCKS_SECTION = "The rock-field terrain"
PAPER_SECTION = "Off-road as the paper specifies it"
PAPER_RUN_MINUTES_MAX = 45.0
"""The off-road issue's target for one ``offroad_paper`` run (minutes on one core)."""

BASELINES = ("heuristic", "mppi")
"""Evaluated once (no seeds to match): a learner is paired with them over all of its own seeds."""
PAIRS = [
    ("rtw", "er"),
    ("rr", "er"),
    ("rtw", "rr"),
    ("rtw", "half"),
    ("half", "er"),
    ("schedule", "er"),
    ("primary_only", "er"),
    ("er", "heuristic"),
    ("rtw", "heuristic"),
    ("rr", "heuristic"),
    ("mppi", "er"),
]
"""The comparisons of :func:`paired_table`, each ``a`` minus ``b``; those whose runs exist are shown."""
EDGE_ITERATIONS = 20
""":func:`seeds_table` compares RTW's mean weights over a run's first and last this many iterations."""
FIRST_SEEDS, MORE_SEEDS = 5, 10
"""The off-road issue's rule: ER and RTW × 5 seeds first, 10 each if their CIs over seeds then overlap."""
NAMES = {
    "er": "ER",
    "rtw": "RTW",
    "rr": "RR",
    "half": "w = 0.5",
    "primary_only": "primary only",
    "schedule": "schedule",
    "heuristic": "heuristic",
    "mppi": "MPPI",
}


def calibration_display(cal: dict) -> pd.DataFrame:
    """One row per calibration target: what it is, our figure, the target, met or not."""

    def pct(x: float | None) -> str:
        return "no data" if x is None else f"{100 * x:.1f} %"

    conv = cal.get("er_convergence", {})
    margin_ci = cal.get("er_minus_heuristic_ci95", [None, None])
    conv_ci = conv.get("difference_ci95", [None, None])
    speed = cal.get("heuristic_speed_mps")
    rows = [
        (
            "Straight at goal, best fixed speed" + (f" ({speed:g} m/s)" if speed else ""),
            pct(cal.get("heuristic_success")),
            "heuristic",
        ),
        ("Privileged MPPI (whole heightfield, identified model)", pct(cal.get("mppi_success")), "mppi"),
        (
            f"ER minus the heuristic, paired by terrain ({cal.get('er_seeds', 0)} seeds)",
            "no data"
            if cal.get("er_minus_heuristic") is None
            else f"{100 * cal['er_minus_heuristic']:+.1f} points "
            f"[{100 * margin_ci[0]:+.1f}, {100 * margin_ci[1]:+.1f}]",
            "er_margin",
        ),
        (
            f"ER's periodic held-out success, last fifth minus the fifth before ({conv.get('n_seeds', 0)} seeds)",
            "no data"
            if conv.get("difference") is None
            else f"{100 * conv['difference']:+.1f} points [{100 * conv_ci[0]:+.1f}, {100 * conv_ci[1]:+.1f}] "
            f"({pct(conv['fifth_before'])} → {pct(conv['last_fifth'])})",
            "er_converged",
        ),
        (
            f"Minutes per training run, median of {cal.get('n_runs_timed', 0)} (two at a time on 2 cores)",
            "no data" if cal.get("run_minutes_median") is None else fmt(cal["run_minutes_median"], 1),
            "run_minutes",
        ),
    ]
    out = []
    for what, ours, key in rows:
        t = cal["targets"].get(key, {})
        met = t.get("met")
        out.append(
            {
                "Figure": what,
                "Ours": ours,
                "Target": t.get("target", ""),
                "Met": {True: "yes", False: "no"}.get(met, "–"),
            }
        )
    return pd.DataFrame(out)


def write_offroad_tables(data_dir: str | Path, out: Path, profile: str) -> list[Path]:
    """``offroad_calibration.*`` and ``offroad_paired.*`` of ``profile``, and beside them the two other off-road
    result sets if they exist: ``offroad_paper_calibration.*``, ``offroad_paper_paired.*`` and
    ``table2_offroad_paper.*``, ``table3_offroad_paper.*`` and ``offroad_paper_seeds.*`` (the task as the
    paper specifies it, with whatever runs are finished) and ``table2_offroad_v1.*`` (the first task)."""
    data_dir = Path(data_dir)
    written = _calibration(data_dir, out, profile, "offroad_calibration", ROCKS_SECTION, RUN_MINUTES_MAX)
    if profile != PAPER_PROFILE:
        written += _calibration(
            data_dir, out, PAPER_PROFILE, "offroad_paper_calibration", PAPER_SECTION, PAPER_RUN_MINUTES_MAX
        )
    written += _offroad_table2(
        data_dir,
        out,
        PAPER_PROFILE,
        "Table II, off-road as the paper specifies it (offroad_paper)",
        "The off-road task with the car's body colliding, speed, stall and tilt paid per step at the paper's "
        "values, no reward clip and Table I's student for 3 M steps (`rtw/profiles/offroad_paper.toml`; "
        f"docs/decisions.md, '{PAPER_SECTION}'). {sweep_state(data_dir, PAPER_PROFILE)}\n\n",
    )
    written += _paired(data_dir, out, profile, "offroad_paired")
    if profile != PAPER_PROFILE:
        written += _paired(data_dir, out, PAPER_PROFILE, "offroad_paper_paired")
        written += _offroad_table3(data_dir, out, PAPER_PROFILE)
        written += _seeds(data_dir, out, PAPER_PROFILE, "offroad_paper_seeds")
    written += _offroad_table2(
        data_dir,
        out,
        V1_PROFILE,
        "Table II, first off-road task (hills_v1)",
        "The first off-road task (`rtw/profiles/offroad_v1.toml`: `hills_v1` terrain, difficulty 0.7, 8-10 m "
        "course), replaced because driving straight at the goal at 3 m/s solved it (88 %). "
        "Kept as measured then.\n\n",
    )
    return written


def sweep_state(data_dir: str | Path, profile: str) -> str:
    """One sentence: how many of ``profile``'s declared training runs (and Table III proxy runs, if it
    declares any) have a result (``eval.json``) in ``data_dir``; while some training run is missing, that
    only the finished ones are shown."""
    from rtw.sweep.jobs import finished  # not at the top, as in rtw.report.tables
    from rtw.sweep.profiles import load_profile

    p, data_dir = load_profile(profile), Path(data_dir)
    counts = {}
    for kind in ("train", "proxy"):
        jobs = [j for j in p.jobs() if j.kind == kind]
        counts[kind] = (sum(finished(j, data_dir, p.result_set) for j in jobs), len(jobs))
    (done, n), (proxy_done, n_proxy) = counts["train"], counts["proxy"]
    proxies = f" {proxy_done} of its {n_proxy} Table III proxy runs have a result." if n_proxy else ""
    if done == n:
        return f"All {n} training runs its profile declares are finished.{proxies}"
    return f"Its sweep is in progress: {done} of the {n} training runs it declares are finished and shown.{proxies}"


def _calibration(
    data_dir: Path, out: Path, profile: str, stem: str, section: str, run_minutes_max: float
) -> list[Path]:
    """``<stem>.{csv,md,tex}``: the calibration of the off-road task in ``data/<profile>``, if it exists."""
    if not (data_dir / profile / "offroad").exists():
        return []
    cal = offroad_calibration(data_dir, profile, run_minutes_max)
    tidy = pd.DataFrame(
        [
            {"target": k, "value": v["value"], "target_text": v["target"], "met": v["met"]}
            for k, v in cal["targets"].items()
        ]
    )
    note = (
        f"Calibration of the off-road task (docs/decisions.md, '{section}') against baselines that "
        "do not learn and against ER, never against RTW; computed by "
        "`rtw.analysis.calibration.offroad_calibration` from "
        f"`data/{profile}/offroad/{{heuristic,mppi,er}}/`. "
        f"Heuristic success by speed: {cal.get('heuristic_success_by_speed') or 'no data'}.\n\n"
    )
    title = "Off-road task calibration" + ("" if profile != PAPER_PROFILE else " (offroad_paper)")
    return write_table(out, stem, tidy, calibration_display(cal), title, f"data/{profile}", note)


def _offroad_table2(data_dir: Path, out: Path, profile: str, title: str, note: str) -> list[Path]:
    """``table2_<profile>.{csv,md,tex}``: the off-road rows of Table II of result set ``profile``, if it exists."""
    if not (data_dir / profile).exists():
        return []
    rs = load(data_dir, profile)
    t2 = tables.table2(rs)
    disp, _ = tables.table2_display(t2, rs)
    disp = [(sub, df) for sub, df in disp if sub.startswith("Off-road")]
    footer = bootstrap_footer(data_dir, [f for f in run_folders(data_dir, profile) if f.parts[-3] == "offroad"])
    return write_table(out, f"table2_{profile}", t2, disp, title, rs.label(), note, footer)


def paired_table(episodes: pd.DataFrame) -> pd.DataFrame:
    """Every comparison of :data:`PAIRS` whose two methods have runs in ``episodes`` that pair on some terrain
    (:func:`rtw.analysis.results.paired_by_instance`; two learners on the seeds both have). Success differences
    are fractions."""
    have = set(episodes["method"]) if len(episodes) else set()
    rows = []
    for a, b in PAIRS:
        if a not in have or b not in have:
            continue
        p = paired_by_instance(episodes, a, b, common_seeds=a not in BASELINES and b not in BASELINES)
        if not p["instances"]:
            continue
        rows.append(
            {
                "a": a,
                "b": b,
                "seeds_a": " ".join(map(str, p["seeds_a"])),
                "seeds_b": " ".join(map(str, p["seeds_b"])),
                "terrains": p["instances"],
                "difference": p["difference"],
                "ci95_low": p["ci95"][0],
                "ci95_high": p["ci95"][1],
                "ci95_seeds_low": p["ci95_seeds_instances"][0],
                "ci95_seeds_high": p["ci95_seeds_instances"][1],
            }
        )
    return pd.DataFrame(rows)


def paired_display(t: pd.DataFrame) -> pd.DataFrame:
    """:func:`paired_table` for reading: points of success, the seeds each side used, both CIs."""

    def seeds(m: str, text: str) -> str:
        if m in BASELINES:
            return "evaluated once"
        ids = [int(x) for x in text.split()]
        if len(ids) > 2 and ids == list(range(ids[0], ids[-1] + 1)):
            return f"seeds {ids[0]}-{ids[-1]}"
        return "seeds " + ", ".join(map(str, ids))

    rows = []
    for r in t.itertuples():
        rows.append(
            {
                "Comparison": f"{NAMES.get(r.a, r.a)} − {NAMES.get(r.b, r.b)}",
                "Runs": f"{seeds(r.a, r.seeds_a)} / {seeds(r.b, r.seeds_b)}",
                "Terrains": r.terrains,
                "Success difference (points)": f"{100 * r.difference:+.1f}",
                "95 % CI, terrains (seeds fixed)": fmt_interval(100 * r.ci95_low, 100 * r.ci95_high, 1, signed=True),
                "95 % CI, seeds and terrains": fmt_interval(
                    100 * r.ci95_seeds_low, 100 * r.ci95_seeds_high, 1, signed=True
                ),
            }
        )
    return pd.DataFrame(rows)


def _paired(data_dir: Path, out: Path, profile: str, stem: str) -> list[Path]:
    """``<stem>.{csv,md,tex}``: :func:`paired_table` of the off-road runs of ``data/<profile>``, if any."""
    if not (data_dir / profile / "offroad").exists():
        return []
    episodes = episode_table(data_dir / profile, "offroad")
    t = paired_table(episodes)
    if not len(t):
        return []
    note = (
        "Each comparison is a minus b, paired by held-out terrain: per terrain the success (0/1) averaged over "
        "each side's seeds, then the mean of the per-terrain differences (`rtw.analysis.results.paired_by_instance`). "
        "Two CIs (95 % bootstrap): over the terrains with the trained runs fixed, which understates the "
        "uncertainty when there are few seeds, and resampling each side's seeds and then the terrains. Two "
        "learners are compared on the seeds both have, so both sides of a row have the same number of training "
        "runs; rows on different seed sets do not add up. A learner against a baseline evaluated once "
        "(heuristic, MPPI) uses "
        "all its seeds; the heuristic's speed is the best of several on these same terrains, so a learner's "
        "margin over it is if anything understated. `beyond_paper.md`'s verdicts use a CI over seeds; Table II "
        "shows the std over seeds.\n\n"
    )
    folders = [f for f in run_folders(data_dir, profile) if f.parts[-3] == "offroad"]
    title = f"Off-road success differences paired by terrain ({profile})"
    footer = bootstrap_footer(data_dir, folders)
    return write_table(out, stem, t, paired_display(t), title, folders_label(data_dir, folders), note, footer)


def _offroad_table3(data_dir: Path, out: Path, profile: str) -> list[Path]:
    """``table3_<profile>.{csv,md,tex}``: Table III's simulation proxy of result set ``profile``'s students, if
    any has run."""
    if not (data_dir / profile / "offroad_proxy").exists():
        return []
    rs = load(data_dir, profile)
    t3 = tables.table3(rs)
    note = (
        "**Simulation proxy**, not the paper's physical experiment: 5 randomised trials per trained off-road "
        "student on an unseen, harder rock garden (`[proxy]` of the profile). The paper's columns are the real "
        "robot (Verti-4-Wheeler, 5 trials per policy). A student's proxy runs when it finishes, on the machine "
        "that trained it, or later from its shipped policy: students of seeds trained on a machine that is gone "
        "and not shipped have none.\n\n" + proxy_friction_note(data_dir, profile)
    )
    proxies = [f for f in run_folders(data_dir, profile) if f.parts[-3] == "offroad_proxy"]
    students = [f.parents[2] / "offroad" / f.parts[-2] / f.parts[-1] for f in proxies]
    title = f"Table III (simulation proxy), off-road as the paper specifies it ({profile})"
    footer = bootstrap_footer(data_dir, students)
    label = folders_label(data_dir, proxies)
    return write_table(out, f"table3_{profile}", t3, tables.table3_display(t3), title, label, note, footer)


def seeds_table(root: str | Path) -> pd.DataFrame:
    """One row per finished off-road training run of result set ``root`` (``data/<profile>``): its held-out
    success and failure rates (fractions), its periodic held-out success over the last fifth of training,
    its wall-clock and CPU minutes, and for RTW each weight's mean over the first and the last
    :data:`EDGE_ITERATIONS` iterations (``w_<term>_first``, ``w_<term>_last``)."""
    final = final_table(root, "offroad")
    if not len(final):
        return pd.DataFrame()
    final = final[~final["method"].isin(BASELINES)]
    progress = progress_table(root, "offroad")
    episodes = episode_table(root, "offroad")
    rows = []
    for r in final.sort_values(["method", "seed"]).itertuples():
        run = progress[(progress["method"] == r.method) & (progress["seed"] == r.seed)] if len(progress) else progress
        eps = episodes[(episodes["method"] == r.method) & (episodes["seed"] == r.seed)]
        row = {
            "method": r.method,
            "seed": int(r.seed),
            "timesteps": int(r.timesteps),
            "success": r.success_rate,
            "rollover": r.rollover_rate,
            "stuck": r.stuck_rate,
            "timeout": float(eps["timeout"].mean()) if "timeout" in eps else float("nan"),
        }
        periodic = run[run["eval_success_rate"].notna()] if "eval_success_rate" in run else run.iloc[:0]
        if len(periodic):
            row["heldout_last_fifth"] = last_two_fifths(periodic)[0]
        for col, name in (("wall_s", "wall_min"), ("cpu_s", "cpu_min")):
            row[name] = float(run[col].max()) / 60.0 if col in run and len(run) else float("nan")
        if r.method == "rtw":
            ordered = run.sort_values("iteration")
            for col in (c for c in run.columns if c.startswith("w_")):
                row[f"{col}_first"] = float(ordered[col].head(EDGE_ITERATIONS).mean())
                row[f"{col}_last"] = float(ordered[col].tail(EDGE_ITERATIONS).mean())
        rows.append(row)
    return pd.DataFrame(rows)


def seeds_display(t: pd.DataFrame) -> pd.DataFrame:
    """:func:`seeds_table` for reading: percentages, minutes, and RTW's weights as ``first → last``."""

    def pct(x: float) -> str:
        return f"{100 * x:.0f}" if pd.notna(x) else "–"

    def minutes(x: float) -> str:
        return f"{x:.0f}" if pd.notna(x) else "–"

    firsts = [c for c in t.columns if c.startswith("w_") and c.endswith("_first")]
    terms = [c.removeprefix("w_").removesuffix("_first") for c in firsts]
    rows = []
    for r in t.to_dict("records"):
        row = {
            "Method": NAMES.get(r["method"], r["method"]),
            "Seed": r["seed"],
            "Success (%)": pct(r["success"]),
            "Rollover (%)": pct(r["rollover"]),
            "Stuck (%)": pct(r["stuck"]),
            "Timeout (%)": pct(r["timeout"]),
            "Held-out success, last fifth of training (%)": pct(r.get("heldout_last_fifth", float("nan"))),
            "Wall (min)": minutes(r["wall_min"]),
            "CPU (min)": minutes(r["cpu_min"]),
        }
        for term in terms:
            first, last = r.get(f"w_{term}_first"), r.get(f"w_{term}_last")
            row[f"w {term}"] = f"{first:.2f} → {last:.2f}" if pd.notna(first) and pd.notna(last) else "–"
        rows.append(row)
    return pd.DataFrame(rows)


def seed_count_rule(t: pd.DataFrame) -> str:
    """The off-road issue's rule on ER's and RTW's seeds (:data:`FIRST_SEEDS`, then :data:`MORE_SEEDS` if
    their 95 % t CIs of the mean success over seeds, :func:`~rtw.analysis.results.mean_ci`, overlap; at 5
    seeds the rule ran with the percentile bootstrap then in use, and both methods overlapped), applied to
    :func:`seeds_table` ``t``."""
    cis, counts = {}, {}
    for m in ("er", "rtw"):
        success = t.loc[t["method"] == m, "success"].to_numpy(float) if len(t) else []
        counts[m], cis[m] = len(success), mean_ci(success)
    if min(counts.values()) < 2:
        return "The seed-count rule needs ≥ 2 seeds of ER and of RTW."
    (lo_e, hi_e), (lo_r, hi_r) = cis["er"], cis["rtw"]
    overlap = lo_e <= hi_r and lo_r <= hi_e
    text = (
        f"ER's success over its {counts['er']} seeds, 95 % t CI [{100 * lo_e:.0f}, {100 * hi_e:.0f}] %; "
        f"RTW's over {counts['rtw']}, [{100 * lo_r:.0f}, {100 * hi_r:.0f}] %: they "
        + ("overlap" if overlap else "do not overlap")
    )
    if min(counts.values()) < FIRST_SEEDS:
        return f"{text}. The issue's rule (10 seeds each if they overlap) applies at {FIRST_SEEDS} seeds of each."
    if min(counts.values()) >= MORE_SEEDS:
        return f"{text}; both have the rule's {MORE_SEEDS} seeds."
    if not overlap:
        return f"{text}: the issue's rule asks for no more seeds."
    return f"{text}: the issue's rule asks for {MORE_SEEDS} seeds of ER and of RTW."


def _seeds(data_dir: Path, out: Path, profile: str, stem: str) -> list[Path]:
    """``<stem>.{csv,md,tex}``: :func:`seeds_table` of the off-road runs of ``data/<profile>``, if any."""
    if not (data_dir / profile / "offroad").exists():
        return []
    t = seeds_table(data_dir / profile)
    if not len(t):
        return []
    note = (
        "Every finished training run on its own: held-out success and how the other episodes ended (100 "
        "held-out terrains), the periodic held-out success over the last fifth of training, the run's wall-clock "
        "and CPU minutes (cumulated over resumes; two runs at a time on 2 cores), and for RTW each weight's mean "
        f"over the first and the last {EDGE_ITERATIONS} iterations (`rtw.report.offroad.seeds_table`). ER holds "
        "every weight at 1; RR draws them anew each iteration.\n\n"
    )
    folders = [f for f in run_folders(data_dir, profile) if f.parts[-3] == "offroad" and f.parts[-2] not in BASELINES]
    title = f"Off-road runs seed by seed ({profile})"
    label = folders_label(data_dir, folders)
    return write_table(out, stem, t, seeds_display(t), title, label, note, seed_count_rule(t))
