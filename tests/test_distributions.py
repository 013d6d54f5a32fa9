"""The distribution functions of reentry_mc.distributions against scipy.stats itself (the
independent reference they replace at import time), and the imports a run makes. The
truncated normal's quantile is the core's (tests/test_sampling_math.py tests it against
50-digit values); the others are SciPy's ufuncs, bit for bit."""

import math
import subprocess
import sys

import numpy as np
import pytest
from scipy import stats

from reentry_mc import distributions as D
from reentry_mc.stats import intervals, verdict

RNG = np.random.default_rng(20261215)
# uniforms over (0, 1) and both far ends, the two ends themselves, and out of range
U = np.concatenate(
    [
        RNG.random(4000),
        RNG.random(200) ** 25,
        1.0 - RNG.random(200) ** 25,
        [0.0, 1.0, 5e-324, 1e-300, 0.5, 1.0 - 2.0**-53, -0.1, 1.1, np.nan],
    ]
)

# (a, b) in standard deviations: the default spread's c.g. offset, C_lp and theta0 bounds,
# intervals holding the mean, left and right tails, far tails, narrow ones
BOUNDS = [
    (-3.0, 5.33),
    (-2.0, 5.0),
    (-8.0, 12.0),
    (-2.5, 2.5),
    (-8.0, -5.0),
    (5.0, 9.0),
    (40.0, 50.0),
    (-50.0, -40.0),
    (0.0, 1.0),
    (-1.0, 0.0),
    (-1e-3, 1e-3),
    (2.0, 2.5),
    (-30.0, 30.0),
    (1e-9, 3.0),
]


def _bits(x):
    return np.asarray(x, dtype=float).view(np.int64)


@pytest.mark.parametrize("a,b", BOUNDS)
@pytest.mark.parametrize("loc,scale", [(0.0, 1.0), (-20.0, 5.0), (3.6e-3, 1.2e-3)])
def test_truncnorm_ppf_agrees_with_scipys(a, b, loc, scale):
    # the core's quantile (tests/test_sampling_math.py: within 4 eps of 50-digit values);
    # SciPy's own error reaches 1.5e4 eps near an upper bound in the tail
    ours = D.truncnorm_ppf(U, a, b, loc=loc, scale=scale)
    ref = stats.truncnorm.ppf(U, a, b, loc=loc, scale=scale)
    tol = 4e4 * np.finfo(float).eps * (max(1.0, abs(a), abs(b)) * scale + abs(loc))
    same = (np.abs(ours - ref) <= tol) | (np.isnan(ours) & np.isnan(ref))
    assert same.all(), (U[~same][:4], ours[~same][:4], ref[~same][:4])
    # and it is an inverse CDF of that law: within the bounds and increasing in q, to
    # rounding (a few ulp of the scale: the sampler clips to the bounds)
    ok = (U >= 0) & (U <= 1)
    lo, hi = loc + a * scale, loc + b * scale
    ulps = 16 * np.finfo(float).eps * max(scale, abs(lo), abs(hi))
    assert np.all((ours[ok] >= lo - ulps) & (ours[ok] <= hi + ulps))
    order = np.argsort(U[ok])
    assert np.all(np.diff(ours[ok][order]) >= -ulps)


def test_truncnorm_ppf_ends_and_bad_arguments():
    assert D.truncnorm_ppf(np.array([0.0, 1.0]), -1.0, 2.0, loc=10.0, scale=2.0).tolist() == [8.0, 14.0]
    assert np.isnan(D.truncnorm_ppf(np.array([-0.1, 1.1, np.nan]), -1.0, 2.0)).all()
    assert np.isnan(D.truncnorm_ppf(np.array([0.3]), 2.0, 2.0)).all()  # a >= b
    assert np.isnan(D.truncnorm_ppf(np.array([0.3]), -1.0, 1.0, scale=0.0)).all()
    # the untruncated limit: the normal quantile
    assert D.truncnorm_ppf(np.array([0.975]), -40.0, 40.0)[0] == pytest.approx(1.959963984540054, abs=1e-14)


def test_normal_and_t_are_scipys():
    x = np.linspace(-40.0, 40.0, 2001)
    assert np.array_equal(_bits(D.normal_sf(x)), _bits(stats.norm.sf(x)))
    q = np.concatenate([RNG.random(500), [1e-300, 0.5, 0.975]])
    assert np.array_equal(_bits(D.normal_ppf(q)), _bits(stats.norm.ppf(q)))
    for df in (1, 2, 3, 10, 99, 9999):
        assert np.array_equal(_bits(D.t_ppf(q, df)), _bits(stats.t.ppf(q, df)))
    assert D.t_ppf(0.975, 1) == pytest.approx(12.706204736174698, rel=1e-14)  # tables: 12.706


def test_t_sf_is_scipys():
    x = np.concatenate([np.linspace(-60.0, 60.0, 1201), [0.0, np.inf, -np.inf, np.nan]])
    for df in (1, 2, 3, 10, 99, 9999):
        assert np.array_equal(_bits(D.t_sf(x, df)), _bits(stats.t.sf(x, df)))
    assert D.t_sf(12.706204736174698, 1) == pytest.approx(0.025, rel=1e-12)  # tables: t_0.975(1) = 12.706


def test_average_ranks_are_scipys_and_the_textbook_ones():
    # ties share the mean of their ranks: 10, 20, 20, 30 -> 1, 2.5, 2.5, 4
    assert D.rank_average([20.0, 10.0, 30.0, 20.0]).tolist() == [2.5, 1.0, 4.0, 2.5]
    assert D.rank_average([5.0, 5.0, 5.0]).tolist() == [2.0, 2.0, 2.0]
    assert D.rank_average(np.zeros(0)).tolist() == []
    for k in range(300):
        x = RNG.normal(size=int(RNG.integers(1, 300)))
        x = np.round(x, int(k % 3))  # ties, from many to few
        assert np.array_equal(D.rank_average(x), stats.rankdata(x))


def test_spearman_is_scipys_bit_for_bit_and_the_closed_form():
    from reentry_mc.stats.sensitivity import spearman

    n_cases = 0
    for k in range(600):
        n = int(RNG.integers(3, 400))
        x = RNG.normal(size=n)
        y = x * RNG.uniform(-1.0, 1.0) + RNG.normal(size=n) * RNG.uniform(0.0, 2.0)
        if k % 3 == 0:
            x, y = np.round(x, 1), np.round(y)  # ties in both
        if np.ptp(x) == 0 or np.ptp(y) == 0:
            continue
        res = stats.spearmanr(x, y)
        assert spearman(x, y) == (float(res.statistic), float(res.pvalue))
        n_cases += 1
    assert n_cases > 500
    # without ties rho = 1 - 6 sum(d^2) / (n (n^2 - 1)): ranks of x 1..5, of y 2, 1, 4, 3, 5
    x, y = np.array([1.0, 2.0, 3.0, 4.0, 5.0]), np.array([0.2, 0.1, 0.4, 0.3, 0.5])
    assert spearman(x, y)[0] == pytest.approx(1 - 6 * 4 / (5 * 24), rel=1e-14)
    rho, p = spearman(x, x**3)  # monotone: rho 1, p 0
    assert rho == pytest.approx(1.0, abs=1e-15) and p == pytest.approx(0.0, abs=1e-12)


def test_beta_inverses_match_scipy():
    for n in (1, 10, 230, 1000, 100000):
        for k in sorted({0, 1, n // 3, n - 1}):
            for tail in (0.005, 0.025, 0.05, 0.9):
                if k > 0:
                    assert D.beta_ppf(tail, k, n - k + 1) == pytest.approx(
                        stats.beta.ppf(tail, k, n - k + 1), rel=1e-13, abs=1e-300
                    )
                if k < n:
                    assert D.beta_isf(tail, k + 1, n - k) == pytest.approx(
                        stats.beta.isf(tail, k + 1, n - k), rel=1e-13, abs=1e-300
                    )
    # closed form: Beta(1, m) has CDF 1 - (1 - x)^m
    assert D.beta_ppf(0.1, 1, 230) == pytest.approx(1.0 - 0.9 ** (1 / 230), rel=1e-13)


@pytest.mark.parametrize("n", [1, 2, 7, 100, 10000])
@pytest.mark.parametrize("p", [0.0, 0.01, 0.5, 0.9973, 1.0])
def test_binomial_matches_scipy(n, p):
    k = np.arange(-2, n + 3)
    np.testing.assert_allclose(D.binom_cdf(k, n, p), stats.binom.cdf(k, n, p), rtol=1e-11, atol=1e-290)
    np.testing.assert_allclose(D.binom_sf(k, n, p), stats.binom.sf(k, n, p), rtol=1e-11, atol=1e-290)
    # closed forms: P(B <= 0) = (1 - p)^n, P(B > n - 1) = p^n
    assert D.binom_cdf(0, n, p) == pytest.approx((1.0 - p) ** n, rel=1e-12, abs=1e-300)
    assert D.binom_sf(n - 1, n, p) == pytest.approx(p**n, rel=1e-12, abs=1e-300)


def test_trim_mean_is_scipys():
    for n in (6, 7, 50, 1001):
        x = RNG.standard_normal(n) ** 3
        cut = 0.5 / math.sqrt(n - 4)
        assert D.trim_mean(x, cut) == stats.trim_mean(x, cut)
    with pytest.raises(ValueError):
        D.trim_mean(np.arange(4.0), 0.8)


def _reference_ranks(n, p, tail):
    """The order-statistic ranks of intervals._ranks from scipy.stats.binom, by definition:
    l the largest rank with P(B <= l - 1) <= tail, u the smallest with P(B >= u) <= tail."""
    cdf = stats.binom.cdf(np.arange(0, n + 1), n, p)
    lower = int(np.sum(cdf <= tail))  # cdf is increasing: the count of k with cdf(k) <= tail is l
    sf = stats.binom.sf(np.arange(0, n + 1), n, p)  # P(B > k)
    upper = int(np.argmax(sf <= tail)) + 1 if np.any(sf <= tail) else n + 1
    return lower, upper


@pytest.mark.parametrize("n", [1, 4, 20, 230, 1000, 10000])
def test_percentile_ranks_are_the_exact_binomial_ones(n):
    for p in (0.0, 0.05, 0.5, 0.9, 0.99, 0.9973, 0.999, 1.0):
        for tail in (0.025, 0.05):
            assert intervals._ranks.__wrapped__(n, p, tail) == _reference_ranks(n, p, tail), (n, p, tail)


def test_tolerance_rank_and_required_n_are_the_exact_binomial_ones():
    for n in (230, 299, 1000, 10000):
        for cov, conf in ((0.99, 0.90), (0.99, 0.95), (0.999, 0.9)):
            cdf = stats.binom.cdf(np.arange(0, n + 1), n, cov)
            k = int(np.argmax(cdf >= conf))  # smallest k with P(B <= k) >= conf
            assert verdict.tolerance_rank(n, cov, conf) == (k + 1 if k + 1 <= n else None)
    for cov, conf, f in ((0.99, 0.90, 0), (0.99, 0.90, 1), (0.99, 0.95, 0), (0.999, 0.99, 3)):
        n = verdict.required_n(cov, conf, failures=f)
        assert stats.binom.cdf(f, n, 1 - cov) <= 1 - conf < stats.binom.cdf(f, n - 1, 1 - cov)


def test_a_run_its_statistics_and_its_report_do_not_import_scipy_stats(tmp_path):
    # the import that cost about a second per command (module docstring)
    code = (
        "import sys\n"
        "from reentry_mc import cli\n"
        f"assert cli.main(['run', '-n', '8', '-o', {str(tmp_path / 'r.parquet')!r}, '-q']) == 0\n"
        "assert cli.main(['stats', " + repr(str(tmp_path / "r.parquet")) + ", '--all']) == 0\n"
        "assert cli.main(['report', "
        + repr(str(tmp_path / "r.parquet"))
        + ", '-o', "
        + repr(str(tmp_path / "r.html"))
        + "]) == 0\n"
        "print(sorted(m for m in sys.modules if m.startswith('scipy.stats')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "[]"
