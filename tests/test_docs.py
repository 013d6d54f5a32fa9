"""The project stands alone and documents its model.

- no tracked file refers to a file outside the repository (the shared folder next to the
  project, the old design note);
- ``docs/model.md`` has its twelve numbered sections and an anchor for every equation of
  the paper (Eq. 1-11);
- every citation ``docs/model.md section N`` anywhere in the repository names a section
  that exists;
- every physics module of the core and of the package names its section in its header;
- every test that ``docs/model.md`` section 12 cites exists.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MODEL = ROOT / "docs" / "model.md"


def tracked_files() -> list[Path]:
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        pytest.skip("not a git checkout")
    return [ROOT / f for f in out.stdout.splitlines() if (ROOT / f).is_file()]


def text_of(p: Path) -> str | None:
    try:
        return p.read_text(encoding="utf-8")
    except (UnicodeDecodeError, OSError):
        return None


#: A reference to the shared folder next to the repository or to the old design note (the
#: pattern is assembled so that this file does not match it).
OUTSIDE = re.compile(
    "|".join(
        [
            re.escape(".." + "/shared"),
            re.escape("MODEL" + ".md"),
            re.escape("shared" + "/design"),
            re.escape("shared" + "/seed"),
        ]
    )
)


def test_nothing_refers_to_files_outside_the_repository():
    bad = []
    for p in tracked_files():
        t = text_of(p)
        if t is None:
            continue
        for n, line in enumerate(t.splitlines(), 1):
            if OUTSIDE.search(line):
                bad.append(f"{p.relative_to(ROOT)}:{n}: {line.strip()}")
    assert bad == [], "\n".join(bad)


def model_sections() -> dict[int, str]:
    text = MODEL.read_text(encoding="utf-8")
    return {int(m[1]): m[2] for m in re.finditer(r"^## (\d+)\. (.+)$", text, flags=re.M)}


def test_model_has_its_numbered_sections_and_an_anchor_for_every_equation():
    text = MODEL.read_text(encoding="utf-8")
    assert sorted(model_sections()) == list(range(1, 14))
    for n in range(1, 13):
        anchor = f'<a id="section-{n}"></a>\n## {n}. '
        assert anchor in text, f"section {n} has no anchor section-{n} just above its heading"
    for eq in range(1, 12):
        assert f'<a id="eq-{eq}"></a>' in text, f"Eq. {eq} has no anchor eq-{eq}"
    # each numbered equation appears with its number, in the order of the paper
    numbers = [m[1] for m in re.finditer(r"\((\d+)[abc]?\)\s*$", text, flags=re.M)]
    for eq in range(1, 12):
        assert str(eq) in numbers, f"Eq. ({eq}) is not written out"


_CITATION = re.compile(r"docs/model\.md,?\s+sections?\s+(\d+)((?:\s*(?:-|,|and)\s*\d+)*)")


def test_every_citation_of_a_model_section_exists():
    sections = set(model_sections())
    found = 0
    bad = []
    for p in tracked_files():
        t = text_of(p)
        if t is None:
            continue
        for m in _CITATION.finditer(t):
            nums = [int(m[1])] + [int(x) for x in re.findall(r"\d+", m[2])]
            found += 1
            for n in nums:
                if n not in sections:
                    bad.append(f"{p.relative_to(ROOT)}: {m[0]!r} cites section {n}")
    assert bad == [], "\n".join(bad)
    assert found > 30


PHYSICS_MODULES = [
    "crates/reentry_core/src/lib.rs",
    "crates/reentry_core/src/atmosphere.rs",
    "crates/reentry_core/src/geometry.rs",
    "crates/reentry_core/src/config.rs",
    "crates/reentry_core/src/tables.rs",
    "crates/reentry_core/src/constants.rs",
    "crates/reentry_core/src/vehicle.rs",
    "crates/reentry_core/src/trajectory.rs",
    "crates/reentry_core/src/rk4.rs",
    "crates/reentry_core/src/batch.rs",
    "crates/reentry_core/src/schema.rs",
    "crates/reentry_core/src/aero/mod.rs",
    "crates/reentry_core/src/aero/crossflow.rs",
    "crates/reentry_core/src/aero/static_coeffs.rs",
    "crates/reentry_core/src/aero/pitch_damping.rs",
    "crates/reentry_core/src/aero/yaw_moment.rs",
    "crates/reentry_core/src/aero/roll_moment.rs",
    "crates/reentry_core/src/aero/moments.rs",
    "crates/reentry_core/src/aero/stations.rs",
    "crates/reentry_core/src/dynamics/mod.rs",
    "crates/reentry_core/src/dynamics/attitude.rs",
    "crates/reentry_core/src/dynamics/timeline.rs",
    "crates/reentry_core/src/dynamics/observer.rs",
    "python/reentry_mc/aero.py",
    "python/reentry_mc/atmosphere.py",
    "python/reentry_mc/simulation.py",
    "python/reentry_mc/vehicle.py",
    "python/reentry_mc/vehicle_file.py",
    "python/reentry_mc/plots/paper.py",
    "benches/numpy_baseline.py",
]


@pytest.mark.parametrize("path", PHYSICS_MODULES)
def test_each_physics_module_header_names_its_model_section(path):
    text = (ROOT / path).read_text(encoding="utf-8")
    if path.endswith(".rs"):
        header = "\n".join(line for line in text.splitlines() if line.startswith("//!"))
    else:
        header = text.split('"""')[1]
    assert _CITATION.search(header), f"{path}: its module header does not cite a docs/model.md section"


def _defined_tests() -> set[str]:
    names = set()
    for p in list((ROOT / "crates").rglob("*.rs")) + list((ROOT / "tests").glob("*.py")):
        t = p.read_text(encoding="utf-8")
        names |= set(re.findall(r"\bfn (\w+)\s*\(", t)) | set(re.findall(r"^def (test_\w+)\(", t, flags=re.M))
    return names


def test_every_test_cited_by_the_model_exists():
    text = MODEL.read_text(encoding="utf-8")
    sec12 = text.split('<a id="section-12"></a>')[1]
    cited = set()
    for row in sec12.splitlines():
        if row.startswith("|") and row.count("|") >= 4:
            last = row.rsplit("|", 2)[-2]
            cited |= {
                n.split("::")[-1]
                for n in re.findall(r"`([\w:.]+)`", last)
                if re.match(r"(test_)?[a-z0-9_]+$", n.split("::")[-1])
            }
    cited = {c for c in cited if not c.endswith(".py") and not c.endswith(".rs") and "_" in c}
    assert len(cited) > 40
    missing = sorted(cited - _defined_tests())
    assert missing == [], f"docs/model.md section 12 cites tests that do not exist: {missing}"
    # and the Rust test files it names exist
    for f in set(re.findall(r"`((?:aero/|dynamics/)?\w+\.rs)`", sec12)):
        assert (ROOT / "crates" / "reentry_core" / "src" / f).exists(), f


def test_every_output_column_has_its_accuracy_in_convergence_md():
    """docs/convergence.md states every output column's accuracy at the default steps (measured,
    with the command): a column is named in a row of that table, by name or by a ``*_line_stretch*``
    pattern."""
    from fnmatch import fnmatch

    from reentry_mc.results import OUTPUT_COLUMNS, TEXT_COLUMNS

    text = (ROOT / "docs" / "convergence.md").read_text(encoding="utf-8")
    head = "## Each column's accuracy at the default steps"
    assert head in text
    section = text[text.index(head) :].split("\n## ", 1)[0]
    rows = [ln for ln in section.splitlines() if ln.startswith(("| `", "| **`"))]
    names = [n for ln in rows for n in re.findall(r"`([a-z_*]+)`", ln.split("|")[1])]
    missing = [c for c in OUTPUT_COLUMNS if c not in TEXT_COLUMNS and not any(fnmatch(c, n) for n in names)]
    assert not missing, missing
    assert "```bash" in section  # the command that measures it
