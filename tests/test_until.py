"""Stop when the answer is tight enough: ``run --until RULE [--max-n N]``.

The stop is checked against an independent computation on a fixed-n run (the bound by the
repeated rank of the look, whose design ``tests/test_sequential.py`` checks against an
enumeration of every path; the fixed-n ranks by exact integer binomial sums; the estimate
by ``numpy.percentile``), and the rows of a run that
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
from reentry_mc.stats import sequential
from reentry_mc.stats.stopping import parse_until

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
FAST = {"dt_s": 0.2, "trajectory_dt_s": 1.0}
RULE, SEED, MAX_N = "r_deploy_dps:p99/90 rel 0.08", 3, 8192  # not met at 1024 samples, met at 2048 (checked below)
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


def independent_check(df: pd.DataFrame, m: int, width: float = 0.08, max_n: int = MAX_N):
    """The estimate, the bound (the look's repeated rank) and whether the rule holds at m samples."""
    x = np.where(df.status[:m] == "ok", np.abs(df.r_deploy_dps[:m]), np.inf)
    looks = sequential.Looks(1024, max_n)
    r = sequential.rank(looks.index(m), 0.99, 0.90, looks)
    bound = float(np.sort(x)[r - 1])
    est = float(np.percentile(x, 99))
    return est, bound, (bound - est) <= width * abs(est)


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
        until=RULE, max_n=MAX_N, seed=SEED, vehicle=vehicle, threads=1, chunk_size=300, out=out, progress=False, **FAST
    )
    assert_same_rows(got, fixed)
    assert_same_rows(rm.read_results(out), fixed)  # the file (its metadata written at close) reads as the same frame
    u = rm.read_metadata(out)["until"]
    assert rm.read_metadata(out)["n"] == 2048 and got.attrs["n"] == 2048
    assert u["rule"] == RULE and u["stopped_at"] == 2048 and u["reason"] == "rule met" and u["max_n"] == MAX_N
    looks = sequential.Looks(1024, MAX_N)
    assert u["estimate"] == pytest.approx(e2, rel=1e-12) and u["bound"] == b2
    assert u["rank"] == sequential.rank(2, 0.99, 0.90, looks) > rank_exact(2048, 99, 90)  # wider than a fixed n's
    seq = u["sequential"]
    assert seq["look"] == 2 and seq["looks"] == 8 and seq["rank"] == u["rank"]
    assert seq["fixed_n_rank"] == rank_exact(2048, 99, 90) and seq["spending"] == sequential.SPENDING
    assert (
        [c[0] for c in u["checks"]] == [1024, 2048]
        and u["checks"][0][2] == b1
        and u["checks"][0][1] == pytest.approx(e1, rel=1e-12)
    )
    assert u["check_every"] == rm.dispersions.BLOCK_SIZE == 1024


def test_on_dask_the_same_stop_and_rows(fixed, vehicle, tmp_path):
    distributed = pytest.importorskip("distributed")
    rule = "r_deploy_dps:p99/90 rel 0.11"  # met at the first check (1024), which falls inside the second task's block
    assert independent_check(fixed, 1024, width=0.11)[2]
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    client = distributed.Client(cluster)
    try:
        out = tmp_path / "u.ds"
        got = rm.run_dispersions(
            until=rule,
            max_n=MAX_N,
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
    import pyarrow.parquet as pq

    assert all(str(pq.read_schema(out / p).field("status").type) == "string" for p in parts)  # one schema
    e1, b1, _ = independent_check(fixed, 1024, width=0.11)
    assert (
        md["until"]["bound"] == b1 and md["until"]["sequential"]["look"] == 1
    )  # the same repeated bound as a local run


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


def test_verify_on_a_stopped_run_uses_the_repeated_bounds_and_says_so(fixed, vehicle, tmp_path, capsys):
    """End to end: a run that stopped by its rule at 2048 samples (look 2 of 8), verified against a
    limit between the fixed-n tolerance bound and the repeated one: the same rows as a fixed-n run
    of 2048 pass, the stopped run does not (its bound accounts for the looks), and the output says so."""
    out = tmp_path / "u.parquet"
    rm.run_dispersions(
        until=RULE, max_n=MAX_N, seed=SEED, vehicle=vehicle, out=out, progress=False, return_frame=False, **FAST
    )
    df = rm.read_results(out)
    assert len(df) == 2048 and df.attrs["until"]["stopped_at"] == 2048
    x = np.sort(np.where(df.status == "ok", np.abs(df.r_deploy_dps), np.inf))
    looks = sequential.Looks(1024, MAX_N)
    fixed_r, repeated_r = rank_exact(2048, 95, 90), sequential.rank(2, 0.95, 0.90, looks)
    assert fixed_r < repeated_r and x[fixed_r - 1] < x[repeated_r - 1]
    limit = float((x[fixed_r - 1] + x[repeated_r - 1]) / 2)
    lim = tmp_path / "l.toml"
    lim.write_text(
        f"[requirement]\ncoverage = 0.95\nconfidence = 0.90\n[limits]\nr_deploy_dps = {{ max = {limit!r} }}\n"
    )
    t = rm.verify(fixed, lim)  # the same rows, a run of n = 2048 planned in advance
    assert t.attrs["sequential"] is None and t.attrs["verdict"] == "PASS" and t.iloc[0]["rank"] == fixed_r
    t = rm.verify(out, lim)
    assert t.attrs["verdict"] == "FAIL" and t.iloc[0]["rank"] == repeated_r
    assert t.attrs["sequential"]["look"] == 2 and t.attrs["sequential"]["looks"] == 8
    assert t.attrs["confidence_used"] == pytest.approx(sequential.look_confidence(2, 0.95, 0.90, looks))
    assert t.iloc[0].tolerance_bound == x[repeated_r - 1] and t.iloc[-1].side == "joint"
    from reentry_mc.cli import main

    capsys.readouterr()
    assert main(["verify", str(out), "--limits", str(lim)]) == 3
    text = capsys.readouterr().out
    assert f"stop rule {RULE}: rule met at n = 2048, look 2 of 8" in text, text
    assert "repeated confidence bounds over those looks" in text and f"x({repeated_r})" in text
    assert f"in place of the fixed-n x({fixed_r})" in text
    with pytest.raises(rm.errors.InvalidParameterError, match="the whole run"):
        rm.verify(df.iloc[:1024], lim)  # a part of a stopped run is not what its bounds account for
    from reentry_mc.report import build_report

    info = build_report(out, tmp_path / "r.html", limits=lim)  # the report's first screen says it too
    assert info["verdict"] == "FAIL"
    page = (tmp_path / "r.html").read_text(encoding="utf-8")
    head = page[page.index('<section id="verdict">') : page.index("</section>")]
    assert "id='verdict-stop'" in head and "look 2 of 8" in head
    assert head.index('data-side="joint"') < head.index('data-side="max"')


def test_a_stopped_run_and_a_fixed_n_run_have_one_schema(tmp_path):
    import pyarrow.parquet as pq

    a, b = tmp_path / "fixed.parquet", tmp_path / "until.parquet"
    rm.run_dispersions(n=40, seed=1, out=a, progress=False, return_frame=False, **FAST)
    rm.run_dispersions(
        until="r_deploy_dps:p99/90 abs 1e-9", max_n=40, seed=1, out=b, progress=False, return_frame=False, **FAST
    )
    sa, sb = pq.read_schema(a).remove_metadata(), pq.read_schema(b).remove_metadata()
    assert sa.equals(sb), (sa, sb)
    assert str(sa.field("status").type) == str(sb.field("status_detail").type) == "string"


def test_the_width_is_infinite_not_nan_when_failed_samples_reach_the_estimate():
    rule = parse_until("r_deploy_dps:p99/90 rel 0.02")
    x = np.r_[np.arange(1.0, 981.0), np.full(44, np.inf)]  # 4 % failed: the P99 estimate itself is +inf
    c = rule.evaluate(x)
    assert c.estimate == math.inf and c.width == math.inf and not c.met
    line = rule.describe(c)
    assert "nan" not in line and "infinite (failed samples reach the bound)" in line
    assert rule.width_text(0.0123) == "1.23%" and parse_until("r_deploy_dps:p99/90 abs 1").width_text(2.5) == "2.5"
