"""The worst cases of a run, and which of their inputs lie in the tails of the distribution.

- :func:`worst_samples`: the k samples with the largest (or smallest) value of a column:
  by magnitude for a rate (a column ending ``_dps``: the sign of r only says on which side
  the separation bubble sits), by value for any other column. Only ok samples with a
  finite value are ranked: a failed sample has no state at deployment to rank (it is
  flagged by its ``status`` and listed in the report's "Samples not ok"; replay it by its
  index). Ties go to the lower sample index.
- :func:`input_percentiles`: for given samples, each dispersed input's percentile rank
  among all the samples of the run (``100 (#below + #equal / 2) / n``, the "mean" rank of
  ``scipy.stats.percentileofscore``), flagged when it lies beyond the tail level (below
  P5 or above P95 by default): which inputs made a worst case. An angle drawn uniformly
  over a full turn (:func:`full_turn_inputs`) has no tail: 358.6 deg is next to 0 deg, and
  every value is as likely as any other, so its percentile is meaningless; it gets its
  value only, never a flag.

:mod:`reentry_mc.replay` reruns the samples :func:`worst_samples` picks; the report shows
:func:`input_percentiles` of its worst cases.
"""

from __future__ import annotations

import numbers

import numpy as np
import pandas as pd

from ..errors import invalid

__all__ = [
    "worst_samples",
    "input_percentiles",
    "full_turn_inputs",
    "magnitude_column",
    "DEFAULT_WORST",
    "TAIL_PERCENT",
    "RATE_SUFFIX",
    "FULL_TURN_DEG",
]

#: Worst cases shown by the report (and replayed by the README's workflow).
DEFAULT_WORST = 10
#: An input is "in its tail" below this percentile or above 100 minus it.
TAIL_PERCENT = 5.0
#: Columns ranked by magnitude: the rates.
RATE_SUFFIX = "_dps"


#: A full turn, deg: an angle input drawn uniformly over at least this width covers every
#: direction (a roll angle, the azimuth of a c.g. offset, a wind direction).
FULL_TURN_DEG = 360.0


def full_turn_inputs(metadata) -> list[str]:
    """The inputs of a run that are angles drawn uniformly over a full turn, from its
    metadata (a results frame's ``attrs`` or :func:`reentry_mc.read_metadata`): unit
    ``"deg"`` (``units``) and a ``uniform`` distribution (``dispersions``) whose
    ``high - low`` is at least :data:`FULL_TURN_DEG`.

    >>> full_turn_inputs({"units": {"phib0_deg": "deg", "theta0_deg": "deg", "p0_dps": "deg/s"},
    ...                   "dispersions": {"phib0_deg": {"dist": "uniform", "low": 0.0, "high": 360.0},
    ...                                   "theta0_deg": {"dist": "uniform", "low": -60.0, "high": 60.0},
    ...                                   "p0_dps": {"dist": "uniform", "low": -400.0, "high": 400.0}}})
    ['phib0_deg']
    """
    units = dict(metadata.get("units") or {})
    out = []
    for name, d in dict(metadata.get("dispersions") or {}).items():
        if units.get(name) != "deg" or not isinstance(d, dict) or d.get("dist") != "uniform":
            continue
        try:
            width = float(d["high"]) - float(d["low"])
        except (KeyError, TypeError, ValueError):
            continue
        if width >= FULL_TURN_DEG:
            out.append(name)
    return out


def magnitude_column(column: str) -> bool:
    """Whether ``column`` is ranked by magnitude (a rate, ``*_dps``)."""
    return column.endswith(RATE_SUFFIX)


def _ok(df: pd.DataFrame) -> np.ndarray:
    return df["status"].eq("ok").fillna(False).to_numpy(dtype=bool)


def worst_samples(
    df: pd.DataFrame, by: str = "r_deploy_dps", k: int = DEFAULT_WORST, *, lowest: bool = False
) -> pd.DataFrame:
    """The ``k`` worst ok samples by column ``by``.

    Parameters
    ----------
    df : DataFrame
        A results frame (``sample``, ``status`` and ``by``).
    by : str
        A numeric column: a rate (``*_dps``) is ranked by magnitude, any other by value.
    k : int
        How many, >= 1 (all the ranked samples when fewer).
    lowest : bool
        Take the smallest values instead of the largest (e.g. the lowest deployment
        altitude).

    Returns
    -------
    DataFrame
        ``rank`` (1 = worst), ``sample``, ``value`` (the ranked value: ``|x|`` for a rate),
        in rank order; ``.attrs``: ``by``, ``magnitude``, ``lowest``, ``n_ranked`` (ok
        samples with a finite value), ``n_excluded`` (the others, failed samples first).
    """
    if not isinstance(df, pd.DataFrame) or "sample" not in df.columns or "status" not in df.columns:
        raise invalid("df", type(df).__name__, "a results DataFrame with 'sample' and 'status' columns")
    if (
        not isinstance(by, str)
        or by not in df.columns
        or by in ("sample", "status", "status_detail")
        or not pd.api.types.is_numeric_dtype(df[by])
    ):
        cols = [
            c
            for c in df.columns
            if c not in ("sample", "status", "status_detail") and pd.api.types.is_numeric_dtype(df[c])
        ]
        raise invalid("by", repr(by), f"a numeric column of the results: {', '.join(cols)}")
    if isinstance(k, bool) or not isinstance(k, numbers.Integral) or k < 1:
        raise invalid("worst", repr(k), "an integer >= 1")
    x = df[by].to_numpy(dtype=np.float64, na_value=np.nan)
    if magnitude_column(by):
        x = np.abs(x)
    keep = _ok(df) & np.isfinite(x)
    samples = df["sample"].to_numpy(dtype=np.int64)[keep]
    vals = x[keep]
    key = vals if lowest else -vals
    order = np.lexsort((samples, key))[: int(k)]  # by value, then by sample index
    out = pd.DataFrame(
        {"rank": np.arange(1, order.size + 1, dtype=np.int64), "sample": samples[order], "value": vals[order]}
    )
    out.attrs.update(
        by=by,
        magnitude=magnitude_column(by),
        lowest=bool(lowest),
        n_ranked=int(keep.sum()),
        n_excluded=int((~keep).sum()),
    )
    return out


def input_percentiles(
    df: pd.DataFrame, samples, inputs=None, *, tail: float = TAIL_PERCENT, full_turn=None
) -> pd.DataFrame:
    """Each input's percentile rank, among all the samples of ``df``, for ``samples``.

    Parameters
    ----------
    df : DataFrame
        A results frame: its rows are the distribution of each input (every sample has
        its inputs, failed ones included).
    samples : sequence of int
        Sample indices (values of the ``sample`` column).
    inputs : sequence of str, optional
        Input columns (default: the dispersed inputs,
        :func:`reentry_mc.stats.sensitivity.dispersed_inputs`).
    tail : float
        Tail level in percent: flagged ``"low"`` below it, ``"high"`` above 100 - tail.
    full_turn : sequence of str, optional
        Inputs that are angles drawn uniformly over a full turn: their percentile is NaN
        and they are never flagged. Default: :func:`full_turn_inputs` of ``df.attrs`` (the
        results file's metadata).

    Returns
    -------
    DataFrame
        One row per (sample, input), in the order given: ``sample``, ``input``, ``value``,
        ``percentile`` (``100 (#below + #equal / 2) / n``; NaN for a full-turn angle),
        ``tail`` (``"low"``, ``"high"`` or ``""``), ``full_turn`` (bool). ``.attrs``:
        ``tail``, ``n``, ``full_turn`` (the list).
    """
    from .sensitivity import dispersed_inputs

    if not isinstance(df, pd.DataFrame) or "sample" not in df.columns:
        raise invalid("df", type(df).__name__, "a results DataFrame with a 'sample' column")
    if not (isinstance(tail, numbers.Real) and 0.0 < float(tail) < 50.0):
        raise invalid("tail", repr(tail), "a percentage in (0, 50), e.g. 5")
    cols = list(dispersed_inputs(df) if inputs is None else inputs)
    missing = [c for c in cols if c not in df.columns]
    if missing:
        raise invalid("inputs", repr(missing), "input columns of the results")
    index = pd.Index(df["sample"].to_numpy(dtype=np.int64))
    wanted = [int(s) for s in samples]
    pos = index.get_indexer(wanted)
    if (pos < 0).any():
        raise invalid("samples", wanted[int(np.flatnonzero(pos < 0)[0])], "sample indices of the results")
    turn = set(full_turn_inputs(df.attrs) if full_turn is None else full_turn)
    rows = []
    n = len(df)
    for c in cols:
        x = df[c].to_numpy(dtype=np.float64, na_value=np.nan)
        xs = np.sort(x[np.isfinite(x)])
        m = xs.size
        for s, p in zip(wanted, pos):
            v = float(x[p])
            if m == 0 or not np.isfinite(v) or c in turn:
                pct = float("nan")
            else:
                below = np.searchsorted(xs, v, side="left")
                equal = np.searchsorted(xs, v, side="right") - below
                pct = 100.0 * (below + 0.5 * equal) / m
            flag = "low" if pct < tail else "high" if pct > 100.0 - tail else ""
            rows.append((s, c, v, pct, flag, c in turn))
    out = pd.DataFrame.from_records(rows, columns=["sample", "input", "value", "percentile", "tail", "full_turn"])
    order = {s: i for i, s in enumerate(wanted)}
    out = out.sort_values("sample", key=lambda col: col.map(order), kind="stable").reset_index(drop=True)
    out.attrs.update(tail=float(tail), n=int(n), full_turn=[c for c in cols if c in turn])
    return out
