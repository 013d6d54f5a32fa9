"""Tests of reentry_mc.stats (intervals and tables).

Every expected value comes from numpy/scipy, from an independent brute-force
computation, or from a known truth (true quantiles / moments of the sampling
distribution); none is a value printed by the module itself.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from reentry_mc.stats import (
    DEFAULT_PERCENTILES,
    deployment_statistics,
    exceedance_probability,
    mean_ci,
    min_samples_for_percentile_ci,
    percentile_ci,
    percentile_ci_ranks,
    status_counts,
    std_ci,
    yaw_rate_statistics,
)

N_REP = 2000  # Monte Carlo replications of the coverage checks
N_SAMPLE = 400  # sample size of each replication


# --------------------------------------------------------------------------
# internal functions / fixtures
# --------------------------------------------------------------------------
def _results_table(n_ok=600, seed=0):
    """Synthetic results table: n_ok good rows plus some failed rows."""
    rng = np.random.default_rng(seed)
    side = rng.choice([-1.0, 1.0], size=n_ok)
    r = side * rng.lognormal(mean=3.0, sigma=0.5, size=n_ok)  # signed yaw rate
    ok = pd.DataFrame(
        {
            "status": "ok",
            "r_deploy_dps": r,
            "p_deploy_dps": rng.normal(0.0, 40.0, n_ok),
            "q_deploy_dps": rng.normal(0.0, 15.0, n_ok),
            "alpha_deploy_deg": rng.normal(-2.0, 10.0, n_ok),
            "altitude_deploy_m": rng.normal(4500.0, 120.0, n_ok),
            "mach_deploy": rng.uniform(0.3, 0.6, n_ok),
        }
    )
    ok["omega_deploy_dps"] = np.sqrt(ok.r_deploy_dps**2 + ok.p_deploy_dps**2 + ok.q_deploy_dps**2)
    failed = pd.DataFrame({"status": ["euler_singularity"] * 3 + ["non_finite"] * 5 + ["not_deployed"] * 2})
    for c in ok.columns.drop("status"):
        failed[c] = np.nan
    df = pd.concat([ok, failed], ignore_index=True)
    # shuffle so that failed rows are interleaved with good ones
    return df.sample(frac=1.0, random_state=1).reset_index(drop=True)


def _brute_force_ranks(n, q, confidence):
    """Equal-tailed order-statistic ranks from exact rational binomial sums."""
    p = Fraction(q).limit_denominator(10**6) / 100
    a2 = (1 - Fraction(confidence).limit_denominator(10**6)) / 2
    pmf = [math.comb(n, i) * p**i * (1 - p) ** (n - i) for i in range(n + 1)]

    def cdf(k):  # P(B <= k)
        return sum(pmf[: k + 1], Fraction(0))

    # largest l in 1..n with P(B <= l-1) <= a/2
    lower = None
    for rank in range(1, n + 1):
        if cdf(rank - 1) <= a2:
            lower = rank
    # smallest u in 1..n with P(B >= u) <= a/2
    upper = None
    for rank in range(n, 0, -1):
        if 1 - cdf(rank - 1) <= a2:
            upper = rank
    coverage = None
    if lower is not None and upper is not None:
        coverage = cdf(upper - 1) - cdf(lower - 1)  # P(l <= B <= u-1)
    return lower, upper, coverage


@pytest.fixture(scope="module")
def samples():
    rng = np.random.default_rng(20240611)
    normal = stats.norm(loc=25.0, scale=8.0)
    lognormal = stats.lognorm(s=0.5, scale=20.0)
    return {
        "normal": (normal, normal.rvs(size=(N_REP, N_SAMPLE), random_state=rng)),
        "lognormal": (lognormal, lognormal.rvs(size=(N_REP, N_SAMPLE), random_state=rng)),
    }


def _coverage(x_reps, fn, truth):
    hits = 0
    for x in x_reps:
        _, low, high = fn(x)
        hits += bool(low <= truth <= high)
    return hits / len(x_reps)


# --------------------------------------------------------------------------
# point estimates
# --------------------------------------------------------------------------
def test_point_estimates_match_numpy():
    x = np.random.default_rng(3).gamma(2.0, 10.0, size=777)
    for q in (*DEFAULT_PERCENTILES, 0.0, 1.0, 12.5, 100.0):
        assert percentile_ci(x, q)[0] == pytest.approx(np.percentile(x, q), rel=1e-13)
    assert mean_ci(x)[0] == pytest.approx(np.mean(x), rel=1e-13)
    assert std_ci(x)[0] == pytest.approx(np.std(x, ddof=1), rel=1e-13)
    k = np.count_nonzero(x > 30.0)
    assert exceedance_probability(x, 30.0)[0] == k / x.size


def test_mean_ci_matches_scipy_t_interval():
    x = np.random.default_rng(4).normal(5.0, 2.0, size=123)
    low, high = stats.t.interval(0.9, x.size - 1, loc=x.mean(), scale=stats.sem(x))
    _, lo, hi = mean_ci(x, confidence=0.9)
    assert lo == pytest.approx(low, rel=1e-12)
    assert hi == pytest.approx(high, rel=1e-12)


def test_std_ci_brackets_estimate_and_is_nan_for_tiny_samples():
    x = np.random.default_rng(5).normal(0.0, 3.0, size=200)
    est, lo, hi = std_ci(x)
    assert lo < est < hi
    est, lo, hi = std_ci([1.0, 2.0, 4.0])
    assert est == pytest.approx(np.std([1.0, 2.0, 4.0], ddof=1))
    assert math.isnan(lo) and math.isnan(hi)


# --------------------------------------------------------------------------
# Clopper-Pearson
# --------------------------------------------------------------------------
@pytest.mark.parametrize("confidence", [0.9, 0.95, 0.99])
@pytest.mark.parametrize(
    "k,n", [(0, 1), (1, 1), (0, 20), (3, 20), (20, 20), (0, 400), (7, 400), (200, 400), (399, 400), (12, 5000)]
)
def test_clopper_pearson_matches_scipy_binomtest(k, n, confidence):
    x = np.r_[np.full(k, 100.0), np.full(n - k, 10.0)]
    est, lo, hi = exceedance_probability(x, 60.0, confidence=confidence)
    ref = stats.binomtest(k, n).proportion_ci(confidence_level=confidence, method="exact")
    assert est == k / n
    assert lo == pytest.approx(ref.low, abs=1e-10)
    assert hi == pytest.approx(ref.high, abs=1e-10)


def test_exceedance_is_strict():
    est, _, _ = exceedance_probability([60.0, 60.0, 61.0, 10.0], 60.0)
    assert est == 0.25


# --------------------------------------------------------------------------
# percentile interval ranks
# --------------------------------------------------------------------------
@pytest.mark.parametrize(
    "n,q,confidence",
    [
        (50, 90.0, 0.95),
        (50, 50.0, 0.95),
        (50, 99.0, 0.95),
        (20, 10.0, 0.9),
        (73, 95.0, 0.99),
        (10, 50.0, 0.95),
        (5, 50.0, 0.95),
        (30, 99.73, 0.95),
        (120, 97.5, 0.8),
    ],
)
def test_percentile_ranks_match_brute_force_binomial_sums(n, q, confidence):
    lower, upper, coverage = _brute_force_ranks(n, q, confidence)
    assert percentile_ci_ranks(n, q, confidence) == (lower, upper)

    x = np.random.default_rng(n).normal(size=n)
    xs = np.sort(x)
    est, lo, hi = percentile_ci(x, q, confidence)
    assert est == pytest.approx(np.percentile(x, q), rel=1e-13)
    if lower is None:
        assert math.isnan(lo)
    else:
        assert lo == xs[lower - 1]
    if upper is None:
        assert math.isnan(hi)
    else:
        assert hi == xs[upper - 1]
    if coverage is not None:
        assert coverage >= Fraction(confidence).limit_denominator(10**6)


def test_percentile_ranks_n50_q90_explicit():
    # B ~ Binomial(50, 0.9).  Lower rank l: largest with P(B <= l-1) <= 0.025;
    # P(B <= 40) = 0.0245 <= 0.025 < P(B <= 41)  ->  l = 41.
    # Upper rank u: smallest with P(B >= u) <= 0.025;
    # P(B >= 50) = 0.0052 <= 0.025 < P(B >= 49) = 0.0338  ->  u = 50.
    b = stats.binom(50, 0.9)
    assert b.cdf(40) <= 0.025 < b.cdf(41)
    assert b.sf(49) <= 0.025 < b.sf(48)
    assert percentile_ci_ranks(50, 90.0) == (41, 50)
    assert _brute_force_ranks(50, 90.0, 0.95)[:2] == (41, 50)


def test_percentile_interval_nan_when_sample_too_small():
    x = np.random.default_rng(6).normal(size=100)
    est, lo, hi = percentile_ci(x, 99.9)
    assert est == pytest.approx(np.percentile(x, 99.9))
    assert math.isnan(hi) and not math.isnan(lo)
    _, lo, hi = percentile_ci([1.0], 50.0)
    assert math.isnan(lo) and math.isnan(hi)
    # closed-form minimum sample size: max(p, 1-p)**n <= (1 - confidence)/2
    for q, conf in [(99.0, 0.95), (99.73, 0.95), (99.9, 0.95), (50.0, 0.95), (5.0, 0.99)]:
        p = max(q / 100, 1 - q / 100)
        n_min = math.ceil(math.log((1 - conf) / 2) / math.log(p))
        assert p**n_min <= (1 - conf) / 2 < p ** (n_min - 1)
        assert min_samples_for_percentile_ci(q, conf) == n_min
        assert None not in percentile_ci_ranks(n_min, q, conf)
        assert None in percentile_ci_ranks(n_min - 1, q, conf)


def test_percentile_extremes_q0_q100():
    x = np.random.default_rng(8).normal(size=50)
    est, lo, hi = percentile_ci(x, 100.0)
    assert est == x.max() and lo == x.max() and math.isnan(hi)
    est, lo, hi = percentile_ci(x, 0.0)
    assert est == x.min() and hi == x.min() and math.isnan(lo)


# --------------------------------------------------------------------------
# coverage on synthetic data with known truth
# --------------------------------------------------------------------------
@pytest.mark.parametrize("dist_name", ["normal", "lognormal"])
def test_coverage_p90(samples, dist_name):
    dist, x_reps = samples[dist_name]
    cov = _coverage(x_reps, lambda x: percentile_ci(x, 90.0), dist.ppf(0.90))
    assert 0.93 <= cov <= 0.975, cov
    # distribution-free: the empirical coverage estimates the exact binomial
    # coverage P(l <= B <= u-1), within 4 binomial standard errors
    lower, upper = percentile_ci_ranks(N_SAMPLE, 90.0)
    b = stats.binom(N_SAMPLE, 0.9)
    exact = b.cdf(upper - 1) - b.cdf(lower - 1)
    assert exact >= 0.95
    assert abs(cov - exact) <= 4 * math.sqrt(exact * (1 - exact) / N_REP)


@pytest.mark.parametrize("dist_name", ["normal", "lognormal"])
def test_coverage_p99(samples, dist_name):
    dist, x_reps = samples[dist_name]
    cov = _coverage(x_reps, lambda x: percentile_ci(x, 99.0), dist.ppf(0.99))
    assert 0.93 <= cov <= 0.99, cov


@pytest.mark.parametrize("dist_name", ["normal", "lognormal"])
def test_coverage_mean(samples, dist_name):
    dist, x_reps = samples[dist_name]
    cov = _coverage(x_reps, mean_ci, dist.mean())
    assert 0.93 <= cov <= 0.975, cov


@pytest.mark.parametrize("dist_name,low_limit", [("normal", 0.93), ("lognormal", 0.90)])
def test_coverage_std(samples, dist_name, low_limit):
    # Bonett's interval is near exact for normal data and approximate for
    # skewed data (expected ~0.93 for this log-normal at n=400); the
    # normal-theory chi-square interval covers only ~0.68 here.
    dist, x_reps = samples[dist_name]
    cov = _coverage(x_reps, std_ci, dist.std())
    assert low_limit <= cov <= 0.975, cov


@pytest.mark.parametrize("n", [50, 400])
def test_clopper_pearson_exact_coverage_never_below_nominal(n):
    # exact coverage sum_k pmf(k; n, p) * [p in CI(k)] over a grid of p
    cis = np.array([exceedance_probability(np.r_[np.ones(k), np.zeros(n - k)], 0.5)[1:] for k in range(n + 1)])
    ks = np.arange(n + 1)
    worst = 1.0
    for p in np.linspace(0.001, 0.999, 499):
        inside = (cis[:, 0] <= p) & (p <= cis[:, 1])
        worst = min(worst, float(stats.binom.pmf(ks, n, p)[inside].sum()))
    assert worst >= 0.95 - 1e-9, worst


def test_clopper_pearson_simulated_coverage(samples):
    dist, x_reps = samples["normal"]
    t = dist.ppf(0.97)  # true exceedance probability 0.03
    cov = _coverage(x_reps, lambda x: exceedance_probability(x, t), dist.sf(t))
    assert cov >= 0.95 - 0.01, cov


# --------------------------------------------------------------------------
# results-table functions
# --------------------------------------------------------------------------
def test_yaw_rate_statistics_excludes_and_counts_failed_rows():
    df = _results_table()
    # a failed row with a finite absurd value must still be excluded
    bad = df.index[df.status == "non_finite"][0]
    df.loc[bad, "r_deploy_dps"] = 1.0e6
    tab = yaw_rate_statistics(df)
    ok_r = np.abs(df.loc[df.status == "ok", "r_deploy_dps"].to_numpy())
    assert list(tab.columns) == ["statistic", "value", "ci_low", "ci_high", "unit"]
    v = tab.set_index("statistic")
    assert v.loc["max", "value"] == ok_r.max()
    assert v.loc["mean", "value"] == pytest.approx(ok_r.mean(), rel=1e-13)
    assert v.loc["std", "value"] == pytest.approx(ok_r.std(ddof=1), rel=1e-13)
    for q in DEFAULT_PERCENTILES:
        assert v.loc[f"P{q:g}", "value"] == pytest.approx(np.percentile(ok_r, q), rel=1e-13)
    assert {"P50", "P90", "P95", "P99", "P99.73", "P99.9", "max"} <= set(v.index)
    assert math.isnan(v.loc["max", "ci_low"]) and math.isnan(v.loc["max", "ci_high"])
    assert (v.loc[[f"P{q:g}" for q in DEFAULT_PERCENTILES], "unit"] == "deg/s").all()

    a = tab.attrs
    assert a["n_total"] == len(df) == 610
    assert a["n_ok"] == 600 and a["n_failed"] == 10
    assert a["status_counts"] == {"ok": 600, "non_finite": 5, "euler_singularity": 3, "not_deployed": 2}
    assert a["column"] == "r_deploy_dps" and a["absolute"] is True
    assert a["confidence"] == 0.95


def test_yaw_rate_statistics_absolute_vs_signed():
    df = _results_table()
    r = df.loc[df.status == "ok", "r_deploy_dps"].to_numpy()
    assert (r < 0).any() and (r > 0).any()
    mag = yaw_rate_statistics(df).set_index("statistic")
    sig = yaw_rate_statistics(df, absolute=False, thresholds=(30.0,)).set_index("statistic")
    assert mag.loc["P50", "value"] == pytest.approx(np.percentile(np.abs(r), 50))
    assert sig.loc["P50", "value"] == pytest.approx(np.percentile(r, 50))
    assert sig.loc["min", "value"] == r.min() < 0
    assert sig.loc["P(r > 30 deg/s | ok)", "value"] == np.count_nonzero(r > 30.0) / r.size
    assert sig.attrs["absolute"] is False


def test_yaw_rate_statistics_threshold_probabilities():
    df = _results_table()
    r = np.abs(df.loc[df.status == "ok", "r_deploy_dps"].to_numpy())
    tab = yaw_rate_statistics(df, thresholds=(30.0, 45.0, 60.0, 90.0), confidence=0.9)
    v = tab.set_index("statistic")
    n_failed = int((df.status != "ok").sum())
    assert n_failed == 10
    names = list(tab.statistic)
    for t in (30, 45, 60, 90):
        k = int(np.count_nonzero(r > t))
        # over the ok samples, and (first, the conservative one) with every failed sample counted as exceeding
        for name, kk, n in (
            (f"P(|r| > {t} deg/s | ok)", k, r.size),
            (f"P(|r| > {t} deg/s or failed)", k + 10, len(df)),
        ):
            row = v.loc[name]
            ref = stats.binomtest(kk, n).proportion_ci(confidence_level=0.9, method="exact")
            assert row.value == kk / n
            assert row.ci_low == pytest.approx(ref.low, abs=1e-10)
            assert row.ci_high == pytest.approx(ref.high, abs=1e-10)
            assert row.unit == "-"
        assert names.index(f"P(|r| > {t} deg/s or failed)") + 1 == names.index(f"P(|r| > {t} deg/s | ok)")
    assert tab.attrs["confidence"] == 0.9


def test_default_thresholds_lie_inside_the_run_whatever_its_rates():
    """A flat spin near 930 deg/s (the slim payload's) and a 60 deg/s one each get exceedance
    thresholds inside their own distribution: no probability is 0 or 1 but the last, which
    is below 1 % (fixed thresholds of 30-90 deg/s gave four probabilities of 1 for the first)."""
    rng = np.random.default_rng(7)
    for centre in (60.0, 930.0):
        r = rng.normal(centre, 0.3 * centre, 4000)
        df = pd.DataFrame({"status": ["ok"] * r.size, "r_deploy_dps": r})
        tab = yaw_rate_statistics(df).set_index("statistic")
        thresholds = tab.attrs["thresholds"]
        assert tab.attrs["thresholds_source"] == "run" and len(thresholds) == 4
        x = np.abs(r)
        step = 10.0 ** (np.floor(np.log10(np.percentile(x, 99.9))) - 1)
        for t, q in zip(thresholds, (50.0, 90.0, 99.0, 99.9)):
            assert abs(t - np.percentile(x, q)) <= step / 2 + 1e-9 and t <= x.max()  # the percentile, rounded
            assert abs(t / step - round(t / step)) < 1e-9  # a round number
            p = tab.loc[f"P(|r| > {t:g} deg/s | ok)", "value"]
            assert p == np.mean(x > t)
            # P_q lies within half a step of t: the fraction above t is that above P_q, give or take the half step
            assert np.mean(x > t + step / 2) <= 1 - q / 100 <= np.mean(x >= t - step / 2), (centre, t, p)
        probabilities = [tab.loc[f"P(|r| > {t:g} deg/s | ok)", "value"] for t in thresholds]
        assert 0.0 < probabilities[-1] < 0.01 and probabilities[0] < 0.7


def test_given_thresholds_are_the_rows():
    df = _results_table()
    r = np.abs(df.loc[df.status == "ok", "r_deploy_dps"].to_numpy())
    tab = yaw_rate_statistics(df, thresholds=[25, 75.5])
    exc = tab[tab.statistic.str.endswith(" | ok)")]
    assert list(exc.statistic) == ["P(|r| > 25 deg/s | ok)", "P(|r| > 75.5 deg/s | ok)"]
    assert list(exc.value) == [np.mean(r > 25), np.mean(r > 75.5)]
    assert tab.attrs["thresholds"] == [25.0, 75.5] and tab.attrs["thresholds_source"] == "given"
    assert not yaw_rate_statistics(df, thresholds=[]).statistic.str.startswith("P(").any()
    with pytest.raises(ValueError, match="thresholds"):
        yaw_rate_statistics(df, thresholds=[30, float("nan")])


def test_exceedance_thresholds_edge_cases():
    from reentry_mc.stats import exceedance_thresholds

    assert exceedance_thresholds([]) == () and exceedance_thresholds([np.nan]) == ()
    assert exceedance_thresholds([0.0, 0.0]) == ()
    assert exceedance_thresholds([5.0] * 10) == (5.0,)  # no spread: one threshold
    # small rates: the step follows the largest percentile (P99.9 0.32 -> step 0.01; P50 0.21, P90 0.299)
    x = np.linspace(0.1, 0.32, 1001)
    assert exceedance_thresholds(x) == (0.21, 0.3, 0.32)
    # a percentile whose nearest round number lies above every value is rounded down: P99.9 of
    # 0..166 is 165.8, 170 would be exceeded by no sample
    assert exceedance_thresholds(np.linspace(0.0, 166.0, 1001)) == (80.0, 150.0, 160.0)


def test_yaw_rate_statistics_percentile_ci_matches_function():
    df = _results_table()
    r = np.abs(df.loc[df.status == "ok", "r_deploy_dps"].to_numpy())
    v = yaw_rate_statistics(df, percentiles=(90.0, 99.9)).set_index("statistic")
    xs = np.sort(r)
    lower, upper = percentile_ci_ranks(r.size, 90.0)
    assert v.loc["P90", "ci_low"] == xs[lower - 1]
    assert v.loc["P90", "ci_high"] == xs[upper - 1]
    assert math.isnan(v.loc["P99.9", "ci_high"])  # n=600 < 3688


def test_yaw_rate_statistics_zero_ok_rows_raises():
    df = pd.DataFrame({"status": ["non_finite", "not_deployed"], "r_deploy_dps": [np.nan, np.nan]})
    with pytest.raises(ValueError, match="ok"):
        yaw_rate_statistics(df)
    with pytest.raises(ValueError, match="ok"):
        deployment_statistics(df)


def test_nonfinite_ok_rows_warn_and_are_excluded():
    df = _results_table()
    i = df.index[df.status == "ok"][0]
    df.loc[i, "r_deploy_dps"] = np.nan
    with pytest.warns(RuntimeWarning, match="non-finite"):
        tab = yaw_rate_statistics(df)
    assert tab.attrs["n_used"] == 599 and tab.attrs["n_nonfinite_ok"] == 1


@pytest.mark.parametrize("bad", [0.0, 1.0, 1.5, -0.2, 95.0, float("nan")])
def test_bad_confidence_raises(bad):
    df = _results_table()
    with pytest.raises(ValueError, match=r"confidence.*\(0, 1\)"):
        yaw_rate_statistics(df, confidence=bad)
    with pytest.raises(ValueError, match=r"confidence.*\(0, 1\)"):
        deployment_statistics(df, confidence=bad)
    with pytest.raises(ValueError, match=r"confidence.*\(0, 1\)"):
        percentile_ci([1.0, 2.0], 50.0, confidence=bad)
    with pytest.raises(ValueError, match=r"confidence.*\(0, 1\)"):
        exceedance_probability([1.0, 2.0], 1.5, confidence=bad)


@pytest.mark.parametrize("bad", [-1.0, 100.5, 150.0, float("nan")])
def test_bad_percentile_raises(bad):
    df = _results_table()
    with pytest.raises(ValueError, match=r"percentiles.*\[0, 100\]"):
        yaw_rate_statistics(df, percentiles=(50.0, bad))
    with pytest.raises(ValueError, match=r"percentiles.*\[0, 100\]"):
        deployment_statistics(df, percentiles=(bad,))
    with pytest.raises(ValueError, match=r"q.*\[0, 100\]"):
        percentile_ci([1.0, 2.0], bad)


def test_missing_column_raises():
    df = _results_table()
    with pytest.raises(ValueError, match="column.*yaw_dps"):
        yaw_rate_statistics(df, column="yaw_dps")
    with pytest.raises(ValueError, match="columns.*qbar_deploy_pa"):
        deployment_statistics(df, ["r_deploy_dps", "qbar_deploy_pa"])
    with pytest.raises(ValueError, match="status"):
        yaw_rate_statistics(df.drop(columns="status"))
    with pytest.raises(ValueError, match="status"):
        status_counts(df.drop(columns="status"))


def test_status_counts():
    df = _results_table()
    s = status_counts(df)
    assert s.index[0] == "ok"
    assert s.to_dict() == df["status"].value_counts().to_dict()
    assert s.sum() == len(df)


def test_deployment_statistics_defaults():
    df = _results_table()
    tab = deployment_statistics(df)
    present = [
        "r_deploy_dps",
        "p_deploy_dps",
        "q_deploy_dps",
        "omega_deploy_dps",
        "alpha_deploy_deg",
        "mach_deploy",
        "altitude_deploy_m",
    ]
    assert list(tab["quantity"].unique()) == present
    assert {"quantity", "statistic", "value", "ci_low", "ci_high", "unit"} <= set(tab.columns)
    ok = df[df.status == "ok"]
    for col in present:
        block = tab[tab.quantity == col].set_index("statistic")
        x = ok[col].to_numpy()
        x = np.abs(x) if col.endswith("_dps") else x
        assert bool(block["absolute"].iloc[0]) == col.endswith("_dps")
        assert block.loc["mean", "value"] == pytest.approx(x.mean(), rel=1e-12)
        assert block.loc["std", "value"] == pytest.approx(x.std(ddof=1), rel=1e-12)
        for q in DEFAULT_PERCENTILES:
            assert block.loc[f"P{q:g}", "value"] == pytest.approx(np.percentile(x, q), rel=1e-12)
        assert not any(s.startswith("P(") for s in block.index)
    units = tab.groupby("quantity")["unit"].first()
    assert units["r_deploy_dps"] == "deg/s" and units["alpha_deploy_deg"] == "deg"
    assert units["altitude_deploy_m"] == "m"
    # alpha is signed by default: its mean is negative (true mean -2 deg)
    alpha = tab[(tab.quantity == "alpha_deploy_deg") & (tab.statistic == "min")]
    assert alpha["value"].iloc[0] < 0
    assert tab.attrs["n_ok"] == 600 and tab.attrs["n_failed"] == 10


def test_deployment_statistics_absolute_override():
    df = _results_table()
    ok = df[df.status == "ok"]
    tab = deployment_statistics(df, ["r_deploy_dps", "alpha_deploy_deg"], absolute=True)
    alpha = tab[tab.quantity == "alpha_deploy_deg"].set_index("statistic")
    assert alpha.loc["P50", "value"] == pytest.approx(np.percentile(np.abs(ok.alpha_deploy_deg), 50))
    tab = deployment_statistics(df, ["r_deploy_dps"], absolute=False)
    r = tab.set_index("statistic")
    assert r.loc["P50", "value"] == pytest.approx(np.percentile(ok.r_deploy_dps, 50))


def test_exceedance_counts_the_failed_samples_first():
    """3000 samples, 11 failed (an Euler singularity), 293 of the 2989 ok ones above 90 deg/s: over the
    ok samples 0.0980, the failed ones counted as exceeding 304 / 3000 = 0.1013 (95 % upper bound 0.1127)."""
    r = np.r_[np.full(293, 120.0), np.full(2989 - 293, 20.0), np.full(11, np.nan)]
    df = pd.DataFrame({"status": ["ok"] * 2989 + ["euler_singularity"] * 11, "r_deploy_dps": r})
    tab = yaw_rate_statistics(df, thresholds=(90.0,))
    rows = tab[tab.statistic.str.startswith("P(")]
    assert list(rows.statistic) == ["P(|r| > 90 deg/s or failed)", "P(|r| > 90 deg/s | ok)"]  # the conservative first
    cons, ok = rows.iloc[0], rows.iloc[1]
    assert ok.value == 293 / 2989 and round(ok.value, 4) == 0.0980
    assert cons.value == 304 / 3000 and round(cons.value, 4) == 0.1013
    ref = stats.binomtest(304, 3000).proportion_ci(confidence_level=0.95, method="exact")
    assert cons.ci_high == pytest.approx(ref.high, abs=1e-10) and round(cons.ci_high, 4) == 0.1127
    assert "failed" in tab.attrs["exceedance"] and "linear" in tab.attrs["percentile_estimator"]
