"""Run the commands that the documentation shows with their output, and check (or rewrite)
the output shown.

A page marks a block for it with a comment on the line before the fence:

    <!-- doctest: output -->
    ```console
    $ reentry-mc verify --required-n --coverage 0.99 --confidence 0.90
    required n: 230
    ...
    ```

- ``$ `` starts a command, ``> `` continues it (a here-document, a long line); the lines up
  to the next command are what it prints on standard output (standard error, where the
  progress bar and the dispersion summary go, is not compared). A line ``...`` stands for
  any number of lines the page leaves out. A command that ends with ``# exit code N``
  must exit with N, any other with 0.
- ``<!-- doctest: run -->`` before a ``bash`` or ``python`` block runs it without showing
  its output (a step that makes files).
- A block whose fence names a file (```` ```toml file=vehicle.toml ````) is written to that
  file at that point: the file the reader writes.
- ``<!-- doctest: skip REASON -->`` before a ``python`` block says why it does not run (it
  needs a cluster, it takes minutes); every other ``python`` block of a page must run
  (:func:`unmarked_python_blocks`).
- Lines between ``<!-- doctest: generated COMMAND -->`` and ``<!-- doctest: end -->`` are
  what COMMAND prints (markdown tables a script writes, shown as tables). ``generated
  slow`` marks a command that takes minutes: the check runs it only with ``--slow``.

The blocks of a page run in order, in one shell, in a fresh folder that holds links to the
repository's ``examples/`` and ``scripts/`` (so the commands run as from a clone, and
``cd`` carries over), with this Python's ``reentry-mc`` first on the PATH.

The printed output is compared line by line with runs of spaces taken as one (a table's
columns move when a number gains a digit) and each number allowed to differ from the
page's by one unit of its last printed digit when it has decimals (a statistic whose value
moved in its last bits still prints within it; an integer, a count or a sample index, must
be the same); any other difference, a missing or an extra line, fails.

    python scripts/doc_outputs.py                     # check every page with marked blocks (exit 1 on a difference)
    python scripts/doc_outputs.py docs/verification.md
    python scripts/doc_outputs.py --write docs/verification.md   # rewrite the shown outputs from the commands

``tests/test_docs_examples.py`` runs the check on every page.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: The pages searched for marked blocks.
PAGES = ("README.md", "docs/*.md")
#: Folders of the repository linked into a page's working folder.
LINKED = ("examples", "scripts")
#: The most a page may take to run, s.
PAGE_TIMEOUT_S = 1200

MARKER = re.compile(r"^<!--\s*doctest:\s*(output|run)\s*-->\s*$")
GENERATED = re.compile(r"^<!--\s*doctest:\s*generated(\s+slow)?\s+(.+?)\s*-->\s*$")
SKIP = re.compile(r"^<!--\s*doctest:\s*skip\s+\S.*-->\s*$")
END = re.compile(r"^<!--\s*doctest:\s*end\s*-->\s*$")
FENCE = re.compile(r"^```(\w*)(.*)$")
EXIT = re.compile(r"#\s*exit code (\d+)\s*$")
NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
SEP = "@@@ reentry-mc doc step {} @@@"


@dataclasses.dataclass
class Command:
    """One ``$`` command of an output block and what the page shows it printing."""

    text: str
    expected: list[str]
    exit_code: int
    #: The page's line numbers (0-based) of the shown output: from ``first`` to ``end``.
    first: int
    end: int
    slow: bool = False
    printed: list[str] | None = None
    rc: int | None = None


@dataclasses.dataclass
class Step:
    kind: str  # "command", "run", "file"
    body: str
    language: str = ""
    file: str | None = None
    command: Command | None = None


def unmarked_python_blocks(path: Path) -> list[int]:
    """The 1-based line numbers of the page's ``python`` blocks that neither run (``doctest:
    run``, a ``file=`` block) nor say why not (``doctest: skip REASON``)."""
    lines = path.read_text(encoding="utf-8").splitlines()
    found = []
    inside = False
    for i, line in enumerate(lines):
        if line.startswith("```"):
            if not inside and FENCE.match(line) and FENCE.match(line).group(1) == "python" and "file=" not in line:
                before = next((lines[k] for k in range(i - 1, -1, -1) if lines[k].strip()), "")
                m = MARKER.match(before)
                if not (SKIP.match(before) or (m and m.group(1) == "run")):
                    found.append(i + 1)
            inside = not inside
    return found


def parse(path: Path) -> list[Step]:
    """The page's steps in order."""
    lines = path.read_text(encoding="utf-8").splitlines()
    steps: list[Step] = []
    i = 0
    mark = None
    while i < len(lines):
        g = GENERATED.match(lines[i])
        if g:
            j = i + 1
            while j < len(lines) and not END.match(lines[j]):
                j += 1
            if j == len(lines):
                raise ValueError(f"{path}:{i + 1}: a generated block without its <!-- doctest: end -->")
            cmd = Command(g.group(2), lines[i + 1 : j], 0, i + 1, j, slow=bool(g.group(1)))
            steps.append(Step("command", cmd.text, command=cmd))
            i = j + 1
            continue
        m = MARKER.match(lines[i])
        if m:
            mark = m.group(1)
            i += 1
            continue
        f = FENCE.match(lines[i])
        if not f:
            if lines[i].strip():
                mark = None
            i += 1
            continue
        lang, rest = f.group(1), f.group(2)
        j = i + 1
        while j < len(lines) and not lines[j].startswith("```"):
            j += 1
        body = lines[i + 1 : j]
        attrs = dict(a.split("=", 1) for a in rest.split() if "=" in a)
        if "file" in attrs:
            steps.append(Step("file", "\n".join(body) + "\n", lang, attrs["file"]))
        elif mark == "run":
            steps.append(Step("run", "\n".join(body), lang))
        elif mark == "output":
            steps.extend(_commands(body, i + 1, path))
        mark = None
        i = j + 1
    return steps


def _commands(body: list[str], offset: int, path: Path) -> list[Step]:
    out: list[Step] = []
    k = 0
    if body and not body[0].startswith("$ "):
        raise ValueError(f"{path}:{offset + 1}: an output block starts with a '$ ' command line")
    while k < len(body):
        text = body[k][2:]
        k += 1
        while k < len(body) and body[k].startswith("> "):
            text += "\n" + body[k][2:]
            k += 1
        first = k
        while k < len(body) and not body[k].startswith("$ "):
            k += 1
        m = EXIT.search(text.splitlines()[0] if "\n" in text else text)
        cmd = Command(text, body[first:k], int(m.group(1)) if m else 0, offset + first, offset + k)
        out.append(Step("command", text, command=cmd))
    return out


def pages() -> list[Path]:
    """Every page with a marked block."""
    found = []
    for pattern in PAGES:
        for p in sorted(ROOT.glob(pattern)):
            if any(MARKER.match(x) or GENERATED.match(x) for x in p.read_text(encoding="utf-8").splitlines()):
                found.append(p)
    return found


def run(path: Path, workdir: Path | None = None, slow: bool = False) -> tuple[list[Step], str]:
    """Run the page's steps in ``workdir`` (a fresh temporary folder by default; the slow
    generated blocks only with ``slow``); returns the steps, their commands' ``printed`` and
    ``rc`` filled in (None for a block not run), and the standard error."""
    steps = [s for s in parse(path) if slow or s.command is None or not s.command.slow]
    own = workdir is None
    if own:
        workdir = Path(tempfile.mkdtemp(prefix="reentry-mc-doc-"))
    for name in LINKED:
        link = workdir / name
        if not link.exists():
            link.symlink_to(ROOT / name, target_is_directory=True)
    script = ["set -uo pipefail"]
    for n, s in enumerate(steps):
        script.append(f"echo '{SEP.format(n)}'")
        if s.kind == "file":
            script += [f"cat > {s.file} <<'REENTRY_MC_DOC_EOF'", s.body.rstrip("\n"), "REENTRY_MC_DOC_EOF"]
        elif s.kind == "run" and s.language == "python":
            script += [f"\"{sys.executable}\" - <<'REENTRY_MC_DOC_EOF'", s.body, "REENTRY_MC_DOC_EOF"]
        else:
            script.append(s.body)
        script.append(f'echo "{SEP.format(n)} rc $?"')
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    env["MPLBACKEND"] = "Agg"
    p = subprocess.run(
        ["bash", "-c", "\n".join(script)],
        cwd=workdir,
        env=env,
        capture_output=True,
        text=True,
        timeout=PAGE_TIMEOUT_S,
    )
    text = p.stdout.replace(str(workdir) + os.sep, "").replace(str(workdir), ".")
    for n, s in enumerate(steps):
        start = SEP.format(n)
        a = text.find(start + "\n")
        b = text.find(start + " rc ", a)
        if a < 0 or b < 0:
            raise RuntimeError(f"{path}: step {n} did not run ({s.body[:60]!r}); stderr:\n{p.stderr[-3000:]}")
        rc = int(text[b + len(start) + 4 :].split("\n", 1)[0])
        if s.command is not None:
            s.command.printed = text[a + len(start) + 1 : b].splitlines()
            s.command.rc = rc
        elif rc != 0:
            raise RuntimeError(f"{path}: step {n} exited {rc} ({s.body[:60]!r}); stderr:\n{p.stderr[-3000:]}")
    return steps, p.stderr


def _numbers_match(e: str, g: str) -> bool:
    """An integer as shown (a count, a sample index); a decimal within one unit of its last digit."""
    if e == g:
        return True
    if "." not in e and "e" not in e.lower():
        return False
    try:
        ev, gv = float(e), float(g)
    except ValueError:
        return False
    mant, _, exp = e.lower().partition("e")
    decimals = len(mant.split(".", 1)[1]) if "." in mant else 0
    unit = 10.0 ** (-decimals + (int(exp) if exp else 0))
    return abs(ev - gv) <= unit * (1 + 1e-9)


def line_matches(expected: str, got: str) -> bool:
    """``got`` is ``expected`` but for runs of spaces and numbers within one unit of the
    expected number's last digit."""
    e, g = " ".join(expected.split()), " ".join(got.split())
    en, gn = NUMBER.findall(e), NUMBER.findall(g)
    if NUMBER.split(e) != NUMBER.split(g) or len(en) != len(gn):
        return False
    return all(_numbers_match(a, b) for a, b in zip(en, gn))


def align(expected: list[str], got: list[str]) -> list[int | tuple[int, int]] | None:
    """For each expected line, the printed line it matches (or, for ``...``, the range it
    stands for); None when the output does not match."""

    @functools.cache
    def go(i: int, j: int):
        if i == len(expected):
            return () if j == len(got) else None
        if expected[i].strip() == "...":
            for k in range(j, len(got) + 1):
                rest = go(i + 1, k)
                if rest is not None:
                    return ((j, k),) + rest
            return None
        if j < len(got) and line_matches(expected[i], got[j]):
            rest = go(i + 1, j + 1)
            if rest is not None:
                return (j,) + rest
        return None

    out = go(0, 0)
    return None if out is None else list(out)


def problems(steps: list[Step]) -> list[str]:
    """What differs between the page and the commands, one message per command."""
    found = []
    for s in steps:
        c = s.command
        if c is None or c.rc is None:
            continue
        first = c.text.splitlines()[0]
        if c.rc != c.exit_code:
            found.append(f"line {c.first + 1}: `{first}` exited {c.rc}, the page says {c.exit_code}")
        if align([x.rstrip() for x in c.expected], [x.rstrip() for x in c.printed or []]) is None:
            shown = "\n".join(c.expected)
            printed = "\n".join(c.printed or [])
            found.append(f"line {c.first + 1}: `{first}` printed\n{printed}\n--- the page shows\n{shown}")
    return found


def rewrite(path: Path, steps: list[Step]) -> int:
    """Put what the commands printed into the page (a ``...`` line is kept where it still
    fits); returns the number of blocks changed."""
    lines = path.read_text(encoding="utf-8").splitlines()
    changed = 0
    for s in reversed(steps):
        c = s.command
        if c is None or c.printed is None:
            continue
        got = [x.rstrip() for x in c.printed]
        way = align([x.rstrip() for x in c.expected], got)
        if way is not None:
            new = []
            for e, w in zip(c.expected, way):
                new.append(e if isinstance(w, tuple) else got[w])
        else:
            new = got
        if new != lines[c.first : c.end]:
            lines[c.first : c.end] = new
            changed += 1
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return changed


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("pages", nargs="*", help="pages to check (default: every page with a marked block)")
    ap.add_argument("--write", action="store_true", help="rewrite the shown outputs from what the commands print")
    ap.add_argument("--slow", action="store_true", help="also the generated blocks marked slow (minutes)")
    a = ap.parse_args(argv)
    todo = [Path(p).resolve() for p in a.pages] or pages()
    bad = 0
    for page in todo:
        steps, _ = run(page, slow=a.slow)
        if a.write:
            print(f"{page.relative_to(ROOT)}: {rewrite(page, steps)} block(s) rewritten")
            continue
        found = problems(steps)
        bad += len(found)
        print(f"{page.relative_to(ROOT)}: " + ("current" if not found else f"{len(found)} difference(s)"))
        for f in found:
            print("  " + f.replace("\n", "\n    "))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
