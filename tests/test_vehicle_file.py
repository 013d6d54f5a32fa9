"""The vehicle file's reference, template and check.

- ``docs/vehicle_file.md`` equals what ``scripts/make_vehicle_doc.py`` generates from the
  schema the code defines, and its tables name exactly the keys the parser accepts (a key in
  the code but not in the page, or the reverse, fails);
- ``Vehicle.template()`` / ``reentry-mc vehicle --template`` is a commented file that parses
  to a valid vehicle and mentions every key;
- ``Vehicle.check()`` / ``reentry-mc vehicle check`` gives the derived data, checked against
  closed forms of the geometry and mass properties, and the warnings a designer must see.
"""

from __future__ import annotations

import importlib.util
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

import reentry_mc as rm
from reentry_mc import _core

ROOT = Path(__file__).resolve().parent.parent
MODULE = [sys.executable, "-m", "reentry_mc.cli"]


def _doc_script():
    spec = importlib.util.spec_from_file_location("make_vehicle_doc", ROOT / "scripts" / "make_vehicle_doc.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def schema_keys() -> set[str]:
    s = _core.vehicle_schema()
    return {k["key"] for k in s["keys"]} | {k["key"] for sk in s["segment_kinds"] for k in sk["keys"]}


def test_the_committed_page_is_the_generated_one():
    mod = _doc_script()
    text = (ROOT / "docs" / "vehicle_file.md").read_text(encoding="utf-8")
    assert text == mod.expected_page(text), (
        "docs/vehicle_file.md is out of date: run python scripts/make_vehicle_doc.py"
    )


def test_the_pages_tables_name_exactly_the_keys_of_the_code():
    text = (ROOT / "docs" / "vehicle_file.md").read_text(encoding="utf-8")
    documented: set[str] = set()
    section = None
    for line in text.splitlines():
        m = re.match(r"### (?:`\[(\w+)\]`|Top level)", line)
        if m:
            section = m.group(1) or ""
        m = re.match(r"\| `(\w+)` \| (number|string|boolean|band|table|segments) \|", line)
        if m and section is not None:
            documented.add(f"{section}.{m.group(1)}" if section else m.group(1))
        m = re.match(r"\| `(spherical_cap|cone|frustum|cylinder)` \| (.*?) \|", line)
        if m:
            documented |= {f"segments.{m.group(1)}.{k}" for k in re.findall(r"`(\w+)` \(", m.group(2))}
    code = schema_keys()
    assert documented - code == set(), f"documented but not in the code: {sorted(documented - code)}"
    assert code - documented == set(), f"in the code but not documented: {sorted(code - documented)}"


def test_the_pages_example_vehicles_and_tables_parse():
    text = (ROOT / "docs" / "vehicle_file.md").read_text(encoding="utf-8")
    paper = rm.Vehicle.paper().config
    blocks = re.findall(r"```toml\n(.*?)```", text, flags=re.S)
    segments = [b for b in blocks if b.startswith("segments")]
    tables = [b for b in blocks if b.startswith("side_force_table") and "source" not in b]
    assert len(segments) == 2 and len(tables) == 1
    for b in segments:
        seg = _toml(b)["segments"]
        # the slim payload's mass properties: the paper vehicle's inertias do not fit a 0.438 m body
        slim_mass = rm.Vehicle.from_toml(ROOT / "examples" / "slim_payload" / "vehicle.toml").config["mass"]
        rm.Vehicle(dict(paper, mass=slim_mass, geometry={"segments": seg}, cg={"dy_m": 0.0, "dz_m": 0.002}))
    slim = rm.Vehicle.from_toml(ROOT / "examples" / "slim_payload" / "vehicle.toml").config["geometry"]["segments"]
    assert _toml(segments[1])["segments"] == slim, "the page's blunted nose is the slim payload's"
    for line in tables[0].splitlines():
        if "file =" in line:
            continue
        cfg = rm.Vehicle.paper().config
        cfg["aero"]["side_force_table"] = _toml(line.split("#")[0])["side_force_table"]
        rm.Vehicle(cfg)


def _toml(text: str) -> dict:
    try:
        import tomllib
    except ImportError:  # Python 3.10
        import tomli as tomllib
    return tomllib.loads(text)


def test_the_template_parses_to_a_valid_vehicle_and_mentions_every_key():
    text = rm.Vehicle.template()
    v = rm.Vehicle.from_toml_text(text)
    want = rm.Vehicle.paper().config
    want["name"] = "my payload"
    # every section of the paper vehicle, its steps included
    assert want["integration"] == {"dt_s": 0.08, "trajectory_dt_s": 0.4, "descent_long_step_below_r_dps": 100.0}
    assert v.config == want
    assert "\n[integration]\n" in text and "reentry-mc vehicle steps" in text
    for k in schema_keys():
        name = k.rsplit(".", 1)[-1]
        assert re.search(rf"(^|\W){name} = ", text, flags=re.M), f"the template does not show {k}"
    assert "# x_m = ..." in text  # optional, omitted: the trim point
    assert all(len(line) <= 120 for line in text.splitlines())


def test_the_template_flies_as_the_paper_vehicle():
    """The template says its values are the paper vehicle's: the same steps (0.08 s attitude,
    0.4 s trajectory nodes, not the engine's 0.05 / 0.2 s defaults) and the same nominal outcome."""
    t, p = rm.Vehicle.from_toml_text(rm.Vehicle.template()), rm.Vehicle.paper()
    assert t.core.default_steps() == p.core.default_steps() == (0.08, 0.4)
    a, b = rm.run_nominal(t).deployment, rm.run_nominal(p).deployment
    for k in ("t_deploy_s", "altitude_deploy_m", "p_deploy_dps", "q_deploy_dps", "r_deploy_dps"):
        assert a[k] == b[k], (k, a[k], b[k])


def test_cli_template_to_stdout_and_to_a_file_with_the_output_rules(tmp_path):
    p = subprocess.run(MODULE + ["vehicle", "--template"], capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 0 and p.stdout == rm.Vehicle.template(), p.stderr
    (tmp_path / "my.toml").write_text("keep me")
    p = subprocess.run(
        MODULE + ["vehicle", "--template", "-o", "my.toml"], capture_output=True, text=True, cwd=tmp_path
    )
    assert p.returncode == 2 and "my.toml exists; use --force to replace it" in p.stderr
    assert (tmp_path / "my.toml").read_text() == "keep me"
    p = subprocess.run(
        MODULE + ["vehicle", "--template", "-o", "my.toml", "--force"], capture_output=True, text=True, cwd=tmp_path
    )
    assert p.returncode == 0 and p.stdout == "wrote my.toml\n"
    assert rm.Vehicle.from_toml(tmp_path / "my.toml").name == "my payload"
    p = subprocess.run(MODULE + ["vehicle"], capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 2 and len(p.stderr.splitlines()) == 1 and "--template" in p.stderr


def test_check_of_the_paper_vehicle_against_closed_forms():
    c = rm.Vehicle.paper().check()
    d = c.derived
    # 1 m cone + 2.6 m cylinder of 1 m diameter, by hand
    area = math.pi / 4
    xp = (0.5 * (2 / 3) + 2.6 * (1 + 1.3)) / 3.1
    vol = area * (1 / 3 + 2.6)
    assert d["planform_area_m2"] == pytest.approx(3.1, rel=1e-12)
    assert d["x_cg_trim_m"] == pytest.approx(xp, rel=1e-12) and d["x_cg_m"] == pytest.approx(xp, rel=1e-12)
    assert d["fineness_ratio"] == pytest.approx(3.6, rel=1e-12)
    assert d["volume_m3"] == pytest.approx(vol, rel=1e-12)
    assert d["ix_over_iy"] == pytest.approx(115 / 868, rel=1e-12)
    assert d["ix_over_solid_cylinder"] == pytest.approx(115 / (915 / 8), rel=1e-12)
    assert d["iy_over_solid_cylinder"] == pytest.approx(868 / (915 * (3 * 0.25 + 3.6**2) / 12), rel=1e-12)
    assert d["radius_of_gyration_y_m"] == pytest.approx(math.sqrt(868 / 915), rel=1e-12)
    # at the trim point only the potential term has a slope at 90 deg:
    # dC_m/dalpha = k d/da[sin 2a cos(a/2)] = -sqrt(2) k, k = (Vol - A_b (l - x_m)) / (A d)
    k = (vol - area * (3.6 - xp)) / (area * 1.0)
    for r in c.at_90_deg:
        assert r["dcm_dalpha_per_deg"] == pytest.approx(-math.sqrt(2) * k * math.pi / 180, rel=1e-3)
        assert r["alpha_trim_deg"] == pytest.approx(90.0, abs=1e-6) and abs(r["cm_90"]) < 1e-12
    assert c.warnings == []


def _warnings(**sections) -> list[str]:
    return rm.Vehicle.paper().replace(**sections).check().warnings


def test_check_warns_of_what_a_designer_must_fix():
    # c.g. far forward: the potential term's slope changes sign, statically unstable at 90 deg
    w = _warnings(cg={"x_m": 0.6})
    assert any(x.startswith("statically unstable at alpha = 90 deg") for x in w), w
    # c.g. aft of the trim point: it trims away from 90 deg, and says at which angle
    w = _warnings(cg={"x_m": 2.3})
    x = next(x for x in w if "aft of the trim point" in x)
    assert re.search(r"trims at alpha = 1\d\d\.\d-1\d\d\.\d deg", x), x
    # Ix > Iy: unusual, a warning
    w = _warnings(mass={"ix_kg_m2": 220.0, "iy_kg_m2": 210.0})
    assert any("exceeds Iy" in x for x in w), w
    # impossible inertias are errors, with the bound: an Ix no mass inside the diameter can
    # have, m (d/2)^2 = 915 kg x (0.5 m)^2 = 228.75 kg m^2, and an Iy beyond any mass
    # distribution of this length about its c.g., m (x_cg (l - x_cg) + r^2)
    paper = rm.Vehicle.paper()
    with pytest.raises(rm.errors.InvalidParameterError, match=r"invalid mass\.ix_kg_m2: 229 kg m\^2 .*228\.75 kg m\^2"):
        paper.replace(mass={"ix_kg_m2": 229.0, "iy_kg_m2": 290.0})
    assert paper.replace(mass={"ix_kg_m2": 228.7, "iy_kg_m2": 290.0}).config["mass"]["ix_kg_m2"] == 228.7
    xp = paper.derived["x_cg_m"]
    limit = 915 * (xp * (3.6 - xp) + 0.25)
    with pytest.raises(rm.errors.InvalidParameterError, match=r"invalid mass\.iy_kg_m2: .*no mass inside it has more"):
        paper.replace(mass={"iy_kg_m2": 1.01 * limit})
    assert not any("the most any" in x for x in _warnings(mass={"iy_kg_m2": 0.99 * limit}))
    # a fineness outside the eta table
    w = _warnings(
        geometry={
            "segments": [{"kind": "cone", "length_m": 0.3, "diameter_m": 1.0}, {"kind": "cylinder", "length_m": 0.9}]
        },
        mass={"iy_kg_m2": 150.0},
    )
    assert any("outside the eta table's 1.46-39.24" in x for x in w), w


def test_cli_check_prints_the_derived_data_and_warnings(tmp_path):
    path = tmp_path / "aft.toml"
    rm.Vehicle.paper().replace(cg={"x_m": 2.3}).to_toml(path)
    p = subprocess.run(MODULE + ["vehicle", "check", str(path)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    out = p.stdout
    assert out.startswith(f"vehicle 'paper' ({path}): valid\n")
    assert "fineness l/d 3.6" in out and "planform: area 3.1 m^2" in out
    assert re.search(r"^warning: the c\.g\. \(x = 2\.3 m\) is 0\.2634 m aft of the trim point", out, flags=re.M), out
    bad = tmp_path / "bad.toml"
    bad.write_text(path.read_text().replace("mass_kg = 915.0", "mass_kg = -1.0"))
    p = subprocess.run(MODULE + ["vehicle", "check", str(bad)], capture_output=True, text=True)
    assert (
        p.returncode == 2
        and p.stderr.strip() == f"reentry-mc: error: {bad}: invalid mass.mass_kg: -1 (allowed: a finite number > 0)"
    )


def test_the_mass_accessor_reads_the_files_mass_without_a_copy():
    # the paper vehicle's file says mass_kg = 915.0; a file that says otherwise gives its own
    assert rm.Vehicle.paper().mass_kg == 915.0
    text = rm.Vehicle.template()
    assert "mass_kg = 915.0" in text
    assert rm.Vehicle.from_toml_text(text.replace("mass_kg = 915.0", "mass_kg = 1250.0")).mass_kg == 1250.0
