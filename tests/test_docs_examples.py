"""The outputs the documentation shows are what the commands print (scripts/doc_outputs.py).

Every page with a marked block (``<!-- doctest: output -->`` before a ``console`` block,
``<!-- doctest: generated COMMAND -->`` around generated tables) is run in a fresh folder
and compared: text exactly (runs of spaces as one), numbers within one unit of their last
printed digit. The blocks marked ``slow`` run with ``python scripts/doc_outputs.py --slow``.
The first tests check the comparison itself.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from conftest import doc_outputs_module

ROOT = Path(__file__).resolve().parent.parent
doc_outputs = doc_outputs_module()


def test_a_number_may_move_in_its_last_digit_only():
    m = doc_outputs.line_matches
    assert m("P99  124.8  121.2 deg/s", "P99 124.9   121.2 deg/s")  # last digit, columns moved
    assert not m("P99  124.8  121.2 deg/s", "P99 125.0 121.2 deg/s")  # two units
    assert m("fraction 0.0127", "fraction 0.01278")  # a digit more, within 0.0001
    assert not m("(45 columns bit for bit)", "(56 columns bit for bit)")
    assert not m("20 outside", "21 outside")  # an integer is shown as it is
    assert not m("verdict: PASS (all 6 checks)", "verdict: PASS (all 7 checks) and more")
    assert not m("P99.73", "P99.74")  # a label is text
    assert m("q 1.6e-06 deg/s", "q 1.7e-06 deg/s") and not m("q 1.6e-06 deg/s", "q 1.9e-06 deg/s")


def test_lines_left_out_are_marked_and_nothing_else_may_differ():
    a = doc_outputs.align
    got = ["head", "row 1", "row 2", "row 3", "tail 7"]
    assert a(["head", "...", "tail 7"], got) == [0, (1, 4), 4]
    assert a(["head", "row 1", "row 2", "row 3", "tail 7"], got) is not None
    assert a(["head", "row 1", "tail 7"], got) is None  # lines missing without '...'
    assert a(["head", "...", "tail 7", "extra"], got) is None


def test_a_page_that_drifted_fails_and_can_be_rewritten(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(
        "Text.\n\n<!-- doctest: output -->\n```console\n$ echo 'n = 45'\nn = 44\n$ printf 'a\\nb\\nc\\n'\na\n...\n"
        "```\n\n<!-- doctest: generated printf 'x 1.25\\n' -->\nx 1.22\n<!-- doctest: end -->\n"
        "<!-- doctest: generated printf 'y 1.25\\n' -->\ny 1.24\n<!-- doctest: end -->\n",
        encoding="utf-8",
    )
    steps, _ = doc_outputs.run(page, tmp_path)
    found = doc_outputs.problems(steps)
    # an integer must be the same, a decimal within one unit of its last digit ('a' then '...' matches a, b, c)
    assert len(found) == 2 and "n = 44" in found[0] and "x 1.22" in found[1], found
    assert doc_outputs.rewrite(page, steps) == 3
    text = page.read_text(encoding="utf-8")
    assert "$ echo 'n = 45'\nn = 45\n" in text and "a\n...\n```" in text and "\nx 1.25\n<!--" in text
    assert "\ny 1.25\n<!--" in text
    steps, _ = doc_outputs.run(page, tmp_path)
    assert doc_outputs.problems(steps) == []


@pytest.mark.parametrize("page", doc_outputs.pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_the_page_shows_what_its_commands_print(page, doc_page_run):
    steps, _ = doc_page_run(page)
    found = doc_outputs.problems(steps)
    rel = page.relative_to(ROOT)
    assert found == [], f"{rel} (python scripts/doc_outputs.py --write {rel} rewrites it):\n" + "\n".join(found)


def test_every_python_block_of_the_docs_runs_or_says_why_not():
    pages = [doc_outputs.ROOT / "README.md", *sorted((doc_outputs.ROOT / "docs").glob("*.md"))]
    found = {str(p.relative_to(ROOT)): doc_outputs.unmarked_python_blocks(p) for p in pages}
    found = {k: v for k, v in found.items() if v}
    assert not found, f"python blocks without <!-- doctest: run --> or <!-- doctest: skip REASON -->: {found}"


def test_an_unmarked_python_block_is_found(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(
        "text\n\n```python\nprint(1)\n```\n\n<!-- doctest: run -->\n```python\nprint(2)\n```\n\n"
        "<!-- doctest: skip needs a cluster -->\n```python\nprint(3)\n```\n"
    )
    assert doc_outputs.unmarked_python_blocks(page) == [3]
