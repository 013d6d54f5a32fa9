"""A vehicle's own integration steps (its ``[integration]`` section) and the step study that
checks them (``rm.study_steps``, ``reentry-mc vehicle steps``; docs/convergence.md, "A
vehicle's steps").

The step that converges the deployment rates scales with the vehicle's fastest rates: the
slim payload's flat spin reaches 930 deg/s against the paper vehicle's ~130 deg/s, and at the
engine's default 0.05 s its deployment q is off by ~0.9 deg/s (docs/convergence.md). The
reference of a study shares none of the default scheme's shortcuts (legacy scheme, both
steps / 4), so a study can fail; the slim payload at 0.05 s shows that it does.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import reentry_mc as rm
from reentry_mc import engine

ROOT = Path(__file__).resolve().parents[1]
SLIM = ROOT / "examples" / "slim_payload" / "vehicle.toml"


@pytest.fixture(scope="module")
def slim():
    return rm.Vehicle.from_toml(SLIM)


def test_the_vehicles_steps_are_the_defaults_of_the_scheduled_scheme_only(slim):
    paper = rm.Vehicle.paper()
    assert paper.core.default_steps() == (0.08, 0.4)
    assert slim.core.default_steps() == (0.00625, 0.1)
    # the legacy scheme keeps reentry-mc 0.1.0's defaults whatever the vehicle says
    assert slim.core.default_steps("legacy") == (engine.DEFAULT_DT_S, engine.DEFAULT_TRAJECTORY_DT_S)
    # a vehicle that names no steps runs on the engine's
    bare = rm.Vehicle.paper().config
    del bare["integration"]
    assert rm.Vehicle(bare).core.default_steps() == (engine.DEFAULT_DT_S, engine.DEFAULT_TRAJECTORY_DT_S)


def test_a_run_uses_the_vehicles_steps_and_records_them(slim, tmp_path):
    df = rm.run_dispersions(n=4, seed=3, vehicle=slim, progress=False, out=tmp_path / "r.parquet")
    meta = rm.read_metadata(tmp_path / "r.parquet")
    assert (meta["dt_s"], meta["trajectory_dt_s"]) == (0.00625, 0.1)
    # the same rows as the steps given explicitly, and other rows than the engine's default step
    same = rm.run_dispersions(n=4, seed=3, vehicle=slim, progress=False, dt_s=0.00625, trajectory_dt_s=0.1)
    other = rm.run_dispersions(n=4, seed=3, vehicle=slim, progress=False, dt_s=engine.DEFAULT_DT_S)
    assert df.r_deploy_dps.tolist() == same.r_deploy_dps.tolist()
    assert df.q_deploy_dps.tolist() != other.q_deploy_dps.tolist()
    assert rm.run_nominal(slim).summary["dt_s"] == 0.00625


def test_a_step_outside_its_range_is_refused_naming_the_key(tmp_path):
    text = SLIM.read_text(encoding="utf-8").replace("dt_s = 0.00625", "dt_s = 2.0")
    (tmp_path / "v.toml").write_text(text, encoding="utf-8")
    (tmp_path / "ca0_vs_mach.csv").write_bytes((SLIM.parent / "ca0_vs_mach.csv").read_bytes())
    with pytest.raises(
        rm.InvalidParameterError, match=r"integration\.dt_s: 2 s \(allowed: a finite number in \[0\.00001, 1\] s\)"
    ):
        rm.Vehicle.from_toml(tmp_path / "v.toml")
    p = _cli("vehicle", "check", str(tmp_path / "v.toml"))
    assert p.returncode == 2 and "integration.dt_s" in p.stderr and "[0.00001, 1] s" in p.stderr, p.stderr


def test_the_slim_payloads_steps_pass_its_study(slim):
    # seed 12: the first 50 of docs/convergence.md's 500 samples (worst q there 8.6e-3 deg/s)
    st = rm.study_steps(slim, n=50, seed=12)
    assert st.passed, st.text()
    assert max(st.max_difference[c] for c in ("p_deploy_dps", "q_deploy_dps", "r_deploy_dps")) < 0.01
    assert "PASS" in st.text()


def test_the_study_fails_the_engines_default_step_on_the_slim_payload(slim):
    st = rm.study_steps(slim, n=50, seed=12, dt_s=engine.DEFAULT_DT_S, trajectory_dt_s=engine.DEFAULT_TRAJECTORY_DT_S)
    assert not st.passed
    assert st.max_difference["q_deploy_dps"] > 0.1  # ~0.9 deg/s over 200 samples (docs/convergence.md)
    assert (
        st.text()
        .rstrip()
        .endswith(
            "FAIL: halve dt_s in the vehicle's [integration] (or with --dt / --trajectory-dt) and run the study again"
        )
    )


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "reentry_mc.cli", *args], capture_output=True, text=True, cwd=ROOT)


def test_the_command_line_study_exit_codes():
    p = _cli("vehicle", "steps", str(SLIM), "-n", "1", "--tolerance", "1e9", "--time-tolerance", "1e9")
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith(f"vehicle 'slim payload (0.438 m class)' ({SLIM}), model 7state: steps dt 0.00625 s"), (
        p.stdout
    )
    p = _cli("vehicle", "steps", "-n", "16")
    assert p.returncode == 0, p.stderr
    assert p.stdout.splitlines()[0].startswith("vehicle 'paper', model 7state: steps dt 0.08 s, trajectory nodes 0.4 s")
    assert p.stdout.rstrip().endswith("PASS: the steps are converged for these samples")
    # a tolerance no step meets: exit 3 (FAIL)
    p = _cli("vehicle", "steps", "-n", "4", "--tolerance", "1e-9")
    assert p.returncode == 3, p.stdout + p.stderr
    p = _cli("vehicle", "steps", "-n", "0")
    assert p.returncode == 2
    assert p.stderr.strip() == "reentry-mc: error: invalid -n: 0 (allowed: an integer >= 1 and <= 1 000 000 000)"


def test_bad_study_inputs_name_the_argument():
    with pytest.raises(rm.InvalidParameterError, match="invalid model"):
        rm.study_steps(n=2, model="5dof")
    with pytest.raises(
        rm.InvalidParameterError, match=r"invalid tolerance_dps: 0 \(allowed: a positive number \(deg/s\)\)"
    ):
        rm.study_steps(n=2, tolerance_dps=0)
    with pytest.raises(rm.InvalidParameterError, match="invalid dt_s"):
        rm.study_steps(n=2, dt_s=5.0)
