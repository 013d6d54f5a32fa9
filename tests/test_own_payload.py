"""docs/own_payload.md, the walkthrough from an empty folder to a report for a payload that
is not the paper's.

tests/test_docs_examples.py runs the page's blocks in order and compares the outputs it
shows (scripts/doc_outputs.py); here: the files the page has the reader write are the
example's (``examples/slim_payload/``), the walkthrough leaves the files it names, and the
example's own-data vehicle reads its files. So the page, the example and the code cannot
drift apart.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "own_payload.md"
EXAMPLE = ROOT / "examples" / "slim_payload"
FENCE = re.compile(r"^```(\w+)([^\n]*)\n(.*?)^```\s*$", re.S | re.M)


def blocks() -> list[tuple[str, dict[str, str], str]]:
    out = []
    for m in FENCE.finditer(DOC.read_text(encoding="utf-8")):
        attrs = dict(a.split("=", 1) for a in m.group(2).split() if "=" in a)
        out.append((m.group(1), attrs, m.group(3)))
    return out


def test_the_files_the_page_writes_are_the_examples():
    written = {a["file"]: body for kind, a, body in blocks() if "file" in a}
    assert set(written) == {"vehicle.toml", "ca0_vs_mach.csv"}
    for name, body in written.items():
        assert body == (EXAMPLE / name).read_text(encoding="utf-8"), (
            f"docs/own_payload.md's {name} is not examples/slim_payload/{name}"
        )


def test_the_walkthrough_leaves_the_files_it_says(doc_page_run):
    """The page's commands, run in order by tests/test_docs_examples.py (its outputs compared
    there), leave the files the page names, and the own-data run is what section 7 says."""
    steps, root = doc_page_run(DOC)
    folder = root / "my_payload"
    for name in (
        "vehicle.toml",
        "ca0_vs_mach.csv",
        "nominal.png",
        "runs.parquet",
        "report.html",
        "trajectory.csv",
        "coefficients.csv",
        "own_data.toml",
        "runs_own.parquet",
        "runs_py.parquet",
        "report_py.html",
    ):
        assert (folder / name).is_file(), name
    assert "slim payload" in (folder / "report.html").read_text(encoding="utf-8")
    # the files the reader writes are the example's, byte for byte
    for name in ("vehicle.toml", "ca0_vs_mach.csv"):
        assert (folder / name).read_text(encoding="utf-8") == (EXAMPLE / name).read_text(encoding="utf-8")
    # the own-data run: the trigger in the metadata, the trajectory dispersions held at nominal
    import reentry_mc as rm

    own = rm.read_results(folder / "runs_own.parquet")
    assert own.attrs["deployment"] == {"trigger": "mach", "mach": 0.8, "delay_s": 1.0}
    assert (own.mass_scale == 1.0).all() and (own.status == "ok").all()
    assert own.attrs["vehicle"]["coefficients"]["mach_outside"] == "clamp"
    assert ((own.mach_deploy - 0.8).abs() < 1e-9).all() and (
        own.t_line_stretch_s - own.t_deploy_s - 1.0
    ).abs().max() < 1e-9


def test_the_example_with_its_own_data_reads_its_files():
    """examples/slim_payload/vehicle_own_data.toml: vehicle.toml plus the folder's coefficient table and
    trajectory file, which the model then uses (checked against the CSV files' own numbers)."""
    import json

    import numpy as np
    import pandas as pd

    import reentry_mc as rm

    own = rm.Vehicle.from_toml(EXAMPLE / "vehicle_own_data.toml")
    base = rm.Vehicle.from_toml(EXAMPLE / "vehicle.toml")
    # the same vehicle above the added sections (the copy cannot drift from vehicle.toml)
    a, b = json.loads(own.to_json()), json.loads(base.to_json())
    assert {k: v for k, v in a.items() if k not in ("coefficients", "trajectory")} == b
    # the static coefficients at a grid node are the table's numbers
    table = pd.read_csv(EXAMPLE / "coefficients.csv", comment="#")
    row = table[(table.alpha_deg == 45.0) & (table.mach == 0.6)].iloc[0]
    got = rm.aero.static(own, [45.0], [0.6]).iloc[0]
    for k in ("ca", "cn", "cm"):
        assert got[k] == row[k], k
    # the trajectory at the file's rows is the file's (its 1 s rows fall on the 0.2 s grid)
    traj = pd.read_csv(EXAMPLE / "trajectory.csv", comment="#")
    tr = rm.trajectory(own)
    k = np.searchsorted(tr["t_s"].to_numpy(), traj["t_s"].to_numpy()[:100] - 1e-9)
    np.testing.assert_allclose(tr["altitude_m"].to_numpy()[k], traj["altitude_m"].to_numpy()[:100], rtol=0, atol=1e-6)
    np.testing.assert_allclose(tr["speed_m_s"].to_numpy()[k], traj["speed_m_s"].to_numpy()[:100], rtol=0, atol=1e-9)
    # and the nominal case deploys at the pressure switch on that trajectory (the switch is found
    # in ln p between nodes, the altitude interpolated linearly: within a centimetre)
    nom = rm.run_nominal(own).deployment
    assert nom["status"] == "ok" and abs(nom["altitude_deploy_m"] - 4572.0) < 0.01
