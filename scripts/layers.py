"""The project's module graph: import cycles, private names used across modules, largest files.

    python scripts/layers.py            # prints the report; exit 1 if a cycle or a private import exists

Rust: a module of ``crates/*/src`` depends on another when its non-test code names it in a
``use crate::...`` / ``use super::...`` path or a ``crate::a::b`` expression path (the
``#[cfg(test)]`` module at the end of a file is left out). Python: every ``import`` of the
package's own modules in ``python/reentry_mc``, at any depth (function-level imports
included). A private name is a ``_name`` imported from another module of the package
(the compiled ``_core`` is the package's one private module and may be imported).
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def _rust_modules(src: Path) -> dict[str, Path]:
    mods = {}
    for f in src.rglob("*.rs"):
        rel = f.relative_to(src).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "mod":
            parts = parts[:-1]
        if parts == ["lib"] or parts == ["main"]:
            parts = []
        mods["::".join(parts)] = f
    return mods


def _strip_tests(text: str) -> str:
    m = re.search(r"^\s*#\[cfg\(test\)\]", text, flags=re.M)
    return text if m is None else text[: m.start()]


def _resolve(path: list[str], mods: dict[str, Path]) -> str | None:
    for k in range(len(path), 0, -1):
        key = "::".join(path[:k])
        if key in mods:
            return key
    return None


def rust_graph(src: Path) -> dict[str, set[str]]:
    mods = _rust_modules(src)
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, f in mods.items():
        text = _strip_tests(f.read_text())
        here = name.split("::") if name else []
        is_dir_mod = f.name == "mod.rs" or f.name == "lib.rs"
        for m in re.finditer(r"\b(crate|super)((?:::\w+)+)|\buse\s+(crate|super)::\{([^}]*)\}", text):
            if m.group(1):
                root, tail = m.group(1), m.group(2).strip(":").split("::")
                heads = [tail]
            else:
                root = m.group(3)
                heads = [[p.strip() for p in item.split("::")] for item in m.group(4).split(",") if item.strip()]
            base = (
                []
                if root == "crate"
                else (here if is_dir_mod else here[:-1])[:-1]
                if root == "super" and is_dir_mod
                else here[:-1]
            )
            if root == "crate":
                base = []
            for tail in heads:
                target = _resolve(base + [t for t in tail if t and t != "self"], mods)
                if target is not None and target != name and target != "":
                    graph[name].add(target)
    return graph


def python_graph(pkg: Path) -> tuple[dict[str, set[str]], list[str]]:
    top = pkg.name
    mods = {}
    for f in pkg.rglob("*.py"):
        rel = f.relative_to(pkg).with_suffix("")
        parts = [top] + list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = f
    graph: dict[str, set[str]] = {m: set() for m in mods}
    private: list[str] = []
    for name, f in mods.items():
        tree = ast.parse(f.read_text())
        pkg_parts = name.split(".") if f.name == "__init__.py" else name.split(".")[:-1]
        for node in ast.walk(tree):
            targets: list[tuple[str, list[str]]] = []
            if isinstance(node, ast.Import):
                targets = [(a.name, []) for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = pkg_parts[: len(pkg_parts) - node.level + 1]
                    mod = ".".join(base + ([node.module] if node.module else []))
                else:
                    mod = node.module or ""
                targets = [(mod, [a.name for a in node.names])]
            for mod, names in targets:
                if not (mod == top or mod.startswith(top + ".")):
                    continue
                for n in names or [None]:
                    full = f"{mod}.{n}" if n else mod
                    target = full if full in mods else mod if mod in mods else None
                    if target is None:
                        continue
                    if target != name and not target.endswith("._core"):
                        graph[name].add(target)
                    if (
                        n
                        and n.startswith("_")
                        and not n.startswith("__")
                        and n != "_core"
                        and full not in mods
                        and target != name
                    ):
                        private.append(f"{name} imports {n} from {target}")
    return graph, sorted(set(private))


def largest(files: list[Path], k: int = 8) -> list[tuple[int, str]]:
    sized = [(len(f.read_text().splitlines()), str(f.relative_to(ROOT))) for f in files]
    return sorted(sized, reverse=True)[:k]


def report() -> tuple[list[list[str]], list[str]]:
    problems_cycles: list[list[str]] = []
    for crate in sorted((ROOT / "crates").iterdir()):
        src = crate / "src"
        if src.is_dir():
            for c in find_cycles(rust_graph(src)):
                problems_cycles.append([f"{crate.name}::{m}" if m else crate.name for m in c])
    graph, private = python_graph(ROOT / "python" / "reentry_mc")
    problems_cycles += find_cycles(graph)
    return problems_cycles, private


def main() -> int:
    cycles, private = report()
    print("import cycles:" if cycles else "import cycles: none")
    for c in cycles:
        print("  " + " <-> ".join(c))
    print("private names imported across modules:" if private else "private names imported across modules: none")
    for p in private:
        print("  " + p)
    files = list((ROOT / "crates").rglob("src/**/*.rs")) + list((ROOT / "python").rglob("*.py"))
    print("largest source files (lines):")
    for n, f in largest(files):
        print(f"  {n:5d}  {f}")
    return 1 if cycles or private else 0


if __name__ == "__main__":
    sys.exit(main())
