"""docs/own_payload.md, run as written (issue 10): the walkthrough from an empty folder to a
report for a payload that is not the paper's.

The page's fenced blocks are read in order: ``bash`` blocks are run (in one shell, in an
empty folder, with this Python's ``reentry-mc`` first on the PATH), a ``toml`` or ``csv``
block with ``file=NAME`` is the file the reader writes at that point, a ``text`` block is
output the preceding command prints (each of its lines must appear in what the block printed)
and the ``python`` block is run after them. The files the page has the reader write must be
the example's (``examples/slim_payload/``), so the page, the example and the code cannot drift
apart.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "own_payload.md"
EXAMPLE = ROOT / "examples" / "slim_payload"
FENCE = re.compile(r"^```(\w+)([^\n]*)\n(.*?)^```\s*$", re.S | re.M)
MARK = "@@@ block {} @@@"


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


def test_the_walkthrough_runs_as_written(tmp_path):
    script = ["set -euo pipefail"]
    expected: list[tuple[int, str]] = []
    python_blocks = []
    n = 0
    for kind, attrs, body in blocks():
        if kind == "bash":
            n += 1
            script += [f"echo '{MARK.format(n)}'", body]
        elif "file" in attrs:
            script += [f"cat > {attrs['file']} <<'REENTRY_MC_EOF'", body.rstrip("\n"), "REENTRY_MC_EOF"]
        elif kind == "text":
            expected.append((n, body))
        elif kind == "python":
            python_blocks.append(body)
    assert n >= 5 and len(python_blocks) == 1
    env = dict(
        os.environ, PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", ""), MPLBACKEND="Agg"
    )
    p = subprocess.run(
        ["bash", "-c", "\n".join(script)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600
    )
    assert p.returncode == 0, f"the walkthrough failed:\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}"
    parts = re.split(r"^@@@ block (\d+) @@@$", p.stdout, flags=re.M)
    printed = {int(parts[i]): parts[i + 1] for i in range(1, len(parts), 2)}
    for k, text in expected:
        lines = printed[k].splitlines()
        for line in text.splitlines():
            assert line.rstrip() in [x.rstrip() for x in lines], (
                f"block {k}: {line!r} is not in what it printed:\n{printed[k]}"
            )
    folder = tmp_path / "my_payload"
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
    ):
        assert (folder / name).is_file(), name
    assert "slim payload" in (folder / "report.html").read_text(encoding="utf-8")
    # the own-data run: the trigger in the metadata, the trajectory dispersions held at nominal
    import reentry_mc as rm

    own = rm.read_results(folder / "runs_own.parquet")
    assert own.attrs["deployment"] == {"trigger": "mach", "mach": 0.8, "delay_s": 1.0}
    assert (own.mass_scale == 1.0).all() and (own.status == "ok").all()
    assert own.attrs["vehicle"]["coefficients"]["mach_outside"] == "clamp"
    assert ((own.mach_deploy - 0.8).abs() < 1e-9).all() and (
        own.t_line_stretch_s - own.t_deploy_s - 1.0
    ).abs().max() < 1e-9
    # the Python block, from the folder that holds my_payload/
    p = subprocess.run(
        [sys.executable, "-c", python_blocks[0]], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600
    )
    assert p.returncode == 0, p.stderr
    assert "vehicle 'slim payload (0.438 m class)': valid" in p.stdout
    assert (folder / "report_py.html").is_file()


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
