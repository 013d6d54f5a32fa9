"""Static and pitch-damping coefficients from a user table (`[coefficients]`;
docs/model.md section 3a).

- A table written from the estimate itself reproduces it: exactly at the grid points, and
  the nominal run within the stated tolerance (the estimate is not itself tabular: between
  grid points bilinear interpolation replaces its sin^2 alpha and its Mach tables; the drag
  crisis is switched off so that the estimate does not depend on the Reynolds number, which
  a table of (alpha, Mach) cannot hold);
- a table with C_N scaled by 2 gives exactly twice the normal force anywhere;
- C_m transfers to another reference point by C_m(x2) = C_m(x1) + C_N (x2 - x1)/d, and the
  estimate obeys the same law (an independent check of the sign);
- the trim c.g. from the table is the estimate's trim point;
- every malformed table and a Mach number outside the grid give a one-line error naming
  the file, the row and the column (or the Mach number and the grid); the sample keeps its row.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import reentry_mc as rm
from reentry_mc.errors import ReentryError

ALPHA = np.arange(0.0, 180.0 + 1e-9, 1.0)
MACH = np.array([0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0])


@pytest.fixture(scope="module")
def estimate():
    """The paper vehicle without the drag crisis (an estimate that depends on alpha and Mach only) and its table."""
    v = rm.Vehicle.paper().replace(aero={"drag_crisis_fade_mach": [0.0, 0.0]})
    st = rm.aero.static(v, ALPHA, MACH)
    st["cmq"] = rm.aero.pitch_damping(v, ALPHA, MACH)["cmq"].to_numpy()
    return v, st[["alpha_deg", "mach", "ca", "cn", "cm", "cmq"]]


def table_vehicle(folder, v, table, name="coef.csv", extra=""):
    table.to_csv(folder / name, index=False)
    path = folder / "vehicle.toml"
    path.write_text(v.to_toml() + f'\n[coefficients]\nfile = "{name}"\nx_ref_m = {v.derived["x_cg_m"]!r}\n{extra}')
    return rm.Vehicle.from_toml(path)


def test_a_table_of_the_estimate_reproduces_it(tmp_path, estimate):
    v, table = estimate
    vt = table_vehicle(tmp_path, v, table)
    # exactly at the grid points
    a, m = [0.0, 37.0, 90.0, 151.0], [0.4, 1.2, 5.0]
    s0, s1 = rm.aero.static(v, a, m), rm.aero.static(vt, a, m)
    for c in ("ca", "cn", "cm"):
        assert np.array_equal(s0[c].to_numpy(), s1[c].to_numpy()), c
    assert np.array_equal(rm.aero.pitch_damping(v, a, m).cmq, rm.aero.pitch_damping(vt, a, m).cmq)
    # the trim point from the table's C_m(90 deg) is the estimate's (the planform centroid)
    assert abs(vt.derived["x_cg_trim_m"] - v.derived["x_cg_trim_m"]) < 1e-12
    # the nominal run: the state at deployment within the interpolation's tolerance (docs/model.md section 3a)
    d0, d1 = rm.run_nominal(v).deployment, rm.run_nominal(vt).deployment
    assert abs(d1["r_deploy_dps"] - d0["r_deploy_dps"]) < 0.01, (d0["r_deploy_dps"], d1["r_deploy_dps"])
    assert abs(d1["t_deploy_s"] - d0["t_deploy_s"]) < 0.2
    assert abs(d1["alpha_deploy_deg"] - d0["alpha_deploy_deg"]) < 0.01


def test_cn_times_two_doubles_the_normal_force_exactly(tmp_path, estimate):
    v, table = estimate
    v1 = table_vehicle(tmp_path, v, table, "one.csv")
    v2 = table_vehicle(tmp_path, v, table.assign(cn=2.0 * table.cn), "two.csv")
    a, m = np.linspace(0.3, 179.7, 41), [0.33, 0.95, 2.7, 6.5]  # between grid points
    c1, c2 = rm.aero.static(v1, a, m).cn.to_numpy(), rm.aero.static(v2, a, m).cn.to_numpy()
    assert np.array_equal(c2, 2.0 * c1)
    # the drag of the trajectory is C_N(90): the deceleration doubles, the descent slows
    t1, t2 = rm.trajectory(v1), rm.trajectory(v2)
    assert t2.drag_coefficient.iloc[0] == 2.0 * t1.drag_coefficient.iloc[0]


def test_the_moment_transfers_by_the_normal_force(tmp_path, estimate):
    v, table = estimate
    vt = table_vehicle(tmp_path, v, table)
    d = v.derived["reference_diameter_m"]
    a, m = np.linspace(1.0, 179.0, 23), [0.45, 3.3]
    x1, x2 = v.derived["x_cg_m"], v.derived["x_cg_m"] + 0.3
    for veh in (vt, v):  # the table and the estimate obey the same transfer
        s1, s2 = rm.aero.static(veh, a, m, x_ref_m=x1), rm.aero.static(veh, a, m, x_ref_m=x2)
        np.testing.assert_allclose(s2.cm, s1.cm + s1.cn * (x2 - x1) / d, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "edit, want",
    [
        (
            lambda t: t.iloc[1:],
            "coef.csv columns alpha_deg, mach: no row for alpha_deg = 0, mach = 0.2: the grid is not rectangular",
        ),
        (lambda t: t.rename(columns={"cm": "c_m"}), "coef.csv line 1, column cm: missing from the header"),
        (
            lambda t: t.assign(cn=t.cn.where(t.index != 5, np.nan)),
            "coef.csv line 7 (data row 6), column cn: missing value",
        ),
        (
            lambda t: t.assign(ca=t.ca.astype(object).where(t.index != 2, "n/a")),
            "coef.csv line 4 (data row 3), column ca: 'n/a' is not a number",
        ),
        (
            lambda t: t[t.alpha_deg <= 170.0],
            "coef.csv column alpha_deg: the grid spans 0 to 170 deg; it must cover 0 to 180 deg",
        ),
        (
            lambda t: t.assign(alpha_deg=t.alpha_deg.where(t.index != 3, 2.0)),
            "coef.csv line 45 (data row 44), columns alpha_deg, mach: the point (2, 0.5) is also on line 5",
        ),
    ],
)
def test_bad_tables_name_the_file_the_row_and_the_column(tmp_path, estimate, edit, want):
    v, table = estimate
    with pytest.raises(ReentryError) as e:
        table_vehicle(tmp_path, v, edit(table.copy()))
    assert want in str(e.value) and "\n" not in str(e.value), str(e.value)
    r = subprocess.run(
        [sys.executable, "-m", "reentry_mc.cli", "nominal", "--vehicle", str(tmp_path / "vehicle.toml")],
        capture_output=True,
        text=True,
    )
    assert r.returncode != 0 and want in r.stderr and r.stderr.count("\n") == 1, r.stderr


def test_a_mach_number_outside_the_grid_fails_the_sample_or_clamps(tmp_path, estimate):
    v, table = estimate
    low = table[table.mach <= 5.0]  # the entry at Mach 7.1 lies outside
    vt = table_vehicle(tmp_path, v, low)
    df = rm.run_dispersions(n=4, seed=0, vehicle=vt, progress=False, dt_s=0.1)
    assert len(df) == 4 and (df.status == "invalid_input").all()
    assert df.status_detail.str.contains(
        r"the flight reaches Mach 7\.\d+ at t = .* outside the Mach range \[0.2, 5\] of coef.csv"
    ).all()
    vc = table_vehicle(tmp_path, v, low, extra='mach_outside = "clamp"\n')
    assert rm.run_nominal(vc).deployment["status"] == "ok"
