"""Make the synthetic past-flights table of ``examples/flights/`` (docs/flights.md,
"Calibrating the unknowns").

    python scripts/make_past_flights.py [--out examples/flights/past_flights.csv] [--force]

No payload flew these flights. The "truth" is one epistemic state that the calibration
study (``examples/flights/calibration_study.toml``) does not contain as a point: the
paper-calibrated side-force model with a ``cs_scale`` spread (lognormal sigma) of
:data:`TRUE_CS_SIGMA`, deployed at 4572 m (the study's design point 0). Ten payloads are
drawn from its dispersions (a run of seed :data:`SEED`, independent of the study's samples),
each flown with its full history (:func:`reentry_mc.flights.synthesize`: replayed, its rates
turned into a strapdown gyro's body axes, a MEMS gyro's noise and a drawn bias added, 10 Hz),
and each flight's frame-free rates at deployment
(:func:`reentry_mc.flight_table.observation_row`) make one row of the table, with the
measurement uncertainty :data:`SIGMA_DPS`.

The table's header lines say that it is synthetic, and how it was made.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path

import reentry_mc as rm
from reentry_mc.flight_table import QUANTITIES, SIGMA_COLUMNS, TABLE_COLUMNS, observation_row
from reentry_mc.flights import (
    GYRO_BANDWIDTH_HZ,
    GYRO_NOISE_DENSITY_DPS_RTHZ,
    GYRO_ZERO_RATE_OFFSET_DPS,
    synthesize,
    write_flight,
)
from reentry_mc.results import Output, check_outputs, write_text

ROOT = Path(__file__).resolve().parents[1]
#: The truth's cs_scale spread (lognormal sigma): between the study's points, not one of them.
TRUE_CS_SIGMA = 0.45
#: The truth's side-force model (an alternative of the study).
TRUE_SIDE_FORCE = {"aero.side_force_table": "cylinder_cs_vs_re_paper", "aero.side_force_fade_mach": [0.4, 1.0]}
#: The seed of the flown payloads' run (the study's is 8).
SEED = 21
#: Past flights.
FLIGHTS = 10
#: Each flight file's rate, Hz (as the shipped single flights).
RATE_HZ = 10.0
#: The stated measurement uncertainty of each rate at deployment, deg/s: the gyro's bias,
#: uniform within +-1 deg/s per axis (sd 1/sqrt(3)), and its white noise, in quadrature.
SIGMA_DPS = round(
    math.sqrt((GYRO_ZERO_RATE_OFFSET_DPS / math.sqrt(3.0)) ** 2 + GYRO_NOISE_DENSITY_DPS_RTHZ**2 * GYRO_BANDWIDTH_HZ),
    2,
)
#: The quantities of the table: the spin and the transverse rate (the total rate follows from them).
OBSERVED = ("p_dps", "transverse_dps")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "examples" / "flights" / "past_flights.csv"), help="the table to write")
    ap.add_argument("--force", action="store_true", help="replace an existing table")
    a = ap.parse_args(argv)
    check_outputs([Output(a.out, "out")], force=a.force)
    truth = rm.Study.from_dict(
        {
            "study": {"n": FLIGHTS, "seed": SEED, "name": "truth"},
            "epistemic": {
                "side_force": {"alternatives": [{"name": "paper-calibrated", **TRUE_SIDE_FORCE}]},
                "cs_spread": {"values": [TRUE_CS_SIGMA], "key": "dispersions.cs_scale.sigma"},
            },
        }
    ).point(0, 0)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        run = os.path.join(tmp, "truth.parquet")
        df = rm.run_dispersions(
            n=FLIGHTS, seed=SEED, vehicle=truth.vehicle, dispersions=truth.spec, out=run, progress=False
        )
        for i in range(FLIGHTS):
            fl = synthesize(run, i, rate_hz=RATE_HZ, seed=100 + i, altitude="altitude_m")
            path = write_flight(fl, os.path.join(tmp, f"flight_{i + 1}.csv"))
            row = observation_row(path, sigma_dps=SIGMA_DPS, quantities=OBSERVED, name=f"synthetic-{i + 1}")
            rows.append(row)
            t = fl.attrs["truth"]
            print(
                f"flight synthetic-{i + 1}: sample {i}, noise-free p {t['p_dps']:+.3f}, transverse {t['transverse_dps']:.3f} "
                f"deg/s; measured p {row['p_dps']:+.3f}, transverse {row['transverse_dps']:.3f} deg/s"
            )
        assert len(df) == FLIGHTS
    cols = [c for c in TABLE_COLUMNS if c in rows[0]]
    assert all(q in QUANTITIES and SIGMA_COLUMNS[q] in cols for q in OBSERVED)
    fmt = {"altitude_m": ".1f", "mass_kg": ".3f"}
    lines = [
        "# SYNTHETIC past flights, not measured ones: made by scripts/make_past_flights.py (reentry-mc "
        f"{rm.__version__})",
        f"# truth: paper-calibrated side force, cs_scale lognormal sigma {TRUE_CS_SIGMA} (not a point of "
        "calibration_study.toml), pressure switch at 4572 m",
        f"# each row: sample i of reentry-mc run -n {FLIGHTS} --seed {SEED} on the truth, flown by "
        f"reentry_mc.flights.synthesize at {RATE_HZ:g} Hz (gyro noise {GYRO_NOISE_DENSITY_DPS_RTHZ} deg/s/sqrt(Hz) "
        f"over {GYRO_BANDWIDTH_HZ:g} Hz, bias drawn within +-{GYRO_ZERO_RATE_OFFSET_DPS:g} deg/s per axis, noise seed "
        "100 + i), its frame-free rates at deployment",
        f"# measurement uncertainty {SIGMA_DPS} deg/s: the bias (sd 1/sqrt(3) deg/s) and the noise in quadrature",
        ",".join(cols),
    ]
    for r in rows:
        lines.append(
            ",".join(
                format(r[c], fmt.get(c, ".4f"))
                if isinstance(r[c], float) and c not in SIGMA_COLUMNS.values()
                else str(r[c])
                for c in cols
            )
        )
    print(f"wrote {write_text(a.out, chr(10).join(lines) + chr(10))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
