"""Dispersion specifications and reproducible sampling (the sampler layer).

A specification maps each dispersed parameter to a distribution::

    {"p0_dps": {"dist": "normal", "mean": 90.0, "std": 5.0},
     "separation_side": {"dist": "choice", "values": [1, -1], "probabilities": [0.5, 0.5]}}

(the same in TOML under ``[dispersions.<name>]``). Distributions: ``fixed`` (value),
``normal`` (mean, std), ``truncnormal`` (mean, std, low, high), ``uniform`` (low, high),
``lognormal`` (median, sigma: the standard deviation of ln x), ``choice`` (values,
probabilities).

What a specification leaves out (its ``base``):

- ``base = "default"`` (the default, for a file as for a mapping): a parameter it does
  not name keeps its **default spread** (:meth:`DispersionSpec.default`,
  ``docs/dispersions.md``). A file that lists only ``[dispersions.cs_scale]`` changes
  the spread of ``cs_scale`` and nothing else.
- ``base = "nominal"``: a parameter it does not name is fixed at the vehicle's nominal
  value.

A :class:`DispersionSpec` is always fully resolved: every parameter of
:data:`PARAMETERS` that applies to the vehicle has a distribution (``fixed`` at nominal
where none applies) and a source (``"default"``, ``"nominal"`` or where it was given),
and that full specification is what a results file's metadata stores. The parachute's
parameters (``parachute_*``, the last four) apply only to a vehicle with a
``[parachute]`` section: for any other vehicle the specification holds no entry for
them (and naming one is an error), its samples have no parachute columns. For a vehicle
with a parachute they are fixed at its nominal values unless a dispersions file gives
them a spread (the handbook factors have no default spread we could defend).

Reproducibility: the samples are drawn in fixed blocks of :data:`BLOCK_SIZE`; block b
uses the generator ``PCG64(SeedSequence(seed, spawn_key=(b,)))`` and every parameter,
in the fixed order of :data:`PARAMETERS`, draws one uniform per sample of the block,
mapped through the inverse CDF of its distribution. Sample i's inputs therefore depend
only on (seed, i), never on n, the chunk size, the thread count or the Dask workers;
and changing one parameter's distribution leaves the others' samples unchanged. The
uniforms are integer operations and an exact conversion (``Generator.random``); the
inverse CDFs and the c.g. offset's components are the core's (``reentry_core::sampling``,
with the core's own elementary functions), so a seed gives the same inputs, bit for bit,
on every machine.
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core, distributions
from .errors import InvalidParameterError, ReentryError, config_error, invalid, with_path
from .vehicle import Vehicle

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "DispersionSpec",
    "PARAMETERS",
    "applies",
    "applicable_parameters",
    "BLOCK_SIZE",
    "DISTRIBUTIONS",
    "BASES",
    "sample_inputs",
    "sobol_design",
    "sobol_problem",
    "sobol_size",
    "to_core_columns",
    "nominal_values",
    "default_toml",
    "describe",
]

#: Samples per random-number block (part of the reproducibility contract; never change
#: it without changing the file format version).
BLOCK_SIZE = 1024
#: What a specification leaves out: its default spread, or the nominal value.
BASES = ("default", "nominal")


@dataclass(frozen=True)
class Parameter:
    """A dispersible parameter: its unit, allowed range and meaning (from the core, their one home)."""

    name: str
    unit: str
    low: float
    high: float
    doc: str
    #: The vehicle section the parameter needs (``"parachute"``), None when every vehicle has it.
    requires: str | None = None


#: The dispersible parameters, in sampling order (defined in the core, ``limits.rs``).
PARAMETERS: tuple[Parameter, ...] = tuple(
    Parameter(p["name"], p["unit"], p["low"], p["high"], p["doc"], p["requires"]) for p in _core.parameters()
)
_BY_NAME = {p.name: p for p in PARAMETERS}


def applies(parameter: Parameter, vehicle: Vehicle) -> bool:
    """Whether ``parameter`` applies to ``vehicle`` (the parachute's need a ``[parachute]``)."""
    return parameter.requires is None or vehicle.has_section(parameter.requires)


def applicable_parameters(vehicle: Vehicle) -> list[str]:
    """The names of the parameters that apply to ``vehicle``, in sampling order."""
    return [p.name for p in PARAMETERS if applies(p, vehicle)]


#: Distribution names and their required fields.
DISTRIBUTIONS: dict[str, tuple[str, ...]] = {
    "fixed": ("value",),
    "normal": ("mean", "std"),
    "truncnormal": ("mean", "std", "low", "high"),
    "uniform": ("low", "high"),
    "lognormal": ("median", "sigma"),
    "choice": ("values", "probabilities"),
}


def nominal_values(vehicle: Vehicle) -> dict[str, float]:
    """The vehicle's nominal value of every parameter."""
    c = vehicle.config
    offset, angle = _core.cg_offset_polar(np.array([float(c["cg"]["dy_m"])]), np.array([float(c["cg"]["dz_m"])]))
    i = c["initial"]
    return {
        "cg_offset_m": float(offset[0]),
        "cg_offset_angle_deg": float(angle[0]),
        "cg_dx_m": 0.0,
        "clp": c["aero"]["clp"],
        "cnr": c["aero"]["cnr"],
        "separation_side": 1.0,
        "cs_scale": 1.0,
        "theta0_deg": i["theta_deg"],
        "psi0_deg": i["psi_deg"],
        "phi0_deg": i["phi_deg"],
        "phib0_deg": i["phib_deg"],
        "p0_dps": i["p_dps"],
        "q0_dps": i["q_dps"],
        "r0_dps": i["r_dps"],
        "mass_scale": 1.0,
        "drag_scale": 1.0,
        "density_scale": 1.0,
        "flight_path_deg": c["entry"]["flight_path_deg"],
        **_parachute_nominal(c.get("parachute")),
        "wind_scale": 1.0,
        "wind_direction_deg": 0.0,
    }


def _parachute_nominal(chute: Mapping[str, Any] | None) -> dict[str, float]:
    """The nominal values of the parachute's parameters (none without a ``[parachute]``)."""
    if chute is None:
        return {}
    return {
        "parachute_cds_m2": chute["cds_m2"],
        "parachute_cx": chute["cx"],
        "parachute_x1": chute["x1"],
        "parachute_fill_constant": chute["fill_constant"],
    }


def _bad(field: str, message: str) -> InvalidParameterError:
    """An InvalidParameterError for the dispersion key ``dispersions.<field>``."""
    e = InvalidParameterError(message)
    e.field, e.value, e.allowed = f"dispersions.{field}", "", ""
    return e


def _shown(v: Any) -> str:
    """A value as the user wrote it in TOML (``true``, ``"abc"``, ``[1, 2]``, ``nan``), not as Python prints it."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_shown(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{k} = {_shown(x)}" for k, x in v.items()) + " }"
    return str(v)


def _num(where: str, d: Mapping[str, Any], key: str) -> float:
    if key not in d:
        raise _bad(where, f"invalid dispersions.{where}: missing field {key} (allowed: a finite number)")
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise _bad(f"{where}.{key}", f"invalid dispersions.{where}.{key}: {_shown(v)} (allowed: a finite number)")
    return float(v)


def _check_dist(name: str, d: Any) -> dict[str, Any]:
    where = name
    if not isinstance(d, Mapping):
        raise _bad(where, f"invalid dispersions.{where}: {_shown(d)} (allowed: a table with 'dist' and its parameters)")
    kind = d.get("dist")
    if kind not in DISTRIBUTIONS:
        what = "missing field dist" if kind is None else _shown(kind)
        raise _bad(
            where if kind is None else f"{where}.dist",
            f"invalid dispersions.{where}{'' if kind is None else '.dist'}: {what} (allowed: {', '.join(DISTRIBUTIONS)})",
        )
    need = DISTRIBUTIONS[kind]
    extra = set(d) - set(need) - {"dist"}
    if extra:
        raise _bad(
            where,
            f"invalid dispersions.{where}: unknown field(s) {sorted(extra)} for dist {kind!r} (allowed: {list(need)})",
        )
    p = _BY_NAME[name]
    out: dict[str, Any] = {"dist": kind}
    if kind == "choice":
        vals, probs = d.get("values"), d.get("probabilities")
        if (
            not isinstance(vals, (list, tuple))
            or not vals
            or not isinstance(probs, (list, tuple))
            or len(probs) != len(vals)
        ):
            raise _bad(
                where,
                f"invalid dispersions.{where}: 'values' and 'probabilities' must be non-empty lists of equal length",
            )
        vals = [_num(where, {"v": v}, "v") for v in vals]
        probs = [_num(where, {"p": q}, "p") for q in probs]
        if any(q < 0 for q in probs):
            raise _bad(
                f"{where}.probabilities", f"invalid dispersions.{where}.probabilities: {probs} (allowed: each >= 0)"
            )
        if abs(sum(probs) - 1.0) > 1e-9:
            raise _bad(
                f"{where}.probabilities",
                f"invalid dispersions.{where}.probabilities: they sum to {sum(probs)} (allowed: sum = 1)",
            )
        out.update(values=vals, probabilities=probs)
        support = vals
    else:
        for k in need:
            out[k] = _num(where, d, k)
        if kind == "fixed":
            support = [out["value"]]
        elif kind in ("normal", "truncnormal"):
            if out["std"] < 0:
                raise _bad(f"{where}.std", f"invalid dispersions.{where}.std: {out['std']} (allowed: >= 0)")
            support = [out["mean"]]
            if kind == "truncnormal":
                lo, hi = out["low"], out["high"]
                if not lo <= hi:
                    raise _bad(
                        where, f"invalid dispersions.{where}: low {lo} > high {hi} (the bounds exclude everything)"
                    )
                if out["std"] == 0:
                    if not lo <= out["mean"] <= hi:
                        raise _bad(
                            where,
                            f"invalid dispersions.{where}: std 0 and mean {out['mean']} outside [{lo}, {hi}] (the bounds exclude everything)",
                        )
                else:
                    a, b = (lo - out["mean"]) / out["std"], (hi - out["mean"]) / out["std"]
                    if distributions.normal_sf(a) - distributions.normal_sf(b) < 1e-12:
                        raise _bad(
                            where,
                            f"invalid dispersions.{where}: bounds [{lo}, {hi}] hold no probability of N({out['mean']}, {out['std']}) (the bounds exclude everything)",
                        )
                support = [lo, hi]
            else:
                support = [out["mean"] - 6 * out["std"], out["mean"] + 6 * out["std"]]
        elif kind == "uniform":
            if not out["low"] <= out["high"]:
                raise _bad(
                    where,
                    f"invalid dispersions.{where}: low {out['low']} > high {out['high']} (the bounds exclude everything)",
                )
            support = [out["low"], out["high"]]
        elif kind == "lognormal":
            if out["median"] <= 0 or out["sigma"] < 0:
                raise _bad(
                    where,
                    f"invalid dispersions.{where}: median {out['median']} and sigma {out['sigma']} (allowed: median > 0, sigma >= 0)",
                )
            support = [out["median"] * math.exp(-6 * out["sigma"]), out["median"] * math.exp(6 * out["sigma"])]
    if name == "separation_side":
        if kind not in ("fixed", "choice") or any(v not in (-1.0, 0.0, 1.0) for v in support):
            raise _bad(
                where, f"invalid dispersions.{where}: allowed values are +1, -1 and 0 (dist 'fixed' or 'choice')"
            )
    elif kind not in ("normal", "lognormal") and any(not (p.low <= v <= p.high) for v in support):
        raise _bad(
            where,
            f"invalid dispersions.{where}: support {support} outside the allowed range [{p.low}, {p.high}] {p.unit}",
        )
    return out


_HEADER = re.compile(r"^\s*\[\s*([^\[\]]+?)\s*\]\s*(#.*)?$")
_KEY = re.compile(r"^\s*([A-Za-z0-9_\-\"'. ]+?)\s*=")


def _toml_key(text: str) -> list[str]:
    return [p.strip().strip("\"'") for p in text.split(".")]


def _line_of_field(text: str, field: str) -> int | None:
    """1-based line of the dispersion key ``field`` (``dispersions.NAME`` or
    ``dispersions.NAME.KEY``) in a dispersions file: the line of ``KEY = ...`` in
    ``[dispersions.NAME]`` (or a top-level ``[NAME]``), or of the inline table
    ``NAME = { ... }``; for a key the file lacks (a missing field), the line of its
    parameter's table. None when the file does not show it."""
    parts = field.split(".")
    if len(parts) < 2 or parts[0] != "dispersions":
        return None
    name, key = parts[1], (parts[2] if len(parts) > 2 else None)
    section: list[str] = []
    table_line = None
    for i, line in enumerate(text.splitlines(), start=1):
        m = _HEADER.match(line)
        if m:
            section = _toml_key(m.group(1))
            if section in (["dispersions", name], [name]):
                table_line = i
            continue
        m = _KEY.match(line)
        if not m:
            continue
        k = _toml_key(m.group(1))
        full = section + k
        if full[:1] != ["dispersions"]:
            full = ["dispersions"] + full
        if key is not None and full == ["dispersions", name, key]:
            return i
        if full == ["dispersions", name]:  # an inline table NAME = { ... }
            if key is None or re.search(rf"[{{,]\s*{re.escape(key)}\s*=", line):
                return i
            table_line = i
    return table_line


def _inverse_cdf(d: Mapping[str, Any], u: np.ndarray) -> np.ndarray:
    """The values that the uniforms ``u`` map to under the distribution ``d``: the core's
    inverse CDFs (``reentry_core::sampling``, the same bits on every machine)."""
    return _core.inverse_cdf(json.dumps(dict(d)), np.ascontiguousarray(u, dtype=np.float64))


def _default_spread(v: Vehicle) -> dict[str, dict[str, Any]]:
    """The default spread around the vehicle's nominal case (docs/dispersions.md says why)."""
    n = nominal_values(v)
    spread: dict[str, dict[str, Any]] = {
        # c.g. offset: balancing tolerance, 0.36 cm nominal, 1.2 mm (1 sigma), within 1 cm
        "cg_offset_m": {
            "dist": "truncnormal",
            "mean": n["cg_offset_m"],
            "std": 0.0012,
            "low": 0.0,
            "high": max(0.01, 2 * n["cg_offset_m"]),
        },
        "cg_offset_angle_deg": {"dist": "uniform", "low": -180.0, "high": 180.0},
        "cg_dx_m": {"dist": "normal", "mean": 0.0, "std": 0.01},
        "clp": {
            "dist": "truncnormal",
            "mean": n["clp"],
            "std": 0.2 * abs(n["clp"]),
            "low": 3.0 * n["clp"] if n["clp"] < 0 else -30.0,
            "high": 0.0,
        },
        "separation_side": {"dist": "choice", "values": [1.0, -1.0], "probabilities": [0.5, 0.5]},
        "cs_scale": {"dist": "lognormal", "median": 1.0, "sigma": 0.3},
        "theta0_deg": {"dist": "truncnormal", "mean": n["theta0_deg"], "std": 5.0, "low": -60.0, "high": 60.0},
        "phib0_deg": {"dist": "uniform", "low": 0.0, "high": 360.0},
        "p0_dps": {"dist": "normal", "mean": n["p0_dps"], "std": 5.0},
        "q0_dps": {"dist": "normal", "mean": 0.0, "std": 1.0},
        "r0_dps": {"dist": "normal", "mean": 0.0, "std": 1.0},
        "mass_scale": {"dist": "normal", "mean": 1.0, "std": 0.005},
        "drag_scale": {"dist": "normal", "mean": 1.0, "std": 0.05},
        "density_scale": {"dist": "normal", "mean": 1.0, "std": 0.05},
        "flight_path_deg": {"dist": "normal", "mean": n["flight_path_deg"], "std": 1.0},
    }
    if v.has_section("trajectory"):
        # a trajectory from a file does not respond to these: they stay at nominal
        for k in TRAJECTORY_PARAMETERS:
            del spread[k]
    return spread


#: The parameters that act through the point-mass trajectory: a vehicle whose trajectory
#: comes from a file (``[trajectory] file``) keeps them at nominal and refuses a spread.
TRAJECTORY_PARAMETERS = ("mass_scale", "drag_scale", "density_scale", "flight_path_deg")


def describe(d: Mapping[str, Any], unit: str = "-") -> str:
    """One distribution of a specification in words, with its unit (``"-"``: none).

    >>> describe({"dist": "uniform", "low": -180.0, "high": 180.0}, "deg")
    'uniform on [-180, 180] deg'
    >>> describe({"dist": "truncnormal", "mean": -10.0, "std": 2.0, "low": -30.0, "high": 0.0})
    'normal, mean -10, std 2, truncated to [-30, 0]'
    >>> describe({"dist": "lognormal", "median": 1.0, "sigma": 0.3})
    'lognormal, median 1, sigma of ln 0.3'
    >>> describe({"dist": "choice", "values": [1.0, -1.0], "probabilities": [0.5, 0.5]})
    '1 or -1, probabilities 0.5, 0.5'
    >>> describe({"dist": "fixed", "value": 0.0}, "deg/s")
    'fixed at 0 deg/s'
    """
    u = "" if unit in ("", "-", None) else f" {unit}"
    kind = d.get("dist")
    if kind == "fixed":
        return f"fixed at {d['value']:g}{u}"
    if kind == "normal":
        return f"normal, mean {d['mean']:g}{u}, std {d['std']:g}{u}"
    if kind == "truncnormal":
        return f"normal, mean {d['mean']:g}{u}, std {d['std']:g}{u}, truncated to [{d['low']:g}, {d['high']:g}]{u}"
    if kind == "uniform":
        return f"uniform on [{d['low']:g}, {d['high']:g}]{u}"
    if kind == "lognormal":
        return f"lognormal, median {d['median']:g}{u}, sigma of ln {d['sigma']:g}"
    if kind == "choice":
        values = [f"{v:g}" for v in d["values"]]
        head = ", ".join(values[:-1]) + f" or {values[-1]}" if len(values) > 1 else values[0]
        return f"{head}{u}, probabilities {', '.join(f'{p:g}' for p in d['probabilities'])}"
    return ", ".join(f"{k} = {v}" for k, v in d.items() if k != "dist")


def _degenerate(d: Mapping[str, Any]) -> bool:
    kind = d["dist"]
    return (
        kind == "fixed"
        or (kind in ("normal", "truncnormal") and d["std"] == 0)
        or (kind == "uniform" and d["low"] == d["high"])
        or (kind == "lognormal" and d["sigma"] == 0)
        or (kind == "choice" and sum(p > 0 for p in d["probabilities"]) <= 1)
    )


class DispersionSpec:
    """A validated, fully resolved dispersion specification.

    Parameters
    ----------
    spec : mapping, optional
        Parameter name -> distribution, for the parameters to set.
    base : {"default", "nominal"}
        What the parameters ``spec`` does not name get: their default spread
        (``"default"``) or their nominal value (``"nominal"``).
    vehicle : Vehicle, optional
        The vehicle whose nominal case centres the default spread and gives the nominal
        values (default: the paper vehicle).
    source : str
        How the given parameters are labelled in :attr:`sources` (e.g. the file path).

    Examples
    --------
    >>> from reentry_mc.dispersions import DispersionSpec
    >>> spec = DispersionSpec({"p0_dps": {"dist": "normal", "mean": 90.0, "std": 2.0}})
    >>> spec.sources["p0_dps"], spec.sources["cs_scale"], spec.sources["cnr"]
    ('given', 'default', 'nominal')
    >>> DispersionSpec({"p0_dps": {"dist": "normal", "mean": 90.0, "std": 2.0}}, base="nominal").dispersed
    ['p0_dps']
    """

    def __init__(
        self,
        spec: Mapping[str, Any] | None = None,
        *,
        base: str = "default",
        vehicle: Vehicle | None = None,
        source: str = "given",
    ):
        spec = {} if spec is None else spec
        if not isinstance(spec, Mapping):
            raise invalid("dispersions", type(spec).__name__, "a mapping of parameter -> distribution")
        if base not in BASES:
            raise invalid("dispersions.base", repr(base), " or ".join(repr(b) for b in BASES))
        unknown = [k for k in spec if k not in _BY_NAME]
        if unknown:
            raise invalid("dispersions parameter", repr(unknown[0]), ", ".join(_BY_NAME))
        given = {k: _check_dist(k, spec[k]) for k in _BY_NAME if k in spec}
        missing = [k for k in _BY_NAME if k not in given]
        # a parameter that needs a vehicle section (the parachute's) is left out when it is
        # neither given nor applicable; without a vehicle, the paper vehicle has none
        v = (
            vehicle
            if vehicle is not None
            else (Vehicle.paper() if any(_BY_NAME[k].requires is None for k in missing) else None)
        )
        if v is not None:
            for k in given:
                if not applies(_BY_NAME[k], v):
                    raise _bad(
                        k,
                        f"invalid dispersions.{k}: the vehicle has no [{_BY_NAME[k].requires}] section "
                        f"(allowed: the parameters of the vehicle's own sections)",
                    )
            missing = [k for k in missing if applies(_BY_NAME[k], v)]
            if v.has_section("trajectory"):
                for k in TRAJECTORY_PARAMETERS:
                    if k in given and not _degenerate(given[k]):
                        raise _bad(
                            k,
                            f"invalid dispersions.{k}: the vehicle's trajectory comes from a file ([trajectory] file = "
                            f"{v.config['trajectory']['file']!r}), which {k} cannot change (allowed: fixed at its nominal "
                            f"value, or a vehicle without [trajectory])",
                        )
        else:
            missing = [k for k in missing if _BY_NAME[k].requires is None]
        defaults: dict[str, dict[str, Any]] = {}
        nominal: dict[str, float] = {}
        if missing:
            # a parameter left missing needs no vehicle section, so v is the paper vehicle at least
            assert v is not None
            defaults = _default_spread(v) if base == "default" else {}
            nominal = nominal_values(v)
        self._spec: dict[str, dict[str, Any]] = {}
        self._sources: dict[str, str] = {}
        for k in _BY_NAME:
            if k not in given and k not in missing:
                continue
            if k in given:
                self._spec[k], self._sources[k] = given[k], source
            elif k in defaults:
                self._spec[k], self._sources[k] = _check_dist(k, defaults[k]), "default"
            else:
                self._spec[k], self._sources[k] = {"dist": "fixed", "value": float(nominal[k])}, "nominal"
        self._base = base

    @classmethod
    def default(cls, vehicle: Vehicle | None = None) -> DispersionSpec:
        """The default dispersions around the vehicle's nominal case (docs/dispersions.md)."""
        return cls({}, base="default", vehicle=vehicle)

    @classmethod
    def nominal(cls, vehicle: Vehicle | None = None) -> DispersionSpec:
        """No dispersion: every parameter fixed at the vehicle's nominal value."""
        return cls({}, base="nominal", vehicle=vehicle)

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str], vehicle: Vehicle | None = None) -> DispersionSpec:
        """Read a dispersions file: ``[dispersions.<name>]`` tables (or top-level tables)
        and an optional top-level ``base = "default" | "nominal"`` (default ``"default"``)."""
        path = os.fspath(path)
        try:
            with open(path, "rb") as f:
                raw = f.read()
            text = raw.decode("utf-8")
            data = tomllib.loads(text)
        except FileNotFoundError:
            raise config_error("dispersions", "no such file", path=path) from None
        except IsADirectoryError:
            raise config_error("dispersions", "is a directory, not a TOML file", path=path) from None
        except UnicodeDecodeError as e:
            raise config_error(
                "dispersions", f"not a UTF-8 text file ({e.reason} at byte {e.start})", path=path
            ) from None
        except tomllib.TOMLDecodeError as e:
            raise config_error("dispersions", f"not a valid TOML file ({e})", path=path) from None
        base = data.pop("base", "default")
        tables = data.get("dispersions", data)
        if "dispersions" in data and len(data) > 1:
            extra = sorted(set(data) - {"dispersions"})
            raise config_error(
                "dispersions", f"unknown top-level key(s) {extra} (allowed: base, [dispersions.<name>])", path=path
            )
        try:
            return cls(tables, base=base, vehicle=vehicle, source=path)
        except ReentryError as e:
            field = getattr(e, "field", None)
            line = _line_of_field(text, field) if isinstance(field, str) else None
            if line is not None and f"invalid {field}:" in str(e):
                e.args = (str(e).replace(f"invalid {field}:", f"invalid {field} (line {line}):", 1),)
                e.line = line
            raise with_path(e, path) from None

    @classmethod
    def from_metadata(cls, meta: Mapping[str, Any], vehicle: Vehicle | None = None) -> DispersionSpec:
        """The specification a results file was run with (format 1 files stored only the
        dispersed parameters; the others were at nominal)."""
        return cls(meta.get("dispersions") or {}, base="nominal", vehicle=vehicle, source="metadata")

    def to_dict(self) -> dict[str, Any]:
        """The full specification: every parameter with its distribution."""
        return copy.deepcopy(self._spec)

    @property
    def sources(self) -> dict[str, str]:
        """Where each parameter's distribution came from: ``"default"``, ``"nominal"`` or its source label."""
        return dict(self._sources)

    @property
    def base(self) -> str:
        return self._base

    def to_toml(self, path: str | os.PathLike[str] | None = None) -> str:
        """The full specification as TOML (``base = "nominal"``: it names every parameter)."""
        import tomli_w

        text = tomli_w.dumps({"base": "nominal", "dispersions": self._spec})
        if path is not None:
            from .results import write_text

            write_text(path, text)
        return text

    def to_json(self) -> str:
        return json.dumps(self._spec, sort_keys=True)

    @property
    def dispersed(self) -> list[str]:
        """Parameters with a non-degenerate distribution, in sampling order."""
        return [k for k, d in self._spec.items() if not _degenerate(d)]

    def summary(self) -> str:
        """One line: what is dispersed and where each spread came from."""
        disp = self.dispersed
        by_source: dict[str, list[str]] = {}
        for k in disp:
            by_source.setdefault(self._sources[k], []).append(k)
        parts = [f"{len(v)} default" if s == "default" else f"{', '.join(v)} from {s}" for s, v in by_source.items()]
        fixed = [k for k in self._spec if k not in disp]
        line = f"dispersions: {len(disp)} of {len(self._spec)} parameters dispersed ({'; '.join(parts) or 'none'})"
        if fixed:
            line += "; fixed: " + ", ".join(
                f"{k}" + ("" if self._sources[k] == "nominal" else f" ({self._sources[k]})") for k in fixed
            )
        return line

    def __eq__(self, other: object) -> bool:
        return isinstance(other, DispersionSpec) and self._spec == other._spec

    def __repr__(self) -> str:
        return (
            "DispersionSpec(" + ", ".join(f"{k}={d['dist']}" for k, d in self._spec.items() if not _degenerate(d)) + ")"
        )


def default_toml(vehicle: Vehicle | None = None) -> str:
    """The default dispersions as an editable TOML file: every parameter with its unit,
    meaning and allowed range as a comment (what ``reentry-mc dispersions`` prints)."""
    import tomli_w

    v = vehicle if vehicle is not None else Vehicle.paper()
    spec = DispersionSpec.default(v)
    lines = [
        f"# reentry-mc dispersions: the default spread around the nominal case of {v.name or 'the vehicle'!r}",
        "# (docs/dispersions.md gives the reason for each). Edit a table to change a spread.",
        '# base = "default": a parameter this file does not name keeps its default spread;',
        '# base = "nominal": it is fixed at the vehicle\'s nominal value instead.',
        "# Distributions: fixed (value), normal (mean, std), truncnormal (mean, std, low, high),",
        "# uniform (low, high), lognormal (median, sigma of ln x), choice (values, probabilities).",
        'base = "default"',
        "",
    ]
    for p in PARAMETERS:
        if p.name not in spec.sources:
            continue  # not a parameter of this vehicle (the parachute's without a [parachute])
        d = spec.to_dict()[p.name]
        unit = "" if p.unit == "-" else f", {p.unit}"
        state = "not dispersed by default" if spec.sources[p.name] == "nominal" else "default spread"
        lines.append(f"# {p.name}: {p.doc}{unit}; allowed [{p.low:g}, {p.high:g}]; {state}")
        lines.append(tomli_w.dumps({"dispersions": {p.name: d}}).strip())
        lines.append("")
    return "\n".join(lines)


def _block_uniforms(seed: int, block: int) -> np.ndarray:
    """(len(PARAMETERS), BLOCK_SIZE) uniforms in (0, 1) of one block."""
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(entropy=int(seed), spawn_key=(int(block),))))
    u = rng.random((len(PARAMETERS), BLOCK_SIZE))
    return np.where(u == 0.0, np.finfo(float).tiny, u)


def sample_inputs(spec: DispersionSpec, vehicle: Vehicle, seed: int, start: int, stop: int) -> dict[str, np.ndarray]:
    """The inputs of samples ``start <= i < stop``, in parameter units (``PARAMETERS``)."""
    if not (0 <= start <= stop):
        raise invalid("sample range", f"[{start}, {stop})", "0 <= start <= stop")
    nominal = nominal_values(vehicle)
    d = spec.to_dict()
    # every parameter keeps its row k of the block's uniforms, applicable to this vehicle or not
    out = {p.name: np.empty(stop - start) for p in PARAMETERS if p.name in d or p.name in nominal}
    b0, b1 = start // BLOCK_SIZE, (stop - 1) // BLOCK_SIZE if stop > start else start // BLOCK_SIZE - 1
    for b in range(b0, b1 + 1):
        u = _block_uniforms(seed, b)
        lo, hi = max(start, b * BLOCK_SIZE), min(stop, (b + 1) * BLOCK_SIZE)
        sl = slice(lo - b * BLOCK_SIZE, hi - b * BLOCK_SIZE)
        for k, p in enumerate(PARAMETERS):
            if p.name not in out:
                continue
            dist = d.get(p.name)
            vals = np.full(hi - lo, nominal[p.name]) if dist is None else _inverse_cdf(dist, u[k, sl])
            out[p.name][lo - start : hi - start] = vals
    return out


def sobol_problem(names) -> dict[str, Any]:
    """The SALib ``problem`` of a Sobol design: the parameters as uniform [0, 1] variables
    (the design lives on the unit hypercube; each column is mapped by its inverse CDF)."""
    names = [str(x) for x in names]
    return {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}


def _check_sobol_base(n_base) -> int:
    if (
        isinstance(n_base, bool)
        or not isinstance(n_base, (int, np.integer))
        or n_base < 1
        or (int(n_base) & (int(n_base) - 1))
    ):
        raise invalid("n_base", repr(n_base), "a power of 2 >= 1, e.g. 256")
    return int(n_base)


def sobol_size(n_dispersed: int, n_base: int, second_order: bool = False) -> int:
    """Rows of a Saltelli design: ``n_base * (D + 2)``, or ``n_base * (2 D + 2)`` with second order."""
    n_base = _check_sobol_base(n_base)
    return n_base * ((2 * n_dispersed + 2) if second_order else (n_dispersed + 2))


def sobol_design(
    spec: DispersionSpec, vehicle: Vehicle, seed: int, n_base: int, *, second_order: bool = False
) -> dict[str, np.ndarray]:
    """A Sobol' (Saltelli) design for variance-based sensitivity, in parameter units.

    The design over the D = ``len(spec.dispersed)`` dispersed parameters (in the order of
    ``spec.dispersed``) is ``SALib.sample.sobol.sample`` on the unit hypercube
    (scrambled, seeded with ``seed``); each column, kept away from 0 and 1, is mapped
    through its parameter's inverse CDF, so every marginal is the spec's distribution.
    Parameters that are not dispersed stay at their fixed or nominal value. Row i of the
    result is row i of the SALib design (``SALib.analyze.sobol.analyze`` needs the model
    outputs in that order). Deterministic in (spec, vehicle, seed, n_base, second_order).

    Returns the same columns as :func:`sample_inputs`, each of length
    ``n_base * (D + 2)`` (or ``n_base * (2 D + 2)`` with ``second_order``).
    """
    from SALib.sample import sobol as _salib_sobol

    n_base = _check_sobol_base(n_base)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise invalid("seed", repr(seed), "an integer >= 0")
    if not isinstance(spec, DispersionSpec):
        spec = DispersionSpec(spec)
    names = spec.dispersed
    if not names:
        raise invalid("dispersions", "no parameter dispersed", "at least one dispersed parameter for a Sobol design")
    if second_order and len(names) < 2:
        raise invalid("second_order", "True", "second-order indices need at least two dispersed parameters")
    problem = sobol_problem(names)
    u = _salib_sobol.sample(problem, n_base, calc_second_order=bool(second_order), scramble=True, seed=int(seed))
    u = np.clip(u, np.finfo(float).tiny, np.nextafter(1.0, 0.0))
    nominal = nominal_values(vehicle)
    d = spec.to_dict()
    rows = u.shape[0]
    out: dict[str, np.ndarray] = {}
    for p in PARAMETERS:
        if p.name in names:
            out[p.name] = np.ascontiguousarray(_inverse_cdf(d[p.name], u[:, names.index(p.name)]), dtype=np.float64)
        elif p.name in d:  # degenerate distribution: its single value
            out[p.name] = np.ascontiguousarray(_inverse_cdf(d[p.name], np.full(rows, 0.5)), dtype=np.float64)
        elif p.name in nominal:
            out[p.name] = np.full(rows, nominal[p.name])
    return out


def to_core_columns(inputs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Map parameter-unit inputs to the core's sample columns (SI, radians).

    The c.g. offset direction is measured from body z toward body y (the xi + phi_b of
    Eq. 5): ``cg_dy_m = r sin(angle)``, ``cg_dz_m = r cos(angle)``, by the core
    (``reentry_core::sampling::cg_offset_components``). The angles' conversion to radians
    is one IEEE multiplication by the double nearest pi/180 (``np.radians``, as the core's
    ``to_radians``): the same bits on every machine.
    """
    f = lambda x: np.ascontiguousarray(x, dtype=np.float64)  # noqa: E731
    dy, dz = _core.cg_offset_components(f(inputs["cg_offset_m"]), f(inputs["cg_offset_angle_deg"]))
    return {
        "cg_dx_m": f(inputs["cg_dx_m"]),
        "cg_dy_m": dy,
        "cg_dz_m": dz,
        "clp": f(inputs["clp"]),
        "cnr": f(inputs["cnr"]),
        "separation_side": f(inputs["separation_side"]),
        "cs_scale": f(inputs["cs_scale"]),
        "p0_rad_s": f(np.radians(inputs["p0_dps"])),
        "q0_rad_s": f(np.radians(inputs["q0_dps"])),
        "r0_rad_s": f(np.radians(inputs["r0_dps"])),
        "phi0_rad": f(np.radians(inputs["phi0_deg"])),
        "theta0_rad": f(np.radians(inputs["theta0_deg"])),
        "psi0_rad": f(np.radians(inputs["psi0_deg"])),
        "phib0_rad": f(np.radians(inputs["phib0_deg"])),
        "mass_scale": f(inputs["mass_scale"]),
        "drag_scale": f(inputs["drag_scale"]),
        "density_scale": f(inputs["density_scale"]),
        "flight_path_rad": f(np.radians(inputs["flight_path_deg"])),
        "wind_scale": f(inputs["wind_scale"]),
        "wind_direction_rad": f(np.radians(inputs["wind_direction_deg"])),
    }
