"""Replay: a sample rerun from the results file's metadata alone reproduces its row bit for bit.

Each replay is checked against the row the run wrote (an independent path: the batch runner
over all samples, in chunks and threads, then the parquet writer and reader); a file whose
row was altered by one ulp must be refused (so the check can fail), and the worst-case
selection is checked against a plain numpy sort of the file's column.
"""

import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import reentry_mc as rm
from reentry_mc import replays as rp
from reentry_mc.dispersions import DispersionSpec
from reentry_mc.errors import OutputError, ReplayMismatchError

MODULE = [sys.executable, "-m", "reentry_mc.cli"]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _bits(x):
    """A column as comparable values: float64 bits (all NaNs alike), text as text."""
    a = np.asarray(x)
    if a.dtype.kind == "f":
        a = a.astype(np.float64)
        out = a.view(np.uint64).copy()
        out[np.isnan(a)] = 0x7FF8000000000000
        return out.tolist()
    return [str(v) for v in a]


def assert_same_rows(replay_row: pd.DataFrame, file_row: pd.Series):
    for c in replay_row.columns:
        assert _bits(replay_row[c].to_numpy()) == _bits(np.asarray([file_row[c]])), c


def cli(*args, capsys):
    from reentry_mc.cli import main

    capsys.readouterr()
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture(scope="module")
def random_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("replay")
    path = d / "runs.parquet"
    rm.run_dispersions(n=48, seed=11, out=path, progress=False, chunk_size=16, threads=2, return_frame=False)
    return path


def _tamper(src, dst, sample, column):
    """A copy of a results file (same metadata) with one value moved by one ulp."""
    t = pq.read_table(src)
    df = t.to_pandas()
    i = int(np.flatnonzero(df["sample"].to_numpy() == sample)[0])
    col = df[column].to_numpy(dtype=np.float64).copy()
    col[i] = np.nextafter(col[i], np.inf)
    t = t.set_column(t.schema.get_field_index(column), column, pa.array(col))
    pq.write_table(t.replace_schema_metadata(pq.read_schema(src).metadata), dst)


def test_random_sample_reproduces_its_row_and_history(random_run):
    df = rm.read_results(random_run)
    meta = rm.read_metadata(random_run)
    s = 29
    r = rm.replay(random_run, s)
    assert isinstance(r, rm.Replay) and r.sample == s and r.identical
    file_row = df.set_index("sample", drop=False).loc[s]
    assert len(r.columns) == len(df.columns) and set(r.columns) == set(df.columns)
    assert_same_rows(r.row, file_row)
    # the full history: every attitude step, ending at the deployment the row reports
    h = r.history
    assert (h["sample"] == s).all()
    dt = np.diff(h["t_s"].to_numpy())
    # the scheduled scheme: entry_step_multiplier x dt_s until the entry phase ends, then dt_s,
    # except the descent's blocks of long steps (the paper vehicle's, while |r| < 100 deg/s):
    # whole blocks of two node intervals (10 dt), each starting on a multiple of 10 dt
    lim = rm._core.limits()
    mult = lim["entry_step_multiplier"]["default"]
    assert lim["descent_step_multiplier"]["default"] == mult
    long = np.isclose(dt[:-1], mult * meta["dt_s"], rtol=1e-9)
    assert (long | np.isclose(dt[:-1], meta["dt_s"], rtol=1e-9)).all()
    n_entry = int(np.argmin(long))
    assert n_entry > 0 and long[:n_entry].all(), "the long steps come first"
    t0 = h["t_s"].iloc[0]
    edges = np.flatnonzero(np.diff(long[n_entry:].astype(int)))  # where a run of long steps starts or ends
    starts, ends = edges[::2] + 1 + n_entry, edges[1::2] + 1 + n_entry
    for a, b in zip(starts, ends):
        assert (b - a) % 5 == 0, (a, b)
        k = (h["t_s"].iloc[a] - t0) / meta["dt_s"]
        assert abs(k - round(k)) < 1e-6 and round(k) % 10 == 0, k
    assert 0 < dt[-1] <= mult * meta["dt_s"] * (1 + 1e-9)
    last = h.iloc[-1]
    assert last["t_s"] == file_row["t_deploy_s"]
    for k in ("p", "q", "r"):
        np.testing.assert_allclose(last[f"{k}_dps"], file_row[f"{k}_deploy_dps"], rtol=1e-12, atol=1e-12)
    assert len(h) > 800  # every attitude step (about 980 per sample for the paper vehicle)


def test_a_row_that_does_not_reproduce_is_refused(random_run, tmp_path):
    bad = tmp_path / "bad.parquet"
    _tamper(random_run, bad, 5, "r_deploy_dps")
    rm.replay(bad, 4)  # another sample still reproduces
    with pytest.raises(ReplayMismatchError) as e:
        rm.replay(bad, 5, out=tmp_path / "out")
    assert e.value.sample == 5 and e.value.columns == ["r_deploy_dps"] and "r_deploy_dps" in str(e.value)
    assert not (tmp_path / "out").exists()  # nothing written


def test_cli_mismatch_exits_5_and_writes_nothing(random_run, tmp_path, capsys):
    bad = tmp_path / "bad.parquet"
    _tamper(random_run, bad, 7, "t_deploy_s")
    rc, out, err = cli("replay", bad, "--sample", "7", capsys=capsys)
    assert rc == 5 and "sample 7" in err and "t_deploy_s" in err and err.count("\n") == 1
    assert not os.path.exists(str(bad) + ".replays")


def test_sobol_design_sample_reproduces(tmp_path):
    spec = {
        "base": "nominal",
        "cs_scale": {"dist": "uniform", "low": 0.8, "high": 1.2},
        "q0_dps": {"dist": "normal", "mean": 0.0, "std": 10.0},
    }
    path = tmp_path / "sobol.parquet"
    df = rm.run_dispersions(design="sobol", sobol_base=4, seed=2, dispersions=spec, out=path, progress=False)
    assert len(df) == 16
    samples = [2, 9, 15]
    reps = rm.replay(path, samples)
    assert [r.sample for r in reps] == samples
    back = rm.read_results(path).set_index("sample", drop=False)
    for r in reps:
        assert_same_rows(r.row, back.loc[r.sample])
    # the Sobol rows differ (a wrong design row would give another sample's row)
    assert len({float(back.loc[s, "cs_scale"]) for s in samples}) == 3
    bad = tmp_path / "bad.parquet"
    _tamper(path, bad, 9, "cs_scale")  # an input: the design's row 9 is not this
    with pytest.raises(ReplayMismatchError, match="cs_scale"):
        rm.replay(bad, 9)


def test_failed_sample_reproduces(tmp_path):
    spec = DispersionSpec.default().to_dict()
    spec["q0_dps"] = {"dist": "choice", "values": [0.0, 3000.0], "probabilities": [0.6, 0.4]}
    path = tmp_path / "f.parquet"
    df = rm.run_dispersions(n=12, seed=5, dispersions=spec, out=path, progress=False)
    bad = df[df.status != "ok"]
    assert len(bad) > 0
    s = int(bad["sample"].iloc[0])
    r = rm.replay(path, s)
    assert r.row["status"].iloc[0] == "euler_singularity" and r.row["status_detail"].iloc[0] != ""
    assert_same_rows(r.row, rm.read_results(path).set_index("sample", drop=False).loc[s])
    assert np.isnan(r.row["r_deploy_dps"].iloc[0])
    # failed samples are not ranked by --worst
    w = rm.replay(path, worst=3, by="r_deploy_dps")
    assert all(x.row["status"].iloc[0] == "ok" for x in w)


def test_six_dof_with_wind_replays_with_its_model_and_wind(tmp_path):
    wind = os.path.join(ROOT, "examples", "wind_crosswind_20mps.csv")
    path = tmp_path / "w.parquet"
    df = rm.run_dispersions(n=3, seed=2, model="6dof", wind=wind, out=path, progress=False)
    r = rm.replay(path, 2)
    assert_same_rows(r.row, df.set_index("sample", drop=False).loc[2])
    # the engine settings come from the metadata: without its wind the row would differ
    opts = rp.engine_options(rm.read_metadata(path))
    assert opts["model"] == "6dof" and opts["wind"]["source"].endswith("wind_crosswind_20mps.csv")
    calm = rm.run_dispersions(n=3, seed=2, model="6dof", progress=False)
    assert calm["r_deploy_dps"].iloc[2] != df["r_deploy_dps"].iloc[2]


def test_the_run_scheme_is_replayed(random_run, tmp_path):
    meta = dict(rm.read_metadata(random_run))
    assert meta["scheme"] == rm.engine.DEFAULT_SCHEME == rp.engine_options(meta)["scheme"]
    # a file that names no scheme was written by 0.1.0's numerics
    assert rp.engine_options({k: v for k, v in meta.items() if k != "scheme"})["scheme"] == "legacy"
    # a legacy run replays bit for bit with its own scheme; the default scheme gives another row,
    # so the scheme taken from the metadata is what makes the replay identical
    path = tmp_path / "legacy.parquet"
    rm.run_dispersions(n=4, seed=11, out=path, progress=False, scheme="legacy", return_frame=False)
    df = rm.read_results(path)
    r = rm.replay(path, 3)
    assert r.identical
    assert_same_rows(r.row, df.set_index("sample", drop=False).loc[3])
    scheduled = rm.read_results(random_run).set_index("sample").loc[3]
    assert scheduled["r_deploy_dps"] != df.set_index("sample").loc[3, "r_deploy_dps"]


def test_worst_by_magnitude_by_value_and_lowest(random_run):
    df = rm.read_results(random_run)
    from reentry_mc.stats.worst_cases import worst_samples

    order = np.argsort(-np.abs(df["r_deploy_dps"].to_numpy()), kind="stable")
    assert worst_samples(df, "r_deploy_dps", 4)["sample"].tolist() == df["sample"].to_numpy()[order[:4]].tolist()
    alt = df["t_deploy_s"].to_numpy()
    assert (
        worst_samples(df, "t_deploy_s", 3)["sample"].tolist() == df["sample"].to_numpy()[np.argsort(-alt)[:3]].tolist()
    )
    assert (
        worst_samples(df, "t_deploy_s", 3, lowest=True)["sample"].tolist()
        == df["sample"].to_numpy()[np.argsort(alt)[:3]].tolist()
    )
    # signed r: the worst by magnitude include both separation sides here
    w = worst_samples(df, "r_deploy_dps", 10)
    assert np.sign(df.set_index("sample").loc[w["sample"], "r_deploy_dps"]).nunique() == 2
    for bad in ("status", "nope", "sample"):
        with pytest.raises(ValueError, match="by"):
            worst_samples(df, bad, 3)
    with pytest.raises(ValueError, match="worst"):
        worst_samples(df, "r_deploy_dps", 0)


def test_input_percentiles_flag_the_tails():
    from reentry_mc.stats.worst_cases import input_percentiles

    df = pd.DataFrame({"sample": np.arange(100), "status": "ok", "a": np.arange(100.0), "b": np.full(100, 1.0)})
    t = input_percentiles(df, [0, 50, 99], ["a", "b"]).set_index(["sample", "input"])
    assert t.loc[(0, "a"), "percentile"] == 0.5 and t.loc[(0, "a"), "tail"] == "low"
    assert t.loc[(50, "a"), "percentile"] == 50.5 and t.loc[(50, "a"), "tail"] == ""
    assert t.loc[(99, "a"), "percentile"] == 99.5 and t.loc[(99, "a"), "tail"] == "high"
    assert (t.xs("b", level="input")["percentile"] == 50.0).all()  # a constant input is never in a tail


def test_an_angle_over_a_full_turn_has_no_tail():
    """358.6 deg of a roll angle drawn on [0, 360) lies next to 0 deg: no percentile, no flag. Which
    inputs are such angles comes from the run's metadata (unit deg, uniform over 360 deg), not names."""
    from reentry_mc.stats.worst_cases import full_turn_inputs, input_percentiles

    x = np.linspace(0.0, 358.6, 100)
    df = pd.DataFrame({"sample": np.arange(100), "status": "ok", "phib0_deg": x, "theta0_deg": x / 6 - 30, "p0_dps": x})
    df.attrs = {
        "units": {"phib0_deg": "deg", "theta0_deg": "deg", "p0_dps": "deg/s"},
        "dispersions": {
            "phib0_deg": {"dist": "uniform", "low": 0.0, "high": 360.0},
            "theta0_deg": {"dist": "uniform", "low": -30.0, "high": 30.0},  # an angle, but not a full turn
            "p0_dps": {"dist": "uniform", "low": 0.0, "high": 360.0},  # a full "turn", but not an angle
        },
    }
    assert full_turn_inputs(df.attrs) == ["phib0_deg"]
    t = input_percentiles(df, [0, 99], ["phib0_deg", "theta0_deg", "p0_dps"]).set_index(["sample", "input"])
    for s in (0, 99):
        assert np.isnan(t.loc[(s, "phib0_deg"), "percentile"]) and t.loc[(s, "phib0_deg"), "tail"] == ""
        assert t.loc[(s, "phib0_deg"), "full_turn"] and t.loc[(s, "phib0_deg"), "value"] == x[s]
    assert t.loc[(99, "theta0_deg"), "tail"] == "high" and t.loc[(99, "p0_dps"), "tail"] == "high"
    assert t.loc[(0, "theta0_deg"), "percentile"] == 0.5
    # a wrapped range counts too ([-180, 180]), a half turn does not
    assert full_turn_inputs(
        {
            "units": {"a_deg": "deg", "b_deg": "deg"},
            "dispersions": {
                "a_deg": {"dist": "uniform", "low": -180.0, "high": 180.0},
                "b_deg": {"dist": "uniform", "low": 0.0, "high": 180.0},
            },
        }
    ) == ["a_deg"]


def test_outputs_follow_the_rules(random_run, tmp_path):
    out = tmp_path / "reps"
    reps = rm.replay(random_run, worst=3, out=out)
    names = sorted(os.listdir(out))
    stems = [f"sample-{r.sample:012d}" for r in reps]
    assert names == sorted(["index.parquet"] + [s + e for s in stems for e in (".parquet", ".png")])
    for r in reps:
        with open(r.files["plot"], "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n"
        h = pd.read_parquet(r.files["history"])
        pd.testing.assert_frame_equal(h, r.history.reset_index(drop=True))
    idx = pd.read_parquet(out / "index.parquet")
    assert idx["sample"].tolist() == [r.sample for r in reps] and idx["selected_by"].str.startswith("worst").all()
    before = {n: os.stat(out / n).st_mtime_ns for n in names}
    with pytest.raises(OutputError, match="force"):
        rm.replay(random_run, reps[0].sample, out=out)
    assert {n: os.stat(out / n).st_mtime_ns for n in names} == before
    rm.replay(random_run, reps[0].sample, out=out, force=True)
    with pytest.raises(ValueError):
        rm.replay(random_run, 3, out=random_run)  # the results file itself
    with pytest.raises(ValueError, match="sample"):
        rm.replay(random_run, 48)
    with pytest.raises(ValueError, match="sample"):
        rm.replay(random_run)
    assert not [f for f in os.listdir(out) if f.startswith(".partial-")]


def test_replays_of_another_run_are_refused_without_force(tmp_path):
    path = tmp_path / "a.parquet"
    rm.run_dispersions(n=4, seed=1, out=path, progress=False, return_frame=False)
    rm.replay(path, 1, out=rm.results.replays_path(path), plot=False)
    rm.run_dispersions(n=4, seed=2, out=path, progress=False, return_frame=False, force=True)
    with pytest.raises(OutputError, match="another run"):
        rm.replay(path, 2, out=rm.results.replays_path(path), plot=False)
    rm.replay(path, 2, out=rm.results.replays_path(path), plot=False, force=True)
    assert sorted(os.listdir(rm.results.replays_path(path))) == ["index.parquet", "sample-000000000002.parquet"]


def test_cli_replay(random_run, tmp_path, capsys):
    df = rm.read_results(random_run)
    rc, out, err = cli(
        "replay", random_run, "--worst", "2", "--by", "r_deploy_dps", "-o", tmp_path / "w", capsys=capsys
    )
    assert rc == 0, err
    top = df.iloc[np.argsort(-np.abs(df["r_deploy_dps"].to_numpy()))[:2]]
    for s, r in zip(top["sample"], top["r_deploy_dps"]):
        assert f"sample {s} (worst" in out and f"{abs(r):.4g} deg/s" in out
    assert "bit for bit" in out and "index.parquet" in out
    rc, out, err = cli("replay", random_run, "--sample", "3,4", "--no-plot", capsys=capsys)
    assert rc == 0 and "sample 3 " in out and "sample 4 " in out
    assert sorted(os.listdir(str(random_run) + ".replays")) == [
        "index.parquet",
        "sample-000000000003.parquet",
        "sample-000000000004.parquet",
    ]
    rc, out, err = cli("replay", random_run, "--sample", "3", capsys=capsys)
    assert rc == 2 and "--force" in err and "force=True" not in err
    rc, out, err = cli("replay", random_run, "--sample", "x", capsys=capsys)
    assert rc == 2 and "--sample" in err
    rc, out, err = cli("replay", random_run, "--worst", "2", "--by", "nope", capsys=capsys)
    assert rc == 2 and "--by" in err and "r_deploy_dps" in err
    rc, out, err = cli("replay", random_run, capsys=capsys)
    assert rc == 2 and "--sample" in err and "--worst" in err


def test_cli_replay_entry_point(random_run, tmp_path):
    p = subprocess.run(
        MODULE + ["replay", str(random_run), "--sample", "0", "-o", str(tmp_path / "e")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "e" / "sample-000000000000.png").is_file()
