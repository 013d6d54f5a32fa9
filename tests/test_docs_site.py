"""The documentation site: its API reference covers the package's public names, and the
docstrings' cross-references are checked (docs/_ext/rst_roles.py; the strict build itself
runs in scripts/test.sh)."""

from __future__ import annotations

import importlib.util
import logging
import pathlib
import re

import pytest

import reentry_mc as rm

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _load_extension():
    spec = importlib.util.spec_from_file_location("rst_roles", ROOT / "docs" / "_ext" / "rst_roles.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_public_name_is_in_the_api_reference():
    api = (ROOT / "docs" / "api.md").read_text()
    documented = set(re.findall(r"^::: (reentry_mc[\w.]*)", api, flags=re.M))
    missing = []
    for name in rm.__all__:
        if name == "__version__":
            continue
        if name in rm._LAZY:
            mod, attr = rm._LAZY[name]
            path = ".".join(p for p in ("reentry_mc", mod, attr) if p)
        else:
            path = f"reentry_mc.{name}"
        if path not in documented:
            missing.append(f"{name} ({path})")
    assert not missing, f"rm.__all__ names missing from docs/api.md: {missing}"


def test_every_page_is_in_the_site_navigation():
    nav = (ROOT / "mkdocs.yml").read_text()
    pages = sorted(p.name for p in (ROOT / "docs").glob("*.md"))
    assert [p for p in pages if f" {p}" not in nav] == []


def test_a_broken_docstring_reference_is_a_warning_and_a_good_one_is_not(tmp_path, caplog):
    griffe = pytest.importorskip("griffe")
    ext = _load_extension()
    pkg = tmp_path / "reentry_mc"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("\"\"\"A package.\"\"\"\n_LAZY = {'run': ('runs', 'run')}\n")
    (pkg / "runs.py").write_text(
        '"""Runs."""\n\n\n'
        "def run():\n"
        '    """Run; see :func:`helper`, :func:`~reentry_mc.runs.helper`, :func:`reentry_mc.run`\n'
        '    and :func:`numpy.sum`."""\n\n\n'
        "def helper():\n"
        '    """Help; not :func:`nowhere` nor :mod:`reentry_mc.gone`."""\n'
    )
    ext._lazy.cache_clear()
    import sys

    sys.path.insert(0, str(tmp_path))
    saved = (
        sys.modules.pop("reentry_mc"),
        {k: sys.modules.pop(k) for k in list(sys.modules) if k.startswith("reentry_mc.")},
    )
    try:
        with caplog.at_level(logging.WARNING):
            loaded = griffe.load(
                "reentry_mc", search_paths=[str(tmp_path)], extensions=griffe.load_extensions(ext.RstRoles)
            )
    finally:
        sys.path.remove(str(tmp_path))
        for k in [k for k in sys.modules if k == "reentry_mc" or k.startswith("reentry_mc.")]:
            del sys.modules[k]
        sys.modules["reentry_mc"] = saved[0]
        sys.modules.update(saved[1])
        ext._lazy.cache_clear()
    warned = [r.getMessage() for r in caplog.records]
    assert len(warned) == 2, warned
    assert "nowhere" in warned[0] and "reentry_mc.gone" in warned[1]
    text = loaded["runs"]["run"].docstring.value
    assert "`helper`" in text and ":func:" not in text and "`numpy.sum`" in text


def test_the_file_formats_page_is_what_the_code_says():
    spec = importlib.util.spec_from_file_location(
        "make_file_formats_doc", ROOT / "scripts" / "make_file_formats_doc.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    text = (ROOT / "docs" / "file_formats.md").read_text(encoding="utf-8")
    assert module.render(text) == text, (
        "docs/file_formats.md is out of date: run python scripts/make_file_formats_doc.py"
    )


def test_every_results_column_has_a_meaning():
    from reentry_mc import results

    assert list(results.OUTPUT_COLUMN_DOCS) == list(results.OUTPUT_COLUMNS)
    assert list(results.PARACHUTE_COLUMN_DOCS) == list(results.PARACHUTE_COLUMNS)
    assert all(results.OUTPUT_COLUMN_DOCS.values()) and all(results.PARACHUTE_COLUMN_DOCS.values())
