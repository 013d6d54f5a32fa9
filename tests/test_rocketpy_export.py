"""The RocketPy route of docs/model.md section 2b, with the real RocketPy: the example
``examples/rocketpy_export.py`` flies a sounding rocket, writes its descent and a vehicle
file without ``[entry]``; reentry-mc reads them, takes the entry from the first row and
flies RocketPy's flight condition: its Mach number equals RocketPy's own
``flight.mach_number`` at the file's rows (the file's speed of sound is used), and an
altitude trigger fires at RocketPy's altitude. Skipped, with the reason, when RocketPy is
not installed (it is in the test extra)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import reentry_mc as rm

pytest.importorskip("rocketpy", reason="RocketPy is not installed (pip install rocketpy, or the test extra)")

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    spec = importlib.util.spec_from_file_location("rocketpy_export", ROOT / "examples" / "rocketpy_export.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    d = tmp_path_factory.mktemp("rocketpy")
    flight = mod.sounding_rocket_flight()
    frame = mod.export_descent(flight)
    frame.to_csv(d / "traj.csv", index=False)
    (d / "vehicle.toml").write_text(mod.vehicle_toml("traj.csv"))
    return mod, flight, frame, d


def test_the_example_writes_a_file_that_flies_rocketpys_descent(exported):
    mod, flight, frame, d = exported
    assert flight.apogee < mod.ROCKETPY_ATMOSPHERE_TOP_M  # inside RocketPy's standard atmosphere
    assert frame.altitude_m.iloc[0] <= mod.ENTRY_ALTITUDE_M and frame.t_s.iloc[0] > flight.apogee_time
    assert (frame.flight_path_deg <= 0).all() and frame.t_s.is_monotonic_increasing
    v = rm.Vehicle.from_toml(d / "vehicle.toml")
    first = frame.iloc[0]
    assert v.config["entry"]["time_s"] == first.t_s and v.config["entry"]["altitude_m"] == first.altitude_m
    # the Mach number at every node is RocketPy's own (within 1e-4: the interpolation between
    # rows); from the standard atmosphere instead (a file without the speed of sound and
    # temperature columns) it would differ by more than 1e-3 somewhere
    tr = rm.trajectory(v)
    want = flight.mach_number(tr.t_s.to_numpy())
    assert np.max(np.abs(tr.mach.to_numpy() / want - 1)) < 1e-4
    frame.drop(columns=["speed_of_sound_m_s", "temperature_k"]).to_csv(d / "std.csv", index=False)
    (d / "std.toml").write_text(mod.vehicle_toml("std.csv"))
    std = rm.trajectory(rm.Vehicle.from_toml(d / "std.toml"))
    assert np.max(np.abs(std.mach.to_numpy() / want - 1)) > 1e-3
    # an altitude trigger fires at RocketPy's altitude, at RocketPy's time for it
    d_ = rm.run_nominal(v.with_deployment("altitude", 5000.0)).deployment
    assert d_["status"] == "ok" and d_["altitude_deploy_m"] == pytest.approx(5000.0, abs=0.05)
    t_rocketpy = float(
        pd.Series(frame.t_s.to_numpy(), index=frame.altitude_m.to_numpy())
        .sort_index()
        .pipe(lambda s: np.interp(5000.0, s.index.to_numpy(), s.to_numpy()))
    )
    assert d_["t_deploy_s"] == pytest.approx(t_rocketpy, abs=0.01)
