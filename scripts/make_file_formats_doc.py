"""Regenerate the column tables of docs/file_formats.md from the code's own lists.

    python scripts/make_file_formats_doc.py           # rewrite the generated blocks of docs/file_formats.md
    python scripts/make_file_formats_doc.py --check   # exit 1 (and say which block) if the page is out of date

The columns, their units and meanings come from ``reentry_mc.results`` (``INPUT_COLUMNS``,
``OUTPUT_COLUMNS`` and ``OUTPUT_COLUMN_DOCS``, ``PARACHUTE_COLUMNS`` and ``PARACHUTE_COLUMN_DOCS``,
``HISTORY_COLUMNS``)
and the core's dispersion parameters (``reentry_mc._core.parameters()``: unit, allowed range,
meaning). The page's prose is written by hand; each generated block sits between
``<!-- BEGIN GENERATED name -->`` and ``<!-- END GENERATED name -->`` and is replaced whole.
``tests/test_docs_site.py`` fails when the committed page differs from what this script writes.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "file_formats.md"
_BLOCK = re.compile(r"(<!-- BEGIN GENERATED (?P<name>\w+) -->\n)(?P<body>.*?)(<!-- END GENERATED (?P=name) -->)", re.S)


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _inputs(requires) -> str:
    from reentry_mc import _core

    rows = ["| column | unit | allowed range | what |", "|---|---|---|---|"]
    for p in _core.parameters():
        if p.get("requires") == requires:
            rows.append(f"| `{p['name']}` | {p['unit']} | [{p['low']:g}, {p['high']:g}] | {_cell(p['doc'])} |")
    return "\n".join(rows) + "\n"


def _outputs() -> str:
    from reentry_mc.results import OUTPUT_COLUMN_DOCS, OUTPUT_COLUMNS

    rows = ["| column | unit | what |", "|---|---|---|"]
    for name, unit in OUTPUT_COLUMNS.items():
        unit = "text" if name in ("status", "status_detail") else unit
        rows.append(f"| `{name}` | {unit} | {_cell(OUTPUT_COLUMN_DOCS[name])} |")
    return "\n".join(rows) + "\n"


def _parachute() -> str:
    from reentry_mc.results import PARACHUTE_COLUMN_DOCS, PARACHUTE_COLUMNS

    rows = ["| column | unit | what |", "|---|---|---|"]
    for name, unit in PARACHUTE_COLUMNS.items():
        rows.append(f"| `{name}` | {unit} | {_cell(PARACHUTE_COLUMN_DOCS[name])} |")
    return "\n".join(rows) + "\n"


def _history() -> str:
    from reentry_mc.results import HISTORY_COLUMNS

    return "| column | unit |\n|---|---|\n" + "".join(f"| `{k}` | {u} |\n" for k, u in HISTORY_COLUMNS.items())


BLOCKS = {
    "input_columns": lambda: _inputs(None),
    "parachute_input_columns": lambda: _inputs("parachute"),
    "output_columns": _outputs,
    "parachute_columns": _parachute,
    "history_columns": _history,
}


def render(text: str) -> str:
    """The page with every generated block replaced by what the code says."""
    found = set()

    def sub(m: re.Match) -> str:
        found.add(m.group("name"))
        return m.group(1) + BLOCKS[m.group("name")]() + m.group(4)

    out = _BLOCK.sub(sub, text)
    missing = set(BLOCKS) - found
    if missing:
        raise SystemExit(f"{DOC}: no generated block {sorted(missing)}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if the page is out of date")
    a = ap.parse_args(argv)
    text = DOC.read_text(encoding="utf-8")
    new = render(text)
    if a.check:
        if new != text:
            print(
                f"{DOC.relative_to(ROOT)} is out of date: run python scripts/make_file_formats_doc.py", file=sys.stderr
            )
            return 1
        return 0
    if new != text:
        DOC.write_text(new, encoding="utf-8")
        print(f"wrote {DOC.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
