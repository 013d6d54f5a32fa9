"""The vehicle and aerodynamics through the Python API: closed forms, symmetries,
reference tables, and bad input."""

import csv
import math
import os

import numpy as np
import pytest

import reentry_mc as rm

DATA = os.path.join(os.path.dirname(__file__), "..", "crates", "reentry_core", "data")


def rows(path):
    with open(path) as f:
        lines = [ln for ln in f if ln.strip() and not ln.startswith("#")]
    return list(csv.DictReader(lines))


def cylinder(length=4.0, d=1.0):
    # a plain cylinder (a vanishing nose cone) with the c.g. at mid-length
    return rm.Vehicle.paper().replace(
        geometry={
            "segments": [{"kind": "cone", "length_m": 1e-9, "diameter_m": d}, {"kind": "cylinder", "length_m": length}]
        },
        cg={"x_m": length / 2, "dy_m": 0.0, "dz_m": 0.0},
    )


def test_paper_vehicle_mass_properties_and_geometry():
    v = rm.Vehicle.paper()
    c = v.config
    assert c["mass"] == {"mass_kg": 915.0, "ix_kg_m2": 115.0, "iy_kg_m2": 868.0}
    d = v.derived
    # 1 m cone + 2.6 m cylinder, d = 1 m: planform 3.1 m^2, centroid by hand
    assert d["planform_area_m2"] == pytest.approx(3.1, rel=1e-12)
    xp = (0.5 * (2 / 3) + 2.6 * (1 + 1.3)) / 3.1
    assert d["planform_centroid_m"] == pytest.approx(xp, rel=1e-12)
    assert d["x_cg_m"] == pytest.approx(xp, rel=1e-12)  # trim at 90 deg
    assert d["volume_m3"] == pytest.approx(math.pi / 4 * (1 / 3 + 2.6), rel=1e-12)


def test_toml_round_trip(tmp_path):
    v = rm.Vehicle.paper()
    p = tmp_path / "v.toml"
    v.to_toml(p)
    assert rm.Vehicle.from_toml(p) == v
    w = v.replace(mass={"mass_kg": 900.0}, aero={"roll_device": True})
    w.to_toml(p)
    assert rm.Vehicle.from_toml(p).config["mass"]["mass_kg"] == 900.0


@pytest.mark.parametrize(
    "section,values,field",
    [
        ("mass", {"mass_kg": -1.0}, "mass.mass_kg"),
        ("mass", {"ix_kg_m2": 0.0}, "mass.ix_kg_m2"),
        ("mass", {"ix_kg_m2": 5000.0}, "Ix <= Iy + Iz"),
        ("mass", {"iy_kg_m2": float("nan")}, "mass.iy_kg_m2"),
        ("cg", {"x_m": 9.0}, "cg.x_m"),
        ("cg", {"dz_m": 0.7}, "cg.dy_m/cg.dz_m"),
        ("entry", {"flight_path_deg": 5.0}, "entry.flight_path_deg"),
        ("initial", {"theta_deg": 120.0}, "initial.theta_deg"),
        ("aero", {"side_force_table": "no_such_table"}, "aero.side_force_table"),
        ("aero", {"side_force_fade_mach": [0.9, 0.1]}, "aero.side_force_fade_mach"),
    ],
)
def test_bad_vehicle_values_name_the_field(section, values, field):
    with pytest.raises(ValueError, match=field.replace(".", r"\.").replace("+", r"\+")):
        rm.Vehicle.paper().replace(**{section: values})


def test_bad_geometry_and_unknown_toml_field(tmp_path):
    with pytest.raises(ValueError, match=r"geometry\.segments\[1\]\.length_m"):
        rm.Vehicle.paper().replace(
            geometry={
                "segments": [
                    {"kind": "cone", "length_m": 1.0, "diameter_m": 1.0},
                    {"kind": "cylinder", "length_m": -2.0},
                ]
            }
        )
    p = tmp_path / "bad.toml"
    p.write_text(rm.Vehicle.paper().to_toml().replace("mass_kg = 915.0", "mass_kg = 915.0\nweight_lb = 2000.0"))
    with pytest.raises(ValueError, match="weight_lb"):
        rm.Vehicle.from_toml(p)
    with pytest.raises(ValueError, match="no such file"):
        rm.Vehicle.from_toml(tmp_path / "missing.toml")


def test_static_table_shape_and_trim():
    v = rm.Vehicle.paper()
    df = rm.aero.static(v)
    assert list(df.columns) == ["alpha_deg", "mach", "ca", "cn", "cm", "xcp_m"]
    assert len(df) == len(rm.aero.DEFAULT_ALPHA_DEG) * len(rm.aero.DEFAULT_MACH)
    at90 = df[df.alpha_deg == 90.0]
    assert np.all(np.abs(at90.cm) < 1e-12)
    np.testing.assert_allclose(at90.xcp_m, v.derived["planform_centroid_m"], rtol=1e-9)
    # restoring about 90 deg at every Mach
    s = rm.aero.static(v, [85.0, 95.0], rm.aero.DEFAULT_MACH)
    assert np.all(s[s.alpha_deg == 85.0].cm.to_numpy() > 0) and np.all(s[s.alpha_deg == 95.0].cm.to_numpy() < 0)


def test_normal_force_at_90_is_eta_cdc_planform():
    v = rm.Vehicle.paper()
    d = v.derived
    for m in (0.2, 0.6, 3.0):
        cn = rm.aero.static(v, 90.0, m).cn[0]
        # eta(3.6) from Jorgensen's fit (independent of the digitized table), -> 1 supersonic
        x = d["fineness_ratio"]
        eta_fit = 1 - 23.009 / (x + 122.769) - (13.0065 / (x + 24.3676)) ** 2
        eta = eta_fit if m < 0.8 else 1.0 if m > 1.2 else None
        if eta is not None:
            want = eta * rm.aero.crossflow_drag(v, m) * d["planform_area_m2"] / d["reference_area_m2"]
            assert cn == pytest.approx(want, rel=0.01)


def test_cylinder_symmetry_alpha_and_180_minus_alpha():
    v = cylinder()
    a = np.array([10.0, 30.0, 60.0, 80.0])
    s1 = rm.aero.static(v, a, 0.5)
    s2 = rm.aero.static(v, 180.0 - a, 0.5)
    pot = lambda x: np.sin(2 * np.radians(x)) * np.cos(np.radians(x) / 2)  # noqa: E731
    # crossflow part identical; potential part follows sin(2a) cos(a/2)
    np.testing.assert_allclose(s1.cn - pot(a), s2.cn - pot(180 - a), atol=1e-9)
    assert np.all(s1.cn > 0)


def test_crossflow_table_reproduced_at_its_points():
    v = rm.Vehicle.paper()
    for r in rows(os.path.join(DATA, "crossflow_cdn_vs_mach.csv")):
        if r["M_n"] == "inf":
            continue
        assert rm.aero.crossflow_drag(v, float(r["M_n"])) == pytest.approx(float(r["C_dn"]), abs=1e-12)


def test_pitch_damping_eq2_plain_cylinder_closed_form():
    L, d = 4.0, 1.0
    v = cylinder(L, d)
    cd = rm.aero.crossflow_drag(v, 0.3)
    got = rm.aero.pitch_damping(v, 90.0, 0.3).cmq[0]
    A = math.pi * d * d / 4
    assert got == pytest.approx(-cd * L**3 / (3 * A * d), rel=1e-6)


def test_pitch_damping_slender_body_closed_form():
    v = rm.Vehicle.paper()
    d = v.derived
    got = rm.aero.pitch_damping(v, 0.0, 0.5).cmq[0]
    want = (
        -4
        * (d["base_area_m2"] / d["reference_area_m2"])
        * ((d["length_m"] - d["x_cg_m"]) / d["reference_diameter_m"]) ** 2
    )
    assert got == pytest.approx(want, rel=1e-12)


def rayleigh_pitot_cp(m, g=1.4):
    # stagnation pressure coefficient behind a normal shock (independent formula)
    p02_p1 = ((g + 1) ** 2 * m * m / (4 * g * m * m - 2 * (g - 1))) ** (g / (g - 1)) * (1 - g + 2 * g * m * m) / (g + 1)
    return 2 / (g * m * m) * (p02_p1 - 1)


def test_pitch_damping_newtonian_sharp_cone_closed_form():
    L, D, h = 2.0, 1.0, 0.6
    v = rm.Vehicle.paper().replace(
        geometry={"segments": [{"kind": "cone", "length_m": L, "diameter_m": D}]},
        cg={"x_m": h * L, "dy_m": 0.0, "dz_m": 0.0},
    )
    t = math.atan(D / 2 / L)
    for m in (3.0, 8.0):
        cp = rayleigh_pitot_cp(m)
        cmq_sl = -cp * (1 / math.cos(t) ** 2 - 8 / 3 * h + 2 * h * h * math.cos(t) ** 2)
        got = rm.aero.pitch_damping(v, 0.0, m).cmq[0]
        assert got == pytest.approx(cmq_sl * (L / D) ** 2, rel=1e-9)
    assert rayleigh_pitot_cp(1e4) == pytest.approx(1.839, abs=1e-3)


def test_yaw_moment_symmetries_and_fade():
    v = rm.Vehicle.paper()
    plus = rm.aero.yaw_moment(v, 90.0, 0.3, 2e6, 150.0, 0.0, 1)
    minus = rm.aero.yaw_moment(v, 90.0, 0.3, 2e6, 150.0, 0.0, -1)
    assert plus > 0 and minus == -plus
    assert rm.aero.yaw_moment(v, 90.0, 0.3, 2e6, 150.0, 0.0, 0) == 0.0
    r = np.array([-40.0, 20.0, 60.0])
    np.testing.assert_allclose(
        rm.aero.yaw_moment(v, 80.0, 0.3, 2e6, 150.0, r, 1),
        -rm.aero.yaw_moment(v, 80.0, 0.3, 2e6, 150.0, -r, -1),
        atol=1e-15,
    )
    hi = v.config["aero"]["side_force_fade_mach"][1]
    assert rm.aero.yaw_moment(v, 90.0, hi + 0.05, 2e6, 300.0, 0.0, 1) == 0.0


def test_roll_moment_periodic_and_eq5():
    v = rm.Vehicle.paper().replace(aero={"fairing_table": {"x": [0.0, 180.0], "y": [0.0, 0.0]}})
    phi = np.linspace(-400, 400, 33)
    np.testing.assert_allclose(rm.aero.roll_moment(v, 90.0, phi), rm.aero.roll_moment(v, 90.0, phi + 360.0), atol=1e-15)
    dy, dz = 0.002, 0.003
    cn90 = rm.aero.static(v, 90.0, 2.0).cn[0]
    xi = np.arctan2(dy, dz) - np.radians(phi)
    want = cn90 * math.hypot(dy, dz) * np.sin(xi) / 1.0 * np.sin(np.radians(70.0)) ** 2
    np.testing.assert_allclose(
        rm.aero.roll_moment(v, 70.0, phi, 2.0, cg_dy_m=dy, cg_dz_m=dz), want, rtol=1e-12, atol=1e-16
    )


@pytest.mark.parametrize(
    "call,field",
    [
        (lambda: rm.aero.static(None, [0, 200], 1.0), "alpha_deg"),
        (lambda: rm.aero.static(None, 10.0, float("nan")), "mach"),
        (lambda: rm.aero.yaw_moment(None, separation_side=2), "separation_side"),
        (lambda: rm.aero.pitch_damping(None, 90, -1.0), "mach"),
        (lambda: rm.aero.roll_moment(None, 90, "x"), "phib_deg"),
        (lambda: rm.atmosphere(float("nan")), "altitude_m"),
        (lambda: rm.atmosphere([0.0, 1e6]), "altitude_m"),
        (lambda: rm.trajectory(None, mass_scale=0.0), "mass_scale"),
        (lambda: rm.trajectory(None, dt_s=-1.0), "dt_s"),
        (lambda: rm.run_nominal(None, dt_s=0.0), "dt_s"),
        (lambda: rm.run_nominal(None, bogus=1.0), "bogus"),
    ],
)
def test_bad_input_is_a_value_error_naming_the_field(call, field):
    with pytest.raises(ValueError, match=field):
        call()
