"""Write the data files of the second worked vehicle, examples/slim_payload/ (docs/own_payload.md).

    python scripts/make_slim_payload_data.py          # writes the three CSV files (replacing them)

- ``ca0_vs_mach.csv``: its zero-alpha axial force, nose first (skin friction + base drag +
  the modified-Newtonian wave drag of its spherically blunted 10 deg cone) and base first
  (a flat base face: the paper vehicle's values). The vehicle file reads it today.
- ``coefficients.csv``: C_A, C_N, C_m (about its c.g.) and C_mq over alpha 0-180 deg and
  Mach 0.3-5, long format, from this project's estimate (docs/model.md sections 3-4) with
  one documented change: each Mach number's coefficients are at the Reynolds number of the
  nominal trajectory at that Mach number (the drag crisis of the crossflow in the subsonic
  part), where ``reentry-mc aero`` tabulates the subcritical estimate. It stands for the
  table a team would bring from a wind tunnel or CFD; prepared as data, for ``[coefficients]``
  to read (docs/model.md section 3a).
- ``trajectory.csv``: the nominal point-mass trajectory (docs/model.md section 2) of the
  vehicle from its entry state, every 1 s down to 3 km: also prepared as data, the columns a
  trajectory from the team's own tool would carry.

Every number that goes in is labelled in examples/slim_payload/README.md.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

import reentry_mc as rm
from reentry_mc.results import write_text

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "examples" / "slim_payload"

#: Mach grid of the axial-force table.
CA0_MACH = (0.1, 0.6, 0.8, 0.9, 0.95, 1.05, 1.2, 1.5, 2.0, 3.0, 5.0, 10.0)
#: Turbulent skin-friction coefficient on the wetted area at the payload's Reynolds numbers
#: (Re_l ~ 1e7-1e8: Schoenherr / Prandtl-Schlichting flat plate, about 0.0025-0.003), subsonic.
CF_INCOMPRESSIBLE = 0.0028
#: Subsonic base drag coefficient of a flat base behind a cylinder (on the base area; Hoerner,
#: Fluid-Dynamic Drag, ch. 3: 0.1-0.15 for bodies with a turbulent boundary layer).
BASE_DRAG_SUBSONIC = 0.12
#: Transonic peak of the base drag (Hoerner ch. 16: about twice the subsonic value near Mach 1).
BASE_DRAG_TRANSONIC = 0.25
#: Supersonic base pressure coefficient magnitude ~ K / M^2 (Hoerner ch. 16: the base
#: pressure does not fall below about 70 % of the vacuum value 1/(0.7 M^2) ... K ~ 0.7).
BASE_DRAG_K = 0.7
#: Nose geometry (vehicle.toml): sphere radius, cone half-angle, base radius, m and deg.
NOSE_RADIUS_M, CONE_HALF_ANGLE_DEG, BASE_RADIUS_M = 0.08, 10.0, 0.219
#: Alpha and Mach grids of coefficients.csv.
COEF_ALPHA_DEG = np.arange(0.0, 180.0 + 1e-9, 5.0)
COEF_MACH = (0.3, 0.6, 0.8, 0.9, 1.0, 1.1, 1.2, 1.5, 2.0, 3.0, 5.0)
#: Coefficients smaller than this are rounding residues of exact zeros (C_A at 90 deg, C_m at trim).
ROUNDING_ZERO = 1e-12
#: trajectory.csv: every this many seconds, down to this altitude.
TRAJ_EVERY_S, TRAJ_STOP_ALTITUDE_M = 1.0, 3000.0


def stagnation_cp(m: float, gamma: float = 1.4) -> float:
    """Cp_max behind a normal shock (Rayleigh pitot formula), isentropic below Mach 1."""
    m2 = m * m
    if m <= 1.0:
        ratio = (1.0 + 0.5 * (gamma - 1.0) * m2) ** (gamma / (gamma - 1.0))
    else:
        ratio = (
            ((gamma + 1.0) ** 2 * m2 / (4.0 * gamma * m2 - 2.0 * (gamma - 1.0))) ** (gamma / (gamma - 1.0))
            * (1.0 - gamma + 2.0 * gamma * m2)
            / (gamma + 1.0)
        )
    return 2.0 / (gamma * m2) * (ratio - 1.0)


def wetted_area_m2(vehicle: rm.Vehicle) -> float:
    """Wetted area of the cap + frustum + cylinder of vehicle.toml, m^2 (the base excluded)."""
    cap, fr, cyl = vehicle.config["geometry"]["segments"]
    rc = math.sqrt(2 * cap["radius_m"] * cap["length_m"] - cap["length_m"] ** 2)
    return (
        2 * math.pi * cap["radius_m"] * cap["length_m"]
        + math.pi * (rc + fr["diameter_m"] / 2) * math.hypot(fr["length_m"], fr["diameter_m"] / 2 - rc)
        + math.pi * fr["diameter_m"] * cyl["length_m"]
    )


def ca0_table(vehicle: rm.Vehicle) -> pd.DataFrame:
    """C_A0 nose first = friction + base + wave; base first = the paper's flat-face values."""
    d = vehicle.derived
    area = d["reference_area_m2"]
    wetted = wetted_area_m2(vehicle)
    t = math.radians(CONE_HALF_ANGLE_DEG)
    b2 = (NOSE_RADIUS_M / BASE_RADIUS_M) ** 2
    # modified Newtonian drag of a spherically blunted cone on its base area (Anderson,
    # Hypersonic and High-Temperature Gas Dynamics, ch. 3)
    newtonian = math.sin(t) ** 2 * (1 - b2 * math.cos(t) ** 2) + 0.5 * b2 * (1 - math.sin(t) ** 4)
    base_first = dict(zip(*rm._core.builtin_table("axial_force_ca0_base")))
    rows = []
    for m in CA0_MACH:
        friction = (
            CF_INCOMPRESSIBLE / (1 + 0.144 * m * m) ** 0.65 * wetted / area
        )  # compressibility: Sommer & Short reference temperature
        if m < 0.8:
            base = BASE_DRAG_SUBSONIC
        elif m < 1.2:
            base = BASE_DRAG_SUBSONIC + (BASE_DRAG_TRANSONIC - BASE_DRAG_SUBSONIC) * min(1.0, (m - 0.8) / 0.3)
        else:
            base = min(BASE_DRAG_TRANSONIC, BASE_DRAG_K / (m * m))
        wave = newtonian * stagnation_cp(m) * min(1.0, max(0.0, (m - 0.9) / 0.3))  # none subsonic, on by Mach 1.2
        rows.append(
            {
                "mach": m,
                "ca0_nose": round(friction + base + wave, 4),
                "ca0_base": np.interp(m, list(base_first), list(base_first.values())),
            }
        )
    return pd.DataFrame(rows)


def write_csv(path: Path, header: list[str], df: pd.DataFrame) -> None:
    text = "".join(f"# {h}\n" for h in header) + df.to_csv(index=False, lineterminator="\n", float_format="%.6g")
    write_text(path, text)
    print(path.relative_to(ROOT))


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    v = rm.Vehicle.from_toml(OUT / "vehicle.toml")
    ca0 = ca0_table(v)
    write_csv(
        OUT / "ca0_vs_mach.csv",
        [
            "Zero-alpha axial force coefficient of the slim payload (examples/slim_payload/vehicle.toml; reference area pi d^2/4, d = 0.438 m).",
            f"DERIVED by scripts/make_slim_payload_data.py. ca0_nose = skin friction (Cf {CF_INCOMPRESSIBLE} turbulent on the {wetted_area_m2(v):.2f} m^2 wetted area, with",
            "the reference-temperature compressibility factor) + base drag (flat base: Hoerner ch. 3 and 16, 0.12 subsonic, 0.25 transonic,",
            "0.7/M^2 supersonic) + the modified-Newtonian wave drag of the spherically blunted 10 deg cone (nose radius 8 cm), faded in over",
            "Mach 0.9-1.2. ca0_base: base first, a flat face: the paper vehicle's values (built-in axial_force_ca0_base).",
        ],
        ca0,
    )
    v = rm.Vehicle.from_toml(OUT / "vehicle.toml")  # again: it reads the table just written

    tr = rm.trajectory(v, stop_altitude_m=TRAJ_STOP_ALTITUDE_M)
    k = int(round(TRAJ_EVERY_S / (tr.t_s.iloc[1] - tr.t_s.iloc[0])))
    cols = ["t_s", "altitude_m", "speed_m_s", "flight_path_deg", "mach", "qbar_pa", "density_kg_m3", "reynolds_per_m"]
    write_csv(
        OUT / "trajectory.csv",
        [
            "Nominal point-mass trajectory of the slim payload (docs/model.md section 2) from its entry state, every 1 s down to 3 km.",
            "DERIVED by scripts/make_slim_payload_data.py (reentry_mc.trajectory, step 0.2 s). Prepared as data in the columns a trajectory",
            "from a team's own tool would carry; `[trajectory] file` reads such a file in place of the point-mass model.",
        ],
        tr[cols].iloc[::k].reset_index(drop=True),
    )

    # Reynolds number per metre at each Mach number on the way down (after the peak Mach)
    after = tr.iloc[int(tr.mach.idxmax()) :]
    re_at = {
        m: float(np.interp(m, after.mach.to_numpy()[::-1], after.reynolds_per_m.to_numpy()[::-1])) for m in COEF_MACH
    }
    frames = []
    for m in COEF_MACH:
        s = rm.aero.static(v, COEF_ALPHA_DEG, m, reynolds_per_m=re_at[m])
        s["cmq"] = rm.aero.pitch_damping(v, COEF_ALPHA_DEG, m, reynolds_per_m=re_at[m]).cmq.to_numpy()
        s["reynolds_per_m"] = re_at[m]
        frames.append(s[["alpha_deg", "mach", "reynolds_per_m", "ca", "cn", "cm", "cmq"]])
    coef = pd.concat(frames, ignore_index=True).sort_values(["mach", "alpha_deg"], kind="stable")
    for c in ("ca", "cn", "cm"):  # cos^2(90 deg) and the trimmed C_m(90 deg) are zero, not 1e-33
        coef[c] = coef[c].where(coef[c].abs() > ROUNDING_ZERO, 0.0)
    x_cg = v.derived["x_cg_m"]
    write_csv(
        OUT / "coefficients.csv",
        [
            "Static and pitch-damping coefficients of the slim payload, long format: one row per (alpha_deg, mach).",
            f"Reference area pi d^2/4 and length d = 0.438 m; cm and cmq about the c.g., x = {x_cg:.4f} m from the nose; cm positive nose-up.",
            "DERIVED by scripts/make_slim_payload_data.py: this project's estimate (docs/model.md sections 3-4: slender body + viscous",
            "crossflow, Eq. 2 merged with slender-body/Newtonian C_mq), with one change from `reentry-mc aero`: each Mach number's",
            "coefficients at the Reynolds number per metre of the nominal trajectory at that Mach number (column reynolds_per_m; below",
            "the lowest Mach number the trajectory reaches, its last value),",
            "i.e. with the drag crisis of the crossflow. Stands for a team's wind-tunnel or CFD table (read by `[coefficients]`).",
        ],
        coef,
    )


if __name__ == "__main__":
    main()
