"""`reentry-mc aero` and `reentry-mc nominal` from the command line."""

import subprocess
import sys

import pytest

import reentry_mc as rm


def cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "reentry_mc.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=300
    )


def test_aero_prints_the_tables_and_writes_plots(tmp_path):
    r = cli("aero", "--plot", str(tmp_path / "figs"))
    assert r.returncode == 0, r.stderr
    for name in ("C_A", "C_N", "C_m", "x_cp_m", "C_mq"):
        assert f"\n{name} (rows: alpha deg" in r.stdout
        png = tmp_path / "figs" / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the printed C_N at alpha 90, M 2 equals the API's value
    line = next(ln for ln in r.stdout.split("\nC_N")[1].splitlines() if ln.startswith("90.0000"))
    cn = float(line.split()[5])  # columns: alpha, M=0.1, 0.5, 0.8, 1.2, 2
    assert cn == pytest.approx(rm.aero.static(None, 90.0, 2.0).cn[0], abs=1e-4)


def test_nominal_prints_the_deployment_state_and_plots(tmp_path):
    png = tmp_path / "n.png"
    r = cli("nominal", "--plot", str(png))
    assert r.returncode == 0, r.stderr
    d = rm.run_nominal().deployment
    assert f"r {d['r_deploy_dps']:.2f} deg/s" in r.stdout
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_bad_vehicle_file_is_one_line_error(tmp_path):
    p = tmp_path / "v.toml"
    p.write_text(rm.Vehicle.paper().to_toml().replace("mass_kg = 915.0", "mass_kg = -915.0"))
    r = cli("aero", "--vehicle", str(p))
    assert r.returncode != 0
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("reentry-mc: error:") and "mass.mass_kg" in lines[0]


def test_the_physical_side_force_example_gives_a_much_weaker_flat_spin():
    import pathlib

    path = pathlib.Path(__file__).parent.parent / "examples" / "paper_physical_side_force.toml"
    v = rm.Vehicle.from_toml(path)
    assert v.config["aero"]["side_force_table"] == "cylinder_cs_vs_re_smooth"
    phys = rm.run_nominal(v).deployment["r_deploy_dps"]
    paper = rm.run_nominal().deployment["r_deploy_dps"]
    # the narrow smooth-cylinder band reaches only the cone tip: far below the paper's 60 deg/s
    assert 0.0 < phys < 0.3 * paper
