"""The coupled 6-DOF model (docs/six_dof.md) through the API and the command line.

The verification ladder's steps that run here (the Rust tests hold step 1, the torque-free
exact solution, and the model's own checks: trigger, lattice convergence, Galilean wind):

- step 2: with the velocity direction fixed on the point-mass flight and the moments in the
  paper's frame, the 6-DOF attitude equations give the 7-state model's deployment rates
  within 0.01 deg/s, on the nominal case and on 100 dispersed samples;
- step 3 (sanity, the 500-sample study is scripts/six_dof_comparison.py): the coupled model
  deploys every sample at the switch altitude, and its deployment state stays close to the
  7-state one;
- step 4: the tumbling c.g. reaches deployment with status ok in the 6-DOF model.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import reentry_mc as rm
from reentry_mc.errors import InvalidParameterError

RATES = ("p_deploy_dps", "q_deploy_dps", "r_deploy_dps")
SWITCH_ALTITUDE_M = 4572.0  # 15 kft, the paper's pressure switch (standard pressure there)


def test_step2_the_6dof_equations_in_the_papers_axes_reproduce_the_7_state_model():
    a = rm.run_nominal().deployment
    b = rm.run_nominal(model="6dof-fixed-paper").deployment
    assert a["status"] == b["status"] == "ok"
    for k in RATES:
        assert abs(a[k] - b[k]) < 0.01, (k, a[k], b[k])
    f7 = rm.run_dispersions(n=100, seed=5, progress=False)
    f6 = rm.run_dispersions(n=100, seed=5, progress=False, model="6dof-fixed-paper")
    ok = (f7.status == "ok") & (f6.status == "ok")
    assert ok.sum() >= 95, f7.status.value_counts()
    for k in RATES:
        d = (f7[k] - f6[k])[ok].abs().max()
        assert d < 0.01, (k, d)
    assert (f7.t_deploy_s - f6.t_deploy_s)[ok].abs().max() == 0.0  # the same stop time: the trajectory's


def test_step2_the_papers_q_is_its_frame_roll_seen_on_the_flat_spin():
    # In the plane-of-alpha axes the flat spin has no q; the 7-state model's q at deployment
    # is r sin(phi) of its non-rolling frame's Euler roll phi (docs/six_dof.md).
    a = rm.run_nominal().deployment
    b = rm.run_nominal(model="6dof-fixed").deployment
    assert abs(a["q_deploy_dps"] - a["r_deploy_dps"] * math.sin(math.radians(a["phi_deploy_deg"]))) < 0.01
    assert abs(b["q_deploy_dps"]) < 0.01 < abs(a["q_deploy_dps"])
    assert abs(a["r_deploy_dps"] - b["r_deploy_dps"]) < 0.01


def test_step3_coupled_model_sanity_on_dispersed_samples():
    f7 = rm.run_dispersions(n=24, seed=2, progress=False)
    f6 = rm.run_dispersions(n=24, seed=2, progress=False, model="6dof")
    assert (f6.status == "ok").all(), f6.status_detail[f6.status != "ok"].tolist()
    np.testing.assert_allclose(f6.altitude_deploy_m, SWITCH_ALTITUDE_M, atol=1e-3)
    ok = f7.status == "ok"
    # the coupling moves the deployment by a fraction of a second and the flat spin by a few deg/s at most
    assert (f6.t_deploy_s - f7.t_deploy_s)[ok].abs().max() < 3.0
    assert (f6.r_deploy_dps.abs() - f7.r_deploy_dps.abs())[ok].abs().max() < 5.0
    assert np.isnan(f6.psi_deploy_deg).all() and np.isfinite(f6.phi_deploy_deg).all()
    assert f6.attrs["model"] == "6dof" and f6.attrs["nominal"]["summary"]["model"] == "6dof"


def test_step4_tumbling_cg_reaches_deployment_in_the_6dof_model():
    seven = rm.run_nominal(cg_dx_m=0.204).deployment
    assert seven["status"] == "euler_singularity"
    res = rm.run_nominal(model="6dof", cg_dx_m=0.204)
    assert res.deployment["status"] == "ok", res.deployment["status_detail"]
    assert res.summary["alpha_dev_peak_deg"] > 20.0  # unstable broadside: it leaves 90 deg
    assert math.isfinite(res.summary["r_peak_dps"]) and math.isfinite(res.deployment["omega_deploy_dps"])


def test_winds_are_stored_refused_by_the_7_state_model_and_turn_the_relative_wind(tmp_path):
    csv = tmp_path / "w.csv"
    csv.write_text("# test\naltitude_m,wind_east_m_s,wind_north_m_s\n0,0,20\n15000,0,20\n20000,0,0\n")
    with pytest.raises(InvalidParameterError, match="only the 6-DOF model has wind"):
        rm.run_nominal(wind=csv)
    with pytest.raises(InvalidParameterError, match="invalid wind_scale: dispersed"):
        rm.run_dispersions(n=2, progress=False, dispersions={"wind_scale": {"dist": "uniform", "low": 0, "high": 1}})
    calm = rm.run_nominal(model="6dof").deployment
    windy = rm.run_nominal(model="6dof", wind=csv).deployment
    assert windy["status"] == "ok"
    # after 70 s in the uniform 20 m/s layer the vehicle drifts with the air (horizontal time
    # constant about V/g = 13 s): the air-relative speed is the calm one, not hypot(V, 20) = V + 1.5,
    # and the body, which follows the relative wind, is broadside as in calm air
    assert abs(windy["speed_deploy_m_s"] - calm["speed_deploy_m_s"]) < 0.3, (
        windy["speed_deploy_m_s"],
        calm["speed_deploy_m_s"],
    )
    assert abs(windy["alpha_deploy_deg"] - 90.0) < 1.0
    out = tmp_path / "r.parquet"
    rm.run_dispersions(n=3, progress=False, model="6dof", wind=csv, out=out, return_frame=False)
    md = rm.read_metadata(out)
    assert (
        md["model"] == "6dof" and md["wind"]["wind_north_m_s"] == [20.0, 20.0, 0.0] and md["wind"]["source"] == str(csv)
    )
    html = tmp_path / "r.html"
    rm.report.build_report(out, html)
    text = html.read_text()
    assert "<th scope='row'>model</th><td style='text-align:left'>6dof</td>" in text and str(csv) in text
    # the stored profile reproduces the run without the file
    again = rm.run_dispersions(n=3, progress=False, model="6dof", wind=rm.WindProfile.from_dict(md["wind"]))
    np.testing.assert_array_equal(again.r_deploy_dps.to_numpy(), rm.read_results(out).r_deploy_dps.to_numpy())
    with pytest.raises(InvalidParameterError, match="invalid wind.altitude_m"):
        rm.WindProfile((0.0, 0.0), (1.0, 1.0), (0.0, 0.0))
    with pytest.raises(InvalidParameterError, match="invalid model: 'x'"):
        rm.run_nominal(model="x")


def test_6dof_rows_do_not_depend_on_threads_or_chunks():
    a = rm.run_dispersions(n=6, seed=4, progress=False, model="6dof", threads=1, chunk_size=6)
    b = rm.run_dispersions(n=6, seed=4, progress=False, model="6dof", threads=2, chunk_size=2)
    for k in ("t_deploy_s", "p_deploy_dps", "q_deploy_dps", "r_deploy_dps", "alpha_deploy_deg", "r_peak_dps"):
        np.testing.assert_array_equal(a[k].to_numpy(), b[k].to_numpy(), err_msg=k)


def test_the_7_state_model_needs_iz_equal_to_iy():
    v = rm.Vehicle.paper().replace(mass={"iz_kg_m2": 900.0})
    with pytest.raises(
        InvalidParameterError, match=r"invalid mass.iz_kg_m2: 900 \(allowed: equal to mass.iy_kg_m2 = 868"
    ):
        rm.run_nominal(v)
    assert rm.run_nominal(v, model="6dof").deployment["status"] == "ok"


def test_cli_nominal_and_run_with_the_6dof_model(tmp_path):
    from reentry_mc.cli import main

    csv = tmp_path / "w.csv"
    csv.write_text("altitude_m,wind_east_m_s,wind_north_m_s\n0,5,0\n")
    assert main(["nominal", "--model", "6dof", "--wind", str(csv)]) == 0
    out = tmp_path / "r.parquet"
    assert main(["run", "-n", "4", "-o", str(out), "--model", "6dof", "--wind", str(csv), "-q"]) == 0
    assert json.loads(json.dumps(rm.read_metadata(out)["model"])) == "6dof"
    assert main(["nominal", "--wind", str(csv)]) == 2  # the 7-state model has no wind
    assert (
        main(
            [
                "run",
                "-n",
                "2",
                "-o",
                str(tmp_path / "x.parquet"),
                "--model",
                "6dof",
                "--wind",
                str(tmp_path / "missing.csv"),
                "-q",
            ]
        )
        == 2
    )
