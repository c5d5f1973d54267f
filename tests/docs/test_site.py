"""The built documentation site in headless Chromium: the index and a gallery page load
with no console error and no missing image (every <img> decoded, naturalWidth > 0)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "viz"))
import browser  # the viz tests' helpers: Chromium, offline

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def chromium(tmp_path_factory):  # type: ignore[no-untyped-def]
    browser.require_browser()
    driver = browser.start_chromium(tmp_path_factory.mktemp("chromium-docs"))
    yield driver
    driver.quit()


def _check_page(driver, page: Path) -> int:  # type: ignore[no-untyped-def]
    """Open ``page``; assert no console error and every image drawn; return the images."""
    assert page.is_file(), page
    driver.get_log("browser")  # drop what an earlier page left
    driver.get(page.as_uri())
    browser.wait_for(driver, "return document.readyState === 'complete'")
    images = driver.execute_script(
        "return Array.from(document.images).map(i => [i.src, i.complete, i.naturalWidth]);"
    )
    missing = [src for src, complete, width in images if not complete or width == 0]
    assert not missing, f"{page.name}: images not drawn: {missing}"
    errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
    assert not errors, f"{page.name}: console errors: {errors}"
    return len(images)


def test_index_loads_without_errors(site: Path, chromium) -> None:  # type: ignore[no-untyped-def]
    assert _check_page(chromium, site / "index.html") >= 1  # the figure of the index


def test_a_gallery_page_shows_its_executed_figures(site: Path, chromium) -> None:  # type: ignore[no-untyped-def]
    page = site / "auto_examples" / "plot_switching_functions.html"
    assert _check_page(chromium, page) >= 2  # the φ plot and the s plot
    text = chromium.find_element("tag name", "body").text
    assert "L2_T =" in text  # the printed output of the run made during the build


def test_gallery_index_lists_every_example(site: Path, chromium) -> None:  # type: ignore[no-untyped-def]
    examples = sorted(p.stem for p in (site.parents[2] / "examples").glob("plot_*.py"))
    _check_page(chromium, site / "auto_examples" / "index.html")
    html = (site / "auto_examples" / "index.html").read_text(encoding="utf-8")
    assert all(f"{name}.html" in html for name in examples), examples
