"""The repeated bounds of a run that stopped by its rule (``reentry_mc.stats.sequential``).

- The boundaries of the design equal an enumeration of every path of the binomial walk
  (each path's probability exact, with ``fractions.Fraction``): at each look the error
  spent so far stays within alpha ln(1 + j) / ln(1 + J), and one more count would exceed it.
- The bound at the stop holds its confidence: 4000 sequential runs on each of three
  distributions (gamma, lognormal, normal), vectorized (``scripts/stop_coverage.py``:
  the rule's own estimate, width, decision and rank at each look), cover the true P99
  in at least the nominal 90 % minus two standard errors; with the fixed-n rank at every
  look (the bound as if n had been planned) the same harness finds the deficit.
- ``verify`` on stopped runs (frames with the metadata a stopped run writes) passes a
  limit at the true P99 in at most 10 % (plus two standard errors) of the runs.
"""

from __future__ import annotations

import itertools
import math
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import special

import reentry_mc as rm
from reentry_mc.results import attach_metadata
from reentry_mc.stats import sequential
from reentry_mc.stats.stopping import parse_until

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import stop_coverage  # noqa: E402

RUNS = 4000
MAX_N = 16384


# --------------------------------------------------------------------------- the design against every path
def crossing(paths, weights, looks, c, upto):
    """P(F_i <= c_i for some look i <= upto), summed over the enumerated paths."""
    sizes = looks.sizes(upto)
    hit = np.zeros(len(paths), dtype=bool)
    for i, n in enumerate(sizes):
        hit |= paths[:, :n].sum(axis=1) <= c[i]
    return sum((w for w, h in zip(weights, hit) if h), Fraction(0))


@pytest.mark.parametrize(
    "every, max_n, theta, alpha",
    [
        (3, 11, Fraction(1, 5), 0.3),
        (4, 12, Fraction(1, 2), 0.1),
        (2, 11, Fraction(1, 10), 0.5),
        (5, 12, Fraction(3, 10), 0.2),
    ],
)
def test_the_boundaries_equal_an_enumeration_of_every_path(every, max_n, theta, alpha):
    looks = sequential.Looks(every, max_n)
    paths = np.array(list(itertools.product((0, 1), repeat=max_n)), dtype=np.int64)  # 1: outside
    k = paths.sum(axis=1)
    weights = [theta ** int(a) * (1 - theta) ** (max_n - int(a)) for a in k]
    c = list(sequential.boundaries(float(theta), alpha, looks))
    assert len(c) == looks.count
    for j in range(1, looks.count + 1):
        budget = Fraction(alpha) * Fraction(math.log1p(j)) / Fraction(math.log1p(looks.count))
        assert crossing(paths, weights, looks, c, j) <= budget, j
        more = c[: j - 1] + [c[j - 1] + 1]
        assert c[j - 1] >= looks.size(j) or crossing(paths, weights, looks, more, j) > budget, j
    assert any(x >= 0 for x in c)


def test_looks_and_ranks():
    looks = sequential.Looks(1024, 100_000)
    assert looks.count == 98 and looks.size(97) == 99_328 and looks.size(98) == 100_000
    assert looks.index(2048) == 2 and looks.index(100_000) == 98
    with pytest.raises(rm.errors.InvalidParameterError, match="a look of the run"):
        looks.index(2000)
    one = sequential.Looks(1024, 1000)  # a single look: the fixed-n rank
    assert sequential.rank(1, 0.99, 0.90, one) == rm.stats.tolerance_rank(1000, 0.99, 0.90)
    # more looks, a later rank: the bound widens to hold at every look
    for j in (1, 10, 98):
        n = looks.size(j)
        r = sequential.rank(j, 0.99, 0.90, looks)
        assert rm.stats.tolerance_rank(n, 0.99, 0.90) < r <= n
        c = sequential.look_confidence(j, 0.99, 0.90, looks)
        assert (
            0.98 < c < 0.995 and rm.stats.tolerance_rank(n, 0.99, c) == r
        )  # the fixed-n rank at the look's confidence


# --------------------------------------------------------------------------- the bound at the stop
CASES = [
    ("gamma(2)", "r_deploy_dps:p99/90 rel 0.05"),
    ("lognormal(0, 1)", "r_deploy_dps:p99/90 rel 0.10"),
    ("normal(0, 1)", "r_deploy_dps:p99/90 abs 0.15"),
]


@pytest.mark.parametrize("name, rule", CASES)
def test_the_bound_at_the_stop_holds_its_confidence(name, rule):
    r = parse_until(rule)
    after = stop_coverage.simulate(r, stop_coverage.DISTRIBUTIONS[name], MAX_N, RUNS, seed=11)
    cov, se = after.coverage
    assert cov >= r.confidence - 2 * se, (name, rule, cov, se)
    assert np.median(after.n) < MAX_N  # the rule does stop runs (not all at max_n)


def test_the_harness_finds_the_deficit_of_the_fixed_n_rank():
    """The runs judged by the fixed-n rank at every look (the bound as if n had been planned): the
    looks select low bounds, and the coverage falls below the nominal (0.87 of 0.90)."""
    r = parse_until("r_deploy_dps:p99/90 rel 0.03")
    before = stop_coverage.simulate(r, stop_coverage.DISTRIBUTIONS["gamma(2)"], MAX_N, RUNS, seed=11, fixed=True)
    cov, se = before.coverage
    assert cov < r.confidence - 2 * se, (cov, se)


def test_verify_on_stopped_runs_passes_a_limit_at_the_true_p99_at_most_one_time_in_ten():
    name, text = "lognormal(0, 1)", "r_deploy_dps:p99/90 rel 0.10"
    rule = parse_until(text)
    stops = stop_coverage.simulate(rule, stop_coverage.DISTRIBUTIONS[name], MAX_N, RUNS, seed=12)
    limit = float(np.exp(special.ndtri(0.99)))  # the true P99: 1 % of the cases lie above it
    lim = rm.stats.verdict.as_limits(
        {"requirement": {"coverage": 0.99, "confidence": 0.90}, "limits": {"r_deploy_dps": {"max": limit}}}
    )
    rng = np.random.default_rng(3)

    def frame(i):
        x = stop_coverage.DISTRIBUTIONS[name](stop_coverage.sample_frame(stops, i, rng))
        df = pd.DataFrame({"sample": np.arange(x.size), "status": "ok", "r_deploy_dps": x})
        until = {
            "rule": text,
            "reason": "max_n reached" if stops.n[i] == MAX_N else "rule met",
            "max_n": MAX_N,
            "check_every": 1024,
            "stopped_at": int(stops.n[i]),
            "sequential": {"spending": sequential.SPENDING},
        }
        return attach_metadata(df, {"package": "reentry-mc", "design": "random", "n": x.size, "until": until})

    # verify on every distinct stop and on 60 other runs: the rank it applies at each n, its verdict
    picks = sorted({int(np.flatnonzero(stops.n == n)[0]) for n in np.unique(stops.n)} | set(rng.choice(RUNS, 60)))
    rank_at = {}
    outside = np.count_nonzero(stops.top > 0.99, axis=1)  # samples above the limit (all among the m largest)
    for i in picks:
        t = rm.verify(frame(i), lim)
        joint = t.iloc[-1]
        assert t.attrs["sequential"]["look"] == stops.looks.index(int(stops.n[i])) and joint.side == "joint"
        assert int(joint.n_outside) == outside[i]
        rank_at[int(stops.n[i])] = int(t.iloc[0]["rank"])
        assert (joint.verdict == "PASS") == (outside[i] <= stops.n[i] - rank_at[int(stops.n[i])])
    passed = np.array([outside[i] <= n - rank_at[int(n)] for i, n in enumerate(stops.n)])
    rate, se = passed.mean(), math.sqrt(0.1 * 0.9 / RUNS)
    assert rate <= 0.10 + 2 * se, rate
