"""Deployment triggers and the line-stretch delay (`[deployment]`; docs/model.md section 2a).

Each trigger is checked against the trajectory it fires on (``rm.trajectory``, written out
independently of the engine's event search): the altitude, Mach number or dynamic pressure
at the deployment time is the threshold, the time trigger fires exactly at entry + value,
a "below" trigger fires after the maximum; the default section gives today's rows bit for
bit; a delay leaves the state at the trigger unchanged and adds the state at line
stretch, which the parachute loads use; the trigger is in the metadata; the CLI options
and their errors.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import reentry_mc as rm
from reentry_mc.errors import InvalidParameterError
from reentry_mc.results import LINE_STRETCH_COLUMNS, OUTPUT_COLUMNS

FAST = {"dt_s": 0.1, "trajectory_dt_s": 0.2}


def nominal(v):
    return rm.run_nominal(v, dt_s=FAST["dt_s"], trajectory_dt_s=FAST["trajectory_dt_s"]).deployment


@pytest.fixture(scope="module")
def traj():
    """The paper vehicle's nominal trajectory to the ground (the engine's trajectory grid)."""
    return rm.trajectory(rm.Vehicle.paper(), dt_s=FAST["trajectory_dt_s"])


def at(tr, column, t):
    return float(np.interp(t, tr["t_s"], tr[column]))


def test_each_trigger_fires_where_the_trajectory_says(traj):
    v = rm.Vehicle.paper()
    t0 = v.config["entry"]["time_s"]
    # altitude: the trajectory's altitude at the deployment time is the threshold
    d = nominal(v.with_deployment("altitude", 9000.0))
    assert d["status"] == "ok" and abs(d["altitude_deploy_m"] - 9000.0) < 1e-6
    assert abs(at(traj, "altitude_m", d["t_deploy_s"]) - 9000.0) < 1e-6
    # time after entry: exactly at entry + value
    d = nominal(v.with_deployment("time", 150.0))
    assert d["t_deploy_s"] == t0 + 150.0
    # pressure altitude 6 km: the standard pressure of 6 km (the geometric altitude with the undispersed atmosphere)
    d = nominal(v.with_deployment("pressure_altitude", 6000.0))
    assert abs(d["altitude_deploy_m"] - 6000.0) < 0.05, d["altitude_deploy_m"]
    # dynamic pressure below 5 kPa: after the maximum, where the trajectory's qbar is 5 kPa (at entry it is below too)
    assert traj["qbar_pa"].iloc[0] < 5000.0
    d = nominal(v.with_deployment("dynamic_pressure", 5000.0))
    i_max = int(traj["qbar_pa"].idxmax())
    assert d["t_deploy_s"] > traj["t_s"].iloc[i_max]
    assert abs(at(traj, "qbar_pa", d["t_deploy_s"]) - 5000.0) < 1e-6 and abs(d["qbar_deploy_pa"] - 5000.0) < 1e-6
    after = traj[(traj.t_s >= traj.t_s.iloc[i_max]) & (traj.t_s < d["t_deploy_s"])]
    assert (after.qbar_pa > 5000.0).all(), "the first crossing after the maximum"
    # Mach 0.6: where the trajectory first falls below Mach 0.6
    d = nominal(v.with_deployment("mach", 0.6))
    assert abs(at(traj, "mach", d["t_deploy_s"]) - 0.6) < 1e-9
    assert (traj[traj.t_s < d["t_deploy_s"]].mach > 0.6).all()


def test_the_default_section_gives_todays_rows_bit_for_bit():
    v = rm.Vehicle.paper()
    a = rm.run_dispersions(n=24, seed=3, vehicle=v, progress=False, **FAST)
    b = rm.run_dispersions(
        n=24, seed=3, vehicle=v.with_deployment("pressure_altitude", 4572.0, delay_s=0.0), progress=False, **FAST
    )
    for c in a.columns:
        x, y = a[c].to_numpy(), b[c].to_numpy()
        if x.dtype.kind == "f":
            assert ((x.view(np.uint64) == y.view(np.uint64)) | (np.isnan(x) & np.isnan(y))).all(), c
        else:
            assert (x.astype(str) == y.astype(str)).all(), c
    ok = a.status == "ok"
    # without a delay the state at line stretch is the state at deployment
    for ls, dep in [
        ("t_line_stretch_s", "t_deploy_s"),
        ("r_line_stretch_dps", "r_deploy_dps"),
        ("qbar_line_stretch_pa", "qbar_deploy_pa"),
    ]:
        assert (a.loc[ok, ls] == a.loc[ok, dep]).all()
    assert b.attrs["deployment"] == {"trigger": "pressure_altitude", "altitude_m": 4572.0, "delay_s": 0.0}


def test_the_delay_flies_on_to_line_stretch_and_the_loads_use_it():
    chute = {"cds_m2": 2.0, "d0_m": 2.0, "cx": 1.5, "x1": 0.8, "fill_constant": 10.0}
    v = rm.Vehicle.paper().replace(parachute=chute)
    a = rm.run_dispersions(n=12, seed=5, vehicle=v, progress=False, **FAST)
    b = rm.run_dispersions(n=12, seed=5, vehicle=v.with_deployment(delay_s=2.0), progress=False, **FAST)
    ok = (a.status == "ok") & (b.status == "ok")
    assert ok.sum() >= 10
    # the state at the trigger is unchanged
    for c in ("t_deploy_s", "r_deploy_dps", "p_deploy_dps", "altitude_deploy_m"):
        assert (a.loc[ok, c].to_numpy() == b.loc[ok, c].to_numpy()).all(), c
    assert np.allclose(b.loc[ok, "t_line_stretch_s"], b.loc[ok, "t_deploy_s"] + 2.0, rtol=0, atol=1e-9)
    fell = b.loc[ok, "altitude_deploy_m"] - b.loc[ok, "altitude_line_stretch_m"]
    assert (fell > 2.0 * 0.8 * b.loc[ok, "speed_line_stretch_m_s"]).all(), "it fell about 2 s at the descent speed"
    assert not np.allclose(b.loc[ok, "r_line_stretch_dps"], b.loc[ok, "r_deploy_dps"])
    # the opening force F = C_D S q C_x X_1 from the dynamic pressure at line stretch
    want = b["parachute_cds_m2"] * b["qbar_line_stretch_pa"] * b["parachute_cx"] * b["parachute_x1"]
    assert np.allclose(b.loc[ok, "opening_force_n"], want[ok], rtol=1e-12)
    assert b.attrs["deployment"] == {"trigger": "pressure_altitude", "altitude_m": 4572.0, "delay_s": 2.0}
    assert b.attrs["format"] == 4 and all(c in b.columns for c in LINE_STRETCH_COLUMNS)
    assert all(c in OUTPUT_COLUMNS for c in LINE_STRETCH_COLUMNS)


def test_bad_sections_are_refused_with_the_key():
    v = rm.Vehicle.paper()
    with pytest.raises(InvalidParameterError, match=r"invalid deployment\.mach: missing"):
        v.with_deployment("mach")
    with pytest.raises(InvalidParameterError, match=r"invalid deployment\.delay_s: -1 s"):
        v.with_deployment(delay_s=-1.0)
    with pytest.raises(InvalidParameterError, match=r"invalid trigger: 'qbar'"):
        v.with_deployment("qbar", 1000.0)
    cfg = v.config
    cfg["deployment"] = {"trigger": "mach", "mach": 0.8, "altitude_m": 3000.0}
    with pytest.raises(
        InvalidParameterError,
        match=r"invalid deployment\.altitude_m: 3000 m \(allowed: no value with trigger = \"mach\"",
    ):
        rm.Vehicle(cfg)


def cli(*args):
    return subprocess.run([sys.executable, "-m", "reentry_mc.cli", *args], capture_output=True, text=True)


def test_cli_options_and_metadata(tmp_path):
    r = cli("nominal", "--trigger", "mach=0.8", "--delay", "1.5")
    assert r.returncode == 0, r.stderr
    assert (
        "trigger mach (mach 0.8, delay_s 1.5)" in r.stdout
        and "Mach 0.800" in r.stdout
        and "line stretch at t = " in r.stdout
    )
    out = tmp_path / "r.parquet"
    r = cli("run", "-n", "8", "-o", str(out), "-q", "--dt", "0.1", "--trigger", "altitude=6000")
    assert r.returncode == 0, r.stderr
    df = rm.read_results(out)
    assert df.attrs["deployment"] == {"trigger": "altitude", "altitude_m": 6000.0, "delay_s": 0.0}
    assert df.attrs["vehicle"]["deployment"]["trigger"] == "altitude"
    assert np.allclose(df.loc[df.status == "ok", "altitude_deploy_m"], 6000.0, atol=1e-6)
    for args, want in [
        (
            ("--trigger", "mach=-1"),
            "invalid --trigger: invalid [deployment] mach: -1 (allowed: a finite number in [0.01, 30])",
        ),
        (("--trigger", "speed=3"), "invalid --trigger: 'speed=3' (allowed: NAME or NAME=VALUE"),
        (("--delay", "100"), "invalid --delay: invalid [deployment] delay_s: 100 s"),
    ]:
        r = cli("nominal", *args)
        assert r.returncode != 0 and want in r.stderr and r.stderr.count("\n") == 1, r.stderr
