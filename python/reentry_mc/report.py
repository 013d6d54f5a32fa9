"""One self-contained HTML report of a Monte Carlo run (images embedded, no network).

:func:`build_report` reads a results file written by :func:`reentry_mc.run_dispersions`
(with its metadata, which holds the nominal outcome: the report never runs the engine),
takes every number from :mod:`reentry_mc.stats`, draws with :mod:`reentry_mc.plots`, and
writes through :mod:`reentry_mc.results` (temporary name, renamed at the end; never over
an existing file without ``force``, never over its input), so bad input leaves no file
behind.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import json
import math
import os
from typing import Any

import numpy as np
import pandas as pd

from .errors import ResultsFileError
from .stats.tables import (
    ENVELOPE_QUANTITIES,
    ENVELOPE_STATISTICS,
    NO_SPREAD_RELATIVE,
    PERCENTILE_ESTIMATOR,
    ROUNDOFF_RELATIVE,
    envelope_table,
)

__all__ = ["build_report", "envelope_table", "ENVELOPE_QUANTITIES", "ENVELOPE_STATISTICS"]

_SOBOL = (
    "Sobol sensitivity indices were not computed: this run was sampled for the deployment "
    "statistics (independent random samples), not designed for a variance decomposition "
    "(it would need a Saltelli/Sobol' sampling design); the rank correlations above are a "
    "screening measure only."
)


#: The no-spread level in words.
NO_SPREAD_TEXT = f"{NO_SPREAD_RELATIVE:g}"
#: The percentile estimator in words (``reentry_mc.stats.tables.PERCENTILE_ESTIMATOR``).
PERCENTILE_NOTE = f"percentile estimator: {PERCENTILE_ESTIMATOR}"


# ------------------------------------------------------------------ internal functions
def _fmt(v: float, zero_below: float = 0.0) -> str:
    """A number for the page (4 significant digits); round-off of zero (``|v| < zero_below``) is 0."""
    if v is None or not np.isfinite(v):
        return "&ndash;"
    a = abs(v)
    if a < zero_below:
        return "0"
    if a >= 1e4:
        return f"{v:.0f}"
    if a != 0 and a < 1e-3:
        return f"{v:.3e}"
    return f"{v:.4g}"


def _png(fig) -> str:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=90)
    finally:
        plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _img(b64: str, alt: str) -> str:
    return f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{b64}"/><figcaption>{html.escape(alt)}</figcaption></figure>'


def _esc(x: Any) -> str:
    return html.escape(str(x))


def _envelope_html(tab: pd.DataFrame) -> str:
    from .stats.tables import roundoff_levels

    levels = roundoff_levels(tab)
    head = "".join(f"<th>{_esc(s)}</th>" for s in ENVELOPE_STATISTICS)
    rows = []
    for q, g in tab.groupby("quantity", sort=False):
        g = g.set_index("statistic")
        unit = g["unit"].iloc[0]
        lev = levels[q]
        z, flat = lev["zero_below"], lev["no_spread"]
        cells = []
        for s in ENVELOPE_STATISTICS:
            r = g.loc[s]
            v, lo, hi = float(r.value), float(r.ci_low), float(r.ci_high)
            if flat and s == "std":
                txt = '0<br/><span class="nospread">no spread</span>'
            else:
                txt = _fmt(v, z)
                if s != "max" and not flat:
                    txt += f'<br/><span class="ci">[{_fmt(lo, z)}, {_fmt(hi, z)}]</span>'
            cells.append(
                f'<td data-statistic="{_esc(s)}" data-value="{v!r}" data-ci-low="{lo!r}" data-ci-high="{hi!r}">{txt}</td>'
            )
        label = g["label"].iloc[0]
        note = (
            f'<br/><span class="nospread">no spread: std below {NO_SPREAD_TEXT} of its value (numerical resolution)</span>'
            if flat
            else ""
        )
        rows.append(
            f'<tr data-quantity="{_esc(q)}" data-no-spread="{str(flat).lower()}"><th scope="row">{_esc(label)}<br/>'
            f"<code>{_esc(q)}</code>{note}</th><td>{_esc(unit)}</td>{''.join(cells)}</tr>"
        )
    return (
        f'<table id="envelope"><thead><tr><th>quantity</th><th>unit</th>{head}</tr></thead>'
        f"<tbody>{''.join(rows)}</tbody></table>"
    )


def _frame_html(df: pd.DataFrame, table_id: str, floatfmt=_fmt) -> str:  # noqa: D103
    head = "".join(f"<th>{_esc(c)}</th>" for c in df.columns)
    body = []
    for _, row in df.iterrows():
        cells = []
        for v in row:
            if isinstance(v, (float, np.floating)):
                cells.append(f"<td>{floatfmt(float(v))}</td>")
            else:
                cells.append(f"<td>{_esc(v)}</td>")
        body.append(f"<tr>{''.join(cells)}</tr>")
    return f'<table id="{table_id}"><thead><tr>{head}</tr></thead><tbody>{"".join(body)}</tbody></table>'


def _design_text(meta: dict) -> str:
    if meta.get("design") != "sobol":
        return "independent random samples"
    return (
        f"Sobol (Saltelli), base N = {meta.get('sobol_base')}, "
        f"{'first, second' if meta.get('second_order') else 'first'}-order and total indices, "
        f"{len(meta.get('sobol_parameters') or [])} parameters"
    )


def _sobol_html(sob: pd.DataFrame, meta: dict) -> str:
    conf = int(round(100 * sob.attrs.get("conf_level", 0.95)))
    rows = "".join(
        f'<tr data-parameter="{_esc(r.parameter)}"><th scope="row"><code>{_esc(r.parameter)}</code></th>'
        + "".join(
            f'<td data-index="{k}" data-value="{float(getattr(r, k))!r}">{_fmt(float(getattr(r, k)))}</td>'
            for k in ("S1", "S1_conf", "ST", "ST_conf")
        )
        + "</tr>"
        for r in sob.itertuples()
    )
    s2 = ""
    if sob.attrs.get("S2"):
        names = list(meta.get("sobol_parameters") or [])
        pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1 :]]
        s2_rows = "".join(
            f"<tr><th scope='row'><code>{_esc(a)}</code> x <code>{_esc(b)}</code></th><td>{_fmt(sob.attrs['S2'][a][b])}</td>"
            f"<td>{_fmt(sob.attrs['S2_conf'][a][b])}</td></tr>"
            for a, b in pairs
        )
        s2 = (
            "<h4>Second-order indices</h4><table id='sobol-second-order'><thead><tr><th>pair</th><th>S2</th><th>S2_conf</th></tr></thead>"
            f"<tbody>{s2_rows}</tbody></table>"
        )
    return (
        f'<div id="sobol"><h3>Sobol sensitivity indices of |r| at deployment</h3>'
        f"<p>Variance-based indices from the Saltelli design of this run (base N = {_esc(sob.attrs.get('sobol_base'))}, "
        f"{_esc(sob.attrs.get('n'))} samples, SALib): S1 is the share of the variance of |r| due to the parameter alone, ST "
        f"including all its interactions; *_conf the half-width of the {conf} % bootstrap confidence interval. "
        f"Sorted by ST.</p>"
        f"<table id='sobol-indices'><thead><tr><th>parameter</th><th>S1</th><th>S1_conf</th><th>ST</th><th>ST_conf</th></tr></thead>"
        f"<tbody>{rows}</tbody></table>{s2}</div>"
    )


_CSS = """
body{font-family:sans-serif;max-width:1200px;margin:0.6em auto;padding:0 1em;color:#222}
h1{font-size:1.35em;margin:0.2em 0 0.4em}
table{border-collapse:collapse;margin:0.5em 0;font-size:0.85em}
th,td{border:1px solid #bbb;padding:3px 6px;text-align:right;vertical-align:top}
th[scope=row],thead th{background:#f2f2f2;text-align:left}
.ci{color:#666;font-size:0.85em}
figure{margin:0.5em 0}figure img{max-width:100%}figcaption{font-size:0.8em;color:#555}
pre{background:#f7f7f7;padding:0.5em;overflow:auto;font-size:0.8em}
.note{background:#fff8e0;padding:0.4em 0.8em;border-left:4px solid #e0b000}
#verdict{border:2px solid #555;border-radius:6px;padding:0.5em 1em 0.6em;margin:0.4em 0 1em;background:#fbfbfb}
#verdict h2{margin:0.1em 0 0.3em;font-size:1.25em}
#verdict .headline{font-size:1.15em;margin:0.3em 0}
#verdict table{font-size:0.95em}
.badge{display:inline-block;font-weight:bold;padding:0.05em 0.45em;border-radius:4px;color:#fff}
.big{font-size:1.5em}
.v-PASS{background:#1a7f37}.v-FAIL{background:#c62828}.v-NOT-ENOUGH-SAMPLES{background:#b26a00}
td.tail-high,td.tail-low{background:#ffe0d0;font-weight:bold}
.nospread{color:#666;font-style:italic}
"""

#: Rows of non-ok samples listed in the HTML at most.
MAX_FAILED_LISTED = 1000
#: The quantity of the headline verdict (without a limits file).
HEADLINE_COLUMN = "r_deploy_dps"
#: Percentiles of the headline verdict: P99 and the one-sided "3 sigma" P99.73.
HEADLINE_PERCENTILES = ("P99", "P99.73")


def _verdict_class(v: str) -> str:
    return "v-" + str(v).replace(" ", "-")


def _digits_apart(x: float, ref: float, start: int = 4, most: int = 12) -> int:
    """Significant digits that show x and ref apart (a bound of 0.010005 beside an allowed 0.01)."""
    if not (np.isfinite(x) and np.isfinite(ref)):
        return start
    return next((d for d in range(start, most + 1) if f"{x:.{d}g}" != f"{ref:.{d}g}"), most)


def _limits_verdict_html(t: pd.DataFrame, source: str) -> str:
    at = t.attrs
    cov, conf, used = at["coverage"], at["confidence"], at.get("confidence_used", at["confidence"])
    allowed = 1.0 - cov
    rows = []
    order = [len(t) - 1] + list(range(len(t) - 1))  # all limits jointly first: it decides; then limit by limit
    for r in t.iloc[order].itertuples():
        every = pd.isna(r.min) and pd.isna(r.max)  # the joint row of several limits
        if every:
            limit = "every limit"
        elif r.side == "max":
            limit = f"&le; {_fmt(r.max)}"
        elif r.side == "min":
            limit = f"&ge; {_fmt(r.min)}"
        else:
            limit = f"in [{_fmt(r.min)}, {_fmt(r.max)}]"
        unit = "" if r.unit in ("", "-") else f" {_esc(r.unit)}"
        if r.side == "either" or every:
            tol = "&ndash;"
        elif np.isinf(r.tolerance_bound):
            tol = "&infin; (failed samples reach its rank)"
        else:
            tol = (
                _fmt(r.tolerance_bound)
                + unit
                + ("" if pd.isna(r.rank) else f' <span class="ci">x<sub>({int(r.rank)})</sub></span>')
            )
        name = f"<b>{_esc(r.statistic)}</b>" if r.side == "joint" else f"<code>{_esc(r.statistic)}</code>"
        cp = f"{r.cp_upper:.{_digits_apart(r.cp_upper, allowed)}g}"
        rows.append(
            f'<tr data-quantity="{_esc(r.quantity)}" data-side="{_esc(r.side)}" data-verdict="{_esc(r.verdict)}">'
            f'<th scope="row">{name}</th><td>{limit}{unit}</td><td>{_esc(r.side)}</td>'
            f"<td>{int(r.n_outside)}</td><td>{r.fraction_outside:.4g}</td><td>{cp}</td><td>{tol}</td>"
            f'<td><span class="badge {_verdict_class(r.verdict)}">{_esc(r.verdict)}</span></td></tr>'
        )
    overall = at["verdict"]
    why = ""
    if overall == "NOT ENOUGH SAMPLES":
        why = f" &mdash; {at['n']} samples; at least {at['required_n']} are needed to demonstrate the requirement"
    stop = at.get("sequential")
    stopped = (
        ""
        if stop is None
        else (
            f"<p class='ci' id='verdict-stop'>The run stopped by its rule <code>{_esc(stop['rule'])}</code> "
            f"({_esc(stop['reason'])}) at n = {stop['stopped_at']}, look {stop['look']} of {stop['looks']}: the bounds "
            f"are repeated confidence bounds over its looks (error spending {_esc(stop['spending'])}), which hold at "
            f"whatever look it stopped; {100 * conf:.4g} % over all the looks asks this look for {100 * used:.6g} %.</p>"
        )
    )
    return (
        f'<p class="headline"><span class="badge big {_verdict_class(overall)}" id="verdict-value">{_esc(overall)}</span> '
        f"at least {100 * cov:.4g} % of the cases inside every limit, shown with {100 * conf:.4g} % confidence "
        f"(limits file <code>{_esc(os.path.basename(source))}</code>){why}</p>"
        f"<table id='verdict-table'><thead><tr><th>quantity at deployment</th><th>limit</th><th>side</th><th>samples outside</th>"
        f"<th>fraction outside</th><th>its upper bound ({100 * used:.6g} %)</th><th>tolerance bound {100 * cov:.4g} / {100 * used:.6g}</th>"
        f"<th>verdict</th></tr></thead><tbody>{''.join(rows)}</tbody></table>"
        f"{stopped}"
        f"<p class='ci'>n = {at['n']} samples, {at['n_failed']} failed (a failed sample counts as outside every limit); "
        f"rates are bounded in magnitude. <b>All limits jointly</b> counts the samples outside at least one limit (once) "
        f"and decides the verdict; the rows below it say which limit is the problem. PASS when the one-sided "
        f"Clopper-Pearson upper bound of the fraction outside is at most {allowed:.4g}, i.e. the one-sided order-statistic "
        f"tolerance bound x<sub>(r)</sub> lies inside the limit (docs/verification.md).</p>"
    )


def _ci_text(lo: float, hi: float) -> str:
    """A percentile's CI in a cell; an upper bound that does not exist yet (too few samples above) says so."""
    if np.isfinite(hi):
        return f"[{_fmt(lo)}, {_fmt(hi)}]"
    return f'[{_fmt(lo)}, &ndash;] <span class="ci">upper bound: more samples needed</span>'


def _ci_words(lo: float, hi: float) -> str:
    if np.isfinite(hi):
        return f"{_fmt(lo)} to {_fmt(hi)} deg/s"
    return f"from {_fmt(lo)} deg/s; its upper bound needs more samples"


def _headline_html(yaw: pd.DataFrame, n_total: int, n_ok: int) -> str:
    t = yaw.set_index("statistic")
    conf = int(round(100 * yaw.attrs.get("confidence", 0.95)))
    cells = []
    for s in HEADLINE_PERCENTILES:
        r = t.loc[s]
        cells.append(
            f'<tr data-statistic="{_esc(s)}" data-value="{float(r.value)!r}" data-ci-low="{float(r.ci_low)!r}" '
            f'data-ci-high="{float(r.ci_high)!r}"><th scope="row">{_esc(s)} of |r|</th><td><b>{_fmt(r.value)}</b> deg/s</td>'
            f"<td>{_ci_text(r.ci_low, r.ci_high)}</td></tr>"
        )
    exc = []
    for s in [x for x in t.index if str(x).startswith("P(")]:
        r = t.loc[s]
        exc.append(
            f'<tr data-statistic="{_esc(s)}" data-value="{float(r.value)!r}" data-ci-low="{float(r.ci_low)!r}" '
            f'data-ci-high="{float(r.ci_high)!r}"><th scope="row">{_esc(s)}</th><td><b>{_fmt(r.value)}</b></td>'
            f"<td>[{_fmt(r.ci_low)}, {_fmt(r.ci_high)}]</td></tr>"
        )
    p99 = t.loc["P99"]
    return (
        f'<p class="headline" id="verdict-value">99 % of the deployments have a yaw rate |r| below <b>{_fmt(p99.value)} deg/s</b> '
        f"({conf} % CI {_ci_words(p99.ci_low, p99.ci_high)}); n = {n_total} samples, ok / not ok = "
        f"<b>{n_ok} / {n_total - n_ok}</b>.</p>"
        f"<div style='display:flex;gap:2em;flex-wrap:wrap;align-items:flex-start'><table id='headline-percentiles'><thead><tr><th>|r| at deployment</th>"
        f"<th>value</th><th>{conf} % CI</th></tr></thead><tbody>{''.join(cells)}</tbody></table>"
        f"<table id='headline-exceedance'><thead><tr><th>exceedance probability</th><th>value</th><th>{conf} % CI "
        f"(Clopper-Pearson)</th></tr></thead><tbody>{''.join(exc)}</tbody></table></div>"
        f"<p class='ci'>The numbers of <code>reentry-mc stats</code>: percentiles over the ok samples ({_esc(PERCENTILE_NOTE)}); "
        f"each exceedance twice, first <i>or failed</i>, which counts every sample whose state at deployment is unknown "
        f"(failed) as exceeding, over all {n_total} samples (the conservative number), then <i>| ok</i>, over the ok "
        f"samples alone. No limits file was given: "
        f"<code>reentry-mc report RESULTS -o report.html --limits limits.toml</code> opens with the PASS / FAIL table of "
        f"<code>reentry-mc verify</code>.</p>"
    )


#: Where the exceedance thresholds of the report came from, in words.
THRESHOLDS_WHY = {
    "run": "round numbers near this run's P50, P90, P99 and P99.9 of |r|",
    "limits": "the limits file's bound on |r_deploy_dps| and round numbers near this run's P50, P90, P99 and P99.9 of |r|",
    "given": "as given (<code>--thresholds</code>)",
}


def _yaw_table_html(yaw: pd.DataFrame, why: str) -> str:
    """The yaw-rate statistics (the rows of ``reentry-mc stats``) with the origin of the thresholds."""
    conf = int(round(100 * yaw.attrs.get("confidence", 0.95)))
    rows = []
    for r in yaw.itertuples():
        lo, hi = float(r.ci_low), float(r.ci_high)
        if not np.isfinite(lo) and not np.isfinite(hi):
            ci = "&ndash;"
        elif str(r.statistic).startswith("P("):
            ci = f"[{_fmt(lo)}, {_fmt(hi)}]"
        else:
            ci = _ci_text(lo, hi)
        unit = "" if r.unit in ("", "-") else _esc(r.unit)
        rows.append(
            f'<tr data-statistic="{_esc(r.statistic)}" data-value="{float(r.value)!r}" data-ci-low="{lo!r}" '
            f'data-ci-high="{hi!r}"><th scope="row">{_esc(r.statistic)}</th><td>{_fmt(float(r.value))}</td>'
            f"<td>{unit}</td><td>{ci}</td></tr>"
        )
    thr = ", ".join(f"{t:g}" for t in yaw.attrs.get("thresholds", []))
    return (
        f"<table id='yaw-statistics'><thead><tr><th>|r| at deployment</th><th>value</th><th>unit</th>"
        f"<th>{conf} % CI</th></tr></thead><tbody>{''.join(rows)}</tbody></table>"
        f"<p class='ci' id='thresholds-note'>Exceedance thresholds {thr} deg/s: {THRESHOLDS_WHY.get(why, _esc(why))}; "
        f"<code>--thresholds 30,60,90</code> on <code>reentry-mc report</code> and <code>reentry-mc stats</code> "
        f"sets others.</p>"
    )


def _worst_html(
    wt: pd.DataFrame, tails: pd.DataFrame, order: list[str], labels: dict[int, str], by: str, units: dict
) -> str:
    samples = list(wt["sample"])
    head = "".join(f"<th>sample {int(s)}</th>" for s in samples)
    what = f"|{by}|" if by.endswith("_dps") else by
    vals = "".join(f"<td>{_fmt(float(v))}</td>" for v in wt["value"])
    sel = "".join(f"<td style='text-align:left'>{_esc(labels.get(int(s), ''))}</td>" for s in samples)
    t = tails.set_index(["input", "sample"])
    body = []
    for c in order:
        cells = []
        for s in samples:
            r = t.loc[(c, int(s))]
            flag, pct = str(r["tail"]), float(r["percentile"])
            cls = f' class="tail-{flag}"' if flag else ""
            where = "any angle" if bool(r["full_turn"]) else f"P{pct:.3g}"
            cells.append(
                f'<td{cls} data-input="{_esc(c)}" data-sample="{int(s)}" data-percentile="{pct!r}" data-tail="{_esc(flag)}">'
                f'{_fmt(float(r["value"]))}<br/><span class="ci">{where}</span></td>'
            )
        u = units.get(c, "")
        turn = "<br/><span class='ci'>uniform over a full turn: no tail</span>" if c in tails.attrs["full_turn"] else ""
        body.append(
            f"<tr><th scope='row'><code>{_esc(c)}</code>{'' if u in ('', '-') else ', ' + _esc(u)}{turn}</th>"
            f"{''.join(cells)}</tr>"
        )
    n_tail = tails[tails["tail"] != ""].groupby("sample").size()
    tail_row = "".join(f"<td>{int(n_tail.get(int(s), 0))}</td>" for s in samples)
    return (
        f"<table id='worst-cases'><thead><tr><th>input (percentile among all samples)</th>{head}</tr></thead><tbody>"
        f"<tr><th scope='row'>selected</th>{sel}</tr><tr><th scope='row'>{_esc(what)} at deployment</th>{vals}</tr>"
        f"{''.join(body)}<tr><th scope='row'>inputs beyond P{tails.attrs['tail']:g} / P{100 - tails.attrs['tail']:g}</th>{tail_row}</tr>"
        f"</tbody></table>"
    )


# ------------------------------------------------------------------ main entry point
def build_report(
    results_path,
    out_html,
    table_csv=None,
    table_parquet=None,
    *,
    force: bool = False,
    limits=None,
    thresholds=None,
    flight=None,
    deploy_time_s=None,
    posterior=None,
) -> dict:
    """Write one self-contained HTML report of a Monte Carlo results file.

    The page opens with the verdict (its first screen, 1400 x 900 px): with ``limits``,
    the PASS / FAIL table of :func:`reentry_mc.verify`; without, P99 and P99.73 of |r| at
    deployment with their confidence intervals, the exceedance probabilities of
    :func:`reentry_mc.yaw_rate_statistics`, n and ok / not ok. The run's identity and the
    dispersions follow, then the envelope, the yaw-rate distribution, the drivers (by
    importance), the worst cases (the inputs in their tails; their histories when
    ``reentry-mc replay`` wrote ``<results>.replays/``), convergence, the rate histories
    and the samples not ok.

    Parameters
    ----------
    results_path : path
        Parquet results file (or dataset folder) written by ``run_dispersions``; the
        histories dataset ``<results_path>.histories/`` and the replays folder
        ``<results_path>.replays/`` are used when they exist.
    out_html : path
        HTML file to write (written under a temporary name, renamed when complete).
    table_csv, table_parquet : path, optional
        Also write the envelope table (:func:`envelope_table`, the same numbers) as CSV
        / parquet.
    force : bool
        Replace existing outputs. An output is never written onto the results file (or
        into its folder or histories), even with ``force``.
    limits : path, mapping or Limits, optional
        A limits file (:func:`reentry_mc.read_limits`): the report opens with its verdict.
    thresholds : sequence of float, optional
        The |r| thresholds (deg/s) of the exceedance probabilities. Default: chosen from
        the run (:func:`reentry_mc.stats.tables.exceedance_thresholds`: round numbers near
        its P50, P90, P99 and P99.9), with the limits file's bound on ``r_deploy_dps``
        added when it has one.
    flight, deploy_time_s : path or DataFrame, float, optional
        A flight file (:mod:`reentry_mc.flights`) and its deployment time: the report gains
        the section "Flight against prediction" (:func:`reentry_mc.compare`, docs/flights.md).
    posterior : path, optional
        For a study's dataset only: a posterior file of the study (``reentry-mc
        calibrate``), which adds the section "What past flights say"
        (:func:`reentry_mc.study_report.build_study_report`).

    Returns
    -------
    dict
        ``html`` (path), ``table_csv``, ``table_parquet`` (paths or None), ``n``,
        ``n_ok``, ``n_failed``, ``status_counts`` (dict), ``seed``, ``version``,
        ``verdict`` (PASS / FAIL / NOT ENOUGH SAMPLES with ``limits``, else None),
        ``verification`` (the :func:`reentry_mc.verify` table or None), ``histories``
        (bool: the dispersed envelope was drawn), ``envelope`` (DataFrame of
        :func:`envelope_table`), ``rank_correlations`` (DataFrame), ``drivers_order``
        (the inputs in the order of the drivers' panels and table), ``sobol`` (DataFrame
        of :func:`reentry_mc.stats.sensitivity.sobol_indices` for a run with
        ``design="sobol"`` whose samples are all ok, else None), ``worst`` (the worst
        cases shown), ``thresholds`` (the exceedance thresholds, deg/s), ``replays``
        (samples whose replayed histories are shown),
        ``figures`` (names of the embedded figures), ``flight`` (the
        :func:`reentry_mc.compare` table with ``flight``, else None).

    Raises
    ------
    ReentryError
        Missing file, not a parquet file, no reentry-mc metadata, missing columns, no ok
        sample (:class:`~reentry_mc.errors.ResultsFileError`), a bad limits file
        (:class:`~reentry_mc.errors.ConfigError`), or an output that exists, is an input
        or whose folder does not exist (:class:`~reentry_mc.errors.OutputError`); raised
        before anything is written.
    """
    from . import __version__
    from .dispersions import describe
    from .errors import invalid
    from .plots import montecarlo as mcp
    from .plots.paper import rate_histories
    from .results import (
        INPUT_COLUMNS,
        Output,
        check_outputs,
        read_histories,
        read_replays,
        read_results,
        replays_path,
        results_identity,
        write_frame,
        write_text,
    )
    from .simulation import nominal_history_frame
    from .stats import sensitivity
    from .stats.histories import aligned_magnitudes, history_bands
    from .stats.intervals import percentile_ci
    from .stats.tables import (
        exceedance_thresholds,
        ok_values,
        running_percentile,
        status_counts,
        yaw_rate_statistics,
    )
    from .stats.verdict import as_limits, verify
    from .stats.worst_cases import DEFAULT_WORST, input_percentiles, worst_samples

    results_path = os.fspath(results_path)
    if os.path.isdir(results_path):
        from .results import is_study, read_metadata

        if is_study(read_metadata(results_path)):  # a study's dataset: its own report
            from .study_report import build_study_report

            if table_csv is not None or table_parquet is not None:
                raise invalid(
                    "table_csv", "a study", "no envelope table for a study (its report holds every point's numbers)"
                )
            if flight is not None or thresholds is not None:
                raise invalid(
                    "flight" if flight is not None else "thresholds",
                    "a study",
                    "a run's results file (compare a flight, or choose thresholds, on one point's run)",
                )
            return build_study_report(results_path, out_html, limits=limits, force=force, posterior=posterior)
    if posterior is not None:
        raise invalid(
            "posterior",
            os.fspath(posterior),
            "a study's dataset to report on (a posterior weighs a study's epistemic points, not one run's samples)",
        )
    hist_path = results_path.rstrip("/\\") + ".histories"
    rep_path = replays_path(results_path)
    lim = None if limits is None else as_limits(limits)  # ConfigError for a bad limits file, before anything
    check_outputs(
        [
            Output(out_html, "out_html"),
            None if table_csv is None else Output(table_csv, "table_csv"),
            None if table_parquet is None else Output(table_parquet, "table_parquet"),
        ],
        force=force,
        inputs=[
            results_path,
            hist_path,
            rep_path,
            None if lim is None else lim.source,
            flight if isinstance(flight, (str, os.PathLike)) else None,
        ],
    )
    flight_read = None
    if flight is not None:  # a bad flight file fails here, before the report is computed
        import warnings

        from .flights import FlightWarning, read_flight

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FlightWarning)  # compare() repeats them
            flight_read = read_flight(flight, deploy_time_s=deploy_time_s)
    df = read_results(results_path)  # ResultsFileError: missing file, no metadata, missing output columns
    meta = dict(df.attrs)
    missing = [c for c in meta.get("input_columns", INPUT_COLUMNS) if c not in df.columns]
    if missing:
        raise ResultsFileError(
            f"invalid results file {results_path!r}: missing columns {missing}", path=results_path, reason="columns"
        )
    if not isinstance(meta.get("vehicle"), dict):
        raise ResultsFileError(
            f"invalid results file {results_path!r}: no vehicle in the metadata", path=results_path, reason="metadata"
        )
    if lim is not None and meta.get("design") == "sobol":
        raise invalid(
            "limits",
            lim.source or "limits",
            "a results file of independent random samples: this run is a Sobol (Saltelli) "
            "design, whose rows are not independent, so order statistics cannot verify it",
        )
    vehicle_name = str(meta["vehicle"].get("name", ""))
    units = meta.get("units", {}) or {}

    try:
        tab = envelope_table(df)  # ValueError if no ok sample
    except ValueError as e:
        raise ResultsFileError(
            f"invalid results file {results_path!r}: {e}", path=results_path, reason="no_ok"
        ) from None
    counts = status_counts(df)
    n_total, n_ok = int(len(df)), int(tab.attrs["n_ok"])
    verification = None if lim is None else verify(df, lim)
    abs_r = ok_values(df)
    thresholds_why = "given"
    if thresholds is None:
        thresholds, thresholds_why = list(exceedance_thresholds(abs_r)), "run"
        bounds = (
            [] if lim is None else [x.max for x in lim.limits if x.quantity == HEADLINE_COLUMN and x.max is not None]
        )
        if bounds:
            thresholds, thresholds_why = sorted(set(thresholds) | {float(b) for b in bounds}), "limits"
    yaw = yaw_rate_statistics(df, thresholds=thresholds)
    figures: dict[str, str] = {}
    figures["yaw_rate_distribution"] = _png(mcp.yaw_rate_distribution(abs_r, (99.0, *percentile_ci(abs_r, 99.0))))
    ranks = sensitivity.rank_correlations(df)
    figures["convergence"] = _png(mcp.convergence(running_percentile(abs_r, 99.0), q=99.0))
    sobol, sobol_html = None, f'<p class="note" id="sobol">{_esc(_SOBOL)}</p>'
    if meta.get("design") == "sobol":
        try:
            sobol = sensitivity.sobol_indices(df)
        except ValueError as e:
            sobol_html = (
                f'<p class="note" id="sobol">Sobol sensitivity indices could not be computed for this Sobol (Saltelli) '
                f"design: {_esc(e)}. The estimators combine the rows of the design, so a failed sample cannot simply be "
                f'dropped; see "Samples not ok" below.</p>'
            )
        else:
            figures["sobol"] = _png(mcp.sobol_bars(sobol))
            sobol_html = _sobol_html(sobol, meta) + _img(
                figures["sobol"], "First-order and total Sobol indices of |r| at deployment"
            )
    order = sensitivity.importance_order(ranks, sobol)
    importance = "total Sobol index ST" if sobol is not None else "|Spearman rho|"
    figures["drivers"] = _png(mcp.drivers(sensitivity.drivers_data(df, inputs=order), units=units))
    # the rank-correlation table stays sorted by |rho| (rank_correlations); with Sobol indices the panels follow ST
    order_text = (
        "in the panels and the Sobol table; the rank-correlation table is sorted by |rho|"
        if sobol is not None
        else "in the same order in the panels and the table"
    )

    # ------------------------------------------------------------ worst cases (and their replays, if written)
    identity = results_identity(meta)
    rep_index, rep_hist, rep_stale = (
        read_replays(rep_path, identity) if os.path.isdir(rep_path) else (pd.DataFrame(), {}, [])
    )
    wt = worst_samples(df, HEADLINE_COLUMN, DEFAULT_WORST)
    labels = {int(s): f"worst {int(r)} by |{HEADLINE_COLUMN}|" for s, r in zip(wt["sample"], wt["rank"])}
    if len(
        rep_index
    ):  # replayed samples that are not among the worst by |r| (e.g. --sample I, --worst K --by OTHER) follow
        extra = [int(s) for s in rep_index["sample"] if int(s) not in labels]
        if extra:
            r_abs = df.set_index("sample").loc[extra, HEADLINE_COLUMN].abs().to_numpy(dtype=np.float64, na_value=np.nan)
            wt = pd.concat(
                [
                    wt,
                    pd.DataFrame(
                        {
                            "rank": pd.array([None] * len(extra), dtype="Int64"),
                            "sample": np.asarray(extra, dtype=np.int64),
                            "value": r_abs,
                        }
                    ),
                ],
                ignore_index=True,
            )
        for s, why in zip(rep_index["sample"].astype(int), rep_index["selected_by"].astype(str)):
            if s not in labels:
                labels[s] = f"replayed ({why})" if why != "sample" else "replayed (--sample)"
    tails = input_percentiles(df, list(wt["sample"]), order)
    worst_html = (
        _worst_html(wt, tails, order, labels, HEADLINE_COLUMN, units) if len(order) else "<p>No dispersed input.</p>"
    )
    stored = meta.get("nominal")
    nominal_hist = nominal_history_frame(stored) if isinstance(stored, dict) else None
    nom_dep = stored.get("deployment", {}) if isinstance(stored, dict) else {}
    nom_td = nom_dep.get("t_deploy_s")
    nominal_aligned = None
    if nominal_hist is not None and len(nominal_hist) and nom_td is not None and np.isfinite(nom_td):
        nominal_aligned = aligned_magnitudes(nominal_hist, nom_td)
    rep_name = os.path.basename(rep_path)
    cmd = f"reentry-mc replay {_esc(os.path.basename(results_path))} --worst {DEFAULT_WORST} --by {HEADLINE_COLUMN}"
    stale_html = (
        (
            f"<p class='note'>{len(rep_stale)} replay(s) in <code>{_esc(rep_name)}/</code> belong to another run (the results "
            f"file was replaced since) and are not shown; <code>{cmd} --force</code> replaces them.</p>"
        )
        if rep_stale
        else ""
    )
    if rep_hist:
        aligned = {
            s: aligned_magnitudes(rep_hist[s], float(rep_index.set_index("sample").loc[s, "t_deploy_s"]))
            if rep_index.set_index("sample").loc[s, "status"] == "ok"
            else aligned_magnitudes(rep_hist[s])
            for s in rep_index["sample"].astype(int)
        }
        # worst first (the table's order), then the other replayed samples
        rank = {int(smp): i for i, smp in enumerate(wt["sample"])}
        shown = sorted((s for s, h in aligned.items() if "t_to_deploy_s" in h), key=lambda s: rank.get(s, len(rank)))
        figures["worst_histories"] = _png(
            mcp.worst_histories(
                {s: aligned[s] for s in shown},
                nominal_aligned,
                labels={
                    s: f"sample {s} ({labels.get(s, 'replayed').replace(f' by |{HEADLINE_COLUMN}|', '')})"
                    for s in shown
                },
            )
        )
        files = ", ".join(f"<code>{_esc(f)}</code>" for f in rep_index["history_file"])
        worst_hist_html = (
            f"<p>Full histories (every step) of the {len(rep_index)} replayed sample(s), rerun by "
            f"<code>reentry-mc replay</code> from the results file's metadata and identical to their rows bit for bit "
            f"(<code>{_esc(rep_name)}/</code>: {files}; a rate plot per sample next to each).</p>"
            + _img(figures["worst_histories"], "Replayed worst cases: |p|, |q|, |r| against the time to deployment")
        )
    else:
        worst_hist_html = (
            f"<p class='note'>Their rate histories are not in the results file. <code>{cmd}</code> reruns them from "
            f"its metadata (bit for bit) and writes their full histories into <code>{_esc(rep_name)}/</code>, which "
            f"this report then shows.</p>"
        )

    n_worst = int((wt["rank"].notna()).sum())
    n_extra = len(wt) - n_worst
    worst_intro = (
        f"The {n_worst} ok samples with the largest |r| at deployment (failed samples are not ranked: see "
        f"&ldquo;Samples not ok&rdquo;)" + (f", then {n_extra} other replayed sample(s)" if n_extra else "")
    )
    sobol_design = meta.get("design") == "sobol"
    design_worst_note = (
        "<p class='note'>In a Sobol (Saltelli) design the rows built from one base row differ from it in one input "
        "each, so the worst cases often repeat one base row with one input changed.</p>"
        if sobol_design
        else ""
    )
    design_convergence_note = (
        "<p class='note'>The rows of a Sobol (Saltelli) design are not independent samples: this running P99 and "
        "its band, which assume independent samples, are indicative only.</p>"
        if sobol_design
        else ""
    )
    have_hist = os.path.isdir(hist_path)
    hist_samples = 0
    bands = None
    if have_hist:
        h = read_histories(hist_path)
        hist_samples = int(h["sample"].nunique()) if len(h) else 0
        have_hist = hist_samples > 0
    if have_hist:
        td = df.set_index("sample")["t_deploy_s"]
        td = td[df.set_index("sample")["status"].eq("ok")]
        try:
            bands = history_bands(h, deploy_times=td)
        except ValueError:
            have_hist = False
    if have_hist and bands is not None:
        figures["envelope"] = _png(mcp.envelope(bands, nominal_aligned))
    elif nominal_hist is not None and len(nominal_hist):
        figures["nominal_rates"] = _png(
            rate_histories(nominal_hist, title="Nominal case: roll, pitch and yaw rates (Fig. 16)")
        )

    flight_table, flight_html = None, ""
    if flight_read is not None:
        from .flight_section import section_html
        from .plots.flights import flight_comparison
        from .stats.compare import compare

        flight_table = compare(results_path, flight_read)
        figures["flight"] = _png(flight_comparison(flight_table))
        flight_html = (
            '<section id="flight"><h2 id="flight-section">Flight against prediction</h2>'
            f"{section_html(flight_table, figures['flight'])}</section>"
        )

    # ------------------------------------------------------------ HTML
    now = _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()
    spec = meta.get("dispersions", {}) or {}
    sources = meta.get("dispersion_sources", {}) or {}
    spec_rows = "".join(
        f"<tr data-dispersion='{_esc(k)}' data-dist='{_esc(d.get('dist'))}'><th scope='row'><code>{_esc(k)}</code></th>"
        f"<td style='text-align:left'>{_esc(describe(d, units.get(k, '-')))}</td>"
        f"<td style='text-align:left'>{_esc(sources.get(k, ''))}</td></tr>"
        for k, d in spec.items()
    )
    spec_html = (
        f"<table id='dispersions'><thead><tr><th>parameter</th><th>distribution</th><th>spread from</th></tr></thead>"
        f"<tbody>{spec_rows}</tbody></table>"
        if spec
        else "<p>No parameter dispersed (every input at its nominal value).</p>"
    )
    ident = [
        ("results file", os.path.abspath(results_path)),
        ("written by", f"reentry-mc {meta.get('version', '?')} (file format {meta.get('format', '?')})"),
        ("report by", f"reentry-mc {__version__}"),
        ("report date (UTC)", now),
        ("seed", meta.get("seed")),
        ("samples n", meta.get("n", n_total)),
        ("sampling design", _design_text(meta)),
        ("first sample", meta.get("start", 0)),
        ("ok / not ok", f"{n_ok} / {n_total - n_ok}"),
        ("vehicle", vehicle_name or "(unnamed)"),
        ("model", meta.get("model", "7state")),
        ("wind", (meta.get("wind") or {}).get("source", "calm")),
        ("attitude step dt, s", meta.get("dt_s")),
        ("trajectory step, s", meta.get("trajectory_dt_s")),
        ("histories kept", "none" if not meta.get("history_every") else f"every {meta.get('history_every')} steps"),
    ]
    if meta.get("until"):
        u = meta["until"]
        ident.append(("stop rule", f"{u.get('rule')}: {u.get('reason')} at n = {u.get('stopped_at')}"))
    if meta.get("scheme") is not None:
        ident.append(("numerical scheme", meta.get("scheme")))
    plat = meta.get("platform")
    if plat:
        ident.append(
            (
                "written on",
                f"{plat.get('cpu_model')}, {plat.get('libc')}, core {plat.get('core_target')}, NumPy {plat.get('numpy')}",
            )
        )
    ident_html = (
        "<table id='identity'><tbody>"
        + "".join(
            f"<tr><th scope='row'>{_esc(k)}</th><td style='text-align:left'>{_esc(v)}</td></tr>" for k, v in ident
        )
        + "</tbody></table>"
    )
    vehicle_json = json.dumps(meta["vehicle"], indent=2, sort_keys=True)

    failed = df[~df["status"].eq("ok").fillna(False).astype(bool)]
    if len(failed):
        counts_html = (
            "<table id='status-counts'><thead><tr><th>status</th><th>count</th></tr></thead><tbody>"
            + "".join(
                f"<tr><td style='text-align:left'>{_esc(k)}</td><td>{int(v)}</td></tr>" for k, v in counts.items()
            )
            + "</tbody></table>"
        )
        dcols = [c for c in sensitivity.dispersed_inputs(df) if c in failed.columns]
        listed = failed[["sample", "status", "status_detail"] + dcols].head(MAX_FAILED_LISTED)
        more = "" if len(failed) <= MAX_FAILED_LISTED else f"<p>First {MAX_FAILED_LISTED} of {len(failed)} listed.</p>"
        failed_html = (
            counts_html
            + f"<p>{len(failed)} of {n_total} samples did not reach a valid deployment and are excluded from "
            f"every statistic and figure (dispersed inputs shown; <code>reentry-mc replay RESULTS --sample I</code> reruns "
            f"one with its history):</p>" + _frame_html(listed, "failed-samples") + more
        )
    else:
        failed_html = f"<p id='no-failures'>None: all {n_total} samples are ok.</p>"

    ranks_show = ranks[["input", "rho", "p_value", "n"]]
    rate_scale = max(
        (abs(float(nom_dep.get(k, 0.0) or 0.0)) for k in ("p_deploy_dps", "q_deploy_dps", "r_deploy_dps")), default=0.0
    )
    zr = ROUNDOFF_RELATIVE * rate_scale
    nom_txt = (
        f"Nominal case ({_esc(vehicle_name)}): status {_esc(nom_dep.get('status'))}, deployment at t = {_fmt(nom_dep.get('t_deploy_s', math.nan))} s, "
        f"r = {_fmt(nom_dep.get('r_deploy_dps', math.nan), zr)} deg/s, p = {_fmt(nom_dep.get('p_deploy_dps', math.nan), zr)} deg/s."
    )
    if have_hist and bands is not None:
        ex = bands.attrs.get("excluded", 0)
        hist_html = (
            f"<p>{nom_txt} Envelope of the magnitudes |p|, |q|, |r| of the {bands.attrs['samples']} deployed sample(s) whose "
            f"histories were kept (<code>{_esc(os.path.basename(hist_path))}/</code>"
            f"{f'; {ex} not deployed, left out' if ex else ''}), against the time to deployment: each sample is aligned at "
            f"its own deployment (0), so the band at 0 is the distribution of the rates at deployment. Bands are P1-P99 and "
            f"the median, drawn where at least {100 * bands.attrs['min_fraction']:g} % of these samples are flying.</p>"
            + _img(
                figures["envelope"],
                "Dispersed P1-P99 envelope of |p|, |q|, |r| against the time to deployment, with the nominal case",
            )
        )
    elif "nominal_rates" in figures:
        hist_html = (
            f"<p class='note'>Time histories were not kept for this run (no <code>{_esc(os.path.basename(hist_path))}/</code>); "
            f"only the nominal case is shown.</p><p>{nom_txt}</p>"
            + _img(figures["nominal_rates"], "Nominal case rate histories")
        )
    else:
        hist_html = (
            "<p class='note'>This results file holds neither time histories nor the nominal outcome (it was written "
            "before reentry-mc stored the nominal case in the metadata); no rate history is shown.</p>"
        )
    ci_methods = tab.attrs.get("ci_methods", {})
    ci_html = "".join(f"<li>{_esc(k)}: {_esc(v)}</li>" for k, v in ci_methods.items())
    if verification is not None and lim is not None:  # a verification exists only with limits
        verdict_html = _limits_verdict_html(verification, lim.source or "limits")
    else:
        verdict_html = _headline_html(yaw, n_total, n_ok)
    model = meta.get("model", "7state")

    doc = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"/><title>reentry-mc report: {_esc(vehicle_name)}, seed {_esc(meta.get("seed"))}, n {n_total}</title>
<style>{_CSS}</style></head><body>
<h1>Re-entry Monte Carlo report: {_esc(vehicle_name or "vehicle")} &middot; seed {_esc(meta.get("seed"))} &middot; n {n_total} &middot; model {_esc(model)}</h1>
<section id="verdict">
<h2>Verdict at parachute deployment</h2>
{verdict_html}
</section>
<h2 id="run">Run identity</h2>
{ident_html}
<details><summary>Vehicle configuration</summary><pre id="vehicle-config">{_esc(vehicle_json)}</pre></details>
<h3>Dispersion specification</h3>
{spec_html}
<h2 id="envelope-section">Deployment envelope</h2>
<p>Statistics over the {n_ok} ok samples (rates as magnitudes); each cell: value and its
{int(round(100 * tab.attrs.get("confidence", 0.95)))} % confidence interval in brackets (none for max; &ndash; where
the sample is too small for the bound to exist). A value below {ROUNDOFF_RELATIVE:g} of the largest value of its unit is round-off
of zero and shows as 0; a quantity whose std is below {NO_SPREAD_TEXT} of its value has no spread. The
<span id="percentile-estimator">{_esc(PERCENTILE_NOTE)}</span> (at P99.9 of a few thousand samples the estimators
differ: docs/verification.md).</p>
{_envelope_html(tab)}
<ul class="ci">{ci_html}</ul>
<h2 id="yaw">Yaw rate at deployment</h2>
{_img(figures["yaw_rate_distribution"], "Distribution of |r| at deployment: histogram, empirical CDF, exceedance (P99 marked)")}
{_yaw_table_html(yaw, thresholds_why)}
<h2 id="drivers">Drivers</h2>
<p>The dispersed inputs by importance ({importance}), {order_text}.</p>
{_img(figures["drivers"], "|r| at deployment against each dispersed input (binned means), most important first")}
<h3>Rank correlations (Spearman rho of |r_deploy| with each dispersed input, largest |rho| first)</h3>
{_frame_html(ranks_show, "rank-correlations") if len(ranks_show) else "<p>No dispersed input.</p>"}
{sobol_html}
<h2 id="worst">Worst cases</h2>
<p>{worst_intro}: each dispersed input's value and its percentile among all {n_total} samples; highlighted beyond
P{tails.attrs["tail"]:g} / P{100 - tails.attrs["tail"]:g} (in the tails of its distribution). An angle drawn uniformly over a
full turn has no tail (359 deg lies next to 0 deg): its value only. Inputs by importance.</p>
{stale_html}
{design_worst_note}
{worst_html}
{worst_hist_html}
<h2 id="convergence">Convergence</h2>
{design_convergence_note}
{_img(figures["convergence"], "Running P99 of |r| at deployment with its 95 % order-statistic band")}
<h2 id="histories">Rate histories</h2>
{hist_html}
{flight_html}
<h2 id="failures">Samples not ok</h2>
{failed_html}
</body></html>
"""

    # ------------------------------------------------------------ write (temporary names, then rename)
    if table_csv is not None:
        write_frame(tab, table_csv, option="table_csv", fmt="csv")
    if table_parquet is not None:
        write_frame(tab, table_parquet, option="table_parquet", fmt="parquet")
    write_text(out_html, doc, option="out_html")

    return {
        "html": os.fspath(out_html),
        "table_csv": None if table_csv is None else os.fspath(table_csv),
        "table_parquet": None if table_parquet is None else os.fspath(table_parquet),
        "n": n_total,
        "n_ok": n_ok,
        "n_failed": n_total - n_ok,
        "status_counts": {str(k): int(v) for k, v in counts.items()},
        "seed": meta.get("seed"),
        "version": meta.get("version"),
        "verdict": None if verification is None else verification.attrs["verdict"],
        "thresholds": list(yaw.attrs["thresholds"]),
        "verification": verification,
        "histories": bool(have_hist),
        "envelope": tab,
        "rank_correlations": ranks,
        "drivers_order": order,
        "sobol": sobol,
        "worst": wt,
        "replays": [int(s) for s in rep_index["sample"]] if len(rep_index) else [],
        "figures": list(figures),
        "flight": flight_table,
    }
