"""Studies: a study file and its points (the configuration layer of a study).

A study asks two questions that one run cannot: which design passes (the designer's
choices, the **design axes**), and does the verdict survive what nobody knows (the
model-form uncertainty, the **epistemic axes**). Every point of a study is an ordinary
dispersion run (a vehicle, a dispersion specification, the seed and n of the study), and
every point runs on the **same aleatory samples**: sample i has the same uniforms at every
point (:func:`reentry_mc.dispersions.sample_inputs` maps (seed, i) to uniforms and each
parameter's uniforms through its inverse CDF), so the rows of one point are those of
``reentry-mc run`` on that point's vehicle and dispersions, and two points differ on
paired samples (common random numbers).

The study file (TOML; docs/studies.md is its reference)::

    [study]
    vehicle = "vehicle.toml"            # optional: the built-in paper vehicle without it
    dispersions = "dispersions.toml"    # optional: the default dispersions without it
    n = 2048                            # aleatory samples per point
    seed = 0
    model = "7state"                    # optional, and so are scheme, dt_s, trajectory_dt_s
    grid = "product"                    # how the design axes combine: "product" or "zip"

    [design.deploy_altitude]            # a design axis: a key and its values
    key = "deployment.altitude_m"
    values = [3500.0, 4572.0, 6000.0]

    [design.roll_device]
    key = "aero.roll_device"
    values = [false, true]

    [epistemic.side_force]              # alternatives: each a named group of keys
    alternatives = [
      { name = "paper-calibrated", "aero.side_force_table" = "cylinder_cs_vs_re_paper", "aero.side_force_fade_mach" = [0.4, 1.0] },
      { name = "smooth cylinder", "aero.side_force_table" = "cylinder_cs_vs_re_smooth", "aero.side_force_fade_mach" = [0.4, 0.5] },
    ]

    [epistemic.cs_spread]               # an interval, sampled by a scrambled Sobol' or LHS design
    key = "dispersions.cs_scale.sigma"
    min = 0.25
    max = 0.6

    [epistemic]
    points = 8                          # interval points (times every combination of alternatives)
    sampling = "sobol"                  # or "lhs"

A key is a vehicle file's dotted key (``aero.roll_device``, ``deployment.altitude_m``;
docs/vehicle_file.md) or ``dispersions.<parameter>.<field>`` for a field of one
parameter's distribution (``dispersions.cs_scale.sigma``), ``dispersions.<parameter>.dist``
for another distribution, or ``dispersions.<parameter>`` for a whole distribution table.
A table key takes a built-in table's name or a CSV file (``{ file = "cs.csv", x = "re",
y = "cs" }``, relative to the study file), as in a vehicle file. Design axes also take
``alternatives`` (a parachute: several keys chosen together).

:meth:`Study.from_toml` resolves and validates everything before anything runs: every
point's vehicle (by the core's own validation) and dispersion specification. Bad input is a
:class:`~reentry_mc.errors.ConfigError` naming the study file, the axis and its line: a key
that does not exist (with the closest valid key), a value outside its allowed range (with
the point and the axis), an empty axis, a key in two axes, an alternative without a name,
more than :data:`MAX_POINTS` points.

The points: design point d (the product, or the zip, of the design axes, the first axis
slowest) and epistemic point e (every combination of the alternatives, each with every
interval point) make point ``d * E + e`` of the study's ``D x E`` points.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import itertools
import json
import math
import os
import re
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from . import _core
from .dispersions import DISTRIBUTIONS, PARAMETERS, DispersionSpec
from .engine import check_model, check_scheme, check_steps
from .errors import ReentryError, config_error
from .runspec import RunSpec
from .vehicle import TRIGGER_KEYS, Vehicle

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "Study",
    "Axis",
    "PointSettings",
    "StudyPoint",
    "MAX_POINTS",
    "GRIDS",
    "SAMPLINGS",
    "DISPERSIONS_PREFIX",
    "study_keys",
    "point_label",
    "labels_of",
]

#: The most points a study may have (design points x epistemic points): beyond it a study
#: file is more likely a mistake (an axis of the wrong length) than a plan.
MAX_POINTS = 10_000
#: How the design axes combine: every combination (``product``) or value by value (``zip``).
GRIDS = ("product", "zip")
#: The space-filling designs of the interval axes (scipy.stats.qmc): a scrambled Sobol'
#: sequence (a power-of-two number of points keeps its balance) or a Latin hypercube.
SAMPLINGS = ("sobol", "lhs")
#: Prefix of the keys of a point's dispersion specification.
DISPERSIONS_PREFIX = "dispersions."
#: The keys of the ``[study]`` table.
STUDY_SETTINGS = ("name", "vehicle", "dispersions", "n", "seed", "model", "scheme", "dt_s", "trajectory_dt_s", "grid")
#: The settings of the ``[epistemic]`` table (every other entry is an axis).
EPISTEMIC_SETTINGS = ("points", "sampling", "seed")
#: Sections whose data a file key names (``trajectory.file``): setting the file drops the data read from the old one.
_FILE_SECTIONS = {"trajectory": "columns", "coefficients": "data"}


@dataclass(frozen=True)
class Axis:
    """One axis of a study: a design choice or an epistemic (model-form) uncertainty.

    ``kind``: ``"values"`` (one key, a list of values), ``"alternatives"`` (named groups of
    keys) or ``"interval"`` (one numeric key between ``low`` and ``high``, epistemic only).
    ``levels``: for values and alternatives, one ``{key: value}`` per level, with its label
    in ``labels`` (the value, or the alternative's name)."""

    name: str
    role: str
    kind: str
    keys: tuple[str, ...]
    labels: tuple[Any, ...] = ()
    levels: tuple[dict, ...] = ()
    low: float | None = None
    high: float | None = None
    line: int | None = None

    @property
    def where(self) -> str:
        """The axis as the study file names it (``design.deploy_altitude``)."""
        return f"{self.role}.{self.name}"

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"name": self.name, "role": self.role, "kind": self.kind, "keys": list(self.keys)}
        if self.kind == "interval":
            d.update(min=self.low, max=self.high)
        else:
            d.update(labels=list(self.labels), levels=[dict(x) for x in self.levels])
        return d


@dataclass(frozen=True)
class PointSettings:
    """A design point or an epistemic point: its index, the label of each of its axes
    (``{axis: value or alternative name}``) and the keys it sets (``{key: value}``)."""

    index: int
    labels: dict[str, Any]
    settings: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        return {"index": self.index, "labels": dict(self.labels), "settings": copy.deepcopy(self.settings)}


@dataclass(frozen=True)
class StudyPoint:
    """One point of a study: an ordinary dispersion run (its vehicle, its fully resolved
    dispersion specification and its steps), at design point ``design_point`` and epistemic
    point ``epistemic_point``."""

    index: int
    design_point: int
    epistemic_point: int
    vehicle: Vehicle
    spec: DispersionSpec
    dt_s: float
    trajectory_dt_s: float


def point_label(labels: Mapping[str, Any]) -> str:
    """``deploy_altitude = 3500, roll_device = false`` (``base`` for a point without axes)."""
    if not labels:
        return "base"
    return ", ".join(f"{k} = {_label_text(v)}" for k, v in labels.items())


def labels_of(study: Mapping[str, Any], kind: str, index: int) -> dict[str, Any]:
    """The labels of design (``kind="design"``) or epistemic point ``index`` of a study's
    metadata, in the order of its axes in the study file (the metadata's JSON sorts them)."""
    labels = study[f"{kind}_points"][int(index)]["labels"]
    names = [a["name"] for a in study[f"{kind}_axes"]]
    return {k: labels[k] for k in names if k in labels} | {k: v for k, v in labels.items() if k not in names}


def _label_text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_label_text(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return str(v.get("file", "table"))
    return str(v)


def study_keys() -> list[str]:
    """Every key a study axis may set: the vehicle file's dotted keys (docs/vehicle_file.md)
    and ``dispersions.<parameter>`` (with ``.dist`` and each distribution field)."""
    keys = [k["key"] for k in _core.vehicle_schema()["keys"]]
    fields = sorted({f for need in DISTRIBUTIONS.values() for f in need} | {"dist"})
    for p in PARAMETERS:
        keys.append(f"{DISPERSIONS_PREFIX}{p.name}")
        keys += [f"{DISPERSIONS_PREFIX}{p.name}.{f}" for f in fields]
    return keys


def _header_line(text: str, table: str) -> int | None:
    """1-based line of the ``[table]`` header (``design.deploy_altitude``) in the study file."""
    pat = re.compile(r"^\s*\[\s*" + r"\s*\.\s*".join(re.escape(p) for p in table.split(".")) + r"\s*\]")
    for i, line in enumerate(text.splitlines(), start=1):
        if pat.match(line):
            return i
    return None


def _key_line(text: str, table: str, key: str) -> int | None:
    """1-based line of ``key = ...`` inside ``[table]``."""
    start = _header_line(text, table)
    if start is None:
        return None
    lines = text.splitlines()
    for i in range(start, len(lines)):
        line = lines[i]
        if re.match(r"^\s*\[", line):
            return None
        if re.match(rf"^\s*[\"']?{re.escape(key)}[\"']?\s*=", line):
            return i + 1
    return None


class _Errors:
    """ConfigErrors naming the study file, the table and its line."""

    def __init__(self, path: str | None, text: str):
        self.path, self.text = path, text

    def __call__(self, key: str | None, reason: str, *, table: str | None = None, sub: str | None = None):
        line = None
        if self.text and table:
            line = _key_line(self.text, table, sub) if sub else _header_line(self.text, table)
        return config_error("study", reason, key=key, line=line, path=self.path)


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(float(x))


def _check_key(key: Any, err: _Errors, where: str, valid: Sequence[str]) -> str:
    if not isinstance(key, str) or not key:
        raise err(where, f"invalid key {key!r} (allowed: a vehicle file key such as aero.roll_device)", table=where)
    if key in valid:
        return key
    close = difflib.get_close_matches(key, valid, n=1, cutoff=0.5)
    hint = f"the closest valid key is {close[0]!r}" if close else "no valid key is close"
    raise err(
        where,
        f"unknown key {key!r} ({hint}; allowed: a vehicle file key of docs/vehicle_file.md, or "
        "dispersions.<parameter>.<field>)",
        table=where,
    )


def _parse_axis(role: str, name: str, body: Any, err: _Errors, valid: Sequence[str]) -> dict[str, Any]:
    """The raw axis of ``[role.name]``, checked for its form (values, alternatives or interval)."""
    where = f"{role}.{name}"
    if not isinstance(body, Mapping):
        raise err(where, f"invalid axis {body!r} (allowed: a table with key and values, or alternatives)")
    forms = [f for f in ("values", "alternatives", "min") if f in body]
    allowed = {"values": {"key", "values"}, "alternatives": {"alternatives"}, "min": {"key", "min", "max"}}
    if role == "design" and "min" in body:
        raise err(
            where,
            "a design axis takes a key and its values, or alternatives (an interval [min, max] is an epistemic axis)",
            table=where,
        )
    if len(forms) != 1:
        what = (
            "key and values, or alternatives"
            if role == "design"
            else "key and values, alternatives, or key, min and max"
        )
        raise err(where, f"an axis takes one of: {what}", table=where)
    form = forms[0]
    extra = sorted(set(body) - allowed[form])
    if extra:
        raise err(f"{where}.{extra[0]}", f"unknown entry (allowed: {', '.join(sorted(allowed[form]))})", table=where)
    if form == "values":
        key = _check_key(body.get("key"), err, where, valid)
        values = body["values"]
        if not isinstance(values, list) or not values:
            raise err(
                f"{where}.values", "empty axis (allowed: a list of at least one value)", table=where, sub="values"
            )
        return {"kind": "values", "keys": (key,), "labels": tuple(values), "levels": tuple({key: v} for v in values)}
    if form == "alternatives":
        alts = body["alternatives"]
        if not isinstance(alts, list) or not alts:
            raise err(
                f"{where}.alternatives",
                "empty axis (allowed: a list of at least one alternative { name = ..., KEY = VALUE, ... })",
                table=where,
                sub="alternatives",
            )
        labels, levels, keys = [], [], []
        for i, a in enumerate(alts):
            if not isinstance(a, Mapping):
                raise err(
                    f"{where}.alternatives[{i}]",
                    f"invalid alternative {a!r} (allowed: a table {{ name = ..., KEY = VALUE, ... }})",
                    table=where,
                )
            nm = a.get("name")
            if not isinstance(nm, str) or not nm.strip():
                raise err(
                    f"{where}.alternatives[{i}]",
                    'an alternative without a name (allowed: name = "..." in every alternative)',
                    table=where,
                )
            if nm in labels:
                raise err(f"{where}.alternatives[{i}]", f"the name {nm!r} is given to two alternatives", table=where)
            group = {}
            for k, v in a.items():
                if k == "name":
                    continue
                group[_check_key(k, err, where, valid)] = v
            if not group:
                raise err(f"{where}.alternatives[{i}]", f"the alternative {nm!r} sets no key", table=where)
            labels.append(nm)
            levels.append(group)
            keys += [k for k in group if k not in keys]
        return {"kind": "alternatives", "keys": tuple(keys), "labels": tuple(labels), "levels": tuple(levels)}
    key = _check_key(body.get("key"), err, where, valid)
    # any TOML value until _is_number has checked it
    lo: Any = body.get("min")
    hi: Any = body.get("max")
    for k, v in (("min", lo), ("max", hi)):
        if not _is_number(v):
            raise err(f"{where}.{k}", f"invalid {k} {v!r} (allowed: a finite number)", table=where, sub=k)
    if not float(lo) < float(hi):
        raise err(where, f"min {lo} is not below max {hi} (allowed: min < max)", table=where)
    return {"kind": "interval", "keys": (key,), "low": float(lo), "high": float(hi)}


def _overlap(a: str, b: str) -> bool:
    """Two keys that set the same thing: equal, or one a table the other lies in."""
    return a == b or a.startswith(b + ".") or b.startswith(a + ".")


def _apply_vehicle(config: dict[str, Any], settings: Mapping[str, Any]) -> dict[str, Any]:
    """The vehicle configuration with the vehicle keys of ``settings`` set."""
    cfg = copy.deepcopy(config)
    for key, value in settings.items():
        if key.startswith(DISPERSIONS_PREFIX):
            continue
        if "." not in key:
            cfg[key] = copy.deepcopy(value)
            continue
        section, name = key.split(".", 1)
        if not isinstance(cfg.get(section), dict):
            cfg[section] = {}
        sec = cfg[section]
        if section == "deployment" and name == "trigger" and isinstance(value, str) and value in TRIGGER_KEYS:
            # another trigger reads another threshold key: the base's one goes unless the point sets it
            keep = TRIGGER_KEYS[value]
            for k in set(TRIGGER_KEYS.values()) - {keep}:
                if f"deployment.{k}" not in settings:
                    sec.pop(k, None)
        if section in _FILE_SECTIONS and name == "file":
            sec.pop(_FILE_SECTIONS[section], None)
        sec[name] = copy.deepcopy(value)
    return cfg


def _apply_dispersions(
    tables: Mapping[str, Any], base: str, full: DispersionSpec, settings: Mapping[str, Any]
) -> dict[str, Any] | None:
    """The dispersion tables of a point: the study's, with the ``dispersions.*`` keys of
    ``settings`` applied (None when it sets none). A field changes that one field of the
    parameter's distribution (the study's, else its resolved one: the default spread or the
    nominal value); ``.dist`` starts a new distribution whose fields the point sets too."""
    over = {k[len(DISPERSIONS_PREFIX) :]: v for k, v in settings.items() if k.startswith(DISPERSIONS_PREFIX)}
    if not over:
        return None
    out = copy.deepcopy(dict(tables))
    resolved = full.to_dict()
    by_param: dict[str, dict[str | None, Any]] = {}
    for k, v in over.items():
        p, _, f = k.partition(".")
        by_param.setdefault(p, {})[f or None] = v
    for p, fields in by_param.items():
        if None in fields:
            whole = fields.pop(None)
            start = copy.deepcopy(dict(whole)) if isinstance(whole, Mapping) else whole
        else:
            start = copy.deepcopy(out.get(p) or resolved.get(p) or {})
        if isinstance(start, dict):
            if "dist" in fields and fields["dist"] != start.get("dist"):
                start = {"dist": fields["dist"]}
            start.update({f: copy.deepcopy(v) for f, v in fields.items()})
        out[p] = start
    return out


def _table_files(value: Any, base_dir: str) -> list[str]:
    """The CSV files a value names (``{ file = ... }``), resolved against ``base_dir``."""
    if isinstance(value, Mapping):
        f = value.get("file")
        return [os.path.join(base_dir, f)] if isinstance(f, str) else []
    return []


def _interval_points(axes: list[Axis], points: int, sampling: str, seed: int) -> list[list[float]]:
    """``points`` points of the interval axes in their boxes: a scrambled Sobol' sequence
    (scipy.stats.qmc.Sobol, Owen-type scrambling) or a Latin hypercube
    (scipy.stats.qmc.LatinHypercube), seeded by ``seed``, sorted."""
    from scipy.stats import qmc

    d = len(axes)
    if sampling == "sobol":
        u = qmc.Sobol(d, scramble=True, seed=seed).random_base2(int(round(math.log2(points))))
    else:
        u = qmc.LatinHypercube(d, seed=seed).random(points)
    boxes: list[tuple[float, float]] = []
    for a in axes:
        assert a.low is not None and a.high is not None  # an interval axis has both
        boxes.append((a.low, a.high))
    # in increasing order (of the first axis, then the next): the epistemic points' indices then
    # follow the interval, whatever the design's own order
    return sorted([lo + (hi - lo) * float(x) for (lo, hi), x in zip(boxes, row)] for row in u)


def _int_setting(raw: Mapping[str, Any], key: str, default: int | None, low: int, err: _Errors, table: str) -> int:
    v = raw.get(key, default)
    if v is None or isinstance(v, bool) or not isinstance(v, int) or v < low:
        raise err(f"{table}.{key}", f"invalid value {v!r} (allowed: an integer >= {low})", table=table, sub=key)
    return int(v)


class Study:
    """A study, resolved and validated: its axes, its design and epistemic points, and
    every point's vehicle, dispersion specification and steps.

    Build it with :meth:`from_toml` (a study file) or :meth:`from_dict` (the same content
    as nested dicts); :func:`reentry_mc.run_study` runs it.

    Attributes
    ----------
    name, source : str
        The study's name and the file it was read from (None in memory).
    n, seed : int
        Aleatory samples per point, and their seed (every point on the same samples).
    model, scheme : str
        The equations of motion and the numerical scheme of every point.
    design_axes, epistemic_axes : tuple of Axis
    design_points, epistemic_points : list of PointSettings
    points : list of StudyPoint
        Point ``d * len(epistemic_points) + e`` is design point d at epistemic point e.
    inputs : list of str
        The files the study reads (the study file, the vehicle and dispersions files, the
        tables it names): no output ever replaces one.

    Examples
    --------
    >>> s = Study.from_dict({"study": {"n": 8}, "design": {"roll": {"key": "aero.roll_device", "values": [False, True]}}})
    >>> len(s.points), s.design_points[1].labels
    (2, {'roll': True})
    """

    def __init__(
        self,
        *,
        name: str,
        source: str | None,
        n: int,
        seed: int,
        model: str,
        scheme: str,
        grid: str,
        design_axes: Sequence[Axis],
        epistemic_axes: Sequence[Axis],
        design_points: Sequence[PointSettings],
        epistemic_points: Sequence[PointSettings],
        points: Sequence[StudyPoint],
        epistemic_sampling: Mapping[str, Any],
        base_vehicle: Vehicle,
        base_spec: DispersionSpec,
        vehicle_source: str | None,
        dispersions_source: str | None,
        inputs: Sequence[str],
        steps: Mapping[str, float | None],
    ):
        self.name = name
        self.source = source
        self.n = n
        self.seed = seed
        self.model = model
        self.scheme = scheme
        self.grid = grid
        self.design_axes = tuple(design_axes)
        self.epistemic_axes = tuple(epistemic_axes)
        self.design_points = list(design_points)
        self.epistemic_points = list(epistemic_points)
        self.points = list(points)
        self.epistemic_sampling = dict(epistemic_sampling)
        self.base_vehicle = base_vehicle
        self.base_spec = base_spec
        self.vehicle_source = vehicle_source
        self.dispersions_source = dispersions_source
        self.inputs = list(inputs)
        self.steps = dict(steps)
        self._identity: str | None = None

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> Study:
        """Read and resolve a study file (relative paths in it: to its folder)."""
        path = os.fspath(path)
        try:
            with open(path, "rb") as f:
                raw = f.read()
        except FileNotFoundError:
            raise config_error("study", "no such file", path=path) from None
        except IsADirectoryError:
            raise config_error("study", "is a directory, not a study TOML file", path=path) from None
        try:
            text = raw.decode("utf-8")
            data = tomllib.loads(text)
        except UnicodeDecodeError as e:
            raise config_error("study", f"not a UTF-8 text file ({e.reason} at byte {e.start})", path=path) from None
        except tomllib.TOMLDecodeError as e:
            m = re.search(r"line (\d+)", str(e))
            raise config_error(
                "study", f"not a valid TOML file ({e})", line=int(m.group(1)) if m else None, path=path
            ) from None
        return cls.from_dict(data, base_dir=os.path.dirname(os.path.abspath(path)), source=path, text=text)

    @classmethod
    def from_dict(
        cls,
        data: Mapping[str, Any],
        *,
        base_dir: str | os.PathLike[str] | None = None,
        source: str | None = None,
        text: str = "",
    ) -> Study:
        """Resolve a study from the content of a study file (nested dicts); relative paths
        are read against ``base_dir`` (default: the working directory)."""
        folder = os.fspath(base_dir) if base_dir is not None else os.getcwd()
        err = _Errors(source, text)
        if not isinstance(data, Mapping):
            raise err(None, "a study file holds a [study] table and [design.*] / [epistemic.*] axes")
        extra = sorted(set(data) - {"study", "design", "epistemic"})
        if extra:
            raise err(extra[0], "unknown top-level table (allowed: [study], [design.<axis>], [epistemic.<axis>])")
        st = data.get("study", {})
        if not isinstance(st, Mapping):
            raise err("study", "invalid [study] (allowed: a table)")
        for k in st:
            if k not in STUDY_SETTINGS:
                close = difflib.get_close_matches(k, STUDY_SETTINGS, n=1)
                hint = f"; the closest is {close[0]!r}" if close else ""
                raise err(
                    f"study.{k}", f"unknown key (allowed: {', '.join(STUDY_SETTINGS)}{hint})", table="study", sub=k
                )
        if "n" not in st:
            raise err("study.n", "missing (allowed: the aleatory samples per point, an integer >= 1)", table="study")
        n = _int_setting(st, "n", None, 1, err, "study")
        seed = _int_setting(st, "seed", 0, 0, err, "study")
        try:
            model = check_model(st.get("model", "7state"))
            scheme = check_scheme(st.get("scheme"))
        except ReentryError as e:
            k = "model" if "model" in str(e) else "scheme"
            raise err(f"study.{k}", str(e), table="study", sub=k) from None
        grid = st.get("grid", "product")
        if grid not in GRIDS:
            raise err("study.grid", f"invalid value {grid!r} (allowed: {', '.join(GRIDS)})", table="study", sub="grid")
        inputs: list[str] = [] if source is None else [source]
        vehicle_source = None
        if st.get("vehicle") is not None:
            if not isinstance(st["vehicle"], str):
                raise err("study.vehicle", "invalid value (allowed: a vehicle TOML file path)", table="study")
            vehicle_source = os.path.join(folder, st["vehicle"])
            base_vehicle = Vehicle.from_toml(vehicle_source)
            inputs.append(vehicle_source)
        else:
            base_vehicle = Vehicle.paper()
        disp_tables: dict[str, Any] = {}
        disp_base = "default"
        dispersions_source = None
        if st.get("dispersions") is not None:
            if not isinstance(st["dispersions"], str):
                raise err("study.dispersions", "invalid value (allowed: a dispersions TOML file path)", table="study")
            dispersions_source = os.path.join(folder, st["dispersions"])
            DispersionSpec.from_toml(dispersions_source, vehicle=base_vehicle)  # its own errors, with its path
            with open(dispersions_source, "rb") as f:
                dd = tomllib.load(f)
            disp_base = dd.pop("base", "default")
            disp_tables = dict(dd.get("dispersions", dd))
            inputs.append(dispersions_source)
        base_spec = DispersionSpec(
            disp_tables, base=disp_base, vehicle=base_vehicle, source=dispersions_source or "given"
        )
        steps = {}
        for k in ("dt_s", "trajectory_dt_s"):
            v = st.get(k)
            if v is not None and not _is_number(v):
                raise err(f"study.{k}", f"invalid value {v!r} (allowed: a step in s)", table="study", sub=k)
            steps[k] = None if v is None else float(v)

        valid = study_keys()
        # ------------------------------------------------------------ axes
        axes: dict[str, list[Axis]] = {"design": [], "epistemic": []}
        ep_settings: dict[str, Any] = {}
        for role in ("design", "epistemic"):
            table = data.get(role, {})
            if not isinstance(table, Mapping):
                raise err(role, f"invalid [{role}] (allowed: [{role}.<axis>] tables)")
            for name, body in table.items():
                if role == "epistemic" and name in EPISTEMIC_SETTINGS:
                    ep_settings[name] = body
                    continue
                if not isinstance(body, Mapping):
                    allowed = (
                        "[design.<axis>] tables"
                        if role == "design"
                        else f"{', '.join(EPISTEMIC_SETTINGS)}, [epistemic.<axis>] tables"
                    )
                    raise err(f"{role}.{name}", f"unknown entry (allowed: {allowed})", table=role, sub=name)
                parsed = _parse_axis(role, name, body, err, valid)
                axes[role].append(Axis(name=name, role=role, line=None, **parsed))
        all_axes = axes["design"] + axes["epistemic"]
        for i, a in enumerate(all_axes):
            for b in all_axes[i + 1 :]:
                for ka in a.keys:
                    for kb in b.keys:
                        if _overlap(ka, kb):
                            raise err(
                                b.where,
                                f"the key {kb!r} is also set by the axis {a.where} (allowed: each key in one axis)",
                                table=b.where,
                            )
        interval = [a for a in axes["epistemic"] if a.kind == "interval"]
        sampling = ep_settings.get("sampling", "sobol")
        if sampling not in SAMPLINGS:
            raise err(
                "epistemic.sampling", f"invalid value {sampling!r} (allowed: {', '.join(SAMPLINGS)})", table="epistemic"
            )
        n_interval = 1
        if interval:
            if "points" not in ep_settings:
                raise err(
                    "epistemic.points",
                    "missing: the number of points of the interval axes (e.g. points = 16)",
                    table="epistemic",
                )
            n_interval = _int_setting(ep_settings, "points", None, 1, err, "epistemic")
            if sampling == "sobol" and n_interval & (n_interval - 1):
                raise err(
                    "epistemic.points",
                    f'invalid value {n_interval} (allowed with sampling = "sobol": a power of 2, which keeps the '
                    'Sobol\' points balanced; or sampling = "lhs" for any number)',
                    table="epistemic",
                    sub="points",
                )
        elif "points" in ep_settings:
            raise err(
                "epistemic.points",
                "there is no interval axis ([epistemic.<axis>] with key, min, max)",
                table="epistemic",
            )
        ep_seed = _int_setting(ep_settings, "seed", seed, 0, err, "epistemic")

        # ------------------------------------------------------------ how many points (before building any)
        design_levels = [len(a.levels) for a in axes["design"]]
        if grid == "zip" and len(set(design_levels)) > 1:
            raise err(
                "study.grid",
                'grid = "zip" needs design axes of one length ('
                + ", ".join(f"{a.name}: {len(a.levels)}" for a in axes["design"])
                + ")",
                table="study",
                sub="grid",
            )
        n_design = (design_levels[0] if design_levels else 1) if grid == "zip" else math.prod(design_levels)
        alt_axes = [a for a in axes["epistemic"] if a.kind != "interval"]
        n_epistemic = math.prod(len(a.levels) for a in alt_axes) * n_interval
        if n_design * n_epistemic > MAX_POINTS:
            raise err(
                None,
                f"{n_design} design points x {n_epistemic} epistemic points = {n_design * n_epistemic} points "
                f"(allowed: at most {MAX_POINTS}; shorten an axis or use fewer interval points)",
            )

        # ------------------------------------------------------------ design and epistemic points
        if grid == "zip" and axes["design"]:
            combos = [tuple(i for _ in axes["design"]) for i in range(n_design)]
        else:
            combos = list(itertools.product(*[range(len(a.levels)) for a in axes["design"]]))
        design_points = []
        for d, combo in enumerate(combos):
            labels, settings = {}, {}
            for a, i in zip(axes["design"], combo):
                labels[a.name] = a.labels[i]
                settings.update(a.levels[i])
            design_points.append(PointSettings(d, labels, settings))
        interval_values = _interval_points(interval, n_interval, sampling, ep_seed) if interval else [[]]
        epistemic_points: list[PointSettings] = []
        for combo in itertools.product(*[range(len(a.levels)) for a in alt_axes]):
            for vals in interval_values:
                labels, settings = {}, {}
                for a, i in zip(alt_axes, combo):
                    labels[a.name] = a.labels[i]
                    settings.update(a.levels[i])
                for a, x in zip(interval, vals):
                    labels[a.name] = x
                    settings[a.keys[0]] = x
                epistemic_points.append(PointSettings(len(epistemic_points), labels, settings))

        # ------------------------------------------------------------ every level alone, then every point
        base_cfg = base_vehicle.config

        def resolve(settings: Mapping[str, Any]) -> tuple[Vehicle, DispersionSpec]:
            v = Vehicle(_apply_vehicle(base_cfg, settings), base_dir=folder)
            full = DispersionSpec(disp_tables, base=disp_base, vehicle=v, source=dispersions_source or "given")
            tabs = _apply_dispersions(disp_tables, disp_base, full, settings)
            if tabs is None:
                return v, full
            return v, DispersionSpec(tabs, base=disp_base, vehicle=v, source=source or "study")

        for a in all_axes:
            alone_levels = [{a.keys[0]: a.low}, {a.keys[0]: a.high}] if a.kind == "interval" else list(a.levels)
            alone_labels = [a.low, a.high] if a.kind == "interval" else list(a.labels)
            for lab, lev in zip(alone_labels, alone_levels):
                try:
                    resolve(lev)
                except ReentryError as e:
                    if a.kind == "interval":
                        what = f"its {'min' if lab == a.low else 'max'} {lab!r}"
                    else:
                        what = (
                            f"the alternative {lab!r}" if a.kind == "alternatives" else f"the value {json.dumps(lab)}"
                        )
                        pts = design_points if a.role == "design" else epistemic_points
                        at = [str(p.index) for p in pts if a.name in p.labels and p.labels[a.name] == lab]
                        if at:
                            what += f" ({a.role} point{'s' if len(at) > 1 else ''} {', '.join(at[:8])}{', ...' if len(at) > 8 else ''})"
                    raise err(a.where, f"{what}: {_plain(e)}", table=a.where) from None
        for lev in [x for a in all_axes if a.kind != "interval" for x in a.levels]:
            for v in lev.values():
                inputs += [f for f in _table_files(v, folder) if f not in inputs]
        points: list[StudyPoint] = []
        for dp in design_points:
            for ep in epistemic_points:
                settings = {**dp.settings, **ep.settings}
                try:
                    v, spec = resolve(settings)
                    dt, tdt = check_steps(v, steps["dt_s"], steps["trajectory_dt_s"], scheme)
                except ReentryError as e:
                    where = f"design point {dp.index} ({point_label(dp.labels)})"
                    if epistemic_points and ep.labels:
                        where += f" at epistemic point {ep.index} ({point_label(ep.labels)})"
                    raise err(None, f"{where}: {_plain(e)}") from None
                points.append(StudyPoint(len(points), dp.index, ep.index, v, spec, dt, tdt))
        chutes = {p.vehicle.has_section("parachute") for p in points}
        if len(chutes) > 1:
            raise err(
                None,
                "some points have a [parachute] and others not (allowed: every point with one, or none: the "
                "points share one table of columns)",
            )
        name = st.get("name")
        if name is None:
            name = os.path.splitext(os.path.basename(source))[0] if source else "study"
        return cls(
            name=str(name),
            source=source,
            n=n,
            seed=seed,
            model=model,
            scheme=scheme,
            grid=grid,
            design_axes=axes["design"],
            epistemic_axes=axes["epistemic"],
            design_points=design_points,
            epistemic_points=epistemic_points,
            points=points,
            epistemic_sampling={"points": n_interval if interval else None, "sampling": sampling, "seed": ep_seed},
            base_vehicle=base_vehicle,
            base_spec=base_spec,
            vehicle_source=vehicle_source,
            dispersions_source=dispersions_source,
            inputs=inputs,
            steps=steps,
        )

    # ------------------------------------------------------------------ accessors
    @property
    def shape(self) -> tuple[int, int]:
        """(design points, epistemic points)."""
        return len(self.design_points), len(self.epistemic_points)

    def point(self, design_point: int, epistemic_point: int = 0) -> StudyPoint:
        """The point at design point ``design_point`` and epistemic point ``epistemic_point``."""
        D, E = self.shape
        if not (0 <= int(design_point) < D and 0 <= int(epistemic_point) < E):
            from .errors import invalid

            raise invalid(
                "point",
                f"({design_point}, {epistemic_point})",
                f"a design point 0..{D - 1} and an epistemic point 0..{E - 1}",
            )
        return self.points[int(design_point) * E + int(epistemic_point)]

    def run_spec(self, point: StudyPoint) -> RunSpec:
        """``point`` as a run (:class:`reentry_mc.runspec.RunSpec`): its vehicle, dispersions
        and steps with the study's seed, n, model and scheme, samples 0..n-1 in calm air."""
        return RunSpec(
            vehicle=point.vehicle,
            spec=point.spec,
            seed=self.seed,
            n=self.n,
            dt_s=point.dt_s,
            trajectory_dt_s=point.trajectory_dt_s,
            model=self.model,
            scheme=self.scheme,
        )

    def run_specs(self) -> list[RunSpec]:
        """Every point as a run (:meth:`run_spec`), in the order of :attr:`points`."""
        return [self.run_spec(p) for p in self.points]

    @property
    def has_parachute(self) -> bool:
        return bool(self.points) and self.points[0].vehicle.has_section("parachute")

    def to_metadata(self) -> dict[str, Any]:
        """The study as its dataset's metadata stores it (JSON-ready): every axis, every
        design and epistemic point with its values, and (per point) nothing that
        :func:`reentry_mc.study_run.point_metadata` does not hold already."""
        return {
            "name": self.name,
            "source": self.source,
            "n": self.n,
            "seed": self.seed,
            "model": self.model,
            "scheme": self.scheme,
            "grid": self.grid,
            "steps": dict(self.steps),
            "vehicle_source": self.vehicle_source,
            "dispersions_source": self.dispersions_source,
            "design_axes": [a.to_dict() for a in self.design_axes],
            "epistemic_axes": [a.to_dict() for a in self.epistemic_axes],
            "epistemic_sampling": dict(self.epistemic_sampling),
            "design_points": [p.to_dict() for p in self.design_points],
            "epistemic_points": [p.to_dict() for p in self.epistemic_points],
        }

    def identity(self) -> str:
        """A short fingerprint of the resolved study (SHA-256 of its points' vehicles and
        dispersions and its settings): every partition of its dataset carries it."""
        if self._identity is None:
            h = hashlib.sha256(json.dumps(self.to_metadata(), sort_keys=True, default=str).encode())
            for p in self.points:
                h.update(p.vehicle.to_json().encode())
                h.update(p.spec.to_json().encode())
            self._identity = h.hexdigest()[:16]
        return self._identity

    def __repr__(self) -> str:
        D, E = self.shape
        return f"Study(name={self.name!r}, design_points={D}, epistemic_points={E}, n={self.n}, seed={self.seed})"


def _plain(e: BaseException) -> str:
    """An error's message on one line."""
    return str(e).replace("\n", "; ")
