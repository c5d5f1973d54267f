"""Fixtures of the bad-input battery (helpers are in badutil.py)."""

from __future__ import annotations

import pytest

from smcvel_pin import (
    PaperReference,
    Plant,
    SimulationLog,
    SimulationSettings,
    SlidingModeCompensatedController,
    load_robot,
    simulate,
)


@pytest.fixture(scope="session")
def small_log() -> SimulationLog:
    """The log of a 10 ms run of the paper's SMC (11 rows, 3 joints)."""
    arm = load_robot("paper")
    ctrl = SlidingModeCompensatedController.paper(arm)
    result = simulate(Plant(arm), ctrl, PaperReference(), SimulationSettings(duration=0.01))
    return result.log
