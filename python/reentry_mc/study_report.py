"""One self-contained HTML report of a study (images embedded, no network).

:func:`build_study_report` reads a study's dataset (:func:`reentry_mc.run_study`), takes
every number from :mod:`reentry_mc.stats.study`, draws with :mod:`reentry_mc.plots.study`
and writes through :mod:`reentry_mc.results` (temporary name, then rename; never over an
existing file without ``force``, never over an input). ``reentry-mc report`` (and
:func:`reentry_mc.report.build_report`) hands a study's dataset to it.

The page: first the verdict table (design points x epistemic points, PASS / FAIL, each
design point's robust verdict) with a limits file, else the P99 of |r| at every point;
then the trade plots (the quantile and its tolerance bound of each limited quantity
against each design axis), the p-boxes, what drives the epistemic spread, with a posterior
file what past flights say (the calibration: each design point's posterior probability of
PASS, the parameters' posteriors, the flown point's p-box before and after), the paired
differences between design points, every point's numbers and the study's definition.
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

from .stats.study import (
    DEFAULT_BOOTSTRAP,
    design_differences,
    epistemic_drivers,
    pbox,
    point_quantiles,
    verify_study,
)
from .study import labels_of

__all__ = ["build_study_report", "HEADLINE_QUANTITY"]

#: The quantity every study report shows (the flat spin at deployment).
HEADLINE_QUANTITY = "r_deploy_dps"
#: The requirement of a report without a limits file (the recovery designer's usual 99/90).
DEFAULT_COVERAGE, DEFAULT_CONFIDENCE = 0.99, 0.90

_CSS = """
body{font-family:sans-serif;max-width:1360px;margin:0.6em auto;padding:0 1em;color:#222}
h1{font-size:1.3em;margin:0.2em 0 0.4em}
table{border-collapse:collapse;margin:0.5em 0;font-size:0.82em}
th,td{border:1px solid #bbb;padding:2px 5px;text-align:right;vertical-align:middle}
th[scope=row],thead th{background:#f2f2f2;text-align:left}
.ci{color:#666;font-size:0.85em}
figure{margin:0.5em 0}figure img{max-width:100%}figcaption{font-size:0.8em;color:#555}
pre{background:#f7f7f7;padding:0.5em;overflow:auto;font-size:0.8em}
.note{background:#fff8e0;padding:0.4em 0.8em;border-left:4px solid #e0b000}
#verdict{border:2px solid #555;border-radius:6px;padding:0.4em 0.8em 0.5em;margin:0.3em 0 1em;background:#fbfbfb}
#verdict h2{margin:0.1em 0 0.3em;font-size:1.2em}
#verdict .headline{font-size:1.05em;margin:0.3em 0}
.badge{display:inline-block;font-weight:bold;padding:0.05em 0.45em;border-radius:4px;color:#fff;white-space:nowrap}
.big{font-size:1.3em}
.v-PASS,.v-ROBUST-PASS{background:#1a7f37;color:#fff}.v-FAIL{background:#c62828;color:#fff}
.v-NOT-ENOUGH-SAMPLES{background:#b26a00;color:#fff}
td.cell{text-align:center;font-weight:bold;min-width:1.4em;padding:2px 3px}
.wide{overflow-x:auto}
"""


def _fmt(v) -> str:
    if v is None:
        return "&ndash;"
    try:
        v = float(v)
    except (TypeError, ValueError):
        return html.escape(str(v))
    if math.isnan(v):
        return "&ndash;"
    if math.isinf(v):
        return "&infin;" if v > 0 else "-&infin;"
    a = abs(v)
    if a >= 1e4:
        return f"{v:.0f}"
    if a != 0 and a < 1e-3:
        return f"{v:.3e}"
    return f"{v:.4g}"


def _esc(x: Any) -> str:
    return html.escape(str(x))


def _png(fig) -> str:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=85)
    finally:
        plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _img(b64: str, alt: str) -> str:
    return (
        f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{b64}"/>'
        f"<figcaption>{html.escape(alt)}</figcaption></figure>"
    )


def _cls(v: str) -> str:
    return "v-" + str(v).replace(" ", "-")


def _label(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _labels(labels: dict) -> str:
    return ", ".join(f"{k} = {_label(v)}" for k, v in labels.items()) or "base"


def _views(lim) -> list[dict[str, Any]]:
    """The quantities the report shows: |r| first, then every limited quantity, per side."""
    views: list[dict[str, Any]] = []
    cov = DEFAULT_COVERAGE if lim is None else lim.requirement.coverage
    if lim is not None:
        for L in lim.limits:
            limits = [x for x in (L.min, L.max) if x is not None]
            if L.max is not None:
                views.append(dict(quantity=L.quantity, label=L.label, upper=True, p=cov, limit=L.max, limits=limits))
            if L.min is not None:
                views.append(
                    dict(quantity=L.quantity, label=L.label, upper=False, p=1.0 - cov, limit=L.min, limits=limits)
                )
    if not any(v["quantity"] == HEADLINE_QUANTITY and v["upper"] for v in views):
        views.insert(
            0,
            dict(quantity=HEADLINE_QUANTITY, label=f"|{HEADLINE_QUANTITY}|", upper=True, p=cov, limit=None, limits=[]),
        )
    else:
        views.sort(key=lambda v: not (v["quantity"] == HEADLINE_QUANTITY and v["upper"]))
    return views


def _pname(p: float) -> str:
    return f"P{100 * p:.4g}"


def _epistemic_header(st: dict) -> tuple[str, str, list[str]]:
    """Two header rows: the alternatives' groups (spanning their points), then each point."""
    pts = st["epistemic_points"]
    alts = [a["name"] for a in st["epistemic_axes"] if a["kind"] != "interval"]
    ivals = [a["name"] for a in st["epistemic_axes"] if a["kind"] == "interval"]
    groups: list[tuple[str, int]] = []
    for p in pts:
        key = ", ".join(_label(p["labels"][a]) for a in alts)
        if groups and groups[-1][0] == key:
            groups[-1] = (key, groups[-1][1] + 1)
        else:
            groups.append((key, 1))
    top = "".join(f'<th colspan="{k}" style="text-align:center">{_esc(g)}</th>' for g, k in groups) if alts else ""
    cells = []
    for p in pts:
        vals = "<br/>".join(_esc(_label(p["labels"][a])) for a in ivals) if ivals else ""
        cells.append(
            f'<th title="{_esc(_labels(labels_of(st, "epistemic", p["index"])))}" style="text-align:center">e{p["index"]}<br/><span class="ci">{vals}</span></th>'
        )
    return top, "".join(cells), ivals


def _matrix_html(st: dict, verdict, q: pd.DataFrame, pname: str) -> str:
    top, second, ivals = _epistemic_header(st)
    rows = []
    E = len(st["epistemic_points"])
    for dp in st["design_points"]:
        d = int(dp["index"])
        cells = []
        for e in range(E):
            if verdict is not None:
                r = verdict.points[(verdict.points.design_point == d) & (verdict.points.epistemic_point == e)].iloc[0]
                est = q[(q.design_point == d) & (q.epistemic_point == e)]["estimate"].iloc[0]
                tip = f"{r.epistemic}: {r.verdict}" + (f" ({r.failing})" if r.failing else "") + f"; {pname} {est:.4g}"
                short = {"PASS": "P", "FAIL": "F"}.get(r.verdict, "&ndash;")
                cells.append(
                    f'<td class="cell {_cls(r.verdict)}" data-design-point="{d}" data-epistemic-point="{e}" '
                    f'data-verdict="{_esc(r.verdict)}" title="{_esc(tip)}">{short}</td>'
                )
            else:
                est = q[(q.design_point == d) & (q.epistemic_point == e)]["estimate"].iloc[0]
                cells.append(f'<td data-design-point="{d}" data-epistemic-point="{e}">{_fmt(est)}</td>')
        robust = ""
        if verdict is not None:
            v = verdict.designs[verdict.designs.design_point == d].iloc[0]
            robust = f'<td data-robust="{_esc(v.verdict)}"><span class="badge {_cls(v.verdict)}">{_esc(v.verdict)}</span></td>'
        rows.append(
            f'<tr data-design-point="{d}"><th scope="row">d{d}: {_esc(_labels(labels_of(st, "design", d)))}</th>{"".join(cells)}{robust}</tr>'
        )
    span = ' rowspan="2"' if top else ""
    robust_head = f"<th{span}>robust verdict</th>" if verdict is not None else ""
    head = (
        f"<tr><th{span}>design point</th>{top}{robust_head}</tr><tr>{second}</tr>"
        if top
        else f"<tr><th>design point</th>{second}{robust_head}</tr>"
    )
    return f'<div class="wide"><table id="study-verdict-table"><thead>{head}</thead><tbody>{"".join(rows)}</tbody></table></div>'


def _differences_html(diff: pd.DataFrame, st: dict, pname: str) -> str:
    if diff.empty:
        return "<p>One design point: nothing to compare.</p>"
    top, second, _ = _epistemic_header(st)
    E = len(st["epistemic_points"])
    rows = []
    for d, g in diff.groupby("design_point", sort=True):
        g = g.set_index("epistemic_point")
        cells = []
        for e in range(E):
            r = g.loc[e]
            cells.append(
                f'<td data-design-point="{d}" data-epistemic-point="{e}" data-delta="{float(r.delta)!r}" '
                f'data-ci-low="{float(r.ci_low)!r}" data-ci-high="{float(r.ci_high)!r}">{_fmt(r.delta)}<br/>'
                f'<span class="ci">[{_fmt(r.ci_low)}, {_fmt(r.ci_high)}]</span><br/>'
                f'<span class="ci">bound {_fmt(r.delta_bound)}</span></td>'
            )
        lab = _labels(labels_of(st, "design", d))
        rows.append(f'<tr><th scope="row">d{d}: {_esc(lab)}</th>{"".join(cells)}</tr>')
    span = ' rowspan="2"' if top else ""
    head = (
        f"<tr><th{span}>design point</th>{top}</tr><tr>{second}</tr>"
        if top
        else f"<tr><th>design point</th>{second}</tr>"
    )
    return f'<div class="wide"><table id="paired-differences"><thead>{head}</thead><tbody>{"".join(rows)}</tbody></table></div>'


def _drivers_html(drv: pd.DataFrame, st: dict, table_id: str) -> str:
    axes = [a["name"] for a in st["epistemic_axes"]]
    if not axes:
        return "<p>No epistemic axis.</p>"
    head = "".join(f"<th>{_esc(a)}</th>" for a in axes)
    rows = []
    for d, g in drv.groupby("design_point", sort=True):
        g = g.set_index("axis")
        cells = []
        for a in axes:
            r = g.loc[a]
            txt = f"rho {_fmt(r.rho)}" + (
                f' <span class="ci">(p {_fmt(r.p_value)})</span>' if np.isfinite(r.p_value) else ""
            )
            if r.kind != "interval":
                txt += f'<br/><span class="ci">spread {_fmt(r.spread)}</span>'
            elif np.isfinite(r.rho_within):
                txt += f'<br/><span class="ci">within each alternative {_fmt(r.rho_within)}</span>'
            cells.append(f'<td data-axis="{_esc(a)}" data-rho="{float(r.rho)!r}">{txt}</td>')
        lab = _labels(labels_of(st, "design", d))
        rows.append(f'<tr><th scope="row">d{d}: {_esc(lab)}</th>{"".join(cells)}</tr>')
    return f'<table id="{table_id}"><thead><tr><th>design point</th>{head}</tr></thead><tbody>{"".join(rows)}</tbody></table>'


def _points_html(q: pd.DataFrame, st: dict, verdict, pname: str) -> str:
    rows = []
    for r in q.itertuples():
        v = ""
        if verdict is not None:
            vv = verdict.points[
                (verdict.points.design_point == r.design_point) & (verdict.points.epistemic_point == r.epistemic_point)
            ].iloc[0]
            v = f'<td><span class="badge {_cls(vv.verdict)}">{_esc(vv.verdict)}</span> {_esc(vv.failing)}</td>'
        rows.append(
            f"<tr><td>{r.design_point}</td><td>{r.epistemic_point}</td>"
            f"<td style='text-align:left'>{_esc(_labels(labels_of(st, 'design', r.design_point)))}</td>"
            f"<td style='text-align:left'>{_esc(_labels(labels_of(st, 'epistemic', r.epistemic_point)))}</td>"
            f"<td>{r.n}</td><td>{r.n_failed}</td><td>{_fmt(r.estimate)}</td><td>[{_fmt(r.ci_low)}, {_fmt(r.ci_high)}]</td>"
            f"<td>{_fmt(r.bound)}</td>{v}</tr>"
        )
    vh = "<th>verdict</th>" if verdict is not None else ""
    return (
        f"<table id='point-quantiles'><thead><tr><th>d</th><th>e</th><th>design</th><th>epistemic</th><th>n</th><th>failed</th>"
        f"<th>{_esc(pname)}</th><th>95 % CI</th><th>tolerance bound</th>{vh}</tr></thead><tbody>{''.join(rows)}</tbody></table>"
    )


def _axes_html(st: dict) -> str:
    rows = []
    for a in st["design_axes"] + st["epistemic_axes"]:
        if a["kind"] == "interval":
            levels = f"[{_fmt(a['min'])}, {_fmt(a['max'])}]"
        elif a["kind"] == "values":
            levels = ", ".join(_label(x) for x in a["labels"])
        else:
            levels = "; ".join(
                f"{name}: " + ", ".join(f"{k} = {_label(v)}" for k, v in lev.items())
                for name, lev in zip(a["labels"], a["levels"])
            )
        rows.append(
            f"<tr><td style='text-align:left'>{_esc(a['role'])}</td><th scope='row'>{_esc(a['name'])}</th>"
            f"<td style='text-align:left'>{_esc(a['kind'])}</td><td style='text-align:left'><code>{_esc(', '.join(a['keys']))}</code></td>"
            f"<td style='text-align:left'>{_esc(levels)}</td></tr>"
        )
    return (
        "<table id='study-axes'><thead><tr><th>role</th><th>axis</th><th>kind</th><th>keys</th><th>levels</th></tr></thead>"
        f"<tbody>{''.join(rows)}</tbody></table>"
    )


def _calibration_html(post: pd.DataFrame, st: dict, pv: pd.DataFrame | None, figure: str) -> str:
    """The section "What past flights say": the calibration of a posterior file
    (:func:`reentry_mc.posterior.read_posterior`), each design point's posterior probability
    of PASS (``pv``: :func:`reentry_mc.stats.calibration.posterior_verdict`, None without
    limits), the parameters' posteriors, the weight of every epistemic point and the flown
    design point's p-box before and after (``figure``, an ``<img>``)."""
    m = post.attrs
    level = 100 * float(m["level"])
    E = len(st["epistemic_points"])
    flights = ", ".join(str(f["flight"]) for f in m.get("flights", []))
    cred = m.get("credible_set", [])
    head = (
        f"<p>{int(m['n_flights'])} past flight(s) ({_esc(flights)}) of design point d{int(m['design_point'])} "
        f"({_esc(m.get('design'))}), observed: {_esc(', '.join(m['quantities']))} at deployment, weigh the {E} epistemic "
        f"points (posterior file <code>{_esc(os.path.basename(str(m.get('path', ''))))}</code>; a kernel density likelihood "
        "per point with each flight's measurement uncertainty, the flights independent, the prior uniform over the points: "
        f"docs/flights.md). Effective number of points {float(m['effective_points']):.3g} of {E} (1 / sum w<sup>2</sup>); "
        f"the {level:g} % credible set holds {len(cred)} point(s) ({_esc(', '.join('e' + str(e) for e in cred))}).</p>"
    )
    warn = "".join(f'<p class="note">{_esc(w)}</p>' for w in m.get("warnings", []))
    verdict = ""
    if pv is not None:
        rows = "".join(
            f"<tr><th scope='row'>d{r.design_point}: {_esc(r.design)}</th>"
            f'<td><span class="badge {_cls(r.robust)}">{_esc(r.robust)}</span></td>'
            f"<td>{r.p_pass:.3f}</td><td>{r.p_fail:.3f}</td><td>{r.p_not_enough:.3f}</td></tr>"
            for r in pv.itertuples()
        )
        verdict = (
            "<table id='posterior-verdict'><thead><tr><th>design point</th><th>robust verdict</th>"
            "<th>posterior P(PASS)</th><th>P(FAIL)</th><th>P(NOT ENOUGH)</th></tr></thead><tbody>"
            + rows
            + "</tbody></table><p class='ci'>The posterior weight of the epistemic points where the design point passes "
            "every limit (the weights come from the flown design point; the same unknowns at every design point). The robust "
            "verdict stays the one over every point; the posterior says how much of what the flights leave possible it "
            "covers.</p>"
        )
    params = []
    for name, q in m.get("parameters", {}).items():
        if q["kind"] == "interval":
            lo, hi = q["credible_interval"]
            post_txt = f"mean {q['mean']:.4g}, sd {q['sd']:.3g}; {level:g} % credible interval {lo:.4g} to {hi:.4g}"
            prior_txt = f"uniform {q['min']:.4g} to {q['max']:.4g} (the study's points: mean {q['prior_mean']:.4g}, sd {q['prior_sd']:.3g})"
        else:
            post_txt = ", ".join(f"{_esc(k)} {v:.3f}" for k, v in q["probabilities"].items())
            prior_txt = ", ".join(f"{_esc(k)} {v:.3g}" for k, v in q["prior"].items())
        params.append(
            f"<tr><th scope='row'>{_esc(name)}</th><td style='text-align:left'>{post_txt}</td>"
            f"<td style='text-align:left'>{prior_txt}</td></tr>"
        )
    params_html = (
        "<table id='posterior-parameters'><thead><tr><th>epistemic parameter</th><th>posterior</th><th>prior</th></tr>"
        "</thead><tbody>" + "".join(params) + "</tbody></table>"
    )
    axes = [a["name"] for a in st["epistemic_axes"]]
    weights = "".join(
        f"<tr><th scope='row'>e{int(r['epistemic_point'])}</th>"
        + "".join(f"<td>{_esc(_label(r[a]))}</td>" for a in axes if a in r)
        + f"<td>{r['log_likelihood']:.2f}</td><td>{r['posterior']:.3f}</td>"
        f"<td>{'yes' if r['in_credible_set'] else ''}</td></tr>"
        for r in post.sort_values("epistemic_point").to_dict("records")
    )
    weights_html = (
        "<details><summary>The weight of every epistemic point</summary><div class='wide'><table id='posterior-weights'>"
        "<thead><tr><th>point</th>"
        + "".join(f"<th>{_esc(a)}</th>" for a in axes if a in post.columns)
        + f"<th>log-likelihood</th><th>posterior</th><th>in the {level:g} % set</th></tr></thead><tbody>"
        + weights
        + "</tbody></table></div></details>"
    )
    return head + warn + verdict + params_html + figure + weights_html


def build_study_report(
    results_path,
    out_html,
    *,
    limits=None,
    force: bool = False,
    n_boot: int = DEFAULT_BOOTSTRAP,
    posterior=None,
) -> dict:
    """Write the HTML report of a study's dataset.

    Parameters
    ----------
    results_path : path
        The study's dataset folder (:func:`reentry_mc.run_study`).
    out_html : path
        The HTML file to write.
    limits : path, mapping or Limits, optional
        A limits file: the page opens with the verdict table and the robust verdict of
        every design point, and every limited quantity gets its trade plot and p-box.
    force : bool
        Replace an existing ``out_html`` (never an input).
    n_boot : int
        Bootstrap resamples of the paired differences.
    posterior : path, optional
        A posterior file of this study (``reentry-mc calibrate``): adds the section "What
        past flights say" (each design point's posterior probability of PASS with limits,
        the epistemic parameters' posteriors, the flown design point's p-box before and
        after, every point's weight) and a line under the verdict.

    Returns
    -------
    dict
        ``html``, ``n_points``, ``shape`` (design points, epistemic points), ``n`` (samples
        per point), ``verdict`` (the study's: ROBUST PASS / FAIL / NOT ENOUGH SAMPLES, None
        without limits), ``verification`` (the :class:`~reentry_mc.stats.study.StudyVerdict`),
        ``quantiles`` (per view), ``differences``, ``figures``, ``posterior_verdict``
        (with ``posterior`` and limits, else None).
    """
    from . import __version__
    from .errors import ResultsFileError
    from .plots import study as sp
    from .results import Output, check_outputs, read_results, write_text
    from .stats.verdict import as_limits

    results_path = os.fspath(results_path)
    lim = None if limits is None else as_limits(limits)
    post = None
    if posterior is not None:
        from .posterior import read_posterior

        post = read_posterior(posterior)
    check_outputs(
        [Output(out_html, "out_html")],
        force=force,
        inputs=[results_path, None if lim is None else lim.source, None if posterior is None else os.fspath(posterior)],
    )
    df = read_results(results_path)
    meta = dict(df.attrs)
    if "study" not in meta:
        raise ResultsFileError(
            f"invalid study dataset {results_path!r}: no study in its metadata", path=results_path, reason="metadata"
        )
    st = meta["study"]
    D, E = len(st["design_points"]), len(st["epistemic_points"])
    cov = DEFAULT_COVERAGE if lim is None else lim.requirement.coverage
    conf = DEFAULT_CONFIDENCE if lim is None else lim.requirement.confidence
    verdict = None if lim is None else verify_study(df, lim)
    views = _views(lim)
    figures: dict[str, str] = {}
    quantiles = []
    for v in views:
        q = point_quantiles(df, v["quantity"], p=v["p"], coverage=cov, confidence=conf, upper=v["upper"])
        quantiles.append(q)
    head_q = quantiles[0]
    pname = _pname(views[0]["p"])
    figures["trade"] = _png(
        sp.trade(
            [(f"{v['label']}" + ("" if v["upper"] else " (lower)"), q, v["limit"]) for v, q in zip(views, quantiles)],
            st,
            label=_pname(cov) + " / " + _pname(1 - cov) if any(not v["upper"] for v in views) else _pname(cov),
        )
    )
    pbox_html = []
    for i, (v, _q) in enumerate(zip(views, quantiles)):
        boxes = {d: pbox(df, v["quantity"], design_point=d, upper=v["upper"]) for d in range(min(D, sp.MAX_PANELS))}
        key = f"pbox_{i}"
        figures[key] = _png(sp.pbox(boxes, st, title=v["label"], limit=v["limits"], coverage=cov, upper=v["upper"]))
        more = f" (the first {sp.MAX_PANELS} of {D} design points)" if D > sp.MAX_PANELS else ""
        pbox_html.append(
            _img(
                figures[key],
                f"P-box of {v['label']} at deployment{more}: the empirical "
                f"{'exceedance' if v['upper'] else 'CDF'} at every epistemic point (thin), their envelopes (thick), the limit",
            )
        )
    drivers = [epistemic_drivers(q, st) for q in quantiles]
    dfig = sp.drivers(head_q, st, title=views[0]["label"], label=pname)
    if dfig is not None:
        figures["drivers"] = _png(dfig)
    diff = design_differences(df, HEADLINE_QUANTITY, reference=0, p=cov, coverage=cov, confidence=conf, n_boot=n_boot)
    calibration_html, pv = "", None
    if post is not None:
        from .stats.calibration import posterior_pbox, posterior_verdict

        pv = None if verdict is None else posterior_verdict(verdict, post, st)
        flown = int(post.attrs["design_point"])
        v0 = views[0]
        box = posterior_pbox(df, post, v0["quantity"], design_point=flown, upper=v0["upper"])
        box.attrs["n"] = int(st["n"])
        figures["posterior_pbox"] = _png(
            sp.posterior_pbox(box, st, title=v0["label"], limit=v0["limits"], coverage=cov, upper=v0["upper"])
        )
        img = _img(
            figures["posterior_pbox"],
            f"{v0['label']} at deployment at the flown design point d{flown}: every epistemic point, the envelopes over "
            "all of them and over the credible set, the posterior-weighted distribution, the limit",
        )
        calibration_html = '<h2 id="calibration">What past flights say</h2>' + _calibration_html(post, st, pv, img)

    # ------------------------------------------------------------ HTML
    if verdict is not None and lim is not None:  # a verdict exists only with limits
        overall = verdict.verdict
        good = verdict.passing_designs
        pts = verdict.points

        def failing(d: int) -> str:
            f = pts[(pts.design_point == d) & (pts.verdict == "FAIL")]["failing"]
            return ", ".join(sorted({x for t in f for x in t.split(", ") if x}))

        fails = "".join(
            f"<li>d{r.design_point} ({_esc(r.design)}): <b>FAIL</b> at {r.n_fail} of {r.n_epistemic} epistemic points "
            f"({_esc(failing(r.design_point))}) &mdash; {_esc(r.where)}</li>"
            for r in verdict.designs.itertuples()
            if r.verdict == "FAIL"
        )
        verdict_html = (
            f'<p class="headline"><span class="badge big {_cls(overall)}" id="verdict-value">{_esc(overall)}</span> '
            f"{len(good)} of {D} design point(s) pass at every one of the {E} epistemic point(s) "
            f"({'d' + ', d'.join(map(str, good)) if good else 'none'}); each limit must hold for at least {100 * cov:.4g} % of the "
            f"cases, shown with {100 * conf:.4g} % confidence (limits file <code>{_esc(os.path.basename(lim.source or 'limits'))}</code>, "
            f"n = {st['n']} per point).</p>"
            + _matrix_html(st, verdict, head_q, pname)
            + (f'<ul class="ci" id="study-failures">{fails}</ul>' if fails else "")
            + "<p class='ci'>P: the point passes every limit (the verdict of <code>reentry-mc verify</code> on its run); F: it fails one "
            "(hover for which). A design point is ROBUST PASS when it passes at every epistemic point. Every point runs on the same "
            "samples (common random numbers).</p>"
        )
        if pv is not None and post is not None:
            verdict_html += (
                f'<p id="posterior-line">After {int(post.attrs["n_flights"])} past flight(s): posterior probability of PASS '
                + ", ".join(f"d{r.design_point} {r.p_pass:.2f}" for r in pv.itertuples())
                + ' (<a href="#calibration">what past flights say</a>).</p>'
            )
    else:
        overall = None
        verdict_html = (
            f'<p class="headline" id="verdict-value">{pname} of |r| at deployment at every point (deg/s; n = {st["n"]} per point, '
            "the same samples at every point). No limits file was given: <code>reentry-mc report STUDY -o study.html --limits "
            "limits.toml</code> opens with the PASS / FAIL table and each design point's robust verdict.</p>"
            + _matrix_html(st, None, head_q, pname)
        )
    ident = [
        ("study", st.get("name")),
        ("study file", st.get("source") or "(in memory)"),
        ("dataset", os.path.abspath(results_path)),
        ("written by", f"reentry-mc {meta.get('version', '?')}"),
        ("report by", f"reentry-mc {__version__}"),
        ("report date (UTC)", _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()),
        ("points", f"{D} design x {E} epistemic = {D * E}"),
        ("samples per point", st["n"]),
        ("seed (every point)", st["seed"]),
        ("model, scheme", f"{st.get('model')}, {st.get('scheme')}"),
        ("design grid", st.get("grid")),
        ("epistemic sampling", json.dumps(st.get("epistemic_sampling"))),
        ("vehicle file", st.get("vehicle_source") or "the built-in paper vehicle"),
        ("dispersions file", st.get("dispersions_source") or "the default dispersions"),
    ]
    ident_html = (
        "<table id='identity'><tbody>"
        + "".join(
            f"<tr><th scope='row'>{_esc(k)}</th><td style='text-align:left'>{_esc(v)}</td></tr>" for k, v in ident
        )
        + "</tbody></table>"
    )
    drivers_html = "".join(
        f"<h3>{_esc(_pname(v['p']))} of {_esc(v['label'])}</h3>" + _drivers_html(dr, st, f"drivers-{i}")
        for i, (v, dr) in enumerate(zip(views, drivers))
    )
    ref = _labels(labels_of(st, "design", 0))
    doc = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"/><title>reentry-mc study: {_esc(st.get("name"))}</title>
<style>{_CSS}</style></head><body>
<h1>Re-entry study: {_esc(st.get("name"))} &middot; {D} design x {E} epistemic points &middot; n {st["n"]} per point &middot; seed {st["seed"]}</h1>
<section id="verdict">
<h2>Verdict per design point, across what nobody knows</h2>
{verdict_html}
</section>
<h2 id="trade">Trade: each design axis</h2>
<p>For each limited quantity, the {_esc(_pname(cov))} (the empirical quantile x<sub>(&lceil;p n&rceil;)</sub>) and the one-sided
{100 * cov:.4g} / {100 * conf:.4g} tolerance bound of the verdict, against each design axis; the dot and its error bar are the
epistemic point where the quantile is worst, with its 95 % distribution-free interval; the bar spans the quantile over all
the epistemic points; the dashed line is the limit.</p>
{_img(figures["trade"], "Trade plots: quantile and tolerance bound against each design axis, with the limit")}
<h2 id="pbox">P-boxes: the family of distributions over the epistemic points</h2>
<p>At each design point, the empirical distribution of the quantity at every epistemic point (a failed sample counts beyond
every limit) and the lower and upper envelopes of that family: the true distribution lies between them as far as the
epistemic axes of this study reach. The dotted line is 1 - coverage: where an envelope crosses it lies the range of the
{_esc(_pname(cov))} over what nobody knows.</p>
{"".join(pbox_html)}
<h2 id="drivers">What drives the epistemic spread</h2>
<p>Spearman's rank correlation, over the epistemic points of each design point, of the quantile with each epistemic axis (an
alternative coded by its order in the study file: for two, the correlation with the choice); &ldquo;spread&rdquo; is the range
of the mean quantile over an axis's alternatives; &ldquo;within each alternative&rdquo; the correlation with an interval axis
inside each combination of the alternatives, averaged.</p>
{drivers_html}
{_img(figures["drivers"], "Quantile at each epistemic point against each interval axis") if "drivers" in figures else ""}
{calibration_html}
<h2 id="differences">Paired differences between design points</h2>
<p>The change of the {_esc(pname)} of |r| at deployment from design point 0 ({_esc(ref)}) to each other design point, at every
epistemic point, with its 95 % interval from a paired bootstrap over the sample index ({n_boot} resamples, each applied to both
points: they share their samples), and the change of the tolerance bound. docs/studies.md compares the width with that of two
independent runs.</p>
{_differences_html(diff, st, pname)}
<h2 id="points">Every point</h2>
{_points_html(head_q, st, verdict, pname)}
<h2 id="study">The study</h2>
{ident_html}
{_axes_html(st)}
<details><summary>Base vehicle configuration</summary><pre id="vehicle-config">{_esc(json.dumps(meta.get("vehicle"), indent=2, sort_keys=True))}</pre></details>
</body></html>
"""
    write_text(out_html, doc, option="out_html")
    return {
        "html": os.fspath(out_html),
        "n_points": D * E,
        "shape": (D, E),
        "n": int(st["n"]),
        "verdict": overall,
        "n_failed": int((~df["status"].eq("ok")).sum()),
        "verification": verdict,
        "quantiles": quantiles,
        "differences": diff,
        "figures": list(figures),
        "posterior_verdict": pv,
    }
