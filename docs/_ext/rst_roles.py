"""A griffe extension for the documentation site: the package's docstrings cross-reference
with Sphinx roles (``:func:`~reentry_mc.results.read_results```, ``:class:`Vehicle```); this
extension resolves each one against the package as griffe loaded it and renders it as code.
A role whose target does not exist in the package is a broken reference: it is logged as a
warning, which ``mkdocs build --strict`` turns into a failed build.

Names resolve as Sphinx would: as given, then relative to the object's class and module
and their parents, then from the package's top level. Targets outside the package (NumPy,
SciPy, pandas, pyarrow, Dask, SALib, matplotlib, the standard library) are not checked.
"""

from __future__ import annotations

import functools
import logging
import re

import griffe

_log = logging.getLogger("mkdocs.plugins.reentry_mc.rst_roles")
_ROLE = re.compile(r":(?:func|mod|class|meth|data|attr|exc|obj):`(~?)([^`]+)`")
_PACKAGE = "reentry_mc"
_EXTERNAL = (
    "numpy",
    "np.",
    "scipy",
    "pandas",
    "pd.",
    "pyarrow",
    "dask",
    "SALib",
    "matplotlib",
    "concurrent",
    "os.",
    "json",
    "math",
    "signal",
    "threading",
    "typing",
    "collections",
    "dataclasses",
    "tomllib",
    "copy.",
)


@functools.cache
def _lazy() -> dict[str, str]:
    """The package's top-level names that resolve on first use (``reentry_mc._LAZY``: name ->
    module and attribute), as the paths where griffe finds them."""
    import importlib

    lazy = importlib.import_module(_PACKAGE)._LAZY
    return {name: ".".join(p for p in (_PACKAGE, mod, attr) if p) for name, (mod, attr) in lazy.items()}


def _exists(package: griffe.Module, path: str) -> bool:
    if path == _PACKAGE:
        return True
    if not path.startswith(_PACKAGE + "."):
        return False
    if _members(package, path):
        return True
    # rm.X, a name the package resolves on first use (which may shadow a module of that name)
    first, _, rest = path[len(_PACKAGE) + 1 :].partition(".")
    lazy = _lazy()
    return first in lazy and _members(package, lazy[first] + ("." + rest if rest else ""))


def _members(package: griffe.Module, path: str) -> bool:
    """Whether griffe finds ``path`` (``reentry_mc.a.b``) member by member from the package."""
    obj: griffe.Object | griffe.Alias = package
    for part in path[len(_PACKAGE) + 1 :].split("."):
        try:
            obj = obj.members[part]
        except (KeyError, griffe.AliasResolutionError, griffe.CyclicAliasError):
            return False
    return True


def _candidates(obj: griffe.Object, name: str) -> list[str]:
    out = [name]
    scope: griffe.Object | None = obj if obj.is_class or obj.is_module else obj.parent
    while scope is not None:
        out.append(f"{scope.path}.{name}")
        scope = scope.parent
    out.append(f"{_PACKAGE}.{name}")
    return out


class RstRoles(griffe.Extension):
    """Check and render the Sphinx cross-reference roles of every docstring of the package."""

    def on_package(self, *, pkg: griffe.Module, **kwargs) -> None:  # griffe >= 1.14
        if pkg.name == _PACKAGE:
            self._walk(pkg, pkg)

    def _walk(self, package: griffe.Module, obj: griffe.Object) -> None:
        if obj.docstring is not None:
            obj.docstring.value = _ROLE.sub(lambda m: self._render(package, obj, m), obj.docstring.value)
        for member in obj.members.values():
            if not member.is_alias:
                self._walk(package, member)

    def _render(self, package: griffe.Module, obj: griffe.Object, m: re.Match) -> str:
        short, name = m.group(1) == "~", m.group(2).strip()
        shown = name.rsplit(".", 1)[-1] if short else name
        if not name.startswith(_EXTERNAL) and not any(_exists(package, c) for c in _candidates(obj, name)):
            _log.warning("%s: the docstring's reference %r names nothing in the package", obj.path, m.group(0))
        return f"`{shown}`"
