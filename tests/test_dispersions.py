"""Dispersion specification and sampling (``reentry_mc.dispersions``).

Every distribution is checked against its law in ``scipy.stats`` (Kolmogorov-Smirnov,
fixed seeds, p > 0.001) or, for ``choice``, against binomial frequencies (4 sigma);
the nominal values against the vehicle's own configuration. No simulation runs here.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest
from scipy import stats

import reentry_mc as rm
from reentry_mc.dispersions import BLOCK_SIZE, DISTRIBUTIONS, PARAMETERS, DispersionSpec, sample_inputs, to_core_columns

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

N = 20000  # samples of each law check (spans 20 random-number blocks)
P_MIN = 1e-3
V = rm.Vehicle.paper()


def draw(spec, n=N, seed=2024, start=0, vehicle=V):
    return sample_inputs(DispersionSpec(spec, base="nominal", vehicle=vehicle), vehicle, seed, start, start + n)


# --------------------------------------------------------------------------- laws
LAWS = [
    ("normal", "p0_dps", {"dist": "normal", "mean": 90.0, "std": 5.0}, stats.norm(loc=90.0, scale=5.0)),
    ("uniform", "phib0_deg", {"dist": "uniform", "low": 0.0, "high": 360.0}, stats.uniform(loc=0.0, scale=360.0)),
    ("lognormal", "cs_scale", {"dist": "lognormal", "median": 1.2, "sigma": 0.3}, stats.lognorm(s=0.3, scale=1.2)),
    (
        "truncnormal",
        "theta0_deg",
        {"dist": "truncnormal", "mean": -20.0, "std": 5.0, "low": -28.0, "high": -10.0},
        stats.truncnorm(a=(-28.0 + 20.0) / 5.0, b=(-10.0 + 20.0) / 5.0, loc=-20.0, scale=5.0),
    ),
    # one-sided, in the far tail: the whole mass lies 2-3 sigma above the mean
    (
        "truncnormal tail",
        "clp",
        {"dist": "truncnormal", "mean": -20.0, "std": 2.0, "low": -16.0, "high": -14.0},
        stats.truncnorm(a=2.0, b=3.0, loc=-20.0, scale=2.0),
    ),
]


@pytest.mark.parametrize("name, dist, law", [pytest.param(p, d, law, id=i) for i, p, d, law in LAWS])
def test_samples_follow_their_law(name, dist, law):
    for seed in (1, 77):
        x = draw({name: dist}, seed=seed)[name]
        assert x.shape == (N,) and np.all(np.isfinite(x))
        res = stats.kstest(x, law.cdf)
        assert res.pvalue > P_MIN, f"{name} seed {seed}: KS p = {res.pvalue:.2e}"
        # the mean as well (a sharper check of location than KS)
        se = law.std() / math.sqrt(N)
        assert abs(x.mean() - law.mean()) < 4 * se
    # a wrong law is rejected by the same check (the test can fail)
    wrong = stats.norm(loc=law.mean() + 0.1 * law.std(), scale=law.std())
    assert stats.kstest(draw({name: dist}, seed=1)[name], wrong.cdf).pvalue < P_MIN


@pytest.mark.parametrize(
    "dist",
    [
        {"dist": "truncnormal", "mean": -20.0, "std": 5.0, "low": -28.0, "high": -10.0},
        {"dist": "truncnormal", "mean": 0.0, "std": 30.0, "low": -1.0, "high": 2.0},
        {"dist": "truncnormal", "mean": 0.0, "std": 1.0, "low": 3.0, "high": 60.0},
        {"dist": "truncnormal", "mean": 10.0, "std": 0.0, "low": 0.0, "high": 20.0},
    ],
)
def test_truncnormal_stays_within_bounds(dist):
    x = draw({"theta0_deg": dist}, seed=5)["theta0_deg"]
    assert x.min() >= dist["low"] and x.max() <= dist["high"]
    if dist["std"] == 0:
        assert np.all(x == dist["mean"])
    else:
        assert x.max() > x.min()


def test_choice_frequencies():
    values = [1.0, -1.0, 0.0]
    probs = [0.5, 0.3, 0.2]
    x = draw({"separation_side": {"dist": "choice", "values": values, "probabilities": probs}}, seed=3)[
        "separation_side"
    ]
    assert set(np.unique(x)) <= set(values)
    for v, p in zip(values, probs):
        k = int(np.sum(x == v))
        sigma = math.sqrt(N * p * (1 - p))
        assert abs(k - N * p) < 4 * sigma, (v, k, N * p)
    # zero-probability values never appear
    y = draw({"cs_scale": {"dist": "choice", "values": [0.5, 1.0, 2.0], "probabilities": [0.0, 1.0, 0.0]}})["cs_scale"]
    assert np.all(y == 1.0)


def test_fixed_is_constant():
    x = draw({"p0_dps": {"dist": "fixed", "value": 42.5}}, n=3000)["p0_dps"]
    assert np.all(x == 42.5)


def test_parameters_are_independent_of_each_other():
    spec = {
        "p0_dps": {"dist": "normal", "mean": 0.0, "std": 1.0},
        "q0_dps": {"dist": "normal", "mean": 0.0, "std": 1.0},
        "r0_dps": {"dist": "uniform", "low": -1.0, "high": 1.0},
    }
    s = draw(spec, seed=9)
    for a, b in (("p0_dps", "q0_dps"), ("p0_dps", "r0_dps"), ("q0_dps", "r0_dps")):
        rho = np.corrcoef(s[a], s[b])[0, 1]
        assert abs(rho) < 4 / math.sqrt(N), (a, b, rho)
    # and successive samples of one parameter are not correlated
    x = s["p0_dps"]
    assert abs(np.corrcoef(x[:-1], x[1:])[0, 1]) < 4 / math.sqrt(N)


# --------------------------------------------------------------------------- reproducibility
def test_samples_depend_only_on_seed_and_index():
    spec = DispersionSpec.default().to_dict()
    whole = draw(spec, n=3 * BLOCK_SIZE, seed=31)
    for a, b in [
        (0, 5),
        (BLOCK_SIZE - 3, BLOCK_SIZE + 4),
        (1500, 1501),
        (2 * BLOCK_SIZE, 3 * BLOCK_SIZE),
        (7, 2 * BLOCK_SIZE + 9),
    ]:
        part = draw(spec, n=b - a, seed=31, start=a)
        for k in whole:
            np.testing.assert_array_equal(part[k], whole[k][a:b], err_msg=f"{k} [{a}, {b})")
    other = draw(spec, n=100, seed=32)
    assert not np.array_equal(other["p0_dps"], whole["p0_dps"][:100])
    empty = draw(spec, n=0, seed=31, start=10)
    assert all(v.shape == (0,) for v in empty.values())


def test_changing_one_distribution_leaves_the_others_unchanged():
    base = DispersionSpec.default().to_dict()
    ref = draw(base, n=3000, seed=4)
    variants = []
    v1 = dict(base)
    v1["p0_dps"] = {"dist": "uniform", "low": 60.0, "high": 120.0}
    variants.append(("p0_dps", v1))
    v2 = dict(base)
    del v2["theta0_deg"]  # back to nominal
    variants.append(("theta0_deg", v2))
    v3 = dict(base)
    v3["psi0_deg"] = {"dist": "normal", "mean": 0.0, "std": 3.0}  # newly dispersed
    variants.append(("psi0_deg", v3))
    v4 = dict(base)
    v4["separation_side"] = {"dist": "fixed", "value": -1.0}
    variants.append(("separation_side", v4))
    for changed, spec in variants:
        got = draw(spec, n=3000, seed=4)
        assert not np.array_equal(got[changed], ref[changed]), changed
        for k in ref:
            if k != changed:
                np.testing.assert_array_equal(got[k], ref[k], err_msg=f"changing {changed} changed {k}")


def test_parameters_left_out_take_the_vehicle_nominal_values():
    v = rm.Vehicle.paper().replace(
        cg={"dy_m": 0.002, "dz_m": -0.001},
        initial={"p_dps": 70.0, "theta_deg": -12.0, "phib_deg": 30.0},
        entry={"flight_path_deg": -70.0},
        aero={"clp": -8.0, "cnr": -0.5},
    )
    s = draw({}, n=5, vehicle=v)
    c = v.config
    want = {
        "cg_offset_m": math.hypot(0.002, -0.001),
        "cg_offset_angle_deg": math.degrees(math.atan2(0.002, -0.001)),
        "cg_dx_m": 0.0,
        "clp": -8.0,
        "cnr": -0.5,
        "separation_side": 1.0,
        "cs_scale": 1.0,
        "theta0_deg": -12.0,
        "psi0_deg": c["initial"]["psi_deg"],
        "phi0_deg": c["initial"]["phi_deg"],
        "phib0_deg": 30.0,
        "p0_dps": 70.0,
        "q0_dps": c["initial"]["q_dps"],
        "r0_dps": c["initial"]["r_dps"],
        "mass_scale": 1.0,
        "drag_scale": 1.0,
        "density_scale": 1.0,
        "flight_path_deg": -70.0,
        "wind_scale": 1.0,
        "wind_direction_deg": 0.0,
    }
    assert set(s) == set(want) == {p.name for p in PARAMETERS if p.requires is None}  # no [parachute]: no parachute_*
    for k, w in want.items():
        np.testing.assert_array_equal(s[k], np.full(5, w), err_msg=k)
    # back to the core's columns: the c.g. offset components and radians
    core = to_core_columns(s)
    np.testing.assert_allclose(core["cg_dy_m"], 0.002, rtol=1e-14)
    np.testing.assert_allclose(core["cg_dz_m"], -0.001, rtol=1e-14)
    np.testing.assert_allclose(core["p0_rad_s"], math.radians(70.0), rtol=1e-15)
    assert set(core) == set(rm.sample_columns())


def test_default_spec_is_centred_on_the_vehicle():
    v = rm.Vehicle.paper().replace(initial={"p_dps": 120.0, "theta_deg": -10.0})
    s = draw(DispersionSpec.default(v).to_dict(), vehicle=v, seed=6)
    assert abs(np.mean(s["p0_dps"]) - 120.0) < 4 * 5.0 / math.sqrt(N)
    assert abs(np.median(s["theta0_deg"]) - (-10.0)) < 0.2
    assert set(np.unique(s["separation_side"])) == {1.0, -1.0}
    assert abs(np.mean(s["separation_side"] == 1.0) - 0.5) < 4 * 0.5 / math.sqrt(N)


# --------------------------------------------------------------------------- TOML
def test_toml_round_trip(tmp_path):
    spec = DispersionSpec.default().to_dict()
    spec["p0_dps"] = {"dist": "uniform", "low": 80.0, "high": 100.1}
    spec["separation_side"] = {"dist": "choice", "values": [1, -1, 0], "probabilities": [0.25, 0.25, 0.5]}
    spec["psi0_deg"] = {"dist": "fixed", "value": 1.0 / 3.0}
    spec = DispersionSpec(spec)
    path = tmp_path / "d.toml"
    text = spec.to_toml(path)
    assert path.read_text(encoding="utf-8") == text
    assert tomllib.loads(text) == {"base": "nominal", "dispersions": spec.to_dict()}
    back = DispersionSpec.from_toml(path)
    assert back == spec
    assert back.to_dict()["psi0_deg"]["value"] == 1.0 / 3.0  # floats round-trip exactly
    a, b = draw(spec.to_dict(), n=500), draw(back.to_dict(), n=500)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    # top-level tables (no [dispersions] header) are read as well
    top = tmp_path / "top.toml"
    top.write_text('[p0_dps]\ndist = "normal"\nmean = 90.0\nstd = 5.0\n', encoding="utf-8")
    assert DispersionSpec.from_toml(top) == DispersionSpec({"p0_dps": {"dist": "normal", "mean": 90.0, "std": 5.0}})
    # equality can fail
    assert DispersionSpec.from_toml(top) != spec


def test_from_toml_errors(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        DispersionSpec.from_toml(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[dispersions.p0_dps\n", encoding="utf-8")
    with pytest.raises(ValueError, match="bad.toml: not a valid TOML file"):
        DispersionSpec.from_toml(bad)


# --------------------------------------------------------------------------- validation
BAD_SPECS = [
    ("unknown parameter", {"spin": {"dist": "normal", "mean": 0.0, "std": 1.0}}, r"'spin'"),
    ("unknown distribution", {"p0_dps": {"dist": "gamma", "a": 1.0}}, r"p0_dps\.dist"),
    ("no dist", {"p0_dps": {"mean": 1.0}}, r"p0_dps: missing field dist"),
    ("not a table", {"p0_dps": 90.0}, r"p0_dps"),
    ("negative std", {"p0_dps": {"dist": "normal", "mean": 0.0, "std": -2.0}}, r"p0_dps\.std"),
    (
        "negative std truncnormal",
        {"clp": {"dist": "truncnormal", "mean": -10.0, "std": -1.0, "low": -20.0, "high": 0.0}},
        r"clp\.std",
    ),
    ("string value", {"p0_dps": {"dist": "normal", "mean": "90", "std": 1.0}}, r"p0_dps\.mean"),
    ("bool value", {"p0_dps": {"dist": "fixed", "value": True}}, r"p0_dps\.value"),
    ("nan value", {"p0_dps": {"dist": "fixed", "value": float("nan")}}, r"p0_dps\.value"),
    (
        "probabilities sum",
        {"cs_scale": {"dist": "choice", "values": [1.0, 2.0], "probabilities": [0.3, 0.3]}},
        r"cs_scale\.probabilities",
    ),
    (
        "negative probability",
        {"cs_scale": {"dist": "choice", "values": [1.0, 2.0], "probabilities": [1.5, -0.5]}},
        r"cs_scale\.probabilities",
    ),
    ("lengths differ", {"cs_scale": {"dist": "choice", "values": [1.0, 2.0], "probabilities": [1.0]}}, r"cs_scale"),
    (
        "truncnormal excludes all",
        {"p0_dps": {"dist": "truncnormal", "mean": 0.0, "std": 1.0, "low": 40.0, "high": 50.0}},
        r"p0_dps.*exclude",
    ),
    (
        "truncnormal low > high",
        {"p0_dps": {"dist": "truncnormal", "mean": 0.0, "std": 1.0, "low": 1.0, "high": -1.0}},
        r"p0_dps.*exclude",
    ),
    (
        "truncnormal std 0 outside",
        {"p0_dps": {"dist": "truncnormal", "mean": 0.0, "std": 0.0, "low": 1.0, "high": 2.0}},
        r"p0_dps.*exclude",
    ),
    ("uniform low > high", {"p0_dps": {"dist": "uniform", "low": 2.0, "high": 1.0}}, r"p0_dps.*exclude"),
    ("lognormal median <= 0", {"cs_scale": {"dist": "lognormal", "median": 0.0, "sigma": 0.3}}, r"cs_scale.*median"),
    ("side 2", {"separation_side": {"dist": "fixed", "value": 2.0}}, r"separation_side"),
    (
        "side 0.5 in choice",
        {"separation_side": {"dist": "choice", "values": [1.0, 0.5], "probabilities": [0.5, 0.5]}},
        r"separation_side",
    ),
    ("side uniform", {"separation_side": {"dist": "uniform", "low": -1.0, "high": 1.0}}, r"separation_side"),
    ("out of range", {"theta0_deg": {"dist": "uniform", "low": -30.0, "high": 95.0}}, r"theta0_deg.*range"),
    ("not a mapping", [("p0_dps", {})], r"invalid dispersions"),
]


@pytest.mark.parametrize("spec, pattern", [pytest.param(s, p, id=i) for i, s, p in BAD_SPECS])
def test_invalid_specs_raise_value_error_naming_the_field(spec, pattern):
    with pytest.raises(ValueError, match=pattern):
        DispersionSpec(spec)


@pytest.mark.parametrize("side", [[1.0], [-1.0], [0.0], [1.0, -1.0, 0.0]])
def test_valid_separation_sides(side):
    p = [1.0 / len(side)] * len(side)
    p[-1] = 1.0 - sum(p[:-1])
    DispersionSpec({"separation_side": {"dist": "choice", "values": side, "probabilities": p}})


def test_every_documented_distribution_is_accepted():
    examples = {
        "fixed": {"value": 1.0},
        "normal": {"mean": 1.0, "std": 0.1},
        "truncnormal": {"mean": 1.0, "std": 0.1, "low": 0.8, "high": 1.2},
        "uniform": {"low": 0.9, "high": 1.1},
        "lognormal": {"median": 1.0, "sigma": 0.1},
        "choice": {"values": [0.9, 1.1], "probabilities": [0.5, 0.5]},
    }
    assert set(examples) == set(DISTRIBUTIONS)
    for kind, fields in examples.items():
        assert set(fields) == set(DISTRIBUTIONS[kind])
        spec = DispersionSpec({"mass_scale": {"dist": kind, **fields}})
        x = sample_inputs(spec, V, 0, 0, 200)["mass_scale"]
        assert np.all((x >= 0.5) & (x <= 2.0))
