"""No silent change of the question: a dispersions file changes what it names.

A file that lists only ``[dispersions.cs_scale]`` does not fix the 14 other default
parameters at nominal without a word: the others keep their default spread unless
the file says ``base = "nominal"``; the run prints what is dispersed and where each
spread came from, and the metadata stores the fully resolved specification.
References: the default run's own rows (same seed: the same uniforms per parameter).
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import reentry_mc as rm
from reentry_mc.dispersions import PARAMETERS, DispersionSpec, default_toml
from reentry_mc.errors import ConfigError, InvalidParameterError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

MODULE = [sys.executable, "-m", "reentry_mc.cli"]
N, SEED = 40, 5
NAMES = [p.name for p in PARAMETERS if p.requires is None]  # the paper vehicle's: no [parachute], no parachute_*


@pytest.fixture(scope="module")
def default_run():
    return rm.run_dispersions(n=N, seed=SEED, progress=False)


def test_a_file_naming_one_parameter_keeps_the_default_spread_of_the_others(tmp_path, default_run):
    f = tmp_path / "cs.toml"
    f.write_text('[dispersions.cs_scale]\ndist = "lognormal"\nmedian = 1.0\nsigma = 0.6\n')
    df = rm.run_dispersions(n=N, seed=SEED, dispersions=f, progress=False)
    for c in NAMES:
        if c == "cs_scale":
            assert not np.array_equal(df[c], default_run[c])
        else:
            assert np.array_equal(df[c].to_numpy(), default_run[c].to_numpy()), c
    spec = df.attrs["dispersions"]
    assert sorted(spec) == sorted(NAMES) and spec["cs_scale"]["sigma"] == 0.6
    src = df.attrs["dispersion_sources"]
    assert src["cs_scale"] == str(f) and src["p0_dps"] == "default" and src["cnr"] == "nominal"


def test_the_default_distribution_given_in_a_file_gives_the_default_rows(tmp_path, default_run):
    d = DispersionSpec.default().to_dict()["cs_scale"]
    f = tmp_path / "same.toml"
    f.write_text("[dispersions.cs_scale]\n" + "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in d.items()))
    df = rm.run_dispersions(n=N, seed=SEED, dispersions=f, progress=False)
    cols = [c for c in default_run.columns]
    assert df[cols].equals(default_run[cols])


def test_base_nominal_fixes_what_the_file_does_not_name(tmp_path):
    f = tmp_path / "only.toml"
    f.write_text('base = "nominal"\n[dispersions.cs_scale]\ndist = "lognormal"\nmedian = 1.0\nsigma = 0.3\n')
    df = rm.run_dispersions(n=N, seed=SEED, dispersions=f, progress=False)
    nominal = rm.dispersions.nominal_values(rm.Vehicle.paper())
    for c in NAMES:
        if c != "cs_scale":
            assert (df[c] == nominal[c] if c != "separation_side" else df[c] == 1.0).all(), c
    assert df["cs_scale"].nunique() == N
    assert DispersionSpec.from_toml(f).dispersed == ["cs_scale"]


def test_a_mapping_overlays_the_default_spread_too():
    s = DispersionSpec({"cs_scale": {"dist": "fixed", "value": 2.0}})
    assert "p0_dps" in s.dispersed and "cs_scale" not in s.dispersed
    assert DispersionSpec({"cs_scale": {"dist": "fixed", "value": 2.0}}, base="nominal").dispersed == []


def test_run_prints_what_is_dispersed_and_from_where(tmp_path):
    f = tmp_path / "cs.toml"
    f.write_text('[dispersions.cs_scale]\ndist = "lognormal"\nmedian = 1.0\nsigma = 0.6\n')
    p = subprocess.run(
        MODULE + ["run", "-n", "8", "-o", "x.parquet", "--dispersions", str(f)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    line = next(x for x in p.stderr.splitlines() if x.startswith("dispersions:"))
    assert "15 of 20 parameters dispersed" in line and f"cs_scale from {f}" in line and "14 default" in line
    assert "fixed: cnr, psi0_deg, phi0_deg" in line


def test_the_printed_defaults_are_the_defaults(tmp_path):
    p = subprocess.run(MODULE + ["dispersions"], cwd=tmp_path, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout == default_toml()
    f = tmp_path / "d.toml"
    f.write_text(p.stdout)
    assert DispersionSpec.from_toml(f) == DispersionSpec.default()
    assert tomllib.loads(p.stdout)["base"] == "default"
    for prm in (
        p for p in PARAMETERS if p.name in NAMES
    ):  # each parameter: its unit and meaning as a comment above its table
        head = next(x for x in p.stdout.splitlines() if x.startswith(f"# {prm.name}:"))
        assert prm.doc in head and (prm.unit == "-" or prm.unit in head)
    # and -o writes it, never over an existing file without --force
    assert subprocess.run(MODULE + ["dispersions", "-o", "d.toml"], cwd=tmp_path, capture_output=True).returncode == 2
    assert (
        subprocess.run(
            MODULE + ["dispersions", "-o", "d.toml", "--force"], cwd=tmp_path, capture_output=True
        ).returncode
        == 0
    )
    assert f.read_text() == p.stdout


@pytest.mark.parametrize(
    "text, error, needle",
    [
        (
            '[dispersions.cs_scale]\ndist = "lognormal"\nmedian = 1.0\nsigma = -1.0\n',
            InvalidParameterError,
            "dispersions.cs_scale",
        ),
        ('[dispersions.cs_scal]\ndist = "fixed"\nvalue = 1.0\n', InvalidParameterError, "cs_scal"),
        ('base = "everything"\n', InvalidParameterError, "dispersions.base"),
        ("[dispersions.cs_scale\n", ConfigError, "not a valid TOML file"),
    ],
)
def test_a_bad_file_names_the_file_and_the_key(tmp_path, text, error, needle):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(error) as e:
        DispersionSpec.from_toml(f)
    assert str(e.value).startswith(f"{f}: ") and needle in str(e.value)
    p = subprocess.run(
        MODULE + ["run", "-n", "4", "-o", "x.parquet", "--dispersions", str(f)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert p.returncode == 2 and needle in p.stderr and len(p.stderr.splitlines()) == 1
