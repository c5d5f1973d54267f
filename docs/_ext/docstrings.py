"""Docstrings as the code writes them, read as reST: ``|s|`` is an absolute value.

The docstrings write absolute values and norms as ``|s|`` and ``‖f‖``; reST reads
``|s|`` as a substitution reference. This ``autodoc-process-docstring`` hook escapes
every ``|`` outside inline literals (````...````), so the page shows what the source says.
"""

from __future__ import annotations

import re
from typing import Any

from sphinx.application import Sphinx

_LITERAL = re.compile(r"(``.+?``)")


def escape_bars(line: str) -> str:
    """``|x|`` -> ``\\|x\\|`` outside double-backtick literals."""
    parts = _LITERAL.split(line)
    return "".join(p if i % 2 else p.replace("|", r"\|") for i, p in enumerate(parts))


def _process(app: Sphinx, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    lines[:] = [escape_bars(line) for line in lines]


def setup(app: Sphinx) -> dict[str, object]:
    app.connect("autodoc-process-docstring", _process)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
