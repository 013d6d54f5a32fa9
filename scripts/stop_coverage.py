"""What a stop rule's bound covers at the stop, and what the repeated bounds cost: a simulation.

    python scripts/stop_coverage.py                 # the table of docs/verification.md (6000 runs a row, ~3 min)
    python scripts/stop_coverage.py --runs 1000     # quicker, wider intervals

Each run draws samples of a known distribution block by block and checks a stop rule
(``reentry_mc.stats.stopping.StopRule``: its estimate, width and decision, and the rank of
its bound at each look) at every look of the grid (every 1024 samples and at ``max_n``),
and stops at the first where it holds. At the stop, the bound covers when it is at least
the distribution's true quantile. Twice: with the fixed-n rank at every look (how the rule
was judged before the repeated bounds: the bound of a fixed n, as if the run had been
planned to stop there), and with the rule's repeated rank (``StopRule.rank_at``).

The runs are vectorized by the probability integral transform: a sample is x = F^-1(u), u
uniform, so the order statistics of x are those of u mapped through F^-1. A run keeps
only its ``m`` largest u (every order statistic the rule reads lies among them): the new
u of a block that exceed the current m-th largest t are Binomial(1024, 1 - t) in number and
uniform on (t, 1), the others can never enter. :func:`sample_frame` fills a run's
remaining samples as uniform below t (their conditional distribution), for a verdict on
the whole run. ``tests/test_sequential.py`` imports this module.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass

import numpy as np
from scipy import special

from reentry_mc.stats.stopping import StopRule, parse_until
from reentry_mc.stats.verdict import tolerance_rank

#: The distributions of the study, as inverse CDFs of u in (0, 1).
DISTRIBUTIONS = {
    "gamma(2)": lambda u: special.gammaincinv(2.0, u),
    "lognormal(0, 1)": lambda u: np.exp(special.ndtri(u)),
    "normal(0, 1)": lambda u: special.ndtri(u),
}
#: The rows of docs/verification.md: (distribution, rule, max_n).
TABLE = [
    ("gamma(2)", "r_deploy_dps:p99/90 rel 0.02", 100_000),
    ("gamma(2)", "r_deploy_dps:p99/90 rel 0.03", 100_000),
    ("lognormal(0, 1)", "r_deploy_dps:p99/90 rel 0.10", 100_000),
    ("normal(0, 1)", "r_deploy_dps:p99.73/95 abs 0.15", 100_000),
    ("gamma(2)", "r_deploy_dps:p99/90 rel 0.05", 16_384),
]


@dataclass
class Stops:
    """The outcome of :func:`simulate`: per run, where it stopped, whether its bound covers the
    true quantile there, and its ``m`` largest u at the stop (ascending)."""

    n: np.ndarray
    covered: np.ndarray
    top: np.ndarray
    looks: object

    @property
    def coverage(self) -> tuple[float, float]:
        """The fraction of runs whose bound covers, and its standard error."""
        c = float(self.covered.mean())
        return c, math.sqrt(c * (1.0 - c) / self.covered.size)


def kept(rule: StopRule, max_n: int) -> int:
    """How many of the largest u a run keeps: every order statistic the rule reads at any look,
    and enough above the quantile for a count of the samples beyond it (12 sd of it)."""
    lo, _, _ = rule.positions(max_n)
    sd = math.sqrt(max_n * rule.coverage * (1.0 - rule.coverage))
    return int(max_n - lo + math.ceil(12.0 * sd) + 20)


def simulate(rule: StopRule | str, ppf, max_n: int, runs: int, seed: int, *, fixed: bool = False, every: int = 1024):
    """``runs`` runs of ``rule`` on the distribution ``ppf``, stopped at the first look where the
    rule holds (or at ``max_n``). ``fixed``: the bound's rank at each look is the fixed-n rank
    (``tolerance_rank``) instead of the repeated one."""
    rule = parse_until(rule)
    looks = rule.looks(max_n, every)
    rng = np.random.default_rng(seed)
    m = kept(rule, max_n)
    top = np.full((runs, m), -1.0)  # ascending; -1: not a sample yet
    alive = np.arange(runs)
    stop_n = np.zeros(runs, dtype=np.int64)
    covered = np.zeros(runs, dtype=bool)
    prev = 0
    for j in range(1, looks.count + 1):
        n = looks.size(j)
        t = top[alive]
        tau = np.clip(t[:, 0], 0.0, 1.0)
        count = rng.binomial(n - prev, 1.0 - tau)
        width = int(count.max()) if alive.size else 0
        new = tau[:, None] + (1.0 - tau[:, None]) * rng.random((alive.size, width))
        new[np.arange(width)[None, :] >= count[:, None]] = -1.0
        both = np.concatenate([t, new], axis=1)
        t = np.sort(np.partition(both, both.shape[1] - m, axis=1)[:, -m:], axis=1)
        top[alive] = t
        prev = n
        r = tolerance_rank(n, rule.coverage, rule.confidence) if fixed else rule.rank_at(j, looks)

        def at(i: int) -> np.ndarray:  # the order statistic of 0-based ascending index i among the n samples
            return t[:, m - (n - i)]

        if r is None:
            met = np.zeros(alive.size, dtype=bool)
        else:
            lo, hi, frac = rule.positions(n)
            _, _, met = rule.decide(ppf(at(lo)), ppf(at(hi)), frac, ppf(at(r - 1)))
            covered[alive[met]] = at(r - 1)[met] >= rule.coverage
        if j == looks.count:  # the last look: every run still going stops (max_n reached)
            if r is not None:
                covered[alive[~met]] = at(r - 1)[~met] >= rule.coverage
            met = np.ones(alive.size, dtype=bool)
        stop_n[alive[met]] = n
        alive = alive[~met]
        if alive.size == 0:
            break
    return Stops(stop_n, covered, top, looks)


def sample_frame(stops: Stops, i: int, rng) -> np.ndarray:
    """Every u of run i at its stop, in a random order: its m largest and the rest uniform below
    the smallest of them."""
    n = int(stops.n[i])
    t = stops.top[i]
    t = t[t >= 0.0][-n:]
    u = np.concatenate([t, t[0] * rng.random(n - t.size)]) if t.size < n else t
    return rng.permutation(u)


def false_passes(stops: Stops, rule: StopRule, *, fixed: bool) -> float:
    """The fraction of the runs in which a limit at the true quantile (a fraction 1 - coverage of the
    cases beyond it) passes at the stop: at most n - r samples above it, r the fixed-n or the
    repeated rank of the stop's look for the rule's own coverage and confidence."""
    above = np.count_nonzero(stops.top > rule.coverage, axis=1)
    ranks = {
        int(n): tolerance_rank(int(n), rule.coverage, rule.confidence)
        if fixed
        else rule.rank_at(stops.looks.index(int(n)), stops.looks)
        for n in np.unique(stops.n)
    }
    return float(np.mean([a <= n - ranks[int(n)] for a, n in zip(above, stops.n)]))


#: The false-pass study: (distribution, rule, max_n).
FALSE_PASS = ("lognormal(0, 1)", "r_deploy_dps:p99/90 rel 0.10", 100_000)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=6000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--part", choices=("all", "table", "false-pass"), default="all")
    a = ap.parse_args(argv)
    if a.part in ("all", "false-pass"):
        name, text, max_n = FALSE_PASS
        rule = parse_until(text)
        before = simulate(rule, DISTRIBUTIONS[name], max_n, a.runs, a.seed, fixed=True)
        after = simulate(rule, DISTRIBUTIONS[name], max_n, a.runs, a.seed + 1)
        se = math.sqrt(0.1 * 0.9 / a.runs)
        print(
            f"{name}, {text}, max n {max_n}, {a.runs} runs: a limit at the true P{100 * rule.coverage:g} passes at the "
            f"stop in {false_passes(before, rule, fixed=True):.3f} of the runs with the fixed-n rank, "
            f"{false_passes(after, rule, fixed=False):.3f} with the repeated rank (at most {1 - rule.confidence:g} "
            f"allowed; standard error {se:.3f})"
        )
        if a.part == "false-pass":
            return 0
    print(
        "| distribution | rule | max n | coverage, fixed-n rank | coverage, repeated rank | median stop n, "
        "fixed-n -> repeated | runs at max n, repeated |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, text, max_n in TABLE:
        t0 = time.time()
        rule = parse_until(text)
        before = simulate(rule, DISTRIBUTIONS[name], max_n, a.runs, a.seed, fixed=True)
        after = simulate(rule, DISTRIBUTIONS[name], max_n, a.runs, a.seed + 1)
        (cb, sb), (ca, sa) = before.coverage, after.coverage
        print(
            f"| {name} | `{text.split(':', 1)[1]}` | {max_n} | {cb:.3f} +- {sb:.3f} | {ca:.3f} +- {sa:.3f} "
            f"(nominal {rule.confidence:g}) | {np.median(before.n):.0f} -> {np.median(after.n):.0f} | "
            f"{np.mean(after.n == max_n):.3f} |",
            flush=True,
        )
        print(f"  ({time.time() - t0:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
