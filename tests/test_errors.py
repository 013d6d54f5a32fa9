"""Errors a user can act on: one exception family, messages in the user's terms.

- each kind of core error arrives as its own Python class, all ``ReentryError`` (a
  ``ValueError``), with the attributes that name the field, key, line or table;
- the command line says the user's file and TOML key and line (never an internal JSON
  line and column), its own options (``--force``), plain words;
- an ``invalid_input`` sample says which input was out of range (``status_detail``);
- ``reentry-mc`` alone prints the help; every subcommand's help documents every option
  and ends with examples.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest

import reentry_mc as rm
from reentry_mc import _core
from reentry_mc.cli import build_parser
from reentry_mc.errors import ConfigError, InvalidParameterError, ReentryError, TableError

MODULE = [sys.executable, "-m", "reentry_mc.cli"]


def paper_config() -> dict:
    return rm.Vehicle.paper().config


def test_each_core_error_kind_has_its_class():
    c = paper_config()
    c["mass"]["mass_kg"] = -1.0
    with pytest.raises(InvalidParameterError) as e:
        rm.Vehicle(c)
    assert e.value.field == "mass.mass_kg" and e.value.value == "-1" and "> 0" in e.value.allowed
    c = paper_config()
    c["aero"]["side_force_table"] = {"x": [1.0, 1.0], "y": [0.0, 0.1]}
    with pytest.raises(TableError) as e:
        rm.Vehicle(c)
    assert "side_force_table" in e.value.table and "increasing" in e.value.reason
    text = rm.Vehicle.paper().to_toml().replace("mass_kg = 915.0", 'mass_kg = "heavy"')
    with pytest.raises(ConfigError) as e:
        _core.vehicle_toml_to_json(text)
    assert e.value.key == "mass.mass_kg" and isinstance(e.value.line, int)
    assert text.splitlines()[e.value.line - 1].strip().startswith("mass_kg")
    for cls in (InvalidParameterError, ConfigError, TableError):
        assert issubclass(cls, ReentryError) and issubclass(cls, ValueError)
    assert rm.ReentryError is ReentryError


def test_a_vehicle_file_error_names_the_file_key_and_line(tmp_path):
    f = tmp_path / "my.toml"
    f.write_text(rm.Vehicle.paper().to_toml().replace("mass_kg = 915.0", 'mass_kg = "heavy"'))
    p = subprocess.run(MODULE + ["nominal", "--vehicle", str(f)], capture_output=True, text=True)
    assert p.returncode == 2
    line = p.stderr.strip()
    assert (
        line.startswith(f"reentry-mc: error: {f}: mass.mass_kg (line ") and "column" not in line and "JSON" not in line
    )
    f.write_text(rm.Vehicle.paper().to_toml().replace("mass_kg = 915.0", "mass_kg = -915.0"))
    p = subprocess.run(MODULE + ["nominal", "--vehicle", str(f)], capture_output=True, text=True)
    assert p.returncode == 2 and f"{f}: invalid mass.mass_kg: -915" in p.stderr


def test_an_invalid_sample_says_which_input():
    res = rm.run_nominal(cs_scale=-0.5)
    assert res.deployment["status"] == "invalid_input"
    assert re.search(r"cs_scale.*-0\.5.*\[0, 10\]", res.deployment["status_detail"]), res.deployment["status_detail"]
    ok = rm.run_nominal()
    assert ok.deployment["status_detail"] == ""
    sing = rm.run_nominal(theta0_rad=np.radians(80.0), q0_rad_s=1.0)
    assert sing.deployment["status"] == "euler_singularity" and "t =" in sing.deployment["status_detail"]


def test_options_not_api_arguments_in_cli_messages(tmp_path):
    p = subprocess.run(
        MODULE + ["run", "-n", "4", "-o", "x.parquet", "--dt", "5"], cwd=tmp_path, capture_output=True, text=True
    )
    assert p.returncode == 2 and "invalid --dt: 5" in p.stderr and "dt_s" not in p.stderr
    p = subprocess.run(
        MODULE + ["run", "-n", "2", "-o", "x.parquet", "--chunk-size", "0"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert p.returncode == 2 and "invalid --chunk-size: 0" in p.stderr


def test_no_command_prints_the_help():
    p = subprocess.run(MODULE, capture_output=True, text=True)
    assert p.returncode == 0 and p.stderr == ""
    for cmd in ("run", "stats", "report", "nominal", "aero", "dispersions", "vehicle"):
        assert re.search(rf"^\s+{cmd}\s", p.stdout, flags=re.M), cmd


def _subparsers(parser=None, prefix=""):
    """Every subcommand by its full name ("run", "vehicle check", ...), nested ones included."""
    parser = parser or build_parser()
    out = {}
    for action in parser._actions:
        if action.__class__.__name__ == "_SubParsersAction":
            for name, sub in action.choices.items():
                out[prefix + name] = sub
                out.update(_subparsers(sub, prefix + name + " "))
    return out


def test_nested_subcommands_are_found():
    assert "vehicle check" in _subparsers()


@pytest.mark.parametrize("name", sorted(_subparsers()))
def test_each_subcommand_help_documents_every_option_and_ends_with_examples(name):
    sub = _subparsers()[name]
    text = sub.format_help()
    for a in sub._actions:
        for opt in a.option_strings:
            assert opt in text, (name, opt)
        if a.option_strings and a.dest != "help":
            assert a.help, f"{name} {a.option_strings}: no help text"
    tail = text.rstrip().splitlines()
    k = max(i for i, x in enumerate(tail) if x.startswith("examples:"))
    examples = tail[k + 1 :]
    assert 1 <= len(examples) <= 3 and all(x.strip().startswith("reentry-mc " + name) for x in examples), examples


def test_json_config_errors_name_the_key_not_a_json_position():
    c = paper_config()
    c["entry"]["speed_m_s"] = "fast"
    with pytest.raises(ConfigError) as e:
        _core.CoreVehicle(json.dumps(c))
    assert e.value.key == "entry.speed_m_s" and "column" not in str(e.value)
