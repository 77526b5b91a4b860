"""``make figures``: every table and figure from ``data/``, and the generated blocks of the reports.

:func:`make_all` writes ``figures/`` and rewrites the generated block of ``REPRODUCTION.md``;
:func:`write_data_readme` rewrites ``data/README.md``'s table of result sets.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from rtw.analysis import results
from rtw.report import landscape, misspecified, tables
from rtw.report.claims import VERDICTS, claims, proxy_claims, smoke_verdicts
from rtw.report.format import fmt, markdown_table, write_table
from rtw.report.offroad import write_offroad_tables
from rtw.report.paper import METHOD_LABELS, METHOD_ORDER, THRESHOLDS
from rtw.report.plots import plot_learning_curves, plot_weight_evolution, save_figure
from rtw.report.resultset import (
    ResultSet,
    bootstrap_footer,
    folders_label,
    load,
    predates_fix,
    profiles_in,
    provenance_text,
)
from rtw.report.teacher_signal import compact_display, write_teacher_signal

ARTEFACTS = {
    "table1_hyperparameters": "Table I: student and teacher hyperparameters of the `paper` profile vs the paper",
    "table2_results": "Table II: every method on every task, mean ± std over seeds, next to the paper",
    "table3_proxy": "Table III proxy: simulated rock-garden trials vs the paper's physical robot",
    "steps_to_threshold": "Environment steps to the success threshold, mean and CI over seeds (not drawn in Fig. 3)",
    "fig3_learning_curves": "Fig. 3: held-out success rate vs environment steps, 95 % CI over seeds",
    "fig4_weight_evolution": "Fig. 4: RTW's auxiliary weights vs environment steps (nav, off-road), 95 % CI",
    "claims": "Every checked claim with our number and the computed verdict",
    "nav_success_by_difficulty": "Navigation success per map-difficulty band (clearance, tortuosity)",
    "ablations": "RTW teacher ablations (one teacher setting changed each) beside RTW and ER of the same seeds",
    "compute_cost": "Measured wall-clock and CPU time per training run, per result set and task",
    "offroad_calibration": "Off-road task calibration: heuristic, MPPI and ER against their targets (issue 13)",
    "table2_offroad_v1": "Table II, off-road half, of the first off-road task (hills_v1, data/offroad_v1)",
    "misspecified_expert": "Navigation with a mis-specified safety term: ER vs RTW, and RTW's weight on the term",
    "weight_landscape": "Navigation: every fixed weighting of the 2^3 factorial, its effects, RTW's final weights",
    "teacher_signal": "The teacher's signal: one decision's effect on success, its reward's noise, transitions needed",
}


def make_all(
    data_dir: str | Path = "data", figures_dir: str | Path = "figures", profile: str | None = None
) -> list[Path]:
    """Regenerate every table and figure from ``data_dir`` into ``figures_dir``; return the files written.

    :param profile: result set to show; default: ``quick`` if present, else ``smoke`` (see :func:`load`).
    """
    rs = load(data_dir, profile)
    out = Path(figures_dir)
    out.mkdir(parents=True, exist_ok=True)
    label = rs.label()
    written: list[Path] = []
    rs_footer = bootstrap_footer(rs.root, results.run_folders(rs.root, rs.profile))

    t1, t1_notes = tables.table1(rs.profile if rs.profile != "paper" else None)
    note_md = "".join(f"- {n}\n" for n in t1_notes)
    note_md += "\n✓/✗: the `paper` profile matches / differs from the paper. "
    note_md += (
        "Timesteps/iter is read as SB3's `n_steps` per env. State size = H(2K+1), K from the task's RewardSpec.\n\n"
    )
    t1_label = f"paper profile (rtw/profiles/paper.toml); the data shown were produced with profile {rs.profile!r}"
    written += write_table(
        out,
        "table1_hyperparameters",
        t1,
        tables.table1_display(t1, rs.profile),
        "Table I: hyperparameters",
        t1_label,
        note_md,
    )

    t2 = tables.table2(rs)
    disp2, missing2 = tables.table2_display(t2, rs)
    t2_note = missing2 + (
        "\nMPPI is not trained. MPPI (privileged) reads the whole map or terrain and the pose (the envs' planner "
        "view); MPPI (lidar only), the paper's kind, sees only the robot's scans, pose and goal (its sensor view). "
        "Success in % of held-out instances; time of successful trials; roll/pitch pooled over every step.\n\n"
    )
    written += write_table(
        out, "table2_results", t2, disp2, "Table II: results (mean ± std over seeds)", label, t2_note, rs_footer
    )

    t3 = tables.table3(rs)
    t3_note = (
        "**Simulation proxy**, not the paper's physical experiment: a harder unseen rock-garden terrain with domain "
        "randomization. The paper's columns are the real robot (Verti-4-Wheeler, 5 trials per policy).\n\n"
    )
    if t3["n_trials"].sum() == 0:
        t3_note = f"- **no proxy results yet** (expected under data/{rs.profile}/offroad_proxy/)\n\n" + t3_note
    written += write_table(
        out, "table3_proxy", t3, tables.table3_display(t3), "Table III (simulation proxy)", label, t3_note, rs_footer
    )

    hits = tables.threshold_hits(rs)
    tt = tables.threshold_table(rs, hits)
    disp_t = pd.DataFrame(
        {
            "Task": tt["task"],
            "Method": [METHOD_LABELS.get(m, m) for m in tt["method"]],
            "Threshold": [f"{100 * x:.0f} %" for x in tt["threshold"]],
            "Seeds reached": [f"{a}/{b}" for a, b in zip(tt["n_reached"], tt["n_seeds"], strict=True)],
            "Steps (mean [95 % CI])": [
                f"{fmt(m, 0)} [{fmt(lo, 0)}, {fmt(hi, 0)}]"
                for m, lo, hi in zip(tt["steps_mean"], tt["steps_ci_low"], tt["steps_ci_high"], strict=True)
            ],
        }
    )
    thr_note = "Thresholds: " + ", ".join(f"{t} {100 * v:.0f} %" for t, v in THRESHOLDS.items())
    thr_note += " (see `rtw.report.THRESHOLDS` for why off-road uses 20 %).\n\n"
    written += write_table(
        out, "steps_to_threshold", tt, disp_t, "Steps to the success threshold", label, thr_note, rs_footer
    )

    nav_eps = results.episode_table(rs.root, rs.profile)
    nav_eps = nav_eps[nav_eps["task"] == "nav"] if "task" in nav_eps else nav_eps
    bands = results.success_by_band(nav_eps) if len(nav_eps) else pd.DataFrame()
    band_note = (
        "Success on the held-out maps per difficulty band (pooled over seeds): narrowest passage of the map's "
        "start-goal path (`clearance_m`, m) and tortuosity of its shortest path.\n\n"
        if len(bands)
        else "- **no nav results yet**\n\n"
    )
    bands_disp = bands.assign(success_rate=(100 * bands["success_rate"]).round(1)) if len(bands) else bands
    band_footer = rs_footer if len(bands) and "rtw" in set(bands.get("method", [])) else ""
    written += write_table(
        out,
        "nav_success_by_difficulty",
        bands,
        bands_disp,
        "Navigation success by map difficulty",
        label,
        band_note,
        band_footer,
    )

    ab = tables.ablation_table(data_dir, rs.profile)
    ab_disp = tables.ablation_display(ab) if len(ab) else pd.DataFrame()
    ab_note = (
        "Teacher ablations (`rtw/profiles/ablations/`, each the base profile with one teacher setting changed), "
        "final success on the held-out instances; the difference to RTW of the same seeds, independent bootstrap CI."
        "\n\n"
        if len(ab)
        else "- **no ablation results yet** (expected under data/<ablation profile>/)\n\n"
    )
    ab_folders = [
        Path(data_dir) / p / t / m / f"seed{s}"
        for p, t, m, seeds in zip(*(ab.get(c, []) for c in ("profile", "task", "method", "seeds")), strict=True)
        for s in str(seeds).split()
    ]
    ab_footer = bootstrap_footer(data_dir, ab_folders)
    written += write_table(out, "ablations", ab, ab_disp, "RTW teacher ablations", label, ab_note, ab_footer)

    ct = tables.compute_table(data_dir)
    ct_disp = tables.compute_display(ct) if len(ct) else pd.DataFrame()
    ct_note = (
        "Per training run, from the last row of its `progress.csv` (training and periodic evaluation; final "
        "evaluation not included). Wall time with two runs sharing the 2 cores, often a third process too. "
        "CPU time is recorded by runs made since it was added.\n\n"
    )
    written += write_table(out, "compute_cost", ct, ct_disp, "Compute cost measured here", "data/", ct_note)

    written += write_offroad_tables(data_dir, out, rs.profile)

    runs = landscape.landscape_runs(data_dir, rs.profile)
    lt, eff = landscape.landscape_table(runs), landscape.factorial_effects(runs)
    rtw_w = landscape.rtw_final_weights(data_dir, rs.profile)
    land_disp = [("Fixed weightings", landscape.landscape_display(lt) if len(lt) else pd.DataFrame())]
    if len(eff):
        land_disp.append(("Factorial effects (points of success)", landscape.effects_display(eff)))
    land_note = (
        "ER with every fixed weighting of the 2^3 factorial over (collision, progress, safety), and the centre "
        "0.5; (1, 1, 1) is ER, (0, 0, 0) primary only, both from the base profile, the other corners from "
        "`rtw/profiles/landscape/`. Final success on the 100 held-out maps, 95 % bootstrap CI over seeds.\n\n"
        + landscape.landscape_note(lt, eff, rtw_w)
    )
    rtw_final = rs.final[(rs.final["task"] == "nav") & (rs.final["method"] == "rtw")] if len(rs.final) else rs.final
    rtw_nav = rtw_final["success_rate"] if len(rtw_final) else pd.Series(dtype=float)
    rtw_seeds = [*(rtw_final["seed"] if len(rtw_final) else []), *(rtw_w["seed"] if len(rtw_w) else [])]
    land_folders = landscape.source_folders(data_dir, runs, rtw_seeds, rs.profile)
    land_label = folders_label(data_dir, land_folders)
    written += write_table(
        out,
        "weight_landscape",
        lt,
        land_disp,
        "Navigation weight landscape",
        land_label,
        land_note,
        bootstrap_footer(data_dir, land_folders),
    )
    written += save_figure(landscape.plot_landscape(lt, eff, rtw_w, rtw_nav), out, "weight_landscape", land_label)

    mt = misspecified.misspecified_table(data_dir, rs.profile)
    mt_note = (
        "ER and RTW trained with a mis-specified safety term (`rtw/profiles/misspecified/nav_misspecified.toml`: "
        "paid per safe second at ten times its coefficient), beside both with the correct terms; final success on "
        "the 100 held-out maps, 95 % bootstrap CIs over seeds. Shown as measured, whatever the outcome.\n\n"
    )
    if not (Path(data_dir) / misspecified.PROFILE).exists():
        mt_note += f"- **no runs with the mis-specified expert yet** (expected under data/{misspecified.PROFILE}/)\n\n"
    mt_disp = misspecified.misspecified_display(mt) if len(mt) else pd.DataFrame()
    mis_folders = misspecified.source_folders(data_dir, mt) if len(mt) else []
    mis_label = folders_label(data_dir, mis_folders) if len(mt) else label
    written += write_table(
        out,
        "misspecified_expert",
        mt,
        mt_disp,
        "A mis-specified expert (navigation)",
        mis_label,
        mt_note,
        bootstrap_footer(data_dir, mis_folders),
    )
    mis_fig = misspecified.plot_wrong_term_weight(data_dir, rs.profile)
    written += save_figure(mis_fig, out, "misspecified_expert", mis_label)
    written += save_figure(plot_learning_curves(rs, hits), out, "fig3_learning_curves", label)
    written += save_figure(plot_weight_evolution(rs), out, "fig4_weight_evolution", label)
    signal_written, signal = write_teacher_signal(data_dir, out, rs.profile)
    written += signal_written

    cl = claims(rs, t2, hits)
    cl = pd.concat([cl, smoke_verdicts(rs, pd.DataFrame(proxy_claims(t3)))], ignore_index=True)
    (out / "claims.csv").write_text(cl.to_csv(index=False))
    written.append(out / "claims.csv")

    readme = out / "README.md"
    readme.write_text(figures_readme(rs, cl, written, data_dir, rs_footer))
    written.append(readme)
    report = out.parent / "REPRODUCTION.md"
    if report.exists():
        t2_md = "\n".join(f"#### {sub}\n\n{markdown_table(df)}" for sub, df in disp2)
        extra = {
            "Teacher ablations": (ab_disp, ab_footer),
            "The teacher's signal (figures/teacher_signal.md)": (
                compact_display(signal) if len(signal) else signal,
                rs_footer if len(signal) else "",
            ),
            "Compute cost per training run (all result sets)": ct_disp,
        }
        update_report(report, label, cl, t2_md, markdown_table(disp_t), extra, rs_footer)
        written.append(report)
    return written


REPORT_START, REPORT_END = "<!-- generated by make figures: start -->", "<!-- generated by make figures: end -->"


def update_report(
    path: Path,
    label: str,
    cl: pd.DataFrame,
    table2_md: str,
    threshold_md: str,
    extra: dict[str, pd.DataFrame | tuple[pd.DataFrame, str]] | None = None,
    rtw_footer: str = "",
) -> None:
    """Rewrite the generated block of ``REPRODUCTION.md`` (between the two markers) from the data, so the
    report's numbers are always those of ``figures/``. ``extra``: more tables by title, each a table or a
    ``(table, footer)`` pair; ``rtw_footer`` labels the claims, Table II and the steps to the threshold
    (the label of RTW runs trained before the teacher's bootstrap fix,
    :func:`rtw.report.resultset.bootstrap_footer`)."""
    text = path.read_text()
    if REPORT_START not in text or REPORT_END not in text:
        raise ValueError(f"{path} lacks the markers {REPORT_START!r} ... {REPORT_END!r}")
    claims_md = markdown_table(cl[["claim", "paper", "ours", "verdict"]].rename(columns=str.capitalize))

    def section(title: str, table_md: str, footer: str = "") -> str:
        return f"### {title}\n\n{table_md}\n" + (f"{footer}\n\n" if footer else "\n")

    pairs = [(t, v if isinstance(v, tuple) else (v, "")) for t, v in (extra or {}).items()]
    block = (
        f"{REPORT_START}\n\n**Data: {label}**\n\n"
        + section("Claims, one by one", claims_md, rtw_footer)
        + section("Table II (mean ± std over seeds, next to the paper)", table2_md, rtw_footer)
        + section("Steps to the success threshold (Fig. 3)", threshold_md, rtw_footer)
        + "".join(section(title, markdown_table(df), foot) for title, (df, foot) in pairs if len(df))
        + f"{REPORT_END}"
    )
    head, rest = text.split(REPORT_START, 1)
    tail = rest.split(REPORT_END, 1)[1]
    path.write_text(head + block + tail)


def figures_readme(
    rs: ResultSet, cl: pd.DataFrame, written: list[Path], data_dir: str | Path, rtw_footer: str = ""
) -> str:
    """``figures/README.md``: the data shown, the artefacts, every claim with its verdict and rule, and which
    result sets' RTW runs predate the teacher's bootstrap fix (``rtw_footer``: the label of the claims')."""
    smoke = (
        "\n> **These figures show the SMOKE profile**: runs of a few seconds, made to test the pipeline. "
        "Their numbers say nothing about the method. Verdicts below are computed from them all the same.\n"
        if rs.is_smoke
        else ""
    )
    names = sorted({p.name for p in written} | {"README.md"})
    files = "\n".join(
        f"- {desc}: " + ", ".join(f"`{n}`" for n in names if n.split(".")[0] == stem)
        for stem, desc in ARTEFACTS.items()
    )
    counts = cl["verdict"].value_counts()
    tally = ", ".join(f"{counts.get(v, 0)} {v}" for v in VERDICTS)
    claims_md = markdown_table(cl[["claim", "paper", "ours", "verdict"]].rename(columns=str.capitalize))
    rules = "\n".join(f"- *{c}*: {r}" for c, r in zip(cl["claim"], cl["rule"], strict=True))
    data_md = markdown_table(describe_data(data_dir))
    foot = f"\n{rtw_footer}\n" if rtw_footer else ""
    fix_md = markdown_table(bootstrap_table(data_dir))
    return f"""# Figures and tables: reproduction of "Reward Training Wheels"

Generated by `make figures` (`rtw.report.make_all`) from the committed results in `data/`, without training.
Do not edit: rerun `make figures`.

**Data shown: {rs.label()}**
{smoke}
## Artefacts

{files}
- This summary: `README.md`

## Claims of the paper, checked against this data

{tally}. The verdict of each row is computed by `rtw.report.claims` from the data; the rule used is listed
below the table. Our numbers are mean [95 % bootstrap CI] over seeds unless stated.

{claims_md}{foot}
Rules:

{rules}

## Result sets in `data/`

{data_md}
## RTW runs and the teacher's bootstrap fix

The teacher's bootstrap of its last stored transition was fixed on 2026-12-18 (commit 9aeb9a9;
`docs/decisions.md`, "Teacher"). RTW runs that started before it used the old bootstrap; their verdicts,
above and in every table with RTW rows, stand as measured and are labelled so.

{fix_md}"""


def bootstrap_table(data_dir: str | Path = "data") -> pd.DataFrame:
    """One row per result set with RTW runs: how many, and how many started before the teacher's bootstrap fix."""
    rows = []
    for name in profiles_in(data_dir):
        folders = [f for f in results.run_folders(data_dir, name) if f.parent.name == "rtw"]
        folders = [f for f in folders if not f.parent.parent.name.endswith("_proxy")]
        if not folders:
            continue
        before = sum(predates_fix(f) for f in folders)
        rows.append({"Result set": f"data/{name}", "RTW runs": len(folders), "Before the fix": before})
    return pd.DataFrame(rows, columns=["Result set", "RTW runs", "Before the fix"])


def describe_data(data_dir: str | Path = "data") -> pd.DataFrame:
    """One row per result set of ``data_dir``: profile, tasks, methods, seeds, runs, commit(s), dates."""
    rows = []
    for name in profiles_in(data_dir):
        rs = load(data_dir, name)
        methods = sorted({m for t in rs.tasks for m in rs.methods(t)}, key=lambda m: (METHOD_ORDER + (m,)).index(m))
        rows.append(
            {
                "profile": name + (" (smoke: not meaningful)" if name == "smoke" else ""),
                "tasks": ", ".join(rs.tasks + sorted(set(rs.proxy.get("task", [])))),
                "methods": ", ".join(methods),
                "seeds": ", ".join(str(s) for s in rs.seeds()),
                "runs": len(rs.provenance),
                "provenance": provenance_text(rs.provenance),
            }
        )
    return pd.DataFrame(rows, columns=["profile", "tasks", "methods", "seeds", "runs", "provenance"])


DATA_README_HEAD = """# `data/`: the committed results that `make figures` reads

Small files only (no checkpoints): one folder per run,

    data/<profile>/<task>/<method>/seed<k>/{config.json, progress.csv, eval.json, provenance.json}

- `config.json`: the resolved run config (`rtw.train.loop.RunConfig`); `provenance.json`: rtw's version, its git
  commit when rtw ran from a checkout of itself (and whether the tree had uncommitted changes), package versions,
  machine, command line, start time.
- `progress.csv`: one row per student iteration (timesteps, wall time, weights `w_<term>`, raw auxiliary means
  `aux_<term>`, training success, `teacher_*` for RTW, `eval_*` every few iterations on held-out instances).
- `eval.json`: the final evaluation on the full held-out set (summary and every episode). MPPI runs hold only
  this file. `offroad_proxy/` holds the Table III simulation proxy.

`make figures` shows `data/quick` when it exists, else `data/smoke` (labelled as smoke: those runs take seconds
and their numbers mean nothing). Two more kinds of result set sit beside them, each named after its profile
file: `nav_rtw_*`, the teacher ablations (`rtw/profiles/ablations/`, shown in `figures/ablations.md`), and
`offroad_hard*`, the off-road calibration probes at the env's default difficulty
(`rtw/profiles/calibration/`).

## Refresh from `runs/`

    rtw sweep --profile quick --out runs      # train (resumes; `make sweep`)
    rtw collect --profile quick --out runs --data data   # copy the small files here (`make collect`)
    rtw sweep --profile rtw/profiles/ablations/nav_rtw_updates5.toml --out runs   # an ablation, likewise
    rtw collect --profile nav_rtw_updates5 --out runs --data data
    python -c "import rtw.report as r; r.write_data_readme('data')"   # rewrite this file's table
    make figures

## Result sets (generated by `rtw.report.write_data_readme`)

"""


def write_data_readme(data_dir: str | Path = "data") -> Path:
    """(Re)write ``data_dir/README.md``: the layout, how to refresh it, and :func:`describe_data`'s table
    (profile, tasks, methods, seeds, commit and dates of each result set)."""
    path = Path(data_dir) / "README.md"
    table = describe_data(data_dir)
    body = markdown_table(table) if len(table) else "No result sets yet.\n"
    path.write_text(DATA_README_HEAD + body)
    return path
