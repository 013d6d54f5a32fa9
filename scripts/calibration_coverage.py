"""Measure the calibration's credible-set coverage and its concentration (docs/flights.md,
"Calibrating the unknowns"; the test ``tests/test_calibration.py`` asserts a part of it).

    python scripts/calibration_coverage.py [--trials 200] [--n 1000]

The study of the test: the paper vehicle, two side-force models x two LHS points of the
``cs_scale`` spread (0.15-0.6), n samples per point; the first half of the samples
calibrates, the second half is the pool the synthetic flights are drawn from (independent
of the calibration's samples). Each trial draws the truth uniformly among the 4 epistemic
points (the prior), k of its held-out samples as flights (each with a gyro's bias drawn
within +-1 deg/s per body axis and 0.08 deg/s of noise, the transverse rate measured in body
axes of a drawn roll angle; stated uncertainty 0.6 deg/s), calibrates, and records whether
the truth lies in the 90 % credible set, the posterior weight of the truth, the posterior
probability of the true side-force model and the posterior sd of the spread.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

import reentry_mc as rm
from reentry_mc.flights import FlightWarning
from reentry_mc.stats.calibration import calibrate

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=200, help="trials per number of flights (default 200)")
    ap.add_argument("--n", type=int, default=1000, help="samples per point (half calibrate; default 1000)")
    ap.add_argument("--seed", type=int, default=11, help="seed of the trials (default 11)")
    a = ap.parse_args(argv)
    from test_calibration import STUDY, flights_of  # the test's study and synthetic flights

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "study.toml"
        path.write_text(STUDY.replace("n = 1000", f"n = {a.n}"))
        df = rm.run_study(rm.Study.from_toml(path), progress=False)
    half = a.n // 2
    calib = df[df["sample"] < half].reset_index(drop=True)
    calib.attrs = df.attrs
    pool = df[(df["sample"] >= half) & df["status"].eq("ok")].reset_index(drop=True)
    labels = [p["labels"] for p in df.attrs["study"]["epistemic_points"]]
    rng = np.random.default_rng(a.seed)
    rows = []
    for k in (1, 3, 5, 10):
        hits, wt, sf, sd = 0, [], [], []
        for _ in range(a.trials):
            e = int(rng.integers(len(labels)))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", FlightWarning)
                c = calibrate(calib, flights_of(pool, e, k, rng))
            hits += bool(c.frame["in_credible_set"][e])
            wt.append(c.posterior[e])
            sf.append(c.parameters["side_force"]["probabilities"][labels[e]["side_force"]])
            sd.append(c.parameters["cs_spread"]["sd"])
        p = hits / a.trials
        rows.append(
            {
                "flights": k,
                "trials": a.trials,
                "coverage_90": p,
                "coverage_se": math.sqrt(p * (1 - p) / a.trials),
                "truth_weight": float(np.mean(wt)),
                "p_true_side_force": float(np.mean(sf)),
                "cs_spread_sd": float(np.mean(sd)),
            }
        )
    print(
        f"the test's study: 2 side-force models x 2 cs_scale spreads, {half} calibrating samples per point, flights "
        f"from the {a.n - half} held-out ones; truth drawn from the prior; prior sd of the spread "
        f"{np.std([lab['cs_spread'] for lab in labels]):.3g}"
    )
    with pd.option_context("display.float_format", "{:.3f}".format, "display.width", 200):
        print(pd.DataFrame(rows).to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
