"""reentry-mc: Monte Carlo dispersions of the re-entry attitude dynamics of a
recoverable sounding-rocket payload, to parachute deployment.

The method is the paper "Payload Vehicle Aerodynamic Re-Entry Analysis"
(slender-body + crossflow aerodynamics, Eq. 2 pitch damping, Eq. 3 worst-case
flat-spin yawing moment, Eq. 4-5 rolling moment, the 7-state Eq. 6-11), with the
numbers computed by a Rust core (``reentry_mc._core``).

Examples
--------
>>> import reentry_mc as rm
>>> v = rm.Vehicle.paper()
>>> res = rm.run_nominal(v)
>>> df = rm.run_dispersions(n=16, seed=0, progress=False)
>>> stats = rm.yaw_rate_statistics(df)
>>> study = rm.Study.from_dict({"study": {"n": 4}, "design": {"roll": {"key": "aero.roll_device", "values": [False, True]}}})
>>> len(rm.run_study(study, progress=False))
8
"""

import sys as _sys
import types as _types
from importlib import import_module as _import_module

from ._core import __version__ as __version__

# Attributes resolved on first use (PEP 562), so that `import reentry_mc` and the
# command line start fast; `from reentry_mc import X` works as usual.
_LAZY = {
    "aero": ("aero", None),
    "plots": ("plots", None),
    "report": ("report", None),
    "distributed": ("distributed", None),
    "dispersions": ("dispersions", None),
    "engine": ("engine", None),
    "errors": ("errors", None),
    "montecarlo": ("montecarlo", None),
    "results": ("results", None),
    "stats": ("stats", None),
    "simulation": ("simulation", None),
    "atmosphere": ("atmosphere", "atmosphere"),
    "pressure_altitude": ("atmosphere", "pressure_altitude"),
    "DispersionSpec": ("dispersions", "DispersionSpec"),
    "PARAMETERS": ("dispersions", "PARAMETERS"),
    "run_dispersions": ("montecarlo", "run_dispersions"),
    "read_results": ("results", "read_results"),
    "read_metadata": ("results", "read_metadata"),
    "read_histories": ("results", "read_histories"),
    "run_nominal": ("simulation", "run_nominal"),
    "NominalResult": ("simulation", "NominalResult"),
    "trajectory": ("simulation", "trajectory"),
    "parachute": ("parachute", None),
    "verify": ("stats.study", "verify_results"),
    "Study": ("study", "Study"),
    "run_study": ("study_run", "run_study"),
    "study": ("study", None),
    "study_run": ("study_run", None),
    "verify_study": ("stats.study", "verify_study"),
    "read_limits": ("stats.verdict", "read_limits"),
    "required_n": ("stats.verdict", "required_n"),
    "replay": ("replays", "replay"),
    "compare": ("stats.compare", "compare"),
    "calibrate": ("stats.calibration", "calibrate"),
    "read_flight_table": ("flight_table", "read_flight_table"),
    "read_posterior": ("posterior", "read_posterior"),
    "flights": ("flights", None),
    "read_flight": ("flights", "read_flight"),
    "body_rates": ("body_rates", None),
    "study_steps": ("step_study", "study_steps"),
    "step_study": ("step_study", None),
    "replays": ("replays", None),
    "Replay": ("replays", "Replay"),
    "ReplayMismatchError": ("errors", "ReplayMismatchError"),
    "yaw_rate_statistics": ("stats", "yaw_rate_statistics"),
    "deployment_statistics": ("stats", "deployment_statistics"),
    "Vehicle": ("vehicle", "Vehicle"),
    "wind": ("wind", None),
    "WindProfile": ("wind", "WindProfile"),
    "MODELS": ("engine", "MODELS"),
    "ReentryError": ("errors", "ReentryError"),
    "InvalidParameterError": ("errors", "InvalidParameterError"),
    "ConfigError": ("errors", "ConfigError"),
    "TableError": ("errors", "TableError"),
    "OutputError": ("errors", "OutputError"),
    "ResultsFileError": ("errors", "ResultsFileError"),
}

__all__ = sorted(set(_LAZY) | {"sample_columns", "__version__"})


def __getattr__(name):
    try:
        mod, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'reentry_mc' has no attribute {name!r}") from None
    m = _import_module(f".{mod}", __name__)
    value = m if attr is None else getattr(m, attr)
    globals()[name] = value
    return value


def __dir__():
    return __all__


class _Package(_types.ModuleType):
    """The package's module. Importing a submodule binds its name in the package; where that
    name is also a function of the package (``atmosphere``, in module ``atmosphere``), the
    function is bound instead, so that ``from reentry_mc.atmosphere import pressure_altitude``
    (before or after) leaves ``reentry_mc.atmosphere`` the function."""

    def __setattr__(self, name, value):
        mod, attr = _LAZY.get(name, (None, None))
        if (
            attr is not None
            and attr == name
            and isinstance(value, _types.ModuleType)
            and value.__name__ == f"{__name__}.{mod}"
        ):
            value = getattr(value, attr)
        super().__setattr__(name, value)


_sys.modules[__name__].__class__ = _Package


def sample_columns() -> list[str]:
    """The core's per-sample input columns (SI, radians), usable as ``run_nominal`` overrides."""
    from . import _core

    return list(_core.sample_columns())
