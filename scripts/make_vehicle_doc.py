"""Regenerate the reference tables of docs/vehicle_file.md from the schema the code defines.

    python scripts/make_vehicle_doc.py           # rewrite the generated blocks of docs/vehicle_file.md
    python scripts/make_vehicle_doc.py --check   # exit 1 (and say which block) if the page is out of date

The schema is ``reentry_core::schema`` (exported as ``reentry_mc._core.vehicle_schema()``):
the keys, their types, defaults and meanings come from the vehicle file's serde types (their
doc comments), the units and allowed ranges from ``limits.rs`` (the ranges the validation
checks). The page's prose is written by hand; each generated block sits between
``<!-- BEGIN GENERATED name -->`` and ``<!-- END GENERATED name -->`` and is replaced whole.
``tests/test_vehicle_file.py`` fails when the committed page differs from what this script
writes, so a key added to (or removed from) the code without the page, or the reverse,
fails the test suite.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "vehicle_file.md"
BLOCKS = ("keys", "segments", "table_keys", "builtin_tables")
_BLOCK = re.compile(r"(<!-- BEGIN GENERATED (?P<name>\w+) -->\n)(?P<body>.*?)(<!-- END GENERATED (?P=name) -->)", re.S)


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _value(v) -> str:
    return f"`{json.dumps(v)}`" if isinstance(v, str) else f"`{v}`"


def _presence(k: dict) -> str:
    if k["required"]:
        return "required"
    if k.get("default") is not None:
        return f"default {_value(k['default'])}"
    return f"optional: omitted = {k['when_omitted']}" if k.get("when_omitted") else "optional"


def render(schema: dict) -> dict[str, str]:
    """The generated blocks of the page, by name."""
    out: dict[str, str] = {}
    lines: list[str] = []
    for sec in schema["sections"]:
        keys = [k for k in schema["keys"] if k["section"] == sec["name"]]
        title = f"`[{sec['name']}]`" if sec["name"] else "Top level (before the first section)"
        lines += [f"### {title}", ""]
        if sec["name"]:
            lines += [_cell(sec["doc"][0].upper() + sec["doc"][1:]), ""]
        lines += ["| key | type | unit | presence | allowed | meaning |", "|---|---|---|---|---|---|"]
        for k in keys:
            short = k["key"].split(".", 1)[-1] if sec["name"] else k["key"]
            lines.append(
                f"| `{short}` | {k['kind']} | {_cell(k['unit'])} | {_cell(_presence(k))} | {_cell(k['allowed'])} | {_cell(k['doc'])} |"
            )
        lines.append("")
    out["keys"] = "\n".join(lines)

    lines = ["| kind | keys | allowed | meaning |", "|---|---|---|---|"]
    for sk in schema["segment_kinds"]:
        keys = ", ".join(
            f"`{k['key'].rsplit('.', 1)[-1]}` ({_cell(k['unit'])}: {_cell(k['doc'].rstrip('.'))})" for k in sk["keys"]
        )
        allowed = "; ".join(f"`{k['key'].rsplit('.', 1)[-1]}`: {_cell(k['allowed'])}" for k in sk["keys"])
        lines.append(f"| `{sk['kind']}` | {keys} | {allowed} | {_cell(sk['doc'])} |")
    out["segments"] = "\n".join(lines) + "\n"

    builtins: dict[str, list[str]] = {}
    for b in schema["builtin_tables"]:
        builtins.setdefault(b["key"], []).append(f"`{b['name']}`")
    lines = [
        "| key | x (unit; a file column such as) | y (a file column such as) | built-in tables |",
        "|---|---|---|---|",
    ]
    for t in schema["table_keys"]:
        unit = "no unit" if t["x_unit"] == "-" else t["x_unit"]
        periodic = "; periodic over 360 deg" if t["periodic"] else ""
        lines.append(
            f"| `{t['key'].split('.', 1)[1]}` | {_cell(t['x'])} ({unit}{periodic}; `{t['x_column']}`) | "
            f"{_cell(t['y'])} (`{t['y_column']}`) | {', '.join(builtins.get(t['key'], []))} |"
        )
    out["table_keys"] = "\n".join(lines) + "\n"

    lines = ["| name | for | data file (columns) | points | x range | what it holds |", "|---|---|---|---|---|---|"]
    for b in schema["builtin_tables"]:
        lo, hi = b["x_range"]
        lines.append(
            f"| `{b['name']}` | `{b['key'].split('.', 1)[1]}` | `{b['file']}` ({b['x_column']}, {b['y_column']}) | {b['points']} | "
            f"{lo:g} - {hi:g} | {_cell(b['holds'])} |"
        )
    out["builtin_tables"] = "\n".join(lines) + "\n"
    return out


def update(text: str, blocks: dict[str, str]) -> str:
    """``text`` with each generated block replaced; ValueError if a block is missing."""
    found = {m["name"] for m in _BLOCK.finditer(text)}
    missing = [b for b in blocks if b not in found]
    if missing:
        raise ValueError(
            f"docs/vehicle_file.md has no generated block {missing[0]!r} (<!-- BEGIN GENERATED {missing[0]} --> ... <!-- END GENERATED {missing[0]} -->)"
        )
    return _BLOCK.sub(lambda m: m.group(1) + blocks.get(m["name"], m["body"]) + m.group(4), text)


def current_blocks(text: str) -> dict[str, str]:
    """The generated blocks as the page holds them."""
    return {m["name"]: m["body"] for m in _BLOCK.finditer(text)}


def expected_page(text: str | None = None) -> str:
    """The page as this script would write it (from the committed page's prose)."""
    from reentry_mc import _core

    text = DOC.read_text(encoding="utf-8") if text is None else text
    return update(text, render(_core.vehicle_schema()))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only check that the page is up to date (exit 1 if not)")
    a = ap.parse_args(argv)
    text = DOC.read_text(encoding="utf-8")
    new = expected_page(text)
    if a.check:
        stale = [b for b, body in current_blocks(new).items() if current_blocks(text).get(b) != body]
        if stale:
            print(
                f"docs/vehicle_file.md is out of date (blocks {', '.join(stale)}): run python scripts/make_vehicle_doc.py",
                file=sys.stderr,
            )
            return 1
        print("docs/vehicle_file.md is up to date")
        return 0
    if new != text:
        from reentry_mc.results import write_text

        write_text(DOC, new)
        print(f"wrote {DOC.relative_to(ROOT)}")
    else:
        print(f"{DOC.relative_to(ROOT)} is up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
