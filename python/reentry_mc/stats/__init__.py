"""Statistics of Monte Carlo results (the layer after the results file, before reports and plots).

- :mod:`~reentry_mc.stats.intervals`: confidence intervals (order-statistic percentiles,
  Student t mean, Bonett std, Clopper-Pearson exceedance), with their references;
- :mod:`~reentry_mc.stats.tables`: the deployment statistics and envelope tables of a
  results frame, status counts, running percentiles;
- :mod:`~reentry_mc.stats.sensitivity`: what drives |r| at deployment (binned means, rank
  correlations, Sobol' indices);
- :mod:`~reentry_mc.stats.histories`: the dispersed envelope of kept time histories;
- :mod:`~reentry_mc.stats.verdict`: requirements verified by order statistics (limits
  file, Clopper-Pearson and tolerance bounds, required n, the verdict);
- :mod:`~reentry_mc.stats.stopping`: the stop rule of a run (``until``);
- :mod:`~reentry_mc.stats.sequential`: the repeated bounds of a run that stopped by its
  rule (error spending over its looks), which hold at whatever look it stopped.
- :mod:`~reentry_mc.stats.study`: a study's robust verdict, p-boxes and paired differences
  between design points (docs/studies.md).
- :mod:`~reentry_mc.stats.compare`: one flight against the prediction of a run.
"""

from .intervals import (
    exceedance_probability,
    mean_ci,
    min_samples_for_percentile_ci,
    percentile_ci,
    percentile_ci_ranks,
    std_ci,
)
from .tables import (
    DEFAULT_PERCENTILES,
    DEPLOYMENT_COLUMNS,
    ENVELOPE_QUANTITIES,
    ENVELOPE_STATISTICS,
    THRESHOLD_PERCENTILES,
    deployment_statistics,
    envelope_table,
    exceedance_thresholds,
    ok_values,
    running_percentile,
    status_counts,
    yaw_rate_statistics,
)
from .verdict import cp_upper, read_limits, required_n, tolerance_bound, tolerance_rank, verify

__all__ = [
    "DEFAULT_PERCENTILES",
    "THRESHOLD_PERCENTILES",
    "exceedance_thresholds",
    "DEPLOYMENT_COLUMNS",
    "ENVELOPE_QUANTITIES",
    "ENVELOPE_STATISTICS",
    "yaw_rate_statistics",
    "deployment_statistics",
    "envelope_table",
    "status_counts",
    "ok_values",
    "running_percentile",
    "percentile_ci",
    "percentile_ci_ranks",
    "min_samples_for_percentile_ci",
    "mean_ci",
    "std_ci",
    "exceedance_probability",
    "verify",
    "read_limits",
    "required_n",
    "tolerance_rank",
    "tolerance_bound",
    "cp_upper",
]
