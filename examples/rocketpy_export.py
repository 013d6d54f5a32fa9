"""A RocketPy flight's ballistic descent as a reentry-mc trajectory file (docs/model.md section 2b).

    python examples/rocketpy_export.py                   # writes rocketpy_traj.csv and rocketpy_vehicle.toml
    python examples/rocketpy_export.py --entry-altitude 60000 -o my_traj.csv
    reentry-mc nominal --vehicle rocketpy_vehicle.toml   # the paper payload on that descent

Flies a single-stage sounding rocket in RocketPy (``pip install rocketpy``; RocketPy's own
standard atmosphere, no weather data, no network) and writes its descent from the entry
interface down: ``t_s, altitude_m, speed_m_s, flight_path_deg`` and the atmosphere RocketPy
flew through (``density_kg_m3, pressure_pa, viscosity_pa_s, temperature_k,
speed_of_sound_m_s``), so that reentry-mc's Mach number is RocketPy's. The entry is the
first solver node below ``--entry-altitude`` after ``flight.apogee_time``: it must stay below
80 km, where RocketPy's standard atmosphere ends (above it its pressure and density go
negative, which reentry-mc refuses). The vehicle file it writes beside the CSV is the paper
payload without ``[entry]`` (the file's first row is the entry) and with
``[trajectory] file`` naming the CSV. Replace the rocket below with yours; the export
(:func:`export_descent`) takes any ``rocketpy.Flight``.
"""

from __future__ import annotations

import argparse
import os
import re
import sys

import numpy as np
import pandas as pd

#: Default entry interface: below RocketPy's standard atmosphere's top (80 km) with margin.
ENTRY_ALTITUDE_M = 70_000.0
#: RocketPy's standard atmosphere ends here, m (its pressure and density go negative above).
ROCKETPY_ATMOSPHERE_TOP_M = 80_000.0


def sounding_rocket_flight():
    """A single-stage sounding rocket, straight up from sea level (apogee about 75 km):
    a 180 kg dry rocket of 0.2 m radius on a 30 s, 40 kN constant-thrust solid motor."""
    from rocketpy import Environment, Flight, Rocket, SolidMotor

    env = Environment(latitude=0.0, longitude=0.0, elevation=0.0)  # the standard atmosphere
    motor = SolidMotor(
        thrust_source=30_000.0,
        burn_time=20.0,
        dry_mass=60.0,
        dry_inertia=(20.0, 20.0, 0.5),
        nozzle_radius=0.12,
        grain_number=1,
        grain_density=1800.0,
        grain_outer_radius=0.19,
        grain_initial_inner_radius=0.05,
        grain_initial_height=1.5,
        grain_separation=0.0,
        grains_center_of_mass_position=0.75,
        center_of_dry_mass_position=0.75,
        nozzle_position=0.0,
    )
    rocket = Rocket(
        radius=0.2,
        mass=120.0,
        inertia=(600.0, 600.0, 3.0),
        power_off_drag=0.3,
        power_on_drag=0.3,
        center_of_mass_without_motor=4.0,
        coordinate_system_orientation="tail_to_nose",
    )
    rocket.add_motor(motor, position=3.0)
    rocket.add_nose(length=1.0, kind="vonKarman", position=8.0)
    rocket.add_trapezoidal_fins(n=4, root_chord=0.8, tip_chord=0.4, span=0.6, position=0.9)
    return Flight(rocket=rocket, environment=env, rail_length=20.0, inclination=89.0, heading=0.0, max_time=1000.0)


def export_descent(flight, entry_altitude_m: float = ENTRY_ALTITUDE_M) -> pd.DataFrame:
    """The descent of ``flight`` from its entry interface (the first solver node below
    ``entry_altitude_m`` after apogee) to the last node above the ground, in reentry-mc's
    trajectory-file columns."""
    if not entry_altitude_m < ROCKETPY_ATMOSPHERE_TOP_M:
        raise ValueError(
            f"entry altitude {entry_altitude_m} m: RocketPy's standard atmosphere ends at {ROCKETPY_ATMOSPHERE_TOP_M:g} m"
        )
    t = np.unique(np.asarray(flight.time, dtype=float))  # the solver repeats a time at an event
    z = flight.z(t)
    ground = flight.env.elevation
    down = (t >= flight.apogee_time) & (z <= entry_altitude_m) & (z > ground)
    if not down.any():
        raise ValueError(f"the flight never descends below {entry_altitude_m} m after its apogee")
    t = t[np.argmax(down) :]
    t = t[flight.z(t) > ground]
    z = flight.z(t)
    frame = pd.DataFrame(
        {
            "t_s": t,
            "altitude_m": z,
            "speed_m_s": flight.free_stream_speed(t),
            "flight_path_deg": np.minimum(flight.path_angle(t), 0.0),  # after apogee; -0.0 at the top
            "density_kg_m3": flight.density(t),
            "pressure_pa": flight.pressure(t),
            "viscosity_pa_s": flight.dynamic_viscosity(t),
            "temperature_k": flight.env.temperature(z),
            "speed_of_sound_m_s": flight.speed_of_sound(t),
        }
    )
    return frame[frame.speed_m_s > 0.0].reset_index(drop=True)


def vehicle_toml(csv_name: str) -> str:
    """The paper payload's vehicle file without ``[entry]``, flying ``csv_name``."""
    import reentry_mc as rm

    text = rm.Vehicle.paper().to_toml()
    text = re.sub(r"\[entry\]\n(?:[^\[]*\n)", "", text)
    return text + f'\n[trajectory]\nfile = "{csv_name}"\n'


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("-o", "--output", default="rocketpy_traj.csv", help="the trajectory CSV to write")
    p.add_argument("--entry-altitude", type=float, default=ENTRY_ALTITUDE_M, help="entry interface altitude, m")
    p.add_argument("--force", action="store_true", help="replace existing outputs")
    a = p.parse_args(argv)
    try:
        import rocketpy  # noqa: F401
    except ImportError:
        print("this example needs RocketPy: pip install rocketpy", file=sys.stderr)
        return 2
    out = a.output
    vehicle = os.path.join(os.path.dirname(os.path.abspath(out)), "rocketpy_vehicle.toml")
    for path in (out, vehicle):
        if os.path.exists(path) and not a.force:
            print(f"{path} exists; use --force to replace it", file=sys.stderr)
            return 2
    flight = sounding_rocket_flight()
    frame = export_descent(flight, a.entry_altitude)
    frame.to_csv(out, index=False)
    with open(vehicle, "w", encoding="utf-8") as f:
        f.write(vehicle_toml(os.path.basename(out)))
    print(
        f"apogee {flight.apogee:.0f} m at {flight.apogee_time:.1f} s; wrote {out} ({len(frame)} rows, "
        f"t {frame.t_s.iloc[0]:.1f} to {frame.t_s.iloc[-1]:.1f} s, altitude {frame.altitude_m.iloc[0]:.0f} to "
        f"{frame.altitude_m.iloc[-1]:.0f} m) and {vehicle}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
