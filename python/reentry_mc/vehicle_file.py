"""The vehicle file for a user who brings a payload: its schema, a commented template, a check.

- :func:`schema`: the vehicle file's schema as the core defines it (every key with its
  type, unit, default, allowed range and meaning; the segment kinds; the table keys and
  the built-in tables): ``docs/vehicle_file.md`` is generated from it
  (``python scripts/make_vehicle_doc.py``);
- :func:`template_text`: a commented starting file (``reentry-mc vehicle --template``,
  :meth:`reentry_mc.Vehicle.template`), written from the same schema with the paper
  vehicle's values;
- :func:`check_vehicle`: the derived data of a vehicle (c.g. at trim, areas, inertia
  ratios, planform, fineness, static stability and trim angle at alpha = 90 deg) and the
  warnings a designer should read (``reentry-mc vehicle check``, :meth:`Vehicle.check`).

The model behind the numbers: docs/model.md sections 1 and 3.
"""

from __future__ import annotations

import json
import math
import textwrap
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _core

__all__ = ["schema", "template_text", "check_vehicle", "VehicleCheck", "CHECK_MACH"]

#: Mach numbers at which ``check`` evaluates the static aerodynamics at alpha = 90 deg:
#: the subsonic descent to the parachute, transonic, and the supersonic re-entry.
CHECK_MACH = (0.3, 0.6, 0.9, 1.2, 2.0, 5.0)

#: Half-step of the central difference dC_m/dalpha at 90 deg, deg (C_m is smooth there).
DCM_STEP_DEG = 0.5

#: Angle-of-attack step of the search for the trim angle (a sign change of C_m), deg.
TRIM_SEARCH_STEP_DEG = 0.25

#: A c.g. further than this fraction of the reference diameter from the trim point is
#: reported: the paper's design rule puts the c.g. at the trim point (a flat re-entry at 90 deg).
CG_TRIM_TOLERANCE_D = 0.01

#: A trim angle further than this from 90 deg is worth a warning, deg.
TRIM_ALPHA_TOLERANCE_DEG = 5.0

#: Ix or Iy below this fraction of a uniform solid cylinder's of the same length and
#: diameter would put most of the mass near the axis (Ix) or near the c.g. (Iy): worth
#: checking. Real payloads (a shell with decks) lie between about 0.5 and 1.2.
INERTIA_LOW_FRACTION = 0.25

_LINE = 96


def schema() -> dict[str, Any]:
    """The vehicle file's schema (a copy): ``sections``, ``keys``, ``segment_kinds``,
    ``table_keys``, ``builtin_tables``, ``table_forms``."""
    return _core.vehicle_schema()


# ---------------------------------------------------------------------------- template
def _toml_value(v: Any) -> str:
    """A TOML value on one line (inline tables and arrays included)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        r = repr(float(v)) if isinstance(v, float) else str(v)
        return r
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items() if x is not None) + " }"
    raise TypeError(f"no TOML form for {type(v).__name__}")


def _comment(text: str, indent: str = "") -> list[str]:
    return textwrap.wrap(text, width=_LINE, initial_indent=indent + "# ", subsequent_indent=indent + "# ")


def _key_comment(k: dict[str, Any]) -> str:
    unit = "" if k["unit"] == "-" else f"{k['unit']}; "
    if k.get("default") is not None:
        omitted = f"; default {_toml_value(k['default'])}"
    elif k.get("when_omitted"):
        omitted = f"; omitted: {k['when_omitted']}"
    else:
        omitted = ""
    return f"{k['doc']} [{unit}allowed: {k['allowed']}{omitted}]"


#: The commented example lines of the geometry section: one of each segment kind.
_SEGMENT_EXAMPLES = {
    "spherical_cap": '{ kind = "spherical_cap", radius_m = 0.15, length_m = 0.05 }',
    "cone": '{ kind = "cone", length_m = 1.0, diameter_m = 1.0 }',
    "frustum": '{ kind = "frustum", length_m = 0.8, diameter_m = 0.438 }',
    "cylinder": '{ kind = "cylinder", length_m = 2.6 }',
}


def template_text(config: dict[str, Any]) -> str:
    """A commented vehicle file holding ``config`` (the paper vehicle's, for the template):
    every key of the schema with its meaning, unit, allowed range and default, the
    segment kinds and the table forms; optional keys that ``config`` omits stay commented."""
    s = schema()
    out = [
        "# A reentry-mc vehicle file (TOML). The reference of every key: docs/vehicle_file.md; the model: docs/model.md.",
        "# Units are SI with angles in degrees, and each key's name carries its unit (_m, _kg, _kg_m2, _m_s, _s, _deg, _dps).",
        "# The values below are the paper vehicle's (reconstructed: docs/paper_vehicle.md). Replace them with your payload's,",
        "# then run:  reentry-mc vehicle check THIS_FILE",
    ]
    table_forms = {t["key"]: t for t in s["table_keys"]}
    builtins: dict[str, list[str]] = {}
    for b in s["builtin_tables"]:
        builtins.setdefault(b["key"], []).append(b["name"])
    for sec in s["sections"]:
        name = sec["name"]
        keys = [k for k in s["keys"] if k["section"] == name]
        values = config if name == "" else config.get(name, {})
        out.append("")
        absent = bool(name) and name not in config  # an optional section the configuration leaves out
        if name:
            out.append(f"# [{name}]" if absent else f"[{name}]")
            out += _comment(sec["doc"][0].upper() + sec["doc"][1:])
            if absent:
                out += _comment(
                    f"Optional: uncomment the [{name}] line and its keys to use it (the required ones, and any optional one you set)."
                )
        if name == "integration" and not absent:
            out += _comment(
                "These are the paper vehicle's steps, from its own step study; with your payload's values, check "
                'them with `reentry-mc vehicle steps THIS_FILE` (docs/convergence.md, "A vehicle\'s steps").'
            )
        if name == "aero":
            out += _comment(
                f"A table is {s['table_forms']}. A file path is relative to the folder of this file; a file's "
                "column names carry their units (an angle column ends in _deg). See docs/vehicle_file.md."
            )
        for k in keys:
            short = k["key"].rsplit(".", 1)[-1] if name else k["key"]
            out += _comment(_key_comment(k))
            t = table_forms.get(k["key"])
            if t is not None:
                names = ", ".join(builtins.get(k["key"], [])) or "none"
                out += _comment(
                    f"x: {t['x']} ({t['x_unit'] if t['x_unit'] != '-' else 'no unit'}; a file column such as "
                    f"{t['x_column']}); y: {t['y']}. Built-in: {names}."
                )
            if k["kind"] == "segments":
                out += _comment("Segment kinds (one table each, nose first):")
                for sk in s["segment_kinds"]:
                    out += _comment(f"{_SEGMENT_EXAMPLES.get(sk['kind'], sk['kind'])}: {sk['doc']}", indent="")
                segs = values.get(short, [])
                out.append(f"{short} = [")
                out += [f"    {_toml_value(seg)}," for seg in segs]
                out.append("]")
                continue
            if short in values and values[short] is not None:
                out.append(f"{short} = {_toml_value(values[short])}")
            else:
                out.append(f"# {short} = ...")
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------------------- check
@dataclass
class VehicleCheck:
    """What :func:`check_vehicle` found: ``derived`` (SI numbers, units in the names),
    ``at_90_deg`` (one row per Mach number of :data:`CHECK_MACH`: C_N(90), C_m(90) about
    the c.g., dC_m/dalpha per deg at 90 deg, the trim angle of attack), ``warnings``
    (sentences)."""

    name: str
    derived: dict[str, float]
    at_90_deg: list[dict[str, float]]
    warnings: list[str] = field(default_factory=list)
    steps_source: str = "the engine's defaults"
    #: The slow descent's long steps, as the steps line shows them ("" without).
    descent: str = ""
    #: The ``[trajectory]`` file's line (:attr:`reentry_mc.Vehicle.trajectory_summary`; None without one).
    trajectory: str | None = None

    def text(self) -> str:
        """The check as the command line prints it."""
        d = self.derived
        lines = [
            f"vehicle {self.name!r}: valid",
            f"geometry: length {d['length_m']:.4g} m, reference diameter d {d['reference_diameter_m']:.4g} m "
            f"(reference area {d['reference_area_m2']:.4g} m^2), base area {d['base_area_m2']:.4g} m^2, fineness l/d {d['fineness_ratio']:.4g}",
            f"planform: area {d['planform_area_m2']:.4g} m^2, centroid {d['planform_centroid_m']:.4g} m from the nose; "
            f"volume {d['volume_m3']:.4g} m^3, centroid {d['volume_centroid_m']:.4g} m",
            f"c.g.: {d['x_cg_m']:.4g} m from the nose ({d['x_cg_from_trim_m']:+.4g} m from the trim point at 90 deg, "
            f"{d['x_cg_trim_m']:.4g} m); radial offset {1000 * d['cg_offset_m']:.4g} mm",
            f"inertia: Ix {d['ix_kg_m2']:.4g}, Iy = Iz {d['iy_kg_m2']:.4g} kg m^2; Ix/Iy {d['ix_over_iy']:.4g}; radii of gyration "
            f"{d['radius_of_gyration_x_m']:.4g} m (roll), {d['radius_of_gyration_y_m']:.4g} m (pitch); against a uniform solid "
            f"cylinder of this length and diameter: Ix x{d['ix_over_solid_cylinder']:.3g}, Iy x{d['iy_over_solid_cylinder']:.3g}",
            f"crossflow: eta {d['eta_subsonic']:.4g} (subsonic, l/d {d['fineness_ratio']:.4g})",
            f"steps (default scheme): attitude {d['dt_s']:g} s{self.descent}, trajectory nodes {d['trajectory_dt_s']:g} s "
            f"({self.steps_source}; docs/convergence.md says how to choose them)",
            *([self.trajectory] if self.trajectory else []),
            "at alpha = 90 deg (subcritical crossflow drag; C_m about the c.g.; trim: where C_m = 0 with dC_m/dalpha < 0):",
            f"  {'Mach':>5}  {'C_N':>8}  {'C_m':>9}  {'dC_m/dalpha /deg':>17}  {'trim alpha deg':>14}",
        ]
        for r in self.at_90_deg:
            trim = "none" if math.isnan(r["alpha_trim_deg"]) else f"{r['alpha_trim_deg']:.2f}"
            lines.append(
                f"  {r['mach']:>5.2f}  {r['cn_90']:>8.4f}  {r['cm_90']:>+9.5f}  {r['dcm_dalpha_per_deg']:>+17.6f}  {trim:>14}"
            )
        lines += [f"warning: {w}" for w in self.warnings] or ["no warnings"]
        return "\n".join(lines) + "\n"


def _trim_alpha_deg(alpha_deg: np.ndarray, cm: np.ndarray) -> float:
    """The stable trim angle nearest 90 deg, NaN if none: where C_m goes from + to - (linear
    between grid points), or an end of the range that the moment drives the body to (C_m < 0
    next to 0 deg: nose first; C_m > 0 next to 180 deg: base first; C_m is 0 at both ends)."""
    s = np.sign(cm)
    found = [0.0] if cm[0] < 0 else []
    for i in np.nonzero((s[:-1] > 0) & (s[1:] <= 0))[0]:
        a0, a1, c0, c1 = alpha_deg[i], alpha_deg[i + 1], cm[i], cm[i + 1]
        found.append(float(a0 + (a1 - a0) * c0 / (c0 - c1)) if c0 != c1 else float(a0))
    if cm[-1] > 0:
        found.append(180.0)
    return min(found, key=lambda a: abs(a - 90.0)) if found else math.nan


def _table_x_range(spec: Any) -> tuple[float, float] | None:
    if isinstance(spec, str):
        x, _ = _core.builtin_table(spec)
    elif isinstance(spec, dict) and isinstance(spec.get("x"), list):
        x = np.asarray(spec["x"], dtype=float)
    else:
        return None
    return float(x[0]), float(x[-1])


def check_vehicle(v) -> VehicleCheck:
    """Derived data and warnings of the vehicle ``v`` (a :class:`reentry_mc.Vehicle`)."""
    cfg = v.config
    core = v.core
    d = dict(core.derived())
    m = cfg["mass"]
    mass, ix, iy = m["mass_kg"], m["ix_kg_m2"], m["iy_kg_m2"]
    length, dia = d["length_m"], d["reference_diameter_m"]
    r = dia / 2.0
    x_cg = d["x_cg_m"]
    ix_solid = mass * dia**2 / 8.0
    iy_solid = mass * (3.0 * r**2 + length**2) / 12.0
    ix_max = mass * r**2
    iy_max = mass * (x_cg * (length - x_cg) + r**2)
    offset = math.hypot(cfg["cg"]["dy_m"], cfg["cg"]["dz_m"])
    d.update(
        {
            "mass_kg": mass,
            "ix_kg_m2": ix,
            "iy_kg_m2": iy,
            "ix_over_iy": ix / iy,
            "radius_of_gyration_x_m": math.sqrt(ix / mass),
            "radius_of_gyration_y_m": math.sqrt(iy / mass),
            "ix_over_solid_cylinder": ix / ix_solid,
            "iy_over_solid_cylinder": iy / iy_solid,
            "ix_max_kg_m2": ix_max,
            "iy_max_kg_m2": iy_max,
            "x_cg_from_trim_m": x_cg - d["x_cg_trim_m"],
            "cg_offset_m": offset,
        }
    )
    d["dt_s"], d["trajectory_dt_s"] = core.default_steps()
    alpha = np.arange(TRIM_SEARCH_STEP_DEG, 180.0, TRIM_SEARCH_STEP_DEG)
    rows = []
    for mach in CHECK_MACH:
        probe = np.radians([90.0 - DCM_STEP_DEG, 90.0, 90.0 + DCM_STEP_DEG])
        c = core.static_coefficients(probe, np.full(3, mach), None, x_cg)
        sweep = core.static_coefficients(np.radians(alpha), np.full(alpha.size, mach), None, x_cg)
        rows.append(
            {
                "mach": mach,
                "cn_90": float(c["cn"][1]),
                "cm_90": float(c["cm"][1]),
                "dcm_dalpha_per_deg": float((c["cm"][2] - c["cm"][0]) / (2.0 * DCM_STEP_DEG)),
                "alpha_trim_deg": _trim_alpha_deg(alpha, sweep["cm"]),
            }
        )
    w: list[str] = []
    unstable = [r_ for r_ in rows if r_["dcm_dalpha_per_deg"] > 0.0]
    if unstable:
        at = ", ".join(f"{r_['mach']:g}" for r_ in unstable)
        worst = max(r_["dcm_dalpha_per_deg"] for r_ in unstable)
        w.append(
            f"statically unstable at alpha = 90 deg at Mach {at}: dC_m/dalpha up to {worst:+.4g} per deg about the c.g. "
            "(a restoring moment needs dC_m/dalpha < 0; the potential term of C_m changes sign when the volume is less "
            "than A_b (l - x_cg): check the c.g. and the geometry)"
        )
    if abs(d["x_cg_from_trim_m"]) > CG_TRIM_TOLERANCE_D * dia:
        side = "aft of" if d["x_cg_from_trim_m"] > 0 else "forward of"
        trims = [r_["alpha_trim_deg"] for r_ in rows]
        finite = [a for a in trims if not math.isnan(a)]
        span = (
            f"{min(finite):.1f}"
            if finite and min(finite) == max(finite)
            else f"{min(finite, default=0):.1f}-{max(finite, default=0):.1f}"
        )
        how = (
            " (base first)"
            if finite and min(finite) == 180.0
            else " (nose first)"
            if finite and max(finite) == 0.0
            else ""
        )
        where = (
            f"the vehicle trims at alpha = {span} deg{how} over Mach {CHECK_MACH[0]:g}-{CHECK_MACH[-1]:g}"
            if finite
            else "the vehicle has no stable trim angle"
        )
        w.append(
            f"the c.g. (x = {x_cg:.4g} m) is {abs(d['x_cg_from_trim_m']):.4g} m {side} the trim point at 90 deg "
            f"({d['x_cg_trim_m']:.4g} m, the planform centroid): {where} (the paper puts the c.g. at the trim point for a "
            "flat re-entry; omit cg.x_m to do so)"
        )
    far = [
        r_
        for r_ in rows
        if not math.isnan(r_["alpha_trim_deg"]) and abs(r_["alpha_trim_deg"] - 90.0) > TRIM_ALPHA_TOLERANCE_DEG
    ]
    if far and not any("trim point" in x for x in w):
        at = ", ".join(f"{r_['mach']:g}" for r_ in far)
        w.append(f"the trim angle departs from 90 deg by more than {TRIM_ALPHA_TOLERANCE_DEG:g} deg at Mach {at}")
    if ix > iy:
        w.append(
            f"Ix = {ix:.4g} kg m^2 exceeds Iy = {iy:.4g} kg m^2: unusual for a body of fineness {d['fineness_ratio']:.3g} "
            "(the long axis becomes the axis of largest inertia, the stable spin axis, which changes the flat-spin "
            "question); check the inertias"
        )
    # (an Ix above m (d/2)^2 or an Iy above m (x_cg (l - x_cg) + (d/2)^2) is impossible: the
    # core refuses such a vehicle, naming the bound; here only the merely unusual ones)
    if ix < INERTIA_LOW_FRACTION * ix_solid:
        w.append(
            f"Ix = {ix:.4g} kg m^2 is {ix / ix_solid:.2g} times a uniform solid cylinder's m d^2/8 = {ix_solid:.4g} kg m^2: "
            "most of the mass near the axis; check the inertias"
        )
    if iy < INERTIA_LOW_FRACTION * iy_solid:
        w.append(
            f"Iy = {iy:.4g} kg m^2 is {iy / iy_solid:.2g} times a uniform solid cylinder's m (3 r^2 + l^2)/12 = "
            f"{iy_solid:.4g} kg m^2: most of the mass near the c.g.; check the inertias"
        )
    eta_range = _table_x_range(cfg["aero"].get("eta_table", "eta_vs_fineness"))
    if eta_range and not (eta_range[0] <= d["fineness_ratio"] <= eta_range[1]):
        w.append(
            f"the fineness l/d = {d['fineness_ratio']:.3g} lies outside the eta table's {eta_range[0]:g}-{eta_range[1]:g}: "
            "eta is held at the table's end value"
        )
    own = cfg.get("integration") or {}
    source = (
        "the vehicle's [integration]"
        if own.get("dt_s") is not None or own.get("trajectory_dt_s") is not None
        else "the engine's defaults"
    )
    r = own.get("descent_long_step_below_r_dps")
    m = _core.limits()["descent_step_multiplier"]["default"]
    descent = "" if r is None else f" ({m:g} x in the slow descent while |r| < {r:g} deg/s)"
    return VehicleCheck(
        name=v.name,
        derived=d,
        at_90_deg=rows,
        warnings=w,
        steps_source=source,
        descent=descent,
        trajectory=v.trajectory_summary,
    )
