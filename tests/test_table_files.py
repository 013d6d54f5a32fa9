"""Tables from the user's CSV files: any table of the vehicle file can be
``{ file = "table.csv", x = "column", y = "column" }``, a path relative to the vehicle
file's folder.

- a verbatim copy of each built-in table's data file, given as a file, gives results
  identical bit for bit to the built-in table (rows of a Monte Carlo run, the nominal
  history, the coefficient tables);
- the values are kept inline with their source, so the vehicle's JSON (a results file's
  metadata) reruns without the CSV;
- every malformed kind of table file gives a one-line error, from the API and from the
  command line, that names the vehicle file, the table key, the CSV file, its line (and
  data row) and its column.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import reentry_mc as rm
from reentry_mc import _core
from reentry_mc.errors import TableError

DATA = Path(__file__).resolve().parent.parent / "crates" / "reentry_core" / "data"
BUILTIN = {b["name"]: b for b in _core.vehicle_schema()["builtin_tables"]}


def base_config(name: str) -> dict:
    """The vehicle whose results the built-in table `name` must reproduce: the paper's, with
    the table selected (and the roll device on, so that its table matters)."""
    c = rm.Vehicle.paper().config
    b = BUILTIN[name]
    section, key = b["key"].split(".")
    c[section][key] = name
    if key == "roll_device_table":
        c["aero"]["roll_device"] = True
    return c


def write_vehicle(folder: Path, config: dict) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "vehicle.toml"
    path.write_text(_toml(config))
    return path


def _toml(config: dict) -> str:
    import tomli_w

    return tomli_w.dumps(config)


def same_frame(a: pd.DataFrame, b: pd.DataFrame) -> None:
    assert list(a.columns) == list(b.columns)
    for c in a.columns:
        x, y = a[c].to_numpy(), b[c].to_numpy()
        if x.dtype.kind == "f":
            same = (x.view(np.uint64) == y.view(np.uint64)) | (np.isnan(x) & np.isnan(y))
            assert same.all(), f"column {c} differs in {int((~same).sum())} rows"
        else:
            assert (x.astype(str) == y.astype(str)).all(), f"column {c} differs"


def outcome(v: rm.Vehicle) -> tuple[pd.DataFrame, pd.DataFrame, dict[str, pd.DataFrame]]:
    runs = rm.run_dispersions(n=12, seed=5, vehicle=v, progress=False)
    return runs, rm.run_nominal(v).history, rm.aero.coefficient_tables(v)


_REFERENCE: dict[str, tuple] = {}


@pytest.mark.parametrize("name", sorted(BUILTIN))
def test_a_copy_of_each_builtin_table_as_a_file_gives_identical_results(tmp_path, name):
    b = BUILTIN[name]
    ref_cfg = base_config(name)
    key = b["key"].split(".")[1]
    ref_key = json.dumps(ref_cfg, sort_keys=True)
    if ref_key not in _REFERENCE:
        _REFERENCE[ref_key] = outcome(rm.Vehicle(ref_cfg))
    want = _REFERENCE[ref_key]

    folder = tmp_path / "my_payload"
    (folder / "tables").mkdir(parents=True)
    shutil.copyfile(DATA / b["file"], folder / "tables" / "copy.csv")  # the data file, byte for byte
    cfg = base_config(name)
    cfg["aero"][key] = {"file": "tables/copy.csv", "x": b["x_column"], "y": b["y_column"]}
    path = write_vehicle(folder, cfg)
    v = rm.Vehicle.from_toml(path)
    t = v.config["aero"][key]
    assert (
        set(t) == {"x", "y", "source"} and t["source"] == f"tables/copy.csv (columns {b['x_column']}, {b['y_column']})"
    )
    got = outcome(v)
    same_frame(got[0], want[0])
    same_frame(got[1], want[1])
    for k in want[2]:
        same_frame(got[2][k].reset_index(), want[2][k].reset_index())


def test_the_values_travel_inline_so_a_results_file_reruns_without_the_csv(tmp_path):
    folder = tmp_path / "payload"
    folder.mkdir()
    (folder / "cs.csv").write_text("# my side force, made up for the test\nre,cs\n1e5,0\n3e5,0.3\n2e6,0.3\n3e6,0\n")
    cfg = rm.Vehicle.paper().config
    cfg["aero"]["side_force_table"] = {"file": "cs.csv", "x": "re", "y": "cs"}
    v = rm.Vehicle.from_toml(write_vehicle(folder, cfg))
    assert v.config["aero"]["side_force_table"] == {
        "x": [1e5, 3e5, 2e6, 3e6],
        "y": [0.0, 0.3, 0.3, 0.0],
        "source": "cs.csv (columns re, cs)",
    }
    out = tmp_path / "runs.parquet"
    df = rm.run_dispersions(n=8, seed=2, vehicle=v, out=out, progress=False)
    shutil.rmtree(folder)
    meta = rm.read_metadata(out)
    again = rm.run_dispersions(n=8, seed=2, vehicle=rm.Vehicle(meta["vehicle"]), progress=False)
    same_frame(again, df)
    # the file's table changes the flat spin: it is really read
    paper = rm.run_nominal().deployment["r_deploy_dps"]
    assert abs(rm.run_nominal(v).deployment["r_deploy_dps"] - paper) > 1.0


def test_a_table_file_is_read_from_the_vehicle_files_folder_not_the_working_directory(tmp_path):
    folder = tmp_path / "a" / "b"
    folder.mkdir(parents=True)
    shutil.copyfile(DATA / "fairing_cl_vs_roll.csv", folder / "fairing.csv")
    cfg = rm.Vehicle.paper().config
    cfg["aero"]["fairing_table"] = {"file": "fairing.csv", "x": "phi_deg", "y": "cl"}
    path = write_vehicle(folder, cfg)
    p = subprocess.run(
        [sys.executable, "-m", "reentry_mc.cli", "vehicle", "check", str(path.relative_to(tmp_path))],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    assert "valid" in p.stdout
    # a vehicle built in memory reads a table file from the working directory; replace() from its file's folder
    (folder / "cs.csv").write_text(GOOD)
    v = rm.Vehicle.from_toml(path)
    v2 = v.replace(aero={"side_force_table": {"file": "cs.csv", "x": "re", "y": "cs"}})
    assert v2.config["aero"]["side_force_table"]["source"] == "cs.csv (columns re, cs)"


GOOD = "# a side-force table\nre,cs,note\n1e5,0.0,\n3e5,0.3,peak\n2e6,0.3,\n3e6,0.0,\n"

#: Every kind of bad table file: (name, CSV text or None for no file, columns, what the message must say).
MALFORMED = [
    ("missing_file", None, ("re", "cs"), [r"cs\.csv: no such file \(looked for .*cs\.csv\)"]),
    (
        "missing_column",
        "re,c_s\n1e5,0\n2e5,0.1\n",
        ("re", "cs"),
        [r"cs\.csv line 1: no column cs in the header \(its columns: re, c_s\)"],
    ),
    (
        "row_not_a_number",
        GOOD.replace("3e5,0.3,peak", "3e5,0.3x,peak"),
        ("re", "cs"),
        [r"cs\.csv line 4 \(data row 2\), column cs: '0\.3x' is not a number"],
    ),
    (
        "missing_value",
        GOOD.replace("2e6,0.3,", "2e6,,"),
        ("re", "cs"),
        [r"cs\.csv line 5 \(data row 3\), column cs: no value"],
    ),
    (
        # one rule for every row: exactly the header's fields, even when the missing one is a column not read
        "unused_field_missing",
        GOOD.replace("2e6,0.3,", "2e6,0.3"),
        ("re", "cs"),
        [r"cs\.csv line 5 \(data row 3\) has 2 fields but the header has 3 \(every row needs a value in every column"],
    ),
    (
        "short_row",
        GOOD.replace("2e6,0.3,", "2e6"),
        ("re", "cs"),
        [r"cs\.csv line 5 \(data row 3\) has 1 fields but the header has 3 \(every row needs a value in every column"],
    ),
    (
        "x_not_increasing",
        GOOD.replace("2e6,0.3,", "2e5,0.3,"),
        ("re", "cs"),
        [r"cs\.csv line 5 \(data row 3\), column re: 2e5 is not greater than 3e5 on line 4 \(x must increase strictly"],
    ),
    (
        "nan",
        GOOD.replace("3e5,0.3,peak", "3e5,nan,peak"),
        ("re", "cs"),
        [r"cs\.csv line 4 \(data row 2\), column cs: nan is not a finite number"],
    ),
    (
        "too_few_rows",
        "re,cs\n1e5,0.0\n",
        ("re", "cs"),
        [r"cs\.csv: 1 data row\(s\) after the header on line 1; a table needs at least 2"],
    ),
    (
        "thousands_separator",
        "re,cs\n1e5,0.0\n1,000,000,0.2\n",
        ("re", "cs"),
        [r"cs\.csv line 3 \(data row 2\) has 4 fields but the header has 2"],
    ),
    ("empty", "# nothing but a comment\n", ("re", "cs"), [r"cs\.csv: no header line"]),
]


def malformed_vehicle(folder: Path, text: str | None, columns: tuple[str, str]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    if text is not None:
        (folder / "cs.csv").write_text(text)
    cfg = rm.Vehicle.paper().config
    cfg["aero"]["side_force_table"] = {"file": "cs.csv", "x": columns[0], "y": columns[1]}
    return write_vehicle(folder, cfg)


@pytest.mark.parametrize("kind, text, columns, needles", MALFORMED, ids=[m[0] for m in MALFORMED])
def test_each_malformed_table_file_is_a_table_error_naming_file_row_and_column(tmp_path, kind, text, columns, needles):
    import re

    path = malformed_vehicle(tmp_path, text, columns)
    with pytest.raises(TableError) as e:
        rm.Vehicle.from_toml(path)
    msg = str(e.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: bad table aero.side_force_table: "), msg
    assert e.value.table == "aero.side_force_table"
    for n in needles:
        assert re.search(n, msg), f"{n!r} not in {msg!r}"


def test_each_malformed_table_file_is_one_line_from_the_command_line(tmp_path, capsys):
    """Every kind through the command line's main() in this process (its error path is the
    one of the installed command), and one through a real subprocess."""
    import re

    from reentry_mc.cli import main

    for kind, text, columns, needles in MALFORMED:
        path = malformed_vehicle(tmp_path / kind, text, columns)
        assert main(["vehicle", "check", str(path)]) == 2, kind
        out, err = capsys.readouterr()
        lines = err.splitlines()
        assert out == "" and len(lines) == 1 and "Traceback" not in err, (kind, err)
        assert lines[0].startswith(f"reentry-mc: error: {path}: bad table aero.side_force_table: "), lines[0]
        for n in needles:
            assert re.search(n, lines[0]), (kind, n, lines[0])
    path = tmp_path / "nan" / "vehicle.toml"
    p = subprocess.run(
        [sys.executable, "-m", "reentry_mc.cli", "nominal", "--vehicle", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.splitlines() == [
        f"reentry-mc: error: {path}: bad table aero.side_force_table: cs.csv line 4 (data row 2), column cs: nan is not a finite number"
    ]


def test_an_angle_table_file_must_say_degrees_and_a_bad_table_form_names_the_key_and_line(tmp_path):
    folder = tmp_path / "v"
    folder.mkdir()
    (folder / "f.csv").write_text("phi_rad,cl\n0,0\n3.14,0\n")
    cfg = rm.Vehicle.paper().config
    cfg["aero"]["fairing_table"] = {"file": "f.csv", "x": "phi_rad", "y": "cl"}
    with pytest.raises(
        TableError,
        match=r"f\.csv, column phi_rad: the x of this table is the body roll angle phi_b, 0-360 deg; name its column with that unit, ending in _deg \(e\.g\. phi_deg\)",
    ):
        rm.Vehicle.from_toml(write_vehicle(folder, cfg))
    # a file table with inline numbers is refused by the parser, naming the key and its line
    text = (folder / "vehicle.toml").read_text().replace('x = "phi_rad"', "x = [0.0, 1.0]")
    (folder / "vehicle.toml").write_text(text)
    with pytest.raises(rm.ConfigError) as e:
        rm.Vehicle.from_toml(folder / "vehicle.toml")
    assert e.value.key == "aero.fairing_table" and isinstance(e.value.line, int)
    assert "x and y name the file's columns" in str(e.value)
