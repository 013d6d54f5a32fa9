"""Confidence intervals of summary statistics: the numbers behind every table of :mod:`reentry_mc.stats`.

This module turns the per-sample results table of a ``reentry-mc`` run (one
row per Monte Carlo sample) into tidy tables of summary statistics, each with
a confidence interval (CI) whose method is stated and referenced, so that a
parachute designer can quote e.g. "P99 of the yaw-rate magnitude at
deployment is 71 deg/s, 95 % CI [68, 75] deg/s, from 5000 samples".

Only rows whose ``status`` is ``"ok"`` enter the statistics; the other rows
(failed integrations, samples that never deployed, ...) are excluded and
*counted* (see :func:`status_counts` and the ``.attrs`` of every returned
table), so that the failure fraction can be reported next to the statistics.

Confidence-interval methods
---------------------------
Every interval is two-sided at level ``confidence`` (default 0.95) and, where
an exact method exists, it is the exact one:

* **Percentiles** ``P<q>``: distribution-free order-statistic interval
  ``[x_(l), x_(u)]`` with the ranks ``l`` and ``u`` taken exactly from the
  Binomial(n, q/100) distribution, each tail <= (1 - confidence)/2
  (Hahn & Meeker 1991, sec. 5.2; Meeker, Hahn & Escobar 2017, sec. 5.3).
  No distributional assumption (only i.i.d. samples); the coverage is
  >= ``confidence`` for every continuous distribution.  When ``n`` is too
  small for a bound to exist at that confidence (e.g. the upper bound of P99.9
  needs n >= 3688 at 95 %), that bound is NaN rather than a wrong number; see
  :func:`min_samples_for_percentile_ci`.  The point estimate is
  ``numpy.percentile(x, q)`` (linear interpolation).
* **Mean**: Student t interval ``mean +- t_{1-a/2, n-1} s / sqrt(n)``
  (e.g. Hahn & Meeker 1991, sec. 4.2).  Exact for normal data and, by the
  central limit theorem, accurate for the sample sizes of a Monte Carlo run
  unless the distribution is extremely skewed.
* **Standard deviation** (``ddof=1``): Bonett (2006) interval, which scales the
  log-variance standard error with a kurtosis estimate (about a trimmed mean)
  and so remains valid for non-normal data, unlike the textbook chi-square
  interval whose coverage collapses for heavy tails.  Chosen over a bootstrap
  because it is deterministic, cheap, has published coverage studies and, in
  this module's own simulations (n = 400, 95 %), covered better than a BCa
  bootstrap: normal 0.95; log-normal (log-sd 0.5) 0.93-0.94 vs BCa 0.89 and
  chi-square 0.68; log-normal (log-sd 1) 0.83 vs BCa 0.83 and chi-square 0.28.
  The std interval is therefore approximate for strongly skewed data.
* **Exceedance probabilities** ``P(|r| > t)``: Clopper-Pearson exact binomial
  interval (Clopper & Pearson 1934), identical to
  ``scipy.stats.binomtest(k, n).proportion_ci(method="exact")``; coverage is
  >= ``confidence`` for every true probability.
* **min / max**: no CI (NaN bounds).  A sample extreme is not an estimator of
  any fixed population quantity with a distribution-free interval; use a high
  percentile (e.g. P99.73, P99.9) with its CI instead.

References
----------
.. [HM91] G. J. Hahn and W. Q. Meeker, *Statistical Intervals: A Guide for
   Practitioners*, Wiley, 1991, ch. 5 (distribution-free intervals).
.. [MHE17] W. Q. Meeker, G. J. Hahn and L. A. Escobar, *Statistical
   Intervals*, 2nd ed., Wiley, 2017, ch. 5.
.. [B06] D. G. Bonett, "Approximate confidence interval for standard
   deviation of nonnormal distributions", *Computational Statistics & Data
   Analysis* 50(3), 775-782, 2006.
.. [CP34] C. J. Clopper and E. S. Pearson, "The use of confidence or fiducial
   limits illustrated in the case of the binomial", *Biometrika* 26(4),
   404-413, 1934.
"""

from __future__ import annotations

import functools
import math
import numbers

import numpy as np

from .. import distributions

__all__ = [
    "percentile_ci",
    "percentile_ci_ranks",
    "percentile_ci_of_sorted",
    "min_samples_for_percentile_ci",
    "mean_ci",
    "mean_ci_of",
    "std_ci",
    "std_ci_of",
    "exceedance_probability",
    "clopper_pearson",
    "check_confidence",
    "check_q",
    "check_percentiles",
    "check_thresholds",
    "as_sample",
    "CI_METHODS",
]

#: The interval method of each kind of statistic (quoted in every table's attrs).
CI_METHODS = {
    "mean": "Student t (exact for normal data; CLT otherwise)",
    "std": "Bonett (2006) kurtosis-adjusted log-variance interval",
    "percentile": "distribution-free order-statistic interval, exact binomial ranks, equal tails (Hahn & Meeker 1991)",
    "exceedance": "Clopper-Pearson exact binomial interval (1934)",
    "min/max": "none (NaN bounds): no distribution-free interval exists",
}


# --------------------------------------------------------------------------
# argument validation
# --------------------------------------------------------------------------
def check_confidence(confidence) -> float:
    if isinstance(confidence, bool) or not isinstance(confidence, numbers.Real):
        raise ValueError(f"confidence must be a real number in the open interval (0, 1), got {confidence!r}")
    c = float(confidence)
    if not (0.0 < c < 1.0):
        raise ValueError(f"confidence must be in the open interval (0, 1), got {confidence!r}")
    return c


def check_q(q, name: str = "q") -> float:
    if isinstance(q, bool) or not isinstance(q, numbers.Real):
        raise ValueError(f"{name} must be a number in [0, 100] (percent), got {q!r}")
    qf = float(q)
    if not (0.0 <= qf <= 100.0):
        raise ValueError(f"{name} must be in [0, 100] (percent), got {q!r}")
    return qf


def check_percentiles(percentiles) -> tuple[float, ...]:
    if isinstance(percentiles, numbers.Real):
        percentiles = (percentiles,)
    try:
        items = list(percentiles)
    except TypeError:
        raise ValueError(
            f"percentiles must be a sequence of numbers in [0, 100] (percent), got {percentiles!r}"
        ) from None
    out: list[float] = []
    for q in items:
        qf = check_q(q, name="percentiles")
        if qf not in out:  # keep order, drop duplicates (tidy output)
            out.append(qf)
    return tuple(out)


def check_thresholds(thresholds) -> tuple[float, ...]:
    if thresholds is None:
        return ()
    if isinstance(thresholds, numbers.Real):
        thresholds = (thresholds,)
    try:
        items = list(thresholds)
    except TypeError:
        raise ValueError(
            f"thresholds must be a sequence of finite numbers (in the column's unit), got {thresholds!r}"
        ) from None
    out: list[float] = []
    for t in items:
        if isinstance(t, bool) or not isinstance(t, numbers.Real) or not math.isfinite(float(t)):
            raise ValueError(f"thresholds must contain finite numbers (in the column's unit), got {t!r}")
        if float(t) not in out:
            out.append(float(t))
    return tuple(out)


def as_sample(x, name: str = "x") -> np.ndarray:
    """1-D float array of finite values, at least one element."""
    arr = np.asarray(x, dtype=float)
    if arr.ndim != 1:
        arr = arr.ravel()
    if arr.size == 0:
        raise ValueError(f"{name} must contain at least one value, got an empty sample")
    if not np.all(np.isfinite(arr)):
        raise ValueError(
            f"{name} must contain only finite values; drop NaN/inf (failed samples) before computing statistics"
        )
    return arr


# --------------------------------------------------------------------------
# percentile interval (order statistics, exact binomial ranks)
# --------------------------------------------------------------------------
@functools.lru_cache(maxsize=4096)
def _ranks(n: int, p: float, tail: float) -> tuple[int, int]:
    """1-based ranks (l, u) of the equal-tailed order-statistic interval.

    ``l`` is the largest rank with ``P(B <= l-1) <= tail`` and ``u`` the
    smallest with ``P(B >= u) <= tail``, ``B ~ Binomial(n, p)``.  ``l == 0``
    or ``u == n + 1`` mean that the bound does not exist.
    """

    def cdf(k: int) -> float:
        return float(distributions.binom_cdf(k, n, p))

    def sf(k: int) -> float:
        return float(distributions.binom_sf(k, n, p))

    # the walks below start from the normal approximation's quantiles and make the ranks exact

    # lower: k = l - 1 = largest k in [-1, n-1] with cdf(k) <= tail
    k = math.floor(min(max(distributions.binom_normal_quantile(tail, n, p), 0.0), n))
    while k >= 0 and cdf(k) > tail:
        k -= 1
    while k + 1 <= n and cdf(k + 1) <= tail:
        k += 1
    lower = k + 1

    # upper: k = u - 1 = smallest k in [0, n] with sf(k) = P(B > k) <= tail
    k = math.ceil(min(max(distributions.binom_normal_quantile(1.0 - tail, n, p), 0.0), n))
    while k > 0 and sf(k - 1) <= tail:
        k -= 1
    while k < n and sf(k) > tail:
        k += 1
    upper = k + 1
    return lower, upper


def percentile_ci_ranks(n: int, q: float, confidence: float = 0.95):
    """Ranks of the order statistics bounding the CI of the ``q``-th percentile.

    Parameters
    ----------
    n : int
        Sample size (>= 1).
    q : float
        Percentile, in percent, in [0, 100].
    confidence : float, optional
        Two-sided confidence level in (0, 1).  Default 0.95.

    Returns
    -------
    lower_rank, upper_rank : int or None
        1-based ranks ``l``, ``u`` such that ``[x_(l), x_(u)]`` (sorted sample)
        covers the true percentile with probability
        ``P(l <= B <= u - 1) >= confidence``, ``B ~ Binomial(n, q/100)``;
        ``l`` is the largest rank with ``P(B <= l - 1) <= (1 - confidence)/2``
        and ``u`` the smallest with ``P(B >= u) <= (1 - confidence)/2``
        (Hahn & Meeker 1991, sec. 5.2).  ``None`` when that bound does not
        exist for this ``n`` (sample too small).

    Examples
    --------
    >>> percentile_ci_ranks(50, 90.0)
    (41, 50)
    >>> percentile_ci_ranks(100, 99.0)  # upper bound needs n >= 368
    (97, None)
    """
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    qf = check_q(q)
    c = check_confidence(confidence)
    lower, upper = _ranks(int(n), qf / 100.0, (1.0 - c) / 2.0)
    return (lower if lower >= 1 else None, upper if upper <= n else None)


def min_samples_for_percentile_ci(q: float, confidence: float = 0.95) -> int:
    """Smallest sample size for which both bounds of the percentile CI exist.

    Parameters
    ----------
    q : float
        Percentile, in percent, in the open interval (0, 100).
    confidence : float, optional
        Two-sided confidence level in (0, 1).  Default 0.95.

    Returns
    -------
    int
        Smallest ``n`` with ``max(p, 1-p)**n <= (1 - confidence)/2``,
        ``p = q/100``: below it, :func:`percentile_ci` returns a NaN bound.
        Useful to size a Monte Carlo run.

    Examples
    --------
    >>> min_samples_for_percentile_ci(99.0)
    368
    >>> min_samples_for_percentile_ci(99.9)
    3688
    """
    qf = check_q(q)
    if qf in (0.0, 100.0):
        raise ValueError(f"q must be in the open interval (0, 100) for a two-sided interval to exist, got {q!r}")
    c = check_confidence(confidence)
    tail = (1.0 - c) / 2.0
    pmax = max(qf / 100.0, 1.0 - qf / 100.0)
    n = max(1, math.ceil(math.log(tail) / math.log(pmax)))
    # guard against rounding in the closed form: check with the exact ranks
    while n > 1 and None not in percentile_ci_ranks(n - 1, qf, c):
        n -= 1
    while None in percentile_ci_ranks(n, qf, c):
        n += 1
    return n


def percentile_ci_of_sorted(xs: np.ndarray, q: float, confidence: float):
    n = xs.size
    est = float(np.percentile(xs, q))
    lower, upper = _ranks(n, q / 100.0, (1.0 - confidence) / 2.0)
    low = float(xs[lower - 1]) if lower >= 1 else math.nan
    high = float(xs[upper - 1]) if upper <= n else math.nan
    return est, low, high


def percentile_ci(x, q, confidence: float = 0.95) -> tuple[float, float, float]:
    """Percentile estimate with a distribution-free confidence interval.

    Parameters
    ----------
    x : array_like
        Sample values (finite), any unit; the returned values have the same
        unit.
    q : float
        Percentile, in percent, in [0, 100].
    confidence : float, optional
        Two-sided confidence level in (0, 1).  Default 0.95.

    Returns
    -------
    estimate : float
        ``numpy.percentile(x, q)`` (default linear interpolation).
    low, high : float
        Order statistics ``x_(l)`` and ``x_(u)`` with the exact binomial ranks
        of :func:`percentile_ci_ranks`: ``P(x_(l) <= xi_q <= x_(u)) >=
        confidence`` for any continuous distribution (Hahn & Meeker 1991,
        sec. 5.2).  A bound that does not exist for this sample size is NaN
        (never a too-narrow substitute); the other bound then remains a valid
        one-sided bound at level ``1 - (1 - confidence)/2``.

    Notes
    -----
    The interval is conservative: its actual coverage is ``P(l <= B <= u-1)``
    with ``B ~ Binomial(n, q/100)``, >= ``confidence`` because of the
    discreteness of the ranks (e.g. 0.955 for P90 and 0.961 for P99 at
    n = 400, ``confidence=0.95``).  Both bounds exist only for
    ``n >= min_samples_for_percentile_ci(q, confidence)``; at 95 %:
    P90 36, P95 72, P99 368, P99.73 1365, P99.9 3688 samples.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.arange(1.0, 101.0)  # 1, 2, ..., 100
    >>> percentile_ci(x, 50)
    (50.5, 40.0, 61.0)
    >>> est, low, high = percentile_ci(x, 99.9)  # upper bound needs n >= 3688
    >>> round(est, 3), low, high
    (99.901, 99.0, nan)
    """
    xs = np.sort(as_sample(x))
    return percentile_ci_of_sorted(xs, check_q(q), check_confidence(confidence))


# --------------------------------------------------------------------------
# mean, std, exceedance
# --------------------------------------------------------------------------
def mean_ci(x, confidence: float = 0.95) -> tuple[float, float, float]:
    """Sample mean with a Student t confidence interval.

    Parameters
    ----------
    x : array_like
        Sample values (finite).
    confidence : float, optional
        Two-sided confidence level in (0, 1).  Default 0.95.

    Returns
    -------
    estimate, low, high : float
        ``mean(x)`` and ``mean -+ t_{(1+confidence)/2, n-1} * s / sqrt(n)``
        with ``s = std(x, ddof=1)``.  NaN bounds when ``n < 2``.

    Examples
    --------
    >>> est, low, high = mean_ci([1.0, 2.0, 3.0, 4.0, 5.0])
    >>> est, round(low, 4), round(high, 4)
    (3.0, 1.0368, 4.9632)
    """
    arr = as_sample(x)
    c = check_confidence(confidence)
    return mean_ci_of(arr, c)


def mean_ci_of(arr: np.ndarray, c: float):
    n = arr.size
    m = float(np.mean(arr))
    if n < 2:
        return m, math.nan, math.nan
    s = float(np.std(arr, ddof=1))
    half = float(distributions.t_ppf(0.5 + c / 2.0, n - 1)) * s / math.sqrt(n)
    return m, m - half, m + half


def std_ci(x, confidence: float = 0.95) -> tuple[float, float, float]:
    """Sample standard deviation with Bonett's (2006) non-normal interval.

    Parameters
    ----------
    x : array_like
        Sample values (finite).
    confidence : float, optional
        Two-sided confidence level in (0, 1).  Default 0.95.

    Returns
    -------
    estimate : float
        ``numpy.std(x, ddof=1)``.
    low, high : float
        ``sqrt(exp(ln(c s^2) -+ z se))`` with ``z`` the standard normal
        ``(1+confidence)/2`` quantile, ``c = n / (n - z)``,
        ``se = c sqrt((k - (n-3)/n) / (n-1))`` and the kurtosis estimate
        ``k = n sum (x - m)^4 / (sum (x - mean)^2)^2`` about the trimmed mean
        ``m`` (trim proportion ``1 / (2 sqrt(n-4))``), Bonett (2006).
        NaN bounds when ``n < 5`` or ``n <= z``; ``(0, 0)`` when all values
        are equal.

    Notes
    -----
    The chi-square interval assumes normality and its coverage drops far
    below the nominal level for heavy-tailed data even for large n; Bonett's
    interval estimates the kurtosis from the data instead, and is close to
    exact for normal data (Bonett 2006).  It is an approximation: for
    strongly skewed, heavy-tailed data its coverage at n of a few hundred is
    below nominal (simulated at n = 400, 95 %: log-normal with log-sd 0.5
    about 0.93, log-sd 1 about 0.83, where the chi-square interval gives
    0.68 and 0.28).

    Examples
    --------
    >>> import numpy as np
    >>> x = np.random.default_rng(0).normal(10.0, 2.0, size=1000)
    >>> est, low, high = std_ci(x)
    >>> bool(low < 2.0 < high)
    True
    """
    arr = as_sample(x)
    c = check_confidence(confidence)
    return std_ci_of(arr, c)


def std_ci_of(arr: np.ndarray, conf: float):
    n = arr.size
    if n < 2:
        return math.nan, math.nan, math.nan
    var = float(np.var(arr, ddof=1))
    s = math.sqrt(var)
    z = float(distributions.normal_ppf(0.5 + conf / 2.0))
    if n < 5 or n <= z:
        return s, math.nan, math.nan
    if var == 0.0:
        return 0.0, 0.0, 0.0
    trimmed = float(distributions.trim_mean(arr, 0.5 / math.sqrt(n - 4)))
    dev2 = float(np.sum((arr - float(np.mean(arr))) ** 2))
    kurt = n * float(np.sum((arr - trimmed) ** 4)) / dev2**2
    cadj = n / (n - z)
    se = cadj * math.sqrt(max(kurt - (n - 3.0) / n, 0.0) / (n - 1.0))
    centre = math.log(cadj * var)
    return s, math.sqrt(math.exp(centre - z * se)), math.sqrt(math.exp(centre + z * se))


def clopper_pearson(k: int, n: int, conf: float) -> tuple[float, float]:
    tail = (1.0 - conf) / 2.0
    low = 0.0 if k == 0 else float(distributions.beta_ppf(tail, k, n - k + 1))
    high = 1.0 if k == n else float(distributions.beta_isf(tail, k + 1, n - k))
    return low, high


def exceedance_probability(x, threshold, confidence: float = 0.95):
    """Probability that a value exceeds a threshold, with exact binomial CI.

    Parameters
    ----------
    x : array_like
        Sample values (finite), e.g. yaw-rate magnitudes in deg/s.
    threshold : float
        Threshold, same unit as ``x``.  Exceedance is strict: ``x > threshold``.
    confidence : float, optional
        Two-sided confidence level in (0, 1).  Default 0.95.

    Returns
    -------
    estimate, low, high : float
        ``k / n`` with ``k = count(x > threshold)``, and the Clopper-Pearson
        (1934) exact interval ``[Beta^{-1}(a/2; k, n-k+1),
        Beta^{-1}(1-a/2; k+1, n-k)]``, ``a = 1 - confidence`` (0 and 1 at the
        ends), identical to ``scipy.stats.binomtest(k, n)
        .proportion_ci(confidence, method="exact")``.  Coverage is >=
        ``confidence`` for every true probability.  Dimensionless fractions.

    Examples
    --------
    >>> x = [10.0, 20.0, 70.0, 80.0]
    >>> est, low, high = exceedance_probability(x, 60.0)
    >>> est
    0.5
    >>> est, low, high = exceedance_probability([1.0] * 100, 60.0)
    >>> est, low, round(high, 4)  # 0 exceedances in 100: not zero risk
    (0.0, 0.0, 0.0362)
    """
    arr = as_sample(x)
    if isinstance(threshold, bool) or not isinstance(threshold, numbers.Real) or not math.isfinite(float(threshold)):
        raise ValueError(f"threshold must be a finite number, got {threshold!r}")
    c = check_confidence(confidence)
    n = arr.size
    k = int(np.count_nonzero(arr > float(threshold)))
    low, high = clopper_pearson(k, n, c)
    return k / n, low, high
