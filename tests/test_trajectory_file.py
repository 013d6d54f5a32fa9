"""A trajectory from a file (`[trajectory] file`, issue 10; docs/model.md section 2b).

The round trip: a file written from ``rm.trajectory(v)`` reproduces the built-in run's
deployment rates (bit for bit on the same grid; within 0.01 deg/s from a file every 1 s,
resampled); the trajectory dispersions are refused by name; every malformed file gives a
one-line error naming the file, the column and the row, from the API and the CLI.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import reentry_mc as rm
from reentry_mc.errors import InvalidParameterError, ReentryError

RATES = ("p_deploy_dps", "q_deploy_dps", "r_deploy_dps")


def file_vehicle(folder, frame, name="traj.csv"):
    """The paper vehicle with [trajectory] file = name, written with ``frame`` as the CSV."""
    frame.to_csv(folder / name, index=False)
    path = folder / "vehicle.toml"
    path.write_text(rm.Vehicle.paper().to_toml() + f'\n[trajectory]\nfile = "{name}"\n')
    return path


@pytest.fixture(scope="module")
def built_in():
    v = rm.Vehicle.paper()
    return rm.trajectory(v), rm.run_nominal(v).deployment


def test_a_file_written_from_the_trajectory_reproduces_the_run(tmp_path, built_in):
    tr, want = built_in
    v = rm.Vehicle.from_toml(file_vehicle(tmp_path, tr))
    assert v.trajectory_file == "traj.csv"
    got = rm.run_nominal(v).deployment
    for k in RATES + ("t_deploy_s", "altitude_deploy_m"):
        assert abs(got[k] - want[k]) < 0.01, (k, got[k], want[k])
    # on the same grid, with the same atmosphere: the same numbers
    assert got["r_deploy_dps"] == want["r_deploy_dps"]
    # every 1 s (5 trajectory steps), only the required columns: resampled, within 0.01 deg/s
    sparse = tr.iloc[::5][["t_s", "altitude_m", "speed_m_s", "flight_path_deg"]]
    got = rm.run_nominal(rm.Vehicle.from_toml(file_vehicle(tmp_path, sparse, "sparse.csv"))).deployment
    for k in RATES:
        assert abs(got[k] - want[k]) < 0.01, (k, got[k], want[k])
    assert got["t_deploy_s"] != want["t_deploy_s"], "resampled, not the same nodes"


def test_the_file_trajectory_is_the_vehicles_trajectory(tmp_path, built_in):
    tr, _ = built_in
    v = rm.Vehicle.from_toml(file_vehicle(tmp_path, tr.iloc[::5]))
    got = rm.trajectory(v)
    rows = got.set_index("t_s").loc[tr.t_s.iloc[::5].to_numpy()[:-1]]
    assert np.array_equal(rows.altitude_m.to_numpy(), tr.altitude_m.iloc[::5].to_numpy()[:-1]), (
        "exact at the file's rows"
    )
    with pytest.raises(
        InvalidParameterError,
        match=r"invalid mass_scale: 1\.1 \(allowed: 1 = its nominal value with a \[trajectory\] file",
    ):
        rm.trajectory(v, mass_scale=1.1)


def test_trajectory_dispersions_are_refused_or_held(tmp_path, built_in):
    tr, _ = built_in
    v = rm.Vehicle.from_toml(file_vehicle(tmp_path, tr))
    spec = rm.DispersionSpec.default(v)
    for k in ("mass_scale", "drag_scale", "density_scale", "flight_path_deg"):
        assert spec.sources[k] == "nominal" and k not in spec.dispersed
    df = rm.run_dispersions(n=16, seed=1, vehicle=v, progress=False, dt_s=0.1)
    assert (df.status == "ok").all() and (df.mass_scale == 1.0).all()
    with pytest.raises(
        InvalidParameterError, match=r"invalid dispersions\.drag_scale: the vehicle's trajectory comes from a file"
    ):
        rm.DispersionSpec({"drag_scale": {"dist": "normal", "mean": 1.0, "std": 0.05}}, vehicle=v)
    # the CLI, in its terms
    disp = tmp_path / "d.toml"
    disp.write_text('[dispersions]\ndensity_scale = { dist = "normal", mean = 1.0, std = 0.05 }\n')
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "reentry_mc.cli",
            "run",
            "-n",
            "4",
            "-o",
            str(tmp_path / "o.parquet"),
            "--vehicle",
            str(tmp_path / "vehicle.toml"),
            "--dispersions",
            str(disp),
        ],
        capture_output=True,
        text=True,
    )
    assert (
        r.returncode != 0
        and "density_scale" in r.stderr
        and "[trajectory] file" in r.stderr
        and r.stderr.count("\n") == 1
    ), r.stderr
    # the coupled 6-DOF model integrates its own trajectory
    with pytest.raises(ReentryError, match=r"trajectory\.file"):
        rm.run_nominal(v, model="6dof")


@pytest.mark.parametrize(
    "edit, want",
    [
        (lambda t: t.rename(columns={"speed_m_s": "v"}), "traj.csv line 1, column speed_m_s: missing from the header"),
        (
            lambda t: t.assign(speed_m_s=t.speed_m_s.astype(object).where(t.index != 3, "abc")),
            "traj.csv line 5 (data row 4), column speed_m_s: 'abc' is not a number",
        ),
        (
            lambda t: t.assign(altitude_m=t.altitude_m.where(t.index != 2, np.nan)),
            "traj.csv line 4 (data row 3), column altitude_m: missing value",
        ),
        (
            lambda t: t.assign(t_s=t.t_s.where(t.index != 6, 0.0)),
            "traj.csv line 8 (data row 7), column t_s: 0 s does not increase",
        ),
        (
            lambda t: t.assign(density_kg_m3=t.density_kg_m3.where(t.index != 4, -1.0)),
            "traj.csv line 6 (data row 5), column density_kg_m3: -1",
        ),
        (lambda t: t.iloc[:1], "traj.csv has 1 data row(s)"),
    ],
)
def test_bad_files_name_the_file_the_column_and_the_row(tmp_path, built_in, edit, want):
    tr, _ = built_in
    path = file_vehicle(tmp_path, edit(tr.iloc[:40].copy()))
    with pytest.raises(ReentryError) as e:
        rm.Vehicle.from_toml(path)
    assert want in str(e.value) and "trajectory.file" in str(e.value) and "\n" not in str(e.value), str(e.value)
    r = subprocess.run(
        [sys.executable, "-m", "reentry_mc.cli", "nominal", "--vehicle", str(path)], capture_output=True, text=True
    )
    assert r.returncode != 0 and want in r.stderr and r.stderr.count("\n") == 1, r.stderr


def test_a_missing_file_is_named(tmp_path):
    path = tmp_path / "vehicle.toml"
    path.write_text(rm.Vehicle.paper().to_toml() + '\n[trajectory]\nfile = "nope.csv"\n')
    with pytest.raises(ReentryError, match=r"trajectory\.file.*nope\.csv does not exist"):
        rm.Vehicle.from_toml(path)
