"""The house rules of the architecture issue, kept: no import circle in the package or the
benchmarks, one concept per module (a long module is a prompt to look, not a failure),
argparse only in the CLI package."""

from __future__ import annotations

import ast
import sys
import warnings
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "smcvel_pin"
MODULES = sorted(PACKAGE.rglob("*.py"))
TREES = ("smcvel_pin", "benchmarks")
#: Past this, a module is reported: does it still hold one concept?
LONG_MODULE = 600


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for tree in TREES for p in sorted((ROOT / tree).rglob("*.py"))}


def _type_checking_only(tree: ast.AST) -> set[int]:
    """ids of the import nodes under ``if TYPE_CHECKING:`` (never run: no import)."""
    skipped: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skipped |= {id(n) for stmt in node.body for n in ast.walk(stmt)}
    return skipped


def _imports(name: str, path: Path, known: dict[str, Path]) -> Iterator[str]:
    """The project modules ``name`` imports, at module level or inside functions, each
    resolved to a module (``from . import x``: the submodule x where there is one)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skipped = _type_checking_only(tree)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join([*base, node.module] if node.module else base)
            else:
                module = node.module or ""
            targets = [f"{module}.{a.name}" for a in node.names] + [module]
        else:
            continue
        for target in targets:
            if target in known:  # a submodule named in the import, else its module
                yield target
                if isinstance(node, ast.ImportFrom):
                    break


def import_graph() -> dict[str, set[str]]:
    known = _modules()
    return {n: set(_imports(n, p, known)) - {n} for n, p in known.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10 * len(graph)))

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def test_the_import_graph_is_read() -> None:
    graph = import_graph()
    assert len(graph) > 80
    assert "smcvel_pin.sim.plant" in graph["smcvel_pin.sim.loop"]  # from .plant import ...
    assert "smcvel_pin.studies.schema" in graph["smcvel_pin.studies.spec"]  # from . import x
    lazy = graph["smcvel_pin.studies.controllers"]  # an import inside a function
    assert "smcvel_pin.studies.baselines" in lazy
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_circle() -> None:
    """No circle of imports, at module level or inside functions, in the package or the
    benchmarks: each circle is listed (its modules, and one import of each)."""
    graph = import_graph()
    found = cycles(graph)
    lines = []
    for component in found:
        inside = set(component)
        edges = [f"{a} -> {b}" for a in component for b in sorted(graph[a] & inside)]
        lines.append(f"{' <-> '.join(component)} ({'; '.join(edges)})")
    assert not found, "import circles:\n" + "\n".join(lines)


def test_long_modules_are_reported() -> None:
    """One concept per module: a module past about 600 lines is a prompt to look (is it
    still one idea?), reported here, never a failure."""
    long = {
        str(p.relative_to(ROOT)): n
        for tree in TREES
        for p in sorted((ROOT / tree).rglob("*.py"))
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > LONG_MODULE
    }
    for path, n in long.items():
        message = f"{path} has {n} lines (> {LONG_MODULE}): one concept still?"
        print(message)
        warnings.warn(message, stacklevel=1)
    assert len(MODULES) > 50


def test_argparse_only_in_the_cli() -> None:
    users = []
    for path in MODULES:
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            if any(n.split(".")[0] == "argparse" for n in names):
                users.append(path.relative_to(PACKAGE))
    assert users and all(p.parts[0] == "cli" for p in users), users
