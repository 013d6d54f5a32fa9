"""The probability distributions' functions that the sampler and the statistics use,
from :mod:`scipy.special` alone.

Importing :mod:`scipy.stats` takes about a second (much of it SciPy's processing of its
own docstrings), :mod:`scipy.special` a third of that; every command of the command line
and the first run in a process paid the difference. Each function here is the one
``scipy.stats`` evaluates, called the same way (test ``tests/test_distributions.py``
compares each with ``scipy.stats`` itself):

- :func:`truncnorm_ppf`: ``scipy.stats.truncnorm.ppf`` (SciPy 1.17,
  ``scipy/stats/_continuous_distns.py``: ``truncnorm_gen._ppf`` and ``_log_gauss_mass``,
  under ``rv_continuous.ppf``'s handling of q = 0, q = 1, loc and scale), operation for
  operation, so the sampler's truncated normals are SciPy's to the bit. It works in log
  space, so that bounds many standard deviations from the mean keep their precision:
  the standard normal's mass on [a, b] as log(Phi(b) - Phi(a)) from log Phi(b) and
  log Phi(a) in the left tail (b <= 0), the mirror image in the right tail (a > 0), and
  log1p(-Phi(a) - Phi(-b)) when the interval holds the mean; then for a < 0
  x = Phi^-1(exp(log_sum(log Phi(a), log q + log mass))) (``ndtri_exp``), for a >= 0
  the mirror image from the upper bound and log1p(-q).
- :func:`normal_sf`, :func:`normal_ppf`, :func:`t_ppf`, :func:`t_sf`: ``norm.sf``
  (``ndtr(-x)``), ``norm.ppf`` (``ndtri``), ``t.ppf`` (``stdtrit``), ``t.sf``
  (``stdtr(df, -x)``): the same ufuncs.
- :func:`rank_average`: ``scipy.stats.rankdata(x, method="average")`` (for Spearman's rho,
  ``reentry_mc.stats.sensitivity.spearman``).
- :func:`beta_ppf`, :func:`beta_isf`: the regularized incomplete beta function's
  inverses (``betaincinv``, ``betainccinv``: Boost's ``ibeta_inv`` and ``ibetac_inv``).
- :func:`binom_pmf`: P(B = k) of B ~ Binomial(n, p), from the log-gamma function
  (``gammaln``, ``xlogy``, ``xlog1py``), for the recursions of
  :mod:`reentry_mc.stats.sequential`.
- :func:`binom_cdf`, :func:`binom_sf`: P(B <= k) and P(B > k) of B ~ Binomial(n, p)
  (and :func:`binom_normal_quantile`, where the searches for exact ranks start),
  for the ranks of order statistics, as Boost's binomial (SciPy's ``binom``) has them:
  the complemented and the regularized incomplete beta function I_p(k + 1, n - k)
  (``betaincc``, ``betainc``).
- :func:`trim_mean`: ``scipy.stats.trim_mean`` (the same partition and mean).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import special

__all__ = [
    "truncnorm_ppf",
    "normal_sf",
    "normal_ppf",
    "t_ppf",
    "t_sf",
    "rank_average",
    "beta_ppf",
    "beta_isf",
    "binom_pmf",
    "binom_cdf",
    "binom_sf",
    "binom_normal_quantile",
    "trim_mean",
]


def _log_sum(log_p, log_q):
    """log(p + q) from log p and log q."""
    return special.logsumexp([log_p, log_q], axis=0)


def _log_diff(log_p, log_q):
    """log(p - q) from log p and log q (-q = q exp(i pi): the real part of a complex sum)."""
    return special.logsumexp([log_p, log_q + np.pi * 1j], axis=0)


def _log_gauss_mass(a, b):
    """log(Phi(b) - Phi(a)), the standard normal's mass on [a, b], elementwise."""
    a, b = np.broadcast_arrays(a, b)
    left = b <= 0
    right = a > 0
    central = ~(left | right)
    out = np.full_like(a, fill_value=np.nan, dtype=np.complex128)
    if a[left].size:
        out[left] = _log_diff(special.log_ndtr(b[left]), special.log_ndtr(a[left]))
    if a[right].size:
        out[right] = _log_diff(special.log_ndtr(-a[right]), special.log_ndtr(-b[right]))
    if a[central].size:
        out[central] = special.log1p(-special.ndtr(a[central]) - special.ndtr(-b[central]))
    return np.real(out)


def _standard_ppf(q, a, b):
    """The inverse CDF of N(0, 1) truncated to [a, b] at q in (0, 1), elementwise."""
    q, a, b = np.broadcast_arrays(q, a, b)
    left = a < 0
    right = ~left
    out = np.empty_like(q)
    if q[left].size:
        ql, al, bl = q[left], a[left], b[left]
        out[left] = special.ndtri_exp(_log_sum(special.log_ndtr(al), np.log(ql) + _log_gauss_mass(al, bl)))
    if q[right].size:
        qr, ar, br = q[right], a[right], b[right]
        out[right] = -special.ndtri_exp(_log_sum(special.log_ndtr(-br), np.log1p(-qr) + _log_gauss_mass(ar, br)))
    return out


def truncnorm_ppf(q, a: float, b: float, loc: float = 0.0, scale: float = 1.0) -> np.ndarray:
    """The inverse CDF at probabilities ``q`` of the normal N(loc, scale^2) truncated to
    [loc + a scale, loc + b scale] (``scipy.stats.truncnorm.ppf(q, a, b, loc, scale)``):
    the lower bound at q = 0, the upper at q = 1, NaN for q outside [0, 1] or for a >= b
    or scale <= 0."""
    q = np.asarray(q, dtype=float)
    shape, q = q.shape, q.reshape(-1)
    a_, b_ = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    loc_, scale_ = np.asarray(loc, dtype=float), np.asarray(scale, dtype=float)
    valid = (a_ < b_) & (scale_ > 0) & (loc_ == loc_)
    inside = valid & (0 < q) & (q < 1)
    out = np.full(q.shape, np.nan)
    out[valid & (q == 0)] = a_ * scale_ + loc_
    out[valid & (q == 1)] = b_ * scale_ + loc_
    if np.any(inside):
        out[inside] = _standard_ppf(q[inside], a_, b_) * scale_ + loc_
    return out.reshape(shape)


def normal_sf(x):
    """The standard normal survival function 1 - Phi(x) (``scipy.stats.norm.sf``)."""
    return special.ndtr(-np.asarray(x, dtype=float))


def normal_ppf(q):
    """The standard normal inverse CDF Phi^-1(q) (``scipy.stats.norm.ppf``)."""
    return special.ndtri(q)


def t_ppf(q, df):
    """The inverse CDF of Student's t with ``df`` degrees of freedom (``scipy.stats.t.ppf``)."""
    return special.stdtrit(df, q)


def t_sf(x, df):
    """The survival function P(T > x) of Student's t with ``df`` degrees of freedom
    (``scipy.stats.t.sf``: ``stdtr(df, -x)``)."""
    return special.stdtr(df, -np.asarray(x, dtype=np.float64))


def rank_average(x) -> np.ndarray:
    """The ranks 1..n of ``x``, tied values sharing the mean of their ranks
    (``scipy.stats.rankdata(x, method="average")``; the ranks are half-integers, exact)."""
    x = np.asarray(x, dtype=np.float64)
    order = np.argsort(x, kind="mergesort")
    xs = x[order]
    first = np.r_[True, xs[1:] != xs[:-1]]
    group = np.cumsum(first)  # 1-based group of each sorted value
    bounds = np.r_[np.flatnonzero(first), x.size]  # where each group starts, then n
    ranks = np.empty(x.size)
    ranks[order] = 0.5 * (bounds[group] + bounds[group - 1] + 1)
    return ranks


def beta_ppf(q, a, b):
    """The inverse CDF of the beta distribution Beta(a, b) at q: x with I_x(a, b) = q."""
    return special.betaincinv(a, b, q)


def beta_isf(q, a, b):
    """The inverse survival function of Beta(a, b) at q: x with 1 - I_x(a, b) = q (from the
    complement directly: no cancellation near 1)."""
    return special.betainccinv(a, b, q)


def binom_pmf(k, n, p):
    """P(B = k), B ~ Binomial(n, p), for integers 0 <= k <= n and 0 < p < 1:
    ``exp(ln C(n, k) + k ln p + (n - k) ln(1 - p))`` (relative error below 1e-9 for n up to 1e5)."""
    k = np.asarray(k, dtype=float)
    log_c = special.gammaln(n + 1.0) - special.gammaln(k + 1.0) - special.gammaln(n - k + 1.0)
    return np.exp(log_c + special.xlogy(k, p) + special.xlog1py(n - k, -p))


def binom_cdf(k, n, p):
    """P(B <= k), B ~ Binomial(n, p), for integers k (0 below 0, 1 from n on)."""
    k = np.floor(np.asarray(k, dtype=float))
    j = np.clip(k, 0, max(n - 1, 0))
    return np.where(k < 0, 0.0, np.where(k >= n, 1.0, special.betaincc(j + 1, n - j, p)))


def binom_sf(k, n, p):
    """P(B > k), B ~ Binomial(n, p), for integers k (1 below 0, 0 from n on)."""
    k = np.floor(np.asarray(k, dtype=float))
    j = np.clip(k, 0, max(n - 1, 0))
    return np.where(k < 0, 1.0, np.where(k >= n, 0.0, special.betainc(j + 1, n - j, p)))


def binom_normal_quantile(q: float, n: int, p: float) -> float:
    """The normal approximation's q-quantile of Binomial(n, p), n p + Phi^-1(q) sqrt(n p (1 - p)):
    where the exact searches of the order-statistic ranks start (-inf / inf at q = 0 / 1)."""
    return n * p + float(normal_ppf(q)) * math.sqrt(n * p * (1.0 - p))


def trim_mean(x, proportiontocut: float) -> float:
    """The mean of ``x`` without its ``int(proportiontocut n)`` smallest and largest values
    (``scipy.stats.trim_mean`` of a 1-D sample)."""
    a = np.asarray(x, dtype=float).ravel()
    n = a.shape[0]
    lower = int(proportiontocut * n)
    upper = n - lower
    if lower > upper:
        raise ValueError(f"proportiontocut {proportiontocut} is more than a half")
    return np.mean(np.partition(a, (lower, upper - 1))[lower:upper])
