"""A sphinx-gallery image scraper for figures made without pyplot.

smcvel-pin draws its figures as ``matplotlib.figure.Figure`` objects and never imports
pyplot (so importing it picks no backend); sphinx-gallery's own matplotlib scraper only
sees pyplot's figures. This one saves every Figure an example holds in a global variable
(directly, or in a list, tuple or dict there) after each code block, once per figure.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from matplotlib.figure import Figure
from sphinx_gallery.scrapers import figure_rst

_SHOWN = "_smcvel_gallery_shown"


def _figures(namespace: dict[str, Any]) -> Iterator[Figure]:
    for name, value in namespace.items():
        if name.startswith("__"):
            continue
        items = value.values() if isinstance(value, dict) else value
        if isinstance(value, Figure):
            yield value
        elif isinstance(value, (list, tuple, dict)):
            yield from (v for v in items if isinstance(v, Figure))


def figure_scraper(block: Any, block_vars: dict[str, Any], gallery_conf: dict[str, Any]) -> str:
    """Save the figures new since the last block; return their reST."""
    paths = []
    iterator = block_vars["image_path_iterator"]
    for fig in _figures(block_vars["example_globals"]):
        if getattr(fig, _SHOWN, False):
            continue
        path = next(iterator)
        fig.savefig(path, dpi=90)
        setattr(fig, _SHOWN, True)
        paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])
