"""Gain design: α, β, γ from the bounds, eq. 52's p, the smallest δ with margins, bad input,
and the design file."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from designutil import synthetic_bounds as _bounds

from smcvel_pin import InvalidInputError, SlidingModeGains, VelocityGains
from smcvel_pin.control import PAPER_SLIDING_MODE_GAINS, PAPER_VELOCITY_GAINS
from smcvel_pin.design import (
    DesignFileError,
    InfeasibleDesignError,
    assess_gains,
    boundary_layer_margins,
    design_gains,
    load_design,
    loop_figure,
    save_design,
)


@pytest.fixture(scope="module")
def design():
    return design_gains(_bounds(), 1e-4, c=60.0)


def test_switching_gains_and_eq52(design):
    b, s = design.bounds, design.smc
    assert (s.alpha, s.beta, s.gamma) == pytest.approx((1.2 * b.alpha1, 1.2 * b.beta1, 1.2e-9))
    a = design.assessment
    assert a.alpha_ok and a.beta_ok and a.conditions.ok and a.conditions.q_positive_definite
    assert a.conditions.Q[0, 1] == pytest.approx(0.0, abs=1e-6)  # p zeroes the cross term
    assert a.p == pytest.approx(0.2 * (60.0 * b.beta1 + b.gamma1))
    assert s.law == "reduced" and design.velocity_gains == PAPER_VELOCITY_GAINS


def _margins_of(design):
    """The design's layer margins as a function of (δ, plant gain λ), on its own law's loop."""
    b, s, T = design.bounds, design.smc, design.controller_period
    edge = s.alpha + s.beta * b.tube.velocity_error + s.gamma * b.tube.position_error

    def margins(delta, lam):
        return boundary_layer_margins(
            lam,
            b.time_constant[0],
            T,
            kv=60.0,
            ki=900.0,
            c=60.0,
            switching_gain=edge,
            delta=delta,
            law=s.law,
        )

    return margins


def test_delta_is_the_smallest_with_the_margins(design):
    b, s = design.bounds, design.smc
    margins = _margins_of(design)

    at = [margins(s.delta, lam) for lam in b.loop_gain]
    assert all(m.meets(2.0, 20.0) for m in at)
    assert not all(margins(0.99 * s.delta, lam).meets(2.0, 20.0) for lam in b.loop_gain)
    assert design.assessment.gain_margin == pytest.approx(min(m.gain_margin for m in at))
    assert design.delta_stable < s.delta
    assert not margins(0.98 * design.delta_stable, 2.0).stable


def test_margins_requirements_and_surface(design):
    strict = design_gains(_bounds(), 1e-4, c=60.0, phase_margin=45.0)
    assert strict.smc.delta > design.smc.delta and strict.assessment.phase_margin >= 45.0
    auto = design_gains(_bounds(), 1e-4, c="auto")
    assert auto.smc.c >= 60.0 and auto.assessment.meets
    wide = design_gains(_bounds(), 1e-4, bandwidth=45.0)
    assert wide.velocity_gains == VelocityGains.critically_damped(45.0) and wide.smc.c == 90.0
    phase = design_gains(_bounds(loop_gain_phase=10.0), 1e-4, c=60.0)
    assert phase.assessment.phase_margin >= 30.0  # 20° + the largest arg λ


def test_the_papers_hand_gains_fail_the_loop():
    a = assess_gains(_bounds(), 1e-5, PAPER_VELOCITY_GAINS, PAPER_SLIDING_MODE_GAINS)
    assert not a.stable and not a.meets and a.alpha_ok


def test_a_period_with_no_possible_delta_is_a_typed_error():
    with pytest.raises(InfeasibleDesignError, match=r"Tc = 0.05 s.*Tc <= [0-9.e-]+ s"):
        design_gains(_bounds(), 0.05)
    with pytest.raises(InfeasibleDesignError, match="max_delta"):
        design_gains(_bounds(), 1e-3, c=60.0, max_delta=0.1)
    with pytest.raises(InvalidInputError, match="margin"):
        design_gains(_bounds(), 1e-4, margin=1.0)
    with pytest.raises(InvalidInputError, match="auto"):
        design_gains(_bounds(), 1e-4, c="steep")


def test_design_file_round_trip(design, tmp_path):
    other = design_gains(_bounds(), 1e-3, c=60.0)
    path = save_design([design, other], tmp_path / "design.json")
    data = json.loads(path.read_text())  # strict JSON: infinities are strings
    assert data["format"] == "smcvel-pin design" and len(data["designs"]) == 2
    got = load_design(path, 1e-4)
    assert got.velocity_gains == design.velocity_gains and got.smc == design.smc
    assert load_design(path, 1e-3).smc.delta == other.smc.delta
    with pytest.raises(DesignFileError, match="several controller periods"):
        load_design(path)
    with pytest.raises(DesignFileError, match="no design for a controller period of 1e-05"):
        load_design(path, 1e-5)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("not json", "is not a design file"),
        ('{"format": "smcvel-pin study"}', "its format is 'smcvel-pin study'"),
        ('{"format": "smcvel-pin design", "version": 1, "designs": []}', "holds no designs"),
        ('{"format": "smcvel-pin design", "version": 1, "designs": [{"smc": {}}]}', "lacks"),
        (
            '{"format": "smcvel-pin design", "version": 1, "designs": [{"velocity_gains": {}, '
            '"smc": {"delta": -1}, "controller_period": 1e-5}]}',
            "delta",
        ),
    ],
)
def test_a_file_that_is_not_a_design_is_a_typed_error(tmp_path, text, match):
    path = tmp_path / "x.json"
    path.write_text(text)
    with pytest.raises(DesignFileError, match=match):
        load_design(path)
    with pytest.raises(DesignFileError, match="does not exist"):
        load_design(tmp_path / "missing.json")


def test_loop_figure(design):
    fig = loop_figure(design)
    assert len(fig.axes) == 2 and "δ" in fig.axes[0].get_title()
    assert math.isfinite(float(np.max(np.abs(fig.axes[0].lines[0].get_ydata()))))
    assert SlidingModeGains(**design.smc.as_dict()) == design.smc


@pytest.mark.parametrize("switching", ["sat", "eq56", "tanh"])
def test_the_layer_bound_is_where_the_switching_term_outweighs_the_bound(switching):
    """b·φ(s*) = b₁ at the reported |s*|, for each φ (the switching functions themselves)."""
    from smcvel_pin.control.switching import SWITCHING_FUNCTIONS

    d = design_gains(_bounds(), 1e-4, c=60.0, switching=switching)
    assert d.smc.switching == switching
    b, s, a = d.bounds, d.smc, d.assessment
    need = b.alpha1 + b.beta1 * b.tube.velocity_error + b.gamma1 * b.tube.position_error
    have = s.alpha + s.beta * b.tube.velocity_error + s.gamma * b.tube.position_error
    phi = SWITCHING_FUNCTIONS[switching]
    assert have * phi(a.layer_error_bound, s.delta) == pytest.approx(need, rel=1e-12)
    # the saturation holds |s| tightest, inside the layer: δ/m; eq. 56 only at δ/(m − 1)
    expected = {"sat": 1 / 1.2, "tanh": math.atanh(1 / 1.2), "eq56": 1 / 0.2}[switching]
    assert a.layer_error_bound / s.delta == pytest.approx(expected, rel=1e-6)


def test_the_design_is_a_saturation_unless_asked():
    assert design_gains(_bounds(), 1e-4, c=60.0).smc.switching == "sat"


def test_a_design_for_the_law_theorem_1_covers():
    """law="theorem": the same steps on its own loop (Kv + C + k, Kv C + k C); δ is the
    smallest with the margins for that loop; the printed law is refused by name."""
    design = design_gains(_bounds(), 1e-4, c=60.0, law="theorem")
    b, s = design.bounds, design.smc
    assert s.law == "theorem" and design.assessment.stable
    margins = _margins_of(design)

    assert all(margins(s.delta, lam).meets(2.0, 20.0) for lam in b.loop_gain)
    assert not all(margins(0.99 * s.delta, lam).meets(2.0, 20.0) for lam in b.loop_gain)
    with pytest.raises(InvalidInputError, match="law 'paper' has a slow unstable root"):
        design_gains(_bounds(), 1e-4, law="paper")
