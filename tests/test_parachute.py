"""The parachute's side of deployment: handbook opening loads, fill time, turns.

The formulas are checked against hand-computed numbers (F = C_D S q C_x X_1, t_f = n D_0 / V,
turns = |rate| t_f / 360, R_m = rho (C_D S)^1.5 / m) and, row by row, against the same
closed forms written out here on a run's own deployment state; the parachute's
dispersion parameters come after the others, so every other column of a run is
unchanged by adding a parachute; bad parachute values are refused with the key and range,
and a bad drawn value flags its sample.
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
from reentry_mc.dispersions import DispersionSpec, default_toml
from reentry_mc.errors import InvalidParameterError
from reentry_mc.parachute import parachute_outcome
from reentry_mc.results import INPUT_COLUMNS, OUTPUT_COLUMNS, PARACHUTE_COLUMNS, PARACHUTE_INPUT_COLUMNS

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
CHUTE = {"cds_m2": 2.0, "d0_m": 2.0, "cx": 1.5, "x1": 0.8, "fill_constant": 10.0}
FAST = {"dt_s": 0.2, "trajectory_dt_s": 1.0}


def synthetic(status=("ok",), qbar=5000.0, speed=100.0, r=90.0, p=-36.0, q=18.0):
    n = len(status)
    out = pd.DataFrame({k: np.full(n, np.nan) for k in OUTPUT_COLUMNS if k not in ("status", "status_detail")})
    out.insert(0, "status_detail", [""] * n)
    out.insert(0, "status", list(status))
    out["qbar_deploy_pa"], out["speed_deploy_m_s"] = qbar, speed
    out["p_deploy_dps"], out["q_deploy_dps"], out["r_deploy_dps"] = p, q, r
    # the loads read the state at line stretch (the deployment's without a delay)
    out["qbar_line_stretch_pa"], out["speed_line_stretch_m_s"] = qbar, speed
    out["p_line_stretch_dps"], out["q_line_stretch_dps"], out["r_line_stretch_dps"] = p, q, r
    return out


def chute_inputs(n=1, **over):
    d = {
        "parachute_cds_m2": 2.0,
        "parachute_cx": 1.5,
        "parachute_x1": 0.8,
        "parachute_fill_constant": 10.0,
        "mass_scale": 1.0,
    }
    d.update(over)
    return {k: np.full(n, float(v)) for k, v in d.items()}


def test_hand_computed_handbook_numbers():
    v = rm.Vehicle.paper().replace(mass={"mass_kg": 1000.0}, parachute=CHUTE)
    o = parachute_outcome(v, chute_inputs(), synthetic()).iloc[0]
    # F = 2 m^2 * 5000 Pa * 1.5 * 0.8 = 12000 N; a = 12000 / (1000 kg * 9.80665) = 1.22366 g
    assert o.opening_force_n == pytest.approx(12000.0, rel=1e-12)
    assert o.deceleration_g == pytest.approx(12000.0 / 9806.65, rel=1e-12)
    # t_f = 10 * 2 m / 100 m/s = 0.2 s; turns: 90 deg/s * 0.2 s / 360 = 0.05, 36 -> 0.02, 18 -> 0.01
    assert o.fill_time_s == pytest.approx(0.2, rel=1e-12)
    assert (o.turns_fill_r, o.turns_fill_p, o.turns_fill_q) == pytest.approx((0.05, 0.02, 0.01), rel=1e-12)
    # rho = 2 * 5000 / 100^2 = 1 kg/m^3; R_m = 1 * 2^1.5 / 1000
    assert o.parachute_mass_ratio == pytest.approx(2.0**1.5 / 1000.0, rel=1e-12)
    # the payload's mass follows mass_scale
    o2 = parachute_outcome(v, chute_inputs(mass_scale=1.25), synthetic()).iloc[0]
    assert o2.deceleration_g == pytest.approx(12000.0 / (1250.0 * 9.80665), rel=1e-12)


def test_failed_and_invalid_samples():
    v = rm.Vehicle.paper().replace(parachute=CHUTE)
    o = parachute_outcome(v, chute_inputs(3, parachute_cds_m2=2.0), synthetic(status=("ok", "euler_singularity", "ok")))
    assert o.loc[1, list(PARACHUTE_COLUMNS)].isna().all() and o.loc[1, "status"] == "euler_singularity"
    assert o.loc[[0, 2], list(PARACHUTE_COLUMNS)].notna().all().all()
    ins = chute_inputs(2)
    ins["parachute_x1"] = np.array([0.8, 1.2])  # a normal spread can reach X_1 > 1
    o = parachute_outcome(v, ins, synthetic(status=("ok", "ok")))
    assert o.loc[1, "status"] == "invalid_input"
    assert o.loc[1, "status_detail"] == "invalid parachute_x1: 1.2 (allowed: a finite number in [0.01, 1])"
    assert o.loc[1, list(PARACHUTE_COLUMNS)].isna().all() and o.loc[0, "status"] == "ok"
    # no [parachute]: the outcome passes through unchanged
    plain = synthetic()
    assert parachute_outcome(rm.Vehicle.paper(), {}, plain) is plain


@pytest.fixture(scope="module")
def chute_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("chute") / "chute.parquet"
    v = rm.Vehicle.from_toml(EXAMPLES / "paper_with_parachute.toml")
    spec = {
        "parachute_cds_m2": {"dist": "uniform", "low": 2.5, "high": 2.9},
        "parachute_cx": {"dist": "truncnormal", "mean": 1.05, "std": 0.05, "low": 0.9, "high": 1.2},
    }
    rm.run_dispersions(n=96, seed=2, vehicle=v, dispersions=spec, out=out, progress=False, return_frame=False, **FAST)
    return v, rm.read_results(out)


def test_each_row_follows_the_closed_forms(chute_run):
    v, df = chute_run
    c = v.parachute
    ok = df.status == "ok"
    assert ok.all()
    cds, cx, x1, n = (df[k].to_numpy() for k in PARACHUTE_INPUT_COLUMNS)
    assert (cds >= 2.5).all() and (cds <= 2.9).all() and np.unique(cds).size == len(df)
    assert (x1 == c["x1"]).all() and (n == c["fill_constant"]).all()  # not dispersed: the vehicle's nominal
    q, V = df.qbar_deploy_pa.to_numpy(), df.speed_deploy_m_s.to_numpy()
    force = cds * q * cx * x1
    np.testing.assert_allclose(df.opening_force_n, force, rtol=1e-12)
    np.testing.assert_allclose(df.deceleration_g, force / (915.0 * df.mass_scale * 9.80665), rtol=1e-12)
    tf = n * c["d0_m"] / V
    np.testing.assert_allclose(df.fill_time_s, tf, rtol=1e-12)
    for axis in "pqr":
        np.testing.assert_allclose(df[f"turns_fill_{axis}"], np.abs(df[f"{axis}_deploy_dps"]) * tf / 360.0, rtol=1e-12)
    np.testing.assert_allclose(df.parachute_mass_ratio, 2 * q / V**2 * cds**1.5 / (915.0 * df.mass_scale), rtol=1e-12)
    # the file's schema and metadata know the columns and their units
    md = df.attrs
    assert md["format"] == 4 and md["input_columns"] == INPUT_COLUMNS + PARACHUTE_INPUT_COLUMNS
    assert md["units"]["opening_force_n"] == "N" and md["units"]["parachute_cds_m2"] == "m^2"
    assert (
        md["dispersion_sources"]["parachute_x1"] == "nominal"
        and md["dispersion_sources"]["parachute_cds_m2"] == "given"
    )
    assert list(df.columns)[-len(PARACHUTE_COLUMNS) :] == list(PARACHUTE_COLUMNS)


def test_adding_a_parachute_leaves_every_other_column_unchanged(chute_run):
    v, df = chute_run
    plain = rm.run_dispersions(n=96, seed=2, vehicle=v.replace(parachute=None), progress=False, **FAST)
    assert not set(PARACHUTE_COLUMNS) & set(plain.columns) and not set(PARACHUTE_INPUT_COLUMNS) & set(plain.columns)
    for col in plain.columns:
        a, b = plain[col].to_numpy(), df[col].to_numpy()
        if a.dtype.kind == "f":
            assert ((a.view(np.uint64) == b.view(np.uint64)) | (np.isnan(a) & np.isnan(b))).all(), col
        else:
            assert (a == b).all(), col


def test_a_verdict_on_the_opening_force(chute_run, tmp_path):
    _, df = chute_run
    lim = {
        "requirement": {"coverage": 0.95, "confidence": 0.90},
        "limits": {"opening_force_n": {"max": 1e6}, "turns_fill_r": {"max": 1.0}},
    }
    t = rm.verify(df, lim)
    assert set(t.verdict) == {"PASS"} and list(t.unit) == ["N", "turns", ""] and t.iloc[-1].side == "joint"
    assert t.iloc[0].tolerance_bound == np.sort(df.opening_force_n)[rm.stats.tolerance_rank(96, 0.95, 0.90) - 1]


def test_a_vehicle_without_parachute_has_no_parachute_parameters():
    spec = DispersionSpec.default()
    assert not any(k.startswith("parachute_") for k in spec.to_dict())
    with pytest.raises(
        InvalidParameterError, match=r"dispersions.parachute_cx: the vehicle has no \[parachute\] section"
    ):
        DispersionSpec({"parachute_cx": {"dist": "fixed", "value": 1.2}}, vehicle=rm.Vehicle.paper())
    v = rm.Vehicle.paper().replace(parachute=CHUTE)
    text = default_toml(v)
    assert "# parachute_cds_m2: drag area C_D S" in text and "not dispersed by default" in text
    assert DispersionSpec.default(v).to_dict()["parachute_cx"] == {"dist": "fixed", "value": 1.5}
    with pytest.raises(InvalidParameterError, match="until"):
        rm.run_dispersions(until="opening_force_n:p99/90 rel 0.05", max_n=10, progress=False)


def test_bad_parachute_values_are_refused_with_key_and_range(tmp_path):
    with pytest.raises(InvalidParameterError) as e:
        rm.Vehicle.paper().replace(parachute={**CHUTE, "x1": 0.0})
    assert e.value.field == "parachute.x1" and "[0.01, 1]" in e.value.allowed
    text = (EXAMPLES / "paper_with_parachute.toml").read_text().replace("cx = 1.05", "cx = 5.0")
    f = tmp_path / "v.toml"
    f.write_text(text)
    p = subprocess.run(
        [sys.executable, "-m", "reentry_mc.cli", "nominal", "--vehicle", str(f)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert (
        p.returncode == 2
        and p.stderr.strip()
        == f"reentry-mc: error: {f}: invalid parachute.cx: 5 (allowed: a finite number in [0.5, 3])"
    )
    f.write_text(text.replace("cx = 5.0", "c_x = 1.0"))
    p = subprocess.run(
        [sys.executable, "-m", "reentry_mc.cli", "nominal", "--vehicle", str(f)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    line = next(i for i, x in enumerate(text.splitlines(), 1) if x.startswith("cx = "))
    assert p.returncode == 2 and f"{f}: parachute.c_x (line {line}): unknown field `c_x`" in p.stderr, p.stderr


def test_the_example_numbers_are_the_ones_the_docs_derive():
    c = rm.Vehicle.from_toml(EXAMPLES / "paper_with_parachute.toml").parachute
    assert c["cds_m2"] == pytest.approx(0.60 * math.pi / 4 * c["d0_m"] ** 2, abs=1e-3)
