"""The core's inverse CDFs (``reentry_core::sampling``, through ``reentry_mc._core``) against
independent references: 50-digit values (mpmath), scipy.stats, and closed forms.

The sampler maps each uniform through these (``reentry_mc.dispersions``), so that a seed
gives the same inputs on every machine; they replace SciPy's ``ndtri`` and
``truncnorm.ppf``, NumPy's ``exp`` and ``sin``/``cos`` and Python's ``math.hypot`` and
``math.atan2``, whose last bits depend on the CPU's kernels.

Measured (the tolerances below): the normal quantile within 4 ulp of the 50-digit value
(SciPy's ``ndtri``: 3); the truncated normal's within 3.4 eps max(|x|, 1) for every
interval of :data:`BOUNDS` (SciPy's ``truncnorm.ppf``: 2.7 eps, but 1.5e4 eps near an
upper bound in the tail of an interval that holds the mean, where 1 - Phi cancels).
"""

from __future__ import annotations

import json
import math

import mpmath as mp
import numpy as np
import pytest
from scipy import special, stats

from reentry_mc import _core
from reentry_mc.dispersions import nominal_values, to_core_columns

EPS = np.finfo(float).eps
RNG = np.random.default_rng(20261222)
#: Probabilities over (0, 1), both far ends and the sampler's extremes (tiny: a uniform of 0).
P = np.concatenate(
    [
        RNG.random(300),
        RNG.random(60) ** 25,
        1.0 - RNG.random(60) ** 25,
        [5e-324, 2.2e-308, 1e-300, 2.0**-53, 0.5, 1.0 - 2.0**-53],
    ]
)
P = P[(P > 0) & (P < 1)]
#: (a, b) in standard deviations: the default spread's c.g. offset, C_lp and theta0 bounds,
#: intervals holding the mean, left and right tails, far tails, narrow ones.
BOUNDS = [
    (-3.0, 5.33),
    (-2.0, 5.0),
    (-10.0, 5.0),
    (-8.0, 12.0),
    (-2.5, 2.5),
    (-8.0, -5.0),
    (5.0, 9.0),
    (40.0, 50.0),
    (-50.0, -40.0),
    (0.0, 1.0),
    (-1.0, 0.0),
    (-1e-3, 1e-3),
    (2.0, 2.5),
    (-30.0, 30.0),
    (1e-9, 3.0),
]
mp.mp.dps = 50


def _normal_quantile_50(p: float, start: float) -> float:
    """Phi^-1(p) to 50 digits: ln Phi(x) = ln p solved from the tail that holds it (1 - p
    exact at 50 digits), from ``start``."""
    q = mp.mpf(p)
    if q < 0.5:
        return float(mp.findroot(lambda x: mp.log(mp.ncdf(x)) - mp.log(q), mp.mpf(start)))
    c = 1 - q
    return float(mp.findroot(lambda x: mp.log(mp.ncdf(-x)) - mp.log(c), mp.mpf(start)))


def _truncated_quantile_50(q: float, a: float, b: float, start: float) -> float:
    """The quantile of N(0, 1) truncated to [a, b] to 50 digits: Phi(x) = Phi(a) + q mass
    solved in log space from the side of 0 that x lies on."""
    a_, b_, q_ = mp.mpf(a), mp.mpf(b), mp.mpf(q)
    lower = mp.ncdf(a_) + q_ * (mp.ncdf(b_) - mp.ncdf(a_))
    if lower < 0.5:
        return float(mp.findroot(lambda x: mp.log(mp.ncdf(x)) - mp.log(lower), mp.mpf(start)))
    upper = mp.ncdf(-b_) + (1 - q_) * (mp.ncdf(-a_) - mp.ncdf(-b_))
    return float(mp.findroot(lambda x: mp.log(mp.ncdf(-x)) - mp.log(upper), mp.mpf(start)))


def test_normal_quantile_within_4_ulp_of_50_digit_values():
    p = P[P != 0.5][::3]
    got = _core.normal_quantile(p)
    want = np.array([_normal_quantile_50(float(x), float(g)) for x, g in zip(p, got)])
    err = np.abs(got - want) / np.spacing(np.abs(want))
    assert err.max() <= 4, (p[np.argmax(err)], got[np.argmax(err)], want[np.argmax(err)])


def test_normal_quantile_near_scipys_and_closed_forms():
    got, ref = _core.normal_quantile(P), special.ndtri(P)
    assert np.all(np.abs(got - ref) <= 6 * np.spacing(np.abs(ref))), "within 6 ulp of SciPy's ndtri"
    # Phi^-1(0.975) = 1.959963984540054 (A&S Table 26.5), Phi(1) = 0.8413447460685429...
    assert _core.normal_quantile(np.array([0.975]))[0] == pytest.approx(1.959963984540054, rel=2 * EPS)
    assert _core.normal_quantile(np.array([0.5, 0.0, 1.0])).tolist() == [0.0, -np.inf, np.inf]
    assert np.isnan(_core.normal_quantile(np.array([-0.1, 1.1, np.nan]))).all()
    # the CDF and its log against SciPy's (ndtr, log_ndtr) over the sampler's range
    x = np.linspace(-40.0, 40.0, 4001)
    np.testing.assert_allclose(_core.normal_cdf(x), special.ndtr(x), rtol=2e-13, atol=1e-300)  # (subnormals)
    np.testing.assert_allclose(_core.log_normal_cdf(x), special.log_ndtr(x), rtol=2e-13, atol=1e-300)
    # ln p -> Phi^-1(p) agrees with the direct form, and reaches below the smallest double
    np.testing.assert_allclose(_core.normal_quantile_of_log(np.log(P)), _core.normal_quantile(P), rtol=1e-13)
    assert _core.normal_quantile_of_log(np.array([-1000.0]))[0] == pytest.approx(
        float(mp.findroot(lambda t: mp.log(mp.ncdf(t)) + 1000, -44.7)), rel=4 * EPS
    )


@pytest.mark.parametrize("a,b", BOUNDS)
def test_truncated_normal_within_4_eps_of_50_digit_values(a, b):
    q = np.concatenate([P[::8], [0.5]])
    got = _core.truncated_normal_quantile(q, a, b)
    want = np.array([_truncated_quantile_50(float(u), a, b, float(x)) for u, x in zip(q, got)])
    err = np.abs(got - want) / (EPS * np.maximum(np.abs(want), 1.0))
    assert err.max() <= 4.0, (q[np.argmax(err)], got[np.argmax(err)], want[np.argmax(err)])
    assert np.all((got >= a) & (got <= b))
    order = np.argsort(q)
    assert np.all(np.diff(got[order]) >= 0), "increasing in q"


@pytest.mark.parametrize("a,b", BOUNDS)
def test_truncated_normal_near_scipy(a, b):
    # SciPy's own error reaches 1.5e4 eps near an upper bound in the tail (module docstring)
    got, ref = _core.truncated_normal_quantile(P, a, b), stats.truncnorm.ppf(P, a, b)
    np.testing.assert_allclose(got, ref, rtol=0, atol=4e4 * EPS * max(1.0, abs(a), abs(b)))


def test_distributions_against_scipy_stats():
    u = np.concatenate([RNG.random(2000), [2.2e-308, 1e-12, 1.0 - 2.0**-53]])

    def inv(d):
        return _core.inverse_cdf(json.dumps(d), u)

    np.testing.assert_allclose(
        inv({"dist": "normal", "mean": 90.0, "std": 5.0}), stats.norm.ppf(u, 90.0, 5.0), rtol=4 * EPS
    )
    np.testing.assert_allclose(
        inv({"dist": "lognormal", "median": 1.2, "sigma": 0.3}), stats.lognorm.ppf(u, 0.3, scale=1.2), rtol=16 * EPS
    )
    assert np.array_equal(inv({"dist": "uniform", "low": -180.0, "high": 180.0}), -180.0 + 360.0 * u)
    t = inv({"dist": "truncnormal", "mean": 0.0036, "std": 0.0012, "low": 0.0, "high": 0.01})
    ref = np.clip(stats.truncnorm.ppf(u, -3.0, (0.01 - 0.0036) / 0.0012, loc=0.0036, scale=0.0012), 0.0, 0.01)
    np.testing.assert_allclose(t, ref, rtol=0, atol=1e-12 * 0.01)
    assert t.min() >= 0.0 and t.max() <= 0.01
    # choice: numpy's searchsorted over the cumulative probabilities (the last taken as 1)
    d = {"dist": "choice", "values": [1.0, -1.0, 0.0], "probabilities": [0.3, 0.5, 0.2]}
    cum = np.cumsum(d["probabilities"])
    cum[-1] = 1.0
    want = np.asarray(d["values"])[np.minimum(np.searchsorted(cum, u, side="right"), 2)]
    assert np.array_equal(inv(d), want)
    assert np.all(inv({"dist": "fixed", "value": 2.5}) == 2.5)
    with pytest.raises(ValueError, match="invalid distribution"):
        _core.inverse_cdf(json.dumps({"dist": "normal", "mean": 1.0}), u)


def test_cg_offset_components_and_nominal_polar_form():
    r = RNG.uniform(0.0, 0.05, 500)
    ang = RNG.uniform(-180.0, 180.0, 500)
    cols = to_core_columns(
        {
            **{k: np.zeros(500) for k in ("cg_dx_m", "clp", "cnr", "separation_side", "cs_scale")},
            **{k: np.ones(500) for k in ("mass_scale", "drag_scale", "density_scale", "wind_scale")},
            **{
                k: ang
                for k in (
                    "p0_dps",
                    "q0_dps",
                    "r0_dps",
                    "phi0_deg",
                    "theta0_deg",
                    "psi0_deg",
                    "phib0_deg",
                    "flight_path_deg",
                    "wind_direction_deg",
                )
            },
            "cg_offset_m": r,
            "cg_offset_angle_deg": ang,
        }
    )
    np.testing.assert_allclose(cols["cg_dy_m"], r * np.sin(np.radians(ang)), rtol=0, atol=2 * EPS * 0.05)
    np.testing.assert_allclose(cols["cg_dz_m"], r * np.cos(np.radians(ang)), rtol=0, atol=2 * EPS * 0.05)
    # the angles' conversion is one multiplication by the double nearest pi/180
    assert np.array_equal(cols["p0_rad_s"], ang * (math.pi / 180.0))
    import reentry_mc as rm

    v = rm.Vehicle.paper()
    nom = nominal_values(v)
    dy, dz = v.config["cg"]["dy_m"], v.config["cg"]["dz_m"]
    assert nom["cg_offset_m"] == pytest.approx(math.hypot(dy, dz), rel=EPS)
    assert nom["cg_offset_angle_deg"] == pytest.approx(math.degrees(math.atan2(dy, dz)), rel=2 * EPS, abs=1e-300)
