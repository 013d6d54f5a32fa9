"""The same seed gives the same rows: files of this version bit for bit, older files within
a measured tolerance (tests/data/README.md says how each file was made).

- ``reference_v0.4.0_*.parquet`` were written by this version (``python
  scripts/make_reference_files.py``). Each is rerun from its metadata alone and every column
  must be the same, bit for bit (NaN where NaN, statuses and details equal). The core
  computes every elementary function itself (``reentry_core::math``, ``::sampling``), so
  this holds on any x86-64 machine, whatever its CPU features, C library or NumPy build
  (``tests/test_bit_determinism.py``).
- ``reference_v0.1.0_*.parquet`` and ``reference_format2_de36bc9.parquet`` were written by
  older versions, whose inverse CDFs were SciPy's ``ndtri`` and ``truncnorm.ppf`` and NumPy's
  ``exp``, ``sin`` and ``cos``, and whose core called the C library's ``sin``, ``exp``,
  ``pow``, ...: kernels that differ in the last bit from machine to machine, and from the
  core's own. They still read and rerun (the legacy scheme, from their metadata alone), the
  statuses are the same, and every number agrees within :data:`OLD_TOLERANCES`: the largest
  relative difference |a - b| / max(|a|, |b|) measured on this machine (in the comment),
  with margin. The inputs differ by a few ulp; the outputs by what the integration makes of
  that (the wild file's flat spins amplify it most).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import reentry_mc as rm
from reentry_mc.dispersions import DispersionSpec
from reentry_mc.results import INPUT_COLUMNS, LINE_STRETCH_COLUMNS

DATA = Path(__file__).resolve().parent / "data"
SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "make_reference_files.py"

#: File -> (tolerance of the inputs, of the outputs): the largest relative difference of a
#: rerun by this version. Measured on this project's development machine (AMD EPYC, glibc
#: 2.36, NumPy 2.4): inputs 2.1e-15 / 3.4e-15 / 7.0e-16, outputs 1.8e-11 (theta_deploy_deg)
#: / 2.6e-5 (theta_deploy_deg of a flat spin) / 4.1e-13.
OLD_TOLERANCES = {
    "reference_v0.1.0_default.parquet": (8e-15, 1e-10),
    "reference_v0.1.0_wild.parquet": (8e-15, 1e-4),
    "reference_format2_de36bc9.parquet": (8e-15, 2e-12),
}
NEW_FILES = (
    "reference_v0.4.0_default.parquet",
    "reference_v0.4.0_wild.parquet",
    "reference_v0.4.0_6dof.parquet",
    "reference_v0.4.0_sobol_legacy.parquet",
)


def _rerun(path: Path, scheme: str | None = None) -> pd.DataFrame:
    """The rows of the file's run, rerun from its metadata alone."""
    meta = rm.read_metadata(path)
    v = rm.Vehicle(meta["vehicle"])
    kw = dict(
        seed=meta["seed"],
        vehicle=v,
        dispersions=DispersionSpec.from_metadata(meta, vehicle=v),
        dt_s=meta["dt_s"],
        trajectory_dt_s=meta["trajectory_dt_s"],
        scheme=scheme or meta.get("scheme") or rm.engine.FILE_SCHEME_BEFORE_0_2,
        model=meta.get("model") or "7state",
        wind=meta.get("wind"),
        progress=False,
    )
    if meta.get("design") == "sobol":
        kw.update(design="sobol", sobol_base=meta["sobol_base"], second_order=bool(meta.get("second_order")))
    else:
        kw["n"] = meta["n"]
    return rm.run_dispersions(**kw)


def _relative(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| / max(|a|, |b|) elementwise (0 where equal, NaN equal to NaN)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    same = (a == b) | (np.isnan(a) & np.isnan(b))
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = np.abs(a - b) / np.maximum(np.abs(a), np.abs(b))
    return np.where(same, 0.0, np.where(np.isnan(rel), np.inf, rel))


@pytest.mark.parametrize("name", NEW_FILES)
def test_files_of_this_version_rerun_bit_for_bit(name):
    old = rm.read_results(DATA / name)
    assert old.attrs["version"] == rm.__version__ and old.attrs["platform"]["core_target"].startswith("x86_64")
    new = _rerun(DATA / name)
    assert list(new.columns) == list(old.columns)
    for c in old.columns:
        a, b = old[c].to_numpy(), new[c].to_numpy()
        if a.dtype.kind == "f":
            same = (a.view(np.uint64) == b.view(np.uint64)) | (np.isnan(a) & np.isnan(b))
            assert same.all(), f"{name}: column {c} differs in {int((~same).sum())} rows"
        else:
            assert (a.astype(str) == b.astype(str)).all(), f"{name}: column {c} differs"
    # what each file covers
    if "wild" in name:
        assert set(new["status"]) == {"ok", "euler_singularity", "invalid_input"}
    if "6dof" in name:
        assert old.attrs["model"] == "6dof" and old.attrs["wind"]["source"] != "calm"
        assert np.isfinite(new["opening_force_n"][new.status == "ok"]).all()
    if "sobol" in name:
        assert old.attrs["design"] == "sobol" and old.attrs["scheme"] == "legacy"


def test_a_file_of_this_version_replays_bit_for_bit():
    # reentry-mc replay: the rows and each sample's full history from the metadata alone
    reps = rm.replay(DATA / "reference_v0.4.0_default.parquet", [0, 150, 299])
    assert all(r.identical and len(r.history) > 100 for r in reps)


def test_the_new_files_are_the_scripts_runs():
    # the documented command's settings (tests/data/README.md) are those the files hold
    spec = importlib.util.spec_from_file_location("make_reference_files", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    runs = mod.runs()
    assert tuple(runs) == NEW_FILES
    for name, kw in runs.items():
        meta = rm.read_metadata(DATA / name)
        assert meta["seed"] == kw["seed"] and meta.get("design", "random") == kw.get("design", "random")
        assert meta.get("model", "7state") == kw.get("model", "7state")


@pytest.mark.parametrize("name", sorted(OLD_TOLERANCES))
def test_older_files_read_rerun_and_agree_within_the_measured_tolerance(name):
    path = DATA / name
    old = rm.read_results(path)
    meta = old.attrs
    # a file that names no scheme was written by the legacy scheme (uniform steps)
    assert "scheme" not in meta and "platform" not in meta
    new = _rerun(path, scheme=rm.engine.FILE_SCHEME_BEFORE_0_2)
    assert list(new["sample"]) == list(old["sample"]) and all(c in new.columns for c in old.columns)
    tol_in, tol_out = OLD_TOLERANCES[name]
    worst: dict[str, float] = {}
    for c in old.columns:
        a, b = old[c].to_numpy(), new[c].to_numpy()
        if a.dtype.kind != "f":
            if not (c == "status_detail" and meta["format"] < 2):  # a format 1 file holds no details
                assert (a.astype(str) == b.astype(str)).all(), f"{name}: column {c} differs"
            continue
        worst[c] = float(_relative(a, b).max())
        tol = tol_in if c in INPUT_COLUMNS else tol_out
        assert worst[c] <= tol, f"{name}: column {c} differs by {worst[c]:.2e} relative (tolerance {tol:.0e})"
    # the numerics did change in the last bits, so the bit-for-bit claim is the new files'
    assert max(worst.values()) > 0
    if meta["format"] == 2:
        # the same columns in the same order, plus the inputs added since (the wind's) and the
        # state at line stretch
        assert [c for c in new.columns if c in old.columns] == list(old.columns)
        assert [c for c in new.columns if c not in old.columns] == ["wind_scale", "wind_direction_deg"] + list(
            LINE_STRETCH_COLUMNS
        )
    if "wild" in name:
        assert set(new["status"]) == {"ok", "euler_singularity", "invalid_input"}
        bad = new[new.status == "invalid_input"]
        assert bad["status_detail"].str.contains("cs_scale").all()
        assert (new[new.status == "ok"]["status_detail"] == "").all()
