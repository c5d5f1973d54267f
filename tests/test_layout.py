"""The house rules of the architecture issue, kept: no module of the package over 500
lines, argparse only in the CLI package."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "smcvel_pin"
MODULES = sorted(PACKAGE.rglob("*.py"))


def test_no_module_over_500_lines() -> None:
    long = {
        str(p.relative_to(PACKAGE)): n
        for p in MODULES
        if (n := len(p.read_text().splitlines())) > 500
    }
    assert len(MODULES) > 50 and not long, long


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
