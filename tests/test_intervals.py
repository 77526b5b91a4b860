"""The confidence intervals over seeds: the t intervals the verdicts use, checked against scipy and for coverage
at the seed counts the sweeps run (3-10), where a percentile bootstrap of the mean covers well under 95 %."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from rtw.analysis.results import bootstrap_ci, diff_ci, mean_band, mean_ci, paired_by_instance, ratio_ci


def test_mean_ci_is_students_t_interval() -> None:
    x = [0.13, 0.19, 0.26, 0.08, 0.22]
    lo, hi = mean_ci(x)
    ref = stats.t.interval(0.95, len(x) - 1, loc=np.mean(x), scale=stats.sem(x))
    assert (lo, hi) == pytest.approx(ref, abs=1e-12)
    assert mean_ci([0.3, float("nan"), 0.5]) == pytest.approx(mean_ci([0.3, 0.5]))  # non-finite values dropped
    assert np.isnan(mean_ci([0.3])).all() and mean_ci([0.2, 0.2, 0.2]) == pytest.approx((0.2, 0.2))


def test_diff_ci_is_welchs_interval() -> None:
    a, b = np.array([0.10, 0.16, 0.07, 0.12, 0.09]), np.array([0.13, 0.19, 0.26, 0.08, 0.22, 0.10])
    point, lo, hi = diff_ci(a, b)
    ref = stats.ttest_ind(a, b, equal_var=False).confidence_interval(0.95)
    assert point == pytest.approx(a.mean() - b.mean())
    assert (lo, hi) == pytest.approx((ref.low, ref.high), abs=1e-12)
    # a side with one value is taken as exact: the other side's one-sample interval, shifted
    one = diff_ci(a, np.array([0.05]))
    assert one[1:] == pytest.approx(tuple(v - 0.05 for v in mean_ci(a)), abs=1e-12)
    assert np.isnan(diff_ci(np.array([0.1]), np.array([0.2]))[1:]).all()
    assert np.isnan(diff_ci(np.array([]), b)).all()
    assert diff_ci(np.array([0.1, np.nan, 0.3]), b) == pytest.approx(diff_ci(np.array([0.1, 0.3]), b))


def test_the_curve_band_is_the_t_interval_at_each_point() -> None:
    """Fig. 3's and Fig. 4's bands: column by column the interval of :func:`mean_ci`, on the seeds that have a
    value there (a seed whose curve ends early is NaN past its end); no band where one seed is left."""
    vals = np.array([[0.1, 0.2, 0.3, 0.4], [0.3, 0.1, 0.5, np.nan], [0.2, 0.4, np.nan, np.nan]])
    mean, lo, hi = mean_band(vals)
    for j in range(3):
        assert (lo[j], hi[j]) == pytest.approx(mean_ci(vals[:, j]), abs=1e-12)
        assert mean[j] == pytest.approx(np.nanmean(vals[:, j]), abs=1e-12)
    assert np.isnan(lo[3]) and np.isnan(hi[3]) and mean[3] == pytest.approx(0.4)
    _, lo3, _ = mean_band(vals, min_n=3)  # the figures draw a band only where 3 seeds have a value
    assert np.isfinite(lo3[:2]).all() and np.isnan(lo3[2:]).all()


@pytest.mark.parametrize("n", [3, 5, 10])
def test_t_intervals_cover_95_percent_where_the_percentile_bootstrap_does_not(n: int) -> None:
    rng = np.random.default_rng(n)
    trials = 1000
    a, b = rng.normal(0.2, 0.07, (trials, n)), rng.normal(0.2, 0.04, (trials, n))
    welch = np.mean([lo <= 0 <= hi for _, lo, hi in (diff_ci(x, y) for x, y in zip(a, b, strict=True))])
    student = np.mean([lo <= 0.2 <= hi for lo, hi in map(mean_ci, a)])
    assert 0.93 <= welch <= 0.97 and 0.93 <= student <= 0.97
    boot = np.mean([lo <= 0.2 <= hi for lo, hi in (bootstrap_ci(x, n_resamples=500) for x in a[:300])])
    assert boot < 0.93  # why mean_ci is not this: 81 / 88 / 91 % at 3 / 5 / 10 seeds in docs/decisions.md


def test_the_seed_and_terrain_ci_needs_two_seeds_on_one_side() -> None:
    """One seed against one seed: resampling seeds adds nothing, so no seeds-and-terrains CI is claimed."""
    rows = [
        {"method": m, "seed": 0, "instance": t, "success": float((t % 3 == 0) if m == "a" else (t % 2 == 0))}
        for m in ("a", "b")
        for t in range(30)
    ]
    p = paired_by_instance(pd.DataFrame(rows), "a", "b")
    assert np.isfinite(p["ci95"]).all() and np.isnan(p["ci95_seeds_instances"]).all()
    rows += [{**r, "seed": 1} for r in rows if r["method"] == "a"]
    p = paired_by_instance(pd.DataFrame(rows), "a", "b", common_seeds=False)
    assert np.isfinite(p["ci95_seeds_instances"]).all()


def test_a_speed_claim_counts_the_seeds_that_never_reached_the_threshold() -> None:
    """ER's seeds that never reach the threshold count at their budget (a lower bound); an RTW seed that never
    reaches it leaves no speed-up to show, however fast the others were."""
    from rtw.report.claims import _speed_claims

    def hits(rtw: list[float], er: list[float]) -> pd.DataFrame:
        rows = [
            {"task": "offroad", "method": m, "seed": k, "threshold": 0.2, "steps": s, "max_steps": 600_000.0}
            for m, steps in (("rtw", rtw), ("er", er))
            for k, s in enumerate(steps)
        ]
        return pd.DataFrame(rows)

    def offroad(claims: list[dict[str, str]]) -> dict[str, str]:
        return next(c for c in claims if c["claim"].startswith("Fig. 3 offroad"))

    nan = float("nan")
    one_fast_seed = offroad(_speed_claims(hits([50_000.0, nan, nan, nan, nan], [300_000.0] * 5)))
    assert one_fast_seed["verdict"] == "not confirmed" and "1/5" in one_fast_seed["ours"]
    never = offroad(_speed_claims(hits([100_000.0, 110_000.0, 90_000.0], [nan, nan, nan])))
    assert never["verdict"] == "confirmed" and never["ours"].startswith("6.00x")  # 600 k / 100 k
    dropped = offroad(_speed_claims(hits([200_000.0, 210_000.0, 190_000.0], [100_000.0, 100_000.0, nan])))
    assert dropped["ours"].startswith("1.33x")  # (100 k + 100 k + 600 k) / 3 / 200 k, not 0.50x
    slow, fast = [250_000.0, 150_000.0, 350_000.0], [180_000.0, 220_000.0, 200_000.0]
    by_chance = offroad(_speed_claims(hits(fast, slow)))  # 1.25x, but the CI holds 1
    assert by_chance["ours"].startswith("1.25x [0.") and by_chance["verdict"] == "not confirmed"
    spread = offroad(_speed_claims(hits([100_000.0, 300_000.0, 200_000.0], slow)))  # RTW's mean not told from 0
    assert "[unbounded]" in spread["ours"] and spread["verdict"] == "not confirmed"


def test_ratio_ci_is_fiellers_interval_from_welchs_test() -> None:
    """Each end of the ratio's CI is a ratio r at which Welch's test of num against r * den has p = 0.05 (the
    test the difference's CI inverts); an exact side gives a one-sample test; a denominator whose own CI holds
    0 leaves the ratio unbounded."""
    num, den = np.array([2.0, 2.2, 1.8, 2.5]), np.array([1.0, 1.1, 0.9])
    point, lo, hi = ratio_ci(num, den)
    assert point == pytest.approx(num.mean() / den.mean()) and lo < point < hi
    for r in (lo, hi):
        assert stats.ttest_ind(num, r * den, equal_var=False).pvalue == pytest.approx(0.05, abs=1e-9)
    _, lo1, hi1 = ratio_ci([3.0], den)
    for r in (lo1, hi1):  # 3 = r * mean(den)  <=>  mean(den) = 3 / r
        assert stats.ttest_1samp(den, 3.0 / r).pvalue == pytest.approx(0.05, abs=1e-9)
    assert ratio_ci([1.0, 2.0, 3.0], [0.1, -0.1, 0.05])[1:] == (-np.inf, np.inf)
    assert np.isnan(ratio_ci([1.0], [2.0])[1:]).all() and np.isnan(ratio_ci([1.0, 2.0], [0.0, 0.0])).all()


@pytest.mark.parametrize("n", [3, 5, 10])
def test_the_ratio_ci_covers_95_percent(n: int) -> None:
    """Steps to a threshold, equal means: the ratio of the means' CI holds 1 in 93-97 % of 600 trials (the
    percentile bootstrap it replaced: 80 / 88 / 94 % at 3 / 5 / 10 seeds)."""
    rng = np.random.default_rng(10 + n)
    a, b = rng.normal(300.0, 60.0, (600, n)), rng.normal(300.0, 60.0, (600, n))
    cover = np.mean([lo <= 1.0 <= hi for _, lo, hi in (ratio_ci(x, y) for x, y in zip(a, b, strict=True))])
    assert 0.93 <= cover <= 0.975
