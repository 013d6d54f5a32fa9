"""Measured sensitivity of the paper-vehicle results to each reconstructed number.

Every number that stood in the paper's lost figures (docs/paper_vehicle.md) is moved
by -10 % and +10 % (or by the step named in the table where 10 % is meaningless), one
at a time, and the nominal case is rerun through the Python API. Printed as the
Markdown tables of docs/paper_vehicle.md.

    python scripts/sensitivity.py            # about 2 s on two cores
"""

from __future__ import annotations

import math

import reentry_mc as rm

PAPER = rm.Vehicle.paper()
ROLL_X = list(range(0, 361, 15))
#: The reconstructed side-force table cylinder_cs_vs_re_paper, inline (Re, |C_s|).
CS_RE = [1.0e4, 1.5e5, 2.0e5, 1.5e6, 2.0e6, 1.0e8]
CS_Y = [0.0, 0.0, 0.19, 0.19, 0.0, 0.0]
FAIRING_A = 0.010
DEVICE_A, DEVICE_C0 = 0.010, 0.008


def fairing(a: float = FAIRING_A) -> dict:
    """Fairing table C_l = -a sin(phi_b), as fairing_cl_vs_roll.csv."""
    return {"x": ROLL_X, "y": [-a * math.sin(math.radians(x)) for x in ROLL_X]}


def device(a: float = DEVICE_A, c0: float = DEVICE_C0) -> dict:
    """Roll-device increment a sin(phi_b) + c0, as roll_device_cl_vs_roll.csv."""
    return {"x": ROLL_X, "y": [a * math.sin(math.radians(x)) + c0 for x in ROLL_X]}


def side_force(amp: float = 1.0, low: float = 1.0, high: float = 1.0) -> dict:
    """The paper side-force table with its amplitude and its lower / upper Re edges scaled."""
    x = [CS_RE[0], CS_RE[1] * low, CS_RE[2] * low, CS_RE[3] * high, CS_RE[4] * high, CS_RE[5]]
    return {"x": x, "y": [y * amp for y in CS_Y]}


def geometry(d: float = 1.0, nose: float = 1.0, cyl: float = 2.6) -> dict:
    return {"segments": [{"kind": "cone", "length_m": nose, "diameter_m": d}, {"kind": "cylinder", "length_m": cyl}]}


def outcomes(v: rm.Vehicle, **overrides) -> dict:
    """Spin stop (without and with the roll device), subsonic, deployment time and rates."""
    a = rm.run_nominal(v, history_every=10**7, **overrides)
    b = rm.run_nominal(v.replace(aero={"roll_device": True}), history_every=10**7, **overrides)
    s, d = a.summary, a.deployment
    return {
        "stop": s["t_spin_stop_s"],
        "stop_dev": b.summary["t_spin_stop_s"],
        "maxq": s["t_maxq_s"],
        "sub": s["t_subsonic_s"],
        "dep": d["t_deploy_s"],
        "r": d["r_deploy_dps"],
        "p": d["p_deploy_dps"],
        "status": d["status"],
    }


def aero(**kw) -> rm.Vehicle:
    return PAPER.replace(aero=kw)


def entry(**kw) -> rm.Vehicle:
    return PAPER.replace(entry=kw)


#: (parameter, nominal, [(label, vehicle, overrides), ...])
CASES = [
    (
        "diameter d",
        "1.0 m",
        [
            ("0.9 m", PAPER.replace(geometry=geometry(d=0.9)), {}),
            ("1.1 m", PAPER.replace(geometry=geometry(d=1.1)), {}),
        ],
    ),
    (
        "nose cone length",
        "1.0 m",
        [
            ("0.9 m", PAPER.replace(geometry=geometry(nose=0.9)), {}),
            ("1.1 m", PAPER.replace(geometry=geometry(nose=1.1)), {}),
        ],
    ),
    (
        "cylinder length",
        "2.6 m",
        [
            ("2.34 m", PAPER.replace(geometry=geometry(cyl=2.34)), {}),
            ("2.86 m", PAPER.replace(geometry=geometry(cyl=2.86)), {}),
        ],
    ),
    (
        "c.g. axial station (trim at 90 deg)",
        "2.037 m",
        [(f"{dx * 100:+.1f} cm", PAPER, {"cg_dx_m": dx}) for dx in (-0.2037, -0.10, -0.05, 0.05, 0.10, 0.2037)],
    ),
    (
        "entry flight-path angle",
        "-75 deg",
        [("-67.5 deg", entry(flight_path_deg=-67.5), {}), ("-82.5 deg", entry(flight_path_deg=-82.5), {})],
    ),
    (
        "clock time at 91 km (+-1 %)",
        "517.5 s",
        [("512.3 s", entry(time_s=517.5 - 5.175), {}), ("522.7 s", entry(time_s=517.5 + 5.175), {})],
    ),
    (
        "C_s amplitude",
        "0.19",
        [
            ("0.171", aero(side_force_table=side_force(amp=0.9)), {}),
            ("0.209", aero(side_force_table=side_force(amp=1.1)), {}),
        ],
    ),
    (
        "C_s band lower edge (ramp 1.5e5-2e5)",
        "2e5",
        [
            ("x0.9", aero(side_force_table=side_force(low=0.9)), {}),
            ("x1.1", aero(side_force_table=side_force(low=1.1)), {}),
        ],
    ),
    (
        "C_s band upper edge (ramp 1.5e6-2e6)",
        "1.5e6",
        [
            ("x0.9", aero(side_force_table=side_force(high=0.9)), {}),
            ("x1.1", aero(side_force_table=side_force(high=1.1)), {}),
        ],
    ),
    (
        "side-force fade start",
        "M 0.40",
        [("0.36", aero(side_force_fade_mach=[0.36, 1.0]), {}), ("0.44", aero(side_force_fade_mach=[0.44, 1.0]), {})],
    ),
    (
        "side-force fade end",
        "M 1.00",
        [("0.90", aero(side_force_fade_mach=[0.40, 0.90]), {}), ("1.10", aero(side_force_fade_mach=[0.40, 1.10]), {})],
    ),
    # the device's dummy fairing is the fairing: its sin term follows the fairing amplitude
    (
        "fairing amplitude",
        "0.010",
        [(f"{a:g}", aero(fairing_table=fairing(a), roll_device_table=device(a=a)), {}) for a in (0.009, 0.011)],
    ),
    (
        "roll device constant C0",
        "0.008",
        [
            ("0.0072", aero(roll_device_table=device(c0=0.0072)), {}),
            ("0.0088", aero(roll_device_table=device(c0=0.0088)), {}),
        ],
    ),
    (
        "dummy-fairing mismatch (device sin amplitude)",
        "0.010",
        [
            ("0.009", aero(roll_device_table=device(a=0.009)), {}),
            ("0.011", aero(roll_device_table=device(a=0.011)), {}),
        ],
    ),
    (
        "drag-crisis fade start",
        "M 0.40",
        [
            ("0.36", aero(drag_crisis_fade_mach=[0.36, 0.50]), {}),
            ("0.44", aero(drag_crisis_fade_mach=[0.44, 0.50]), {}),
        ],
    ),
    (
        "drag-crisis fade end",
        "M 0.50",
        [
            ("0.45", aero(drag_crisis_fade_mach=[0.40, 0.45]), {}),
            ("0.55", aero(drag_crisis_fade_mach=[0.40, 0.55]), {}),
        ],
    ),
]

#: Side-force variants: the reconstructed worst case, the physical one, and each change alone.
VARIANTS = [
    ("paper (default): cylinder_cs_vs_re_paper, fade [0.40, 1.00]", aero()),
    (
        "physical: cylinder_cs_vs_re_smooth, fade [0.40, 0.50]",
        aero(side_force_table="cylinder_cs_vs_re_smooth", side_force_fade_mach=[0.40, 0.50]),
    ),
    ("smooth table, paper fade [0.40, 1.00]", aero(side_force_table="cylinder_cs_vs_re_smooth")),
    ("paper table, physical fade [0.40, 0.50]", aero(side_force_fade_mach=[0.40, 0.50])),
    ("symmetric flow (side = 0)", None),
]


def _fmt(x: float, nd: int = 2) -> str:
    return "never" if x != x else f"{x:.{nd}f}"


def main() -> None:
    nom = outcomes(PAPER)
    cols = "| parameter | value | spin stop, s | spin stop with device, s | subsonic, s | deployment, s | r at deployment, deg/s |"
    print(cols)
    print("|---|---|---|---|---|---|---|")
    print(
        f"| (nominal) | | {_fmt(nom['stop'])} | {_fmt(nom['stop_dev'])} | {_fmt(nom['sub'])} | {_fmt(nom['dep'])} | {_fmt(nom['r'])} |"
    )
    for name, value, runs in CASES:
        for label, v, ov in runs:
            o = outcomes(v, **ov)
            r = f"{_fmt(o['r'])} ({o['r'] - nom['r']:+.1f})" if o["status"] == "ok" else o["status"]
            print(
                f"| {name} ({value}) | {label} | {_fmt(o['stop'])} | {_fmt(o['stop_dev'])} | {_fmt(o['sub'])} | {_fmt(o['dep'])} | {r} |"
            )
    print()
    print("| side-force model | r at deployment, deg/s | peak r, deg/s (time, s) |")
    print("|---|---|---|")
    for label, v in VARIANTS:
        res = rm.run_nominal(PAPER if v is None else v, separation_side=0 if v is None else 1)
        h = res.history
        k = int(h.r_dps.abs().idxmax())
        print(f"| {label} | {res.deployment['r_deploy_dps']:.1f} | {h.r_dps[k]:.1f} ({h.t_s[k]:.0f}) |")


if __name__ == "__main__":
    main()
