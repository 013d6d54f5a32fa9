"""Tables of statistics of a results file: the deployment envelope a recovery designer quotes.

Only rows whose ``status`` is ``"ok"`` enter the statistics; the other rows (failed
integrations, samples that never deployed, ...) are excluded and *counted* (see
:func:`status_counts` and the ``.attrs`` of every returned table), so that the failure
fraction can be reported next to the statistics. The interval methods are those of
:mod:`reentry_mc.stats.intervals` (its docstring gives them with their references).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from .intervals import (
    CI_METHODS,
    check_confidence,
    check_percentiles,
    check_thresholds,
    clopper_pearson,
    mean_ci_of,
    percentile_ci_of_sorted,
    std_ci_of,
)

__all__ = [
    "DEFAULT_PERCENTILES",
    "THRESHOLD_PERCENTILES",
    "exceedance_thresholds",
    "DEPLOYMENT_COLUMNS",
    "yaw_rate_statistics",
    "exceedance_label",
    "FAILED_EXCEEDING",
    "OK_ONLY",
    "EXCEEDANCE_TEXT",
    "PERCENTILE_ESTIMATOR",
    "deployment_statistics",
    "status_counts",
    "ok_mask",
    "ok_values",
    "envelope_table",
    "running_percentile",
    "ENVELOPE_QUANTITIES",
    "ENVELOPE_STATISTICS",
    "ROUNDOFF_RELATIVE",
    "NO_SPREAD_RELATIVE",
    "roundoff_levels",
    "at_roundoff",
]

#: Percentiles (in percent) reported by default.  99.73 is the one-sided
#: "3 sigma" level of a normal distribution.
DEFAULT_PERCENTILES = (50.0, 90.0, 95.0, 99.0, 99.73, 99.9)

#: The percentiles of a run that its default exceedance thresholds are rounded from
#: (:func:`exceedance_thresholds`): thresholds exceeded by about half, a tenth, a hundredth
#: and a thousandth of the samples, whatever the vehicle's rates.
THRESHOLD_PERCENTILES = (50.0, 90.0, 99.0, 99.9)

#: Deployment columns of the results table, in reporting order.
DEPLOYMENT_COLUMNS = (
    "r_deploy_dps",
    "p_deploy_dps",
    "q_deploy_dps",
    "omega_deploy_dps",
    "alpha_deploy_deg",
    "qbar_deploy_pa",
    "mach_deploy",
    "altitude_deploy_m",
    "speed_deploy_m_s",
    "t_deploy_s",
)

_OK = "ok"
_PROB_UNIT = "-"
#: The suffixes of the two exceedance rows: failed samples counted as exceeding (the
#: conservative one, first), and the ok samples alone.
FAILED_EXCEEDING = " or failed"
OK_ONLY = " | ok"
#: The exceedance rows in words.
EXCEEDANCE_TEXT = (
    "P(x > t or failed): the samples above t plus those whose value is unknown (failed, or ok without a finite value), "
    "over all the samples (conservative: an unknown deployment state counted as exceeding); P(x > t | ok): over the "
    "ok samples with a finite value alone"
)
#: The percentile estimator of every table (NumPy's default, ``method="linear"``).
PERCENTILE_ESTIMATOR = (
    "NumPy's 'linear' (Hyndman & Fan 1996 definition 7): x_(h) interpolated linearly between order statistics, "
    "h = 1 + (n - 1) q"
)
_RESULT_COLUMNS = ["statistic", "value", "ci_low", "ci_high", "unit"]


# --------------------------------------------------------------------------
# results table: internal functions
# --------------------------------------------------------------------------
def status_counts(df) -> pd.Series:
    """Number of Monte Carlo samples per ``status``.

    Parameters
    ----------
    df : pandas.DataFrame
        Results table with a ``status`` column (``"ok"`` or a failure reason).

    Returns
    -------
    pandas.Series
        Integer counts indexed by status (index name ``"status"``, series name
        ``"count"``), ``"ok"`` first (also when zero), then the failure reasons
        by decreasing count.  Missing statuses are counted under NaN.

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"status": ["ok", "non_finite", "ok", "not_deployed"]})
    >>> status_counts(df).to_dict()
    {'ok': 2, 'non_finite': 1, 'not_deployed': 1}
    """
    _check_frame(df)
    counts = df["status"].value_counts(dropna=False, sort=False)
    items = [(k, int(v)) for k, v in counts.items()]
    ok = sum(v for k, v in items if isinstance(k, str) and k == _OK)
    others = [(k, v) for k, v in items if not (isinstance(k, str) and k == _OK)]
    others.sort(key=lambda kv: (-kv[1], str(kv[0])))
    keys = [_OK] + [k for k, _ in others]
    vals = [ok] + [v for _, v in others]
    out = pd.Series(vals, index=pd.Index(keys, dtype=object, name="status"), name="count", dtype="int64")
    return out


def _check_frame(df) -> None:
    if not isinstance(df, pd.DataFrame):
        raise ValueError(f"df must be a pandas.DataFrame, got {type(df).__name__}")
    if "status" not in df.columns:
        raise ValueError(
            f"df must have a 'status' column ('ok' or a failure reason); available columns: {list(df.columns)}"
        )


def _unit(column: str) -> str:
    for suffix, unit in (
        ("_dps", "deg/s"),
        ("_deg", "deg"),
        ("_pa", "Pa"),
        ("_m_s", "m/s"),
        ("_m", "m"),
        ("_s", "s"),
    ):
        if column.endswith(suffix):
            return unit
    if column.startswith("mach"):
        return "-"
    return ""


def _symbol(column: str) -> str:
    for suffix in ("_deploy_dps", "_dps"):
        if column.endswith(suffix) and len(column) > len(suffix):
            return column[: -len(suffix)]
    return column


def _pct_label(q: float) -> str:
    return f"P{q:g}"


def exceedance_thresholds(values, percentiles=THRESHOLD_PERCENTILES) -> tuple[float, ...]:
    """Round thresholds that span a run: each percentile of ``values`` rounded to a
    multiple of one step, the power of ten one below the largest of them (two
    significant digits of the largest), down rather than up where the nearest multiple
    lies above the largest value (no sample would exceed it), duplicates dropped,
    ascending.

    The default thresholds of :func:`yaw_rate_statistics` (and so of ``reentry-mc stats``
    and the report): a payload that spins at 60 deg/s and one that spins at 900 deg/s
    each get thresholds inside their own distribution. Non-finite values are ignored;
    no finite value, or a largest percentile of 0, gives no threshold.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.linspace(0.0, 200.0, 2001)   # P50 100, P90 180, P99 198, P99.9 199.8
    >>> exceedance_thresholds(x)
    (100.0, 180.0, 200.0)
    >>> exceedance_thresholds(10 * x)        # the same spread, ten times the rates
    (1000.0, 1800.0, 2000.0)
    >>> exceedance_thresholds([])
    ()
    """
    x = np.asarray(values, dtype=float).ravel()
    x = x[np.isfinite(x)]
    pcts = check_percentiles(percentiles)
    if x.size == 0 or not pcts:
        return ()
    qs = np.percentile(x, pcts)
    top = float(np.max(np.abs(qs)))
    if top == 0.0:
        return ()
    step = 10.0 ** (math.floor(math.log10(top)) - 1)
    largest = float(x.max())
    out = set()
    for q in qs:
        k = round(q / step)
        if k * step > largest:
            k = math.floor(q / step)
        out.add(float(f"{k * step:.12g}"))  # printed to 12 digits: 3 x 0.1 is 0.3, not 0.30000000000000004
    return tuple(sorted(out))


def _ok_values(df: pd.DataFrame, column: str, absolute: bool, ok: pd.Series):
    """Finite values of ``column`` on ok rows (magnitude if ``absolute``)."""
    col = df[column]
    if not (pd.api.types.is_numeric_dtype(col) or col.dtype == object):
        raise ValueError(f"column {column!r} must be numeric, got dtype {col.dtype}")
    try:
        vals = pd.to_numeric(col[ok], errors="raise").to_numpy(dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"column {column!r} must be numeric") from None
    finite = np.isfinite(vals)
    n_bad = int(vals.size - np.count_nonzero(finite))
    if n_bad:
        warnings.warn(
            f"{n_bad} row(s) with status 'ok' have a non-finite {column!r}; "
            f"they are excluded from its statistics (see attrs)",
            RuntimeWarning,
            stacklevel=3,
        )
    vals = vals[finite]
    if absolute:
        vals = np.abs(vals)
    return vals, n_bad


def _summary_rows(vals: np.ndarray, percentiles, conf: float, unit: str) -> list:
    rows = []
    nan = math.nan
    if vals.size == 0:
        names = ["mean", "std", "min"] + [_pct_label(q) for q in percentiles] + ["max"]
        return [(s, nan, nan, nan, unit) for s in names]
    xs = np.sort(vals)
    rows.append(("mean", *mean_ci_of(xs, conf), unit))
    rows.append(("std", *std_ci_of(xs, conf), unit))
    rows.append(("min", float(xs[0]), nan, nan, unit))
    for q in percentiles:
        rows.append((_pct_label(q), *percentile_ci_of_sorted(xs, q, conf), unit))
    rows.append(("max", float(xs[-1]), nan, nan, unit))
    return rows


def _frame(rows, columns=_RESULT_COLUMNS) -> pd.DataFrame:
    out = pd.DataFrame.from_records(rows, columns=columns)
    for c in ("value", "ci_low", "ci_high"):
        out[c] = out[c].astype(float)
    return out


def _base_attrs(df: pd.DataFrame, ok: pd.Series, conf: float) -> dict:
    counts = status_counts(df)
    return {
        "n_total": int(len(df)),
        "n_ok": int(ok.sum()),
        "n_failed": int(len(df) - ok.sum()),
        "status_counts": {(k if isinstance(k, str) else "nan"): int(v) for k, v in counts.items()},
        "confidence": conf,
    }


def ok_mask(df: pd.DataFrame) -> pd.Series:
    """The rows with ``status == "ok"``; ValueError (with the status counts) when there is none."""
    ok = df["status"].eq(_OK).fillna(False).astype(bool)
    if not ok.any():
        counts = status_counts(df)
        raise ValueError(
            f"no row has status == 'ok' (n_total={len(df)}, status counts: "
            f"{ {str(k): int(v) for k, v in counts.items()} }); "
            "statistics cannot be computed"
        )
    return ok


# --------------------------------------------------------------------------
# public tables
# --------------------------------------------------------------------------
def yaw_rate_statistics(
    df,
    *,
    column: str = "r_deploy_dps",
    absolute: bool = True,
    percentiles=DEFAULT_PERCENTILES,
    thresholds=None,
    confidence: float = 0.95,
) -> pd.DataFrame:
    """Summary statistics of the yaw rate at parachute deployment.

    Parameters
    ----------
    df : pandas.DataFrame
        Monte Carlo results table, one row per sample, with a ``status``
        column and ``column``.  Only rows with ``status == "ok"`` are used.
    column : str, optional
        Rate column, deg/s.  Default ``"r_deploy_dps"`` (yaw rate, signed by
        the separation side).
    absolute : bool, optional
        If True (default) use the magnitude ``|r|``: the sign only encodes the
        separation side and the parachute is sized for the magnitude.
    percentiles : sequence of float, optional
        Percentiles in percent, each in [0, 100].  Default
        :data:`DEFAULT_PERCENTILES` = (50, 90, 95, 99, 99.73, 99.9).
    thresholds : sequence of float, optional
        Thresholds, in the unit of ``column`` (deg/s for a rate), whose
        exceedance probability ``P(|r| > t)`` is reported, twice: counting
        every failed sample as exceeding, over all the samples (first: the
        conservative number), and over the ok samples alone.  Default None:
        chosen from the run, round numbers near its P50, P90, P99 and P99.9
        (:func:`exceedance_thresholds`).  Empty for none.
    confidence : float, optional
        Two-sided confidence level of every interval, in (0, 1).  Default 0.95.

    Returns
    -------
    pandas.DataFrame
        Tidy table, one row per statistic, columns ``statistic``, ``value``,
        ``ci_low``, ``ci_high``, ``unit``.  Rows: ``"mean"``, ``"std"``
        (ddof=1), ``"min"``, ``"P50"``, ..., ``"P99.73"``, ``"P99.9"``,
        ``"max"`` (unit deg/s), then for each threshold
        ``"P(|r| > 60 deg/s or failed)"`` (the samples above it and every
        sample whose value is unknown: failed, or ok without a finite value,
        over all the samples) and ``"P(|r| > 60 deg/s | ok)"`` (over the ok
        samples with a finite value) (fractions, unit ``"-"``; ``"P(r > ...)"``
        when ``absolute=False``). Percentiles by NumPy's ``linear`` estimator
        (:data:`PERCENTILE_ESTIMATOR`).
        CI methods: Student t (mean), Bonett 2006 (std), distribution-free
        order statistics with exact binomial ranks (percentiles; NaN bound
        when n is too small for it to exist), Clopper-Pearson (exceedance);
        min and max have no CI (NaN bounds).  See the module docstring for
        the references.

        ``.attrs``: ``n_total``, ``n_ok``, ``n_failed`` (rows whose status is
        not ``"ok"``), ``status_counts`` (dict), ``column``, ``absolute``,
        ``confidence``, ``n_used`` (values entering the statistics),
        ``n_nonfinite_ok`` (ok rows with a non-finite value, excluded with a
        RuntimeWarning), ``percentiles``, ``percentile_estimator``,
        ``thresholds``, ``thresholds_source`` (``"run"``: chosen from the
        values; ``"given"``), ``exceedance`` (the two kinds of rows in words),
        ``ci_methods``.

    Raises
    ------
    ValueError
        If ``column`` or ``status`` is missing, no row is ok, ``confidence``
        is not in (0, 1), or a percentile is not in [0, 100].

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> rng = np.random.default_rng(1)
    >>> df = pd.DataFrame({"status": ["ok"] * 999 + ["non_finite"],
    ...                    "r_deploy_dps": np.r_[rng.normal(0, 20, 999), np.nan]})
    >>> tab = yaw_rate_statistics(df)
    >>> list(tab["statistic"])[:5]
    ['mean', 'std', 'min', 'P50', 'P90']
    >>> tab.attrs["n_ok"], tab.attrs["n_failed"]
    (999, 1)
    >>> tab.attrs["thresholds"]   # from the run: near P50, P90, P99 (13.5, 32.9, 51.5 for |N(0, 20)|), P99.9
    [13.0, 33.0, 52.0, 71.0]
    >>> t = tab.set_index("statistic")
    >>> row = t.loc["P(|r| > 52 deg/s | ok)"]
    >>> bool(row.ci_low <= row.value <= row.ci_high)
    True
    >>> t90 = yaw_rate_statistics(df, thresholds=[90]).set_index("statistic")
    >>> float(t90.loc["P(|r| > 90 deg/s or failed)", "value"])  # the failed sample counted as exceeding
    0.001
    >>> t90.attrs["thresholds_source"]
    'given'
    """
    _check_frame(df)
    if not isinstance(column, str) or column not in df.columns:
        raise ValueError(f"column must name a column of df, got {column!r}; available columns: {list(df.columns)}")
    if not isinstance(absolute, (bool, np.bool_)):
        raise ValueError(f"absolute must be True or False, got {absolute!r}")
    absolute = bool(absolute)
    conf = check_confidence(confidence)
    pcts = check_percentiles(percentiles)
    source = "run" if thresholds is None else "given"
    thresholds = None if thresholds is None else check_thresholds(thresholds)

    ok = ok_mask(df)
    vals, n_bad = _ok_values(df, column, absolute, ok)
    if thresholds is None:
        thresholds = exceedance_thresholds(vals)
    unit = _unit(column) or "deg/s"
    rows = _summary_rows(vals, pcts, conf, unit)

    sym = _symbol(column)
    sym = f"|{sym}|" if absolute else sym
    n_total = int(len(df))
    n_unknown = n_total - int(vals.size)  # failed samples and ok ones without a finite value
    for t in thresholds:
        k = int(np.count_nonzero(vals > t))
        # conservative first: a failed sample (its deployment state unknown) counted as exceeding
        k_all = k + n_unknown
        ci_all = clopper_pearson(k_all, n_total, conf)
        rows.append((exceedance_label(sym, t, unit, FAILED_EXCEEDING), k_all / n_total, *ci_all, _PROB_UNIT))
        if vals.size:
            ci_ok = clopper_pearson(k, vals.size, conf)
            rows.append((exceedance_label(sym, t, unit, OK_ONLY), k / vals.size, *ci_ok, _PROB_UNIT))
        else:
            rows.append((exceedance_label(sym, t, unit, OK_ONLY), math.nan, math.nan, math.nan, _PROB_UNIT))

    out = _frame(rows)
    attrs = _base_attrs(df, ok, conf)
    attrs.update(
        column=column,
        absolute=absolute,
        n_used=int(vals.size),
        n_nonfinite_ok=n_bad,
        percentiles=list(pcts),
        percentile_estimator=PERCENTILE_ESTIMATOR,
        thresholds=list(thresholds),
        thresholds_source=source,
        exceedance=EXCEEDANCE_TEXT,
        ci_methods=dict(CI_METHODS),
    )
    out.attrs.update(attrs)
    return out


def exceedance_label(symbol: str, threshold: float, unit: str, kind: str) -> str:
    """The statistic's name of an exceedance row: ``P(|r| > 90 deg/s or failed)`` (a failed
    sample counted as exceeding, over all the samples) or ``P(|r| > 90 deg/s | ok)`` (over
    the ok samples)."""
    return f"P({symbol} > {threshold:g} {unit}{kind})"


def deployment_statistics(
    df,
    columns=None,
    *,
    absolute=None,
    percentiles=DEFAULT_PERCENTILES,
    confidence: float = 0.95,
) -> pd.DataFrame:
    """Summary statistics of several deployment quantities at once.

    Parameters
    ----------
    df : pandas.DataFrame
        Monte Carlo results table with a ``status`` column; only rows with
        ``status == "ok"`` are used.
    columns : str or sequence of str, optional
        Quantities to summarise.  Default: every column of
        :data:`DEPLOYMENT_COLUMNS` present in ``df`` (rates ``*_dps`` in
        deg/s, ``alpha_deploy_deg`` deg, ``qbar_deploy_pa`` Pa,
        ``mach_deploy`` -, ``altitude_deploy_m`` m, ``speed_deploy_m_s`` m/s,
        ``t_deploy_s`` s).
    absolute : None, bool or mapping of str to bool, optional
        Use the magnitude of the values.  None (default): magnitude for rate
        columns (name ending in ``_dps``), signed for the others.  A bool
        applies to every column; a mapping overrides per column (columns not
        in it follow the default rule).
    percentiles : sequence of float, optional
        Percentiles in percent, each in [0, 100].  Default
        :data:`DEFAULT_PERCENTILES`.
    confidence : float, optional
        Two-sided confidence level in (0, 1).  Default 0.95.

    Returns
    -------
    pandas.DataFrame
        Tidy table with one block of rows per quantity; columns
        ``quantity`` (the column name), ``absolute`` (bool, magnitude used),
        ``statistic`` (``"mean"``, ``"std"``, ``"min"``, ``"P50"``, ...,
        ``"max"``), ``value``, ``ci_low``, ``ci_high``, ``unit``.  Same CI
        methods as :func:`yaw_rate_statistics` (no exceedance rows).
        ``.attrs``: ``n_total``, ``n_ok``, ``n_failed``, ``status_counts``,
        ``confidence``, ``columns``, ``absolute`` (dict), ``n_used`` (dict),
        ``n_nonfinite_ok`` (dict), ``percentiles``, ``percentile_estimator``,
        ``ci_methods``.

    Raises
    ------
    ValueError
        Missing column, no deployment column in ``df``, no ok row, or
        ``confidence`` / ``percentiles`` out of range.

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> rng = np.random.default_rng(2)
    >>> df = pd.DataFrame({"status": ["ok"] * 500,
    ...                    "r_deploy_dps": rng.normal(0, 20, 500),
    ...                    "altitude_deploy_m": rng.normal(4000, 150, 500)})
    >>> tab = deployment_statistics(df)
    >>> tab.attrs["absolute"]
    {'r_deploy_dps': True, 'altitude_deploy_m': False}
    >>> tab[tab.quantity == "altitude_deploy_m"].unit.iloc[0]
    'm'
    """
    _check_frame(df)
    if columns is None:
        cols = [c for c in DEPLOYMENT_COLUMNS if c in df.columns]
        if not cols:
            raise ValueError(
                f"columns=None but df has none of the deployment columns "
                f"{list(DEPLOYMENT_COLUMNS)}; pass columns explicitly"
            )
    else:
        if isinstance(columns, str):
            columns = [columns]
        cols = []
        for c in columns:
            if not isinstance(c, str) or c not in df.columns:
                raise ValueError(f"columns must name columns of df; {c!r} is not one of {list(df.columns)}")
            if c not in cols:
                cols.append(c)
        if not cols:
            raise ValueError("columns must contain at least one column name")

    if absolute is None:
        absmap = {c: c.endswith("_dps") for c in cols}
    elif isinstance(absolute, (bool, np.bool_)):
        absmap = {c: bool(absolute) for c in cols}
    elif isinstance(absolute, Mapping):
        unknown = [k for k in absolute if k not in cols]
        if unknown:
            raise ValueError(f"absolute mapping has keys {unknown} that are not among the summarised columns {cols}")
        absmap = {c: bool(absolute.get(c, c.endswith("_dps"))) for c in cols}
    else:
        raise ValueError(f"absolute must be None, a bool or a mapping column -> bool, got {absolute!r}")

    conf = check_confidence(confidence)
    pcts = check_percentiles(percentiles)
    ok = ok_mask(df)

    rows = []
    n_used, n_nonfinite = {}, {}
    for c in cols:
        vals, n_bad = _ok_values(df, c, absmap[c], ok)
        if vals.size == 0:
            warnings.warn(
                f"column {c!r} has no finite value on ok rows; its statistics are NaN",
                RuntimeWarning,
                stacklevel=2,
            )
        n_used[c] = int(vals.size)
        n_nonfinite[c] = n_bad
        for r in _summary_rows(vals, pcts, conf, _unit(c)):
            rows.append((c, absmap[c], *r))

    out = _frame(rows, columns=["quantity", "absolute"] + _RESULT_COLUMNS)
    out["absolute"] = out["absolute"].astype(bool)
    attrs = _base_attrs(df, ok, conf)
    attrs.update(
        columns=list(cols),
        absolute=absmap,
        n_used=n_used,
        n_nonfinite_ok=n_nonfinite,
        percentiles=list(pcts),
        percentile_estimator=PERCENTILE_ESTIMATOR,
        ci_methods={k: v for k, v in CI_METHODS.items() if k != "exceedance"},
    )
    out.attrs.update(attrs)
    return out


#: Quantities of the deployment envelope table, in order, with their labels.
ENVELOPE_QUANTITIES = {
    "r_deploy_dps": "yaw rate |r|",
    "p_deploy_dps": "roll rate |p|",
    "q_deploy_dps": "pitch rate |q|",
    "omega_deploy_dps": "total rate |omega|",
    "alpha_deploy_deg": "angle of attack",
    "qbar_deploy_pa": "dynamic pressure",
    "mach_deploy": "Mach",
    "altitude_deploy_m": "altitude",
    "speed_deploy_m_s": "speed",
    "t_deploy_s": "time",
}
#: Statistics of the envelope table, in order (names as in :func:`deployment_statistics`).
ENVELOPE_STATISTICS = ("mean", "std", "P50", "P90", "P99", "P99.73", "max")


def envelope_table(df: pd.DataFrame) -> pd.DataFrame:
    """The deployment envelope (tidy): the rows of :func:`deployment_statistics` for
    :data:`ENVELOPE_QUANTITIES` x :data:`ENVELOPE_STATISTICS`, numbers unchanged.

    Columns: ``quantity``, ``label``, ``absolute``, ``statistic``, ``value``, ``ci_low``,
    ``ci_high``, ``unit``; ``.attrs`` from :func:`deployment_statistics`.
    """
    stats = deployment_statistics(df, columns=[c for c in ENVELOPE_QUANTITIES if c in df.columns])
    tab = stats[stats["statistic"].isin(ENVELOPE_STATISTICS)].copy()
    order = {s: i for i, s in enumerate(ENVELOPE_STATISTICS)}
    qorder = {q: i for i, q in enumerate(ENVELOPE_QUANTITIES)}
    tab["_q"] = tab["quantity"].map(qorder)
    tab["_s"] = tab["statistic"].map(order)
    tab = tab.sort_values(["_q", "_s"], kind="stable").drop(columns=["_q", "_s"]).reset_index(drop=True)
    tab.insert(1, "label", tab["quantity"].map(ENVELOPE_QUANTITIES))
    tab.attrs.update(stats.attrs)
    return tab


def ok_values(df: pd.DataFrame, column: str = "r_deploy_dps", absolute: bool = True) -> np.ndarray:
    """The finite values of ``column`` on the ok rows, in sample order (magnitudes if
    ``absolute``); ValueError when there is none."""
    _check_frame(df)
    if column not in df.columns:
        raise ValueError(f"invalid df: missing column {column!r}")
    ok = df["status"].eq(_OK).fillna(False).astype(bool)
    d = df[ok]
    if "sample" in d.columns:
        d = d.sort_values("sample", kind="stable")
    x = pd.to_numeric(d[column], errors="coerce").to_numpy(dtype=float)
    x = x[np.isfinite(x)]
    if absolute:
        x = np.abs(x)
    if x.size == 0:
        raise ValueError(f"invalid df: no ok sample with a finite {column}")
    return x


def running_percentile(x, q: float = 99.0, points: int = 40, confidence: float = 0.95) -> pd.DataFrame:
    """The percentile P<q> of the first n values of ``x`` with its order-statistic interval,
    for about ``points`` values of n spaced geometrically from 10 to ``len(x)``: how an
    estimate converges with the sample count.

    Returns a DataFrame with columns ``n``, ``estimate``, ``ci_low``, ``ci_high`` (NaN where
    a bound does not exist yet at that n).
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    if n == 0:
        raise ValueError("invalid x: no value")
    conf = check_confidence(confidence)
    ns = np.unique(np.round(np.geomspace(min(n, 10), n, num=max(2, int(points)))).astype(int))
    rows = [(int(k), *percentile_ci_of_sorted(np.sort(x[:k]), float(q), conf)) for k in ns]
    return pd.DataFrame.from_records(rows, columns=["n", "estimate", "ci_low", "ci_high"])


#: A value whose magnitude is below this fraction of the scale of its unit's quantities
#: (:func:`roundoff_levels`) is round-off of a quantity that is zero (e.g. the roll rate
#: at deployment of a case that never rolls, 1.4e-14 deg/s): it is reported as 0. Double
#: precision carries about 16 digits; a few thousand integration steps lose a few of them,
#: so 1e-9 of the scale is far above the round-off and far below any physical effect.
ROUNDOFF_RELATIVE = 1e-9
#: A quantity whose standard deviation is below this fraction of its own scale has no
#: spread: its values agree to six significant digits, more than any report prints, and
#: what varies is the numerical resolution (e.g. the altitude at a pressure switch that no
#: dispersion moves: the trajectory's interpolation between its nodes, below a millimetre
#: at 4572 m).
NO_SPREAD_RELATIVE = 1e-6


def roundoff_levels(tab: pd.DataFrame) -> dict[str, dict[str, Any]]:
    """For each quantity of an envelope (or :func:`deployment_statistics`) table: its
    ``scale`` (the largest magnitude of any statistic of the quantities sharing its unit:
    the rates together), ``zero_below`` (``ROUNDOFF_RELATIVE`` x that scale: smaller
    magnitudes are round-off, reported as 0) and ``no_spread`` (its std is below
    ``NO_SPREAD_RELATIVE`` x its own largest magnitude, or every statistic of it is below
    ``zero_below``: a quantity that is zero but for round-off)."""
    vals = tab.assign(_abs=tab["value"].abs())
    own = vals.groupby("quantity", sort=False)["_abs"].max()
    unit_of = vals.groupby("quantity", sort=False)["unit"].first()
    by_unit = own.groupby(unit_of).max()
    out: dict[str, dict[str, Any]] = {}
    for q in own.index:
        scale = float(by_unit[unit_of[q]])
        std = vals[(vals["quantity"] == q) & (vals["statistic"] == "std")]["value"]
        s = float(std.iloc[0]) if len(std) else math.nan
        zero_below = ROUNDOFF_RELATIVE * scale
        # no spread: the std is at the numerical resolution of the values, or the quantity is round-off of zero throughout
        no_spread = bool(np.isfinite(s) and (s <= NO_SPREAD_RELATIVE * float(own[q]) or float(own[q]) < zero_below))
        out[q] = {"scale": scale, "zero_below": zero_below, "no_spread": no_spread}
    return out


def at_roundoff(value: float, scale: float) -> bool:
    """Whether ``value`` is round-off of zero on a quantity of magnitude ``scale``."""
    return bool(np.isfinite(value) and np.isfinite(scale) and abs(value) < ROUNDOFF_RELATIVE * abs(scale))
