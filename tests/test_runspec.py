"""The run as a value and the pieces that run it: RunSpec, the executors, the stop observer, the writers.

The stop observer is checked against an independent computation of the rule at every look
(the repeated rank of :mod:`reentry_mc.stats.sequential`, the estimate by
``numpy.percentile``, as tests/test_until.py does); the executor's chunks against a plain
run's rows for chunk sizes that do not divide the run; the run value against the
arguments it was resolved from.
"""

from __future__ import annotations

import contextlib
import dataclasses

import numpy as np
import pandas as pd
import pytest

import reentry_mc as rm
from reentry_mc.errors import InvalidParameterError, OutputError
from reentry_mc.executors import LocalExecutor, Task, run_tasks
from reentry_mc.observers import StopObserver
from reentry_mc.runspec import RunSpec, resolve_run
from reentry_mc.stats import sequential
from reentry_mc.stats.stopping import parse_until
from reentry_mc.writers import RunFiles

FAST = {"dt_s": 0.2, "trajectory_dt_s": 1.0}


def test_a_run_value_is_resolved_once_and_cannot_change():
    run = resolve_run(n=10, seed=5, dispersions={"mass_scale": {"dist": "fixed", "value": 1.01}}, **FAST)
    assert isinstance(run, RunSpec) and (run.n, run.seed, run.start, run.stop) == (10, 5, 0, 10)
    assert (run.dt_s, run.trajectory_dt_s, run.model, run.scheme, run.design) == (
        0.2,
        1.0,
        "7state",
        "scheduled",
        "random",
    )
    assert run.spec.to_dict()["mass_scale"]["value"] == 1.01 and run.wind.is_calm
    with pytest.raises(dataclasses.FrozenInstanceError):
        run.n = 20  # type: ignore[misc]
    # the same checks and messages as run_dispersions
    for kw, msg in (
        ({"n": 0}, r"invalid n: 0 \(allowed: an integer >= 1 and <= 1 000 000 000\)"),
        ({"seed": -1}, r"invalid seed: -1"),
        ({"n": 4, "max_n": 8}, r"max_n applies to a run with a stop rule"),
        ({"design": "lhs"}, r"invalid design: 'lhs' \(allowed: random, sobol\)"),
    ):
        with pytest.raises(InvalidParameterError, match=msg):
            resolve_run(**kw)
        with pytest.raises(InvalidParameterError, match=msg):
            rm.run_dispersions(progress=False, **kw)


def test_the_local_executor_gives_a_plain_runs_rows_whatever_its_chunks():
    want = rm.run_dispersions(n=11, seed=7, progress=False, **FAST)
    run = resolve_run(n=11, seed=7, **FAST)
    for chunk_size in (3, 11, 64):
        executor = LocalExecutor(threads=1)
        with contextlib.closing(executor.chunks(run_tasks(run, chunk_size))) as chunks:
            got = list(chunks)
        assert [c.start for c in got] == list(range(0, 11, chunk_size))
        df = pd.concat([c.frame for c in got], ignore_index=True)
        pd.testing.assert_frame_equal(df, want.reset_index(drop=True), check_exact=True, check_like=False)
    # one task out of the middle of the run: the same rows as the run's there
    (only,) = LocalExecutor().chunks([Task(run, 4, 9)])
    pd.testing.assert_frame_equal(
        only.frame.reset_index(drop=True), want.iloc[4:9].reset_index(drop=True), check_exact=True
    )


def independent_stop(x: np.ndarray, rule_text: str, check_every: int, max_n: int) -> int:
    """The first look (every ``check_every`` samples, and ``max_n``) where the rule holds, computed directly."""
    rule = parse_until(rule_text)
    looks = sequential.Looks(check_every, max_n)
    m = check_every
    while True:
        m = min(m, max_n)
        r = sequential.rank(looks.index(m), rule.coverage, rule.confidence, looks)
        if r is not None:
            bound = float(np.sort(x[:m])[r - 1])
            est = float(np.percentile(x[:m], 100 * rule.coverage))
            if bound - est <= rule.width * abs(est):
                return m
        if m == max_n:
            return m
        m += check_every


@pytest.mark.parametrize("block", [1024, 1500, 5000])
def test_the_stop_observer_checks_at_every_look_whatever_the_blocks(block):
    rule_text, check_every, max_n = "r_deploy_dps:p99/90 rel 0.12", 1024, 20000
    x = np.abs(np.random.default_rng(11).standard_t(5, size=max_n)) * 40.0 + 100.0
    want = independent_stop(x, rule_text, check_every, max_n)
    assert check_every < want < max_n, want  # the case under test: stopped by its rule, past the first look
    obs = StopObserver(parse_until(rule_text), max_n, check_every)
    for a in range(0, max_n, block):
        if obs.observe(a, x[a : a + block]):
            break
    assert obs.stopped_at == want and obs.reason == "rule met"
    meta = obs.metadata()
    assert [c[0] for c in meta["checks"]] == list(range(check_every, want + 1, check_every))
    assert meta["stopped_at"] == want and meta["max_n"] == max_n
    with pytest.raises(ValueError, match="out of order"):
        StopObserver(parse_until(rule_text), max_n, check_every).observe(1024, x[:10])


def test_run_files_refuse_an_existing_output_before_anything_runs(tmp_path):
    out = tmp_path / "r.parquet"
    out.write_bytes(b"x")
    with pytest.raises(OutputError, match="exists"):
        RunFiles(out, None)
    run = resolve_run(n=5, seed=1, **FAST)
    with RunFiles(out, None, force=True) as files:
        files.open(run.metadata(nominal=run.nominal()))
        for c in LocalExecutor().chunks(run_tasks(run, 2)):
            files.write(c.start, c.frame, c.histories)
        assert out.read_bytes() == b"x"  # written under a temporary name until complete
    pd.testing.assert_frame_equal(
        rm.read_results(out), rm.run_dispersions(n=5, seed=1, progress=False, **FAST), check_exact=True
    )


def test_a_study_point_is_the_run_of_its_vehicle_and_dispersions():
    s = rm.Study.from_dict(
        {"study": {"n": 6, "seed": 2}, "design": {"roll": {"key": "aero.roll_device", "values": [False, True]}}}
    )
    runs = s.run_specs()
    assert [r.n for r in runs] == [6, 6] and [r.seed for r in runs] == [2, 2]
    assert [r.vehicle.config["aero"]["roll_device"] for r in runs] == [False, True]
    for p, run in zip(s.points, runs, strict=True):
        assert run.vehicle == p.vehicle and run.spec is p.spec
        (chunk,) = LocalExecutor().chunks([Task(run, 0, 6)])
        want = rm.run_dispersions(
            n=6,
            seed=2,
            vehicle=p.vehicle,
            dispersions=p.spec,
            dt_s=p.dt_s,
            trajectory_dt_s=p.trajectory_dt_s,
            progress=False,
        )
        pd.testing.assert_frame_equal(chunk.frame, want, check_exact=True, check_like=False)


def test_a_points_run_rebuilds_from_its_partitions_metadata():
    import json

    from reentry_mc.study_run import point_metadata, point_run

    s = rm.Study.from_dict(
        {"study": {"n": 4, "seed": 1}, "design": {"roll": {"key": "aero.roll_device", "values": [False, True]}}}
    )
    for p in s.points:
        got, want = point_run(json.loads(json.dumps(point_metadata(s, p, None)))), s.run_spec(p)
        assert got.vehicle == want.vehicle and got.spec.to_dict() == want.spec.to_dict()
        fields = ("seed", "n", "start", "dt_s", "trajectory_dt_s", "model", "scheme", "design")
        assert [getattr(got, f) for f in fields] == [getattr(want, f) for f in fields]
        assert got.wind.is_calm and want.wind.is_calm
