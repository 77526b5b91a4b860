"""``rtw.analysis.teacher_signal``: the power analysis of the teacher's signal, on progress tables whose effect
is known."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from rtw.analysis import teacher_signal as ts
from rtw.report.resultset import bootstrap_footer
from rtw.report.teacher_signal import (
    CENTRED_TEACHER,
    detectable_effect,
    drift_display,
    drift_sources,
    write_teacher_signal,
)

TERMS = ("collision", "progress", "safety")
SIGMA_E = 0.18


def synthetic_run(seed: int, slope: float, n: int = 400, sigma_s: float = 0.03) -> pd.DataFrame:
    """A ``progress.csv`` laid out as the teacher logs it: ``w_t = mu_t + e_t`` with a policy mean ``mu_t``
    that jumps about (so a misaligned mean would not cancel), ``teacher_mean_w<k>`` of row ``t`` = ``mu_t+1``
    (the mean of the next decision), and a success rate that every past perturbation moves for good:
    ``s_t = 0.5 + slope * sum_{tau < t} sum_k e_tau,k + noise``. The effect of one typical perturbation on
    the success ``k`` iterations later is ``slope * SIGMA_E`` at every lag."""
    rng = np.random.default_rng([seed, 26])
    mu = rng.uniform(0.3, 0.7, (n + 1, len(TERMS)))
    e = rng.normal(0, SIGMA_E, (n, len(TERMS)))
    w = mu[:n] + e
    drift = np.concatenate([[0.0], np.cumsum(e.sum(axis=1))[:-1]])
    success = 0.5 + slope * drift + rng.normal(0, sigma_s, n)
    df = pd.DataFrame({"iteration": np.arange(n), "timesteps": 1000 * (np.arange(n) + 1), "success_rate": success})
    for k, term in enumerate(TERMS):
        df[f"w_{term}"] = w[:, k]
    for k in range(len(TERMS)):
        df[f"teacher_mean_w{k}"] = mu[1 : n + 1, k]
    df["teacher_n_updates"] = (np.arange(n)) // 10
    return df


def test_exploration_noise_uses_the_mean_logged_one_row_earlier() -> None:
    rng = np.random.default_rng(0)
    mu = rng.uniform(0.2, 0.8, (11, 3))
    e = rng.normal(0, 0.1, (10, 3))
    df = pd.DataFrame({f"w_{t}": mu[:10, k] + e[:, k] for k, t in enumerate(TERMS)})
    for k in range(3):
        df[f"teacher_mean_w{k}"] = mu[1:, k]
    noise = ts.exploration_noise(df)
    assert ts.weight_terms(df) == list(TERMS)
    assert np.isnan(noise[0]).all()
    np.testing.assert_allclose(noise[1:], e[1:], atol=1e-12)
    assert np.isnan(ts.exploration_noise(df[[f"w_{t}" for t in TERMS]])).all()  # no teacher columns
    assert ts.success_change(np.arange(5.0), 2).tolist() == [2.0, 2.0, 2.0]
    assert ts.success_change(np.arange(3.0), 10).size == 0  # a run shorter than the lag (smoke)
    short = ts.signal_table([synthetic_run(0, 0.0, n=4)])  # fewer than 3 pairs at every lag: no estimate, no error
    assert short["slope"].isna().all() and (short["n"] < 3).all()


def test_a_known_effect_is_covered_by_the_bound_and_detected() -> None:
    slope = 0.01 / SIGMA_E  # one typical perturbation moves success by 0.01 for good
    runs = [synthetic_run(seed, slope) for seed in range(5)]
    table = ts.signal_table(runs)
    pooled = table[table["position"] == ts.POOLED]
    assert list(pooled["lag"]) == list(ts.LAGS)
    assert (pooled["n_transitions"].iloc[0], pooled["n"].iloc[0]) == (5 * 398, 3 * 5 * 398)  # row 0 has no mean
    true = slope * pooled["sigma_e"]
    assert (pooled["bound"] >= true).all(), pooled[["lag", "effect", "bound"]]
    assert ((pooled["effect_low"] <= true) & (true <= pooled["effect_high"])).sum() >= 9
    assert (pooled["z"] > 2).all()  # detected at every lag with 5 x 400 decisions
    np.testing.assert_allclose(pooled["sigma_e"], SIGMA_E, rtol=0.05)
    per = table[(table["position"] != ts.POOLED) & (table["lag"] == 1)]
    assert set(per["position"]) == set(TERMS)
    assert (np.abs(per["slope"] - slope) < 3 * per["se"]).all()


def test_no_effect_gives_a_bound_near_zero_and_no_large_z() -> None:
    runs = [synthetic_run(seed, 0.0) for seed in range(5)]
    table = ts.signal_table(runs)
    pooled = table[table["position"] == ts.POOLED]
    assert (pooled["z"].abs() < 3).all(), pooled[["lag", "z"]]
    # 5 x 400 decisions at a success noise of 0.03 bound one perturbation's effect to ~4 SE = 0.002 (the
    # known-effect test's 0.01 is five times that)
    sd_effect = ts.reward_noise(runs) / np.sqrt(pooled["n"].iloc[0])
    assert pooled["bound"].max() < 5 * sd_effect < 0.003
    assert (table["bound"] < 0.005).all()  # each weight alone too


def test_z_is_calibrated_when_there_is_no_effect() -> None:
    """|z| > 2 in about 4.6 % of the tests of w-independent tables (not in none: a test at |z| > 2 fires by
    chance that often), although the success changes of neighbouring lags and iterations overlap."""
    z = np.concatenate(
        [ts.signal_table([synthetic_run(100 + rep, 0.0), synthetic_run(200 + rep, 0.0)])["z"] for rep in range(30)]
    )
    assert 0.02 < np.mean(np.abs(z) > 2) < 0.08
    assert abs(np.std(z) - 1) < 0.1


def test_transitions_needed_is_the_two_sided_power_formula() -> None:
    k = sps.norm.ppf(0.975) + sps.norm.ppf(0.8)
    assert ts.transitions_needed(0.0035, 0.048) == pytest.approx((k * 0.048 / 0.0035) ** 2)
    assert ts.transitions_needed(1.0, 1.0) == pytest.approx(7.849, abs=1e-3)
    assert ts.transitions_needed(0.0035, 0.048) == pytest.approx(1476, abs=1)
    assert np.isnan(ts.transitions_needed(0.0, 0.05))
    assert detectable_effect(ts.transitions_needed(0.004, 0.05), 0.05) == pytest.approx(0.004)


def test_reward_noise_is_the_std_of_consecutive_differences() -> None:
    runs = [synthetic_run(seed, 0.0) for seed in range(3)]
    diffs = np.concatenate([np.diff(r["success_rate"]) for r in runs])
    assert ts.reward_noise(runs) == pytest.approx(np.std(diffs, ddof=1))
    assert ts.reward_noise(runs) == pytest.approx(0.03 * np.sqrt(2), rel=0.05)


def _write_data(root: Path, started: str, slope: float = 0.0, seeds: int = 3) -> Path:
    for seed in range(seeds):
        folder = root / "quick" / "nav" / "rtw" / f"seed{seed}"
        folder.mkdir(parents=True)
        synthetic_run(seed, slope, n=120).to_csv(folder / "progress.csv", index=False)
        config = {"task": "nav", "method": "rtw", "seed": seed, "teacher": {"reward_lag": 1}}
        (folder / "config.json").write_text(json.dumps(config))
        prov = {"git_commit": "0123456789abcdef", "git_dirty": False, "started": started}
        (folder / "provenance.json").write_text(json.dumps(prov))
    return root


def test_teacher_signal_of_a_result_set_and_its_report(tmp_path: Path) -> None:
    data = _write_data(tmp_path / "data", "2026-12-13T20:00:00+0000")
    summary, detail = ts.teacher_signal(data, "quick")
    assert list(summary["task"]) == ["nav"]  # no off-road runs: no row, no error
    row = summary.iloc[0]
    assert (row["n_runs"], row["K"], row["transitions"], row["updates"]) == (3, 3, 119, 11)
    assert row["n_tests"] == len(ts.LAGS) and row["n_tests_position"] == 3 * len(ts.LAGS)
    pooled = detail[detail["position"] == ts.POOLED]
    assert row["bound"] == pytest.approx(pooled["bound"].max())
    assert row["needed"] == pytest.approx(ts.transitions_needed(row["bound"], row["sigma_r"]))
    out = tmp_path / "figures"
    out.mkdir()
    written, shown = write_teacher_signal(data, out, "quick")
    assert {p.name for p in written} == {f"teacher_signal.{e}" for e in ("csv", "md", "tex", "png", "pdf")}
    md = (out / "teacher_signal.md").read_text()
    assert "7.85 (σ_r / b)²" in md and "predate the teacher's bootstrap fix" in md
    assert "## The teacher's drift over training" in md and "benchmarks/teacher_drift.py" in md
    assert len(shown) == 1 and pd.read_csv(out / "teacher_signal.csv")["task"].eq("nav").all()


def test_another_result_set_gets_its_own_files_and_title(tmp_path: Path) -> None:
    data = _write_data(tmp_path / "data", "2026-12-19T20:00:00+0000", seeds=2)
    out = tmp_path / "figures"
    out.mkdir()
    written, shown = write_teacher_signal(data, out, "quick", "teacher_signal_other", "The other set")
    assert {p.name for p in written} == {f"teacher_signal_other.{e}" for e in ("csv", "md", "tex", "png", "pdf")}
    assert not (out / "teacher_signal.md").exists()
    md = (out / "teacher_signal_other.md").read_text()
    assert md.startswith("# The other set") and "predate the teacher's bootstrap fix" not in md
    assert list(shown["n_runs"]) == [2]


def test_runs_without_the_teachers_mean_are_stated_not_fatal(tmp_path: Path) -> None:
    data = _write_data(tmp_path / "data", "2026-12-13T20:00:00+0000", seeds=1)
    run = data / "quick" / "nav" / "rtw" / "seed0" / "progress.csv"
    df = pd.read_csv(run)
    df.drop(columns=[c for c in df.columns if c.startswith("teacher_mean")]).to_csv(run, index=False)
    summary, detail = ts.teacher_signal(data, "quick")
    assert summary.empty and detail.empty and "task" in detail.columns
    out = tmp_path / "figures"
    out.mkdir()
    written, _ = write_teacher_signal(data, out, "quick")
    assert len(written) == 5 and "no RTW runs with the teacher's mean logged" in (out / "teacher_signal.md").read_text()


def test_the_bootstrap_label_names_only_runs_started_before_the_fix(tmp_path: Path) -> None:
    old = _write_data(tmp_path / "old", "2026-12-18T09:00:00+0000", seeds=2)
    new = _write_data(tmp_path / "new", "2026-12-18T13:00:00+0000", seeds=2)
    old_runs = sorted((old / "quick" / "nav" / "rtw").iterdir())
    new_runs = sorted((new / "quick" / "nav" / "rtw").iterdir())
    assert "all 2 RTW runs shown, data/quick" in bootstrap_footer(old, old_runs)
    assert bootstrap_footer(new, new_runs) == ""
    assert bootstrap_footer(old, [old / "quick" / "nav" / "er" / "seed0"]) == ""  # no RTW run, no label
    mixed = bootstrap_footer(tmp_path, [*old_runs, *new_runs])
    assert mixed.startswith("RTW runs predate") and "2 of 4 RTW runs" in mixed


def test_policy_drift_is_last_tenth_minus_first_tenth_of_the_logged_mean() -> None:
    def run_of(n: int) -> pd.DataFrame:
        run = synthetic_run(0, 0.0, n=n)
        run["teacher_mean_w0"] = np.linspace(0.2, 0.7, n)  # rises
        run["teacher_mean_w1"] = 0.5  # flat
        run["teacher_mean_w2"] = np.linspace(0.6, 0.4, n)  # falls
        return run

    long, short = run_of(50), run_of(30)  # windows of 5 and 3 rows
    gap = long.copy()
    gap.loc[:4, "teacher_mean_w1"] = np.nan  # its first tenth logged no mean: left out
    d = ts.policy_drift([long, long.drop(columns=["teacher_mean_w2"]), short, gap])
    assert set(d["run"]) == {0, 2} and list(d["term"].iloc[:3]) == list(TERMS)
    for i, n, k in ((0, 50, 5), (2, 30, 3)):
        rise = np.linspace(0.2, 0.7, n)
        got = d[d["run"] == i]["drift"].to_numpy()
        assert got[0] == pytest.approx(rise[-k:].mean() - rise[:k].mean())
        assert got[1] == pytest.approx(0.0)
        assert got[2] == pytest.approx(-0.4 * got[0])  # falls 0.2 where the first rises 0.5


def test_the_drift_table_shows_the_centred_teacher_beside_the_papers_where_trained(tmp_path: Path) -> None:
    data = _write_data(tmp_path / "data", "2026-12-13T20:00:00+0000", seeds=2)  # Table I's runs, before the fix
    variant = CENTRED_TEACHER["quick"]["nav"]
    sources = drift_sources("quick", ["nav"])
    assert sources == [("nav", "Table I's teacher", "quick"), ("nav", "centred weights, beyond the paper", variant)]
    assert drift_sources("smoke", ["nav"]) == [("nav", "Table I's teacher", "smoke")]
    alone = drift_display(data, sources)  # the centred teacher's result set does not exist yet: no rows
    assert len(alone) == len(TERMS) and alone["Teacher (result set)"].eq("Table I's teacher (data/quick)").all()
    rise = np.linspace(0.5, 0.8, 100)
    for seed in range(3):  # the centred teacher's runs, after the fix: every policy mean rises 0.5 -> 0.8
        folder = data / variant / "nav" / "rtw" / f"seed{seed}"
        folder.mkdir(parents=True)
        run = synthetic_run(10 + seed, 0.0, n=100)
        for k in range(len(TERMS)):
            run[f"teacher_mean_w{k}"] = rise
        run.to_csv(folder / "progress.csv", index=False)
        prov = {"git_commit": "fedcba9876543210", "git_dirty": False, "started": "2026-12-19T20:00:00+0000"}
        (folder / "provenance.json").write_text(json.dumps(prov))
    both = drift_display(data, sources)
    centred = both[both["Teacher (result set)"] == f"centred weights, beyond the paper (data/{variant})"]
    assert len(both) == 2 * len(TERMS) and list(centred["Weight"]) == list(TERMS)
    assert centred["Seeds up"].eq("3 of 3").all()
    assert centred["Drift ± std over seeds"].eq(f"{rise[-10:].mean() - rise[:10].mean():+.2f} ± 0.00").all()
    out = tmp_path / "figures"
    out.mkdir()
    write_teacher_signal(data, out, "quick")  # the report draws the centred rows and names their runs
    md = (out / "teacher_signal.md").read_text()
    assert f"centred weights, beyond the paper (data/{variant})" in md
    assert f"data/{variant} (nav rtw)" in md and "fedcba9" in md
    assert "2 of 5 RTW runs shown" in md  # Table I's 2 runs predate the bootstrap fix, the centred 3 do not


def test_drift_setting_replays_the_runs_reward_level_noise_and_budget() -> None:
    rng = np.random.default_rng(3)
    runs = []
    for seed, n in enumerate((200, 180, 150)):  # median 180, mean 177, max 200
        p = synthetic_run(seed, 0.0, n=n)
        p["teacher_reward"] = 0.02 + np.linspace(0, 0.1, n) + rng.normal(0, 0.02, n)  # a trend: std != noise
        runs.append((seed, p, {"teacher": {"n_steps": 2, "reward_lag": 1}}))
    setting = ts.drift_setting(runs)
    assert (setting["n_aux"], setting["n_steps"], setting["decisions"]) == (3, 2, 180)
    assert setting["level"] == pytest.approx(0.07, abs=0.004)
    assert setting["noise"] == pytest.approx(0.02, rel=0.1)  # consecutive differences / sqrt(2), not the std
    assert np.std(runs[0][1]["teacher_reward"]) > 0.03
    for key, value, match in (
        ("n_steps", 10, "n_steps"),
        ("reward_lag", 0, "reward_lag"),
        ("hold_iterations", 3, "hold"),
    ):
        changed = [*runs[:2], (2, runs[2][1], {"teacher": {**runs[2][2]["teacher"], key: value}})]
        with pytest.raises(ValueError, match=match):
            ts.drift_setting(changed)
    with pytest.raises(ValueError, match="teacher_reward"):
        ts.drift_setting([(0, synthetic_run(0, 0.0, n=20), {})])
