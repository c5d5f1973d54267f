"""Fixtures of the visualization tests: a smooth motion, headless Chromium."""

from __future__ import annotations

import browser
import pytest
from viz_support import sine_motion


@pytest.fixture(scope="session")
def motion(arm):
    """4 s of the paper arm at 1 kHz: (t, q, q_ref)."""
    return sine_motion(arm)


@pytest.fixture(scope="session")
def chromium(tmp_path_factory):
    """One headless Chromium for the session, with a fresh profile; quit at the end."""
    browser.require_browser()
    driver = browser.start_chromium(tmp_path_factory.mktemp("chromium-profile"))
    yield driver
    driver.quit()
