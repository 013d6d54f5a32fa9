"""Verification step 3 of the 6-DOF model (docs/six_dof.md): the coupled 6-DOF model against
the paper's 7-state model, on the nominal case and on dispersed samples, with the
difference split into its parts, the effect of a crosswind, and the tumbling c.g.

    python scripts/six_dof_comparison.py                 # 500 samples, seed 13 (about a minute on 2 cores)
    python scripts/six_dof_comparison.py -n 100 --seed 1

Configurations (all at the default steps, the default dispersions):

- ``7state``: the paper's model;
- ``6dof-fixed-paper``: the 6-DOF attitude equations (quaternion, Euler's equations) with the
  velocity direction fixed on the sample's point-mass flight and the moments in the paper's
  frame: the 7-state model in another attitude formulation (step 2);
- ``6dof-fixed``: the same with the moments in the plane of the total angle of attack;
- ``6dof``: the coupled model (translation integrated, gravity turn, side force).

Prints markdown tables: the nominal case, the distributions of the differences over the
samples (mean, standard deviation, 5/50/95 % percentiles, largest magnitude), the wind
study and the tumbling case, and the measured run time per sample of each configuration
(same run, so the ratios count).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np
import pandas as pd

import reentry_mc as rm

CONFIGS = ("7state", "6dof-fixed-paper", "6dof-fixed", "6dof")
#: Compared quantities: (column, label).
QUANTITIES = (
    ("t_deploy_s", "deployment time, s"),
    ("p_deploy_dps", "p (spin), deg/s"),
    ("r_deploy_dps", "r, deg/s"),
    ("q_deploy_dps", "q, deg/s"),
    ("transverse_deploy_dps", "transverse rate hypot(q, r), deg/s"),
    ("alpha_deploy_deg", "alpha, deg"),
)


def _with_transverse(df: pd.DataFrame) -> pd.DataFrame:
    """The frame with the transverse rate hypot(q, r): the body's rate normal to its axis, the same
    in any frame that rolls about the axis (the paper's r when its Euler roll phi is 0)."""
    df["transverse_deploy_dps"] = np.hypot(df["q_deploy_dps"], df["r_deploy_dps"])
    return df


#: The crosswind of the wind study: 20 m/s toward the north (across the eastward entry) up to
#: 15 km, fading to zero at 20 km.
CROSSWIND = {
    "altitude_m": [0.0, 15000.0, 20000.0],
    "wind_east_m_s": [0.0, 0.0, 0.0],
    "wind_north_m_s": [20.0, 20.0, 0.0],
    "source": "scripts/six_dof_comparison.py crosswind (20 m/s north up to 15 km, 0 at 20 km)",
}
#: A sheared crosswind: 0 at the ground, 20 m/s at 6 km and above (to 15 km), 0 at 20 km.
SHEAR = {
    "altitude_m": [0.0, 6000.0, 15000.0, 20000.0],
    "wind_east_m_s": [0.0, 0.0, 0.0, 0.0],
    "wind_north_m_s": [0.0, 20.0, 20.0, 0.0],
    "source": "scripts/six_dof_comparison.py shear (0 at the ground, 20 m/s north at 6-15 km, 0 at 20 km)",
}


def _stats_table(diffs: dict[str, pd.DataFrame]) -> str:
    rows = [
        "| difference | quantity | mean | std | 5 % | median | 95 % | max abs |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, d in diffs.items():
        for col, label in QUANTITIES:
            x = d[col].to_numpy()
            x = x[np.isfinite(x)]
            if not x.size:
                continue
            q = np.percentile(x, [5, 50, 95])
            rows.append(
                f"| {name} | {label} | {x.mean():.3g} | {x.std():.3g} | {q[0]:.3g} | {q[1]:.3g} | {q[2]:.3g} | {np.abs(x).max():.3g} |"
            )
    return "\n".join(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-n", type=int, default=500, help="dispersed samples (default 500)")
    ap.add_argument("--seed", type=int, default=13)
    a = ap.parse_args(argv)
    v = rm.Vehicle.paper()

    print("## Nominal case\n")
    print(
        "| configuration | status | deployment, s | p, deg/s | q, deg/s | r, deg/s | alpha, deg | phi (paper's Euler roll), deg |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for m in CONFIGS:
        d = rm.run_nominal(v, model=m).deployment
        print(
            f"| {m} | {d['status']} | {d['t_deploy_s']:.4f} | {d['p_deploy_dps']:.4f} | {d['q_deploy_dps']:.4f} | {d['r_deploy_dps']:.4f} | "
            f"{d['alpha_deploy_deg']:.4f} | {d['phi_deploy_deg']:.3f} |"
        )

    frames, seconds = {}, {}
    for m in CONFIGS:
        t0 = time.perf_counter()
        frames[m] = _with_transverse(rm.run_dispersions(n=a.n, seed=a.seed, vehicle=v, progress=False, model=m))
        seconds[m] = time.perf_counter() - t0
    ok = np.logical_and.reduce([f["status"].to_numpy() == "ok" for f in frames.values()])
    cols = [c for c, _ in QUANTITIES]
    diff = lambda x, y: (frames[x][cols] - frames[y][cols])[ok]  # noqa: E731
    print(f"\n## {a.n} dispersed samples (seed {a.seed}, default dispersions)\n")
    for m in CONFIGS:
        print(f"- {m}: " + ", ".join(f"{k} {c}" for k, c in frames[m]["status"].value_counts().items()))
    print(f"- compared: the {int(ok.sum())} samples ok in every configuration\n")
    print(
        _stats_table(
            {
                "formulation: 6dof-fixed-paper - 7state": diff("6dof-fixed-paper", "7state"),
                "axes: 6dof-fixed - 6dof-fixed-paper": diff("6dof-fixed", "6dof-fixed-paper"),
                "coupling: 6dof - 6dof-fixed": diff("6dof", "6dof-fixed"),
                "total: 6dof - 7state": diff("6dof", "7state"),
            }
        )
    )
    # the paper's q is the flat spin seen through its frame's Euler roll phi: q_7 = r_7 tan(phi) when the rate lies in the plane of alpha
    f7 = frames["7state"][ok]
    r_tan = f7["r_deploy_dps"] * np.tan(np.radians(f7["phi_deploy_deg"]))
    print(
        f"\nThe 7-state q against r tan(phi) (phi its Euler roll): median |q - r tan(phi)| {np.median(np.abs(f7['q_deploy_dps'] - r_tan)):.3g}, "
        f"95 % {np.percentile(np.abs(f7['q_deploy_dps'] - r_tan), 95):.3g} deg/s, while |q| has median {np.median(np.abs(f7['q_deploy_dps'])):.3g} and "
        f"maximum {np.abs(f7['q_deploy_dps']).max():.3g} deg/s; "
        f"|phi| at deployment: median {np.median(np.abs(f7['phi_deploy_deg'])):.3g} deg, 95 % {np.percentile(np.abs(f7['phi_deploy_deg']), 95):.3g} deg, "
        f"max {np.abs(f7['phi_deploy_deg']).max():.3g} deg."
    )
    for col, label in (("r_deploy_dps", "|r|"), ("transverse_deploy_dps", "transverse rate hypot(q, r)")):
        x7, x6 = frames["7state"][col].abs()[ok], frames["6dof"][col].abs()[ok]
        tot = x6 - x7
        print(
            f"{label}, 6dof - 7state: mean {tot.mean():.3g}, 95 % of |difference| below {np.percentile(np.abs(tot), 95):.3g} deg/s; "
            f"P50 / P99 / max: 7state {np.percentile(x7, 50):.2f} / {np.percentile(x7, 99):.2f} / {x7.max():.2f}, "
            f"6dof {np.percentile(x6, 50):.2f} / {np.percentile(x6, 99):.2f} / {x6.max():.2f} deg/s."
        )

    print("\n## Winds (6dof)\n")
    print("| wind | sample | deployment, s | p, deg/s | q, deg/s | r, deg/s | alpha, deg | speed (air), m/s |")
    print("|---|---|---|---|---|---|---|---|")
    for name, w in (("calm", None), ("crosswind 20 m/s", CROSSWIND), ("shear 0-20 m/s over 0-6 km", SHEAR)):
        d = rm.run_nominal(v, model="6dof", wind=w).deployment
        print(
            f"| {name} | nominal | {d['t_deploy_s']:.3f} | {d['p_deploy_dps']:.4f} | {d['q_deploy_dps']:.4f} | {d['r_deploy_dps']:.4f} | "
            f"{d['alpha_deploy_deg']:.4f} | {d['speed_deploy_m_s']:.2f} |"
        )
    wind_frames = {}
    for name, w in (("crosswind 20 m/s", CROSSWIND), ("shear 0-20 m/s over 0-6 km", SHEAR)):
        wind_frames[name] = _with_transverse(
            rm.run_dispersions(n=a.n, seed=a.seed, vehicle=v, progress=False, model="6dof", wind=w)
        )
    # dispersed direction and scale of the crosswind
    spec = {
        "wind_scale": {"dist": "uniform", "low": 0.0, "high": 1.5},
        "wind_direction_deg": {"dist": "uniform", "low": -180.0, "high": 180.0},
    }
    wind_frames["crosswind, scale U(0, 1.5), direction U(-180, 180)"] = _with_transverse(
        rm.run_dispersions(
            n=a.n, seed=a.seed, vehicle=v, progress=False, model="6dof", wind=CROSSWIND, dispersions=spec
        )
    )
    print()
    calm = frames["6dof"]
    diffs = {}
    for name, f in wind_frames.items():
        okw = (f["status"] == "ok").to_numpy() & (calm["status"] == "ok").to_numpy()
        diffs[f"{name} - calm"] = (f[cols] - calm[cols])[okw]
    print(_stats_table(diffs))
    print(
        "\n(The wind_scale/wind_direction_deg draws come after every other parameter's, so the other inputs of sample i are "
        "those of the calm run.)"
    )

    print("\n## Tumbling c.g. (+20.4 cm aft of the trim point)\n")
    print(
        "| configuration | status | deployment, s | peak abs(alpha - 90), deg | peak abs(r), deg/s | peak abs(q), deg/s | r at deployment, deg/s | alpha at deployment, deg |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for m in CONFIGS:
        res = rm.run_nominal(v, model=m, cg_dx_m=0.204)
        d, s, h = res.deployment, res.summary, res.history
        print(
            f"| {m} | {d['status']} | {d['t_deploy_s']:.2f} | {s['alpha_dev_peak_deg']:.1f} | {s['r_peak_dps']:.1f} | "
            f"{np.nanmax(np.abs(h['q_dps'])):.1f} | {d['r_deploy_dps']:.2f} | {d['alpha_deploy_deg']:.2f} |"
        )

    print("\n## Run time\n")
    print(
        f"{a.n} samples per configuration on {os.cpu_count()} cores (one run_dispersions call each, the nominal outcome included):\n"
    )
    for m in CONFIGS:
        print(
            f"- {m}: {seconds[m]:.2f} s, {1e3 * seconds[m] / a.n:.2f} ms per sample, {seconds[m] / seconds['7state']:.2f} x the 7-state model"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
