"""Bound estimation (eqs. 33-34): the LP fit, coverage of held-back samples, the search."""

from __future__ import annotations

import numpy as np
import pytest

from smcvel_pin import InvalidInputError, PaperReference
from smcvel_pin.design import ModellingError, Tube, design_study, estimate_bounds, plant_family
from smcvel_pin.design.bounds import _fit, _Motions

SET = design_study(inertia_scale=(0.5, 1.5), payload=(0.0, 10.0))


@pytest.fixture(scope="module")
def bounds(arm):
    return estimate_bounds(
        arm, SET, PaperReference(), plants=8, times=12, errors=3, search_starts=2, seed=3
    )


def test_bounds_are_reported_with_their_samples(bounds):
    assert bounds.samples == 6 * 12 * 3 and bounds.plants == 6 and bounds.held_back == 2 * 12 * 3
    assert bounds.alpha1 >= bounds.fit[0] > 0 and bounds.beta1 >= bounds.beta1_derivative > 0
    assert bounds.gamma1 > 0  # eq. 34: γ₁ > 0
    assert bounds.held_back_covered == 1.0 and bounds.held_back_worst_ratio <= 1.0
    assert (bounds.search.evaluations > 0 and bounds.search.excess <= 0.0) or bounds.search.raised
    lo, hi = bounds.loop_gain
    assert 0.4 < lo < 0.7 and hi == pytest.approx(2.0, rel=0.02)  # M′ ≈ 0.5 M̂ at scale 0.5


def test_a_held_back_sample_is_covered(arm, bounds):
    """Fresh plants of the set (not used in the fit) at fresh motions in the tube: ‖f‖ stays
    under α₁ + β₁‖q̃̇‖ + γ₁‖ξ‖."""
    family = plant_family(arm, SET)
    rng = np.random.default_rng(2024)
    motions = _Motions(PaperReference(), np.zeros(3), 4.0, bounds.tube)
    worst = 0.0
    for x in rng.random((12, family.dimension)):
        me = ModellingError(arm, family.plant(x))
        t = rng.uniform(0.0, 4.0, 10)
        units = rng.uniform(-1, 1, (10, 3, 3))
        for q, v, a, jerk, e, xi in motions.at(t, units):
            f = me.evaluate(q, v, a, jerk).f
            ratio = np.linalg.norm(f) / bounds.bound(np.linalg.norm(e), np.linalg.norm(xi))
            worst = max(worst, ratio)
    assert worst <= 1.0


def test_the_fit_is_the_smallest_cover():
    """Rows on the plane ‖f‖ = 2 + 3‖e‖ + 5‖ξ‖ (and below it): the LP recovers the plane."""
    rng = np.random.default_rng(0)
    e, xi = rng.uniform(0, 1, 50), rng.uniform(0, 1, 50)
    f = 2 + 3 * e + 5 * xi - np.where(np.arange(50) % 2, rng.uniform(0, 0.5, 50), 0.0)
    rows = np.column_stack([f, e, xi, np.zeros(50)])
    np.testing.assert_allclose(_fit(rows), (2.0, 3.0, 5.0), atol=1e-7)
    a1, b1, g1 = _fit(rows)
    assert np.all(a1 + b1 * e + g1 * xi >= f)


def test_the_search_looks_beyond_the_samples(arm):
    """With three plants (no mixed corners) the search still evaluates f off the samples;
    whatever it finds above the fit is added to α₁."""
    b = estimate_bounds(
        arm, SET, PaperReference(), plants=3, times=6, errors=2, held_back=0.0, search_starts=2
    )
    assert b.search.evaluations > 20
    assert b.alpha1 == pytest.approx(b.fit[0] + max(b.search.excess, 0.0), rel=1e-6)
    assert b.search.sample_excess <= 1e-9


def test_bad_input_is_refused(arm):
    with pytest.raises(InvalidInputError, match="zero size"):
        Tube(velocity_error=0.0)
    with pytest.raises(InvalidInputError, match="zero size"):
        Tube(position_error=0.0)
    with pytest.raises(InvalidInputError, match="plants"):
        estimate_bounds(arm, SET, PaperReference(), plants=2)
    with pytest.raises(InvalidInputError, match="single plant"):
        estimate_bounds(arm, design_study(), PaperReference())
