"""The import graph of embevo's packages, function-local imports included (read with `ast`).

Prints, for one package (default `experiment`), each module's imports of its siblings, any
cycle among them, and every import that runs up (into a package later in `LAYERS`):

    python benchmarks/import_graph.py [PACKAGE]

`tests/test_import_graph.py` fails on a cycle in `experiment/` or an experiment->analysis
import, with the same functions.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parent.parent / "src"
# The packages from the bottom up: a module may import from its own package and those before.
LAYERS = ("core", "sim", "experiment", "analysis", "hil", "cli")


def module_imports(path: Path, package: str) -> set[str]:
    """The `embevo.*` modules imported anywhere in the file at `path` (inside functions too);
    `from embevo.experiment import runner` counts as `embevo.experiment.runner`."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("embevo"))
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if not node.module.startswith("embevo"):
                continue
            found.add(node.module)
            for alias in node.names:
                candidate = f"{node.module}.{alias.name}"
                if _module_path(candidate) is not None:
                    found.add(candidate)
    return found


def _module_path(name: str) -> Path | None:
    base = SRC.joinpath(*name.split("."))
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def graph(package: str) -> dict[str, set[str]]:
    """Each module of `embevo.<package>` and the `embevo` modules it imports."""
    folder = SRC / "embevo" / package
    edges: dict[str, set[str]] = {}
    for path in sorted(folder.glob("*.py")):
        name = f"embevo.{package}.{path.stem}" if path.stem != "__init__" else f"embevo.{package}"
        edges[name] = module_imports(path, package) - {name}
    return edges


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected groups of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in edges.get(v, ()):
            if w not in edges:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                out.append(sorted(group))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def upward(edges: dict[str, set[str]], above: tuple[str, ...]) -> list[tuple[str, str]]:
    """Imports from these modules into the packages `above` (e.g. `embevo.analysis`)."""
    return sorted((a, b) for a, targets in edges.items() for b in targets if b.startswith(above))


def main(argv: list[str]) -> int:
    package = argv[1] if len(argv) > 1 else "experiment"
    edges = graph(package)
    prefix = f"embevo.{package}."
    for name, targets in sorted(edges.items()):
        siblings = sorted(t.removeprefix(prefix) for t in targets if t.startswith(prefix))
        lines = len((_module_path(name) or Path()).read_text().splitlines())
        print(f"{name.removeprefix(prefix):<16} {lines:>4} lines -> {', '.join(siblings) or '-'}")
    found = cycles(edges)
    print("cycles:", "; ".join(" <-> ".join(c) for c in found) if found else "none")
    later = LAYERS[LAYERS.index(package) + 1 :] if package in LAYERS else ()
    up = upward(edges, tuple(f"embevo.{name}" for name in later)) if later else []
    print("upward imports:", ", ".join(f"{a} -> {b}" for a, b in up) if up else "none")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
