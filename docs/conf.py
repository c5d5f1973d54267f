"""Sphinx configuration of smcvel-pin's documentation site (``make docs``).

The site is built offline: no intersphinx, no MathJax (the pages write their equations in
Unicode), no theme asset fetched at build or view time. The gallery runs
``examples/plot_*.py`` at build time on the build machine; the study-file key reference
and the CLI reference are generated from the code (``docs/_ext``).
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE / "_ext"))

import smcvel_pin  # noqa: E402

# The benchmark figure is drawn by `make bench` (benchmarks/run.py) into
# docs/figures/benchmarks.png, with the machine it ran on in its title; until a run has
# drawn it, the page says how to.
GENERATED = HERE / "_generated"
GENERATED.mkdir(exist_ok=True)
_figure = HERE / "figures" / "benchmarks.png"
_text = (
    "![Per-step cost of each loop and robot against the C++ floor](../figures/benchmarks.png)\n"
    if _figure.is_file()
    else "No benchmark figure in this build: `make bench` draws `docs/figures/benchmarks.png`.\n"
)
if not (GENERATED / "benchmarks_figure.md").is_file() or (
    (GENERATED / "benchmarks_figure.md").read_text() != _text
):
    (GENERATED / "benchmarks_figure.md").write_text(_text)

project = "smcvel-pin"
author = "the smcvel-pin authors"
copyright = "2026, the smcvel-pin authors"
release = smcvel_pin.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx_gallery.gen_gallery",
    "sphinxarg.ext",
    "study_keys",
    "machine_info",
    "docstrings",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "_generated", "auto_examples/*.ipynb", "auto_examples/*.py", "**.zip"]
# quotes and ellipses only: "--duration" stays two hyphens in usage lines
smartquotes_action = "qe"
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3

# the API reference: Google-style docstrings, members in source order, no type noise
autodoc_member_order = "bysource"
autodoc_typehints = "none"
autodoc_default_options = {"members": True, "show-inheritance": True}
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True  # "Attributes:" as fields: no second description of a member

sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "ignore_pattern": r"__init__\.py",
    "image_scrapers": ("gallery_scraper.figure_scraper",),
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "show_memory": False,
    "min_reported_time": 1,
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    # examples are plain scripts with argparse: they run with their defaults, or the
    # shorter trips docs/_ext/gallery_args.py gives
    "reset_argv": "gallery_args.reset_argv",
}

html_theme = "furo"
html_title = f"smcvel-pin {release}"
html_static_path: list[str] = []
html_show_sourcelink = False
# the site works from file:// and fetches nothing
html_theme_options = {"navigation_with_keys": True}
