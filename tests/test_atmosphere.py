"""Independent check of ``reentry_mc.atmosphere`` (the Rust U.S. Standard
Atmosphere 1976 of ``crates/reentry_core/src/atmosphere.rs``).

References
----------
* Below 86 km: the ``ussa1976`` PyPI package (rayference), an independent
  implementation of NASA-TM-X-74335. Two adjustments, both because the package
  reports something else than our fields: its ``t`` is the molecular-scale
  temperature T_M, so the kinetic T = T_M (M/M0) is formed here with Table 8
  of the standard between 80 and 86 km; its ``mu`` uses beta = 1.458e6 (a
  unit slip for 1.458e-6) and T_M, so viscosity is checked against
  Sutherland's law with the kinetic temperature instead.
* Above 86 km: temperature against ``ussa1976`` (same analytic profile).
  Pressure and density against the species integration of
  ``scripts/make_ussa76_upper_table.py`` (``ussa1976`` constants with two
  corrections of the package's eq.-36 mean molar masses; see that script),
  and against the standard's own Table I values, which the raw package misses
  by up to 1.3 % in p at 120 km (atomic-oxygen bug). The raw package is kept
  as a loose consistency check.

The 60 test altitudes 0.37 + 2 k km (k = 0..59) are never on the 0.25 km grid
of the upper table (always 0.12 km from a node) nor on a layer boundary.
"""

from __future__ import annotations

import csv
import importlib.util
import math
import pathlib

import numpy as np
import pytest
import ussa1976

import reentry_mc

ROOT = pathlib.Path(__file__).resolve().parents[1]
KEYS = (
    "temperature_k",
    "pressure_pa",
    "density_kg_m3",
    "speed_of_sound_m_s",
    "dynamic_viscosity_pa_s",
)
Z_TEST_M = 370.0 + 2000.0 * np.arange(60)  # 0.37 ... 118.37 km
Z7_M = 86_000.0

# NASA-TM-X-74335 Table 8: M/M0 at 80.0, 80.5, ..., 86.0 km (geometric).
_RATIO_Z_M = 80_000.0 + 500.0 * np.arange(13)
_RATIO = np.array(
    [
        1.000000,
        0.999996,
        0.999989,
        0.999971,
        0.999941,
        0.999909,
        0.999870,
        0.999829,
        0.999786,
        0.999741,
        0.999694,
        0.999641,
        0.999579,
    ]
)
# Sutherland's law, NASA-TM-X-74335 eq. 51.
_BETA, _S = 1.458e-6, 110.4

# USSA-1976 Table I above 86 km, p/P0 (5 digits) and rho/rho0 (4 digits), as
# transcribed in Public Domain Aeronautical Software atmos76 (R. Carmichael).
_TABLE_I_UPPER = [
    (86e3, 3.6850e-6, 5.680e-6),
    (93e3, 1.0660e-6, 1.632e-6),
    (100e3, 3.1593e-7, 4.575e-7),
    (107e3, 1.0611e-7, 1.341e-7),
    (114e3, 4.3892e-8, 4.061e-8),
    (121e3, 2.3095e-8, 1.614e-8),
    (128e3, 1.3997e-8, 7.932e-9),
    (135e3, 9.2345e-9, 4.461e-9),
    (142e3, 6.4440e-9, 2.741e-9),
    (150e3, 4.4828e-9, 1.694e-9),
]


def _rel(a, b):
    return np.max(np.abs(np.asarray(a, dtype=float) / np.asarray(b, dtype=float) - 1.0))


def _sutherland(t):
    return _BETA * t**1.5 / (t + _S)


def _generator():
    path = ROOT / "scripts" / "make_ussa76_upper_table.py"
    spec = importlib.util.spec_from_file_location("make_ussa76_upper_table", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def ours():
    out = reentry_mc.atmosphere(Z_TEST_M)
    return {k: np.asarray(out[k], dtype=float) for k in KEYS}


@pytest.fixture(scope="module")
def package():
    ds = ussa1976.compute(z=Z_TEST_M, variables=["t", "p", "rho", "cs"])
    t_m = ds["t"].values
    ratio = np.where(Z_TEST_M > 80e3, np.interp(Z_TEST_M, _RATIO_Z_M, _RATIO), 1.0)
    return {
        "t_m": t_m,
        "t_kinetic": np.where(Z_TEST_M <= Z7_M, t_m * ratio, t_m),
        "p": ds["p"].values,
        "rho": ds["rho"].values,
        "cs": ds["cs"].values,
    }


LOW = Z_TEST_M <= Z7_M
HIGH = ~LOW


def test_altitudes_are_off_the_upper_grid():
    offset = np.mod(Z_TEST_M - Z7_M, 250.0)
    assert np.all(np.abs(offset - 125.0) <= 10.0)
    assert LOW.sum() == 43 and HIGH.sum() == 17


def test_below_86_km_matches_ussa1976(ours, package):
    assert _rel(ours["temperature_k"][LOW], package["t_kinetic"][LOW]) < 1e-4
    assert _rel(ours["pressure_pa"][LOW], package["p"][LOW]) < 1e-4
    assert _rel(ours["density_kg_m3"][LOW], package["rho"][LOW]) < 1e-3
    # speed of sound uses T_M in both (eq. 50)
    assert _rel(ours["speed_of_sound_m_s"][LOW], package["cs"][LOW]) < 1e-4
    assert _rel(ours["dynamic_viscosity_pa_s"][LOW], _sutherland(package["t_kinetic"][LOW])) < 1e-4


def test_kinetic_temperature_80_to_86_km_is_not_t_m(ours, package):
    band = (Z_TEST_M > 81e3) & LOW
    assert band.any()
    # the kinetic temperature is below T_M by up to 4.2e-4 there
    assert np.all(ours["temperature_k"][band] < package["t_m"][band] * (1 - 5e-6))


def test_temperature_above_86_km_matches_ussa1976(ours, package):
    assert _rel(ours["temperature_k"][HIGH], package["t_m"][HIGH]) < 1e-4
    assert _rel(ours["dynamic_viscosity_pa_s"][HIGH], _sutherland(package["t_m"][HIGH])) < 1e-4


def test_pressure_density_above_86_km_match_species_integration(ours):
    t, p, rho = _generator().upper_atmosphere(Z_TEST_M[HIGH])
    assert _rel(ours["temperature_k"][HIGH], t) < 1e-4
    assert _rel(ours["pressure_pa"][HIGH], p) < 1e-4
    assert _rel(ours["density_kg_m3"][HIGH], rho) < 1e-3
    # speed of sound above 86 km: sqrt(gamma p / rho), an extension
    assert _rel(ours["speed_of_sound_m_s"][HIGH], np.sqrt(1.4 * p / rho)) < 1e-4


def test_raw_ussa1976_upper_region_is_close(ours, package):
    """The raw package departs from the standard above ~90 km (its atomic
    oxygen is 7 % high above 100 km): only a loose check."""
    assert _rel(ours["pressure_pa"][HIGH], package["p"][HIGH]) < 0.02
    assert _rel(ours["density_kg_m3"][HIGH], package["rho"][HIGH]) < 0.01


def _checkpoints():
    path = ROOT / "crates" / "reentry_core" / "data" / "ussa76_checkpoints.csv"
    with path.open() as fh:
        rows = [r for r in csv.DictReader(line for line in fh if not line.startswith("#"))]
    return rows


def test_matches_nasa_table_i():
    """Checkpoint file (Table I) and the atmos76 transcription above 86 km:
    p printed to 5 digits (tolerance 1e-4), rho to 4-5 digits (1e-3)."""
    z, t_ref, p_ref, rho_ref = [], [], [], []
    r0 = 6_356_766.0
    for row in _checkpoints():
        z_km, h_km = float(row["z_km"]), float(row["H_km"])
        # layer-base rows are exact in H (whole km); their printed Z is rounded
        if z_km < 86.0 and h_km == round(h_km):
            z.append(r0 * h_km * 1e3 / (r0 - h_km * 1e3))
        else:
            z.append(z_km * 1e3)
        t_ref.append(float(row["T_K"]))
        p_ref.append(float(row["p_Pa"]))
        rho_ref.append(float(row["rho_kg_m3"]))
    out = reentry_mc.atmosphere(np.array(z))
    assert _rel(out["temperature_k"], t_ref) < 1e-4
    assert _rel(out["pressure_pa"], p_ref) < 1e-4
    assert _rel(out["density_kg_m3"], rho_ref) < 1e-3

    z_up = np.array([r[0] for r in _TABLE_I_UPPER])
    out = reentry_mc.atmosphere(z_up)
    assert _rel(out["pressure_pa"], [r[1] * 101_325.0 for r in _TABLE_I_UPPER]) < 1e-4
    assert _rel(out["density_kg_m3"], [r[2] * 1.2250 for r in _TABLE_I_UPPER]) < 1e-3


def test_sea_level_published_values():
    s = reentry_mc.atmosphere(0.0)
    assert s["temperature_k"] == pytest.approx(288.15, rel=1e-12)
    assert s["pressure_pa"] == pytest.approx(101_325.0, rel=1e-12)
    assert s["density_kg_m3"] == pytest.approx(1.2250, rel=1e-5)
    assert s["speed_of_sound_m_s"] == pytest.approx(340.294, abs=5e-4)
    assert s["dynamic_viscosity_pa_s"] == pytest.approx(1.7894e-5, abs=5e-10)


def test_continuous_at_86_km():
    a = reentry_mc.atmosphere(Z7_M)
    b = reentry_mc.atmosphere(Z7_M + 1e-3)
    for k in KEYS:
        assert b[k] == pytest.approx(a[k], rel=1e-6), k
    assert b["pressure_pa"] < a["pressure_pa"]


def test_scalar_in_scalar_out():
    s = reentry_mc.atmosphere(12_345.6)
    assert isinstance(s, dict)
    assert set(s) == set(KEYS)
    for k in KEYS:
        assert isinstance(s[k], float) and np.ndim(s[k]) == 0, (k, type(s[k]))
        assert math.isfinite(s[k]) and s[k] > 0.0
    arr = reentry_mc.atmosphere(np.array([12_345.6]))
    for k in KEYS:
        assert s[k] == arr[k][0]


@pytest.mark.parametrize("shape", [(60,), (3, 4), (2, 1, 5)])
def test_array_shape_preserved(shape):
    z = np.linspace(0.0, 120_000.0, int(np.prod(shape))).reshape(shape)
    out = reentry_mc.atmosphere(z)
    assert set(out) == set(KEYS)
    for k in KEYS:
        v = out[k]
        assert isinstance(v, np.ndarray), k
        assert v.shape == shape, (k, v.shape)
        assert v.dtype == np.float64, (k, v.dtype)
    flat = z.ravel()
    for i in (0, flat.size // 2, flat.size - 1):
        s = reentry_mc.atmosphere(float(flat[i]))
        for k in KEYS:
            assert out[k].ravel()[i] == s[k]


def test_monotone_pressure_on_fine_grid():
    z = np.arange(0.0, 120_000.0, 7.3)
    p = reentry_mc.atmosphere(z)["pressure_pa"]
    assert np.all(np.diff(p) < 0.0)


@pytest.mark.parametrize("bad", [float("nan"), -10_000.0, 200_000.0, float("inf"), -float("inf")])
def test_value_error_scalar(bad):
    with pytest.raises(ValueError, match="altitude_m"):
        reentry_mc.atmosphere(bad)


@pytest.mark.parametrize("bad", [float("nan"), -10_000.0, 200_000.0])
def test_value_error_array(bad):
    z = np.array([0.0, 50_000.0, bad, 100_000.0])
    with pytest.raises(ValueError, match="altitude_m"):
        reentry_mc.atmosphere(z)
