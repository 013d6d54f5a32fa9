"""A trajectory from a file (`[trajectory] file`; docs/model.md section 2b).

The round trip: a file written from ``rm.trajectory(v)`` reproduces the built-in run's
deployment rates (bit for bit on the same grid; within 0.01 deg/s from a file every 1 s,
resampled); the trajectory dispersions are refused by name; every malformed file gives a
one-line error naming the file, the column and the row, from the API and the CLI.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import reentry_mc as rm
from reentry_mc.errors import InvalidParameterError, ReentryError

RATES = ("p_deploy_dps", "q_deploy_dps", "r_deploy_dps")


def file_vehicle(folder, frame, name="traj.csv"):
    """The paper vehicle with [trajectory] file = name, written with ``frame`` as the CSV (and
    without [entry]: the entry is the file's first row)."""
    frame.to_csv(folder / name, index=False)
    path = folder / "vehicle.toml"
    path.write_text(_without_entry(rm.Vehicle.paper().to_toml()) + f'\n[trajectory]\nfile = "{name}"\n')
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


# ---------------------------------------------------------------- the entry, the grid's end, climbing rows, Mach
def _without_entry(toml: str) -> str:
    import re

    return re.sub(r"\[entry\]\n(?:[^\[]*\n)", "", toml)


def _descent(tr, top_m=60_000.0, every=3):
    """The built-in trajectory's rows below ``top_m``, every ``every``-th node (a file that starts mid-descent)."""
    sub = tr[tr.altitude_m <= top_m][["t_s", "altitude_m", "speed_m_s", "flight_path_deg"]]
    return sub.iloc[::every].reset_index(drop=True)


def test_the_entry_is_the_files_first_row_and_a_contradicting_entry_is_refused(tmp_path, built_in):
    tr, _ = built_in
    rows = _descent(tr)
    rows.to_csv(tmp_path / "traj.csv", index=False)
    path = tmp_path / "vehicle.toml"
    path.write_text(_without_entry(rm.Vehicle.paper().to_toml()) + '\n[trajectory]\nfile = "traj.csv"\n')
    assert "[entry]" not in path.read_text()
    v = rm.Vehicle.from_toml(path)
    first = rows.iloc[0]
    assert v.config["entry"] == {
        "altitude_m": first.altitude_m,
        "speed_m_s": first.speed_m_s,
        "flight_path_deg": first.flight_path_deg,
        "time_s": first.t_s,
    }
    # a time trigger reads the file's clock: 10 s after its first row
    d = rm.run_nominal(v.with_deployment("time", 10.0)).deployment
    assert d["status"] == "ok" and abs(d["t_deploy_s"] - (first.t_s + 10.0)) < 1e-9, d
    # the paper's [entry] (91 km at 517.5 s) with a file that starts at 60 km: refused, naming both
    bad = tmp_path / "bad.toml"
    bad.write_text(rm.Vehicle.paper().to_toml() + '\n[trajectory]\nfile = "traj.csv"\n')
    with pytest.raises(ReentryError, match=r"entry\.time_s = 517\.5 s, but the file's first row has t_s = "):
        rm.Vehicle.from_toml(bad)
    # a file starting below 10 km (no [entry] could be written for it: entry.altitude_m >= 10000 m)
    low = _descent(tr, top_m=8000.0, every=1)
    low.to_csv(tmp_path / "low.csv", index=False)
    path.write_text(_without_entry(rm.Vehicle.paper().to_toml()) + '\n[trajectory]\nfile = "low.csv"\n')
    v = rm.Vehicle.from_toml(path)
    assert v.config["entry"]["altitude_m"] == low.altitude_m.iloc[0] < 10_000.0
    assert rm.run_nominal(v).deployment["status"] == "ok"
    # without [entry] and without a file: the section is required
    with pytest.raises(ReentryError, match=r"missing section \[entry\]"):
        rm.Vehicle.from_toml_text(_without_entry(rm.Vehicle.paper().to_toml()))


def test_check_and_nominal_say_that_the_file_is_flown(tmp_path, built_in):
    tr, _ = built_in
    rows = _descent(tr)
    rows.to_csv(tmp_path / "traj.csv", index=False)
    path = tmp_path / "vehicle.toml"
    path.write_text(_without_entry(rm.Vehicle.paper().to_toml()) + '\n[trajectory]\nfile = "traj.csv"\n')
    want = (
        f"trajectory from the file traj.csv: {len(rows)} rows, t {rows.t_s.iloc[0]:g} to {rows.t_s.iloc[-1]:g} s, "
        f"altitude {rows.altitude_m.iloc[0]:.6g} to {rows.altitude_m.iloc[-1]:.6g} m"
    )
    for cmd in (["vehicle", "check", str(path)], ["nominal", "--vehicle", str(path)]):
        r = subprocess.run([sys.executable, "-m", "reentry_mc.cli", *cmd], capture_output=True, text=True)
        assert r.returncode == 0 and want in r.stdout, (cmd, r.stdout, r.stderr)
    r = subprocess.run(
        [sys.executable, "-m", "reentry_mc.cli", "nominal"], capture_output=True, text=True
    )  # the built-in trajectory: no such line
    assert r.returncode == 0 and "trajectory from the file" not in r.stdout


def test_the_grid_reaches_the_files_last_row(tmp_path, built_in):
    tr, _ = built_in
    rows = _descent(tr, top_m=30_000.0)
    rows = rows[rows.altitude_m > 1500.0].reset_index(drop=True)
    last = rows.iloc[-1]
    # one more row 0.1 s later (a quarter of the paper vehicle's 0.4 s node spacing), on the descent's own slope
    h_end = last.altitude_m + 0.1 * last.speed_m_s * np.sin(np.radians(last.flight_path_deg))
    end = {
        "t_s": last.t_s + 0.1,
        "altitude_m": h_end,
        "speed_m_s": last.speed_m_s,
        "flight_path_deg": last.flight_path_deg,
    }
    rows = pd.concat([rows, pd.DataFrame([end])], ignore_index=True)
    v = rm.Vehicle.from_toml(file_vehicle(tmp_path, rows))
    got = rm.trajectory(v)
    assert got.t_s.iloc[-1] == pytest.approx(end["t_s"], abs=1e-9)
    assert got.altitude_m.iloc[-1] == pytest.approx(h_end, abs=1e-6)
    # an altitude trigger between the file's last two rows fires
    trig = 0.5 * (last.altitude_m + h_end)
    d = rm.run_nominal(v.with_deployment("altitude", float(trig))).deployment
    assert d["status"] == "ok" and d["altitude_deploy_m"] == pytest.approx(trig, abs=0.01), d


def test_climbing_rows_are_refused_with_their_row(tmp_path, built_in):
    tr, _ = built_in
    rows = tr.iloc[:40][["t_s", "altitude_m", "speed_m_s", "flight_path_deg"]].copy()
    rows.loc[5, "flight_path_deg"] = 22.0
    path = file_vehicle(tmp_path, rows)
    with pytest.raises(ReentryError, match=r"traj\.csv line 7 \(data row 6\), column flight_path_deg: \+22 deg climbs"):
        rm.Vehicle.from_toml(path)


def test_the_files_speed_of_sound_or_temperature_sets_the_mach_number(tmp_path, built_in):
    tr, _ = built_in
    rows = tr.iloc[::5][["t_s", "altitude_m", "speed_m_s", "flight_path_deg"]].reset_index(drop=True)
    a = np.linspace(300.0, 320.0, len(rows))  # not the standard atmosphere's
    got = rm.trajectory(rm.Vehicle.from_toml(file_vehicle(tmp_path, rows.assign(speed_of_sound_m_s=a))))
    at_rows = got.set_index("t_s").loc[rows.t_s.to_numpy()]
    assert np.allclose(at_rows.mach.to_numpy(), rows.speed_m_s.to_numpy() / a, rtol=1e-12, atol=0)
    # the temperature column: a = sqrt(1.4 R* T / M0), R* = 8314.32 J/(kmol K), M0 = 28.9644 kg/kmol (USSA-1976)
    temp = np.linspace(220.0, 280.0, len(rows))
    got = rm.trajectory(rm.Vehicle.from_toml(file_vehicle(tmp_path, rows.assign(temperature_k=temp), "t.csv")))
    at_rows = got.set_index("t_s").loc[rows.t_s.to_numpy()]
    want = rows.speed_m_s.to_numpy() / np.sqrt(1.4 * 8314.32 * temp / 28.9644)
    assert np.allclose(at_rows.mach.to_numpy(), want, rtol=1e-12, atol=0)
