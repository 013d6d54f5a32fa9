"""Paired against independent: the interval of a change between two design points (docs/studies.md).

    python scripts/study_paired_intervals.py            # ~1 min on 2 cores
    python scripts/study_paired_intervals.py --n 2048   # quicker

For each comparison (the paper vehicle, its default dispersions and the paper-calibrated
side force): design point a and design point b run as two points of one study (seed s: the
same samples), and b again as an independent run (seed s + 1000). Prints, for each seed, the
change of P99 |r| at deployment (Harrell-Davis) and of the 99/90 tolerance bound with their
95 % intervals, paired (:func:`reentry_mc.stats.study.paired_difference`) and independent
(:func:`reentry_mc.stats.study.independent_difference`), and the ratio of the widths.
"""

from __future__ import annotations

import argparse

import numpy as np

import reentry_mc as rm
from reentry_mc.stats import study as ss
from reentry_mc.stats.verdict import limit_values

#: The comparisons: (name, axis key, value of a, value of b).
COMPARISONS = [
    ("deployment altitude 4572 m -> 6000 m", "deployment.altitude_m", 4572.0, 6000.0),
    ("roll device off -> on", "aero.roll_device", False, True),
]


def values(df) -> np.ndarray:
    return limit_values(df, "r_deploy_dps", fill=np.inf)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4096, help="samples per point (default 4096)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[5, 6, 7], help="seeds of the studies (default 5 6 7)")
    ap.add_argument("--boot", type=int, default=2000, help="bootstrap resamples (default 2000)")
    a = ap.parse_args()
    for name, key, va, vb in COMPARISONS:
        print(f"{name} ({key}), n = {a.n} per point, {a.boot} bootstrap resamples, 95 % intervals:")
        ratios, bratios = [], []
        for seed in a.seeds:
            study = rm.Study.from_dict(
                {"study": {"n": a.n, "seed": seed}, "design": {"x": {"key": key, "values": [va, vb]}}}
            )
            df = rm.run_study(study, progress=False)
            xa = values(df[df.design_point == 0])
            xb = values(df[df.design_point == 1])
            pb = study.point(1)
            ind = rm.run_dispersions(n=a.n, seed=seed + 1000, vehicle=pb.vehicle, dispersions=pb.spec, progress=False)
            xi = values(ind)
            pr = ss.paired_difference(xa, xb, n_boot=a.boot, seed=seed)
            ir = ss.independent_difference(xa, xi, n_boot=a.boot, seed=seed)
            w, wi = pr["ci_high"] - pr["ci_low"], ir["ci_high"] - ir["ci_low"]
            bw, bwi = pr["bound_ci_high"] - pr["bound_ci_low"], ir["bound_ci_high"] - ir["bound_ci_low"]
            ratios.append(w / wi)
            bratios.append(bw / bwi)
            print(
                f"  seed {seed}: P99 {pr['estimate_a']:.2f} -> {pr['estimate_b']:.2f} deg/s; change paired "
                f"{pr['delta']:+.2f} [{pr['ci_low']:+.2f}, {pr['ci_high']:+.2f}] (width {w:.2f}), independent "
                f"{ir['delta']:+.2f} [{ir['ci_low']:+.2f}, {ir['ci_high']:+.2f}] (width {wi:.2f}): {w / wi:.3f} of it; "
                f"tolerance bound paired {pr['delta_bound']:+.2f} (width {bw:.2f}), independent {ir['delta_bound']:+.2f} "
                f"(width {bwi:.2f}): {bw / bwi:.3f}; correlation of the pairs {pr['correlation']:.4f}"
            )
        print(
            f"  paired width / independent width: P99 {np.mean(ratios):.3f} (mean of {len(ratios)}), tolerance bound "
            f"{np.mean(bratios):.3f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
