"""The boundary-layer loop: margins against an independent frequency response, and the
README's hand analysis (limit cycle at δ = 0.001, h = 1e-5 s; stability for δ > 0.0025)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from smcvel_pin.design import LoopGains, boundary_layer_margins
from smcvel_pin.exceptions import InvalidInputError

TAU = 1e-3 / 1.26  # L/R of the default motor [s]
PAPER = {"kv": 60.0, "ki": 900.0, "c": 60.0, "switching_gain": 750.0}


def _independent_margins(lam: float, tau: float, T: float, gains: LoopGains) -> dict[str, float]:
    """Gain and phase margins of L(z) = [Gh, Gl] (zI − Ad)⁻¹ Bd from the exact zero-order
    hold of the continuous plant (matrix exponential), evaluated on a dense grid up to the
    Nyquist frequency, crossings refined by interpolation. No python-control."""
    A = np.array([[-1 / tau, 0, 0], [lam, 0, 0], [0, 1, 0]])
    B = np.array([[1 / tau], [0], [0]])
    E = expm(np.block([[A, B], [np.zeros((1, 4))]]) * T)
    Ad, Bd = E[:3, :3], E[:3, 3:]
    K = np.array([[0, gains.high, gains.low]])  # on [τ_a, q̇, q]
    w = np.logspace(-1, math.log10(math.pi / T), 200_001)[:-1]
    z = np.exp(1j * w * T)
    resp = np.array([(K @ np.linalg.solve(zk * np.eye(3) - Ad, Bd))[0, 0] for zk in z[::50]])
    w = w[::50]
    mag, phase = np.abs(resp), np.unwrap(np.angle(resp))
    out = {}
    k = np.flatnonzero(np.diff(np.sign(mag - 1.0)))[0]
    t = (1 - mag[k]) / (mag[k + 1] - mag[k])
    out["gain_crossover"] = w[k] + t * (w[k + 1] - w[k])
    out["phase_margin"] = math.degrees(phase[k] + t * (phase[k + 1] - phase[k])) + 180.0
    k = np.flatnonzero(np.diff(np.sign(phase + math.pi)))[-1]
    t = (-math.pi - phase[k]) / (phase[k + 1] - phase[k])
    out["phase_crossover"] = w[k] + t * (w[k + 1] - w[k])
    out["gain_margin"] = 1.0 / (mag[k] + t * (mag[k + 1] - mag[k]))
    return out


@pytest.mark.parametrize(
    ("T", "delta", "lam"),
    [(1e-5, 0.003, 2 / 3), (1e-5, 0.1, 2.0), (1e-4, 0.2, 1.0), (1e-3, 1.0, 0.6)],
)
def test_margins_agree_with_an_independent_frequency_response(T, delta, lam):
    m = boundary_layer_margins(lam, TAU, T, delta=delta, **PAPER)
    gains = LoopGains.of(60.0, 900.0, 60.0, 750.0 / delta)
    ref = _independent_margins(lam, TAU, T, gains)
    assert m.phase_margin == pytest.approx(ref["phase_margin"], abs=0.05)
    assert m.gain_crossover == pytest.approx(ref["gain_crossover"], rel=2e-3)
    assert m.gain_margin == pytest.approx(ref["gain_margin"], rel=2e-3)
    assert m.phase_crossover == pytest.approx(ref["phase_crossover"], rel=2e-3)
    assert m.stable == (m.gain_margin > 1 and m.phase_margin > 0)


def test_the_papers_delta_limit_cycle_is_predicted():
    """README: δ = 0.001 at Tc = h = 1e-5 s (the paper plant, M̂/M′ ≈ 2/3) chatters at
    2.42 kHz; the loop is stable above δ ≈ 0.0025."""
    paper = boundary_layer_margins(2 / 3, TAU, 1e-5, delta=1e-3, law="paper", **PAPER)
    assert not paper.stable and paper.gain_margin < 0.5
    assert paper.phase_crossover / (2 * math.pi) == pytest.approx(2.42e3, rel=0.03)
    assert not boundary_layer_margins(2 / 3, TAU, 1e-5, delta=0.0025, **PAPER).stable
    assert boundary_layer_margins(2 / 3, TAU, 1e-5, delta=0.0028, **PAPER).stable


@pytest.mark.parametrize("T", [2e-6, 1e-5, 2e-5])
def test_hand_rule_k_lambda_tc_below_two(T):
    """For Tc ≪ L/R the boundary is λ(Kv + α/δ)·Tc ≈ 2, whatever L/R."""
    lam, k_boundary = 1.0, 2.0 / T
    for tau in (TAU, 10 * TAU):
        kw = {"kv": 0.0, "ki": 0.0, "c": 1.0, "switching_gain": 1.0}
        assert boundary_layer_margins(lam, tau, T, delta=1 / (0.9 * k_boundary), **kw).stable
        assert not boundary_layer_margins(lam, tau, T, delta=1 / (1.1 * k_boundary), **kw).stable


def test_printed_law_has_the_slow_unstable_root():
    """DESIGN.md fact 6: the printed law's root ≈ Ki/(α/δ) (1.17 1/s at δ = 1)."""
    m = boundary_layer_margins(2 / 3, TAU, 1e-5, delta=1.0, law="paper", **PAPER)
    assert not m.stable
    assert m.unstable_rate == pytest.approx(900 / 750, rel=0.05)  # README: 1.17 measured
    assert boundary_layer_margins(2 / 3, TAU, 1e-5, delta=1.0, law="reduced", **PAPER).stable


def test_a_sensing_delay_costs_phase():
    now = boundary_layer_margins(1.0, TAU, 1e-4, delta=0.3, **PAPER)
    late = boundary_layer_margins(1.0, TAU, 1e-4, delta=0.3, delay=1, **PAPER)
    assert late.phase_margin < now.phase_margin - 5 and late.gain_margin < now.gain_margin


@pytest.mark.parametrize(
    ("law", "expected"),
    [
        ("paper", (60.0 + 5.0, 900.0 - 900.0 + 5.0 * 40.0, 900.0 * 40.0)),
        ("reduced", (60.0 + 5.0, 900.0 + 5.0 * 40.0, 0.0)),
        ("theorem", (60.0 + 40.0 + 5.0, 60.0 * 40.0 + 5.0 * 40.0, 0.0)),
    ],
)
def test_the_loop_gains_of_each_law(law: str, expected: tuple[float, float, float]) -> None:
    """Inside the layer (φ ≈ s/δ, gain k): v + u_sl's coefficients on q̃̇, ξ and ζ, from
    u_sl = a_e q̃̇ + a_ξ ξ − k_s1 s1 + k s (Kv = 60, Ki = 900, C = 40, k = 5)."""
    assert tuple(LoopGains.of(60.0, 900.0, 40.0, 5.0, law)) == pytest.approx(expected)


def test_run_design_takes_any_study_step_and_any_iterable_of_periods() -> None:
    """The periods are checked as a study runs them (logged at t = 0 and T), not at the
    1 kHz log a step of 3e-4 s does not fit."""
    from smcvel_pin.design.report import _periods
    from smcvel_pin.studies import StudySettings

    settings = StudySettings(step=3e-4, duration=0.03)
    assert _periods({9e-4}, settings) == [9e-4]
    assert _periods((x for x in (3e-4, 6e-4)), settings) == [3e-4, 6e-4]
    with pytest.raises(InvalidInputError, match="whole multiple of the step h = 0.0003 s"):
        _periods(1e-3, settings)
