"""Verification step 3 of the 6-DOF model (docs/six_dof.md): the coupled 6-DOF model against
the paper's 7-state model, on the nominal case and on dispersed samples, with the
difference split into its parts, the effect of a crosswind, and the tumbling c.g.

    python scripts/six_dof_comparison.py                 # every section: 500 samples, seed 13 (a few minutes on 2 cores)
    python scripts/six_dof_comparison.py -n 100 --seed 1
    python scripts/six_dof_comparison.py --section nominal   # one section (docs/six_dof.md shows each)

Configurations (all at the default steps, the default dispersions):

- ``7state``: the paper's model;
- ``6dof-fixed-paper``: the 6-DOF attitude equations (quaternion, Euler's equations) with the
  velocity direction fixed on the sample's point-mass flight and the moments in the paper's
  frame: the 7-state model in another attitude formulation (step 2);
- ``6dof-fixed``: the same with the moments in the plane of the total angle of attack;
- ``6dof``: the coupled model (translation integrated, gravity turn, side force).

Prints markdown tables, by section (``--section``): ``nominal``, the nominal case of each
configuration; ``samples``, the distributions of the differences over the samples (mean,
standard deviation, 5/50/95 % percentiles, largest magnitude); ``wind-nominal`` and
``winds``, the wind study on the nominal case and on the samples; ``tumbling``, the c.g.
20.4 cm aft; ``time``, the run time per sample of each configuration (same run, so the
ratios count; it depends on the machine and its load).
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


SECTIONS = ("nominal", "samples", "wind-nominal", "winds", "tumbling", "time")


def nominal_section(v) -> None:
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


def dispersed(v, n: int, seed: int) -> tuple[dict, dict]:
    frames, seconds = {}, {}
    for m in CONFIGS:
        t0 = time.perf_counter()
        frames[m] = _with_transverse(rm.run_dispersions(n=n, seed=seed, vehicle=v, progress=False, model=m))
        seconds[m] = time.perf_counter() - t0
    return frames, seconds


def samples_section(frames: dict, n: int, seed: int) -> None:
    ok = np.logical_and.reduce([f["status"].to_numpy() == "ok" for f in frames.values()])
    cols = [c for c, _ in QUANTITIES]
    diff = lambda x, y: (frames[x][cols] - frames[y][cols])[ok]  # noqa: E731
    print(f"{n} dispersed samples (seed {seed}, default dispersions):\n")
    for m in CONFIGS:
        print(f"- {m}: " + ", ".join(f"{k} {c}" for k, c in frames[m]["status"].value_counts().items()))
    print(f"- compared: the {int(ok.sum())} samples ok in every configuration\n")
    print(
        _stats_table(
            {
                "formulation": diff("6dof-fixed-paper", "7state"),
                "axes": diff("6dof-fixed", "6dof-fixed-paper"),
                "coupling": diff("6dof", "6dof-fixed"),
                "total": diff("6dof", "7state"),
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
        f"max {np.abs(f7['phi_deploy_deg']).max():.3g} deg.\n"
    )
    for col, label in (("r_deploy_dps", "|r|"), ("transverse_deploy_dps", "transverse rate hypot(q, r)")):
        x7, x6 = frames["7state"][col].abs()[ok], frames["6dof"][col].abs()[ok]
        tot = x6 - x7
        print(
            f"{label}, 6dof - 7state: mean {tot.mean():.3g}, 95 % of |difference| below {np.percentile(np.abs(tot), 95):.3g} deg/s; "
            f"P50 / P99 / max: 7state {np.percentile(x7, 50):.2f} / {np.percentile(x7, 99):.2f} / {x7.max():.2f}, "
            f"6dof {np.percentile(x6, 50):.2f} / {np.percentile(x6, 99):.2f} / {x6.max():.2f} deg/s.\n"
        )
    coupling = diff("6dof", "6dof-fixed")
    rates = coupling[["p_deploy_dps", "q_deploy_dps", "r_deploy_dps"]].abs().max(axis=1)
    print(
        f"Coupling (6dof - 6dof-fixed), 90 % of the samples: |deployment time| below {np.percentile(coupling['t_deploy_s'].abs(), 90):.2g} s, "
        f"largest |p|, |q|, |r| difference below {np.percentile(rates, 90):.2g} deg/s (at most {coupling['t_deploy_s'].abs().max():.2g} s "
        f"and {rates.max():.2g} deg/s)."
    )


def wind_nominal_section(v) -> None:
    print("| wind | deployment, s | p, deg/s | q, deg/s | r, deg/s | alpha, deg | speed (air), m/s |")
    print("|---|---|---|---|---|---|---|")
    for name, w in (("calm", None), ("crosswind 20 m/s", CROSSWIND), ("shear 0-20 m/s over 0-6 km", SHEAR)):
        d = rm.run_nominal(v, model="6dof", wind=w).deployment
        print(
            f"| {name} | {d['t_deploy_s']:.3f} | {d['p_deploy_dps']:.4f} | {d['q_deploy_dps']:.4f} | {d['r_deploy_dps']:.4f} | "
            f"{d['alpha_deploy_deg']:.4f} | {d['speed_deploy_m_s']:.2f} |"
        )


def winds_section(v, calm: pd.DataFrame, n: int, seed: int) -> None:
    cols = [c for c, _ in QUANTITIES]
    wind_frames = {}
    for name, w in (("crosswind 20 m/s", CROSSWIND), ("shear 0-20 m/s over 0-6 km", SHEAR)):
        wind_frames[name] = _with_transverse(
            rm.run_dispersions(n=n, seed=seed, vehicle=v, progress=False, model="6dof", wind=w)
        )
    # dispersed direction and scale of the crosswind
    spec = {
        "wind_scale": {"dist": "uniform", "low": 0.0, "high": 1.5},
        "wind_direction_deg": {"dist": "uniform", "low": -180.0, "high": 180.0},
    }
    wind_frames["crosswind, scale U(0, 1.5), direction U(-180, 180)"] = _with_transverse(
        rm.run_dispersions(n=n, seed=seed, vehicle=v, progress=False, model="6dof", wind=CROSSWIND, dispersions=spec)
    )
    diffs = {}
    for name, f in wind_frames.items():
        okw = (f["status"] == "ok").to_numpy() & (calm["status"] == "ok").to_numpy()
        diffs[f"{name} - calm"] = (f[cols] - calm[cols])[okw]
    print(_stats_table(diffs))
    print(
        "\n(The wind_scale/wind_direction_deg draws come after every other parameter's, so the other inputs of sample i are "
        "those of the calm run.)"
    )


def tumbling_section(v) -> None:
    print(
        "| configuration | status | deployment, s | peak abs(alpha - 90), deg | peak abs(r), deg/s | peak abs(q), deg/s | r at deployment, deg/s | alpha at deployment, deg |"
    )
    print("|---|---|---|---|---|---|---|---|")
    runs = {}
    for m in CONFIGS:
        res = runs[m] = rm.run_nominal(v, model=m, cg_dx_m=0.204)
        d, s, h = res.deployment, res.summary, res.history
        ok = d["status"] == "ok"
        status = d["status"] if ok else f"{d['status']} (stopped at {h['t_s'].iloc[-1]:.2f} s)"
        print(
            f"| {m} | {status} | {d['t_deploy_s']:.2f} | {s['alpha_dev_peak_deg']:.1f} | {s['r_peak_dps']:.1f} | "
            f"{np.nanmax(np.abs(h['q_dps'])):.1f} | {d['r_deploy_dps']:.2f} | {d['alpha_deploy_deg']:.2f} |".replace(
                "| nan ", "| - "
            )
        )
    h7, hp = runs["7state"].history, runs["6dof-fixed-paper"].history
    k = int(np.argmax(np.abs(h7["q_dps"].to_numpy())))
    t = float(h7["t_s"].iloc[k])
    qp = float(np.interp(t, hp["t_s"], hp["q_dps"]))
    print(
        f"\n(peaks from the history, one point every 0.08 s.) At t = {t:.2f} s, the 7-state model's largest |q| before its stop: "
        f"q = {h7['q_dps'].iloc[k]:.0f} deg/s (7state), {qp:.0f} deg/s (6dof-fixed-paper)."
    )


def time_section(seconds: dict, n: int) -> None:
    print(
        f"{n} samples per configuration on {os.cpu_count()} cores (one run_dispersions call each, the nominal outcome included):\n"
    )
    for m in CONFIGS:
        print(
            f"- {m}: {seconds[m]:.2f} s, {1e3 * seconds[m] / n:.2f} ms per sample, {seconds[m] / seconds['7state']:.2f} x the 7-state model"
        )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-n", type=int, default=500, help="dispersed samples (default 500)")
    ap.add_argument("--seed", type=int, default=13)
    ap.add_argument(
        "--section", choices=SECTIONS, default=None, help="print one section only (default: all, with headings)"
    )
    a = ap.parse_args(argv)
    v = rm.Vehicle.paper()
    todo = SECTIONS if a.section is None else (a.section,)
    heading = {
        "nominal": "## Nominal case",
        "samples": f"## {a.n} dispersed samples",
        "wind-nominal": "## Winds (6dof), nominal case",
        "winds": "## Winds (6dof), dispersed samples",
        "tumbling": "## Tumbling c.g. (+20.4 cm aft of the trim point)",
        "time": "## Run time",
    }
    frames = seconds = None
    for k, name in enumerate(todo):
        if a.section is None:
            print(("\n" if k else "") + heading[name] + "\n")
        if name in ("samples", "winds", "time") and frames is None:
            frames, seconds = dispersed(v, a.n, a.seed)
        if name == "nominal":
            nominal_section(v)
        elif name == "samples":
            samples_section(frames, a.n, a.seed)
        elif name == "wind-nominal":
            wind_nominal_section(v)
        elif name == "winds":
            winds_section(v, frames["6dof"], a.n, a.seed)
        elif name == "tumbling":
            tumbling_section(v)
        elif name == "time":
            time_section(seconds, a.n)
    return 0


if __name__ == "__main__":
    sys.exit(main())
