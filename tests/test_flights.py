"""Flights against the prediction: the frame argument, the synthesizer, the statistics of the
comparison, the flight file's validation, the command line and the report's section.

Independent references: the closed form of a torque-free axisymmetric spinner (the model's
non-rolling frame, docs/model.md section 7) against Euler's equations in body axes integrated
by scipy; ``scipy.stats.percentileofscore`` for the percentiles; the band computed directly
with numpy from the kept histories (each interpolated at the flight's times) for the time
a flight leaves it; a band of constant histories in closed form; the published USSA-1976
tropopause pressure for the pressure altitude.
"""

from __future__ import annotations

import base64
import html.parser
import io
import math
import shutil
import subprocess
import sys
import warnings

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import solve_ivp
from scipy.stats import percentileofscore

import reentry_mc as rm
from reentry_mc import cli
from reentry_mc.atmosphere import atmosphere, pressure_altitude
from reentry_mc.body_rates import FRAME_FREE, body_rates, frame_free_rates, frame_roll_deg
from reentry_mc.errors import ResultsFileError, TableError
from reentry_mc.flights import (
    GYRO_BANDWIDTH_HZ,
    GYRO_NOISE_DENSITY_DPS_RTHZ,
    MAX_RATE_DPS,
    FlightWarning,
    read_flight,
    synthesize,
    write_flight,
)
from reentry_mc.stats.compare import compare, find_exits, percentile_of

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A small run of the paper vehicle with 40 kept histories (and a copy without them)."""
    d = tmp_path_factory.mktemp("flights")
    path = d / "runs.parquet"
    rm.run_dispersions(n=240, seed=5, out=path, histories=40, progress=False, return_frame=False)
    bare = d / "bare.parquet"
    shutil.copy(path, bare)
    return {"path": str(path), "bare": str(bare), "df": rm.read_results(path), "dir": d}


def _exact(run, sample, **kw):
    """The noise-free, bias-free flight of ``sample`` at the model's own steps."""
    return synthesize(run["path"], sample, noise_density_dps_rthz=0.0, bias_dps=0.0, **kw)


def _median_sample(df, among=None):
    ok = df[df.status == "ok"] if among is None else df[df["sample"].isin(among)]
    tr = np.hypot(ok.q_deploy_dps, ok.r_deploy_dps).to_numpy()
    return int(ok["sample"].to_numpy()[np.argmin(np.abs(tr - np.median(tr)))])


# ====================================================================== the frame argument
def test_a_roll_about_the_body_axis_leaves_the_compared_quantities_unchanged():
    rng = np.random.default_rng(0)
    p, q, r = rng.normal(0, 80, (3, 1000))
    ref = frame_free_rates(p, q, r)
    for roll in (rng.uniform(-50, 50, 1000), np.full(1000, np.pi / 3), np.zeros(1000)):
        qb, rb = body_rates(q, r, roll)
        got = frame_free_rates(p, qb, rb)
        for k in FRAME_FREE:
            np.testing.assert_allclose(got[k], ref[k], rtol=1e-13, atol=1e-12)
    # and a rotation is not the identity: the components do change
    qb, rb = body_rates(q, r, np.full(1000, 1.0))
    assert np.abs(qb - q).max() > 10


def test_the_rotation_into_body_axes_obeys_eulers_equations_in_body_axes():
    """Torque-free axisymmetric spinner. In the model's non-rolling frame (q, r) turns at
    Ix p / Iy with phi_b = p t (Eq. 9-10, the closed form of docs/model.md section 7); a gyro
    in body axes must then see (q_b, r_b) obey Euler's body-axis equations
    Iy dq_b/dt = (Iy - Ix) p r_b, Iy dr_b/dt = (Ix - Iy) p q_b (integrated here by scipy).
    The opposite sign of the rotation would turn them at (Ix + Iy) p / Iy instead."""
    ix, iy, p = 115.0, 868.0, np.radians(90.0)
    q0, r0 = np.radians(3.0), np.radians(-1.0)
    t = np.linspace(0.0, 30.0, 301)
    w = ix * p / iy * t
    q = q0 * np.cos(w) - r0 * np.sin(w)
    r = q0 * np.sin(w) + r0 * np.cos(w)
    qb, rb = body_rates(q, r, p * t)
    sol = solve_ivp(
        lambda _t, y: [(iy - ix) / iy * p * y[1], (ix - iy) / iy * p * y[0]],
        (0.0, 30.0),
        [q0, r0],
        t_eval=t,
        rtol=1e-11,
        atol=1e-14,
    )
    np.testing.assert_allclose(qb, sol.y[0], atol=1e-9)
    np.testing.assert_allclose(rb, sol.y[1], atol=1e-9)


def test_each_models_frame_roll():
    h = pd.DataFrame({"phib_deg": [10.0, 20.0], "phi_deg": [1.0, -2.0]})
    np.testing.assert_array_equal(frame_roll_deg(h, "7state"), [10.0, 20.0])
    np.testing.assert_array_equal(frame_roll_deg(h, "6dof"), [11.0, 18.0])
    with pytest.raises(ValueError, match="model"):
        frame_roll_deg(h, "5dof")


def test_a_synthesized_flight_keeps_the_models_frame_free_quantities(run):
    s = 3
    fl = _exact(run, s)
    rep = rm.replay(run["path"], s)
    h = rep.history
    np.testing.assert_array_equal(fl["time_s"], h["t_s"])
    want = frame_free_rates(h.p_dps, h.q_dps, h.r_dps)
    got = frame_free_rates(fl.p_dps, fl.q_dps, fl.r_dps)
    for k in FRAME_FREE:
        np.testing.assert_allclose(got[k], want[k], rtol=1e-12, atol=1e-10)
    # the body-axis components are not the model's: the body rolls (phi_b turns by tens of turns)
    assert np.abs(fl.q_dps - h.q_dps).max() > 5.0
    assert fl["deploy"].tolist() == [0] * (len(fl) - 1) + [1]


def test_a_6dof_flight_keeps_its_frame_free_quantities(tmp_path):
    path = tmp_path / "six.parquet"
    rm.run_dispersions(n=3, seed=2, out=path, model="6dof", progress=False, return_frame=False)
    fl = synthesize(path, 1, noise_density_dps_rthz=0.0, bias_dps=0.0, altitude=None)
    h = rm.replay(path, 1).history
    want, got = frame_free_rates(h.p_dps, h.q_dps, h.r_dps), frame_free_rates(fl.p_dps, fl.q_dps, fl.r_dps)
    for k in FRAME_FREE:
        np.testing.assert_allclose(got[k], want[k], rtol=1e-12, atol=1e-10)


# ====================================================================== the synthesizer
def test_the_gyro_noise_and_bias_are_the_documented_ones(run):
    s = 4
    exact, noisy = _exact(run, s, rate_hz=10.0), synthesize(run["path"], s, rate_hz=10.0, seed=7)
    sigma = GYRO_NOISE_DENSITY_DPS_RTHZ * math.sqrt(GYRO_BANDWIDTH_HZ)
    n = len(exact)
    for c in ("p_dps", "q_dps", "r_dps"):
        e = (noisy[c] - exact[c]).to_numpy()
        # the standard deviation of n normal draws is sigma within 4 / sqrt(2 n) of it
        assert abs(e.std(ddof=1) / sigma - 1) < 4 / math.sqrt(2 * n)
        bias = e.mean()
        assert abs(bias) <= 1.0 + 4 * sigma / math.sqrt(n)
    # 10 Hz rows ending exactly at the deployment
    t = exact["time_s"].to_numpy()
    np.testing.assert_allclose(np.diff(t), 0.1, atol=1e-9)
    assert t[-1] == run["df"].set_index("sample").loc[s, "t_deploy_s"]


def test_synthesize_refuses_bad_arguments(run):
    with pytest.raises(rm.InvalidParameterError, match="rate_hz"):
        synthesize(run["path"], 0, rate_hz=-1.0)
    with pytest.raises(rm.InvalidParameterError, match="altitude"):
        synthesize(run["path"], 0, altitude="gps")
    with pytest.raises(rm.InvalidParameterError, match="sample"):
        synthesize(run["path"], 10_000)


def test_a_written_flight_reads_back(run, tmp_path):
    fl = synthesize(run["path"], 2, rate_hz=5.0, seed=1, altitude="altitude_m", deploy="metadata")
    for name in ("f.csv", "f.parquet"):
        path = write_flight(fl, tmp_path / name)
        back = read_flight(path)
        assert back.metadata["vehicle"] == "paper"
        assert back.metadata["deploy_time_s"] == pytest.approx(fl.attrs["deploy_time_s"], abs=1e-4)
        assert back.deploy_time_s == back.data["time_s"].iloc[-1]
        np.testing.assert_allclose(back.data["q_dps"], fl["q_dps"], atol=1e-4)
        np.testing.assert_allclose(back.data["altitude_m"], fl["altitude_m"], atol=1e-3)
    text = (tmp_path / "f.csv").read_text()
    assert text.startswith("# SYNTHETIC flight, not a measured one")
    with pytest.raises(rm.OutputError):
        write_flight(fl, tmp_path / "f.csv")


# ====================================================================== at deployment
def test_a_flight_of_a_runs_own_sample_lies_at_its_percentile_and_in_the_band(run):
    df = run["df"]
    s = _median_sample(df)
    t = compare(run["path"], _exact(run, s)).set_index("quantity")
    row = df.set_index("sample").loc[s]
    ok = df[df.status == "ok"]
    truth = {
        "p_dps": (row.p_deploy_dps, ok.p_deploy_dps),
        "abs_p_dps": (abs(row.p_deploy_dps), ok.p_deploy_dps.abs()),
        "transverse_dps": (math.hypot(row.q_deploy_dps, row.r_deploy_dps), np.hypot(ok.q_deploy_dps, ok.r_deploy_dps)),
        "omega_dps": (row.omega_deploy_dps, ok.omega_deploy_dps),
    }
    for q, (x, vals) in truth.items():
        assert t.loc[q, "flight"] == pytest.approx(x, rel=1e-12, abs=1e-12)
        # the flight's value equals the row's to rounding (the flight recomputes it from its
        # rates), so its percentile is scipy's at the flight's own value: a tie with the row
        # broken by one ulp moves the mid rank by half a sample
        flown = t.loc[q, "flight"]
        assert t.loc[q, "percentile"] == pytest.approx(percentileofscore(vals, flown, kind="mean"), abs=1e-9)
        assert t.loc[q, "band_lo"] == pytest.approx(np.percentile(vals, 0.5))
        assert t.loc[q, "band_hi"] == pytest.approx(np.percentile(vals, 99.5))
        assert bool(t.loc[q, "inside"]) == bool(np.percentile(vals, 0.5) <= x <= np.percentile(vals, 99.5))
    assert bool(t.loc["transverse_dps", "inside"])
    assert 40 < t.loc["transverse_dps", "percentile"] < 60
    # altitude, time from entry and Mach (from the descent rate) of the sample itself
    assert bool(t.loc["altitude_m", "inside"]) and abs(t.loc["altitude_m", "flight"] - row.altitude_deploy_m) < 0.05
    assert t.loc["t_since_entry_s", "flight"] == pytest.approx(row.t_deploy_s - 517.5, abs=1e-9)
    assert t.loc["mach", "flight"] == pytest.approx(row.mach_deploy, rel=2e-4)


def test_percentile_of_is_the_mid_rank():
    v = np.array([1.0, 2.0, 2.0, 3.0, 10.0])
    for x in (0.0, 1.0, 2.0, 2.5, 10.0, 11.0):
        assert percentile_of(v, x) == pytest.approx(percentileofscore(v, x, kind="mean"))


def test_failed_samples_are_left_out_and_their_range_stated(run):
    df = run["df"].copy()
    df.attrs = run["df"].attrs
    df.loc[df.index[:12], "status"] = "euler_singularity"
    s = int(df["sample"].iloc[100])
    t = compare(df, _exact(run, s))
    at = t.attrs
    assert (at["n"], at["n_ok"], at["n_failed"]) == (240, 228, 12)
    row = t.set_index("quantity").loc["transverse_dps"]
    ok = df[df.status == "ok"]
    vals = np.hypot(ok.q_deploy_dps, ok.r_deploy_dps)
    assert row["percentile"] == pytest.approx(percentileofscore(vals, row["flight"], kind="mean"))
    lo, hi = at["percentile_with_failed"]["transverse_dps"]
    assert hi - lo == pytest.approx(100 * 12 / 240)
    assert lo == pytest.approx(row["percentile"] * 228 / 240)
    assert "failed" in at["failed"]


# ====================================================================== along the flight
def test_a_flight_with_its_rates_doubled_leaves_the_band_when_the_band_says(run):
    df = run["df"]
    kept = rm.read_histories(run["path"] + ".histories")
    s = _median_sample(df, among=kept["sample"].unique())
    fl = _exact(run, s)
    fl[["p_dps", "q_dps", "r_dps"]] *= 2.0
    t = compare(run["path"], fl)
    ex = t.attrs["exits"]
    first = ex[ex.quantity == "transverse_dps"].iloc[0]
    assert first["side"] == "above"
    # independently: the P99.5 of the kept histories' transverse rate at each flight time
    td = df.set_index("sample")["t_deploy_s"]
    tau = fl["time_s"].to_numpy() - fl["time_s"].iloc[-1]
    per = []
    for k, g in kept.groupby("sample"):
        tt = g.t_s.to_numpy() - td[k]
        y = np.hypot(g.q_dps, g.r_dps).to_numpy()
        per.append(np.where((tau >= tt[0]) & (tau <= tt[-1]), np.interp(tau, tt, y), np.nan))
    per = np.array(per)
    cover = np.isfinite(per).sum(axis=0) >= 0.9 * per.shape[0]
    hi = np.full(tau.size, np.nan)
    hi[cover] = np.nanpercentile(per[:, cover], 99.5, axis=0)
    flight_tr = np.hypot(fl.q_dps, fl.r_dps).to_numpy()
    expected = tau[np.flatnonzero(cover & (flight_tr > hi))[0]]
    grid_step = -t.attrs["bands"]["t_to_deploy_s"].iloc[0] / (len(t.attrs["bands"]) - 1)
    assert abs(first["start_to_deploy_s"] - expected) <= 2 * grid_step + 0.2
    # the same flight, undoubled, never goes above the band by as much
    t1 = compare(run["path"], _exact(run, s))
    ex1 = t1.attrs["exits"]
    assert ex1.empty or ex1["peak_excess"].max() < 0.2 * ex["peak_excess"].max()


def _fake_run(k=100, t_end=100.0):
    """A run frame and histories in closed form: sample j's |r| is j + 1 deg/s throughout, p = q = 0."""
    t = np.arange(0.0, t_end + 1e-9, 1.0)
    hist = pd.concat(
        pd.DataFrame({"sample": j, "t_s": t, "p_dps": 0.0, "q_dps": 0.0, "r_dps": float(j + 1)}) for j in range(k)
    )
    df = pd.DataFrame(
        {
            "sample": np.arange(k),
            "status": "ok",
            "t_deploy_s": t_end,
            "altitude_deploy_m": 4572.0,
            "mach_deploy": 0.4,
            "p_deploy_dps": 0.0,
            "q_deploy_dps": 0.0,
            "r_deploy_dps": np.arange(1.0, k + 1),
            "omega_deploy_dps": np.arange(1.0, k + 1),
            "mass_scale": 1.0,
        }
    )
    df.attrs.update(vehicle={"name": "box", "mass": {"mass_kg": 100.0}, "entry": {"time_s": 0.0, "altitude_m": 9e4}})
    return df, hist


def test_the_exits_of_a_ramp_from_a_band_in_closed_form():
    df, hist = _fake_run()
    t = np.round(np.arange(0.0, 100.0 + 1e-9, 0.1), 10)
    flight = pd.DataFrame({"time_s": t, "p_dps": 0.0, "q_dps": 0.0, "r_dps": 2.0 * t, "deploy": (t >= 100).astype(int)})
    out = compare(df, flight, histories=hist)
    lo, hi = np.percentile(np.arange(1.0, 101.0), [0.5, 99.5])  # 1.495, 99.505
    ex = out.attrs["exits"]
    tr = ex[ex.quantity == "transverse_dps"].reset_index(drop=True)
    assert list(tr.side) == ["below", "above"]
    dt = 0.1
    assert tr.start_to_deploy_s[0] == pytest.approx(-100.0)
    assert tr.end_to_deploy_s[0] == pytest.approx(math.floor(lo / 2 / dt) * dt - 100.0, abs=1e-9)
    assert tr.start_to_deploy_s[1] == pytest.approx(math.ceil(hi / 2 / dt) * dt - 100.0, abs=1e-9)
    assert tr.end_to_deploy_s[1] == pytest.approx(0.0)
    assert tr.peak_excess[1] == pytest.approx(200.0 - hi)
    # at deployment: 200 deg/s is above every sample
    row = out.set_index("quantity").loc["transverse_dps"]
    assert row["percentile"] == 100.0 and not bool(row["inside"]) and row["band_hi"] == pytest.approx(hi)


def test_find_exits_merges_only_close_excursions_on_one_side():
    t = np.arange(10.0)
    v = np.array([0, 5, 5, 0, 5, 0, 0, 0, -5, 0], dtype=float)
    lo, hi = np.full(10, -1.0), np.full(10, 1.0)
    ex = find_exits(t, v, lo, hi, merge_gap_s=2.5)
    assert [(e["side"], e["start_to_deploy_s"], e["end_to_deploy_s"]) for e in ex] == [
        ("above", 1.0, 4.0),
        ("below", 8.0, 8.0),
    ]
    assert ex[0]["rows"] == 3 and ex[0]["peak_excess"] == 4.0
    assert len(find_exits(t, v, lo, hi, merge_gap_s=0.5)) == 3
    assert find_exits(t, v, np.full(10, np.nan), hi) == []


def test_without_histories_the_deployment_still_compares_and_says_how_to_get_them(run):
    s = _median_sample(run["df"])
    t = compare(run["bare"], _exact(run, s))
    h = t.attrs["histories"]
    assert h["available"] is False and "--histories" in h["hint"]
    assert t.attrs["exits"].empty and t.attrs["bands"] is None
    assert bool(t.set_index("quantity").loc["transverse_dps", "inside"])
    from reentry_mc.plots.flights import flight_comparison

    fig = flight_comparison(t)
    texts = [x.get_text() for ax in fig.axes for x in ax.texts]
    assert any("--histories" in x for x in texts)


# ====================================================================== bad input
def test_a_flight_deployed_elsewhere_or_of_another_vehicle_is_reported(run):
    s = _median_sample(run["df"])
    fl = _exact(run, s, altitude="altitude_m")
    fl["altitude_m"] = fl["altitude_m"] + 800.0
    fl.attrs["vehicle"] = "another payload"
    fl.attrs["mass_kg"] = 400.0
    with pytest.warns(FlightWarning) as rec:
        t = compare(run["path"], fl)
    msgs = [str(w.message) for w in rec]
    assert any("outside the run's deployment altitudes" in m and "above" in m for m in msgs)
    assert any("'another payload'" in m and "'paper'" in m for m in msgs)
    assert any("mass_kg 400" in m for m in msgs)
    assert not bool(t.set_index("quantity").loc["altitude_m", "inside"])
    assert len(t.attrs["warnings"]) == 3


def test_the_same_vehicle_raises_no_warning(run):
    fl = _exact(run, 1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", FlightWarning)
        compare(run["path"], fl)


def test_a_run_that_is_not_a_results_file_is_refused(run, tmp_path):
    csv = tmp_path / "runs.csv"
    csv.write_text("a,b\n1,2\n")
    fl = _exact(run, 1)
    with pytest.raises(ResultsFileError, match="runs.csv"):
        compare(csv, fl)
    plain = tmp_path / "plain.parquet"
    pd.DataFrame({"a": [1.0]}).to_parquet(plain)
    with pytest.raises(ResultsFileError, match="no reentry-mc metadata"):
        compare(plain, fl)
    with pytest.raises(ResultsFileError, match="no run metadata"):
        compare(pd.DataFrame({"sample": [0]}), fl)


GOOD = "# vehicle = paper\ntime_s,p_dps,q_dps,r_dps,deploy\n0.0,90,1,2,0\n0.1,89,1,2,0\n0.2,88,1,2,1\n"


@pytest.mark.parametrize(
    "text, needles",
    [
        ("time_s,p_dps,r_dps,deploy\n0,1,2,1\n0.1,1,2,1\n", ["line 1", "column q_dps", "missing from the header"]),
        (
            "time_s,p_dps,q_dps,r_dps,deploy\n0,1,2,3,0\n0.2,1,2,3,0\n0.1,1,2,3,1\n",
            ["line 4 (data row 3)", "column time_s", "does not increase"],
        ),
        (
            "time_s,p_dps,q_dps,r_dps,deploy\n0,1,2,3,0\n0.1,nan,2,3,1\n",
            ["line 3 (data row 2)", "column p_dps", "not a finite number"],
        ),
        (
            "time_s,p_dps,q_dps,r_dps,deploy\n0,1,2,3,0\n0.1,1,,3,1\n",
            ["line 3 (data row 2)", "column q_dps", "missing value"],
        ),
        ("time_s,p_dps,q_dps,r_dps,deploy\n0,1,2,3,0\n0.1,1,x,3,1\n", ["column q_dps", "'x' is not a number"]),
        (
            f"# c\ntime_s,p_dps,q_dps,r_dps,deploy\n0,1,2,3,0\n0.1,1,2,{2 * MAX_RATE_DPS:g},1\n",
            ["line 4 (data row 2)", "column r_dps", "beyond any gyro's range"],
        ),
        ("time_s,p_dps,q_dps,r_dps\n0,1,2,3\n0.1,1,2,3\n", ["no deployment given", "deploy_time_s"]),
        ("time_s,p_dps,q_dps,r_dps,deploy\n0,1,2,3,0\n0.1,1,2,3,0\n", ["column deploy", "no row is 1"]),
        (
            "time_s,p_dps,q_dps,r_dps,deploy\n0,1,2,3,0\n0.1,1,2,3,2\n",
            ["line 3 (data row 2)", "column deploy", "allowed: 0"],
        ),
        ("time_s,p_dps,q_dps,q_dps,r_dps,deploy\n0,1,2,2,3,1\n0.1,1,2,2,3,1\n", ["column q_dps", "more than once"]),
        (
            "time_s,p_dps,q_dps,r_dps,deploy\n0,1,2,3,0\n0,1,1,2,3,1\n",
            ["line 3 (data row 2)", "6 fields but the header has 5"],
        ),
        (
            "time_s,p_dps,q_dps,r_dps,pressure_pa,deploy\n0,1,2,3,200000,0\n0.1,1,2,3,1000,1\n",
            ["line 2 (data row 1)", "column pressure_pa", "outside the atmosphere"],
        ),
        (
            "time_s,p_dps,q_dps,r_dps,altitude_m,deploy\n0,1,2,3,1000,0\n0.1,1,2,3,200000,1\n",
            ["column altitude_m", "outside the atmosphere"],
        ),
        (
            "# mass_kg = heavy\ntime_s,p_dps,q_dps,r_dps,deploy\n0,1,2,3,0\n0.1,1,2,3,1\n",
            ["line 1", "mass_kg", "not a number"],
        ),
        (
            "# deploy_time_s = 5\ntime_s,p_dps,q_dps,r_dps\n0,1,2,3\n0.1,1,2,3\n",
            ["deployment at 5 s", "outside the flight's time span"],
        ),
        ("time_s,p_dps,q_dps,r_dps,deploy\n0,1,2,3,1\n", ["1 data row(s)", "at least 2"]),
        ("# only a comment\n", ["no header line"]),
    ],
)
def test_each_bad_flight_file_is_one_error_naming_the_file_row_and_column(tmp_path, text, needles):
    f = tmp_path / "flight.csv"
    f.write_text(text)
    with pytest.raises(TableError) as e:
        read_flight(f)
    msg = str(e.value)
    assert "\n" not in msg and str(f) in msg
    for n in needles:
        assert n in msg, msg
    assert e.value.table == "flight"


def test_a_good_flight_file_reads_and_unknown_columns_are_reported(tmp_path):
    f = tmp_path / "flight.csv"
    f.write_text(GOOD)
    fl = read_flight(f)
    assert fl.deploy_time_s == 0.2 and fl.deploy_source == "column deploy, line 5 (data row 3)"
    assert fl.metadata == {"vehicle": "paper"}
    assert fl.at_deployment()["transverse_dps"] == pytest.approx(math.sqrt(5.0))
    f.write_text(GOOD.replace("deploy\n", "deploy,accel_x_g\n").replace(",0\n", ",0,0.1\n").replace(",1\n", ",1,0.2\n"))
    with pytest.warns(FlightWarning, match="accel_x_g"):
        read_flight(f)
    # the argument takes the place of the column, and says so when they differ
    with pytest.warns(FlightWarning) as rec:
        fl = read_flight(f, deploy_time_s=0.15)
    assert any("differ" in str(w.message) for w in rec)
    assert fl.deploy_time_s == 0.15
    assert fl.at_deployment()["p_dps"] == pytest.approx(88.5)


def test_a_pressure_column_is_the_pressure_altitude(tmp_path):
    h = np.array([12000.0, 8000.0, 4572.0])
    p = atmosphere(h)["pressure_pa"]
    f = tmp_path / "flight.csv"
    f.write_text(
        "time_s,p_dps,q_dps,r_dps,pressure_pa,deploy\n"
        + "".join(f"{i},1,2,3,{float(x)!r},{int(i == 2)}\n" for i, x in enumerate(p))
    )
    fl = read_flight(f)
    np.testing.assert_allclose(fl.data["altitude_m"], h, atol=1e-6)


def test_pressure_altitude_inverts_the_atmosphere_and_meets_the_standards_tropopause():
    h = np.linspace(-5000.0, 150000.0, 3001)
    np.testing.assert_allclose(pressure_altitude(atmosphere(h)["pressure_pa"]), h, atol=1e-6)
    # NASA-TM-X-74335: 22632.06 Pa at 11 km geopotential = 11019.1 m geometric
    assert pressure_altitude(22632.06) == pytest.approx(11019.1, abs=0.2)
    assert pressure_altitude(101325.0) == pytest.approx(0.0, abs=1e-6)
    with pytest.raises(ValueError, match="pressure_pa"):
        pressure_altitude(-1.0)


def test_importing_the_atmosphere_module_leaves_rm_atmosphere_the_function():
    """reading a flight imports reentry_mc.atmosphere (for pressure_altitude): the package's
    function of that name must stay the function, whatever was imported first."""
    code = (
        "from reentry_mc.atmosphere import pressure_altitude\n"
        "import reentry_mc as rm\n"
        "import reentry_mc.flights\n"
        "assert rm.atmosphere(0.0)['pressure_pa'] == 101325.0\n"
        "assert rm.pressure_altitude(101325.0) == 0.0\n"
        "print('ok')"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.stdout.strip() == "ok", p.stderr


# ====================================================================== the command line and the report
def test_compare_prints_the_table_and_writes_its_page(run, tmp_path, capsys):
    s = _median_sample(run["df"])
    f = write_flight(synthesize(run["path"], s, rate_hz=10.0, seed=3), tmp_path / "flight.csv")
    out = tmp_path / "compare.html"
    assert cli.main(["compare", run["path"], "--flight", f, "-o", str(out), "--plot", str(tmp_path / "c.png")]) == 0
    printed = capsys.readouterr().out
    table = compare(run["path"], f)
    assert "percentile" in printed and "transverse sqrt(q^2+r^2)" in printed
    tr = table.set_index("quantity").loc["transverse_dps"]
    assert f"{tr['percentile']:.1f}" in printed
    page = _parse(out)
    assert "flight" in page.ids and "flight-comparison" in page.ids
    assert page.rows["transverse_dps"]["data-percentile"] == repr(float(tr["percentile"]))
    assert base64.b64decode(page.imgs[0].split(",", 1)[1])[:8] == PNG
    assert (tmp_path / "c.png").read_bytes()[:8] == PNG
    # an existing output is not replaced; the flight is an input, never replaced
    assert cli.main(["compare", run["path"], "--flight", f, "-o", str(out)]) == 2
    assert cli.main(["compare", run["path"], "--flight", f, "-o", f, "--force"]) == 2
    err = capsys.readouterr().err
    assert "exists; use --force" in err and "one of this command's inputs" in err


def test_a_bad_flight_is_one_line_on_stderr_and_exit_2(run, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,p_dps,q_dps,r_dps,deploy\n0,1,2,3,0\n0.1,1,2,3e5,1\n")
    p = subprocess.run(
        [sys.executable, "-m", "reentry_mc.cli", "compare", run["path"], "--flight", str(bad)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert p.stderr.splitlines() == [
        f"reentry-mc: error: invalid flight file {bad} line 3 (data row 2), column r_dps: 300000 deg/s is beyond any "
        f"gyro's range (allowed: |rate| <= {MAX_RATE_DPS:g} deg/s; a unit or scaling error? the rates are deg/s)"
    ]


def test_compare_says_what_is_missing_and_warns_in_its_own_terms(run, tmp_path, capsys):
    none = tmp_path / "none.csv"
    none.write_text("time_s,p_dps,q_dps,r_dps\n0,1,2,3\n0.1,1,2,3\n")
    assert cli.main(["compare", run["path"], "--flight", str(none)]) == 2
    err = capsys.readouterr().err
    assert "--deploy-time T" in err and "deploy_time_s=" not in err
    other = tmp_path / "other.csv"
    other.write_text("# vehicle = slim\ntime_s,p_dps,q_dps,r_dps\n0,1,2,3\n0.1,1,2,3\n")
    assert cli.main(["compare", run["path"], "--flight", str(other), "--deploy-time", "0.1"]) == 0
    assert capsys.readouterr().err.splitlines() == [
        f"reentry-mc: warning: {other}: a flight of vehicle 'slim', the run is of vehicle 'paper'"
    ]


class _Page(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.ids, self.imgs, self.rows, self.h2 = set(), [], {}, []
        self._h2 = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "img":
            self.imgs.append(a["src"])
        if tag == "tr" and "data-quantity" in a:
            self.rows[a["data-quantity"]] = a
        self._h2 = tag == "h2"

    def handle_data(self, data):
        if self._h2:
            self.h2.append(data.strip())
            self._h2 = False


def _parse(path):
    p = _Page()
    p.feed(open(path, encoding="utf-8").read())
    return p


def test_the_report_gains_the_section_flight_against_prediction(run, tmp_path, capsys):
    from reentry_mc.report import build_report

    s = _median_sample(run["df"])
    f = write_flight(synthesize(run["path"], s, rate_hz=10.0, seed=3), tmp_path / "flight.csv")
    assert cli.main(["report", run["path"], "--flight", f, "-o", str(tmp_path / "r.html")]) == 0
    page = _parse(tmp_path / "r.html")
    assert "Flight against prediction" in page.h2
    assert page.h2.index("Flight against prediction") == page.h2.index("Rate histories") + 1
    table = compare(run["path"], f)
    assert {q for q, a in page.rows.items() if "data-flight" in a} == set(table["quantity"])
    for _, r in table.iterrows():
        assert page.rows[r["quantity"]]["data-flight"] == repr(float(r["flight"]))
        assert page.rows[r["quantity"]]["data-percentile"] == repr(float(r["percentile"]))
    imgs = [base64.b64decode(src.split(",", 1)[1]) for src in page.imgs]
    assert len(imgs) >= 5 and all(b[:8] == PNG for b in imgs)
    # a bad flight fails before anything is computed or written; --deploy-time needs --flight
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,p_dps\n0,1\n")
    with pytest.raises(TableError, match="q_dps"):
        build_report(run["path"], tmp_path / "never.html", flight=bad)
    assert not (tmp_path / "never.html").exists()
    assert cli.main(["report", run["path"], "--deploy-time", "3", "-o", str(tmp_path / "x.html")]) == 2
    assert "--deploy-time: it applies to --flight" in capsys.readouterr().err


def test_the_shipped_flights_are_labelled_synthetic_and_read():
    from pathlib import Path

    folder = Path(__file__).resolve().parents[1] / "examples" / "flights"
    files = sorted(folder.glob("flight_*.csv"))  # (past_flights.csv is a table of many: tests/test_calibration.py)
    assert len(files) >= 3
    for f in files:
        assert f.read_text().startswith("# SYNTHETIC flight, not a measured one")
        fl = read_flight(f)
        assert fl.deploy_time_s == fl.data["time_s"].iloc[-1]
    buf = io.StringIO((folder / "README.md").read_text())
    assert "synthetic" in buf.read().lower()
