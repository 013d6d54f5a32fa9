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
"""

from . import _core
from . import aero
from . import mc_plots, plots
from .atmosphere import atmosphere
from .dispersions import DispersionSpec, PARAMETERS
from .montecarlo import read_histories, read_metadata, read_results, run_dispersions
from .simulation import NominalResult, run_nominal, trajectory
from .statistics import deployment_statistics, yaw_rate_statistics
from .vehicle import Vehicle

__version__ = _core.__version__

__all__ = [
    "Vehicle",
    "atmosphere",
    "aero",
    "plots",
    "mc_plots",
    "trajectory",
    "run_nominal",
    "NominalResult",
    "run_dispersions",
    "read_results",
    "read_metadata",
    "read_histories",
    "DispersionSpec",
    "PARAMETERS",
    "yaw_rate_statistics",
    "deployment_statistics",
    "sample_columns",
    "__version__",
]


def sample_columns() -> list[str]:
    """The core's per-sample input columns (SI, radians), usable as ``run_nominal`` overrides."""
    return list(_core.sample_columns())
