"""The off-road task's own tables: its calibration against baselines that do not learn (docs/decisions.md,
"The rock-field terrain"), and Table II of the first off-road task (``hills_v1``, ``data/offroad_v1``) kept
beside the current one."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from rtw.analysis.calibration import offroad_calibration
from rtw.analysis.results import run_folders
from rtw.report import tables
from rtw.report.format import fmt, write_table
from rtw.report.resultset import bootstrap_footer, load

V1_PROFILE = "offroad_v1"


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
    """``offroad_calibration.{csv,md,tex}`` of ``profile`` and ``table2_offroad_v1.*`` (if the sets exist)."""
    written: list[Path] = []
    data_dir = Path(data_dir)
    if (data_dir / profile / "offroad").exists():
        cal = offroad_calibration(data_dir, profile)
        tidy = pd.DataFrame(
            [
                {"target": k, "value": v["value"], "target_text": v["target"], "met": v["met"]}
                for k, v in cal["targets"].items()
            ]
        )
        note = (
            "Calibration of the off-road task (docs/decisions.md, 'The rock-field terrain') against baselines that "
            "do not learn and against ER, never against RTW; computed by "
            "`rtw.analysis.calibration.offroad_calibration` from "
            f"`data/{profile}/offroad/{{heuristic,mppi,er}}/`. "
            f"Heuristic success by speed: {cal.get('heuristic_success_by_speed') or 'no data'}.\n\n"
        )
        written += write_table(
            out,
            "offroad_calibration",
            tidy,
            calibration_display(cal),
            "Off-road task calibration",
            f"data/{profile}",
            note,
        )
    if (data_dir / V1_PROFILE).exists():
        rs = load(data_dir, V1_PROFILE)
        t2 = tables.table2(rs)
        disp, _ = tables.table2_display(t2, rs)
        disp = [(sub, df) for sub, df in disp if sub.startswith("Off-road")]
        note = (
            "The first off-road task (`rtw/profiles/offroad_v1.toml`: `hills_v1` terrain, difficulty 0.7, 8-10 m "
            "course), replaced because driving straight at the goal at 3 m/s solved it (88 %). "
            "Kept as measured then.\n\n"
        )
        footer = bootstrap_footer(data_dir, [f for f in run_folders(data_dir, V1_PROFILE) if f.parts[-3] == "offroad"])
        written += write_table(
            out, "table2_offroad_v1", t2, disp, "Table II, first off-road task (hills_v1)", rs.label(), note, footer
        )
    return written
