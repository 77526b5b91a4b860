"""``make figures``: every table and figure from ``data/`` (:data:`STEPS`, one function per artefact), then
the generated block of ``REPRODUCTION.md`` (:func:`update_reproduction`, a step of its own).

:func:`rtw.report.readmes.write_data_readme` rewrites ``data/README.md``'s table of result sets.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import pandas as pd

from rtw.analysis import results
from rtw.report import beyond, landscape, misspecified, tables
from rtw.report.claims import claims, proxy_claims, smoke_verdicts
from rtw.report.format import fmt_ci, markdown_table, write_table
from rtw.report.gym_benchmarks import write_benchmarks
from rtw.report.offroad import PAPER_PROFILE, write_offroad_tables
from rtw.report.paper import METHOD_LABELS, THRESHOLDS
from rtw.report.plots import plot_learning_curves, plot_weight_evolution, save_figure
from rtw.report.readmes import figures_readme, update_report
from rtw.report.resultset import ResultSet, bootstrap_footer, folders_label, load, proxy_friction_note
from rtw.report.teacher_signal import STEM as SIGNAL_STEM
from rtw.report.teacher_signal import compact_display, write_teacher_signal


@dataclass
class Report:
    """What the steps of :func:`make_all` share: the result set shown, where it is read and written, and
    the tables that later artefacts (the claims, the README, ``REPRODUCTION.md``) reuse.

    :param shared: tables computed by one step for another (``"table2"``, ``"hits"``, ...).
    """

    rs: ResultSet
    data_dir: str | Path
    out: Path
    written: list[Path] = field(default_factory=list)
    shared: dict[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        return self.rs.label()

    @cached_property
    def footer(self) -> str:
        """The label of the shown set's RTW runs trained before the teacher's bootstrap fix."""
        return bootstrap_footer(self.rs.root, results.run_folders(self.rs.root, self.rs.profile))


def table1(r: Report) -> None:
    """Table I: the hyperparameters of the ``paper`` profile beside the paper's."""
    t1, t1_notes = tables.table1(r.rs.profile if r.rs.profile != "paper" else None)
    note_md = "".join(f"- {n}\n" for n in t1_notes)
    note_md += "\n✓/✗: the `paper` profile matches / differs from the paper. "
    note_md += (
        "Timesteps/iter is read as SB3's `n_steps` per env. State size = H(2K+1), K from the task's RewardSpec.\n\n"
    )
    t1_label = f"paper profile (rtw/profiles/paper.toml); the data shown were produced with profile {r.rs.profile!r}"
    display = tables.table1_display(t1, r.rs.profile)
    r.written += write_table(
        r.out, "table1_hyperparameters", t1, display, "Table I: hyperparameters", t1_label, note_md
    )


def table2(r: Report) -> None:
    """Table II: every method on every task, mean ± std over seeds."""
    t2 = tables.table2(r.rs)
    disp2, missing2 = tables.table2_display(t2, r.rs)
    t2_note = missing2 + (
        "\nMPPI is not trained. MPPI (privileged) reads the whole map or terrain and the pose (the envs' planner "
        "view); MPPI (lidar only), the paper's kind, sees only the robot's scans, pose and goal (its sensor view). "
        "Success in % of held-out instances; time of successful trials; roll/pitch pooled over every step.\n\n"
    )
    title = "Table II: results (mean ± std over seeds)"
    r.written += write_table(r.out, "table2_results", t2, disp2, title, r.label, t2_note, r.footer)
    r.shared.update(table2=t2, table2_display=disp2)


def table3(r: Report) -> None:
    """Table III: the simulation proxy of the paper's physical trials."""
    t3 = tables.table3(r.rs)
    t3_note = (
        "**Simulation proxy**, not the paper's physical experiment: a harder unseen rock-garden terrain with domain "
        "randomization. The paper's columns are the real robot (Verti-4-Wheeler, 5 trials per policy).\n\n"
    )
    if t3["n_trials"].sum() == 0:
        t3_note = f"- **no proxy results yet** (expected under data/{r.rs.profile}/offroad_proxy/)\n\n" + t3_note
    t3_note += proxy_friction_note(r.rs.root, r.rs.profile)
    display = tables.table3_display(t3)
    r.written += write_table(
        r.out, "table3_proxy", t3, display, "Table III (simulation proxy)", r.label, t3_note, r.footer
    )
    r.shared["table3"] = t3


def steps_to_threshold(r: Report) -> None:
    """The environment steps each method needs to reach :data:`THRESHOLDS`."""
    hits = tables.threshold_hits(r.rs)
    tt = tables.threshold_table(r.rs, hits)
    disp_t = pd.DataFrame(
        {
            "Task": tt["task"],
            "Method": [METHOD_LABELS.get(m, m) for m in tt["method"]],
            "Threshold": [f"{100 * x:.0f} %" for x in tt["threshold"]],
            "Seeds reached": [f"{a}/{b}" for a, b in zip(tt["n_reached"], tt["n_seeds"], strict=True)],
            "Steps (mean [95 % CI])": [
                fmt_ci(m, lo, hi, 0)
                for m, lo, hi in zip(tt["steps_mean"], tt["steps_ci_low"], tt["steps_ci_high"], strict=True)
            ],
        }
    )
    thr_note = "Thresholds: " + ", ".join(f"{t} {100 * v:.0f} %" for t, v in THRESHOLDS.items())
    thr_note += " (see `rtw.report.THRESHOLDS` for why off-road uses 20 %).\n\n"
    title = "Steps to the success threshold"
    r.written += write_table(r.out, "steps_to_threshold", tt, disp_t, title, r.label, thr_note, r.footer)
    r.shared.update(hits=hits, threshold_display=disp_t)


def nav_success_by_difficulty(r: Report) -> None:
    """Navigation success per band of map difficulty."""
    nav_eps = results.episode_table(r.rs.root, r.rs.profile)
    nav_eps = nav_eps[nav_eps["task"] == "nav"] if "task" in nav_eps else nav_eps
    bands = results.success_by_band(nav_eps) if len(nav_eps) else pd.DataFrame()
    band_note = (
        "Success on the held-out maps per difficulty band (pooled over seeds): narrowest passage of the map's "
        "start-goal path (`clearance_m`, m) and tortuosity of its shortest path.\n\n"
        if len(bands)
        else "- **no nav results yet**\n\n"
    )
    bands_disp = bands.assign(success_rate=(100 * bands["success_rate"]).round(1)) if len(bands) else bands
    band_footer = r.footer if len(bands) and "rtw" in set(bands.get("method", [])) else ""
    title = "Navigation success by map difficulty"
    r.written += write_table(
        r.out, "nav_success_by_difficulty", bands, bands_disp, title, r.label, band_note, band_footer
    )


def ablations(r: Report) -> None:
    """The teacher ablations beside RTW of the same seeds."""
    ab = tables.ablation_table(r.data_dir, r.rs.profile)
    ab_disp = tables.ablation_display(ab) if len(ab) else pd.DataFrame()
    ab_note = (
        "Teacher ablations (`rtw/profiles/ablations/`, each the base profile with one teacher setting changed), "
        "final success on the held-out instances; the difference to RTW of the same seeds, Welch-t CI."
        "\n\n"
        if len(ab)
        else "- **no ablation results yet** (expected under data/ablations/<profile>/)\n\n"
    )
    ab_folders = [
        Path(r.data_dir) / p / t / m / f"seed{s}"
        for p, t, m, seeds in zip(*(ab.get(c, []) for c in ("profile", "task", "method", "seeds")), strict=True)
        for s in str(seeds).split()
    ]
    ab_footer = bootstrap_footer(r.data_dir, ab_folders)
    r.written += write_table(r.out, "ablations", ab, ab_disp, "RTW teacher ablations", r.label, ab_note, ab_footer)
    r.shared["ablations"] = (ab_disp, ab_footer)


def compute_cost(r: Report) -> None:
    """Wall-clock and CPU time per training run, measured here."""
    ct = tables.compute_table(r.data_dir)
    ct_disp = tables.compute_display(ct) if len(ct) else pd.DataFrame()
    ct_note = (
        "Per training run, from the last row of its `progress.csv` (training and periodic evaluation; final "
        "evaluation not included). Wall time with two runs sharing the 2 cores, often a third process too. "
        "CPU time is recorded by runs made since it was added.\n\n"
    )
    title = "Compute cost measured here"
    r.written += write_table(r.out, "compute_cost", ct, ct_disp, title, "data/", ct_note)
    r.shared["compute_cost"] = ct_disp


def offroad_tables(r: Report) -> None:
    """The off-road task's calibration and the first off-road task's Table II."""
    r.written += write_offroad_tables(r.data_dir, r.out, r.rs.profile)


def weight_landscape(r: Report) -> None:
    """Every fixed weighting of the navigation factorial, its effects and RTW's final weights."""
    runs = landscape.landscape_runs(r.data_dir, r.rs.profile)
    lt, eff = landscape.landscape_table(runs), landscape.factorial_effects(runs)
    rtw_w = landscape.rtw_final_weights(r.data_dir, r.rs.profile)
    land_disp = [("Fixed weightings", landscape.landscape_display(lt) if len(lt) else pd.DataFrame())]
    if len(eff):
        land_disp.append(("Factorial effects (points of success)", landscape.effects_display(eff)))
    land_note = (
        "ER with every fixed weighting of the 2^3 factorial over (collision, progress, safety), and the centre "
        "0.5; (1, 1, 1) is ER, (0, 0, 0) primary only, both from the base profile, the other corners from "
        "`rtw/profiles/landscape/`. Final success on the 100 held-out maps, 95 % t CI over seeds.\n\n"
        + landscape.landscape_note(lt, eff, rtw_w)
    )
    final = r.rs.final
    rtw_final = final[(final["task"] == "nav") & (final["method"] == "rtw")] if len(final) else final
    rtw_nav = rtw_final["success_rate"] if len(rtw_final) else pd.Series(dtype=float)
    rtw_seeds = [*(rtw_final["seed"] if len(rtw_final) else []), *(rtw_w["seed"] if len(rtw_w) else [])]
    land_folders = landscape.source_folders(r.data_dir, runs, rtw_seeds, r.rs.profile)
    land_label = folders_label(r.data_dir, land_folders)
    footer = bootstrap_footer(r.data_dir, land_folders)
    title = "Navigation weight landscape"
    r.written += write_table(r.out, "weight_landscape", lt, land_disp, title, land_label, land_note, footer)
    r.written += save_figure(landscape.plot_landscape(lt, eff, rtw_w, rtw_nav), r.out, "weight_landscape", land_label)


def misspecified_expert(r: Report) -> None:
    """ER and RTW with a mis-specified term, and RTW's weight on it: the first wrong expert (navigation's
    safety x10) and each one the declared rule has chosen (``wrong_expert_<task>``)."""
    nav_note = (
        "ER and RTW trained with a mis-specified safety term (`rtw/profiles/misspecified/nav_misspecified.toml`: "
        "paid per safe second at ten times its coefficient), beside both with the correct terms; final success on "
        "the 100 held-out maps, 95 % t CIs over seeds. Shown as measured, whatever the outcome.\n\n"
    )
    studies = [(misspecified.NAV_X10, nav_note, "A mis-specified expert (navigation)")]
    for study in misspecified.chosen_studies(r.data_dir):
        measure = misspecified.MEASURE_NOTES.get(study.metric, study.metric)
        note = (
            f"The wrong expert the declared rule chose for {study.task} ({study.expert}; "
            "`figures/wrong_expert_choice.md`): ER, RTW and w = 0.5 with its terms "
            f"(`rtw/profiles/{study.profile}.toml`, on seeds the candidates did not run), beside ER and RTW "
            f"with the correct terms (`data/{study.base}/`); {measure}, 95 % t "
            "CIs over seeds. Shown as measured, whatever the outcome.\n\n"
        )
        studies.append((study, note, f"The chosen wrong expert ({study.task})"))
    for study, note, title in studies:
        mt = misspecified.misspecified_table(r.data_dir, r.rs.profile, study)
        if not (Path(r.data_dir) / study.profile).exists():
            note += f"- **no runs with the mis-specified expert yet** (expected under data/{study.profile}/)\n\n"
        mt_disp = misspecified.misspecified_display(mt) if len(mt) else pd.DataFrame()
        folders = misspecified.source_folders(r.data_dir, mt) if len(mt) else []
        label = folders_label(r.data_dir, folders) if len(mt) else r.label
        footer = bootstrap_footer(r.data_dir, folders)
        r.written += write_table(r.out, study.stem, mt, mt_disp, title, label, note, footer)
        fig = misspecified.plot_wrong_term_weight(r.data_dir, r.rs.profile, study)
        r.written += save_figure(fig, r.out, study.stem, label)


def gym_benchmarks(r: Report) -> None:
    """Walker2d-v5, HalfCheetah-v5 (beyond the paper): every method's returns beside rl-zoo3's PPO, and RTW's
    weights."""
    r.written += write_benchmarks(r.data_dir, r.out)


def fig3_learning_curves(r: Report) -> None:
    """Fig. 3: held-out success vs environment steps."""
    r.written += save_figure(plot_learning_curves(r.rs, r.shared["hits"]), r.out, "fig3_learning_curves", r.label)


def fig4_weight_evolution(r: Report) -> None:
    """Fig. 4: RTW's auxiliary weights vs environment steps."""
    r.written += save_figure(plot_weight_evolution(r.rs), r.out, "fig4_weight_evolution", r.label)


def offroad_paper_figures(r: Report) -> None:
    """Fig. 3's and Fig. 4's off-road panels of the shown set beside those of the off-road task as the paper
    specifies it (``fig3_offroad_paper``, ``fig4_offroad_paper``), while its runs are finished so far."""
    if r.rs.profile == PAPER_PROFILE or not (Path(r.data_dir) / PAPER_PROFILE).is_dir():
        return
    paper_rs = load(r.data_dir, PAPER_PROFILE)
    panels = [
        (r.rs, "offroad", f"Off-road, {r.rs.profile} (rock fields)"),
        (paper_rs, "offroad", f"Off-road, {PAPER_PROFILE}"),
    ]
    label = f"{r.label}; {paper_rs.label()}"
    r.written += save_figure(plot_learning_curves(r.rs, panels=panels), r.out, "fig3_offroad_paper", label)
    r.written += save_figure(plot_weight_evolution(r.rs, panels=panels), r.out, "fig4_offroad_paper", label)


def teacher_signal(r: Report) -> None:
    """The power analysis of the teacher's signal, and beside it that of the off-road task as the paper
    specifies it (its RTW runs get Table I's student for 3 M steps: 200 teacher decisions)."""
    written, signal = write_teacher_signal(r.data_dir, r.out, r.rs.profile)
    r.written += written
    r.shared["teacher_signal"] = signal
    if r.rs.profile != PAPER_PROFILE and (Path(r.data_dir) / PAPER_PROFILE).is_dir():
        title = f"The teacher's signal ({PAPER_PROFILE}: the off-road task as the paper specifies it)"
        r.written += write_teacher_signal(r.data_dir, r.out, PAPER_PROFILE, f"{SIGNAL_STEM}_{PAPER_PROFILE}", title)[0]


def claims_csv(r: Report) -> None:
    """Every checked claim of the paper with our number and its verdict."""
    cl = claims(r.rs, r.shared["table2"], r.shared["hits"])
    cl = pd.concat([cl, smoke_verdicts(r.rs, pd.DataFrame(proxy_claims(r.shared["table3"])))], ignore_index=True)
    (r.out / "claims.csv").write_text(cl.to_csv(index=False))
    r.written.append(r.out / "claims.csv")
    r.shared["claims"] = cl


def wrong_expert_choice(r: Report) -> None:
    """The wrong-expert candidates of each study, scored on ER alone, and the one the declared rule picks."""
    table, display = misspecified.wrong_expert_choice(r.data_dir)
    root = Path(r.data_dir)
    folders = misspecified.wrong_expert_folders(root)
    label = folders_label(root, folders) if folders else "no ER runs of the candidates or the correct experts yet"
    note = misspecified.WRONG_EXPERT_NOTE
    r.written += write_table(r.out, "wrong_expert_choice", table, display, "The wrong expert's choice", label, note)


def beyond_paper(r: Report) -> None:
    """The verdicts of the studies beyond the paper."""
    bt = beyond.beyond_table(r.data_dir)
    display = beyond.beyond_display(bt)
    folders = beyond.source_folders(r.data_dir, bt)
    label = folders_label(r.data_dir, folders) if folders else "no finished runs on both sides yet"
    footer = bootstrap_footer(r.data_dir, folders)
    r.written += write_table(r.out, "beyond_paper", bt, display, "Beyond the paper", label, beyond.NOTE, footer)
    r.shared["beyond"] = (display, footer)


def readme(r: Report) -> None:
    """``figures/README.md``: the data shown, the artefacts, every claim with its rule, the studies beyond."""
    path = r.out / "README.md"
    path.write_text(figures_readme(r.rs, r.shared["claims"], r.written, r.data_dir, r.footer, r.shared["beyond"]))
    r.written.append(path)


STEPS: list[Callable[[Report], None]] = [
    table1,
    table2,
    table3,
    steps_to_threshold,
    nav_success_by_difficulty,
    ablations,
    compute_cost,
    offroad_tables,
    weight_landscape,
    misspecified_expert,
    gym_benchmarks,
    fig3_learning_curves,
    fig4_weight_evolution,
    offroad_paper_figures,
    teacher_signal,
    claims_csv,
    wrong_expert_choice,
    beyond_paper,
    readme,
]
"""The artefacts of ``figures/``, in the order they are made: a step may use what an earlier one shared
(the claims need Table II and the steps to the threshold; the README lists every file written before it)."""


def update_reproduction(r: Report, path: Path) -> None:
    """Rewrite the generated block of ``REPRODUCTION.md`` from the tables the steps made."""
    t2_md = "\n".join(f"#### {sub}\n\n{markdown_table(df)}" for sub, df in r.shared["table2_display"])
    signal = r.shared["teacher_signal"]
    extra = {
        "Teacher ablations": r.shared["ablations"],
        "The teacher's signal (figures/teacher_signal.md)": (
            compact_display(signal) if len(signal) else signal,
            r.footer if len(signal) else "",
        ),
        "Compute cost per training run (all result sets)": r.shared["compute_cost"],
    }
    threshold_md = markdown_table(r.shared["threshold_display"])
    update_report(path, r.label, r.shared["claims"], t2_md, threshold_md, extra, r.footer)


def make_all(
    data_dir: str | Path = "data", figures_dir: str | Path = "figures", profile: str | None = None
) -> list[Path]:
    """Regenerate every table and figure from ``data_dir`` into ``figures_dir`` (:data:`STEPS`), then the
    generated block of the ``REPRODUCTION.md`` beside ``figures_dir`` if there is one; return the files written.

    :param profile: result set to show; default: ``quick`` if present, else ``smoke`` (see :func:`load`).
    """
    out = Path(figures_dir)
    out.mkdir(parents=True, exist_ok=True)
    report = Report(load(data_dir, profile), data_dir, out)
    for step in STEPS:
        step(report)
    reproduction = out.parent / "REPRODUCTION.md"
    if reproduction.exists():
        update_reproduction(report, reproduction)
        report.written.append(reproduction)
    return report.written
