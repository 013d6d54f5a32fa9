"""Statistics of kept time histories: the dispersed envelope of the rate magnitudes.

:func:`history_bands` gives, on a common time grid, percentiles over the samples of
**|p|, |q|, |r|** (magnitudes: the separation side sets the sign of r, and a median of
the signed rates mixes the two sides into a meaningless value near zero). Samples end
at different times (each deploys at its own pressure-switch time), so the grid is one of:

- **time to deployment** (``deploy_times`` given: the default of the report): each
  sample's history is shifted by its own deployment time, t - t_deploy <= 0, so that every
  sample is at its deployment at 0 and the band there is the distribution of the rates at
  deployment; samples that did not deploy (not ok) are left out;
- **time since entry** (no ``deploy_times``): a sample counts at the times between its
  first and last history points.

Either way the band is drawn only where at least ``min_fraction`` (90 %) of the samples
cover the time: beyond that the percentiles would be those of a shrinking, selected
subset (e.g. the late deployers). :func:`reentry_mc.plots.montecarlo.envelope` draws them.

``quantities`` picks other magnitudes of :data:`MAGNITUDES`: the transverse rate
sqrt(q^2 + r^2) and the total rate, which with |p| do not depend on the frame the rates are
resolved in (:mod:`reentry_mc.body_rates`; what a flight is compared in, docs/flights.md).
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from ..body_rates import frame_free_rates

__all__ = [
    "history_bands",
    "aligned_magnitudes",
    "magnitudes",
    "RATE_HISTORY_COLUMNS",
    "MIN_FRACTION",
    "BAND_COLUMNS",
    "MAGNITUDES",
    "FRAME_FREE_MAGNITUDES",
]

#: The rate columns of a histories dataset.
RATE_HISTORY_COLUMNS = ("p_dps", "q_dps", "r_dps")
#: The band columns' quantity names: the magnitudes of the rates.
BAND_COLUMNS = {"p_dps": "abs_p_dps", "q_dps": "abs_q_dps", "r_dps": "abs_r_dps"}
#: A band is drawn only where at least this fraction of the samples cover the time.
MIN_FRACTION = 0.9
#: Every magnitude a band can be made of (:func:`magnitudes`).
MAGNITUDES = ("abs_p_dps", "abs_q_dps", "abs_r_dps", "transverse_dps", "omega_dps")
#: The magnitudes that are the same in every frame sharing the body's x axis.
FRAME_FREE_MAGNITUDES = ("abs_p_dps", "transverse_dps", "omega_dps")


def magnitudes(history, names: Sequence[str] = MAGNITUDES) -> dict[str, np.ndarray]:
    """The magnitudes ``names`` (of :data:`MAGNITUDES`) of a history's ``p_dps, q_dps, r_dps``."""
    p, q, r = (np.asarray(history[c], dtype=float) for c in RATE_HISTORY_COLUMNS)
    ff = frame_free_rates(p, q, r)
    every = {"abs_p_dps": ff["abs_p_dps"], "abs_q_dps": np.abs(q), "abs_r_dps": np.abs(r)}
    every.update(transverse_dps=ff["transverse_dps"], omega_dps=ff["omega_dps"])
    unknown = [n for n in names if n not in every]
    if unknown:
        raise ValueError(f"invalid quantities: {unknown} (allowed: {', '.join(MAGNITUDES)})")
    return {n: every[n] for n in names}


def _deploy_map(deploy_times) -> dict[int, float]:
    if isinstance(deploy_times, pd.Series):
        items = deploy_times.items()
    elif isinstance(deploy_times, Mapping):
        items = deploy_times.items()
    else:
        raise ValueError("invalid deploy_times: expected a mapping (or Series) sample -> t_deploy_s")
    return {int(k): float(v) for k, v in items}


def aligned_magnitudes(
    history: pd.DataFrame, t_deploy_s: float | None = None, quantities: Sequence[str] = tuple(BAND_COLUMNS.values())
) -> pd.DataFrame:
    """One history (``t_s, p_dps, q_dps, r_dps``) as magnitudes (``quantities``, default
    ``abs_p_dps, abs_q_dps, abs_r_dps``) against ``t_s`` and, with ``t_deploy_s``,
    ``t_to_deploy_s`` = t - t_deploy."""
    out = pd.DataFrame({"t_s": history["t_s"].to_numpy(dtype=float)})
    if t_deploy_s is not None:
        out["t_to_deploy_s"] = out["t_s"] - float(t_deploy_s)
    for name, v in magnitudes(history, quantities).items():
        out[name] = v
    return out


def history_bands(
    history_df: pd.DataFrame,
    deploy_times=None,
    lo: float = 1.0,
    hi: float = 99.0,
    points: int = 400,
    min_fraction: float = MIN_FRACTION,
    quantities: Sequence[str] = tuple(BAND_COLUMNS.values()),
) -> pd.DataFrame:
    """P<lo>, median and P<hi> of |p|, |q|, |r| (or other ``quantities``) over the samples at
    each time of a common grid.

    Parameters
    ----------
    history_df : DataFrame
        :func:`reentry_mc.read_histories` output (``sample, t_s, p_dps, q_dps, r_dps``).
    deploy_times : mapping or Series, optional
        ``sample -> t_deploy_s``: the grid is then the time to deployment (``t_to_deploy_s``,
        from the earliest start to 0); samples with no finite deployment time are left
        out. Without it, the grid is ``t_s``.
    lo, hi : float
        The band's percentiles.
    points : int
        Grid points (the last is exactly 0 on the time-to-deployment grid).
    min_fraction : float
        The band is NaN where fewer than this fraction of the samples cover the time.
    quantities : sequence of str
        The magnitudes of :data:`MAGNITUDES` to band (default ``abs_p_dps, abs_q_dps,
        abs_r_dps``; :data:`FRAME_FREE_MAGNITUDES` for the frame-free ones).

    Returns
    -------
    DataFrame
        The grid column (``t_to_deploy_s`` or ``t_s``), ``n_samples`` (samples covering the
        time), ``fraction`` and, for each quantity, ``<c>_lo``, ``<c>_median``, ``<c>_hi``. ``.attrs``: ``lo``, ``hi``, ``samples`` (samples used),
        ``excluded`` (samples left out: no deployment), ``axis`` (the grid column),
        ``min_fraction``.
    """
    need = ["sample", "t_s", *RATE_HISTORY_COLUMNS]
    if not isinstance(history_df, pd.DataFrame) or any(c not in history_df.columns for c in need):
        raise ValueError(f"invalid history_df: expected a DataFrame with columns {need}")
    if len(history_df) == 0:
        raise ValueError("invalid history_df: no rows")
    quantities = tuple(quantities)
    unknown = [q for q in quantities if q not in MAGNITUDES]
    if unknown or not quantities:
        raise ValueError(f"invalid quantities: {list(quantities)} (allowed: names of {', '.join(MAGNITUDES)})")
    if not 0.0 < float(min_fraction) <= 1.0:
        raise ValueError(f"invalid min_fraction: {min_fraction!r} (allowed: a fraction in (0, 1])")
    groups = list(history_df.groupby("sample", sort=True))
    excluded = 0
    axis = "t_s"
    if deploy_times is not None:
        dmap = _deploy_map(deploy_times)
        axis = "t_to_deploy_s"
        kept = []
        for s, g in groups:
            td = dmap.get(int(s), np.nan)
            if np.isfinite(td):
                kept.append((s, g, td))
            else:
                excluded += 1
        if not kept:
            raise ValueError("invalid history_df: no sample with histories deployed")
        series = [(g["t_s"].to_numpy(dtype=float) - td, g) for s, g, td in kept]
        t_grid = np.linspace(min(float(t[0]) for t, _ in series), 0.0, int(points))
    else:
        series = [(g["t_s"].to_numpy(dtype=float), g) for _, g in groups]
        t_grid = np.linspace(float(history_df["t_s"].min()), float(history_df["t_s"].max()), int(points))
    k = len(series)
    out: dict[str, np.ndarray] = {axis: t_grid}
    cover = np.zeros((k, t_grid.size), dtype=bool)
    for i, (t, _) in enumerate(series):
        cover[i] = (t_grid >= t[0]) & (t_grid <= t[-1])
    n_cov = cover.sum(axis=0)
    shown = n_cov >= float(min_fraction) * k
    out["n_samples"] = n_cov
    out["fraction"] = n_cov / k
    mags = [magnitudes(g, quantities) for _, g in series]
    for name in quantities:
        mat = np.full((k, t_grid.size), np.nan)
        for i, (t, _) in enumerate(series):
            mat[i, cover[i]] = np.interp(t_grid[cover[i]], t, mags[i][name])
        bands = np.full((3, t_grid.size), np.nan)
        if shown.any():
            bands[:, shown] = np.nanpercentile(mat[:, shown], [lo, 50.0, hi], axis=0)
        out[f"{name}_lo"], out[f"{name}_median"], out[f"{name}_hi"] = bands
    frame = pd.DataFrame(out)
    frame.attrs.update(
        lo=float(lo), hi=float(hi), samples=k, excluded=excluded, axis=axis, min_fraction=float(min_fraction)
    )
    return frame
