"""``rtw.report``: every artefact is written, and every table number is the statistic of ``data/``.

The fixture is a synthetic result set in the layout of ``data/`` (two paper tasks, all methods, the
off-road proxy), made with a seeded generator: it exercises every table, plot and claim without
training anything. Its numbers are made up and only used to check the pipeline.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rtw import report
from rtw.analysis import results

AUX = {"nav": ("collision", "progress", "safety"), "offroad": ("progress", "speed", "stall", "tilt")}
# final success per task x method of the fixture; RTW learns fastest, RR never reaches 80 % on nav
LEVEL = {"er": 0.82, "rr": 0.6, "rtw": 0.9, "schedule": 0.7}


def _write_run(
    folder: Path,
    task: str,
    method: str,
    seed: int,
    rng: np.random.Generator,
    mppi: bool = False,
    level: float | None = None,
) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "config.json").write_text(json.dumps({"task": task, "method": method, "seed": seed}))
    prov = {"git_commit": "0123456789abcdef", "git_dirty": False, "started": "2026-01-02T03:04:05+0000"}
    (folder / "provenance.json").write_text(json.dumps(prov))
    n_eps = 20
    level = level if level is not None else 0.5 if mppi else LEVEL.get(method, 0.5)
    success = (rng.random(n_eps) < level).astype(float)
    eps = []
    for i, s in enumerate(success):
        ep = {"success": s, "instance": float(i), "time_s": 6.0 + rng.random() if s else 40.0}
        if task.startswith("offroad"):
            ep.update(abs_roll_deg_mean=5 + rng.random(), abs_roll_deg_var=2 + rng.random(), n_steps=50.0)
            ep.update(abs_pitch_deg_mean=5 + rng.random(), abs_pitch_deg_var=1 + rng.random())
        else:
            ep.update(dist_to_goal_m=0.2 if s else 3 * rng.random(), avg_speed_mps=1 + 0.3 * rng.random())
        eps.append(ep)
    from rtw.evaluation.protocol import summarize

    summary = summarize("offroad" if task.startswith("offroad") else task, eps)
    ev = {"task": task, "method": method, "seed": seed, "timesteps": 0 if mppi else 20_000, "summary": summary}
    (folder / "eval.json").write_text(json.dumps({**ev, "episodes": eps}))
    if mppi or task.endswith("_proxy"):
        return
    it = np.arange(20)
    steps = (it + 1) * 1000
    speed = {"rtw": 8.0, "er": 12.0, "rr": 12.0}.get(method, 10.0)
    curve = level * (1 - np.exp(-(it + 1) / speed * 3)) + 0.03 * rng.standard_normal(20)
    df = pd.DataFrame(
        {"iteration": it, "timesteps": steps, "success_rate": curve, "wall_s": (it + 1) * 3.0 * (seed + 1)}
    )
    df["eval_success_rate"] = np.where(it % 2 == 1, np.clip(curve, 0, 1), np.nan)
    frac = it / 19
    for k, name in enumerate(AUX[task]):
        if method == "er":
            w = np.ones(20)
        elif name == "progress":
            w = 0.45 - 0.15 * frac**2
        elif name == "tilt":
            w = 0.47 + 0.3 * frac * (1 - frac)
        else:
            w = 0.52 + 0.13 * frac + 0.01 * k
        df[f"w_{name}"] = w + 0.005 * rng.standard_normal(20)
        df[f"aux_{name}"] = rng.standard_normal(20)
    df.to_csv(folder / "progress.csv", index=False)


def make_fixture(root: Path, profile: str = "quick", seeds: tuple[int, ...] = (0, 1, 2)) -> Path:
    """A synthetic ``data/`` tree: nav and offroad x (er, rr, rtw, schedule) x seeds, MPPI, the proxy."""
    rng = np.random.default_rng(0)
    for task in ("nav", "offroad"):
        for method in ("er", "rr", "rtw", "schedule"):
            for seed in seeds:
                _write_run(root / profile / task / method / f"seed{seed}", task, method, seed, rng)
        _write_run(root / profile / task / "mppi" / "seed0", task, "mppi", 0, rng, mppi=True)
    for method in ("rtw", "er", "rr"):
        _write_run(root / profile / "offroad_proxy" / method / "seed0", "offroad_proxy", method, 0, rng)
    if profile == "quick":  # one teacher ablation (a real profile of rtw/profiles/ablations) on two seeds
        for seed in (0, 1):
            folder = root / "ablations" / "nav_rtw_updates5" / "nav" / "rtw" / f"seed{seed}"
            _write_run(folder, "nav", "rtw", seed, rng, level=0.3)
    return root


@pytest.fixture(scope="module")
def made(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, list[Path]]:
    root = tmp_path_factory.mktemp("fig")
    data = make_fixture(root / "data")
    make_fixture(root / "data", profile="smoke", seeds=(0,))  # quick must win over smoke
    out = root / "figures"
    return data, out, report.make_all(data, out)


EXPECTED = [
    *(f"{t}.{e}" for t in ("table1_hyperparameters", "table2_results", "table3_proxy") for e in ("md", "csv", "tex")),
    *(f"{f}.{e}" for f in ("fig3_learning_curves", "fig4_weight_evolution") for e in ("png", "pdf")),
    "steps_to_threshold.csv",
    "claims.csv",
    "README.md",
]


def test_every_artefact_exists_and_is_not_empty(made: tuple[Path, Path, list[Path]]) -> None:
    _, out, written = made
    for name in EXPECTED:
        path = out / name
        assert path in written, name
        assert path.stat().st_size > 200, f"{name} is (nearly) empty"
    assert (out / "fig3_learning_curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "fig4_weight_evolution.pdf").read_bytes()[:4] == b"%PDF"


def test_every_task_study_file_has_a_line_in_the_figures_readme() -> None:
    """figures/README.md lists only the stems of ``ARTEFACTS``: each Gymnasium task's table and weights
    figure, and each declared wrong-expert study's table, must be there before its runs write them."""
    from rtw.analysis.wrong_expert import STUDIES
    from rtw.report.gym_benchmarks import BENCHMARKS
    from rtw.report.readmes import ARTEFACTS

    stems = {f"wrong_expert_{task}" for task in STUDIES} | {
        s for b in BENCHMARKS.values() for s in (b.stem, f"fig4_{b.stem}")
    }
    assert stems <= set(ARTEFACTS), stems - set(ARTEFACTS)


def test_make_all_twice_gives_the_same_bytes(made: tuple[Path, Path, list[Path]], tmp_path: Path) -> None:
    """``make figures`` on a clean tree leaves it clean, so every artefact (tables, README,
    PNG and PDF) depends on the data only: no run time, date, software version or absolute path."""
    data, out, _ = made
    again = tmp_path / "again"
    report.make_all(data, again)
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(p.name for p in again.iterdir())
    differing = [n for n in names if (out / n).read_bytes() != (again / n).read_bytes()]
    assert not differing, differing
    for name in names:
        raw = (out / name).read_bytes()
        assert str(data.parent).encode() not in raw, f"{name} records an absolute path"
        if name.endswith(".png"):
            assert b"Software" not in raw and b"matplotlib" not in raw.lower(), name
        if name.endswith(".pdf"):
            assert b"CreationDate" not in raw and b"Producer" not in raw, name


def test_table2_numbers_equal_statistics_of_data(made: tuple[Path, Path, list[Path]]) -> None:
    data, out, _ = made
    t2 = pd.read_csv(out / "table2_results.csv")
    assert set(t2["profile"]) == {"quick"}
    final = results.final_table(data, "quick")
    final = final[final["task"].isin(["nav", "offroad"])]
    checked = 0
    for task in ("nav", "offroad"):
        metrics = [m for m, *_ in report.TABLE2_METRICS[task]]
        agg = results.aggregate(final[final["task"] == task], metrics)
        for _, a in agg.iterrows():
            for metric in metrics:
                row = t2[(t2["task"] == task) & (t2["method"] == a["method"]) & (t2["metric"] == metric)]
                assert len(row) == 1, (task, a["method"], metric)
                row = row.iloc[0]
                scale = 100.0 if metric == "success_rate" else 1.0
                assert row["n_seeds"] == a["n_seeds"]
                np.testing.assert_allclose(row["mean"], a[f"{metric}_mean"] * scale, rtol=1e-12)
                np.testing.assert_allclose(row["std"], a[f"{metric}_std"] * scale, rtol=1e-12, equal_nan=True)
                np.testing.assert_allclose(row["iqm"], a[f"{metric}_iqm"] * scale, rtol=1e-12)
                checked += 1
    assert checked == 2 * 5 * 4  # two tasks x (er, rr, mppi, rtw, schedule) x four metrics
    # independent check of one number straight from the eval.json files
    vals = [
        json.loads((data / "quick" / "nav" / "rtw" / f"seed{s}" / "eval.json").read_text())["summary"]["success_rate"]
        for s in range(3)
    ]
    rtw = t2[(t2["task"] == "nav") & (t2["method"] == "rtw") & (t2["metric"] == "success_rate")].iloc[0]
    assert rtw["mean"] == pytest.approx(100 * np.mean(vals))
    assert rtw["std"] == pytest.approx(100 * np.std(vals, ddof=1))
    assert rtw["paper_mean"] == report.PAPER_TABLE2[("nav", "rtw")]["success_rate"][0]
    # the Markdown shows the same mean ± std
    assert f"{rtw['mean']:.2f} ± {rtw['std']:.2f}" in (out / "table2_results.md").read_text()


def test_steps_to_threshold_and_table3_equal_statistics(made: tuple[Path, Path, list[Path]]) -> None:
    data, out, _ = made
    st = pd.read_csv(out / "steps_to_threshold.csv")
    prog = results.progress_table(data, "quick")
    nav = results.threshold_summary(results.steps_to_threshold(prog[prog["task"] == "nav"], 0.8))
    for _, r in nav.iterrows():
        ours = st[(st["task"] == "nav") & (st["method"] == r["method"])].iloc[0]
        assert ours["n_reached"] == r["n_reached"]
        np.testing.assert_allclose(ours["steps_mean"], r["steps_mean"], equal_nan=True)
    t3 = pd.read_csv(out / "table3_proxy.csv").set_index("method")
    eps = results.episode_table(data, "quick")
    for method in ("rtw", "er", "rr"):
        e = eps[(eps["task"] == "offroad_proxy") & (eps["method"] == method)]
        assert t3.loc[method, "successes"] == int(e["success"].sum())
        assert t3.loc[method, "n_trials"] == len(e)
        assert t3.loc[method, "time_s_mean"] == pytest.approx(e.loc[e["success"] > 0.5, "time_s"].mean())


def test_claims_have_computed_verdicts(made: tuple[Path, Path, list[Path]]) -> None:
    _, out, _ = made
    cl = pd.read_csv(out / "claims.csv").set_index("claim")
    assert set(cl["verdict"]) <= set(report.VERDICTS)
    # the fixture is built so that these verdicts follow: RR never reaches 80 % on nav, the off-road
    # weights follow the paper's pattern, RTW learns faster than ER
    assert cl.loc["Fig. 3 nav: RR fails to reach 80 % success", "verdict"] == "confirmed"
    assert cl.loc["Fig. 4 offroad: progress weight pattern", "verdict"] == "confirmed"
    assert cl.loc["Fig. 4 offroad: tilt weight pattern", "verdict"] == "confirmed"
    assert cl.loc["Fig. 4 offroad: speed and stall weights move together", "verdict"] == "confirmed"
    readme = (out / "README.md").read_text()
    assert "data/quick" in readme and "commit 0123456" in readme
    for name in EXPECTED:
        assert f"`{name}`" in readme, name
    for claim in cl.index:
        assert claim in readme


def test_a_headline_needs_two_seeds_of_each_learner(tmp_path: Path) -> None:
    """One ER seed has no seed-to-seed spread to put in a CI: RTW vs ER is not tested against it as if exact."""
    rng = np.random.default_rng(4)
    for method, seeds in (("rtw", (0, 1, 2)), ("er", (0,))):
        for seed in seeds:
            _write_run(tmp_path / "data" / "smoke" / "nav" / method / f"seed{seed}", "nav", method, seed, rng)
    report.make_all(tmp_path / "data", tmp_path / "figs")
    cl = pd.read_csv(tmp_path / "figs" / "claims.csv").set_index("claim")
    row = cl.loc["Abstract: RTW improves nav success over ER"]
    assert row["verdict"] == "not testable with this data" and "two of each needed" in row["ours"]


def test_missing_tasks_are_stated_not_fatal(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    for seed in (0, 1):
        _write_run(tmp_path / "data" / "smoke" / "nav" / "rtw" / f"seed{seed}", "nav", "rtw", seed, rng)
    written = report.make_all(tmp_path / "data", tmp_path / "figs")
    assert {p.name for p in written} >= set(EXPECTED)
    t2 = (tmp_path / "figs" / "table2_results.md").read_text()
    assert "no offroad results yet" in t2 and "SMOKE" in t2
    assert "no proxy results yet" in (tmp_path / "figs" / "table3_proxy.md").read_text()
    cl = pd.read_csv(tmp_path / "figs" / "claims.csv")
    assert (cl["verdict"] == "not testable with this data").sum() >= 10


def test_no_data_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="no result sets"):
        report.make_all(tmp_path / "nothing", tmp_path / "figs")
    make_fixture(tmp_path / "data", profile="smoke", seeds=(0,))
    with pytest.raises(FileNotFoundError, match="no results for profile 'quick'"):
        report.load(tmp_path / "data", "quick")


def test_ratio_and_wilson_intervals() -> None:
    point, lo, hi = results.ratio_ci([2.0, 2.2, 1.8], [1.0, 1.1, 0.9])
    assert point == pytest.approx(2.0) and lo < 2.0 < hi
    lo, hi = results.wilson_ci(5, 10)
    assert lo == pytest.approx(0.2366, abs=1e-3) and hi == pytest.approx(0.7634, abs=1e-3)


def test_table1_compares_a_profile_with_the_paper(tmp_path: Path) -> None:
    nav, off = report.PAPER_TABLE1["nav"], report.PAPER_TABLE1["offroad"]

    def section(task: str, t: dict, lr_override: float | None = None) -> str:
        lr = t["student.learning_rate"] if lr_override is None else lr_override
        return (
            f"[{task}]\ntotal_timesteps = 1000\n[{task}.student]\nlearning_rate = {lr}\n"
            f"n_epochs = {t['student.n_epochs']}\nbatch_size = {t['student.batch_size']}\n"
            f"n_steps = {t['student.n_steps']}\nnet_arch = {t['student.net_arch (policy)']}\n"
            f"n_envs = {t['student.n_envs']}\n[{task}.teacher]\nlearning_rate = {t['teacher.learning_rate']}\n"
            f"n_epochs = {t['teacher.n_epochs']}\nn_steps = {t['teacher.n_steps']}\n"
        )

    path = tmp_path / "paper.toml"
    sweep = '[sweep]\ntasks = ["nav", "offroad"]\nmethods = ["rtw"]\nseeds = [0]\n'
    path.write_text(sweep + section("nav", nav) + section("offroad", off, lr_override=1e-3))
    t1, notes = report.table1(paper_profile=path)
    assert notes == []
    assert t1[t1["task"] == "nav"]["matches"].all()
    off_rows = t1[t1["task"] == "offroad"].set_index("field")
    assert not off_rows.loc["student.learning_rate", "matches"]
    assert off_rows.drop("student.learning_rate")["matches"].all()
    assert off_rows.loc["teacher.state_size", "paper_profile"] == 9
    missing, notes = report.table1(paper_profile=tmp_path / "nope.toml")
    assert missing["paper_profile"].isna().all() and len(notes) == 2


def test_ablation_table_is_the_statistics_of_its_runs(made: tuple[Path, Path, list[Path]]) -> None:
    data, out, _ = made
    ab = pd.read_csv(out / "ablations.csv")
    row = ab[ab["variant"] == "nav_rtw_updates5"].iloc[0]
    final = results.final_table(data, "ablations/nav_rtw_updates5")
    base = results.final_table(data, "quick")
    base_rtw = base[(base["task"] == "nav") & (base["method"] == "rtw") & base["seed"].isin([0, 1])]
    assert row["change"] == "n_steps = 5" and row["seeds"] == "0 1"
    assert row["success_mean"] == pytest.approx(final["success_rate"].mean())
    assert row["diff_vs_rtw"] == pytest.approx(final["success_rate"].mean() - base_rtw["success_rate"].mean())
    ref = ab[ab["variant"] == "quick: rtw"].iloc[0]
    assert ref["seeds"] == "0 1" and ref["success_mean"] == pytest.approx(base_rtw["success_rate"].mean())
    assert "nav_rtw_updates5" in (out / "ablations.md").read_text()


def test_compute_table_is_the_last_progress_row_of_each_run(made: tuple[Path, Path, list[Path]]) -> None:
    data, out, _ = made
    ct = pd.read_csv(out / "compute_cost.csv")
    row = ct[(ct["profile"] == "quick") & (ct["task"] == "nav")].iloc[0]
    # nav runs of quick: er, rr, rtw, schedule x seeds 0-2; the last row's wall_s is 60 s x (seed + 1)
    assert row["runs"] == 12
    assert row["wall_min_median"] == pytest.approx(2.0) and row["wall_min_high"] == pytest.approx(3.0)
    assert row["wall_h_total"] == pytest.approx(4 * (1 + 2 + 3) / 60)


def test_runs_parked_in_inflight_are_not_results(tmp_path) -> None:
    from rtw.analysis.results import run_folders

    for folder in ("quick/nav/er/seed0", "_inflight/quick/nav/er/seed1"):
        (tmp_path / folder).mkdir(parents=True)
        (tmp_path / folder / "progress.csv").write_text("iteration,timesteps,wall_s\n0,10,1.0\n")
    assert run_folders(tmp_path) == [tmp_path / "quick/nav/er/seed0"]
    assert run_folders(tmp_path / "_inflight", "quick") == [tmp_path / "_inflight/quick/nav/er/seed1"]


def test_make_figures_reproduces_the_committed_tables(tmp_path):
    """``make figures`` on the committed ``data/`` gives the committed ``figures/*.md`` and ``*.csv`` byte for
    byte (``benchmarks/figures_identity.py`` compares two folders likewise)."""
    repo = Path(__file__).resolve().parent.parent
    report.make_all(repo / "data", tmp_path / "figures")
    committed = sorted(p for p in (repo / "figures").iterdir() if p.suffix in (".md", ".csv"))
    assert committed
    for path in committed:
        fresh = tmp_path / "figures" / path.name
        assert fresh.exists(), path.name
        assert fresh.read_bytes() == path.read_bytes(), path.name


def test_weight_landscape_recovers_known_effects(tmp_path: Path) -> None:
    """A 2^3 landscape built so that success = 0.6 + 0.2 collision - 0.1 safety (+ a seed offset): the
    effects are +20, 0 and -10 points and no interaction; RTW's final weights come from its progress."""
    from itertools import product

    from rtw.report import landscape
    from rtw.report.resultset import folders_label

    data = tmp_path / "data"

    def write(profile: str, method: str, seed: int, success: float) -> None:
        folder = data / profile / "nav" / method / f"seed{seed}"
        folder.mkdir(parents=True)
        summary = {"success_rate": success, "time_s": 5.0, "dist_to_goal_m": 1.0, "avg_speed_mps": 1.5}
        (folder / "eval.json").write_text(json.dumps({"summary": summary, "episodes": []}))

    for c, p, s in product((0, 1), repeat=3):
        profile = {(1, 1, 1): "quick", (0, 0, 0): "quick"}.get((c, p, s), f"landscape/nav_landscape_c{c}_p{p}_s{s}")
        method = {(1, 1, 1): "er", (0, 0, 0): "primary_only"}.get((c, p, s), "er")
        for seed in range(3):
            write(profile, method, seed, 0.6 + 0.2 * c - 0.1 * s + 0.01 * seed)
    for seed in range(3):
        write("quick", "half", seed, 0.7)
        folder = data / "quick" / "nav" / "rtw" / f"seed{seed}"
        folder.mkdir(parents=True)
        pd.DataFrame(
            {"iteration": [0, 1], "w_collision": [0.5, 0.9], "w_progress": [0.5, 0.1], "w_safety": [0.5, 0.3]}
        ).to_csv(folder / "progress.csv", index=False)
    runs = landscape.landscape_runs(data)
    table = landscape.landscape_table(runs)
    assert len(table) == 9 and table.iloc[0]["weights"] == "(1, 0, 0)" and (table["n_seeds"] == 3).all()
    assert table.iloc[0]["success_mean"] == pytest.approx(0.81)
    effects = landscape.factorial_effects(runs).set_index("effect")
    assert effects.loc["collision", "effect_mean"] == pytest.approx(0.2)
    assert effects.loc["progress", "effect_mean"] == pytest.approx(0.0, abs=1e-12)
    assert effects.loc["safety", "effect_mean"] == pytest.approx(-0.1)
    assert effects.loc[effects["order"] > 1, "effect_mean"].abs().max() < 1e-12
    rtw_w = landscape.rtw_final_weights(data)
    assert rtw_w[["w_collision", "w_progress", "w_safety"]].to_numpy().tolist() == [[0.9, 0.1, 0.3]] * 3
    note = landscape.landscape_note(table, landscape.factorial_effects(runs), rtw_w)
    assert "Best fixed weighting: (1, 0, 0) at 81.0 %" in note and "collision +20.0" in note
    assert "next (1, 1, 0) at 81.0 % (their CIs overlap)" in note
    one_seed = landscape.landscape_table(runs[runs["seed"] == 0])  # no CIs: nothing said of their overlap
    assert "next (1, 1, 0) at 80.0 %." in landscape.landscape_note(one_seed, effects.iloc[:0], rtw_w)
    # the footer names the result sets drawn from, not the base profile alone
    label = folders_label(data, landscape.source_folders(data, runs, [0, 1, 2]))
    assert label.startswith("data/landscape/nav_landscape_c0_p0_s1 (nav er), ")
    assert "nav_landscape_c1_p1_s0 (nav er)" in label
    assert "data/quick (nav er, half, primary_only, rtw); seeds 0, 1, 2; no provenance.json" in label
    # bars from 0; the legend, above the panel, names the colours and RTW's final weights, and covers no bar
    fig = landscape.plot_landscape(table, landscape.factorial_effects(runs), rtw_w, pd.Series([0.7, 0.8, 0.75]))
    fig.canvas.draw()
    ax = fig.axes[0]
    assert ax.get_ylim() == (0.0, 100.0)
    legend = ax.get_legend()
    texts = " ".join(t.get_text() for t in legend.get_texts())
    for name in (
        "ER (expert's weights)",
        "Half",
        "primary only",
        "other corners",
        "final weights (mean): (0.9, 0.1, 0.3)",
    ):
        assert name in texts, name
    assert legend.get_window_extent().y0 >= ax.get_window_extent().y1
    assert not [t for t in ax.texts if "weights" in t.get_text()]  # nothing written over the bars


def test_misspecified_table_pairs_rtw_and_er_by_seed(tmp_path: Path) -> None:
    from rtw.report import misspecified

    data = tmp_path / "data"
    for profile, method, levels in (
        ("misspecified/nav_misspecified", "er", [0.2, 0.3, 0.1]),
        ("misspecified/nav_misspecified", "rtw", [0.6, 0.7, 0.5]),
    ):
        for seed, level in enumerate(levels):
            folder = data / profile / "nav" / method / f"seed{seed}"
            folder.mkdir(parents=True)
            (folder / "eval.json").write_text(json.dumps({"summary": {"success_rate": level}, "episodes": []}))
            progress = {"iteration": [0, 1], "timesteps": [10, 20], "w_safety": [0.5, 0.1], "success_rate": [0.2, 0.0]}
            pd.DataFrame(progress).to_csv(folder / "progress.csv", index=False)
    t = misspecified.misspecified_table(data)
    rtw = t[t["method"] == "rtw"].iloc[0]
    assert rtw["n_seeds"] == 3 and rtw["mean"] == pytest.approx(0.6)
    assert rtw["rtw_minus_er"] == pytest.approx(0.4) and rtw["diff_ci_low"] > 0
    assert np.isnan(t[t["method"] == "er"].iloc[0]["rtw_minus_er"])
    fig = misspecified.plot_wrong_term_weight(data)
    (line,) = [ln for ln in fig.axes[0].get_lines() if ln.get_linewidth() > 1.5]
    np.testing.assert_allclose(line.get_ydata(), [0.5, 0.1])
    (success,) = [ln for ln in fig.axes[1].get_lines() if ln.get_linewidth() > 1.5]  # the teacher's reward
    np.testing.assert_allclose(success.get_ydata(), [0.2, 0.0])


def test_misspecified_figure_smooths_the_weights_and_keeps_its_legend_off_them(tmp_path: Path) -> None:
    from rtw.report import misspecified

    data = tmp_path / "data"
    rng = np.random.default_rng(0)
    for profile in ("misspecified/nav_misspecified", "quick"):
        for seed in range(2):
            folder = data / profile / "nav" / "rtw" / f"seed{seed}"
            folder.mkdir(parents=True)
            n = 300
            w = np.clip(0.5 + 0.4 * rng.standard_normal(n), 0, 1)  # the teacher's jittery samples
            progress = {"iteration": range(n), "timesteps": 1000 * np.arange(1, n + 1), "w_safety": w}
            pd.DataFrame(progress | {"success_rate": np.linspace(0, 0.8, n)}).to_csv(
                folder / "progress.csv", index=False
            )
    fig = misspecified.plot_wrong_term_weight(data)
    bold = [ln for ln in fig.axes[0].get_lines() if ln.get_linewidth() > 1.5]
    faint = [ln for ln in fig.axes[0].get_lines() if ln.get_linewidth() < 1.0]
    assert len(bold) == 2 and len(faint) == 4
    for line in bold:  # the mean over seeds, as a running mean over 1/30 of training: far steadier than a seed
        assert np.std(line.get_ydata()) < 0.3 * np.std(faint[0].get_ydata())
    assert fig.axes[0].get_legend() is None and fig.axes[1].get_legend() is not None


def test_fig3_legend_sits_below_the_axis_labels(made: tuple[Path, Path, list[Path]]) -> None:
    data, _, _ = made
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from rtw.report.plots import plot_learning_curves

    fig = plot_learning_curves(report.load(data))
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    (legend,) = fig.legends
    renderer = canvas.get_renderer()
    lowest = min(ax.get_tightbbox(renderer).y0 for ax in fig.axes)
    assert legend.get_window_extent(renderer).y1 < lowest


def test_the_offroad_paper_set_gets_its_own_calibration_and_table2_beside_the_shown_set(tmp_path: Path) -> None:
    """data/offroad_paper (the task as the paper specifies it) is shown beside the quick set as it fills:
    its calibration, with the one-run target of 45 min, and Table II's off-road rows of its finished runs."""
    from rtw.report.offroad import write_offroad_tables

    rng = np.random.default_rng(0)
    data = tmp_path / "data"
    for method in ("er", "heuristic"):
        _write_run(data / "offroad_paper" / "offroad" / method / "seed0", "offroad", method, 0, rng, level=0.3)
    _write_run(data / "offroad_paper" / "offroad" / "mppi" / "seed0", "offroad", "mppi", 0, rng, mppi=True)
    out = tmp_path / "figures"
    out.mkdir()
    names = {p.name for p in write_offroad_tables(data, out, "quick")}
    assert {"offroad_paper_calibration.md", "table2_offroad_paper.md"} <= names
    assert "offroad_calibration.md" not in names and "table2_offroad_v1.md" not in names  # no such sets here
    assert "<= 45 min" in (out / "offroad_paper_calibration.md").read_text()
    table = (out / "table2_offroad_paper.md").read_text()
    assert "| ER | 1 |" in table and "| RTW | 0 | no data" in table


def test_offroad_panels_of_two_result_sets_side_by_side(tmp_path: Path) -> None:
    """fig3/fig4_offroad_paper: the shown set's off-road panel beside the offroad_paper set's, each from its
    own runs (the panel titles count each set's seeds)."""
    from rtw.report.build import Report, offroad_paper_figures

    data = make_fixture(tmp_path / "data", seeds=(0, 1, 2))
    rng = np.random.default_rng(1)
    for method in ("er", "rtw"):
        _write_run(data / "offroad_paper" / "offroad" / method / "seed0", "offroad", method, 0, rng, level=0.3)
    out = tmp_path / "figures"
    out.mkdir()
    r = Report(report.load(data, "quick"), data, out)
    offroad_paper_figures(r)
    assert {p.name for p in r.written} == {f"fig{n}_offroad_paper.{e}" for n in (3, 4) for e in ("png", "pdf")}
    from rtw.report.plots import plot_learning_curves, plot_weight_evolution, task_panels

    paper = report.load(data, "offroad_paper")
    panels = [(r.rs, "offroad", "rock fields"), (paper, "offroad", "as the paper")]
    fig3 = plot_learning_curves(r.rs, panels=panels)
    assert [ax.get_title() for ax in fig3.axes[:2]] == ["rock fields (3 seeds)", "as the paper (1 seed)"]
    fig4 = plot_weight_evolution(r.rs, panels=panels)
    assert [ax.get_title() for ax in fig4.axes] == [
        "rock fields: RTW weights (3 seeds)",
        "as the paper: RTW weights (1 seed)",
    ]
    assert len(task_panels(r.rs)) == 2  # nav and off-road of the shown set: Fig. 3 as before


def test_an_ablations_difference_is_on_the_seeds_both_sides_have(tmp_path: Path) -> None:
    """An ablation seed the base set lacks (seed 5 here; quick has 0-2) is in the ablation's own mean but not in
    its difference to the base RTW, which pairs like with like."""
    from rtw.report.tables import ablation_table

    data = make_fixture(tmp_path / "data")
    folder = data / "ablations" / "nav_rtw_updates5" / "nav" / "rtw" / "seed5"
    _write_run(folder, "nav", "rtw", 5, np.random.default_rng(3), level=0.95)
    row = ablation_table(data, "quick").set_index("variant").loc["nav_rtw_updates5"]
    ab = results.final_table(data, "ablations/nav_rtw_updates5").set_index("seed")["success_rate"]
    base = results.final_table(data, "quick")
    base = base[(base["task"] == "nav") & (base["method"] == "rtw")].set_index("seed")["success_rate"]
    assert row["seeds"] == "0 1 5" and row["success_mean"] == pytest.approx(ab.mean())
    assert row["diff_vs_rtw"] == pytest.approx(ab.loc[[0, 1]].mean() - base.loc[[0, 1]].mean())


def test_an_ablation_of_another_base_profile_is_not_set_beside_this_ones_rtw(tmp_path: Path) -> None:
    """offroad_rtw_signal extends offroad_paper (another student and budget): the quick set's ablation table
    leaves it out instead of calling its difference to quick's RTW an ablation."""
    from rtw.report.tables import ablation_table

    data = make_fixture(tmp_path / "data")
    rng = np.random.default_rng(2)
    _write_run(data / "ablations" / "offroad_rtw_signal" / "offroad" / "rtw" / "seed0", "offroad", "rtw", 0, rng)
    table = ablation_table(data, "quick")
    assert "offroad_rtw_signal" not in set(table["variant"]) and "nav_rtw_updates5" in set(table["variant"])
    assert set(table["task"]) == {"nav"}  # nor reference rows of quick's off-road runs for it


def test_paired_by_instance_pairs_terrains_and_matches_seeds() -> None:
    """a minus b per terrain (mean over each side's seeds), then the mean with a CI over terrains; two learners
    on their common seeds only, a learner against a once-evaluated baseline on all its seeds."""
    import pandas as pd

    from rtw.analysis.results import paired_by_instance
    from rtw.report.offroad import paired_display, paired_table

    rows = []
    for terrain in range(4):
        rows.append({"method": "heuristic", "seed": 0, "instance": terrain, "success": float(terrain == 0)})
        for seed in (0, 1):
            rows.append({"method": "er", "seed": seed, "instance": terrain, "success": float(terrain < 2)})
        for seed in (0, 1, 2):  # seed 2 of RTW has no ER twin: left out against ER
            rows.append({"method": "rtw", "seed": seed, "instance": terrain, "success": float(seed == 2)})
    episodes = pd.DataFrame(rows)
    er_h = paired_by_instance(episodes, "er", "heuristic", common_seeds=False)
    assert (er_h["seeds_a"], er_h["seeds_b"], er_h["instances"]) == ([0, 1], [0], 4)
    assert er_h["difference"] == pytest.approx(0.25)  # terrain 1 only: ER 1, heuristic 0
    assert er_h["ci95"][0] <= 0.25 <= er_h["ci95"][1]
    rtw_er = paired_by_instance(episodes, "rtw", "er")
    assert rtw_er["seeds_a"] == [0, 1] and rtw_er["difference"] == pytest.approx(-0.5)
    assert paired_by_instance(episodes, "rtw", "er", common_seeds=False)["difference"] == pytest.approx(1 / 3 - 0.5)
    none = paired_by_instance(episodes, "rr", "er")
    assert none["instances"] == 0 and np.isnan(none["difference"])
    # one seed solves every terrain, the other none: over terrains no doubt is left, over seeds all of it
    split = pd.DataFrame(
        [{"method": "er", "seed": k, "instance": t, "success": float(k == 0)} for k in (0, 1) for t in range(20)]
        + [{"method": "heuristic", "seed": 0, "instance": t, "success": 0.0} for t in range(20)]
    )
    p = paired_by_instance(split, "er", "heuristic", common_seeds=False)
    assert p["difference"] == pytest.approx(0.5) and p["ci95"] == [0.5, 0.5]
    assert p["ci95_seeds_instances"] == [0.0, 1.0]
    # a terrain that one seed lacks is not paired (each terrain averages the same seeds)
    ragged = episodes[~((episodes["method"] == "er") & (episodes["seed"] == 1) & (episodes["instance"] == 3))]
    assert paired_by_instance(ragged, "er", "heuristic", common_seeds=False)["instances"] == 3
    table = paired_table(episodes)
    assert [(r.a, r.b) for r in table.itertuples()] == [("rtw", "er"), ("er", "heuristic"), ("rtw", "heuristic")]
    shown = paired_display(table)
    assert shown.iloc[0]["Comparison"] == "RTW − ER" and shown.iloc[0]["Success difference (points)"] == "-50.0"
    assert shown.iloc[2]["Runs"] == "seeds 0-2 / evaluated once"


def test_the_seed_by_seed_table_shows_each_run_and_rtws_weights_at_both_ends(tmp_path: Path) -> None:
    """Per run: success and failure rates, minutes, and RTW's mean weight over its first and last 20
    iterations; baselines evaluated once are not training runs and are left out."""
    from rtw.report.offroad import seeds_display, seeds_table

    rng = np.random.default_rng(0)
    root = tmp_path / "offroad_paper"
    for method in ("er", "rtw", "mppi"):
        _write_run(root / "offroad" / method / "seed1", "offroad", method, 1, rng, mppi=method == "mppi")
    it = np.arange(50)
    progress = pd.DataFrame(
        {
            "iteration": it,
            "timesteps": (it + 1) * 1000,
            "wall_s": (it + 1) * 6.0,
            "cpu_s": (it + 1) * 3.0,
            "eval_success_rate": np.where(it >= 40, 0.5, 0.1),
            "w_progress": np.where(it < 20, 0.2, 0.9),
            "w_tilt": np.where(it < 30, 0.6, 0.1),
        }
    )
    progress.to_csv(root / "offroad" / "rtw" / "seed1" / "progress.csv", index=False)
    t = seeds_table(root)
    assert list(zip(t["method"], t["seed"], strict=True)) == [("er", 1), ("rtw", 1)]
    rtw = t[t["method"] == "rtw"].iloc[0]
    assert (rtw["w_progress_first"], rtw["w_progress_last"]) == pytest.approx((0.2, 0.9))
    assert (rtw["w_tilt_first"], rtw["w_tilt_last"]) == pytest.approx((0.6, 0.1))
    assert (rtw["wall_min"], rtw["cpu_min"], rtw["heldout_last_fifth"]) == pytest.approx((5.0, 2.5, 0.5))
    er = t[t["method"] == "er"].iloc[0]
    assert np.isnan(er["w_progress_first"]) and 0.0 <= er["success"] <= 1.0
    shown = seeds_display(t)
    assert shown.iloc[1]["w progress"] == "0.20 → 0.90" and shown.iloc[0]["w progress"] == "–"
    assert shown.iloc[1]["CPU (min)"] == "2" and shown.iloc[1]["Method"] == "RTW"


def test_the_seed_count_rule_asks_for_ten_seeds_only_when_er_and_rtw_overlap_at_five() -> None:
    from rtw.report.offroad import seed_count_rule

    def runs(er: list[float], rtw: list[float]) -> pd.DataFrame:
        rows = [("er", x) for x in er] + [("rtw", x) for x in rtw]
        return pd.DataFrame(rows, columns=["method", "success"])

    close, apart = [0.10, 0.14, 0.18, 0.12, 0.16], [0.60, 0.62, 0.64, 0.61, 0.63]
    assert "applies at 5 seeds" in seed_count_rule(runs(close[:3], close[:4]))
    assert seed_count_rule(runs(close, close)).endswith("overlap: the issue's rule asks for 10 seeds of ER and of RTW.")
    assert seed_count_rule(runs(close, apart)).endswith("do not overlap: the issue's rule asks for no more seeds.")
    assert seed_count_rule(runs(close * 2, close * 2)).endswith("both have the rule's 10 seeds.")
    assert "needs ≥ 2 seeds" in seed_count_rule(runs(close, [0.1]))


def test_table3_labels_the_proxy_runs_measured_before_the_friction_fix(tmp_path: Path) -> None:
    """Proxy results without ``terrain_friction`` (before 2026-12-22) are counted in Table III's label."""
    from rtw.report.resultset import proxy_friction_note
    from rtw.runs.files import write_json

    for seed, fixed in ((0, False), (1, True)):
        folder = tmp_path / "quick" / "offroad_proxy" / "er" / f"seed{seed}"
        folder.mkdir(parents=True)
        write_json(folder / "eval.json", {"episodes": [], **({"terrain_friction": "base"} if fixed else {})})
    assert "before the proxy's friction fix of 2026-12-22 (1 of 2 proxy runs)" in proxy_friction_note(tmp_path, "quick")
    write_json(tmp_path / "quick" / "offroad_proxy" / "er" / "seed0" / "eval.json", {"terrain_friction": "base"})
    assert proxy_friction_note(tmp_path, "quick") == ""


def test_the_offroad_paper_set_gets_a_table3_of_its_proxy_runs(tmp_path: Path) -> None:
    """table3_offroad_paper: the proxy trials of that set's students, pooled per method, labelled by the
    proxy runs it draws from."""
    import shutil

    from rtw.report.offroad import write_offroad_tables
    from rtw.runs.files import read_json

    data = tmp_path / "data"
    src = Path(__file__).resolve().parents[1] / "data" / "offroad_paper" / "offroad_proxy"
    shutil.copytree(src, data / "offroad_paper" / "offroad_proxy")
    out = tmp_path / "figures"
    out.mkdir()
    assert "table3_offroad_paper.md" in {p.name for p in write_offroad_tables(data, out, "quick")}
    text = (out / "table3_offroad_paper.md").read_text()
    for method, label in (("er", "ER"), ("rtw", "RTW")):
        episodes = [e for f in sorted((src / method).glob("seed*/eval.json")) for e in read_json(f)["episodes"]]
        wins = sum(e["success"] > 0.5 for e in episodes)
        assert f"| {label} | {wins}/{len(episodes)} |" in text
    assert "offroad_proxy" in text.splitlines()[2]  # the label names the proxy runs, not the students'


def test_the_chosen_wrong_expert_gets_its_own_table_and_figure(
    tmp_path: Path, walker_candidate_returns: tuple[float, ...]
) -> None:
    """Once the rule has chosen a Walker2d wrong expert (here the control cost x100, hand-built ER results),
    its study is reported by the forward return, with w = 0.5, and the figure draws RTW's weight on ctrl."""
    from rtw.analysis.wrong_expert import STUDIES
    from rtw.report import beyond, misspecified

    data, study = tmp_path / "data", STUDIES["walker"]

    def run(profile: str, method: str, seed: int, forward: float, w: float | None = None) -> None:
        folder = data / profile / "walker" / method / f"seed{seed}"
        folder.mkdir(parents=True)
        (folder / "eval.json").write_text(json.dumps({"summary": {"primary_return": forward}, "episodes": []}))
        if w is not None:
            progress = {"iteration": [0, 1], "timesteps": [512, 1024], "w_ctrl": [0.5, w], "primary_mean": [0.1, 0.3]}
            pd.DataFrame(progress).to_csv(folder / "progress.csv", index=False)

    assert misspecified.chosen_studies(data) == []
    for seed in (0, 1):
        run(study.correct, "er", seed, 1000.0)
        for candidate, forward in zip(study.candidates, walker_candidate_returns, strict=True):
            run(candidate.profile, "er", seed, forward)
    (chosen,) = misspecified.chosen_studies(data)
    assert (chosen.profile, chosen.term, chosen.methods) == (study.study, "ctrl", ("er", "rtw", "half"))
    for seed in (5, 6, 7):
        run(study.study, "er", seed, 400.0 + seed)
        run(study.study, "half", seed, 600.0)
        run(study.study, "rtw", seed, 700.0 + seed, w=0.1)
    table = misspecified.misspecified_table(data, study=chosen)
    rtw = table[(table["profile"] == study.study) & (table["method"] == "rtw")].iloc[0]
    assert rtw["rtw_minus_er"] == pytest.approx(300.0) and rtw["mean"] == pytest.approx(706.0)
    assert set(table["method"]) == {"er", "rtw", "half"} and (table["profile"] == study.correct).sum() == 1
    shown = misspecified.misspecified_display(table)
    assert "Forward return [95 % CI]" in shown and "w = 0.5" in set(shown["Method"])
    # one seed a side: the difference is shown, its interval (undefined) as dashes, not as nan
    one = misspecified.misspecified_display(table.assign(diff_ci_low=np.nan, diff_ci_high=np.nan))
    assert "+300.0 [–, –]" in set(one["RTW − ER (return) [95 % CI]"])
    fig = misspecified.plot_wrong_term_weight(data, study=chosen)
    (line,) = [ln for ln in fig.axes[0].get_lines() if ln.get_linewidth() > 1.5]
    np.testing.assert_allclose(line.get_ydata(), [0.5, 0.1])
    verdicts = beyond.beyond_table(data).set_index(["a_profile", "a_method", "b_method"])
    assert verdicts.loc[(study.study, "rtw", "er"), "verdict"] == "better"
    assert verdicts.loc[(study.study, "rtw", "half"), "diff"] == pytest.approx(106.0)
    assert verdicts.loc[(study.study, "half", "er"), "diff"] == pytest.approx(194.0)  # 600 - mean(405, 406, 407)


def test_the_paper_tasks_table_says_how_many_declared_runs_are_finished(tmp_path: Path) -> None:
    from rtw.report.offroad import sweep_state
    from rtw.sweep.profiles import load_profile

    p = load_profile("offroad_paper")
    train = [j for j in p.jobs() if j.kind == "train"]
    assert sweep_state(tmp_path, "offroad_paper").startswith(f"Its sweep is in progress: 0 of the {len(train)}")
    for j in train[:-1]:
        j.folder(tmp_path, p.result_set).mkdir(parents=True)
        (j.folder(tmp_path, p.result_set) / "eval.json").write_text("{}")
    assert f"{len(train) - 1} of the {len(train)} training runs" in sweep_state(tmp_path, "offroad_paper")
    last = train[-1].folder(tmp_path, p.result_set)
    last.mkdir(parents=True)
    (last / "eval.json").write_text("{}")
    assert sweep_state(tmp_path, "offroad_paper").startswith(f"All {len(train)} training runs")
    proxies = [j for j in p.jobs() if j.kind == "proxy"]
    assert f"0 of its {len(proxies)} Table III proxy runs" in sweep_state(tmp_path, "offroad_paper")
    proxies[0].folder(tmp_path, p.result_set).mkdir(parents=True)
    (proxies[0].folder(tmp_path, p.result_set) / "eval.json").write_text("{}")
    assert f"1 of its {len(proxies)} Table III proxy runs" in sweep_state(str(tmp_path), "offroad_paper")
