"""Requirements verified by order statistics: the verdict a recovery designer can sign.

A requirement is "at least ``coverage`` of the cases are inside every limit, shown with
``confidence``" (e.g. 99 % of cases at 90 % confidence): the limits hold jointly. The
verdict is that of the row of **all limits jointly** (the samples outside at least one
limit, each counted once); the rows of each limit say which one is the problem (each may
pass while the joint row fails). For each row, with n samples of which k fall outside:

- the observed fraction outside, ``k / n``;
- its **one-sided Clopper-Pearson upper bound** at ``confidence`` (Clopper & Pearson
  1934): the largest fraction ``u`` with ``P(Binomial(n, u) <= k) >= 1 - confidence``,
  i.e. ``u = Beta^-1(confidence; k + 1, n - k)`` (1 when k = n);
- the **one-sided order-statistic tolerance bound** of the quantity: the upper bound
  that covers at least ``coverage`` of the population with ``confidence`` is the order
  statistic ``x_(r)``, ``r`` the smallest rank with
  ``P(Binomial(n, coverage) <= r - 1) >= confidence`` (Wilks 1941; Hahn & Meeker,
  *Statistical Intervals*, 1991, sec. 5.3); for a lower limit, ``x_(n + 1 - r)``. It does
  not exist when ``n < ln(1 - confidence) / ln(coverage)`` (230 samples at 99/90);
- the verdict: **PASS** when the tolerance bound lies inside the limit, which is the
  same as the Clopper-Pearson bound of the fraction outside being at most
  ``1 - coverage`` (both say ``k <= n - r``); **FAIL** otherwise; **NOT ENOUGH SAMPLES**
  when no rank exists for this n (whatever the data).

Semantics:

- Rates (columns ending ``_dps``) are bounded in magnitude: ``|r| <= 90`` for
  ``r_deploy_dps = { max = 90 }``.
- A failed sample (``status != "ok"``: its deployment state is unknown) counts as
  outside every limit: in the fraction, in the Clopper-Pearson bound (k of n, n the total
  number of samples) and in the tolerance bound (as +inf for an upper limit, -inf for a
  lower one). So does an ok sample whose value is NaN. Nothing is dropped.
- "Inside" includes the limit itself (``value <= max``, ``value >= min``).
- A two-sided limit (``min`` and ``max``) is verified on each side (one row each, each
  with its own one-sided tolerance bound), and the requirement applies to the fraction
  outside **either** side: a third row (side ``"either"``) counts the samples below the
  minimum or above the maximum, and its Clopper-Pearson bound must be at most
  ``1 - coverage``. The limit passes when that row passes (which implies both sides pass).
- A frame must carry the run's metadata (``rm.read_results``; ``pd.read_parquet`` drops
  it): it says whether the samples are independent and whether the run stopped by a rule.
  A run that stopped by its rule (``until``) is judged at the look it stopped at with the
  repeated bounds of :mod:`reentry_mc.stats.sequential`, which hold whatever look a rule
  chose: the rank r of that look, and the Clopper-Pearson bound at the look's confidence.

The limits file (TOML)::

    [requirement]
    coverage = 0.99
    confidence = 0.90
    [limits]
    r_deploy_dps = { max = 90 }        # on |r|: rates are bounded in magnitude
    qbar_deploy_pa = { max = 5000 }
    alpha_deploy_deg = { min = 60, max = 120 }

References
----------
.. [W41] S. S. Wilks, "Determination of sample sizes for setting tolerance limits",
   *Annals of Mathematical Statistics* 12(1), 91-96, 1941.
.. [HM91] G. J. Hahn and W. Q. Meeker, *Statistical Intervals: A Guide for Practitioners*,
   Wiley, 1991, ch. 5.
.. [CP34] C. J. Clopper and E. S. Pearson, "The use of confidence or fiducial limits
   illustrated in the case of the binomial", *Biometrika* 26(4), 404-413, 1934.
"""

from __future__ import annotations

import math
import numbers
import os
import re
import sys
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
import pandas as pd

from .. import distributions
from ..errors import config_error, invalid

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "Limit",
    "Requirement",
    "Limits",
    "read_limits",
    "as_limits",
    "required_n",
    "tolerance_rank",
    "tolerance_bound",
    "cp_upper",
    "verify",
    "limit_values",
    "is_rate",
    "PASS",
    "FAIL",
    "NOT_ENOUGH",
    "VERDICTS",
]

PASS = "PASS"
FAIL = "FAIL"
NOT_ENOUGH = "NOT ENOUGH SAMPLES"
#: The verdicts, best first.
VERDICTS = (PASS, FAIL, NOT_ENOUGH)
#: Suffix of the rate columns, bounded in magnitude.
RATE_SUFFIX = "_dps"
_OK = "ok"


def is_rate(quantity: str) -> bool:
    """Whether a column is a rate (deg/s), bounded in magnitude by a limit."""
    return quantity.endswith(RATE_SUFFIX)


# ====================================================================== binomial ranks and bounds
def _check_fraction(name: str, x) -> float:
    if isinstance(x, bool) or not isinstance(x, numbers.Real) or not (0.0 < float(x) < 1.0):
        raise invalid(name, repr(x), "a number in the open interval (0, 1), e.g. 0.99")
    return float(x)


def _check_count(name: str, k, low: int = 0) -> int:
    if isinstance(k, bool) or not isinstance(k, numbers.Integral) or k < low:
        raise invalid(name, repr(k), f"an integer >= {low}")
    return int(k)


def tolerance_rank(n: int, coverage: float, confidence: float) -> int | None:
    """The rank r of the one-sided upper tolerance bound ``x_(r)`` of n samples: the
    smallest r with ``P(Binomial(n, coverage) <= r - 1) >= confidence`` (Wilks 1941).

    None when no rank exists (``coverage**n > 1 - confidence``: n too small).

    >>> tolerance_rank(230, 0.99, 0.90), tolerance_rank(229, 0.99, 0.90)
    (230, None)
    >>> tolerance_rank(1000, 0.99, 0.90)
    995
    """
    n = _check_count("n", n, 1)
    p = _check_fraction("coverage", coverage)
    c = _check_fraction("confidence", confidence)

    def cdf(k: int) -> float:
        return float(distributions.binom_cdf(k, n, p))

    # smallest k with cdf(k) >= c: from the normal approximation's quantile, then walked to
    # the exact one
    k = math.ceil(min(max(distributions.binom_normal_quantile(c, n, p), 0.0), n))
    while k > 0 and cdf(k - 1) >= c:
        k -= 1
    while k <= n and cdf(k) < c:
        k += 1
    r = k + 1
    return r if r <= n else None


def tolerance_bound(values, coverage: float, confidence: float, *, upper: bool = True) -> tuple[float, int | None]:
    """The one-sided order-statistic tolerance bound of ``values`` and its rank (ascending).

    Upper: ``x_(r)`` with :func:`tolerance_rank`; lower: ``x_(n + 1 - r)``. Values may be
    +inf/-inf (failed samples). Returns ``(nan, None)`` when no rank exists.
    """
    x = np.asarray(values, dtype=np.float64).ravel()
    if np.isnan(x).any():
        raise ValueError("tolerance_bound: values hold NaN; give failed samples as +inf (upper) or -inf (lower)")
    r = tolerance_rank(x.size, coverage, confidence)
    if r is None:
        return math.nan, None
    rank = r if upper else x.size + 1 - r
    return float(np.partition(x, rank - 1)[rank - 1]), rank


def cp_upper(k: int, n: int, confidence: float) -> float:
    """One-sided Clopper-Pearson upper confidence bound of a binomial fraction, k of n:
    ``Beta^-1(confidence; k + 1, n - k)``, 1 when k = n.

    >>> round(cp_upper(0, 230, 0.90), 5)
    0.00996
    """
    n = _check_count("n", n, 1)
    k = _check_count("k", k, 0)
    if k > n:
        raise invalid("k", k, f"0 <= k <= n = {n}")
    c = _check_fraction("confidence", confidence)
    return 1.0 if k == n else float(distributions.beta_ppf(c, k + 1, n - k))


def required_n(coverage: float, confidence: float, failures: int = 0) -> int:
    """The smallest sample count that can demonstrate the requirement with ``failures``
    samples outside the limit: the smallest n with
    ``P(Binomial(n, 1 - coverage) <= failures) <= 1 - confidence``.

    For no failure it is ``ceil(ln(1 - confidence) / ln(coverage))``.

    >>> required_n(0.99, 0.90), required_n(0.99, 0.90, failures=1), required_n(0.99, 0.95)
    (230, 388, 299)
    """
    p = _check_fraction("coverage", coverage)
    c = _check_fraction("confidence", confidence)
    k = _check_count("failures", failures, 0)
    q = 1.0 - p

    def ok(n: int) -> bool:
        return n > k and float(distributions.binom_cdf(k, n, q)) <= 1.0 - c

    lo = max(k + 1, int(math.log(1.0 - c) / math.log(p)))  # the k = 0 count is a lower bound for any k
    hi = max(lo, 1)
    while not ok(hi):
        hi *= 2
    while lo < hi:  # P(B <= k) decreases with n: bisect for the smallest n
        mid = (lo + hi) // 2
        if ok(mid):
            hi = mid
        else:
            lo = mid + 1
    return lo


# ====================================================================== the limits file
@dataclass(frozen=True)
class Requirement:
    """Coverage and confidence of a requirement (``[requirement]``)."""

    coverage: float
    confidence: float

    def __post_init__(self):
        _check_fraction("requirement.coverage", self.coverage)
        _check_fraction("requirement.confidence", self.confidence)

    def text(self) -> str:
        return f"{_pct(self.coverage)} of cases at {_pct(self.confidence)} confidence"


@dataclass(frozen=True)
class Limit:
    """Bounds on one quantity at deployment (``min``, ``max`` or both; None where absent)."""

    quantity: str
    min: float | None = None
    max: float | None = None
    line: int | None = None

    @property
    def magnitude(self) -> bool:
        """Rates are bounded in magnitude."""
        return is_rate(self.quantity)

    @property
    def label(self) -> str:
        return f"|{self.quantity}|" if self.magnitude else self.quantity


@dataclass(frozen=True)
class Limits:
    """A parsed limits file: the requirement and the limits, in file order."""

    requirement: Requirement
    limits: tuple[Limit, ...]
    source: str | None = None


def _pct(x: float) -> str:
    return f"{100.0 * x:.10g} %"


def _line_of(text: str, table: str, key: str | None) -> int | None:
    """1-based line of ``key`` in ``[table]`` (or of ``[table.key]`` / the ``[table]`` header)."""
    current = None
    header = re.compile(r"^\s*\[\s*([A-Za-z0-9_.\-\s\"']+?)\s*\]\s*(#.*)?$")
    for i, line in enumerate(text.splitlines(), start=1):
        m = header.match(line)
        if m:
            current = m.group(1).replace(" ", "").replace('"', "").replace("'", "")
            if key is None and current == table:
                return i
            if key is not None and current == f"{table}.{key}":
                return i
            continue
        if key is not None and current == table and re.match(rf"^\s*[\"']?{re.escape(key)}[\"']?\s*=", line):
            return i
    return None


def _known_quantities() -> dict[str, str]:
    from ..results import OUTPUT_COLUMNS, PARACHUTE_COLUMNS, TEXT_COLUMNS

    return {k: u for k, u in {**OUTPUT_COLUMNS, **PARACHUTE_COLUMNS}.items() if k not in TEXT_COLUMNS}


def _parse(data: Mapping[str, Any], *, text: str = "", path: str | None = None) -> Limits:
    where = path

    def err(key: str | None, reason: str, table: str | None = None, sub: str | None = None):
        line = _line_of(text, table, sub) if (text and table) else None
        return config_error("limits", reason, key=key, line=line, path=where)

    extra = sorted(set(data) - {"requirement", "limits"})
    if extra:
        raise err(extra[0], f"unknown top-level key (allowed: [requirement], [limits])", extra[0], None)
    req = data.get("requirement")
    if not isinstance(req, Mapping):
        raise err(
            "requirement",
            "missing [requirement] table with coverage and confidence (e.g. coverage = 0.99, confidence = 0.90)",
        )
    for k in sorted(set(req) - {"coverage", "confidence"}):
        raise err(f"requirement.{k}", "unknown key (allowed: coverage, confidence)", "requirement", k)
    vals = {}
    for k in ("coverage", "confidence"):
        v = req.get(k)
        if v is None:
            raise err(
                f"requirement.{k}",
                "missing (allowed: a number in the open interval (0, 1), e.g. 0.99)",
                "requirement",
                None,
            )
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (0.0 < float(v) < 1.0):
            raise err(
                f"requirement.{k}",
                f"invalid value {v!r} (allowed: a number in the open interval (0, 1), e.g. 0.99)",
                "requirement",
                k,
            )
        vals[k] = float(v)
    lim = data.get("limits")
    if not isinstance(lim, Mapping) or not lim:
        raise err(
            "limits",
            "missing [limits] table with at least one quantity, e.g. r_deploy_dps = { max = 90 }",
            "limits",
            None,
        )
    known = _known_quantities()
    out = []
    for q, b in lim.items():
        line = _line_of(text, "limits", q) if text else None
        if q not in known:
            raise config_error(
                "limits",
                f"unknown quantity (allowed: a numeric column of a results file: {', '.join(known)})",
                key=f"limits.{q}",
                line=line,
                path=where,
            )
        if not isinstance(b, Mapping):
            raise config_error(
                "limits",
                f"invalid value {b!r} (allowed: a table such as {{ max = 90 }} or {{ min = 60, max = 120 }})",
                key=f"limits.{q}",
                line=line,
                path=where,
            )
        bad = sorted(set(b) - {"min", "max"})
        if bad:
            raise config_error(
                "limits", f"unknown key {bad[0]!r} (allowed: min, max)", key=f"limits.{q}", line=line, path=where
            )
        if not b:
            raise config_error(
                "limits", "no bound (allowed: min, max or both)", key=f"limits.{q}", line=line, path=where
            )
        bounds = {}
        for k in ("min", "max"):
            if k in b:
                v = b[k]
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
                    raise config_error(
                        "limits",
                        f"invalid {k} {v!r} (allowed: a finite number, in {known[q]})",
                        key=f"limits.{q}",
                        line=line,
                        path=where,
                    )
                bounds[k] = float(v)
        if "min" in bounds and "max" in bounds and not bounds["min"] < bounds["max"]:
            raise config_error(
                "limits",
                f"min {bounds['min']:g} is not below max {bounds['max']:g}",
                key=f"limits.{q}",
                line=line,
                path=where,
            )
        if is_rate(q) and bounds.get("max", 1.0) < 0:
            raise config_error(
                "limits",
                f"max {bounds['max']:g} < 0 on a magnitude |{q}| (rates are bounded in magnitude)",
                key=f"limits.{q}",
                line=line,
                path=where,
            )
        out.append(Limit(q, bounds.get("min"), bounds.get("max"), line))
    return Limits(Requirement(vals["coverage"], vals["confidence"]), tuple(out), source=path)


def read_limits(path: str | os.PathLike[str]) -> Limits:
    """Read a limits file (TOML: ``[requirement]`` coverage and confidence, ``[limits]``
    quantity = { min = ..., max = ... }). Errors (:class:`~reentry_mc.errors.ConfigError`)
    name the file, the TOML key and its line.

    >>> import tempfile, os
    >>> f = os.path.join(tempfile.mkdtemp(), "limits.toml")
    >>> _ = open(f, "w").write("[requirement]\\ncoverage = 0.99\\nconfidence = 0.9\\n[limits]\\nr_deploy_dps = { max = 90 }\\n")
    >>> read_limits(f).limits[0]
    Limit(quantity='r_deploy_dps', min=None, max=90.0, line=5)
    """
    path = os.fspath(path)
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except FileNotFoundError:
        raise config_error("limits", "no such file", path=path) from None
    except IsADirectoryError:
        raise config_error("limits", "is a directory, not a limits TOML file", path=path) from None
    try:
        text = raw.decode("utf-8")
        data = tomllib.loads(text)
    except UnicodeDecodeError as e:
        raise config_error("limits", f"not a UTF-8 text file ({e.reason} at byte {e.start})", path=path) from None
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"line (\d+)", str(e))
        raise config_error(
            "limits", f"not a valid TOML file ({e})", line=int(m.group(1)) if m else None, path=path
        ) from None
    return _parse(data, text=text, path=path)


def as_limits(limits) -> Limits:
    """A :class:`Limits` from a path, a mapping (the TOML's structure) or a Limits."""
    if isinstance(limits, Limits):
        return limits
    if isinstance(limits, (str, os.PathLike)):
        return read_limits(limits)
    if isinstance(limits, Mapping):
        return _parse(limits)
    raise invalid(
        "limits",
        type(limits).__name__,
        "a limits TOML file path, a mapping {requirement: ..., limits: ...} or a Limits",
    )


# ====================================================================== the verdict
def limit_values(df: pd.DataFrame, quantity: str, *, fill: float, ok: np.ndarray | None = None) -> np.ndarray:
    """The values a limit on ``quantity`` judges, one per sample: ``|x|`` for a rate, and
    ``fill`` (+inf or -inf) for a failed sample or a NaN value (outside every limit).
    ``ok``: the samples whose status is ok (default: from ``df``)."""
    x = df[quantity].to_numpy(dtype=np.float64, na_value=np.nan)
    if is_rate(quantity):
        x = np.abs(x)
    if ok is None:
        ok = ok_samples(df)
    return np.where(ok & ~np.isnan(x), x, fill)


def ok_samples(df: pd.DataFrame) -> np.ndarray:
    """The samples whose status is ok (a boolean array)."""
    return df["status"].eq(_OK).fillna(False).to_numpy(dtype=bool)


#: The side of the row that judges every limit at once.
JOINT = "joint"
#: The quantity and statistic of that row.
JOINT_LABEL = "all limits jointly"
#: How a frame of one's own samples declares them independent draws of a fixed-n run.
DECLARE_RANDOM = "df.attrs['design'] = 'random'"


def _row(
    quantity: str,
    statistic: str,
    side: str,
    lo: float,
    hi: float,
    unit: str,
    n: int,
    n_failed: int,
    k: int,
    confidence: float,
    rank: int | None,
) -> dict:
    # the verdict of every row by the count: at most n - r samples outside, r the upper rank (the
    # tolerance bound inside a one-sided limit, the same as the Clopper-Pearson bound at most 1 - coverage)
    if rank is None:
        verdict = NOT_ENOUGH
    else:
        verdict = PASS if k <= n - rank else FAIL
    return {
        "quantity": quantity,
        "statistic": statistic,
        "side": side,
        "min": lo,
        "max": hi,
        "unit": unit,
        "n": n,
        "n_failed": n_failed,
        "n_outside": k,
        "fraction_outside": k / n,
        "cp_upper": cp_upper(k, n, confidence),
        "tolerance_bound": math.nan,
        "rank": None,
        "verdict": verdict,
    }


def _order_statistic(x: np.ndarray, rank: int | None) -> float:
    return math.nan if rank is None else float(np.partition(x, rank - 1)[rank - 1])


def _check_metadata(df: pd.DataFrame) -> None:
    """A frame must carry the run's metadata (its design, its stop rule): refuse one without."""
    at = df.attrs
    if at.get("package") == "reentry-mc" or at.get("design") == "random":
        return
    raise invalid(
        "df",
        "a frame without the run's metadata (df.attrs holds no reentry-mc metadata: pd.read_parquet drops it)",
        "a frame read with rm.read_results(path), or the results file's path: the metadata says whether the samples "
        "are independent (a Sobol design is not) and whether the run stopped by a rule (its bounds then account for "
        f"the looks); for samples of your own, independent and of a fixed n, set {DECLARE_RANDOM}",
    )


def _stopped(df: pd.DataFrame, n: int, req: Requirement) -> dict | None:
    """The repeated-bound design of a run that stopped by a rule (None for a fixed-n run):
    the look it stopped at, the rank and confidence of that look for the requirement."""
    from . import sequential

    until = df.attrs.get("until")
    if not until:
        return None
    if "stopped_at" not in until:
        raise invalid("df", "a stop rule's metadata without stopped_at", "the metadata a run with until writes")
    if n != int(until["stopped_at"]):
        raise invalid(
            "df",
            f"{n} of the {until['stopped_at']} samples of a run that stopped by its rule",
            "the whole run: its bounds account for the look it stopped at, not for a part of it",
        )
    recorded = (until.get("sequential") or {}).get("spending")
    if recorded is not None and recorded != sequential.SPENDING:
        raise invalid(
            "df",
            f"a run whose repeated bounds spend the error as {recorded!r}",
            f"the spending this version knows ({sequential.SPENDING}): verify it with the version that wrote it",
        )
    looks = sequential.looks_of(until)
    j = looks.index(n)
    r = sequential.rank(j, req.coverage, req.confidence, looks)
    first = sequential.first_look_with_rank(req.coverage, req.confidence, looks)
    return {
        "rule": until.get("rule"),
        "reason": until.get("reason"),
        "stopped_at": n,
        "max_n": looks.max_n,
        "check_every": looks.every,
        "looks": looks.count,
        "look": j,
        "rank": r,
        "fixed_n_rank": tolerance_rank(n, req.coverage, req.confidence),
        "look_confidence": sequential.look_confidence(j, req.coverage, req.confidence, looks),
        "required_n": None if first is None else looks.size(first),
        "spending": sequential.SPENDING,
        "spending_recorded": recorded is not None,
        "method": sequential.METHOD,
    }


def verify(df, limits, *, coverage: float | None = None, confidence: float | None = None) -> pd.DataFrame:
    """Verify a Monte Carlo run against a limits file: the verdict, limit by limit and for
    all limits jointly.

    Parameters
    ----------
    df : pandas.DataFrame or path
        A results frame (``rm.read_results``, with the run's metadata in ``df.attrs``) or a
        results file / dataset folder. Every row counts: a sample that failed
        (``status != "ok"``) counts as outside every limit. A Sobol design is refused (the
        order statistics need independent samples), and so is a frame without the run's
        metadata (``pd.read_parquet`` drops it; for samples of one's own, independent and of a
        fixed n, set ``df.attrs["design"] = "random"``). A run that stopped by its rule
        (``until``) is judged with the repeated bounds of
        :mod:`reentry_mc.stats.sequential` at the look it stopped at.
    limits : path, mapping or Limits
        The limits file (see the module docstring), its parsed mapping, or
        :func:`read_limits`' result.
    coverage, confidence : float, optional
        Override the file's ``[requirement]``.

    Returns
    -------
    pandas.DataFrame
        One row per limit bound (and an ``"either"`` row for a two-sided limit), then the
        row of all limits jointly (side ``"joint"``: the samples outside at least one limit,
        a failed sample counted once): ``quantity``, ``statistic`` (``|x|`` for a rate),
        ``side`` (``max``, ``min``, ``either``, ``joint``), ``min``, ``max`` (the bound(s)
        the row checks), ``unit``, ``n``, ``n_failed``, ``n_outside``, ``fraction_outside``,
        ``cp_upper`` (one-sided Clopper-Pearson upper bound of the fraction outside at the
        confidence used), ``tolerance_bound`` (one-sided order-statistic tolerance bound for
        the coverage; +inf/-inf when failed samples reach its rank; NaN for an ``either``
        row, for the joint row of more than one bound and when no rank exists), ``rank``
        (ascending rank of that order statistic), ``verdict`` (``PASS``, ``FAIL``, ``NOT
        ENOUGH SAMPLES``). With a single one-sided limit the joint row equals its row.
        ``.attrs``: ``coverage``, ``confidence`` (the requirement's), ``confidence_used``
        (the confidence of the bounds: the requirement's for a fixed-n run, the look's for a
        run that stopped by its rule), ``n``, ``n_failed``, ``status_counts``,
        ``required_n`` (for no failure), ``verdict`` (overall: NOT ENOUGH SAMPLES when no
        rank exists, else the joint row's: PASS only when at least ``coverage`` of the cases
        are inside every limit at once), ``limits_source``, ``method``, ``sequential`` (the
        stopped run's design, None for a fixed-n run).

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"status": ["ok"] * 300, "r_deploy_dps": [-50.0, 50.0, 10.0] * 100})
    >>> df.attrs["design"] = "random"  # samples of one's own: independent, n fixed in advance
    >>> t = verify(df, {"requirement": {"coverage": 0.99, "confidence": 0.9}, "limits": {"r_deploy_dps": {"max": 60}}})
    >>> r = t.iloc[0]
    >>> r.statistic, int(r.n_outside), float(r.tolerance_bound), int(r["rank"]), r.verdict, t.attrs["verdict"]
    ('|r_deploy_dps|', 0, 50.0, 300, 'PASS', 'PASS')
    >>> list(t.side)
    ['max', 'joint']
    """
    lim = as_limits(limits)
    req = lim.requirement
    if coverage is not None or confidence is not None:
        req = Requirement(
            req.coverage if coverage is None else _check_fraction("coverage", coverage),
            req.confidence if confidence is None else _check_fraction("confidence", confidence),
        )
    if isinstance(df, (str, os.PathLike)):
        df = _read(df, [L.quantity for L in lim.limits])
    if not isinstance(df, pd.DataFrame) or "status" not in df.columns:
        raise invalid("df", type(df).__name__, "a results DataFrame with a 'status' column, or a results file path")
    if df.attrs.get("design") == "sobol":
        raise invalid(
            "df",
            "a Sobol design",
            "a run of independent random samples (design 'random'): the order statistics "
            "of a verdict need independent samples",
        )
    _check_metadata(df)
    n = len(df)
    if n == 0:
        raise invalid("df", "0 samples", "a results frame with at least one sample")
    known = _known_quantities()
    for L in lim.limits:
        if L.quantity not in df.columns:
            hint = " (the run's vehicle has no [parachute])" if L.quantity in _parachute_columns() else ""
            raise config_error(
                "limits",
                f"the results have no column {L.quantity!r}{hint}",
                key=f"limits.{L.quantity}",
                line=L.line,
                path=lim.source,
            )
    stop = _stopped(df, n, req)
    if stop is None:
        rank, used, need = tolerance_rank(n, req.coverage, req.confidence), req.confidence, None
    else:
        rank, used, need = stop["rank"], stop["look_confidence"], stop["required_n"]
    if rank is None and stop is not None:
        used = req.confidence  # no rank at this look: the Clopper-Pearson column at the requirement's confidence
    ok = ok_samples(df)
    n_failed = int((~ok).sum())
    rows = []
    outside_any = np.zeros(n, dtype=bool)
    for L in lim.limits:
        unit = known.get(L.quantity, "")
        hi = limit_values(df, L.quantity, fill=math.inf, ok=ok)
        lo = limit_values(df, L.quantity, fill=-math.inf, ok=ok)
        out_hi = hi > L.max if L.max is not None else np.zeros(n, dtype=bool)
        out_lo = lo < L.min if L.min is not None else np.zeros(n, dtype=bool)
        outside_any |= out_hi | out_lo
        if L.min is not None:
            r = None if rank is None else n + 1 - rank
            k = int(out_lo.sum())
            row = _row(L.quantity, L.label, "min", L.min, math.nan, unit, n, n_failed, k, used, rank)
            rows.append(dict(row, tolerance_bound=_order_statistic(lo, r), rank=r))
        if L.max is not None:
            k = int(out_hi.sum())
            row = _row(L.quantity, L.label, "max", math.nan, L.max, unit, n, n_failed, k, used, rank)
            rows.append(dict(row, tolerance_bound=_order_statistic(hi, rank), rank=rank))
        if L.min is not None and L.max is not None:
            # a failed sample is outside once (out_hi and out_lo both hold for it)
            k = int((out_hi | out_lo).sum())
            rows.append(_row(L.quantity, L.label, "either", L.min, L.max, unit, n, n_failed, k, used, rank))
    bounds = [r for r in rows if r["side"] in ("min", "max")]
    k = int(outside_any.sum())  # a sample outside several limits (a failed one: all of them) counts once
    joint = _row(JOINT_LABEL, JOINT_LABEL, JOINT, math.nan, math.nan, "", n, n_failed, k, used, rank)
    if len(lim.limits) == 1:  # the joint row of a single limit is its row (its "either" row when two-sided)
        same = bounds[0] if len(bounds) == 1 else rows[-1]
        joint.update({c: same[c] for c in ("min", "max", "unit", "tolerance_bound", "rank")})
    rows.append(joint)
    t = pd.DataFrame(rows)
    t["rank"] = t["rank"].astype("Int64")
    overall = NOT_ENOUGH if rank is None else joint["verdict"]
    counts = df["status"].value_counts(dropna=False)
    method = (
        "one-sided Clopper-Pearson upper bound of the fraction outside (1934); one-sided order-statistic tolerance "
        "bound x_(r), r the smallest rank with P(Binomial(n, coverage) <= r - 1) >= confidence (Wilks 1941; Hahn & "
        "Meeker 1991); the joint row counts the samples outside at least one limit; failed samples count as outside "
        "every limit; rates (*_dps) bounded in magnitude"
    )
    if stop is not None:
        method += (
            f"; the run stopped by its rule at look {stop['look']} of {stop['looks']}: {stop['method']}, at the look's "
            f"confidence {used:.6g} for {req.confidence:.6g}"
        )
    t.attrs.update(
        {
            "coverage": req.coverage,
            "confidence": req.confidence,
            "confidence_used": used,
            "n": n,
            "n_failed": n_failed,
            "status_counts": {str(k): int(v) for k, v in counts.items()},
            "required_n": required_n(req.coverage, req.confidence) if need is None else need,
            "verdict": overall,
            "limits_source": lim.source,
            "method": method,
            "sequential": stop,
        }
    )
    return t


def _read(path, quantities: list[str]) -> pd.DataFrame:
    """The columns a verdict needs of a results file, with the check that it holds all its samples."""
    from ..errors import ResultsFileError
    from ..results import read_metadata, read_results

    meta = read_metadata(path)
    missing = [q for q in quantities if q not in _file_columns(path)]
    df = read_results(path, columns=["sample", "status"] + [q for q in dict.fromkeys(quantities) if q not in missing])
    if len(df) != meta.get("n", len(df)):
        raise ResultsFileError(
            f"invalid results {os.fspath(path)!r}: {len(df)} of {meta.get('n')} samples (an interrupted run?)",
            path=os.fspath(path),
            reason="incomplete",
        )
    return df


def _file_columns(path) -> list[str]:
    import pyarrow.dataset as ds
    import pyarrow.parquet as pq

    p = os.fspath(path)
    if os.path.isdir(p):
        common = os.path.join(p, "_common_metadata")
        return pq.read_schema(common).names if os.path.exists(common) else ds.dataset(p, format="parquet").schema.names
    return pq.read_schema(p).names


def _parachute_columns() -> list[str]:
    from ..results import PARACHUTE_COLUMNS

    return list(PARACHUTE_COLUMNS)
