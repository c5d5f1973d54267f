"""Fixtures of the documentation tests: the built site (built here when it is missing)."""

from __future__ import annotations

import fcntl
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SITE = ROOT / "docs" / "_build" / "html"


def _require(what: str) -> None:
    message = f"the documentation tests need {what} (the docs extra: pip install -e '.[docs]')"
    if os.environ.get("SMCVEL_REQUIRE_BROWSER") == "1":
        pytest.fail(message + "; SMCVEL_REQUIRE_BROWSER=1 forbids skipping")
    pytest.skip(message)


@pytest.fixture(scope="session")
def site() -> Path:
    """The built site's folder: ``make docs``'s output, or built now (the full build, the
    gallery executed, warnings as errors) when its index is missing."""
    if (SITE / "index.html").is_file():
        return SITE
    try:
        import sphinx  # noqa: F401
        import sphinx_gallery  # noqa: F401
    except ImportError:
        _require("Sphinx and sphinx-gallery")
    SITE.parent.mkdir(parents=True, exist_ok=True)
    with open(SITE.parent / ".build.lock", "w") as lock:  # one build for all xdist workers
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not (SITE / "index.html").is_file():
            done = subprocess.run(
                [sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going", "-q",
                 str(ROOT / "docs"), str(SITE)],
                capture_output=True, text=True, timeout=1800, cwd=ROOT,
            )  # fmt: skip
            assert done.returncode == 0, done.stderr[-4000:]
    return SITE
