"""The modules of smcvel_pin.sim import one another without a circle, function-level
imports counted: the loops, the run record and the batch form layers (as loop.py,
native.py and hybrid.py did not: native imported loop, loop imported native inside
simulate)."""

from __future__ import annotations

import ast
from pathlib import Path

import smcvel_pin.sim

SIM = Path(smcvel_pin.sim.__file__).parent
#: The one circle left, log.py's SimulationLog.load importing log_files.py, which imports
#: log.py (issue 23: log saving and loading in one place), not counted here.
NOT_COUNTED = {("log", "log_files")}


def _imports(path: Path) -> set[str]:
    """The smcvel_pin.sim modules that ``path`` imports (relative imports of the package)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                out.add(node.module.split(".")[0])
            else:
                out.update(alias.name for alias in node.names)
    modules = {p.stem for p in SIM.glob("*.py")}
    return {m for m in out & modules if (path.stem, m) not in NOT_COUNTED}


def test_no_import_circle_in_sim() -> None:
    graph = {p.stem: _imports(p) for p in SIM.glob("*.py") if p.stem != "__init__"}
    assert {"loop", "native", "python_loop", "record", "batch"} <= set(graph)
    done: set[str] = set()

    def visit(module: str, path: tuple[str, ...]) -> None:
        assert module not in path, " -> ".join((*path, module))
        if module in done:
            return
        for other in sorted(graph.get(module, ())):
            visit(other, (*path, module))
        done.add(module)

    for module in sorted(graph):
        visit(module, ())
