"""Type stubs of the compiled core (crates/reentry_py). SI units, radians.

Every error is a ``ReentryError`` (a ``ValueError``): ``InvalidParameterError`` for a
value outside its range or an argument that does not convert, ``ConfigError`` for a
vehicle document that does not parse, ``TableError`` for a malformed table; a bug in the
core is a ``ReentryError`` whose message starts with "internal error".
"""

from typing import Any, TypeAlias, TypedDict, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "ReentryError",
    "InvalidParameterError",
    "ConfigError",
    "TableError",
    "CoreVehicle",
    "limits",
    "parameters",
    "paper_vehicle_json",
    "vehicle_toml_to_json",
    "resolve_table_files",
    "vehicle_schema",
    "builtin_tables",
    "builtin_table",
    "atmosphere_arrays",
    "deployment_pressure_pa",
    "trajectory",
    "sample_columns",
    "output_columns",
    "status_names",
    "scheme_names",
    "nominal_sample",
    "run_batch",
    "run_batches",
    "trajectory_fingerprint",
    "time_stages",
    "inverse_cdf",
    "normal_quantile",
    "normal_quantile_of_log",
    "normal_cdf",
    "log_normal_cdf",
    "truncated_normal_quantile",
    "cg_offset_components",
    "cg_offset_polar",
    "build_info",
    "__version__",
]

_F64: TypeAlias = npt.NDArray[np.float64]

class _Limit(TypedDict):
    """An entry of :func:`limits`: a setting's default (None: off), allowed range and unit."""

    default: float | None
    low: float
    high: float
    unit: str
    doc: str

class _ParameterInfo(TypedDict):
    """An entry of :func:`parameters`: a dispersible parameter (None in ``requires``: every vehicle has it)."""

    name: str
    unit: str
    low: float
    high: float
    doc: str
    requires: str | None

class ReentryError(ValueError):
    # Set by the Python layers, not by the core, and only on an error they tie to a file
    # (reentry_mc.errors.with_path) or to a line of one (reentry_mc.dispersions): absent
    # otherwise, so read them with getattr(e, "path", None).
    path: str | None
    line: int | None

class InvalidParameterError(ReentryError):
    field: str
    value: str
    allowed: str

class ConfigError(ReentryError):
    what: str
    key: str | None
    line: int | None
    reason: str

class TableError(ReentryError):
    table: str
    reason: str
    # a flight file's errors (reentry_mc.flights.flight_error) also name where in the file
    row: int | None
    column: str | None

@final
class CoreVehicle:
    def __new__(cls, config_json: str) -> CoreVehicle: ...
    def derived(self) -> dict[str, float]: ...
    def default_steps(self, scheme: str | None = None) -> tuple[float, float]: ...
    def deployment(self) -> str: ...
    def local_diameter(self, x_m: _F64) -> _F64: ...
    def static_coefficients(
        self, alpha_rad: _F64, mach: _F64, reynolds_per_m: _F64 | None = None, x_ref_m: float | None = None
    ) -> dict[str, _F64]: ...
    def crossflow_drag(self, mach_c: _F64, re_c: _F64 | None = None) -> _F64: ...
    def pitch_damping(
        self, alpha_rad: _F64, mach: _F64, reynolds_per_m: _F64 | None = None, x_cg_m: float | None = None
    ) -> _F64: ...
    def yaw_moment(
        self,
        alpha_rad: _F64,
        mach: _F64,
        reynolds_per_m: _F64,
        speed_m_s: _F64,
        r_rad_s: _F64,
        separation_side: _F64,
        cs_scale: _F64,
        x_cg_m: float | None = None,
    ) -> _F64: ...
    def roll_moment(
        self, alpha_rad: _F64, phib_rad: _F64, mach: _F64, reynolds_per_m: _F64 | None, cg_dy_m: _F64, cg_dz_m: _F64
    ) -> _F64: ...
    def moments(self, states: _F64, sample: dict[str, float], x_cg_m: float) -> _F64: ...

def limits() -> dict[str, _Limit]: ...
def parameters() -> list[_ParameterInfo]: ...
def paper_vehicle_json() -> str: ...
def vehicle_toml_to_json(text: str, base_dir: str | None = None) -> str: ...
def resolve_table_files(config_json: str, base_dir: str) -> str: ...
def vehicle_schema() -> dict[str, Any]: ...
def builtin_tables() -> list[str]: ...
def builtin_table(name: str) -> tuple[_F64, _F64]: ...
def atmosphere_arrays(altitude_m: _F64) -> tuple[_F64, _F64, _F64, _F64, _F64]: ...
def deployment_pressure_pa() -> float: ...
def trajectory(
    vehicle: CoreVehicle,
    mass_scale: float = 1.0,
    drag_scale: float = 1.0,
    density_scale: float = 1.0,
    flight_path_deg: float | None = None,
    dt_s: float | None = None,
    stop_altitude_m: float = 0.0,
    scheme: str | None = None,
) -> dict[str, _F64]: ...
def sample_columns() -> list[str]: ...
def output_columns() -> list[str]: ...
def status_names() -> list[str]: ...
def scheme_names() -> list[str]: ...
def nominal_sample(vehicle: CoreVehicle) -> dict[str, float]: ...
def run_batch(
    vehicle: CoreVehicle,
    columns: dict[str, _F64],
    history: npt.NDArray[np.bool_] | None = None,
    dt_s: float | None = None,
    trajectory_dt_s: float | None = None,
    history_every: int = 1,
    threads: int | None = None,
    scheme: str | None = None,
    model: str = "7state",
    wind: tuple[_F64, _F64, _F64] | None = None,
) -> tuple[dict[str, np.ndarray | list[str]], list[tuple[int, _F64, _F64]]]: ...
def run_batches(
    items: list[tuple[CoreVehicle, dict[str, _F64], npt.NDArray[np.bool_] | None, float | None, float | None]],
    history_every: int = 1,
    threads: int | None = None,
    scheme: str | None = None,
) -> tuple[list[tuple[dict[str, np.ndarray | list[str]], list[tuple[int, _F64, _F64]]]], int]: ...
def trajectory_fingerprint(vehicle: CoreVehicle) -> str: ...
def time_stages(
    vehicle: CoreVehicle,
    columns: dict[str, _F64],
    dt_s: float | None = None,
    trajectory_dt_s: float | None = None,
    scheme: str | None = None,
) -> dict[str, float]: ...

# the sampler's arithmetic (reentry_core::sampling) and the build
def inverse_cdf(dist_json: str, u: _F64) -> _F64: ...
def normal_quantile(p: _F64) -> _F64: ...
def normal_quantile_of_log(y: _F64) -> _F64: ...
def normal_cdf(x: _F64) -> _F64: ...
def log_normal_cdf(x: _F64) -> _F64: ...
def truncated_normal_quantile(q: _F64, a: float, b: float) -> _F64: ...
def cg_offset_components(offset_m: _F64, angle_deg: _F64) -> tuple[_F64, _F64]: ...
def cg_offset_polar(dy_m: _F64, dz_m: _F64) -> tuple[_F64, _F64]: ...
def build_info() -> dict[str, str]: ...
