"""Stop a run when the answer is tight enough: the ``until`` rule.

A rule ``QUANTITY:pCOVERAGE/CONFIDENCE (rel|abs) WIDTH``, e.g. ``r_deploy_dps:p99/90 rel
0.02``, reads: "the one-sided CONFIDENCE-confidence upper tolerance bound of QUANTITY for
COVERAGE coverage (the upper confidence bound of its P_COVERAGE percentile) lies within
WIDTH of the P_COVERAGE estimate", relative to the estimate (``rel``: ``bound - estimate
<= WIDTH |estimate|``) or absolute (``abs``: ``bound - estimate <= WIDTH``, in the
quantity's unit). COVERAGE and CONFIDENCE are percentages (``p99.73/95``).

As in a verdict (:mod:`reentry_mc.stats.verdict`), a rate (``*_dps``) is taken in
magnitude and a failed sample counts as +inf: the bound is the order statistic
``x_(r)`` of all the samples so far; the estimate is the linearly interpolated
P_COVERAGE percentile of the same values (NumPy's default ``linear`` estimator, +inf when
it reaches a failed sample). The rule is not met while no rank exists (too few samples)
or while the bound is infinite.

A run with a rule (``run_dispersions(until=..., max_n=...)``, ``reentry-mc run --until``)
checks it at every multiple of the sampler's block (:data:`CHECK_EVERY` = 1024 samples)
and at ``max_n``, and stops at the first of these looks where it holds. Stopping at the
first look where the bound is tight selects runs whose bound is low, so the rank r is not
the fixed-n rank of :func:`~reentry_mc.stats.verdict.tolerance_rank` but the repeated
one of :mod:`reentry_mc.stats.sequential` (error spending over the looks up to
``max_n``): the bound at the stop covers the P_COVERAGE percentile with the stated
confidence whatever look the run stopped at. Sample i depends only on (seed, i), so the
rows are those of a fixed-n run of the size it stopped at.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from decimal import Decimal

import numpy as np

from ..errors import invalid
from . import sequential
from .verdict import is_rate, limit_values, tolerance_rank

__all__ = [
    "StopRule",
    "StopCheck",
    "StopTracker",
    "parse_until",
    "CHECK_EVERY",
    "RULE_FORM",
    "MODES",
    "REASONS",
]

#: Samples between two checks of a rule: the sampler's block (``dispersions.BLOCK_SIZE``).
CHECK_EVERY = 1024
#: The form of a rule, as error messages show it.
RULE_FORM = "QUANTITY:pCOVERAGE/CONFIDENCE rel|abs WIDTH, e.g. r_deploy_dps:p99/90 rel 0.02"
#: The width modes.
MODES = ("rel", "abs")
#: Why a run with a rule stopped (its metadata's ``until.reason``).
REASONS = ("rule met", "max_n reached")
_NUMBER = r"[0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?"


@dataclass(frozen=True)
class StopCheck:
    """The state of a rule after n samples."""

    n: int
    estimate: float
    bound: float
    rank: int | None
    width: float
    met: bool
    #: The look (1-based) of the run's grid, None for a check off the grid.
    look: int | None = None

    def as_dict(self) -> dict:
        return {
            "n": self.n,
            "estimate": self.estimate,
            "bound": self.bound,
            "rank": self.rank,
            "width": self.width,
            "met": self.met,
            "look": self.look,
        }


@dataclass(frozen=True)
class StopRule:
    """A parsed ``until`` rule (:func:`parse_until`)."""

    quantity: str
    coverage: float
    confidence: float
    mode: str
    width: float

    @property
    def text(self) -> str:
        """The rule in its canonical form."""
        return f"{self.quantity}:p{100 * self.coverage:.10g}/{100 * self.confidence:.10g} {self.mode} {self.width:.10g}"

    @property
    def label(self) -> str:
        """What the rule bounds, in words: ``P99/90 of |r_deploy_dps|``."""
        q = f"|{self.quantity}|" if is_rate(self.quantity) else self.quantity
        return f"P{100 * self.coverage:.10g}/{100 * self.confidence:.10g} of {q}"

    def positions(self, n: int) -> tuple[int, int, float]:
        """The estimate's order statistics among n values: 0-based indices ``lo``, ``hi``
        of the sorted values and the weight ``frac`` of the upper one (NumPy's ``linear``:
        h = (n - 1) coverage, lo = floor(h))."""
        h = (n - 1) * self.coverage
        lo = int(math.floor(h))
        return lo, min(lo + 1, n - 1), h - lo

    def decide(self, x_lo, x_hi, frac: float, bound):
        """The estimate, width and whether the rule holds, from the order statistics
        ``x_lo``, ``x_hi`` (:meth:`positions`) and the bound, elementwise (arrays of runs):
        ``(estimate, width, met)``. The width is relative to |estimate| (``rel``) or in the
        quantity's unit (``abs``); +inf when failed samples reach the bound or the estimate."""
        xl, xh, b = (np.asarray(a, dtype=np.float64) for a in (x_lo, x_hi, bound))
        with np.errstate(invalid="ignore"):
            between = np.where(np.isinf(xl) | np.isinf(xh), math.inf, xl + frac * (xh - xl))
            est = np.where((frac == 0.0) | (xl == xh), xl, between)
            finite = np.isfinite(b) & np.isfinite(est)
            gap = np.where(finite, b - est, math.inf)
            if self.mode == "rel":
                size = np.abs(est)
                ratio = np.where(size > 0.0, gap / np.where(size > 0.0, size, 1.0), np.where(gap == 0.0, 0.0, math.inf))
                width = np.where(finite, ratio, math.inf)
                met = finite & (gap <= self.width * size)
            else:
                width = gap
                met = finite & (gap <= self.width)
        return est, width, met

    def evaluate(self, values, rank: int | None = None, look: int | None = None) -> StopCheck:
        """The rule on ``values`` (one per sample, rates in magnitude, failed samples +inf),
        with the bound x_(rank) (default: the fixed-n rank of
        :func:`~reentry_mc.stats.verdict.tolerance_rank`; a run passes the repeated rank of
        its look, :meth:`rank_at`)."""
        x = np.asarray(values, dtype=np.float64).ravel()
        n = x.size
        r = (
            rank
            if rank is not None or look is not None
            else (tolerance_rank(n, self.coverage, self.confidence) if n else None)
        )
        if r is None:
            return StopCheck(n, math.nan, math.nan, None, math.nan, False, look)
        lo, hi, frac = self.positions(n)
        part = np.partition(x, sorted({lo, hi, r - 1}))
        est, width, met = self.decide(part[lo], part[hi], frac, part[r - 1])
        return StopCheck(n, float(est), float(part[r - 1]), r, float(width), bool(met), look)

    def looks(self, max_n: int, check_every: int = CHECK_EVERY) -> sequential.Looks:
        """The looks of a run with this rule: every ``check_every`` samples and at ``max_n``."""
        return sequential.Looks(int(check_every), int(max_n))

    def rank_at(self, look: int, looks: sequential.Looks) -> int | None:
        """The rank of the bound at a look: the repeated tolerance rank of
        :func:`reentry_mc.stats.sequential.rank` (None: no rank at this look yet)."""
        return sequential.rank(look, self.coverage, self.confidence, looks)

    def values(self, frame) -> np.ndarray:
        """The values this rule judges in a results frame: rates in magnitude, failed samples +inf."""
        return limit_values(frame, self.quantity, fill=math.inf)

    def width_text(self, width: float) -> str:
        """A width as the messages show it: a percentage (``rel``) or a number (``abs``);
        "infinite (failed samples reach the bound)" when it is not finite."""
        if not math.isfinite(width):
            return "infinite (failed samples reach the bound)" if width == math.inf else "-"
        return f"{width:.2%}" if self.mode == "rel" else f"{width:.4g}"

    def describe(self, check: StopCheck) -> str:
        """One line: the current bound, estimate and width against the target (the progress bar's)."""
        if check.rank is None:
            return f"{self.label}: no bound yet (n {check.n})"
        return (
            f"{self.label} bound {check.bound:.4g} (estimate {check.estimate:.4g}, {self.mode} width "
            f"{self.width_text(check.width)} / {self.width_text(self.width)})"
        )


def _bad(text: str, what: str):
    return invalid("until", repr(text), f"{what}; the form {RULE_FORM}")


def parse_until(text: str | StopRule, quantities=None) -> StopRule:
    """Parse a rule ``QUANTITY:pCOVERAGE/CONFIDENCE (rel|abs) WIDTH``.

    ``quantities``: the allowed quantity names (default: every numeric column of a
    results file). Errors (:class:`~reentry_mc.errors.InvalidParameterError`, field
    ``until``) name the rule and what is wrong.

    >>> parse_until("r_deploy_dps:p99/90 rel 0.02")
    StopRule(quantity='r_deploy_dps', coverage=0.99, confidence=0.9, mode='rel', width=0.02)
    """
    if isinstance(text, StopRule):
        return text
    if not isinstance(text, str):
        raise invalid("until", repr(text), f"a rule string of the form {RULE_FORM}")
    if quantities is None:
        from ..results import OUTPUT_COLUMNS, PARACHUTE_COLUMNS, TEXT_COLUMNS

        quantities = [k for k in {**OUTPUT_COLUMNS, **PARACHUTE_COLUMNS} if k not in TEXT_COLUMNS]
    s = text.strip()
    head, colon, rest = s.partition(":")
    q = head.strip()
    if not colon:
        raise _bad(text, "no ':' after the quantity")
    if q not in quantities:
        raise _bad(text, f"unknown quantity {q!r} (allowed: {', '.join(quantities)})")
    parts = rest.split()
    if len(parts) != 3:
        raise _bad(text, f"expected 'pCOVERAGE/CONFIDENCE', 'rel' or 'abs' and a width after '{q}:'")
    m = re.fullmatch(rf"[pP]({_NUMBER})/({_NUMBER})", parts[0])
    if m is None:
        raise _bad(text, f"{parts[0]!r} is not pCOVERAGE/CONFIDENCE in percent, e.g. p99/90")
    cov, conf = (
        float(m.group(1)),
        float(m.group(2)),
    )  # percent; divided in decimal below (99.73 -> 0.9973 exactly as typed)
    if not 0.0 < cov < 100.0:
        raise _bad(text, f"coverage {cov:g} % outside (0, 100)")
    if not 0.0 < conf < 100.0:
        raise _bad(text, f"confidence {conf:g} % outside (0, 100)")
    if parts[1] not in MODES:
        raise _bad(text, f"{parts[1]!r} is neither 'rel' nor 'abs'")
    try:
        width = float(parts[2])
    except ValueError:
        raise _bad(text, f"width {parts[2]!r} is not a number") from None
    if not (math.isfinite(width) and width > 0.0):
        raise _bad(text, f"width {parts[2]} is not a finite number > 0")
    return StopRule(q, float(Decimal(m.group(1)) / 100), float(Decimal(m.group(2)) / 100), parts[1], width)


class StopTracker:
    """The values of a rule's quantity as a run produces them, in sample order, and the
    rule's check at any look of the run (:meth:`check`), with the history of the checks.

    ``max_n``: the run's cap (the last look); with it the checks use the repeated ranks
    of :mod:`reentry_mc.stats.sequential` on the looks every ``check_every`` samples.
    Without it (None), the fixed-n ranks (a check that is not part of a run's stop)."""

    def __init__(self, rule: StopRule, max_n: int | None = None, check_every: int = CHECK_EVERY):
        self.rule = rule
        self._parts: list[np.ndarray] = []
        self.n = 0
        self.checks: list[StopCheck] = []
        self.looks = None if max_n is None else rule.looks(max_n, check_every)

    def add(self, values) -> None:
        v = np.asarray(values, dtype=np.float64).ravel()
        self._parts.append(v)
        self.n += v.size

    def check(self) -> StopCheck:
        if len(self._parts) > 1:
            self._parts = [np.concatenate(self._parts)]
        x = self._parts[0] if self._parts else np.zeros(0)
        if self.looks is None:
            c = self.rule.evaluate(x)
        else:
            j = self.looks.index(self.n)
            c = self.rule.evaluate(x, rank=self.rule.rank_at(j, self.looks), look=j)
        self.checks.append(c)
        return c

    def metadata(self, *, max_n: int, stopped_at: int, reason: str, check_every: int = CHECK_EVERY) -> dict:
        """What a results file records of the rule: the rule, why and where it stopped,
        the bound and estimate there, every check ``[n, estimate, bound]``, and the
        repeated-bound design (``sequential``: the method, the spending, the number of
        looks, the look it stopped at, the rank there and the fixed-n rank it replaces,
        and the look's confidence) that ``verify`` applies to the file."""
        last = self.checks[-1] if self.checks else StopCheck(0, math.nan, math.nan, None, math.nan, False)
        r = self.rule
        looks = r.looks(max_n, check_every)
        j = looks.index(stopped_at)
        fixed = tolerance_rank(stopped_at, r.coverage, r.confidence)
        return {
            "rule": r.text,
            "quantity": r.quantity,
            "magnitude": is_rate(r.quantity),
            "coverage": r.coverage,
            "confidence": r.confidence,
            "mode": r.mode,
            "width": r.width,
            "max_n": int(max_n),
            "check_every": int(check_every),
            "stopped_at": int(stopped_at),
            "reason": reason,
            "estimate": last.estimate,
            "bound": last.bound,
            "rank": last.rank,
            "width_at_stop": last.width,
            "checks": [[c.n, c.estimate, c.bound] for c in self.checks],
            "sequential": {
                "method": sequential.METHOD,
                "spending": sequential.SPENDING,
                "looks": looks.count,
                "look": j,
                "rank": sequential.rank(j, r.coverage, r.confidence, looks),
                "fixed_n_rank": fixed,
                "look_confidence": sequential.look_confidence(j, r.coverage, r.confidence, looks),
            },
        }
