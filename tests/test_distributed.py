"""Dispersions on a Dask LocalCluster: same rows as a local run, faults, resume."""

import os
import signal
import subprocess
import sys
import threading
import time

import pandas as pd
import pyarrow.dataset as ds
import pytest

import reentry_mc as rm

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_dataset_equals_local_run_with_n_not_a_multiple_of_the_block(client, tmp_path):
    out = tmp_path / "ds"
    got = rm.run_dispersions(n=250, seed=7, client=client, out=out, block_size=64, progress=False)
    want = rm.run_dispersions(n=250, seed=7, progress=False)
    pd.testing.assert_frame_equal(got, want, check_exact=True)
    # one partition per block, readable as one table by pyarrow.dataset and pandas
    parts = sorted(p for p in os.listdir(out) if p.startswith("part-"))
    assert len(parts) == 4
    t = ds.dataset(out, format="parquet").to_table().to_pandas().sort_values("sample").reset_index(drop=True)
    pd.testing.assert_frame_equal(t, want, check_exact=True)
    assert rm.read_metadata(out)["seed"] == 7 and rm.read_metadata(out)["n"] == 250
    # stats on the folder
    r = subprocess.run(
        [sys.executable, "-m", "reentry_mc.cli", "stats", str(out)], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 0, r.stderr
    assert f"{rm.yaw_rate_statistics(want).set_index('statistic').loc['P50', 'value']:.4g}" in r.stdout


def test_resume_writes_only_the_missing_blocks(client, tmp_path):
    out = tmp_path / "ds"
    rm.run_dispersions(n=300, seed=2, client=client, out=out, block_size=50, progress=False, return_frame=False)
    parts = sorted(p for p in os.listdir(out) if p.startswith("part-"))
    assert len(parts) == 6
    # an interrupted run: two blocks never written
    for p in (parts[1], parts[4]):
        os.remove(out / p)
    with pytest.raises(ValueError, match="of 300 samples"):
        rm.read_results(out)
    before = {p: os.stat(out / p).st_mtime_ns for p in parts if (out / p).exists()}
    time.sleep(0.05)
    from reentry_mc.distributed import run_distributed  # the summary says what ran

    meta = rm.read_metadata(out)
    v = rm.Vehicle.from_json(__import__("json").dumps(meta["vehicle"]))
    summary = run_distributed(
        client,
        vehicle=v,
        spec=rm.DispersionSpec.from_metadata(meta, vehicle=v),
        seed=2,
        n=300,
        out=str(out),
        dt_s=meta["dt_s"],
        trajectory_dt_s=meta["trajectory_dt_s"],
        meta={k: meta[k] for k in meta if k != "block_size_tasks"},
        block_size=50,
        resume=True,
        progress=False,
    )
    assert summary["blocks_run"] == 2 and summary["blocks_skipped"] == 4
    for p, m in before.items():
        assert os.stat(out / p).st_mtime_ns == m, f"{p} was rewritten"
    pd.testing.assert_frame_equal(
        rm.read_results(out), rm.run_dispersions(n=300, seed=2, progress=False), check_exact=True
    )
    # resuming with different settings is refused
    with pytest.raises(ValueError, match="different seed"):
        rm.run_dispersions(n=300, seed=3, client=client, out=out, block_size=50, progress=False, resume=True)


def test_existing_folder_is_not_overwritten_without_force(client, tmp_path):
    out = tmp_path / "ds"
    out.mkdir()
    (out / "something").write_text("x")
    with pytest.raises(ValueError, match="exists"):
        rm.run_dispersions(n=10, seed=0, client=client, out=out, progress=False)


def test_a_killed_worker_is_replaced_and_every_sample_appears_once(tmp_path):
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    c = distributed.Client(cluster)
    try:
        pids = list(c.run(os.getpid).values())
        out = tmp_path / "ds"
        killed = []

        def killer():
            # kill one worker once the run is under way (first partition written)
            t0 = time.time()
            while time.time() - t0 < 60:
                if out.exists() and any(p.startswith("part-") for p in os.listdir(out)):
                    os.kill(pids[0], signal.SIGKILL)
                    killed.append(pids[0])
                    return
                time.sleep(0.02)

        th = threading.Thread(target=killer)
        th.start()
        got = rm.run_dispersions(n=1600, seed=11, client=c, out=out, block_size=80, progress=False)
        th.join()
        assert killed, "the worker was never killed"
        assert got["sample"].tolist() == list(range(1600))
        assert not any(p.startswith(".partial-") for p in os.listdir(out))
        pd.testing.assert_frame_equal(got, rm.run_dispersions(n=1600, seed=11, progress=False), check_exact=True)
    finally:
        c.close()
        cluster.close()


def test_cli_scheduler_local_and_report_on_the_folder(tmp_path):
    out = tmp_path / "cli.ds"
    cmd = [
        sys.executable,
        "-m",
        "reentry_mc.cli",
        "run",
        "-n",
        "120",
        "-o",
        str(out),
        "--scheduler",
        "local:2",
        "--block-size",
        "50",
        "-q",
        "--seed",
        "5",
    ]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    pd.testing.assert_frame_equal(
        rm.read_results(out), rm.run_dispersions(n=120, seed=5, progress=False), check_exact=True
    )
    html = tmp_path / "r.html"
    r = subprocess.run(
        [sys.executable, "-m", "reentry_mc.cli", "report", str(out), "-o", str(html)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert html.read_text().lstrip().lower().startswith("<!doctype html")
    r = subprocess.run(cmd[:-2] + ["--resume", "--seed", "6"], capture_output=True, text=True, timeout=300)
    assert r.returncode != 0 and r.stderr.strip().startswith("reentry-mc: error:") and "different seed" in r.stderr
