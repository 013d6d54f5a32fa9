"""The Monte Carlo engine through the Python API (``reentry_mc.run_dispersions``).

References are independent of the code under test: the nominal case of
``rm.run_nominal`` (a separate entry point into the core), the vehicle's own
configuration, exact identities (same seed -> same bytes), the documented file
layout, and simple physics (a pitch rate that drives theta through 89.5 deg must
end at the Euler singularity). No expected value is a number the engine printed.

Sizes are small (<= 200 samples, ~1 ms of a core each).
"""

from __future__ import annotations

import hashlib
import json
import math
import os

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.dataset as pads
import pyarrow.parquet as pq
import pytest

import reentry_mc as rm
import reentry_mc.results as mc
from reentry_mc.dispersions import BLOCK_SIZE, DispersionSpec

DEPLOY_RATES = ("p_deploy_dps", "q_deploy_dps", "r_deploy_dps")
DEPLOY_COLUMNS = [c for c in mc.OUTPUT_COLUMNS if "_deploy" in c]


def run(**kw):
    kw.setdefault("progress", False)
    return rm.run_dispersions(**kw)


def digest(path) -> str:
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def leftovers(folder) -> list[str]:
    return sorted(n for n in os.listdir(folder) if n.startswith(".partial-"))


def fx(x) -> dict:
    return {"dist": "fixed", "value": float(x)}


def fixed_nominal_spec(v: rm.Vehicle, side: float) -> dict:
    """Every parameter fixed at the vehicle's nominal value, read from its config
    (the c.g. direction is measured from body z toward y, as documented)."""
    c = v.config
    dy, dz = c["cg"]["dy_m"], c["cg"]["dz_m"]
    i = c["initial"]
    spec = {
        "cg_offset_m": fx(math.hypot(dy, dz)),
        "cg_offset_angle_deg": fx(math.degrees(math.atan2(dy, dz))),
        "cg_dx_m": fx(0.0),
        "clp": fx(c["aero"]["clp"]),
        "cnr": fx(c["aero"]["cnr"]),
        "separation_side": fx(side),
        "cs_scale": fx(1.0),
        "theta0_deg": fx(i["theta_deg"]),
        "psi0_deg": fx(i["psi_deg"]),
        "phi0_deg": fx(i["phi_deg"]),
        "phib0_deg": fx(i["phib_deg"]),
        "p0_dps": fx(i["p_dps"]),
        "q0_dps": fx(i["q_dps"]),
        "r0_dps": fx(i["r_dps"]),
        "mass_scale": fx(1.0),
        "drag_scale": fx(1.0),
        "density_scale": fx(1.0),
        "flight_path_deg": fx(c["entry"]["flight_path_deg"]),
        "wind_scale": fx(1.0),
        "wind_direction_deg": fx(0.0),
    }
    assert set(spec) == set(mc.INPUT_COLUMNS), "the spec must fix every dispersible parameter"
    return spec


# --------------------------------------------------------------------------- reproducibility
def test_same_seed_gives_identical_frame_and_parquet_bytes(tmp_path):
    a = run(n=40, seed=11, out=tmp_path / "a.parquet")
    b = run(n=40, seed=11, out=tmp_path / "b.parquet")
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert a.attrs == b.attrs
    # the files carry no timestamp: byte-identical
    assert digest(tmp_path / "a.parquet") == digest(tmp_path / "b.parquet")
    # a different seed gives different inputs and outcomes (the comparison can fail)
    c = run(n=40, seed=12, out=tmp_path / "c.parquet")
    assert not np.array_equal(a["p0_dps"].to_numpy(), c["p0_dps"].to_numpy())
    assert not np.array_equal(a["r_deploy_dps"].to_numpy(), c["r_deploy_dps"].to_numpy())
    assert digest(tmp_path / "a.parquet") != digest(tmp_path / "c.parquet")


def test_threads_and_chunk_size_do_not_change_results(tmp_path):
    n = 200
    ref = run(n=n, seed=4, threads=1, chunk_size=512, out=tmp_path / "ref.parquet")
    assert len(ref) == n
    for k, (threads, chunk) in enumerate([(2, 512), (1, 100), (2, 100), (2, 1000), (2, 7)]):
        out = tmp_path / f"r{k}.parquet"
        df = run(n=n, seed=4, threads=threads, chunk_size=chunk, out=out)
        pd.testing.assert_frame_equal(ref, df, check_exact=True, obj=f"threads={threads} chunk_size={chunk}")
        assert digest(out) == digest(tmp_path / "ref.parquet"), f"threads={threads} chunk_size={chunk}"


def test_parquet_bytes_do_not_depend_on_chunking_across_row_groups(tmp_path, monkeypatch):
    # Row groups have a fixed size so that the bytes do not depend on the chunk size;
    # shrink them so that a small run spans several row groups and chunk boundaries
    # fall inside them.
    monkeypatch.setattr(mc, "ROW_GROUP_ROWS", 64)
    n = 150
    digests = set()
    for chunk in (7, 100, 512, 1000):
        out = tmp_path / f"c{chunk}.parquet"
        run(n=n, seed=2, chunk_size=chunk, out=out, return_frame=False)
        md = pq.ParquetFile(out).metadata
        assert [md.row_group(i).num_rows for i in range(md.num_row_groups)] == [64, 64, 22]
        digests.add(digest(out))
    assert len(digests) == 1


def test_first_n_samples_equal_the_first_rows_of_a_run_of_2n():
    n = 24
    small = run(n=n, seed=9, chunk_size=10)
    big = run(n=2 * n, seed=9, chunk_size=17)
    pd.testing.assert_frame_equal(small, big.iloc[:n].reset_index(drop=True), check_exact=True)


def test_start_offset_gives_the_rows_of_the_corresponding_slice():
    # crosses the random-number block boundary at BLOCK_SIZE = 1024
    start = BLOCK_SIZE - 4
    part = run(n=8, seed=3, start=start)
    whole = run(n=20, seed=3, start=start - 6, chunk_size=5)
    assert part["sample"].tolist() == list(range(start, start + 8))
    pd.testing.assert_frame_equal(part, whole.iloc[6:14].reset_index(drop=True), check_exact=True)
    assert part.attrs["start"] == start
    # and start=0 slices of a plain run
    plain = run(n=12, seed=3)
    off = run(n=5, seed=3, start=7)
    pd.testing.assert_frame_equal(off, plain.iloc[7:12].reset_index(drop=True), check_exact=True)


# --------------------------------------------------------------------------- zero spread
def test_zero_spread_reproduces_run_nominal_exactly():
    """Every parameter fixed at nominal (side +1, run_nominal's default), or an empty
    spec: the deployment rates and time equal run_nominal's exactly (==)."""
    v = rm.Vehicle.paper()
    nom = rm.run_nominal().deployment
    assert nom["status"] == "ok"
    for spec in (fixed_nominal_spec(v, +1.0), DispersionSpec.nominal()):
        df = run(n=5, seed=7, vehicle=v, dispersions=spec)
        assert (df["status"] == "ok").all()
        for k in DEPLOY_RATES + ("t_deploy_s",):
            np.testing.assert_array_equal(df[k].to_numpy(), np.full(5, nom[k]), err_msg=k)


def test_zero_spread_other_side_and_offset_vehicle():
    """A vehicle with a c.g. offset off the z axis and non-zero initial rates, side -1:
    equal to run_nominal(separation_side=-1) within 1e-12 relative (the c.g. direction goes through
    degrees and back, so the last bits of dy, dz may differ); t_deploy exactly."""
    v = rm.Vehicle.paper().replace(
        cg={"dy_m": 0.0021, "dz_m": -0.0029},
        initial={
            "p_dps": 60.0,
            "q_dps": 1.5,
            "r_dps": -2.0,
            "theta_deg": -15.0,
            "phi_deg": 3.0,
            "psi_deg": 4.0,
            "phib_deg": 10.0,
        },
    )
    df = run(n=3, seed=1, vehicle=v, dispersions=fixed_nominal_spec(v, -1.0))
    nom = rm.run_nominal(v, separation_side=-1).deployment
    for k in DEPLOY_RATES:
        np.testing.assert_allclose(df[k].to_numpy(), nom[k], rtol=1e-12, atol=0.0, err_msg=k)
    np.testing.assert_array_equal(df["t_deploy_s"].to_numpy(), nom["t_deploy_s"])
    # the side matters: run_nominal's default (+1) is a different case
    plus = rm.run_nominal(v).deployment
    assert abs(plus["r_deploy_dps"] - nom["r_deploy_dps"]) > 1.0


# --------------------------------------------------------------------------- failed samples
def _check_failed_rows(df, expect_fail, n):
    assert len(df) == n
    assert df["sample"].tolist() == list(range(n))
    bad = df["status"] != "ok"
    np.testing.assert_array_equal(bad.to_numpy(), expect_fail)
    assert 0 < bad.sum() < n
    assert (df.loc[bad, "status"] == "euler_singularity").all()
    assert df.loc[bad, DEPLOY_COLUMNS].isna().all().all()
    assert df.loc[~bad, DEPLOY_COLUMNS].notna().all().all()
    # inputs stay in place on failed rows
    assert df.loc[bad, mc.INPUT_COLUMNS].notna().all().all()
    st = rm.yaw_rate_statistics(df)
    assert st.attrs["n_total"] == n
    assert st.attrs["n_failed"] == int(bad.sum())
    assert st.attrs["n_ok"] == int((~bad).sum())
    assert st.attrs["status_counts"] == {"ok": int((~bad).sum()), "euler_singularity": int(bad.sum())}
    assert st.attrs["n_used"] == int((~bad).sum())


def test_huge_pitch_rate_samples_are_flagged_not_dropped(tmp_path):
    # q0 = 3000 deg/s takes theta from -20 deg through 89.5 deg within the first step
    spec = DispersionSpec.default().to_dict()
    spec["q0_dps"] = {"dist": "choice", "values": [0.0, 3000.0], "probabilities": [0.7, 0.3]}
    n = 30
    out = tmp_path / "f.parquet"
    df = run(n=n, seed=5, dispersions=spec, out=out)
    _check_failed_rows(df, (df["q0_dps"] == 3000.0).to_numpy(), n)
    back = pd.read_parquet(out)
    _check_failed_rows(back, (back["q0_dps"] == 3000.0).to_numpy(), n)
    assert (df.loc[df.status != "ok", "t_end_s"] < df["t_deploy_s"].min()).all()


def test_theta0_near_89_deg_hits_the_euler_singularity():
    # theta0 = 89 deg: a positive q (dtheta/dt = q at phi = 0) reaches the 89.5 deg
    # limit within 0.03 s; a negative one moves away from it
    spec = {
        "base": "nominal",
        "theta0_deg": fx(89.0),
        "q0_dps": {"dist": "choice", "values": [20.0, -20.0], "probabilities": [0.5, 0.5]},
    }
    n = 16
    df = run(n=n, seed=8, dispersions=spec)
    _check_failed_rows(df, (df["q0_dps"] > 0).to_numpy(), n)


# --------------------------------------------------------------------------- parquet file
def _check_schema(schema: pa.Schema):
    assert schema.names == ["sample"] + mc.INPUT_COLUMNS + list(mc.OUTPUT_COLUMNS)
    assert schema.field("sample").type == pa.int64()
    for c in mc.INPUT_COLUMNS + [c for c in mc.OUTPUT_COLUMNS if c not in mc.TEXT_COLUMNS]:
        assert schema.field(c).type == pa.float64(), c
    for c in mc.TEXT_COLUMNS:
        t = schema.field(c).type
        assert pa.types.is_string(t) or pa.types.is_large_string(t), f"{c} is {t}"


@pytest.mark.parametrize("n", [12, 1])
def test_parquet_columns_dtypes_and_metadata(tmp_path, n):
    v = rm.Vehicle.paper().replace(mass={"mass_kg": 930.0})
    spec = DispersionSpec.default(v).to_dict()
    spec["p0_dps"] = {"dist": "uniform", "low": 70.0, "high": 110.0}
    spec = DispersionSpec(spec)
    out = tmp_path / "r.parquet"
    df = run(n=n, seed=123, vehicle=v, dispersions=spec, out=out, dt_s=0.04)

    _check_schema(pq.read_schema(out))
    _check_schema(pq.read_table(out).schema)
    back = pd.read_parquet(out)
    assert len(back) == n
    assert back["sample"].dtype == np.int64
    assert pd.api.types.is_string_dtype(back["status"])
    for c in mc.INPUT_COLUMNS + [c for c in mc.OUTPUT_COLUMNS if c not in mc.TEXT_COLUMNS]:
        assert back[c].dtype == np.float64, c
    if n:
        pd.testing.assert_frame_equal(back, df, check_exact=True)
        r = rm.read_results(out)
        pd.testing.assert_frame_equal(r, df, check_exact=True)

    md = rm.read_metadata(out)
    assert rm.Vehicle.from_json(json.dumps(md["vehicle"])) == v
    assert rm.Vehicle.from_json(json.dumps(md["vehicle"])) != rm.Vehicle.paper()
    assert DispersionSpec(md["dispersions"]) == spec
    assert md["seed"] == 123 and md["n"] == n and md["dt_s"] == 0.04
    assert md["input_columns"] == mc.INPUT_COLUMNS
    assert md["version"] == rm.__version__


def test_read_metadata_rejects_a_file_without_it(tmp_path):
    p = tmp_path / "plain.parquet"
    pd.DataFrame({"sample": [0, 1], "status": ["ok", "ok"]}).to_parquet(p)
    with pytest.raises(ValueError, match="metadata"):
        rm.read_metadata(p)
    with pytest.raises(ValueError, match="metadata"):
        rm.read_results(p)


def test_return_frame_false_writes_the_same_file(tmp_path):
    a = tmp_path / "a.parquet"
    b = tmp_path / "b.parquet"
    assert run(n=10, seed=1, out=a, return_frame=False) is None
    df = run(n=10, seed=1, out=b)
    assert digest(a) == digest(b)
    pd.testing.assert_frame_equal(pd.read_parquet(a), df, check_exact=True)


# --------------------------------------------------------------------------- histories
def test_histories_dataset(tmp_path):
    out = tmp_path / "h.parquet"
    dt, every = 0.05, 4
    df = run(n=6, seed=3, out=out, histories=3, dt_s=dt, history_every=every)
    folder = str(out) + ".histories"
    assert os.path.isdir(folder)
    h = rm.read_histories(folder)
    table = pads.dataset(folder, format="parquet").to_table()
    assert table.num_rows == len(h)
    assert sorted(set(table.column("sample").to_pylist())) == [0, 1, 2]
    assert sorted(h["sample"].unique().tolist()) == [0, 1, 2]
    t_entry = rm.Vehicle.paper().config["entry"]["time_s"]
    for i in range(3):
        s = h[h["sample"] == i]
        t = s["t_s"].to_numpy()
        assert np.all(np.diff(t) > 0)
        assert t[0] == t_entry
        np.testing.assert_allclose(np.diff(t[:-1]), every * dt, rtol=1e-9)
        row = df.iloc[i]
        first, last = s.iloc[0], s.iloc[-1]
        assert last["t_s"] == row["t_deploy_s"]
        for hc, rc in [
            ("p_dps", "p_deploy_dps"),
            ("q_dps", "q_deploy_dps"),
            ("r_dps", "r_deploy_dps"),
            ("phi_deg", "phi_deploy_deg"),
            ("theta_deg", "theta_deploy_deg"),
            ("psi_deg", "psi_deploy_deg"),
            ("phib_deg", "phib_deploy_deg"),
            ("alpha_deg", "alpha_deploy_deg"),
        ]:
            assert last[hc] == row[rc], (i, hc)
        for hc, ic in [
            ("p_dps", "p0_dps"),
            ("q_dps", "q0_dps"),
            ("r_dps", "r0_dps"),
            ("theta_deg", "theta0_deg"),
            ("phib_deg", "phib0_deg"),
        ]:
            assert first[hc] == pytest.approx(row[ic], rel=1e-12, abs=1e-12), (i, hc)
        np.testing.assert_allclose(s["alpha_deg"], 90.0 + s["theta_deg"], rtol=0, atol=1e-12)
    # one sample selected
    one = rm.read_histories(folder, samples=[1])
    pd.testing.assert_frame_equal(one, h[h["sample"] == 1].reset_index(drop=True))


def test_histories_index_list_and_histories_out(tmp_path):
    folder = tmp_path / "hist"
    df = run(n=5, seed=3, histories=[4, 1], histories_out=folder)
    h = rm.read_histories(folder)
    assert sorted(h["sample"].unique().tolist()) == [1, 4]
    for i in (1, 4):
        assert h[h["sample"] == i]["t_s"].iloc[-1] == df["t_deploy_s"].iloc[i]
    assert leftovers(tmp_path) == []


# --------------------------------------------------------------------------- interrupt
def _interrupt_on_second_call(monkeypatch):
    """Interrupt the second chunk (the first two calls into the core are the first chunk and
    the nominal case that the metadata stores, computed while that chunk runs; the third is
    the second chunk, and the chunk queued behind it must not start)."""
    orig = rm.engine._core.run_batch
    calls = {"n": 0}

    def wrapper(*a, **k):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return orig(*a, **k)

    monkeypatch.setattr(rm.engine._core, "run_batch", wrapper)
    return calls


@pytest.mark.parametrize("histories", [None, 15])
def test_keyboard_interrupt_leaves_no_file(tmp_path, monkeypatch, histories):
    calls = _interrupt_on_second_call(monkeypatch)
    out = tmp_path / "x.parquet"
    with pytest.raises(KeyboardInterrupt):
        run(n=40, seed=0, chunk_size=10, out=out, histories=histories)
    assert calls["n"] == 3
    assert os.listdir(tmp_path) == []
    assert leftovers(tmp_path) == []


def test_keyboard_interrupt_keeps_an_existing_file_on_force(tmp_path, monkeypatch):
    out = tmp_path / "x.parquet"
    run(n=4, seed=0, out=out)
    before = digest(out)
    _interrupt_on_second_call(monkeypatch)
    with pytest.raises(KeyboardInterrupt):
        run(n=40, seed=1, chunk_size=10, out=out, force=True)
    assert os.listdir(tmp_path) == ["x.parquet"]
    assert digest(out) == before


# --------------------------------------------------------------------------- bad input
def _spec_with(name, dist):
    return {name: dist}


BAD = [
    ("n=-1", dict(n=-1), r"invalid n\b"),
    ("n=2.5", dict(n=2.5), r"invalid n\b"),
    ("seed='x'", dict(seed="x"), r"invalid seed\b"),
    ("seed=-1", dict(seed=-1), r"invalid seed\b"),
    ("threads=0", dict(threads=0), r"invalid threads\b"),
    ("dt_s=0", dict(dt_s=0), r"invalid dt_s\b"),
    ("dt_s=nan", dict(dt_s=float("nan")), r"invalid dt_s\b"),
    ("trajectory_dt_s=0", dict(trajectory_dt_s=0.0), r"invalid trajectory_dt_s\b"),
    ("n=0", dict(n=0), r"invalid n: 0 \(allowed: an integer >= 1 and <= 1 000 000 000\)"),
    ("chunk_size=0", dict(chunk_size=0), r"invalid chunk_size\b"),
    ("start=-1", dict(start=-1), r"invalid start\b"),
    ("vehicle", dict(vehicle="paper"), r"invalid vehicle\b"),
    ("unknown parameter", dict(dispersions={"p0_dpsx": {"dist": "normal", "mean": 0.0, "std": 1.0}}), r"p0_dpsx"),
    ("unknown distribution", dict(dispersions=_spec_with("p0_dps", {"dist": "weibull", "mean": 0.0})), r"p0_dps\.dist"),
    (
        "unknown field",
        dict(dispersions=_spec_with("p0_dps", {"dist": "normal", "mean": 0.0, "std": 1.0, "sd": 2.0})),
        r"p0_dps.*'sd'",
    ),
    (
        "missing field",
        dict(dispersions=_spec_with("p0_dps", {"dist": "normal", "mean": 0.0})),
        r"p0_dps: missing field std",
    ),
    (
        "negative std",
        dict(dispersions=_spec_with("p0_dps", {"dist": "normal", "mean": 90.0, "std": -1.0})),
        r"p0_dps\.std",
    ),
    (
        "probabilities",
        dict(dispersions=_spec_with("cs_scale", {"dist": "choice", "values": [1.0, 2.0], "probabilities": [0.5, 0.6]})),
        r"cs_scale\.probabilities",
    ),
    (
        "truncnormal far tail",
        dict(
            dispersions=_spec_with(
                "p0_dps", {"dist": "truncnormal", "mean": 0.0, "std": 1.0, "low": 40.0, "high": 50.0}
            )
        ),
        r"p0_dps.*exclude",
    ),
    (
        "truncnormal low>high",
        dict(
            dispersions=_spec_with("p0_dps", {"dist": "truncnormal", "mean": 0.0, "std": 1.0, "low": 5.0, "high": -5.0})
        ),
        r"p0_dps.*exclude",
    ),
    (
        "side value 2",
        dict(
            dispersions=_spec_with(
                "separation_side", {"dist": "choice", "values": [1.0, 2.0], "probabilities": [0.5, 0.5]}
            )
        ),
        r"separation_side",
    ),
    ("side value 0.5", dict(dispersions=_spec_with("separation_side", fx(0.5))), r"separation_side"),
    (
        "side normal",
        dict(dispersions=_spec_with("separation_side", {"dist": "normal", "mean": 0.0, "std": 1.0})),
        r"separation_side",
    ),
    ("fixed out of range", dict(dispersions=_spec_with("cg_offset_m", fx(0.3))), r"cg_offset_m"),
    ("histories without out", dict(histories=2), r"invalid histories\b"),
    ("histories index", dict(histories=[0, 99], histories_out="HIST"), r"invalid histories\b"),
    ("histories negative", dict(histories=-1, histories_out="HIST"), r"invalid histories\b"),
]


@pytest.mark.parametrize("kw, pattern", [pytest.param(k, p, id=i) for i, k, p in BAD])
def test_bad_input_raises_value_error_naming_the_field(tmp_path, kw, pattern):
    kw = dict(kw)
    if kw.get("histories_out") == "HIST":
        kw["histories_out"] = tmp_path / "hist"
    base = dict(n=4, seed=0, progress=False)
    base.update(kw)
    with pytest.raises(ValueError, match=pattern):
        rm.run_dispersions(**base)
    assert os.listdir(tmp_path) == []


def test_existing_out_without_force_is_refused_and_untouched(tmp_path):
    out = tmp_path / "x.parquet"
    out.write_bytes(b"old")
    with pytest.raises(ValueError, match=r"invalid out\b.*exists"):
        run(n=4, out=out)
    assert out.read_bytes() == b"old"
    assert leftovers(tmp_path) == []
    with pytest.raises(ValueError, match=r"invalid out\b"):
        run(n=4, out=tmp_path / "missing_dir" / "x.parquet")
    # with force it is replaced
    run(n=4, out=out, force=True)
    assert len(pd.read_parquet(out)) == 4


def test_output_permissions_follow_the_umask(tmp_path):
    """The results file and the histories folder are ordinary outputs: their modes are
    those of any file / folder the user creates (the temporary names must not leak the
    private 0o600 / 0o700 modes of mkstemp / mkdtemp)."""
    out = tmp_path / "x.parquet"
    run(n=2, out=out, histories=1)
    ref_file, ref_dir = tmp_path / "ref", tmp_path / "refdir"
    ref_file.write_bytes(b"")
    ref_dir.mkdir()
    mode = lambda p: oct(os.stat(p).st_mode & 0o777)  # noqa: E731
    assert mode(out) == mode(ref_file)
    assert mode(str(out) + ".histories") == mode(ref_dir)
