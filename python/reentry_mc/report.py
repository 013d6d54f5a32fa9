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
from .stats.tables import ENVELOPE_QUANTITIES, ENVELOPE_STATISTICS, envelope_table

__all__ = ["build_report", "envelope_table", "ENVELOPE_QUANTITIES", "ENVELOPE_STATISTICS"]

_SOBOL = ("Sobol sensitivity indices were not computed: this run was sampled for the deployment "
          "statistics (independent random samples), not designed for a variance decomposition "
          "(it would need a Saltelli/Sobol' sampling design); the rank correlations above are a "
          "screening measure only.")


# ------------------------------------------------------------------ helpers
def _fmt(v: float) -> str:
    if v is None or not np.isfinite(v):
        return "&ndash;"
    a = abs(v)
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


def _dist_text(d: dict) -> str:
    return ", ".join(f"{k} = {v}" for k, v in d.items() if k != "dist")


def _envelope_html(tab: pd.DataFrame) -> str:
    head = "".join(f"<th>{_esc(s)}</th>" for s in ENVELOPE_STATISTICS)
    rows = []
    for q, g in tab.groupby("quantity", sort=False):
        g = g.set_index("statistic")
        unit = g["unit"].iloc[0]
        cells = []
        for s in ENVELOPE_STATISTICS:
            r = g.loc[s]
            v, lo, hi = float(r.value), float(r.ci_low), float(r.ci_high)
            txt = _fmt(v)
            if s != "max":
                txt += f'<br/><span class="ci">[{_fmt(lo)}, {_fmt(hi)}]</span>'
            cells.append(f'<td data-statistic="{_esc(s)}" data-value="{v!r}" data-ci-low="{lo!r}" data-ci-high="{hi!r}">{txt}</td>')
        label = g["label"].iloc[0]
        rows.append(f'<tr data-quantity="{_esc(q)}"><th scope="row">{_esc(label)}<br/><code>{_esc(q)}</code></th>'
                    f"<td>{_esc(unit)}</td>{''.join(cells)}</tr>")
    return (f'<table id="envelope"><thead><tr><th>quantity</th><th>unit</th>{head}</tr></thead>'
            f"<tbody>{''.join(rows)}</tbody></table>")


def _frame_html(df: pd.DataFrame, table_id: str, floatfmt=_fmt) -> str:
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
    return (f"Sobol (Saltelli), base N = {meta.get('sobol_base')}, "
            f"{'first, second' if meta.get('second_order') else 'first'}-order and total indices, "
            f"{len(meta.get('sobol_parameters') or [])} parameters")


def _sobol_html(sob: pd.DataFrame, meta: dict) -> str:
    conf = int(round(100 * sob.attrs.get("conf_level", 0.95)))
    rows = "".join(
        f'<tr data-parameter="{_esc(r.parameter)}"><th scope="row"><code>{_esc(r.parameter)}</code></th>'
        + "".join(f'<td data-index="{k}" data-value="{float(getattr(r, k))!r}">{_fmt(float(getattr(r, k)))}</td>'
                  for k in ("S1", "S1_conf", "ST", "ST_conf")) + "</tr>"
        for r in sob.itertuples())
    s2 = ""
    if sob.attrs.get("S2"):
        names = list(meta.get("sobol_parameters") or [])
        pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
        s2_rows = "".join(f"<tr><th scope='row'><code>{_esc(a)}</code> x <code>{_esc(b)}</code></th><td>{_fmt(sob.attrs['S2'][a][b])}</td>"
                          f"<td>{_fmt(sob.attrs['S2_conf'][a][b])}</td></tr>" for a, b in pairs)
        s2 = ("<h4>Second-order indices</h4><table id='sobol-second-order'><thead><tr><th>pair</th><th>S2</th><th>S2_conf</th></tr></thead>"
              f"<tbody>{s2_rows}</tbody></table>")
    return (f'<div id="sobol"><h3>Sobol sensitivity indices of |r| at deployment</h3>'
            f"<p>Variance-based indices from the Saltelli design of this run (base N = {_esc(sob.attrs.get('sobol_base'))}, "
            f"{_esc(sob.attrs.get('n'))} samples, SALib): S1 is the share of the variance of |r| due to the parameter alone, ST "
            f"including all its interactions; *_conf the half-width of the {conf} % bootstrap confidence interval. "
            f"Sorted by ST.</p>"
            f"<table id='sobol-indices'><thead><tr><th>parameter</th><th>S1</th><th>S1_conf</th><th>ST</th><th>ST_conf</th></tr></thead>"
            f"<tbody>{rows}</tbody></table>{s2}</div>")


_CSS = """
body{font-family:sans-serif;max-width:1200px;margin:1em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:0.5em 0;font-size:0.85em}
th,td{border:1px solid #bbb;padding:3px 6px;text-align:right;vertical-align:top}
th[scope=row],thead th{background:#f2f2f2;text-align:left}
.ci{color:#666;font-size:0.85em}
figure{margin:0.5em 0}figure img{max-width:100%}figcaption{font-size:0.8em;color:#555}
pre{background:#f7f7f7;padding:0.5em;overflow:auto;font-size:0.8em}
.note{background:#fff8e0;padding:0.4em 0.8em;border-left:4px solid #e0b000}
"""

#: Rows of non-ok samples listed in the HTML at most.
MAX_FAILED_LISTED = 1000


# ------------------------------------------------------------------ main entry point
def build_report(results_path, out_html, table_csv=None, table_parquet=None, *, force: bool = False) -> dict:
    """Write one self-contained HTML report of a Monte Carlo results file.

    Parameters
    ----------
    results_path : path
        Parquet results file (or dataset folder) written by ``run_dispersions``; the
        histories dataset ``<results_path>.histories/`` is used when it exists.
    out_html : path
        HTML file to write (written under a temporary name, renamed when complete).
    table_csv, table_parquet : path, optional
        Also write the envelope table (:func:`envelope_table`, the same numbers) as CSV
        / parquet.
    force : bool
        Replace existing outputs. An output is never written onto the results file (or
        into its folder or histories), even with ``force``.

    Returns
    -------
    dict
        ``html`` (path), ``table_csv``, ``table_parquet`` (paths or None), ``n``,
        ``n_ok``, ``n_failed``, ``status_counts`` (dict), ``seed``, ``version``,
        ``histories`` (bool: the dispersed envelope was drawn), ``envelope``
        (DataFrame of :func:`envelope_table`), ``rank_correlations`` (DataFrame),
        ``sobol`` (DataFrame of :func:`reentry_mc.stats.sensitivity.sobol_indices` for a
        run with ``design="sobol"`` whose samples are all ok, else None), ``figures``
        (names of the embedded figures).

    Raises
    ------
    ReentryError
        Missing file, not a parquet file, no reentry-mc metadata, missing columns, no ok
        sample (:class:`~reentry_mc.errors.ResultsFileError`), or an output that exists,
        is an input or whose folder does not exist
        (:class:`~reentry_mc.errors.OutputError`); raised before anything is written.
    """
    from . import __version__
    from .plots import montecarlo as mcp
    from .plots.paper import rate_histories
    from .results import INPUT_COLUMNS, Output, check_outputs, read_histories, read_results, write_frame, write_text
    from .simulation import nominal_history_frame
    from .stats import sensitivity
    from .stats.histories import history_bands
    from .stats.intervals import percentile_ci
    from .stats.tables import ok_values, running_percentile, status_counts

    results_path = os.fspath(results_path)
    hist_path = results_path.rstrip("/\\") + ".histories"
    check_outputs([Output(out_html, "out_html"), None if table_csv is None else Output(table_csv, "table_csv"),
                   None if table_parquet is None else Output(table_parquet, "table_parquet")],
                  force=force, inputs=[results_path, hist_path])
    df = read_results(results_path)  # ResultsFileError: missing file, no metadata, missing output columns
    meta = dict(df.attrs)
    missing = [c for c in meta.get("input_columns", INPUT_COLUMNS) if c not in df.columns]
    if missing:
        raise ResultsFileError(f"invalid results file {results_path!r}: missing columns {missing}", path=results_path, reason="columns")
    if not isinstance(meta.get("vehicle"), dict):
        raise ResultsFileError(f"invalid results file {results_path!r}: no vehicle in the metadata", path=results_path, reason="metadata")
    vehicle_name = str(meta["vehicle"].get("name", ""))

    try:
        tab = envelope_table(df)  # ValueError if no ok sample
    except ValueError as e:
        raise ResultsFileError(f"invalid results file {results_path!r}: {e}", path=results_path, reason="no_ok") from None
    counts = status_counts(df)
    n_total, n_ok = int(len(df)), int(tab.attrs["n_ok"])
    abs_r = ok_values(df)
    figures: dict[str, str] = {}
    figures["yaw_rate_distribution"] = _png(mcp.yaw_rate_distribution(abs_r, (99.0, *percentile_ci(abs_r, 99.0))))
    figures["drivers"] = _png(mcp.drivers(sensitivity.drivers_data(df), units=meta.get("units", {})))
    ranks = sensitivity.rank_correlations(df)
    figures["convergence"] = _png(mcp.convergence(running_percentile(abs_r, 99.0), q=99.0))
    sobol, sobol_html = None, f'<p class="note" id="sobol">{_esc(_SOBOL)}</p>'
    if meta.get("design") == "sobol":
        try:
            sobol = sensitivity.sobol_indices(df)
        except ValueError as e:
            sobol_html = (f'<p class="note" id="sobol">Sobol sensitivity indices could not be computed for this Sobol (Saltelli) '
                          f'design: {_esc(e)}. The estimators combine the rows of the design, so a failed sample cannot simply be '
                          f'dropped; see "Samples not ok" below.</p>')
        else:
            figures["sobol"] = _png(mcp.sobol_bars(sobol))
            sobol_html = _sobol_html(sobol, meta) + _img(figures["sobol"], "First-order and total Sobol indices of |r| at deployment")

    stored = meta.get("nominal")
    nominal_hist = nominal_history_frame(stored) if isinstance(stored, dict) else None
    nom_dep = stored.get("deployment", {}) if isinstance(stored, dict) else {}
    have_hist = os.path.isdir(hist_path)
    hist_samples = 0
    if have_hist:
        h = read_histories(hist_path)
        hist_samples = int(h["sample"].nunique()) if len(h) else 0
        have_hist = hist_samples > 0
    if have_hist:
        figures["envelope"] = _png(mcp.envelope(history_bands(h), nominal_hist))
    elif nominal_hist is not None and len(nominal_hist):
        figures["nominal_rates"] = _png(rate_histories(nominal_hist, title="Nominal case: roll, pitch and yaw rates (Fig. 16)"))

    # ------------------------------------------------------------ HTML
    now = _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()
    spec = meta.get("dispersions", {}) or {}
    spec_rows = "".join(f"<tr><th scope='row'>{_esc(k)}</th><td>{_esc(d.get('dist'))}</td><td>{_esc(_dist_text(d))}</td>"
                        f"<td>{_esc(meta.get('units', {}).get(k, ''))}</td></tr>" for k, d in spec.items())
    spec_html = (f"<table id='dispersions'><thead><tr><th>parameter</th><th>distribution</th><th>parameters</th><th>unit</th></tr></thead>"
                 f"<tbody>{spec_rows}</tbody></table>" if spec else "<p>No parameter dispersed (every input at its nominal value).</p>")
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
        ("history decimation", meta.get("history_every")),
    ]
    ident_html = "<table id='identity'><tbody>" + "".join(
        f"<tr><th scope='row'>{_esc(k)}</th><td style='text-align:left'>{_esc(v)}</td></tr>" for k, v in ident) + "</tbody></table>"
    vehicle_json = json.dumps(meta["vehicle"], indent=2, sort_keys=True)

    counts_html = "<table id='status-counts'><thead><tr><th>status</th><th>count</th></tr></thead><tbody>" + "".join(
        f"<tr><td style='text-align:left'>{_esc(k)}</td><td>{int(v)}</td></tr>" for k, v in counts.items()) + "</tbody></table>"
    failed = df[~df["status"].eq("ok").fillna(False).astype(bool)]
    if len(failed):
        dcols = [c for c in sensitivity.dispersed_inputs(df) if c in failed.columns]
        listed = failed[["sample", "status", "status_detail"] + dcols].head(MAX_FAILED_LISTED)
        more = "" if len(failed) <= MAX_FAILED_LISTED else f"<p>First {MAX_FAILED_LISTED} of {len(failed)} listed.</p>"
        failed_html = (f"<p>{len(failed)} of {n_total} samples did not reach a valid deployment and are excluded from every "
                       f"statistic and figure (dispersed inputs shown):</p>" + _frame_html(listed, "failed-samples") + more)
    else:
        failed_html = f"<p>All {n_total} samples are ok; none excluded.</p>"

    ranks_show = ranks[["input", "rho", "p_value", "n"]]
    nom_txt = (f"Nominal case ({_esc(vehicle_name)}): status {_esc(nom_dep.get('status'))}, deployment at t = {_fmt(nom_dep.get('t_deploy_s', math.nan))} s, "
               f"r = {_fmt(nom_dep.get('r_deploy_dps', math.nan))} deg/s, p = {_fmt(nom_dep.get('p_deploy_dps', math.nan))} deg/s.")
    if have_hist:
        hist_html = (f"<p>{nom_txt} Envelope of the {hist_samples} sample(s) whose histories were kept "
                     f"(<code>{_esc(os.path.basename(hist_path))}/</code>); bands are P1-P99 over those samples.</p>"
                     + _img(figures["envelope"], "Dispersed P1-P99 envelope of p, q, r with the nominal case"))
    elif "nominal_rates" in figures:
        hist_html = (f"<p class='note'>Time histories were not kept for this run (no <code>{_esc(os.path.basename(hist_path))}/</code>); "
                     f"only the nominal case is shown.</p><p>{nom_txt}</p>"
                     + _img(figures["nominal_rates"], "Nominal case rate histories"))
    else:
        hist_html = ("<p class='note'>This results file holds neither time histories nor the nominal outcome (it was written "
                     "before reentry-mc stored the nominal case in the metadata); no rate history is shown.</p>")
    ci_methods = tab.attrs.get("ci_methods", {})
    ci_html = "".join(f"<li>{_esc(k)}: {_esc(v)}</li>" for k, v in ci_methods.items())

    doc = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"/><title>reentry-mc report: {_esc(vehicle_name)}, seed {_esc(meta.get('seed'))}, n {n_total}</title>
<style>{_CSS}</style></head><body>
<h1>Monte Carlo re-entry report: {_esc(vehicle_name or 'vehicle')}</h1>
<h2 id="run">Run identity</h2>
{ident_html}
<details><summary>Vehicle configuration</summary><pre id="vehicle-config">{_esc(vehicle_json)}</pre></details>
<h3>Dispersion specification</h3>
{spec_html}
<h2 id="envelope-section">Deployment envelope</h2>
<p>Statistics over the {n_ok} ok samples (rates as magnitudes); each cell: value and its
{int(round(100 * tab.attrs.get('confidence', 0.95)))} % confidence interval in brackets (none for max; &ndash; where
the sample is too small for the bound to exist).</p>
{_envelope_html(tab)}
<ul class="ci">{ci_html}</ul>
<h2 id="yaw">Yaw rate at deployment</h2>
{_img(figures["yaw_rate_distribution"], "Distribution of |r| at deployment: histogram, empirical CDF, exceedance (P99 marked)")}
<h2 id="drivers">Drivers</h2>
{_img(figures["drivers"], "|r| at deployment against each dispersed input (binned means)")}
<h3>Rank correlations (Spearman rho of |r_deploy| with each dispersed input, by magnitude)</h3>
{_frame_html(ranks_show, "rank-correlations") if len(ranks_show) else "<p>No dispersed input.</p>"}
{sobol_html}
<h2 id="convergence">Convergence</h2>
{_img(figures["convergence"], "Running P99 of |r| at deployment with its 95 % order-statistic band")}
<h2 id="histories">Rate histories</h2>
{hist_html}
<h2 id="failures">Samples not ok</h2>
{counts_html}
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
        "histories": bool(have_hist),
        "envelope": tab,
        "rank_correlations": ranks,
        "sobol": sobol,
        "figures": list(figures),
    }
