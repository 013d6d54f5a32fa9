"""The same seed gives the same rows as before the layer restructuring (issue 9).

``tests/data/reference_v0.1.0_*.parquet`` were written by reentry-mc 0.1.0 before the
restructuring (``tests/data/README.md`` gives the commands). Each is rerun here from its
own metadata alone — vehicle, dispersion specification (format 1: the parameters it does
not name were at nominal), seed, n, steps — and every column the old file has is
compared with the new rows: numbers bit for bit (NaN where NaN), statuses equal.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import reentry_mc as rm
from reentry_mc.dispersions import DispersionSpec
from reentry_mc.results import LINE_STRETCH_COLUMNS

DATA = Path(__file__).resolve().parent / "data"


@pytest.mark.parametrize("name", ["reference_v0.1.0_default.parquet", "reference_v0.1.0_wild.parquet"])
def test_rows_equal_the_pre_restructuring_file(name):
    old = pd.read_parquet(DATA / name)
    meta = rm.read_metadata(DATA / name)
    assert meta["format"] == 1
    v = rm.Vehicle(meta["vehicle"])
    spec = DispersionSpec.from_metadata(meta, vehicle=v)
    # a 0.1.0 file names no scheme: it was written by the legacy one
    assert "scheme" not in meta
    new = rm.run_dispersions(
        n=meta["n"],
        seed=meta["seed"],
        vehicle=v,
        dispersions=spec,
        dt_s=meta["dt_s"],
        trajectory_dt_s=meta["trajectory_dt_s"],
        scheme="legacy",
        progress=False,
    )
    assert list(new["sample"]) == list(old["sample"])
    for c in old.columns:
        assert c in new.columns, f"column {c} of the old file is missing"
        a, b = old[c].to_numpy(), new[c].to_numpy()
        if a.dtype.kind == "f":
            same = (a.view(np.uint64) == b.astype(np.float64).view(np.uint64)) | (np.isnan(a) & np.isnan(b))
            assert same.all(), (
                f"{name}: column {c} differs in {int((~same).sum())} rows, e.g. sample {int(old['sample'][~same].iloc[0])}"
            )
        else:
            assert (a.astype(str) == b.astype(str)).all(), f"{name}: column {c} differs"
    # the statuses cover the failure paths, and a failed sample now says why
    if "wild" in name:
        assert set(new["status"]) == {"ok", "euler_singularity", "invalid_input"}
        bad = new[new.status == "invalid_input"]
        assert bad["status_detail"].str.contains("cs_scale").all()
        assert (new[new.status == "ok"]["status_detail"] == "").all()


def test_a_format_2_file_still_reads_and_reruns_to_the_same_rows():
    """A file written by the code before issue 11 (format 2, tests/data/README.md): the current
    reader accepts it (no parachute columns), and the current code gives the same rows."""
    path = DATA / "reference_format2_de36bc9.parquet"
    old = rm.read_results(path)
    meta = old.attrs
    assert meta["format"] == 2 and len(old) == meta["n"] == 60
    assert not any(c.startswith(("parachute_", "opening_force", "turns_fill")) for c in old.columns)
    v = rm.Vehicle(meta["vehicle"])
    # a file that names no scheme was written by the legacy scheme's numerics (issue 12)
    assert "scheme" not in meta and rm.engine.FILE_SCHEME_BEFORE_0_2 == "legacy"
    new = rm.run_dispersions(
        n=meta["n"],
        seed=meta["seed"],
        vehicle=v,
        dispersions=DispersionSpec.from_metadata(meta, vehicle=v),
        dt_s=meta["dt_s"],
        trajectory_dt_s=meta["trajectory_dt_s"],
        scheme=rm.engine.FILE_SCHEME_BEFORE_0_2,
        progress=False,
    )
    # the same columns in the same order, plus the inputs added since (the wind's, issue 13) and the
    # state at line stretch (issue 10)
    assert [c for c in new.columns if c in old.columns] == list(old.columns)
    assert [c for c in new.columns if c not in old.columns] == [
        "wind_scale",
        "wind_direction_deg",
    ] + LINE_STRETCH_COLUMNS
    for c in old.columns:
        a, b = old[c].to_numpy(), new[c].to_numpy()
        if a.dtype.kind == "f":
            assert ((a.view(np.uint64) == b.view(np.uint64)) | (np.isnan(a) & np.isnan(b))).all(), c
        else:
            assert (a.astype(str) == b.astype(str)).all(), c
