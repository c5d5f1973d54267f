"""Shared by the design tests: bounds like the paper's set, without sampling."""

from __future__ import annotations

import dataclasses

from smcvel_pin.design import Tube, UncertaintyBounds, WorstCase


def synthetic_bounds(**changes) -> UncertaintyBounds:
    """Bounds like the paper's set (payload 0-10 kg, inertia ×0.5-1.5), without sampling."""
    search = WorstCase(0.0, 0.0, 335.0, {}, 1.8, 0, False)
    b = UncertaintyBounds(
        alpha1=335.0,
        beta1=124.0,
        gamma1=1e-9,
        fit=(335.0, 124.0, 0.0),
        sup_f=346.0,
        beta1_derivative=43.0,
        samples=100,
        plants=10,
        held_back=10,
        held_back_covered=1.0,
        held_back_worst_ratio=0.6,
        search=search,
        loop_gain=(0.54, 2.0),
        loop_gain_phase=0.0,
        time_constant=(1e-3 / 1.26, 1e-3 / 1.26),
        tube=Tube(),
        nv=3,
    )
    return dataclasses.replace(b, **changes)
