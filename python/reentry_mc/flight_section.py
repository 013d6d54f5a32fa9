"""The words and HTML of one flight against the prediction (docs/flights.md): the report's
section "Flight against prediction", the page of ``reentry-mc compare -o``, and the text
the command prints, all from the table of :func:`reentry_mc.stats.compare.compare`.
"""

from __future__ import annotations

import base64
import html
import io
import math
from typing import Any

import pandas as pd

__all__ = ["rows_text", "exits_text", "text", "section_html", "page_html", "figure_png", "MAX_EXITS_LISTED"]

#: Exits listed per quantity in the printed text (the HTML lists them all).
MAX_EXITS_LISTED = 8
#: The quantities' names in the tables.
LABELS = {
    "p_dps": "p (spin, signed)",
    "abs_p_dps": "|p|",
    "transverse_dps": "transverse sqrt(q^2+r^2)",
    "omega_dps": "total sqrt(p^2+q^2+r^2)",
    "altitude_m": "altitude (pressure)",
    "t_since_entry_s": "time from entry",
    "mach": "Mach (descent rate)",
}
_CSS = """body{font-family:system-ui,sans-serif;margin:1.5em;max-width:1200px;color:#222}
table{border-collapse:collapse;margin:.5em 0;font-size:13px}th,td{border:1px solid #bbb;padding:3px 7px;text-align:right}
th{background:#eee}td.l{text-align:left}.out{background:#fdd;font-weight:bold}.note{color:#555;font-size:13px}
.warn{background:#fff3cd;border:1px solid #e0c36c;padding:.4em .7em;font-size:13px}img{max-width:100%}"""


def _num(v: Any) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.0f}" if abs(float(v)) >= 1e4 else f"{v:.4g}"


def _inside(v) -> str:
    if v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return "yes" if bool(v) else "NO"


def rows_text(table: pd.DataFrame) -> list[dict[str, str]]:
    """The table's rows as the strings shown (the command's print and the HTML)."""
    lo, hi = table.attrs.get("band", (0.5, 99.5))
    out = []
    for _, r in table.iterrows():
        out.append(
            {
                "quantity": LABELS.get(r["quantity"], r["quantity"]),
                "unit": r["unit"],
                "flight": _num(r["flight"]),
                "percentile": "-" if not math.isfinite(r["percentile"]) else f"{r['percentile']:.1f}",
                f"in P{lo:g}-P{hi:g}": _inside(r["inside"]),
                f"P{lo:g}": _num(r["band_lo"]),
                "P50": _num(r["run_p50"]),
                f"P{hi:g}": _num(r["band_hi"]),
            }
        )
    return out


def _exit_line(e) -> str:
    alt = ""
    if "start_altitude_m" in e and math.isfinite(e.get("start_altitude_m", math.nan)):
        alt = f", {e['start_altitude_m'] / 1000:.1f}-{e['end_altitude_m'] / 1000:.1f} km"
    return (
        f"{e['start_to_deploy_s']:.1f} to {e['end_to_deploy_s']:.1f} s ({e['side']}, by up to "
        f"{e['peak_excess']:.3g} deg/s{alt})"
    )


def exits_text(table: pd.DataFrame, limit: int | None = MAX_EXITS_LISTED, intervals: bool = True) -> list[str]:
    """The flight's history against the band (or why there is none): a heading, a line per
    quantity and, with ``intervals``, a line per interval outside the band (at most ``limit``
    per quantity, None: all)."""
    at = table.attrs
    hist = at.get("histories") or {}
    if not hist.get("available"):
        return [f"history: {hist.get('hint')}"]
    lo, hi = at.get("band", (0.5, 99.5))
    summ, exits = at["history_summary"], at["exits"]
    k = hist.get("samples", 0)
    need = math.ceil(100.0 / min(lo, 100.0 - hi)) if min(lo, 100.0 - hi) > 0 else 0
    few = f"; below {need} histories its edges are the extreme kept samples" if k < need else ""
    lines = [f"history against the band P{lo:g}-P{hi:g} of the {k} kept histories (times to deployment, s{few}):"]
    for _, s in summ.iterrows():
        q = s["quantity"]
        mine = exits[exits["quantity"] == q]
        span = f"{s['judged_s']:.1f} s judged (from {s['judged_from_s']:.1f} s)"
        if not len(mine):
            lines.append(f"  {LABELS.get(q, q)}: inside the band over the {span}")
            continue
        shown = mine if limit is None else mine.head(limit)
        more = len(mine) - len(shown)
        lines.append(
            f"  {LABELS.get(q, q)}: outside for {s['outside_s']:.1f} of {span}, in {len(mine)} interval(s)"
            + (":" if intervals else "")
        )
        if not intervals:
            continue
        lines += [f"    {_exit_line(e)}" for _, e in shown.iterrows()]
        if more:
            lines.append(f"    and {more} more")
    return lines


def _heading(table: pd.DataFrame) -> list[str]:
    at = table.attrs
    lo, hi = at.get("band", (0.5, 99.5))
    lines = [
        f"flight {at['flight']} against {at['run']} ({at['n']} samples, {at['n_ok']} ok; vehicle {at.get('vehicle')!r}, "
        f"model {at.get('model')}, seed {at.get('seed')})",
        f"deployment at {at['deploy_time_s']:.4f} s on the flight's clock ({at['deploy_source']}); compared in the "
        f"frame-free rates; percentile among the {at['n_ok']} ok samples, band P{lo:g}-P{hi:g} (the central "
        f"{hi - lo:g} %)",
    ]
    if at.get("n_failed"):
        pw = at.get("percentile_with_failed") or {}
        span = ", ".join(f"{LABELS.get(q, q)} {a:.1f}-{b:.1f}" for q, (a, b) in pw.items())
        lines.append(f"{at['failed']}: {span}")
    return lines


def text(table: pd.DataFrame) -> str:
    """What ``reentry-mc compare`` prints: the heading, the table, its notes and the history's exits."""
    rows = pd.DataFrame(rows_text(table))
    with pd.option_context("display.width", 200, "display.max_columns", 20, "display.max_colwidth", 40):
        body = rows.to_string(index=False)
    notes = [
        f"  {LABELS.get(r['quantity'], r['quantity'])}: {r['note']}"
        for _, r in table.iterrows()
        if r["quantity"] in ("altitude_m", "t_since_entry_s", "mach")
    ]
    return "\n".join(_heading(table) + [body] + (["notes:"] + notes if notes else []) + exits_text(table)) + "\n"


def figure_png(fig) -> str:
    """A figure as base64 PNG (closed after)."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=100)
    finally:
        plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _esc(x: Any) -> str:
    return html.escape(str(x), quote=True)


def section_html(table: pd.DataFrame, png_b64: str) -> str:
    """The body of the report's section "Flight against prediction" (without its heading)."""
    at = table.attrs
    rows = rows_text(table)
    head = "".join(f"<th>{_esc(k)}</th>" for k in rows[0])
    body = []
    for r, (_, raw) in zip(rows, table.iterrows()):
        out = raw["inside"] is not pd.NA and raw["inside"] is not None and not bool(raw["inside"])
        cells = "".join(
            f"<td class='{'l' if k in ('quantity', 'unit') else ('out' if out and k.startswith('in ') else '')}'>{_esc(v)}</td>"
            for k, v in r.items()
        )
        body.append(
            f"<tr data-quantity='{_esc(raw['quantity'])}' data-flight='{float(raw['flight'])!r}' "
            f"data-percentile='{float(raw['percentile'])!r}' data-inside='{_esc(_inside(raw['inside']))}'>{cells}</tr>"
        )
    notes = "".join(
        f"<li>{_esc(LABELS.get(r['quantity'], r['quantity']))}: {_esc(r['note'])}</li>"
        for _, r in table.iterrows()
        if r["quantity"] in ("altitude_m", "t_since_entry_s", "mach")
    )
    warn = "".join(f"<p class='warn'>warning: {_esc(w)}</p>" for w in at.get("warnings", []))
    exits = at.get("exits")
    hist = at.get("histories") or {}
    if hist.get("available") and exits is not None and len(exits):
        cols = [
            c
            for c in (
                "quantity",
                "side",
                "start_to_deploy_s",
                "end_to_deploy_s",
                "duration_s",
                "peak_excess",
                "start_altitude_m",
                "end_altitude_m",
            )
            if c in exits.columns
        ]
        ex_rows = "".join(
            "<tr>"
            + "".join(
                f"<td class='{'l' if c in ('quantity', 'side') else ''}'>{_esc(_num(e[c]) if not isinstance(e[c], str) else LABELS.get(e[c], e[c]))}</td>"
                for c in cols
            )
            + "</tr>"
            for _, e in exits.iterrows()
        )
        ex_html = (
            f"<table id='flight-exits'><thead><tr>{''.join(f'<th>{_esc(c)}</th>' for c in cols)}</tr></thead>"
            f"<tbody>{ex_rows}</tbody></table>"
        )
    elif hist.get("available"):
        ex_html = "<p id='flight-exits-none'>The flight stays inside the band wherever it is judged.</p>"
    else:
        ex_html = ""
    history_lines = (
        "".join(f"<li>{_esc(line.strip())}</li>" for line in exits_text(table, intervals=False)[1:])
        if hist.get("available")
        else ""
    )
    hist_intro = _esc(exits_text(table)[0])
    return (
        f"<p>{_esc(' '.join(_heading(table)))}. The rates are compared as the spin p, |p|, the transverse rate "
        "sqrt(q^2 + r^2) and the total rate, which do not depend on the frame they are resolved in (the 7-state "
        "model's q, r are in a frame that does not roll with the body, a gyro's in body axes; docs/flights.md).</p>"
        f"{warn}<table id='flight-comparison'><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"
        + (f"<ul class='note'>{notes}</ul>" if notes else "")
        + f"<p class='note' id='flight-history-note'>{hist_intro}</p>"
        + (f"<ul class='note'>{history_lines}</ul>" if history_lines else "")
        + ex_html
        + f'<img src="data:image/png;base64,{png_b64}" alt="The flight\'s frame-free rates against the run\'s band, '
        'against the time to deployment"/>'
    )


def page_html(table: pd.DataFrame, png_b64: str) -> str:
    """A small self-contained HTML page of the comparison (``reentry-mc compare -o``)."""
    at = table.attrs
    return (
        "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'/>"
        f"<title>reentry-mc compare: {_esc(at['flight'])} against {_esc(at['run'])}</title><style>{_CSS}</style></head>"
        f"<body><h1>Flight against prediction: {_esc(at['flight'])}</h1><section id='flight'>"
        f"{section_html(table, png_b64)}</section></body></html>\n"
    )
