"""Repeated confidence bounds on a grid of looks: what a run that stopped by its rule can claim.

A run with a stop rule (``until``, :mod:`reentry_mc.stats.stopping`) looks at its samples
after every ``every`` samples (1024, 2048, ...; the last look at ``max_n``) and stops at
the first look where the rule holds. A bound computed at the stop as if n had been fixed
in advance does not hold its confidence: the looks select the runs whose bound happens to
be low (``r_deploy_dps:p99/90 rel 0.02`` on gamma data covers the true P99 in 0.87 of the
runs, not 0.90; docs/verification.md). The bounds of this module hold at every look of the
grid at once,

    P(the bound misses at some look j = 1 .. J) <= alpha,

so they hold at any stop that any rule may choose on the grid, for the rule's own
quantity and for every limit that ``verify`` applies to the file later.

Method: error spending over the looks (Lan & DeMets 1983) with the exact crossing
probabilities of a binomial walk (Armitage, McPherson & Rowe 1969); the bounds are
repeated confidence bounds (Jennison & Turnbull 1989). For a fraction theta and F_j the
number of samples "outside" (each with probability theta) among the first n_j, the
boundary at look j is the largest integer c_j with

    P_theta(F_i <= c_i for some i < j, or F_j <= c_j) <= alpha*(j),
    alpha*(j) = alpha ln(1 + j) / ln(1 + J),

J the number of looks up to ``max_n``: the error is spent over the looks in proportion to
the logarithm of their count, which keeps the boundary about the same number of standard
deviations from the mean at every look (a Pocock-type design: 2.3 at alpha = 0.10 over
98 looks, against 1.28 for one look). The probabilities are exact: the distribution of F
over the paths that have not crossed is carried from look to look (a convolution with
Binomial(n_j - n_(j-1), theta)); only the mass more than :data:`TAIL_SD` standard
deviations plus :data:`TAIL_COUNTS` counts above the mean is dropped (below 1e-30 at each
look, by Bernstein's inequality).

From the boundary:

- the **tolerance rank** at look j for coverage p at confidence 1 - alpha is
  ``r_j = n_j - c_j(1 - p)``: x_(r_j) lies below the P_p quantile only when at most c_j
  samples lie at or above it, which for every distribution happens at some look with
  probability at most alpha (the count at or above the quantile is a walk with a step
  probability of at least 1 - p, which crosses less often);
- a limit **passes** at look j when at most ``c_j(1 - p)`` samples are outside it: if more
  than 1 - p of the cases are outside, a run passes at some look with probability at most
  alpha, whatever the rule that stopped it;
- the **look confidence** C_j (:func:`look_confidence`) is the confidence of a fixed-n
  bound with the rank r_j, ``P(Binomial(n_j, p) <= r_j - 1)``: the fixed-n verdict and
  Clopper-Pearson bound at C_j decide every limit exactly as the boundary does (a fraction
  outside of k of n_j passes when k <= n_j - r_j, i.e. when the Clopper-Pearson bound at
  C_j is at most 1 - p). C_j is about 0.99 for 90 % at every look of the default grid.

References
----------
.. [LD83] K. K. G. Lan and D. L. DeMets, "Discrete sequential boundaries for clinical
   trials", *Biometrika* 70(3), 659-663, 1983.
.. [AMR69] P. Armitage, C. K. McPherson and B. C. Rowe, "Repeated significance tests on
   accumulating data", *Journal of the Royal Statistical Society A* 132(2), 235-244, 1969.
.. [JT89] C. Jennison and B. W. Turnbull, "Interim analyses: the repeated confidence
   interval approach", *Journal of the Royal Statistical Society B* 51(3), 305-361, 1989;
   and *Group Sequential Methods with Applications to Clinical Trials*, Chapman &
   Hall/CRC, 2000, ch. 7 (error spending) and ch. 9 (repeated confidence intervals).
"""

from __future__ import annotations

import functools
import math
import numbers
from dataclasses import dataclass

import numpy as np

from .. import distributions
from ..errors import invalid

__all__ = [
    "Looks",
    "looks_of",
    "SPENDING",
    "METHOD",
    "spent",
    "boundaries",
    "rank",
    "look_confidence",
    "first_look_with_rank",
    "TAIL_SD",
    "TAIL_COUNTS",
]

#: The spending function's name, as the metadata of a run records it.
SPENDING = "alpha ln(1 + j) / ln(1 + J)"
#: The method in one line (the metadata's and the verdict's).
METHOD = (
    "repeated confidence bounds over the looks: error spending alpha ln(1 + j) / ln(1 + J) at look j of J "
    "(Lan & DeMets 1983) with exact binomial crossing probabilities (Armitage, McPherson & Rowe 1969; "
    "Jennison & Turnbull 1989)"
)
#: The upper tail of the count dropped from the recursion starts this many standard
#: deviations ...
TAIL_SD = 12.0
#: ... plus this many counts above the mean: by Bernstein's inequality,
#: P(F - mean > t) <= exp(-t^2 / (2 (var + t / 3))) < 1e-30 for t = 12 sd + 50 (for a
#: large variance the exponent tends to 72, for a small one it exceeds 1.5 t = 75).
TAIL_COUNTS = 50


@dataclass(frozen=True)
class Looks:
    """The looks of a run with a stop rule: after ``every``, 2 ``every``, ... samples and at
    ``max_n`` (the last look, also when it is not a multiple of ``every``)."""

    every: int
    max_n: int

    def __post_init__(self):
        for name in ("every", "max_n"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < 1:
                raise invalid(f"looks.{name}", repr(v), "an integer >= 1")

    @property
    def count(self) -> int:
        """J, the number of looks up to ``max_n``."""
        return -(-self.max_n // self.every)

    def size(self, j: int) -> int:
        """n_j, the samples at look j (1-based)."""
        return min(j * self.every, self.max_n)

    def sizes(self, upto: int | None = None) -> tuple[int, ...]:
        """n_1, ..., n_upto (default: every look)."""
        return tuple(self.size(j) for j in range(1, (self.count if upto is None else upto) + 1))

    def index(self, n: int) -> int:
        """The look j at which the run has n samples; InvalidParameterError when n is not a look."""
        j = -(-int(n) // self.every)
        if not (1 <= j <= self.count and self.size(j) == n):
            raise invalid(
                "stopped_at",
                repr(n),
                f"a look of the run: a multiple of {self.every} up to max_n {self.max_n}, or max_n itself",
            )
        return j


def looks_of(until) -> Looks:
    """The looks of a run that stopped by a rule, from its metadata's ``until`` (``check_every``
    and ``max_n``)."""
    try:
        return Looks(int(until["check_every"]), int(until["max_n"]))
    except (KeyError, TypeError, ValueError):
        raise invalid(
            "until", "a stop rule's metadata without check_every or max_n", "the metadata a run with until writes"
        ) from None


def spent(j: int, alpha: float, looks: Looks) -> float:
    """alpha*(j): the error spent up to look j, ``alpha ln(1 + j) / ln(1 + J)``."""
    return alpha * math.log1p(j) / math.log1p(looks.count)


def _pmf(d: int, theta: float) -> np.ndarray:
    """Binomial(d, theta) on 0 .. its upper window (the dropped tail is below 1e-30)."""
    top = min(d, math.ceil(d * theta + TAIL_SD * math.sqrt(d * theta * (1.0 - theta)) + TAIL_COUNTS))
    return distributions.binom_pmf(np.arange(top + 1), d, theta)


class _Walk:
    """The recursion of the module docstring for one (theta, alpha, looks), carried as far
    as the looks asked so far (extended on demand: a run asks look after look)."""

    def __init__(self, theta: float, alpha: float, looks: Looks):
        self.theta, self.alpha, self.looks = theta, alpha, looks
        self.alive = np.ones(1)  # alive[i]: P(F = off + i and no crossing yet)
        self.off = 0
        self.crossed = 0.0
        self.c: list[int] = []
        self._pmfs: dict[int, np.ndarray] = {}

    def upto(self, j: int) -> list[int]:
        theta, looks = self.theta, self.looks
        while len(self.c) < j:
            k = len(self.c) + 1
            n, d = looks.size(k), looks.size(k) - (looks.size(k - 1) if k > 1 else 0)
            if d not in self._pmfs:
                self._pmfs[d] = _pmf(d, theta)
            alive = np.convolve(self.alive, self._pmfs[d])
            top = math.ceil(n * theta + TAIL_SD * math.sqrt(n * theta * (1.0 - theta)) + TAIL_COUNTS) - self.off
            if top + 1 < alive.size:
                alive = alive[: top + 1]
            cum = np.cumsum(alive)
            budget = spent(k, self.alpha, looks) - self.crossed
            i = int(np.searchsorted(cum, budget, side="right")) - 1  # the largest i with cum[i] <= budget
            self.c.append(self.off + i)  # i = -1: no count rejects at this look (c = off - 1 holds no mass)
            if i >= 0:
                self.crossed += float(cum[i])
                alive = alive[i + 1 :]
                self.off += i + 1
            self.alive = alive
        return self.c[:j]


def _check(theta: float, alpha: float, looks: Looks, upto: int) -> None:
    if not isinstance(looks, Looks):
        raise invalid("looks", type(looks).__name__, "a reentry_mc.stats.sequential.Looks")
    if not (0.0 < theta < 1.0):
        raise invalid("theta", repr(theta), "a fraction in the open interval (0, 1)")
    if not (0.0 < alpha < 1.0):
        raise invalid("alpha", repr(alpha), "an error probability in the open interval (0, 1)")
    if isinstance(upto, bool) or not isinstance(upto, numbers.Integral) or not 1 <= upto <= looks.count:
        raise invalid("look", repr(upto), f"a look 1 .. {looks.count}")


@functools.lru_cache(maxsize=64)
def _walk(theta: float, alpha: float, looks: Looks) -> _Walk:
    return _Walk(theta, alpha, looks)


def boundaries(theta: float, alpha: float, looks: Looks, upto: int | None = None) -> tuple[int, ...]:
    """c_1, ..., c_upto (default: every look): at look j, a count of samples outside of at
    most c_j rejects "theta or more of the cases are outside" (c_j = -1: no count does),
    the boundaries of the module docstring's design for the fraction ``theta`` at error
    ``alpha``. A look's boundary does not depend on the looks after it."""
    upto = looks.count if upto is None and isinstance(looks, Looks) else upto
    _check(float(theta), float(alpha), looks, upto)
    return tuple(_walk(float(theta), float(alpha), looks).upto(int(upto)))


def rank(j: int, coverage: float, confidence: float, looks: Looks) -> int | None:
    """The rank r_j of the repeated upper tolerance bound x_(r_j) at look j for
    ``coverage`` at ``confidence``: ``n_j - c_j(1 - coverage)``; None when no rank exists
    at this look (too few samples for the error spent up to it)."""
    c = boundaries(1.0 - coverage, 1.0 - confidence, looks, j)[j - 1]
    return looks.size(j) - c if c >= 0 else None


def first_look_with_rank(coverage: float, confidence: float, looks: Looks) -> int | None:
    """The first look at which a tolerance rank exists (None: at none up to ``max_n``)."""
    return next((j for j in range(1, looks.count + 1) if rank(j, coverage, confidence, looks) is not None), None)


def look_confidence(j: int, coverage: float, confidence: float, looks: Looks) -> float:
    """The confidence of a fixed-n tolerance bound with the rank of :func:`rank` at look j:
    ``P(Binomial(n_j, coverage) <= r_j - 1)`` (what the design asks of one look; NaN when
    no rank exists). A fixed-n verdict at this confidence is the repeated verdict."""
    r = rank(j, coverage, confidence, looks)
    return math.nan if r is None else float(distributions.binom_cdf(r - 1, looks.size(j), coverage))
