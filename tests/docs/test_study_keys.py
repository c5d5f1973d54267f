"""The study-file key reference on the docs' page lists every key the spec accepts."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))


def test_the_reference_renders_every_key_of_the_spec() -> None:
    try:
        import study_keys  # the docs' extension (it needs docutils, of the docs extra)
    except ImportError:
        message = "the docs' extension needs docutils (the docs extra: pip install -e '.[docs]')"
        if os.environ.get("SMCVEL_REQUIRE_BROWSER") == "1":  # CI: never skipped
            pytest.fail(message + "; SMCVEL_REQUIRE_BROWSER=1 forbids skipping")
        pytest.skip(message)

    from smcvel_pin.studies.schema import key_reference

    rows = study_keys.rows()
    assert [(r.table, r.key) for r in rows] == [(r.table, r.key) for r in key_reference()]
    assert len(rows) > 20 and all(r.description for r in rows)
    page = (ROOT / "docs" / "studies.md").read_text(encoding="utf-8")
    assert "{study-keys}" in page


def test_the_built_page_shows_every_key(site: Path) -> None:
    from smcvel_pin.studies.schema import key_reference

    html = (site / "studies.html").read_text(encoding="utf-8")
    for row in key_reference():
        assert f">{row.key}<" in html, (row.table, row.key)
