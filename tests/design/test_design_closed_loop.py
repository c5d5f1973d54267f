"""The designed boundary layer in closed loop: no limit cycle at three controller periods.

A limit cycle shows as command variation that does not die out: the total variation per
second of the torque command over the second half of a short trip. The designed gains
(bounds of the paper's set, payload 0-10 kg, inertia ×0.5-1.5) must stay within 10× of
inverse dynamics alone on the paper's plant; the paper's δ = 0.001 does not (the check
detects the limit cycle)."""

from __future__ import annotations

import numpy as np
import pytest

from smcvel_pin import (
    InverseDynamicsVelocityController,
    PaperReference,
    Plant,
    SimulationSettings,
    SlidingModeCompensatedController,
    simulate,
)
from smcvel_pin.control import PAPER_SLIDING_MODE_GAINS, PAPER_VELOCITY_GAINS
from smcvel_pin.design import design_gains, design_study, estimate_bounds

TRIP = 0.4  # [s]


@pytest.fixture(scope="module")
def bounds(arm):
    study = design_study(inertia_scale=(0.5, 1.5), payload=(0.0, 10.0))
    return estimate_bounds(
        arm, study, PaperReference(), plants=6, times=10, errors=2, search_starts=1
    )


def _late_variation(arm, controller, period: float, step: float) -> tuple[float, float]:
    """(TV per second of the command over [T/2, T], L2_T) on the paper's plant."""
    plant = Plant(arm.perturbed(1.5, 3.0))
    settings = SimulationSettings(
        step=step, duration=TRIP, controller_period=period, log_rate=1.0 / period
    )
    result = simulate(plant, controller, PaperReference(), settings)
    log = result.log
    late = log.command[log.t >= TRIP / 2]
    return float(np.abs(np.diff(late, axis=0)).sum() / (TRIP / 2)), result.metrics.L2


@pytest.mark.parametrize(("period", "step"), [(1e-5, 1e-5), (1e-4, 1e-4), (1e-3, 1e-4)])
def test_designed_delta_has_no_limit_cycle(arm, bounds, period, step):
    d = design_gains(bounds, period, c=120.0)
    smc = SlidingModeCompensatedController(arm, d.velocity_gains, d.smc)
    ident = InverseDynamicsVelocityController(arm, PAPER_VELOCITY_GAINS)
    tv_smc, l2_smc = _late_variation(arm, smc, period, step)
    tv_id, l2_id = _late_variation(arm, ident, period, step)
    assert tv_smc < 10 * tv_id
    assert l2_smc < l2_id / 10


def test_the_check_sees_the_papers_limit_cycle(arm):
    paper = SlidingModeCompensatedController(arm, PAPER_VELOCITY_GAINS, PAPER_SLIDING_MODE_GAINS)
    ident = InverseDynamicsVelocityController(arm, PAPER_VELOCITY_GAINS)
    tv_paper, _ = _late_variation(arm, paper, 1e-4, 1e-4)
    tv_id, _ = _late_variation(arm, ident, 1e-4, 1e-4)
    assert tv_paper > 100 * tv_id
