"""Controllers: eq. 7 on the exact model, the SMC formulas, the two laws, bad input."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from smcvel_pin import RobotModel
from smcvel_pin.control import (
    PAPER_SLIDING_MODE_GAINS,
    PAPER_VELOCITY_GAINS,
    SWITCHING_FUNCTIONS,
    InverseDynamicsVelocityController,
    SlidingModeCompensatedController,
    SlidingModeGains,
    VelocityGains,
    check_gain_conditions,
    phi,
)
from smcvel_pin.exceptions import DimensionError, InvalidInputError, SmcvelError, UnknownNameError
from smcvel_pin.model.motor import Drive
from smcvel_pin.sim import SimulationSettings, simulate
from smcvel_pin.sim.plant import Plant
from smcvel_pin.sim.references import PaperReference, ReferenceSample


def random_inputs(
    rng: np.random.Generator, n: int
) -> tuple[np.ndarray, np.ndarray, ReferenceSample]:
    q = rng.uniform(-2, 2, n)
    v = rng.uniform(-3, 3, n)
    ref = ReferenceSample(rng.uniform(-3, 3, n), rng.uniform(-20, 20, n), rng.uniform(-1, 1, n))
    return q, v, ref


# ---------------------------------------------------------------- inverse dynamics


@pytest.mark.parametrize("robot_name", ["arm", "ur5"])
def test_id_on_the_exact_model_follows_eq7(robot_name: str, request: pytest.FixtureRequest) -> None:
    """Exact model, ideal drive, start with a velocity error e0: eq. (7) with Kv = 2w,
    Ki = w^2 gives the critically damped e(t) = e0 (1 - w t) exp(-w t) for every joint."""
    robot: RobotModel = request.getfixturevalue(robot_name)
    n = robot.nv
    omega = 30.0
    ctrl = InverseDynamicsVelocityController(robot, VelocityGains.critically_damped(omega))
    ref = PaperReference() if n == 3 else _zero_reference(n)
    v0 = np.linspace(0.5, -0.4, n)  # q_d'(0) = 0, so e0 = -v0
    q0 = np.linspace(0.2, -0.3, n)

    def deviation(h: float) -> float:
        s = SimulationSettings(step=h, duration=0.2, log_rate=2000.0)
        log = simulate(Plant(robot, drive=Drive("ideal")), ctrl, ref, s, q0=q0, v0=v0).log
        wt = omega * log.t[:, None]
        analytic = -v0 * (1 - wt) * np.exp(-wt)
        return float(np.max(np.abs(log.error - analytic)))

    d1, d2 = deviation(2e-5), deviation(1e-5)
    assert d2 < 2e-3 * np.max(np.abs(v0))  # close to the analytic response...
    assert 1.8 < d1 / d2 < 2.2  # ...and converging to it at first order in h (Euler)


def _zero_reference(n: int):  # type: ignore[no-untyped-def]
    from smcvel_pin.sim.references import CallableReference

    return CallableReference(lambda t: np.zeros((len(t), n)), n, vectorized=True)


def test_id_is_one_rnea_of_eq5(arm: RobotModel, rng: np.random.Generator) -> None:
    ctrl = InverseDynamicsVelocityController.paper(arm)
    q0 = np.array([0.1, 0.2, -0.1])
    ctrl.reset(0.0, q0, np.zeros(3), 1e-5)
    ctrl.record = True  # keep the signals of every step
    for _ in range(10):
        q, v, ref = random_inputs(rng, 3)
        tau = ctrl.compute(0.3, q, v, ref)
        psi = q - q0
        r = ref.acceleration + 60 * ref.velocity + 900 * ref.integral  # eq. 6
        vv = -60 * v - 900 * psi + r  # eq. 5
        M, C, g = arm.mass_matrix(q), arm.coriolis_matrix(q, v), arm.gravity(q)
        np.testing.assert_allclose(tau, M @ vv + C @ v + g, rtol=1e-11, atol=1e-9)  # eq. 4
        sig = ctrl.signals()
        np.testing.assert_allclose(sig["v"], vv, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(sig["xi"], ref.integral - psi, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(sig["tau"], tau)


# ---------------------------------------------------------------- switching functions


@given(s=st.floats(-1e3, 1e3, allow_nan=False), delta=st.floats(1e-6, 10.0))
@settings(max_examples=300, deadline=None)
def test_switching_functions_are_odd_and_bounded(s: float, delta: float) -> None:
    for name, fn in SWITCHING_FUNCTIONS.items():
        a = fn(s, delta)
        assert abs(a) <= 1.0
        assert fn(-s, delta) == -a
        assert a == float(phi(np.array([s]), delta, name)[0])
        if s != 0.0:
            assert np.sign(a) == np.sign(s) or (name != "sign" and a == 0.0)


@pytest.mark.parametrize("name", ["eq56", "sat", "tanh"])
def test_continuous_switching_functions_are_continuous(name: str) -> None:
    s = np.linspace(-0.01, 0.01, 200001)  # steps of 1e-7 around the surface
    y = phi(s, 1e-3, name)
    assert np.max(np.abs(np.diff(y))) < 2e-4  # a Lipschitz bound ~ 1/delta * ds
    assert phi(np.array([0.0]), 1e-3, name)[0] == 0.0


def test_sign_jumps_and_eq56_matches_the_paper() -> None:
    assert phi(np.array([-1e-12, 0.0, 1e-12]), 1e-3, "sign").tolist() == [-1.0, 0.0, 1.0]
    s = np.array([-2.0, -1e-3, 0.5])
    np.testing.assert_allclose(phi(s, 1e-3), s / (np.abs(s) + 1e-3))


# ---------------------------------------------------------------- sliding mode


def _smc_formula(robot, ctrl, q0, zeta, q, v, ref, law):  # type: ignore[no-untyped-def]
    """Eqs. (5), (35), (41), (46), (47), (30) written out independently."""
    kv, ki, c = 60.0, 900.0, 60.0
    al, be, ga, de = 750.0, 1650.0, 7.5, 1e-3
    e = ref.velocity - v
    xi = ref.integral - (q - q0)
    s = e + c * xi  # eq. 35
    s1 = xi + c * zeta  # eq. 41
    du = (al + be * np.abs(e) + ga * np.abs(xi)) * s / (np.abs(s) + de)  # eqs. 47, 56
    u_sl = {  # eq. 46 as printed, without -Ki s1, and the law Theorem 1's proof covers
        "paper": -ki * s1 + du,
        "reduced": du,
        "theorem": c * e + (kv * c - ki) * xi + du,
    }[law]
    vv = ref.acceleration + kv * e + ki * xi  # eq. 5
    M, C, g = robot.mass_matrix(q), robot.coriolis_matrix(q, v), robot.gravity(q)
    return M @ (vv + u_sl) + C @ v + g, u_sl, s, s1  # eq. 30


@pytest.mark.parametrize("law", ["paper", "reduced", "theorem"])
def test_smc_matches_the_formulas_on_random_inputs(
    arm: RobotModel, rng: np.random.Generator, law: str
) -> None:
    ctrl = SlidingModeCompensatedController.paper(arm, law=law)
    q0 = np.array([0.2, -0.1, 0.3])
    h = 1e-4
    ctrl.reset(0.0, q0, np.zeros(3), h)
    ctrl.record = True
    zeta = np.zeros(3)
    xi_prev = np.zeros(3)
    for k in range(20):
        q, v, ref = random_inputs(rng, 3)
        xi = ref.integral - (q - q0)
        zeta = zeta + 0.5 * h * (xi + xi_prev)  # trapezoid rule for the integral of xi
        xi_prev = xi
        tau = ctrl.compute(k * h, q, v, ref)
        tau_ref, u_sl, s, s1 = _smc_formula(arm, ctrl, q0, zeta, q, v, ref, law)
        np.testing.assert_allclose(tau, tau_ref, rtol=1e-10, atol=1e-8)
        sig = ctrl.signals()
        np.testing.assert_allclose(sig["u_sl"], u_sl, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(sig["s"], s, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(sig["s1"], s1, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(sig["zeta"], zeta, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(
            arm.inverse_dynamics(q, v, sig["a"]), tau, rtol=1e-12, atol=1e-9
        )  # the kernel's single RNEA at a = v + u_sl


def test_the_two_laws_differ_exactly_by_minus_ki_s1(
    ur5: RobotModel, rng: np.random.Generator
) -> None:
    paper = SlidingModeCompensatedController.paper(ur5, law="paper")
    reduced = SlidingModeCompensatedController.paper(ur5, law="reduced")
    q0 = np.zeros(6)
    for c in (paper, reduced):
        c.reset(0.0, q0, np.zeros(6), 1e-3)
        c.record = True
    for k in range(10):
        q, v, ref = random_inputs(rng, 6)
        tp = paper.compute(k * 1e-3, q, v, ref)
        tr = reduced.compute(k * 1e-3, q, v, ref)
        sp, sr = paper.signals(), reduced.signals()
        np.testing.assert_allclose(
            sp["u_sl"] - sr["u_sl"], -900.0 * sp["s1"], rtol=1e-12, atol=1e-9
        )
        M = ur5.mass_matrix(q)
        np.testing.assert_allclose(tp - tr, M @ (-900.0 * sp["s1"]), rtol=1e-9, atol=1e-8)


def test_beta_on_velocity_uses_the_printed_eq47(arm: RobotModel, rng: np.random.Generator) -> None:
    ctrl = SlidingModeCompensatedController.paper(arm, beta_on="velocity")
    ctrl.reset(0.0, np.zeros(3), np.zeros(3), 1e-5)
    ctrl.record = True
    q, v, ref = random_inputs(rng, 3)
    ctrl.compute(0.0, q, v, ref)
    sig = ctrl.signals()
    expected = (750 + 1650 * np.abs(v) + 7.5 * np.abs(sig["xi"])) * phi(sig["s"], 1e-3)
    np.testing.assert_allclose(sig["du_sl"], expected, rtol=1e-12)


def test_paper_law_hides_an_unstable_root() -> None:
    """Linearised paper law: z''' + Kv z'' - Ki C z = 0 has a positive real root."""
    roots = np.roots([1.0, 60.0, 0.0, -900.0 * 60.0])
    positive = [r.real for r in roots if abs(r.imag) < 1e-9 and r.real > 0]
    assert len(positive) == 1 and positive[0] == pytest.approx(25.5, abs=0.5)


def test_paper_law_grows_at_the_predicted_rate_where_the_reduced_law_decays(
    arm: RobotModel,
) -> None:
    """Exact model, wide boundary layer (delta = 1, so phi(s) ~ s/delta for small errors).

    With k = alpha/delta the paper law linearises to z''' + (Kv + k) z'' + k C z' - Ki C z = 0
    (z = int xi): a positive real root. The reduced law gives a stable second-order system.
    """
    kv, ki, c, alpha, delta = 60.0, 900.0, 60.0, 750.0, 1.0
    k = alpha / delta
    roots = np.roots([1.0, kv + k, k * c, -ki * c])
    rate = max(r.real for r in roots if abs(r.imag) < 1e-9)
    settings_ = SimulationSettings(step=1e-4, duration=3.0, log_rate=100.0)
    v0 = np.array([0.01, -0.01, 0.01])  # small: |s| << delta, the linear regime
    logs = {}
    for law in ("paper", "reduced"):
        ctrl = SlidingModeCompensatedController.paper(arm, law=law, delta=delta)
        plant = Plant(arm, drive=Drive("ideal"))
        logs[law] = simulate(plant, ctrl, _zero_reference(3), settings_, v0=v0).log
    log = logs["paper"]
    i1, i2 = np.searchsorted(log.t, [1.5, 3.0])
    z = np.linalg.norm(log.signals["zeta"], axis=1)
    measured = np.log(z[i2] / z[i1]) / (log.t[i2] - log.t[i1])
    assert measured == pytest.approx(rate, rel=0.03)
    xi = np.linalg.norm(logs["reduced"].signals["xi"], axis=1)
    assert xi[-1] < 1e-6 * xi.max()


def test_gain_conditions_eq34_eq52() -> None:
    # The printed Q (eq. 52) has the cross term lambda(C) (beta1 - beta) + gamma1 - gamma + p:
    # with p = 1 it is positive definite only when beta is barely above beta1 (by 0.01
    # here); the free weight p = lambda (beta - beta1) + gamma - gamma1 clears the cross term.
    ok = check_gain_conditions(700, 1649.99, 7.0, 1.0, 60.0, 750.0, 1650.0, 7.5)
    assert ok.alpha_ok and ok.q_positive_definite and ok.ok
    b = 60 * 1649.99 - 60 * 1650 + 7.0 - 7.5 + 1.0
    np.testing.assert_allclose(ok.Q, [[1650 - 1649.99, -b / 2], [-b / 2, 60.0]])
    np.testing.assert_allclose(ok.eigenvalues, np.linalg.eigvalsh(ok.Q))
    bad_alpha = check_gain_conditions(800, 1600, 7.0, 1.0, 60.0, 750.0, 1650.0, 7.5)
    assert not bad_alpha.alpha_ok and not bad_alpha.ok
    bad_q = check_gain_conditions(700, 1600, 7.0, 1.0, 60.0, 750.0, 1650.0, 7.5)
    assert not bad_q.q_positive_definite and bad_q.eigenvalues[0] < 0
    p = 60 * (1650 - 1600) + 7.5 - 7.0  # the same gains and bounds with the free weight p
    weighted = check_gain_conditions(700, 1600, 7.0, p, 60.0, 750.0, 1650.0, 7.5)
    assert weighted.ok and weighted.Q[0, 1] == 0.0


# ---------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("make", "error", "text"),
    [
        (lambda r: VelocityGains(kv=-1.0), InvalidInputError, "kv = -1.0 is not allowed"),
        (lambda r: VelocityGains(ki=[900, -1, 900]), InvalidInputError, r"ki\[1\] = -1.0"),
        (
            lambda r: InverseDynamicsVelocityController(r, VelocityGains(kv=[60, 60])),
            DimensionError,
            "kv has 2 entries, the controller has nv = 3",
        ),
        (lambda r: VelocityGains(kv=[[1, 2], [3, 4]]), InvalidInputError, "not diagonal"),
        (
            lambda r: SlidingModeGains(delta=0.0),
            InvalidInputError,
            "delta = 0.0 is not allowed: it must be > 0",
        ),
        (lambda r: SlidingModeGains(delta=-1e-3), InvalidInputError, "delta = -0.001"),
        (lambda r: SlidingModeGains(c=0.0), InvalidInputError, "c = 0.0 is not allowed"),
        (lambda r: SlidingModeGains(alpha=-5), InvalidInputError, "alpha = -5.0"),
        (
            lambda r: SlidingModeGains(law="textbook"),
            UnknownNameError,
            "unknown law 'textbook'; known: paper, reduced, theorem",
        ),
        (
            lambda r: SlidingModeGains(switching="sigmoid"),
            UnknownNameError,
            "unknown switching function 'sigmoid'; known: eq56, sat, sign, tanh",
        ),
        (lambda r: SlidingModeGains(beta_on="q"), UnknownNameError, "beta_on"),
        (
            lambda r: SlidingModeCompensatedController.paper(r, delt=0.1),
            UnknownNameError,
            "unknown sliding-mode setting.s. delt; known: c, alpha",
        ),
        (
            lambda r: SlidingModeCompensatedController(r, gains=1.0),
            InvalidInputError,
            "VelocityGains",
        ),
    ],
)
def test_bad_controller_input(arm: RobotModel, make, error, text) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(error, match=text):
        make(arm)


def test_compute_checks_its_input(arm: RobotModel) -> None:
    ctrl = InverseDynamicsVelocityController.paper(arm)
    ref = ReferenceSample(np.zeros(3), np.zeros(3), np.zeros(3))
    with pytest.raises(SmcvelError, match=r"reset\(t0, q0, v0, period\) must be called"):
        ctrl.compute(0.0, np.zeros(3), np.zeros(3), ref)
    ctrl.reset(0.0, np.zeros(3), np.zeros(3), 1e-5)
    with pytest.raises(DimensionError, match="q has 2 entries, the controller has nv = 3"):
        ctrl.compute(0.0, np.zeros(2), np.zeros(3), ref)
    with pytest.raises(InvalidInputError, match=r"v\[0\] = nan is not finite"):
        ctrl.compute(0.0, np.zeros(3), np.array([np.nan, 0, 0]), ref)
    with pytest.raises(InvalidInputError, match="period = 0.0 s is not allowed"):
        ctrl.reset(0.0, np.zeros(3), np.zeros(3), 0.0)


def test_presets_are_the_papers() -> None:
    assert PAPER_VELOCITY_GAINS == VelocityGains(60.0, 900.0)
    assert dataclasses.asdict(PAPER_SLIDING_MODE_GAINS) == {
        "c": 60.0,
        "alpha": 750.0,
        "beta": 1650.0,
        "gamma": 7.5,
        "delta": 1e-3,
        "switching": "eq56",
        "law": "paper",
        "beta_on": "error",
    }
    assert VelocityGains.critically_damped(30.0) == PAPER_VELOCITY_GAINS
