"""Stop when the answer is tight enough (issue 11): ``run --until RULE [--max-n N]``.

The stop is checked against an independent computation on a fixed-n run (ranks by exact
integer binomial sums, the estimate by ``numpy.percentile``), and the rows of a run that
stopped by its rule equal, bit for bit, those of the fixed-n run of the size it stopped
at: with 1 thread and a chunk size that does not divide the block, against 2 threads; on
a Dask LocalCluster whose tasks do not end at the stop (the partition it falls in is cut);
and through the command line at ``--max-n``, which also shows the bound in the progress bar.
The runs use coarse steps (0.2 s, 1 s) to stay fast: the rule and the rows do not depend on them.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import reentry_mc as rm
from reentry_mc.errors import InvalidParameterError
from reentry_mc.stats.stopping import parse_until

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
FAST = {"dt_s": 0.2, "trajectory_dt_s": 1.0}
RULE, SEED = "r_deploy_dps:p99/90 rel 0.05", 3  # not met at 1024 samples, met at 2048 (checked below)
MODULE = [sys.executable, "-m", "reentry_mc.cli"]


def rank_exact(n: int, cov_pct: int, conf_pct: int) -> int | None:
    """Smallest r with P(B(n, cov) <= r - 1) >= conf, in integers: sum C(n,i) cov^i (100-cov)^(n-i) >= conf/100 * 100^n."""
    target = conf_pct * 100 ** (n - 1)  # conf/100 * 100^n
    acc = 0
    for r in range(1, n + 1):
        i = r - 1
        acc += math.comb(n, i) * cov_pct**i * (100 - cov_pct) ** (n - i)
        if acc >= target:
            return r
    return None


def independent_check(df: pd.DataFrame, m: int) -> tuple[float, float, bool]:
    x = np.where(df.status[:m] == "ok", np.abs(df.r_deploy_dps[:m]), np.inf)
    bound = float(np.sort(x)[rank_exact(m, 99, 90) - 1])
    est = float(np.percentile(x, 99))
    return est, bound, (bound - est) <= 0.05 * abs(est)


@pytest.fixture(scope="module")
def vehicle():
    return rm.Vehicle.from_toml(EXAMPLES / "paper_with_parachute.toml")


@pytest.fixture(scope="module")
def fixed(vehicle):
    return rm.run_dispersions(n=2048, seed=SEED, vehicle=vehicle, threads=2, progress=False, **FAST)


def assert_same_rows(a: pd.DataFrame, b: pd.DataFrame):
    assert list(a.columns) == list(b.columns) and len(a) == len(b)
    for c in a.columns:
        x, y = a[c].to_numpy(), b[c].to_numpy()
        if x.dtype.kind == "f":
            assert ((x.view(np.uint64) == y.view(np.uint64)) | (np.isnan(x) & np.isnan(y))).all(), c
        else:
            assert (x.astype(str) == y.astype(str)).all(), c


def test_the_run_stops_where_the_rule_first_holds_with_the_rows_of_a_fixed_run(fixed, vehicle, tmp_path):
    e1, b1, met1 = independent_check(fixed, 1024)
    e2, b2, met2 = independent_check(fixed, 2048)
    assert not met1 and met2, "the test's rule must stop at the second block"
    out = tmp_path / "u.parquet"
    got = rm.run_dispersions(
        until=RULE, max_n=8192, seed=SEED, vehicle=vehicle, threads=1, chunk_size=300, out=out, progress=False, **FAST
    )
    assert_same_rows(got, fixed)
    assert_same_rows(rm.read_results(out), fixed)  # the file (its metadata written at close) reads as the same frame
    u = rm.read_metadata(out)["until"]
    assert rm.read_metadata(out)["n"] == 2048 and got.attrs["n"] == 2048
    assert u["rule"] == RULE and u["stopped_at"] == 2048 and u["reason"] == "rule met" and u["max_n"] == 8192
    assert u["estimate"] == pytest.approx(e2, rel=1e-12) and u["bound"] == b2 and u["rank"] == rank_exact(2048, 99, 90)
    assert (
        [c[0] for c in u["checks"]] == [1024, 2048]
        and u["checks"][0][2] == b1
        and u["checks"][0][1] == pytest.approx(e1, rel=1e-12)
    )
    assert u["check_every"] == rm.dispersions.BLOCK_SIZE == 1024


def test_on_dask_the_same_stop_and_rows(fixed, vehicle, tmp_path):
    distributed = pytest.importorskip("distributed")
    rule = "r_deploy_dps:p99/90 rel 0.07"  # met at the first check (1024), which falls inside the second task's block
    assert (
        independent_check(fixed, 1024)[1] - independent_check(fixed, 1024)[0]
        <= 0.07 * independent_check(fixed, 1024)[0]
    )
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    client = distributed.Client(cluster)
    try:
        out = tmp_path / "u.ds"
        got = rm.run_dispersions(
            until=rule,
            max_n=8192,
            seed=SEED,
            vehicle=vehicle,
            client=client,
            out=out,
            block_size=640,
            progress=False,
            **FAST,
        )
    finally:
        client.close()
        cluster.close()
    assert_same_rows(got, fixed.iloc[:1024].reset_index(drop=True))
    parts = sorted(p.name for p in out.iterdir() if p.name.startswith("part-"))
    assert parts == [f"part-{a:012d}.parquet" for a in (0, 640)]  # blocks past 1024 removed, the second cut at 1024
    md = rm.read_metadata(out)
    assert md["n"] == 1024 and md["until"]["stopped_at"] == 1024 and md["until"]["reason"] == "rule met"


def test_max_n_stops_a_rule_that_never_holds_and_the_progress_bar_shows_the_bound(fixed, tmp_path):
    out = tmp_path / "m.parquet"
    p = subprocess.run(
        MODULE
        + [
            "run",
            "--until",
            "r_deploy_dps:p99/90 abs 1e-9",
            "--max-n",
            "1500",
            "--seed",
            str(SEED),
            "--vehicle",
            str(EXAMPLES / "paper_with_parachute.toml"),
            "--dt",
            "0.2",
            "--trajectory-dt",
            "1.0",
            "-o",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 6 and "was not met within --max-n samples (exit code 6)" in p.stderr, p.stderr
    assert "stopped at n = 1500: max_n reached (r_deploy_dps:p99/90 abs 1e-09: bound" in p.stdout, p.stdout
    assert "P99/90 of |r_deploy_dps| bound" in p.stderr and "abs width" in p.stderr, p.stderr
    df = rm.read_results(out)
    assert_same_rows(df, fixed.iloc[:1500].reset_index(drop=True))
    u = df.attrs["until"]
    assert u["stopped_at"] == 1500 and u["reason"] == "max_n reached" and [c[0] for c in u["checks"]] == [1024, 1500]


def test_failed_samples_count_as_infinite_in_the_rule():
    rule = parse_until("r_deploy_dps:p99/90 rel 0.5")
    x = np.r_[np.arange(1.0, 1001.0), np.full(15, np.inf)]
    r = rank_exact(1015, 99, 90)
    c = rule.evaluate(x)
    assert r > 1000 and c.rank == r and c.bound == math.inf and not c.met  # the failures reach the bound: never tight
    c = rule.evaluate(x[:1003])  # 3 failures: the bound is still a finite sample, and 0.5 % wide is within 50 %
    assert c.bound == np.sort(x[:1003])[rank_exact(1003, 99, 90) - 1] < math.inf and c.met
    c = rule.evaluate(np.r_[np.arange(1.0, 1001.0), [np.inf]])
    assert c.estimate == pytest.approx(np.percentile(np.arange(1.0, 1001.0).tolist() + [1e300], 99), rel=1e-12)


@pytest.mark.parametrize(
    "text, what",
    [
        ("r_deploy_dps p99/90 rel 0.02", "no ':'"),
        ("r_dps:p99/90 rel 0.02", "unknown quantity 'r_dps'"),
        ("r_deploy_dps:99/90 rel 0.02", "'99/90' is not pCOVERAGE/CONFIDENCE"),
        ("r_deploy_dps:p100/90 rel 0.02", "coverage 100 % outside"),
        ("r_deploy_dps:p99/0 rel 0.02", "confidence 0 % outside"),
        ("r_deploy_dps:p99/90 relative 0.02", "'relative' is neither"),
        ("r_deploy_dps:p99/90 rel -1", "width -1 is not a finite number > 0"),
        ("r_deploy_dps:p99/90 rel", "expected 'pCOVERAGE/CONFIDENCE'"),
    ],
)
def test_rule_errors_name_the_rule_and_what_is_wrong(text, what):
    with pytest.raises(InvalidParameterError) as e:
        parse_until(text)
    assert e.value.field == "until" and repr(text) in str(e.value) and what in str(e.value), str(e.value)


def test_rule_parses_percent_numbers():
    r = parse_until(" qbar_deploy_pa:P99.73/95 abs 50 ")
    assert (r.quantity, r.coverage, r.confidence, r.mode, r.width) == ("qbar_deploy_pa", 0.9973, 0.95, "abs", 50.0)
    assert r.text == "qbar_deploy_pa:p99.73/95 abs 50"


def test_api_and_cli_refuse_what_does_not_go_with_a_rule(tmp_path, capsys, monkeypatch):
    for kw, needle in [
        ({"n": 10}, "leave n out"),
        ({"design": "sobol", "sobol_base": 4}, "independent random samples"),
        ({"start": 5}, "starts at sample 0"),
    ]:
        with pytest.raises(InvalidParameterError, match=needle):
            rm.run_dispersions(until=RULE, progress=False, **kw)
    with pytest.raises(InvalidParameterError, match="max_n applies"):
        rm.run_dispersions(n=10, max_n=20, progress=False)
    for args, needle in [
        (["--until", "r_dps:p99/90 rel 0.1"], "invalid --until: 'r_dps:p99/90 rel 0.1' \\(allowed: unknown quantity"),
        (["--until", RULE, "-n", "100"], "invalid -n: with --until"),
        (["--max-n", "100"], "invalid --max-n: it caps a run with a stop rule"),
    ]:
        from reentry_mc.cli import main

        monkeypatch.chdir(tmp_path)
        capsys.readouterr()
        rc = main(["run", "-o", "x.parquet"] + args)  # in this process: the same main as the entry point
        lines = capsys.readouterr().err.splitlines()
        assert rc == 2 and len(lines) == 1, lines
        import re

        assert re.search(needle, lines[0]), lines[0]
    assert not list(tmp_path.iterdir())
