"""No output is ever lost: the rules of :mod:`reentry_mc.results` for every output.

Each case below is a way to destroy data with exit code 0 that the results layer refuses:
the results file replaced by HTML or CSV, a report overwritten without ``--force``. The checks are on
bytes (sha256 of the file before and after) and on the folder's listing (no temporary
file left), and on the one-line message the user reads.
"""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import reentry_mc as rm
from reentry_mc import results
from reentry_mc.errors import InvalidParameterError, OutputError

MODULE = [sys.executable, "-m", "reentry_mc.cli"]


def cli(args, cwd, timeout=120):
    return subprocess.run(MODULE + [str(a) for a in args], cwd=cwd, capture_output=True, text=True, timeout=timeout)


def sha(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def leftovers(folder) -> list[str]:
    return sorted(n for n in os.listdir(folder) if n.startswith(".partial-"))


def one_error_line(p) -> str:
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    lines = p.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("reentry-mc: error: "), p.stderr
    assert "Traceback" not in p.stderr and "Errno" not in lines[0] and ".partial-" not in lines[0], lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("runs")
    rm.run_dispersions(n=24, seed=3, out=folder / "r.parquet", progress=False)
    return folder / "r.parquet"


@pytest.fixture()
def work(tmp_path, runs):
    (tmp_path / "r.parquet").write_bytes(runs.read_bytes())
    return tmp_path


@pytest.mark.parametrize("force", [[], ["--force"]])
def test_report_never_writes_onto_its_results(work, force):
    before = sha(work / "r.parquet")
    msg = one_error_line(cli(["report", "r.parquet", "-o", "r.parquet", *force], work))
    assert "r.parquet" in msg and "never replaced" in msg
    msg = one_error_line(cli(["report", "r.parquet", "-o", "x.html", "--table", "r.parquet", *force], work))
    assert "--table" in msg
    assert sha(work / "r.parquet") == before
    assert not (work / "x.html").exists() and leftovers(work) == []


def test_links_to_the_input_are_the_input(work):
    before = sha(work / "r.parquet")
    os.link(work / "r.parquet", work / "hard.parquet")
    os.symlink("r.parquet", work / "soft.parquet")
    for target in ("hard.parquet", "soft.parquet"):
        one_error_line(cli(["report", "r.parquet", "-o", target, "--force"], work))
    one_error_line(cli(["report", "soft.parquet", "-o", "r.parquet", "--force"], work))
    assert sha(work / "r.parquet") == before


def test_nominal_csv_does_not_replace_a_file_without_force(work):
    before = sha(work / "r.parquet")
    msg = one_error_line(cli(["nominal", "--csv", "r.parquet"], work))
    assert "exists" in msg and "--force" in msg and "force=True" not in msg
    assert sha(work / "r.parquet") == before


def test_report_replaces_an_existing_report_only_with_force(work):
    assert cli(["report", "r.parquet", "-o", "report.html"], work).returncode == 0
    first = sha(work / "report.html")
    msg = one_error_line(cli(["report", "r.parquet", "-o", "report.html"], work))
    assert "report.html exists; use --force" in msg
    assert sha(work / "report.html") == first
    p = cli(["report", "r.parquet", "-o", "report.html", "--force"], work)
    assert p.returncode == 0, p.stderr
    assert leftovers(work) == []


def test_run_never_writes_onto_its_vehicle_or_dispersions_file(work):
    rm.Vehicle.paper().to_toml(work / "v.toml")
    (work / "d.toml").write_text('[dispersions.cs_scale]\ndist = "fixed"\nvalue = 1.0\n')
    before = sha(work / "v.toml"), sha(work / "d.toml")
    one_error_line(cli(["run", "-n", 4, "--vehicle", "v.toml", "-o", "v.toml", "--force", "-q"], work))
    one_error_line(cli(["run", "-n", 4, "--dispersions", "d.toml", "-o", "d.toml", "--force", "-q"], work))
    assert (sha(work / "v.toml"), sha(work / "d.toml")) == before


def test_a_folder_target_is_named_in_plain_words(work):
    (work / "adir").mkdir()
    msg = one_error_line(cli(["report", "r.parquet", "-o", "adir", "--force"], work))
    assert "adir" in msg and "is a folder" in msg


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with results.atomic_path(target) as tmp:
            Path(tmp).write_text("half")
            raise RuntimeError("interrupted")
    assert target.read_text() == "old" and leftovers(tmp_path) == []
    with results.atomic_path(target) as tmp:
        Path(tmp).write_text("new")
    assert target.read_text() == "new" and leftovers(tmp_path) == []


def test_an_os_error_names_the_target_not_the_temporary(tmp_path):
    target = tmp_path / "out.txt"
    with pytest.raises(OutputError) as e:
        with results.atomic_path(target) as tmp:
            os.mkdir(tmp + ".d")
            open(tmp + ".d", "w").close()  # IsADirectoryError
    assert str(target) in str(e.value) and ".partial-" not in str(e.value)
    assert "is a directory" in str(e.value)
    assert not target.exists()


def test_api_refuses_too(tmp_path, runs):
    out = tmp_path / "x.parquet"
    out.write_bytes(b"keep")
    with pytest.raises(OutputError, match="force=True") as e:
        rm.run_dispersions(n=2, out=out, progress=False)
    assert e.value.reason == "exists" and out.read_bytes() == b"keep"
    with pytest.raises(OutputError) as e:
        rm.report.build_report(runs, runs, force=True)
    assert e.value.reason == "is_input"


def test_zero_samples_is_an_error(tmp_path):
    with pytest.raises(InvalidParameterError, match=r"invalid n: 0 \(allowed: an integer >= 1 and <= 1 000 000 000\)"):
        rm.run_dispersions(n=0, progress=False)
    msg = one_error_line(cli(["run", "-n", 0, "-o", "x.parquet"], tmp_path))
    assert "invalid -n: 0" in msg
    assert os.listdir(tmp_path) == []


SIGNAL_IN_A_FINALIZER = """
import os, signal, sys
from reentry_mc import cli, executors

class SignalInAFinalizer:
    def __del__(self):
        os.kill(os.getpid(), signal.{sig})
        for _ in range(1000):  # the handler runs here, inside __del__: Python drops its exception
            pass

real, calls = executors.results_frame, [0]

def results_frame(*args, **kwargs):
    calls[0] += 1
    if calls[0] == 1:
        SignalInAFinalizer()  # made and finalized at once, while the core runs the second chunk
    return real(*args, **kwargs)

executors.results_frame = results_frame
rc = cli.main(["run", "-n", "6000", "-o", "big.parquet", "-q"])
print("rc", rc, "frames", calls[0])
"""


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_a_signal_whose_exception_a_finalizer_drops_still_stops_the_run(tmp_path, sig):
    # the signal's exception is raised where the main thread is, here inside a __del__
    # (pandas and pyarrow run finalizers at any point), and Python drops it there; the
    # recorded request stops the run at the next chunk boundary all the same
    p = subprocess.run(
        [sys.executable, "-c", SIGNAL_IN_A_FINALIZER.format(sig=sig)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert "Exception ignored" in p.stderr, p.stderr  # the exception was dropped: the case under test happened
    code = 128 + int(getattr(signal, sig))
    assert p.stdout.split() == ["rc", str(code), "frames", "1"], (p.stdout, p.stderr)  # 6 chunks: stopped at the second
    assert p.stderr.strip().splitlines()[-1] == f"reentry-mc: stopped by {sig}; no partial output was left"
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_a_signal_stops_a_run_without_a_partial_file(tmp_path, sig):
    p = subprocess.Popen(
        MODULE + ["run", "-n", "200000", "-o", "big.parquet", "--histories", "3"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.time() + 60
    while time.time() < deadline and not leftovers(tmp_path):  # running: its temporary output exists
        time.sleep(0.05)
    assert leftovers(tmp_path), "the run never started writing"
    time.sleep(0.3)
    t_sig = time.monotonic()
    p.send_signal(sig)
    out, err = p.communicate(timeout=60)
    # it stops at the next chunk boundary (a fraction of a second on an idle machine), not
    # at the end of the run (minutes): a liveness check with a margin for a loaded machine
    assert time.monotonic() - t_sig < 20.0, "did not stop at the next chunk"
    assert p.returncode == 128 + sig, (p.returncode, err)
    assert (
        err.strip().splitlines()[-1] == f"reentry-mc: stopped by {signal.Signals(sig).name}; no partial output was left"
    )
    assert os.listdir(tmp_path) == []
