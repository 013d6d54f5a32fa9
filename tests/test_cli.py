"""The ``reentry-mc`` command line, run as a subprocess, both as
``python -m reentry_mc.cli`` and through the installed ``reentry-mc`` entry point.

The results of ``run`` are compared with the Python API, the numbers printed by
``stats`` with ``rm.yaw_rate_statistics`` of the file read by pandas; errors must be
one line on stderr starting with ``reentry-mc: error:`` with no traceback and leave
no file behind. Each CLI start costs about 1.5 s (imports), so the error cases run
two at a time in a module fixture.
"""

from __future__ import annotations

import concurrent.futures
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import reentry_mc as rm
from reentry_mc.dispersions import DispersionSpec

MODULE = [sys.executable, "-m", "reentry_mc.cli"]


def _entry_point() -> list[str]:
    exe = Path(sys.executable).with_name("reentry-mc")
    if exe.exists():
        return [str(exe)]
    found = shutil.which("reentry-mc")
    if found is None:
        pytest.fail("the reentry-mc entry point is not installed next to this Python nor on PATH")
    return [found]


LAUNCHERS = {"module": lambda: MODULE, "entry_point": _entry_point}


def cli(args, cwd, launcher="module", timeout=120):
    cmd = LAUNCHERS[launcher]() + [str(a) for a in args]
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)


def leftovers(folder) -> list[str]:
    return sorted(n for n in os.listdir(folder) if n.startswith(".partial-"))


def assert_one_line_error(proc, *needles):
    assert proc.returncode != 0, proc.stdout
    assert "Traceback" not in proc.stderr and "Traceback" not in proc.stdout, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, f"expected exactly one line on stderr, got {len(lines)}:\n{proc.stderr}"
    assert lines[0].startswith("reentry-mc: error:"), lines[0]
    for n in needles:
        assert re.search(n, lines[0]), f"{n!r} not in {lines[0]!r}"


def failing_spec_toml(path: Path) -> Path:
    """The default spread plus q0 = 3000 deg/s on ~25 % of the samples (those end at the
    Euler singularity within the first step)."""
    d = DispersionSpec.default().to_dict()
    d["q0_dps"] = {"dist": "choice", "values": [0.0, 3000.0], "probabilities": [0.75, 0.25]}
    DispersionSpec(d).to_toml(path)
    return path


# --------------------------------------------------------------------------- run + stats
FMT = re.compile(r"^\s*(?P<stat>\S.*?)\s+(?P<value>\S+)\s+(?P<lo>\S+)\s+(?P<hi>\S+)\s+(?P<unit>deg/s|-)\s*$")


def _g4(x: float) -> float:
    return float(f"{x:.4g}")


def _parse_yaw_table(text: str) -> dict[str, tuple[float, float, float, str]]:
    lines = text.splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("yaw rate |r| at parachute deployment"))
    header = lines[k + 1].split()
    assert header == ["statistic", "value", "ci_low", "ci_high", "unit"], header
    rows = {}
    for ln in lines[k + 2 :]:
        m = FMT.match(ln)
        if not m:
            break
        rows[m["stat"]] = (float(m["value"]), float(m["lo"]), float(m["hi"]), m["unit"])
    return rows


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


@pytest.mark.parametrize("launcher", ["module", "entry_point"])
def test_run_then_stats(tmp_path, launcher):
    toml = failing_spec_toml(tmp_path / "d.toml")
    n, seed = 80, 13
    p = cli(
        ["run", "-n", n, "--seed", seed, "--dispersions", toml, "-o", "runs.parquet", "-q", "--threads", 2],
        tmp_path,
        launcher,
    )
    assert p.returncode == 0, p.stderr
    assert p.stderr == ""
    assert f"wrote runs.parquet ({n} samples)" in p.stdout
    assert leftovers(tmp_path) == []

    df = pd.read_parquet(tmp_path / "runs.parquet")
    # the same run through the Python API
    api = rm.run_dispersions(n=n, seed=seed, dispersions=DispersionSpec.from_toml(toml), progress=False)
    pd.testing.assert_frame_equal(df, api, check_exact=True)
    bad = int((df["status"] != "ok").sum())
    assert 0 < bad < n and bad == int((df["q0_dps"] == 3000.0).sum())

    s = cli(["stats", "runs.parquet", "--thresholds", "30,60"], tmp_path, launcher)
    assert s.returncode == 0, s.stderr
    out = s.stdout
    assert f"seed {seed}, n {n}" in out
    counts = df["status"].value_counts().to_dict()
    status_line = next(ln for ln in out.splitlines() if ln.startswith("status:"))
    got_counts = {k: int(v) for k, v in (item.rsplit(" ", 1) for item in status_line[len("status: ") :].split(", "))}
    assert got_counts == counts

    want = rm.yaw_rate_statistics(pd.read_parquet(tmp_path / "runs.parquet"), thresholds=[30, 60]).set_index(
        "statistic"
    )
    rows = _parse_yaw_table(out)
    assert list(rows) == list(want.index)
    for stat in (
        "mean",
        "std",
        "min",
        "P50",
        "P90",
        "max",
        "P(|r| > 60 deg/s | ok)",
        "P(|r| > 30 deg/s or failed)",
    ):
        v, lo, hi, unit = rows[stat]
        w = want.loc[stat]
        assert unit == w["unit"], stat
        for got, ref in ((v, w["value"]), (lo, w["ci_low"]), (hi, w["ci_high"])):
            assert _same(got, _g4(ref)), f"{stat}: printed {got}, statistics {ref}"
    # the numbers also agree with a direct computation (independent of the module)
    r = np.abs(df.loc[df.status == "ok", "r_deploy_dps"].to_numpy())
    assert rows["mean"][0] == _g4(r.mean())
    assert rows["max"][0] == _g4(r.max())
    assert rows["P50"][0] == _g4(np.percentile(r, 50))
    assert rows["P(|r| > 60 deg/s | ok)"][0] == _g4(np.mean(r > 60.0))
    assert rows["P(|r| > 60 deg/s or failed)"][0] == _g4((np.sum(r > 60.0) + bad) / n)  # a failed sample exceeds
    assert "estimator NumPy's 'linear'" in out


def test_run_with_histories(tmp_path):
    p = cli(["run", "-n", 6, "--seed", 2, "-o", "h.parquet", "-q", "--histories", "0,4"], tmp_path)
    assert p.returncode == 0, p.stderr
    h = rm.read_histories(tmp_path / "h.parquet.histories")
    assert sorted(h["sample"].unique().tolist()) == [0, 4]
    df = pd.read_parquet(tmp_path / "h.parquet")
    for i in (0, 4):
        last = h[h["sample"] == i].iloc[-1]
        assert last["t_s"] == df["t_deploy_s"].iloc[i]
        assert last["r_dps"] == df["r_deploy_dps"].iloc[i]


# --------------------------------------------------------------------------- errors
def _w(name, text):
    def setup(d: Path):
        (d / name).write_text(text, encoding="utf-8")

    return setup


def _vehicle_toml(name, old, new):
    def setup(d: Path):
        t = rm.Vehicle.paper().to_toml()
        assert old in t
        (d / name).write_text(t.replace(old, new, 1), encoding="utf-8")

    return setup


def _plain_parquet(d: Path):
    pd.DataFrame({"sample": [0, 1], "status": ["ok", "ok"], "r_deploy_dps": [1.0, 2.0]}).to_parquet(d / "plain.parquet")


def _existing(d: Path):
    (d / "x.parquet").write_bytes(b"old")


RUN = ["run", "-n", "4", "-q", "-o", "x.parquet"]
ERROR_CASES = {
    "n=-1": (["run", "-n", "-1", "-q", "-o", "x.parquet"], None, [r"\bn\b"]),
    "seed=x": (["run", "-n", "4", "--seed", "x", "-q", "-o", "x.parquet"], None, [r"seed"]),
    "threads=0": (RUN + ["--threads", "0"], None, [r"threads"]),
    "dt=0": (RUN + ["--dt", "0"], None, [r"\bdt\b"]),
    "histories=abc": (RUN + ["--histories", "abc"], None, [r"histories"]),
    "unknown parameter": (
        RUN + ["--dispersions", "d.toml"],
        _w("d.toml", '[dispersions.spin_dps]\ndist = "normal"\nmean = 0.0\nstd = 1.0\n'),
        [r"spin_dps"],
    ),
    "unknown distribution": (
        RUN + ["--dispersions", "d.toml"],
        _w("d.toml", '[dispersions.p0_dps]\ndist = "weibull"\nmean = 0.0\n'),
        [r"p0_dps\.dist", "weibull"],
    ),
    "negative std": (
        RUN + ["--dispersions", "d.toml"],
        _w("d.toml", '[dispersions.p0_dps]\ndist = "normal"\nmean = 90.0\nstd = -5.0\n'),
        [r"p0_dps\.std"],
    ),
    "probabilities": (
        RUN + ["--dispersions", "d.toml"],
        _w("d.toml", '[dispersions.cs_scale]\ndist = "choice"\nvalues = [1.0, 2.0]\nprobabilities = [0.5, 0.6]\n'),
        [r"cs_scale\.probabilities"],
    ),
    "truncnormal bounds": (
        RUN + ["--dispersions", "d.toml"],
        _w(
            "d.toml", '[dispersions.theta0_deg]\ndist = "truncnormal"\nmean = 0.0\nstd = 1.0\nlow = 40.0\nhigh = 50.0\n'
        ),
        [r"theta0_deg", "exclude"],
    ),
    "separation side": (
        RUN + ["--dispersions", "d.toml"],
        _w(
            "d.toml",
            '[dispersions.separation_side]\ndist = "choice"\nvalues = [1.0, 2.0]\nprobabilities = [0.5, 0.5]\n',
        ),
        [r"separation_side"],
    ),
    "existing out": (RUN, _existing, [r"exists", r"--force"]),
    "missing directory": (["run", "-n", "4", "-q", "-o", "no/such/x.parquet"], None, [r"does not exist"]),
    "vehicle unknown field": (
        RUN + ["--vehicle", "v.toml"],
        _vehicle_toml("v.toml", "mass_kg = 915.0", "mass_kg = 915.0\nbogus_field = 1.0"),
        [r"bogus_field"],
    ),
    "vehicle negative mass": (
        RUN + ["--vehicle", "v.toml"],
        _vehicle_toml("v.toml", "mass_kg = 915.0", "mass_kg = -915.0"),
        [r"mass_kg"],
    ),
    "stats without metadata": (["stats", "plain.parquet"], _plain_parquet, [r"plain\.parquet", r"metadata"]),
}


@pytest.fixture(scope="module")
def error_runs(tmp_path_factory):
    """Run every error case once, two at a time: {id: (proc, folder, files before)}."""
    jobs = {}
    for cid, (args, setup, _) in ERROR_CASES.items():
        d = tmp_path_factory.mktemp("err")
        if setup is not None:
            setup(d)
        before = {n: (d / n).read_bytes() for n in os.listdir(d)}
        jobs[cid] = (args, d, before)
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as ex:
        futs = {cid: ex.submit(cli, args, d) for cid, (args, d, _) in jobs.items()}
        return {cid: (futs[cid].result(), jobs[cid][1], jobs[cid][2]) for cid in jobs}


@pytest.mark.parametrize("case", list(ERROR_CASES))
def test_cli_error_is_one_line_and_leaves_nothing(error_runs, case):
    proc, d, before = error_runs[case]
    assert_one_line_error(proc, *ERROR_CASES[case][2])
    assert proc.stdout == ""
    # no new file, no partial file, existing files untouched
    assert sorted(os.listdir(d)) == sorted(before)
    for name, data in before.items():
        assert (d / name).read_bytes() == data
