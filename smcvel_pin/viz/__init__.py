"""Figures, live meshcat views and offline HTML replays of simulation runs.

- :mod:`~smcvel_pin.viz.plots`: the paper's figures and :func:`signals_figure` of any logged
  signal (matplotlib, without pyplot);
- :mod:`~smcvel_pin.viz.meshcat`: :class:`ArmViewer`, a live view served on 127.0.0.1, and
  :func:`replay_log`;
- :mod:`~smcvel_pin.viz.html`: :func:`export_html`, a self-contained offline replay.

Names are imported on first use, so that ``import smcvel_pin.viz`` loads neither
matplotlib nor meshcat (nor IPython, which meshcat imports).
"""

from __future__ import annotations

import importlib
from typing import Any

_HOMES = {
    "ArmViewer": "meshcat",
    "replay_log": "meshcat",
    "export_html": "html",
    "export_log_html": "html",
    "read_html_commands": "html",
    "paper_figures": "plots",
    "signals_figure": "plots",
}

__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_HOMES])
