"""The vehicle: a validated configuration held by the Rust core.

A vehicle file is TOML (its reference: ``docs/vehicle_file.md``; a commented starting
file: :meth:`Vehicle.template`, ``reentry-mc vehicle --template``): ``[mass]``,
``[geometry]`` (segments from the nose aft), ``[cg]``, ``[aero]`` (parameters and tables:
built-in names, inline values or CSV files of the user's), ``[entry]`` and ``[initial]``, and
optionally ``[parachute]`` (``cds_m2``, ``d0_m``, ``cx``, ``x1``, ``fill_constant``: the
parachute whose opening-load estimates each sample gets, docs/parachute.md).
Units are SI with angles in degrees in the file. Every value is validated by the
core; a bad one raises :class:`~reentry_mc.errors.InvalidParameterError` naming the
file, the key (``mass.mass_kg``) and its allowed range, a file that does not parse a
:class:`~reentry_mc.errors.ConfigError` naming the key and the line, a bad table file a
:class:`~reentry_mc.errors.TableError` naming the key, the CSV file, its line and column.

A table file (``side_force_table = { file = "cs.csv", x = "re", y = "cs" }``) is read
relative to the vehicle file's folder and its values are kept inline (with the file and
columns as their ``source``): :meth:`Vehicle.to_json` and a results file's metadata stand
without the CSV. The model: docs/model.md sections 1-7; the derived data and warnings of a vehicle:
:meth:`Vehicle.check`.
"""

from __future__ import annotations

import copy
import json
import math
import os
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from . import _core
from .errors import ConfigError, ReentryError, config_error, invalid, with_path

if TYPE_CHECKING:
    from .vehicle_file import VehicleCheck

__all__ = ["Vehicle", "as_vehicle", "OPTIONAL_SECTIONS", "TRIGGER_KEYS"]

#: Sections a vehicle may leave out (and :meth:`Vehicle.replace` may add or, with None, remove).
OPTIONAL_SECTIONS = ("parachute", "coefficients", "trajectory", "deployment")
#: The deployment triggers (``[deployment] trigger``) and the one threshold key each reads
#: (docs/model.md section 2a).
TRIGGER_KEYS = {
    "pressure_altitude": "altitude_m",
    "altitude": "altitude_m",
    "time": "time_after_entry_s",
    "mach": "mach",
    "dynamic_pressure": "qbar_pa",
}


class Vehicle:
    """A cone-cylinder (or any segmented body of revolution) re-entry vehicle.

    Parameters
    ----------
    config : mapping
        The configuration, as a vehicle TOML file holds it (nested dicts).

    Examples
    --------
    >>> import reentry_mc as rm
    >>> v = rm.Vehicle.paper()
    >>> round(v.derived["x_cg_m"], 3)   # trim c.g. at 90 deg = planform centroid
    2.037
    >>> v2 = v.replace(mass={"mass_kg": 900.0})
    >>> v2.config["mass"]["mass_kg"]
    900.0
    """

    def __init__(self, config: Mapping[str, Any], *, base_dir: str | os.PathLike[str] | None = None):
        if not isinstance(config, Mapping):
            raise invalid("vehicle", type(config).__name__, "a mapping of sections ([mass], [geometry], ...)")
        self._config = json.loads(json.dumps(config, allow_nan=True))
        _check_finite(self._config, "")
        if _has_table_file(self._config):  # read them now: the configuration then carries the values
            folder = os.fspath(base_dir) if base_dir is not None else os.getcwd()
            self._config = json.loads(_core.resolve_table_files(json.dumps(self._config), folder))
        self._core = _core.CoreVehicle(json.dumps(self._config))
        #: The file the vehicle was read from (None when built in memory): an input that no output may replace.
        self.source: str | None = None

    # ------------------------------------------------------------------ constructors
    @classmethod
    def paper(cls) -> Vehicle:
        """The reconstructed vehicle of the paper (docs/paper_vehicle.md)."""
        return cls(json.loads(_core.paper_vehicle_json()))

    @classmethod
    def template(cls) -> str:
        """A commented vehicle file to start from: every key with its meaning, unit,
        allowed range and default, the segment kinds and the table forms, with the paper
        vehicle's values (``reentry-mc vehicle --template``). It parses to a valid vehicle.

        >>> v = Vehicle.from_toml_text(Vehicle.template())
        >>> v.name
        'my payload'
        """
        from .vehicle_file import template_text

        cfg = json.loads(_core.paper_vehicle_json())
        cfg["name"] = "my payload"
        # every section as the paper vehicle has it, its [integration] steps included, so that
        # the template flies as the paper vehicle does (its steps come from its own step
        # study: a payload of your own checks its steps with `reentry-mc vehicle steps`)
        return template_text(cfg)

    @classmethod
    def from_toml_text(cls, text: str, *, base_dir: str | os.PathLike[str] | None = None) -> Vehicle:
        """Build from the text of a vehicle TOML file (table files relative to ``base_dir``,
        default the working directory); errors name the key and the line."""
        folder = os.fspath(base_dir) if base_dir is not None else os.getcwd()
        try:
            return cls(json.loads(_core.vehicle_toml_to_json(text, folder)))
        except ConfigError as e:
            raise config_error("vehicle", e.reason, key=e.key, line=e.line) from None

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> Vehicle:
        """Read a vehicle TOML file; errors name the file, the key and the allowed range
        (for a table file: the CSV file, its line and its column). Table files are read
        relative to the vehicle file's folder."""
        path = os.fspath(path)
        try:
            with open(path, "rb") as f:
                text = f.read().decode("utf-8")
        except FileNotFoundError:
            raise config_error("vehicle", "no such file", path=path) from None
        except IsADirectoryError:
            raise config_error("vehicle", "is a directory, not a vehicle TOML file", path=path) from None
        except UnicodeDecodeError as e:
            raise config_error("vehicle", f"not a UTF-8 text file ({e.reason} at byte {e.start})", path=path) from None
        # the core's parser names the key and the line, and refuses unknown keys
        try:
            v = cls(json.loads(_core.vehicle_toml_to_json(text, os.path.dirname(os.path.abspath(path)))))
        except ConfigError as e:  # "my.toml: mass.mass_kg (line 4): invalid type ..."
            raise config_error("vehicle", e.reason, key=e.key, line=e.line, path=path) from None
        except ReentryError as e:
            raise with_path(e, path) from None
        v.source = path
        return v

    @classmethod
    def from_json(cls, text: str) -> Vehicle:
        """Build from the JSON form (as stored in parquet metadata)."""
        return cls(json.loads(text))

    # ------------------------------------------------------------------ accessors
    @property
    def config(self) -> dict[str, Any]:
        """A copy of the configuration (nested dicts)."""
        return copy.deepcopy(self._config)

    def has_section(self, name: str) -> bool:
        """Whether the configuration has the top-level section ``name`` (no copy made)."""
        return self._config.get(name) is not None

    @property
    def core(self) -> _core.CoreVehicle:
        """The compiled core's vehicle (for the engine and aero layers)."""
        return self._core

    @property
    def name(self) -> str:
        return str(self._config.get("name", ""))

    @property
    def mass_kg(self) -> float:
        """The vehicle's mass, kg (its ``[mass] mass_kg``; no copy of the configuration made)."""
        return float(self._config["mass"]["mass_kg"])

    @property
    def parachute(self) -> dict[str, float] | None:
        """The ``[parachute]`` section (a copy), or None when the vehicle has none."""
        chute = self._config.get("parachute")
        return None if chute is None else dict(chute)

    @property
    def trajectory_file(self) -> str | None:
        """The ``[trajectory] file`` the vehicle flies in place of the point-mass integration (None: the integration)."""
        t = self._config.get("trajectory")
        return None if t is None else str(t["file"])

    @property
    def trajectory_summary(self) -> str | None:
        """One line on the ``[trajectory]`` file the vehicle flies (None without one): the
        file, its rows, its time and altitude span, and which atmosphere columns it gives
        (``vehicle check`` and ``nominal`` print it)."""
        t = self._config.get("trajectory")
        if t is None or not t.get("columns"):
            return None
        c = t["columns"]
        ts, h = c["t_s"], c["altitude_m"]
        own = [
            k
            for k in ("density_kg_m3", "pressure_pa", "temperature_k", "viscosity_pa_s", "speed_of_sound_m_s")
            if c.get(k)
        ]
        atmosphere = f"its own {', '.join(own)}" if own else "none: the standard atmosphere at its altitudes"
        return (
            f"trajectory from the file {t['file']}: {len(ts)} rows, t {ts[0]:g} to {ts[-1]:g} s, altitude "
            f"{h[0]:.6g} to {h[-1]:.6g} m (the entry interface is its first row); atmosphere columns: {atmosphere}"
        )

    @property
    def deployment(self) -> dict[str, Any]:
        """The deployment trigger as the core resolved it: ``trigger`` (its name), its one
        threshold key (``altitude_m``, ``time_after_entry_s``, ``mach`` or ``qbar_pa``) and
        ``delay_s`` (the paper's pressure switch at 4572 m, no delay, without ``[deployment]``).

        >>> Vehicle.paper().deployment
        {'trigger': 'pressure_altitude', 'altitude_m': 4572.0, 'delay_s': 0.0}
        """
        d = json.loads(self._core.deployment())
        key = TRIGGER_KEYS[d["trigger"]]
        return {"trigger": d["trigger"], key: float(d[key]), "delay_s": float(d["delay_s"])}

    def with_deployment(
        self, trigger: str = "pressure_altitude", value: float | None = None, *, delay_s: float = 0.0
    ) -> Vehicle:
        """A new vehicle whose ``[deployment]`` is replaced: ``trigger`` (one of
        :data:`TRIGGER_KEYS`), its threshold ``value`` (m, s after the entry interface, Mach
        or Pa; None: the default, 4572 m for ``pressure_altitude``) and ``delay_s`` to line stretch.

        >>> Vehicle.paper().with_deployment("mach", 0.8, delay_s=1.0).deployment
        {'trigger': 'mach', 'mach': 0.8, 'delay_s': 1.0}
        """
        if trigger not in TRIGGER_KEYS:
            raise invalid("trigger", repr(trigger), ", ".join(repr(k) for k in TRIGGER_KEYS))
        section: dict[str, Any] = {"trigger": trigger, "delay_s": delay_s}
        if value is not None:
            section[TRIGGER_KEYS[trigger]] = value
        cfg = self.config
        cfg["deployment"] = section
        return Vehicle(cfg, base_dir=os.path.dirname(os.path.abspath(self.source)) if self.source else None)

    @property
    def derived(self) -> dict[str, float]:
        """Derived quantities: c.g., lengths, areas, volume, fineness (SI)."""
        return dict(self._core.derived())

    def check(self) -> VehicleCheck:
        """Derived data and warnings (``reentry-mc vehicle check``): the c.g. and the trim
        point at 90 deg, areas, planform, fineness, inertia ratios, C_N, C_m, dC_m/dalpha
        and the trim angle at alpha = 90 deg over Mach 0.3-5, and warnings (statically
        unstable at 90 deg, c.g. away from the trim point, Ix > Iy, inertias implausible
        for the shape, fineness outside the eta table).

        >>> c = Vehicle.paper().check()
        >>> round(c.derived["fineness_ratio"], 2), c.warnings
        (3.6, [])
        """
        from .vehicle_file import check_vehicle

        return check_vehicle(self)

    def to_json(self) -> str:
        """The configuration as JSON (lossless)."""
        return json.dumps(self._config, sort_keys=True)

    def to_toml(self, path: str | os.PathLike[str] | None = None) -> str:
        """The configuration as TOML; written to ``path`` when given."""
        text = _to_toml_text(self._config)
        if path is not None:
            from .results import write_text

            write_text(path, text)
        return text

    def replace(self, **sections: Mapping[str, Any] | None) -> Vehicle:
        """A new vehicle with the given sections updated key by key (None removes an
        optional section: ``parachute=None``).

        >>> v = Vehicle.paper().replace(cg={"dz_m": 0.01}, aero={"roll_device": True})
        >>> chute = {"cds_m2": 3.0, "d0_m": 2.5, "cx": 1.05, "x1": 1.0, "fill_constant": 14.0}
        >>> v.replace(parachute=chute).parachute["cx"], v.parachute is None
        (1.05, True)
        """
        cfg = self.config
        for name, values in sections.items():
            if name in OPTIONAL_SECTIONS and values is None:
                cfg.pop(name, None)
                continue
            if name in OPTIONAL_SECTIONS and name not in cfg:
                cfg[name] = {}
            if name not in cfg:
                raise invalid("vehicle section", repr(name), ", ".join(sorted(set(cfg) | set(OPTIONAL_SECTIONS))))
            if isinstance(cfg[name], dict) and isinstance(values, Mapping):
                cfg[name].update(values)
            else:
                cfg[name] = values
        # a table file named here is read relative to this vehicle's file (else the working directory)
        return Vehicle(cfg, base_dir=os.path.dirname(os.path.abspath(self.source)) if self.source else None)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Vehicle) and self._config == other._config

    def __repr__(self) -> str:
        m = self._config["mass"]
        return f"Vehicle(name={self.name!r}, mass_kg={m['mass_kg']}, length_m={self.derived['length_m']:.3f})"


def as_vehicle(v: Vehicle | None) -> Vehicle:
    """``v`` itself, or the paper vehicle for None; InvalidParameterError for anything else."""
    if v is None:
        return Vehicle.paper()
    if not isinstance(v, Vehicle):
        raise invalid("vehicle", type(v).__name__, "a reentry_mc.Vehicle (or None for the paper vehicle)")
    return v


def _has_table_file(config: Mapping[str, Any]) -> bool:
    """Whether a table of the configuration is given as a file (``{file = ..., x = ..., y = ...}``)."""
    aero = config.get("aero")
    traj = config.get("trajectory")
    unread_trajectory = isinstance(traj, Mapping) and "file" in traj and "columns" not in traj
    coeffs = config.get("coefficients")
    unread_coefficients = isinstance(coeffs, Mapping) and "file" in coeffs and "data" not in coeffs
    return (
        unread_trajectory
        or unread_coefficients
        or (isinstance(aero, Mapping) and any(isinstance(t, Mapping) and "file" in t for t in aero.values()))
    )


def _check_finite(x: Any, path: str) -> None:
    """Refuse NaN and infinities anywhere, naming the dotted field (JSON cannot carry them)."""
    if isinstance(x, dict):
        for k, v in x.items():
            _check_finite(v, f"{path}.{k}" if path else str(k))
    elif isinstance(x, list):
        for i, v in enumerate(x):
            _check_finite(v, f"{path}[{i}]")
    elif isinstance(x, float) and not math.isfinite(x):
        raise invalid(path, x, "a finite number")


def _to_toml_text(data: Mapping[str, Any]) -> str:
    import tomli_w

    def clean(x: Any) -> Any:
        if isinstance(x, Mapping):
            return {k: clean(v) for k, v in x.items() if v is not None}
        if isinstance(x, list):
            return [clean(v) for v in x]
        return x

    return tomli_w.dumps(clean(data))
