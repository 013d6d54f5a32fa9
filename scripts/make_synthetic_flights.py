"""Make the synthetic flights of ``examples/flights/`` (docs/flights.md).

    python scripts/make_synthetic_flights.py [--out examples/flights] [--force]

A thin wrapper around :func:`reentry_mc.flights.synthesize`: it runs the paper vehicle's
default dispersions with seed 1 (an independent draw from the seed-0 run the docs compare
them with), picks the sample whose transverse rate at deployment is nearest that run's
median and the one nearest its P97, runs the slim payload of ``examples/slim_payload/``
likewise and picks its median sample, and writes what a strapdown gyro (with a MEMS
gyro's noise and a drawn bias) sampled at 10 Hz would have recorded on each. The flights
differ in their optional columns so that each form of a flight file is shown: the pressure,
the altitude, neither (the deployment then in a ``# deploy_time_s`` line).

Every file says in its header that it is synthetic, and how it was made.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

import reentry_mc as rm
from reentry_mc.flights import synthesize, write_flight

ROOT = Path(__file__).resolve().parents[1]
#: The seed of the runs the flights are drawn from (the docs' run is seed 0).
SEED = 1
#: Samples of the paper vehicle's run to choose from.
N_PAPER = 500
#: Samples of the slim payload's run to choose from.
N_SLIM = 100
#: The flight files' sampling rate, Hz: a telemetry downlink's rate channel (the model's
#: own step is 0.08 s, 12.5 Hz; a faster file would only interpolate between its steps).
RATE_HZ = 10.0
#: Percentiles (of the transverse rate at deployment) of the paper vehicle's flights.
TYPICAL_PERCENTILE, TAIL_PERCENTILE = 50.0, 97.0


def nearest(df, percentile: float) -> int:
    """The ok sample whose transverse rate at deployment is nearest the run's ``percentile``."""
    ok = df[df["status"] == "ok"]
    tr = np.hypot(ok["q_deploy_dps"], ok["r_deploy_dps"]).to_numpy()
    return int(ok["sample"].to_numpy()[np.argmin(np.abs(tr - np.percentile(tr, percentile)))])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "examples" / "flights"), help="folder of the flight files")
    ap.add_argument("--force", action="store_true", help="replace existing flight files")
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        paper = os.path.join(tmp, "paper_seed1.parquet")
        df = rm.run_dispersions(n=N_PAPER, seed=SEED, out=paper, progress=False)
        slim = os.path.join(tmp, "slim_seed1.parquet")
        v = rm.Vehicle.from_toml(ROOT / "examples" / "slim_payload" / "vehicle.toml")
        ds = rm.run_dispersions(n=N_SLIM, vehicle=v, seed=SEED, out=slim, progress=False)
        made = [
            ("flight_typical.csv", paper, nearest(df, TYPICAL_PERCENTILE), dict(altitude="pressure_pa"), 11),
            ("flight_tail.csv", paper, nearest(df, TAIL_PERCENTILE), dict(altitude="altitude_m"), 12),
            (
                "flight_slim_payload.csv",
                slim,
                nearest(ds, TYPICAL_PERCENTILE),
                dict(altitude=None, deploy="metadata"),
                13,
            ),
        ]
        for name, run, sample, kw, noise_seed in made:
            fl = synthesize(run, sample, rate_hz=RATE_HZ, seed=noise_seed, **kw)
            fl.attrs["comments"] = [
                *fl.attrs["comments"],
                f"made by scripts/make_synthetic_flights.py: the run is reentry-mc run -n "
                f"{N_PAPER if run == paper else N_SLIM} --seed {SEED}"
                + ("" if run == paper else " --vehicle examples/slim_payload/vehicle.toml"),
            ]
            path = write_flight(fl, os.path.join(a.out, name), force=a.force)
            t = fl.attrs["truth"]
            print(
                f"wrote {path}: sample {sample}, {len(fl)} rows; at deployment (noise-free) |p| {t['abs_p_dps']:.3f}, "
                f"transverse {t['transverse_dps']:.3f}, total {t['omega_dps']:.3f} deg/s"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
