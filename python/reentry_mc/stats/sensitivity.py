"""What drives the yaw rate at deployment: binned means, rank correlations, Sobol' indices.

- :func:`dispersed_inputs`: the inputs that vary in a run;
- :func:`binned_means`: means (and standard errors) of |r| at deployment in quantile bins
  of one input;
- :func:`drivers_data`: the samples and binned means of |r| against every dispersed input
  (what :func:`reentry_mc.plots.montecarlo.drivers` draws);
- :func:`rank_correlations`: Spearman rho of |r| at deployment with each input;
- :func:`sobol_indices`: first-order and total Sobol' indices of |r| at deployment of a
  run with ``design="sobol"`` (SALib, Saltelli 2010 / Jansen estimators);
- :func:`importance_order`: the inputs by importance (total Sobol index ST for a Sobol
  design whose indices exist, else |Spearman rho|), the order of the report's drivers.

Only rows with ``status == "ok"`` enter these (the Sobol indices need every row of the
design to be ok).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from .. import distributions

__all__ = [
    "dispersed_inputs",
    "binned_means",
    "drivers_data",
    "rank_correlations",
    "spearman",
    "sobol_indices",
    "importance_order",
    "RATE_COLUMN",
]

#: The quantity whose drivers are studied.
RATE_COLUMN = "r_deploy_dps"


def _check(df, columns=("status", RATE_COLUMN)) -> None:
    if not isinstance(df, pd.DataFrame):
        raise ValueError(f"invalid df: expected a pandas.DataFrame, got {type(df).__name__}")
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise ValueError(f"invalid df: missing columns {missing}")


def _ok(df: pd.DataFrame) -> pd.DataFrame:
    ok = df[df["status"].eq("ok").fillna(False).astype(bool)]
    if "sample" in ok.columns:
        ok = ok.sort_values("sample", kind="stable")
    return ok


def dispersed_inputs(df: pd.DataFrame) -> list[str]:
    """Inputs that vary in the run: from ``df.attrs['dispersions']`` if present, else those with non-zero spread."""
    from ..dispersions import PARAMETERS, DispersionSpec

    names = [p.name for p in PARAMETERS]
    spec = df.attrs.get("dispersions") if hasattr(df, "attrs") else None
    if isinstance(spec, dict):
        try:
            cols = [c for c in DispersionSpec(spec, base="nominal").dispersed if c in df.columns]
        except ValueError:
            cols = None
        if cols is not None:
            return cols
    out = []
    for c in names:
        if c in df.columns:
            v = pd.to_numeric(df[c], errors="coerce").to_numpy(dtype=float)
            v = v[np.isfinite(v)]
            if v.size > 1 and np.ptp(v) > 0:
                out.append(c)
    return out


def binned_means(x: np.ndarray, y: np.ndarray, nbins: int = 10) -> pd.DataFrame:
    """Centres, means and standard errors of y in quantile bins of x (one bin per value for
    few distinct x). Columns ``centre``, ``mean``, ``sem``, ``count``."""
    ux = np.unique(x)
    if ux.size <= nbins:
        groups = [x == u for u in ux]
        centres = ux
    else:
        edges = np.unique(np.quantile(x, np.linspace(0, 1, nbins + 1)))
        idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, edges.size - 2)
        groups = [idx == k for k in range(edges.size - 1)]
        centres = np.array([x[g].mean() if g.any() else np.nan for g in groups])
    means = np.array([y[g].mean() if g.any() else np.nan for g in groups])
    sems = np.array([y[g].std(ddof=1) / math.sqrt(g.sum()) if g.sum() > 1 else np.nan for g in groups])
    counts = np.array([int(g.sum()) for g in groups])
    return pd.DataFrame({"centre": centres, "mean": means, "sem": sems, "count": counts})


def _inputs_and_rate(df, inputs):
    """The inputs to study (checked), the ok rows, and |r| at deployment of those rows."""
    _check(df)
    cols = list(inputs) if inputs is not None else dispersed_inputs(df)
    missing = [c for c in cols if c not in df.columns]
    if missing:
        raise ValueError(f"invalid inputs: columns {missing} not in df")
    ok = _ok(df)
    return cols, ok, np.abs(pd.to_numeric(ok[RATE_COLUMN], errors="coerce").to_numpy(dtype=float))


def drivers_data(df, inputs=None, nbins: int = 10) -> dict[str, dict[str, Any]]:
    """For each dispersed input (or ``inputs``): the ok samples' values ``x`` and ``y`` = |r|
    at deployment, and their :func:`binned_means` as ``bins``; in the order of the inputs."""
    cols, ok, y_all = _inputs_and_rate(df, inputs)
    out: dict[str, dict[str, Any]] = {}
    for c in cols:
        x = pd.to_numeric(ok[c], errors="coerce").to_numpy(dtype=float)
        m = np.isfinite(x) & np.isfinite(y_all)
        bins = binned_means(x[m], y_all[m], nbins) if m.sum() >= 2 else None
        out[c] = {"x": x[m], "y": y_all[m], "bins": bins}
    return out


def spearman(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Spearman's rank correlation rho of ``x`` and ``y`` (finite, neither constant, n >= 3)
    and its two-sided p-value from Student's t with n - 2 degrees of freedom: the Pearson
    correlation of their average ranks, t = rho sqrt((n - 2) / ((1 + rho)(1 - rho))),
    p = 2 P(T > |t|) (``scipy.stats.spearmanr``'s statistic and asymptotic p-value, by the
    same operations: the same bits)."""
    ranked = np.column_stack((distributions.rank_average(x), distributions.rank_average(y)))
    rs = np.corrcoef(ranked, rowvar=False)
    dof = len(x) - 2
    with np.errstate(divide="ignore"):
        t = rs * np.sqrt((dof / ((rs + 1.0) * (1.0 - rs))).clip(0))
    p = 2 * distributions.t_sf(np.abs(t), dof)
    return float(rs[1, 0]), float(p[1, 0])


def rank_correlations(df, inputs=None) -> pd.DataFrame:
    """Spearman rank correlation of |r_deploy| with each input, sorted by |rho| (largest first).

    Returns a DataFrame with columns ``input``, ``rho``, ``abs_rho``, ``p_value``, ``n``.
    Inputs default to :func:`dispersed_inputs`; constant inputs get NaN rho (sorted last).
    """
    cols, ok, y = _inputs_and_rate(df, inputs)
    rows = []
    for c in cols:
        x = pd.to_numeric(ok[c], errors="coerce").to_numpy(dtype=float)
        m = np.isfinite(x) & np.isfinite(y)
        if m.sum() < 3 or np.ptp(x[m]) == 0 or np.ptp(y[m]) == 0:
            rho, p = math.nan, math.nan
        else:
            rho, p = spearman(x[m], y[m])
        rows.append((c, rho, abs(rho), p, int(m.sum())))
    out = pd.DataFrame.from_records(rows, columns=["input", "rho", "abs_rho", "p_value", "n"])
    out = out.sort_values("abs_rho", ascending=False, na_position="last", kind="stable").reset_index(drop=True)
    return out


def sobol_indices(df, conf_level: float = 0.95, seed: int = 0) -> pd.DataFrame:
    """First-order and total Sobol' indices of |r_deploy_dps| of a run with ``design="sobol"``.

    Uses the design recorded in ``df.attrs`` (``sobol_parameters``, ``sobol_base``,
    ``second_order``) and ``SALib.analyze.sobol.analyze`` with the outputs in design
    order (sorted by ``sample``); confidence intervals by bootstrap (``conf_level``,
    resampling seeded with ``seed``).

    Returns a DataFrame with columns ``parameter``, ``S1``, ``S1_conf``, ``ST``,
    ``ST_conf``, sorted by ``ST`` (largest first); ``.attrs``: ``n``, ``sobol_base``,
    ``second_order``, ``conf_level``, ``variance`` (of |r|) and, with second order,
    ``S2`` / ``S2_conf`` (nested dicts by parameter).

    Raises
    ------
    ValueError
        Not a Sobol design, rows missing, or any sample not ok / with a non-finite
        r_deploy_dps (a Saltelli design needs every row; the message says which and why).
    """
    from SALib.analyze import sobol as _salib

    from ..dispersions import sobol_problem, sobol_size

    _check(df, ("sample", "status", RATE_COLUMN))
    attrs = df.attrs if hasattr(df, "attrs") else {}
    if attrs.get("design") != "sobol":
        raise ValueError(
            f"invalid df: not a Sobol design (design {attrs.get('design', 'random')!r}; run with design='sobol')"
        )
    names = list(attrs.get("sobol_parameters") or [])
    base: Any = attrs.get("sobol_base")
    second = bool(attrs.get("second_order", False))
    try:
        n_design = sobol_size(len(names), base, second)
    except ValueError:
        raise ValueError(f"invalid df: bad Sobol design metadata (sobol_base {base!r}, parameters {names})") from None
    if not names:
        raise ValueError("invalid df: the Sobol design has no parameter")
    d = df.sort_values("sample", kind="stable")
    if len(d) != n_design or not np.array_equal(d["sample"].to_numpy(), np.arange(n_design)):
        raise ValueError(
            f"invalid df: {len(d)} rows, the Sobol design has samples 0..{n_design - 1} (every row is needed)"
        )
    y = np.abs(pd.to_numeric(d[RATE_COLUMN], errors="coerce").to_numpy(dtype=float))
    ok = d["status"].eq("ok").fillna(False).astype(bool).to_numpy() & np.isfinite(y)
    if not ok.all():
        st = d["status"].astype(str).to_numpy()[~ok]
        bad = pd.Series(np.where(st == "ok", "ok but r_deploy_dps not finite", st))
        why = ", ".join(f"{k} {v}" for k, v in bad.value_counts().items())
        raise ValueError(
            f"Sobol indices not computed: {int((~ok).sum())} of {n_design} samples not ok ({why}); a Saltelli design needs every row"
        )
    if np.ptp(y) == 0:
        raise ValueError(
            "Sobol indices not computed: |r_deploy_dps| is the same in every sample (no variance to decompose)"
        )
    # SALib 1.6 tests ``if seed:``, so seed=0 would fall back to the unseeded global numpy RNG (CIs differing run to run);
    # a Generator is passed through np.random.default_rng unchanged: the same stream as an int seed, 0 included
    rng = np.random.default_rng(int(seed))
    res = _salib.analyze(
        sobol_problem(names), y, calc_second_order=second, conf_level=conf_level, seed=rng, print_to_console=False
    )
    out = pd.DataFrame(
        {
            "parameter": names,
            "S1": np.asarray(res["S1"], float),
            "S1_conf": np.asarray(res["S1_conf"], float),
            "ST": np.asarray(res["ST"], float),
            "ST_conf": np.asarray(res["ST_conf"], float),
        }
    )
    out = out.sort_values("ST", ascending=False, kind="stable").reset_index(drop=True)
    out.attrs.update(
        n=int(n_design),
        sobol_base=int(base),
        second_order=second,
        conf_level=float(conf_level),
        variance=float(np.var(y)),
        quantity="|r_deploy_dps|",
    )
    if second:
        for key in ("S2", "S2_conf"):
            m = np.asarray(res[key], float)
            out.attrs[key] = {
                a: {b: float(m[i, j]) for j, b in enumerate(names) if j != i} for i, a in enumerate(names)
            }
    return out


def importance_order(ranks: pd.DataFrame, sobol: pd.DataFrame | None = None) -> list[str]:
    """The inputs by importance for |r| at deployment, most important first: by the total
    Sobol' index ``ST`` when ``sobol`` (:func:`sobol_indices`) is given, else by |rho| of
    ``ranks`` (:func:`rank_correlations`); inputs without a value (constant ones) last,
    in their order."""
    if sobol is not None and len(sobol):
        st = dict(zip(sobol["parameter"], sobol["ST"]))
        names = list(ranks["input"]) + [p for p in sobol["parameter"] if p not in set(ranks["input"])]
        key = [(0, -float(st[c])) if c in st and np.isfinite(st[c]) else (1, 0.0) for c in names]
    else:
        names = list(ranks["input"])
        key = [(0, -float(a)) if np.isfinite(a) else (1, 0.0) for a in ranks["abs_rho"]]
    order = sorted(range(len(names)), key=lambda i: (key[i], i))
    return [names[i] for i in order]
