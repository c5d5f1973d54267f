"""The comparison's baselines: each tracks on the exact model, reduces to a known case, and
has its stated property; bad gains are refused by name."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from helpers import rotor

from smcvel_pin import RobotModel
from smcvel_pin.control import (
    PAPER_VELOCITY_GAINS,
    BoundaryLayerGains,
    BoundaryLayerSlidingModeController,
    InverseDynamicsVelocityController,
    PIGravityController,
    PIGravityGains,
    SlidingModeCompensatedController,
    SuperTwistingController,
    SuperTwistingGains,
    TimeDelayEstimationController,
    TimeDelayGains,
    VelocityGains,
    tde_spectral_radius,
)
from smcvel_pin.exceptions import DimensionError, InvalidInputError
from smcvel_pin.experiments import PaperExperiment, controller_factories
from smcvel_pin.model.motor import Drive
from smcvel_pin.sim import SimulationSettings, simulate
from smcvel_pin.sim.plant import Plant
from smcvel_pin.sim.references import CallableReference, PaperReference, ReferenceSample

OMEGA = 30.0


def zero_reference(n: int) -> CallableReference:
    return CallableReference(lambda t: np.zeros((len(t), n)), n, vectorized=True)


def critically_damped_error(t: np.ndarray, e0: float) -> np.ndarray:
    """Eq. (7) with Kv = 2w, Ki = w^2, xi(0) = 0: e(t) = e0 (1 - w t) exp(-w t)."""
    wt = OMEGA * t
    return e0 * (1 - wt) * np.exp(-wt)


def run_rotor(ctrl, inertia: float, v0: float, h: float = 1e-5, duration: float = 0.2):  # type: ignore[no-untyped-def]
    robot = rotor(inertia)
    s = SimulationSettings(step=h, duration=duration, log_rate=2000.0)
    plant = Plant(robot, drive=Drive("ideal"))
    return simulate(plant, ctrl, zero_reference(1), s, v0=[v0])


def inputs(rng: np.random.Generator, n: int, scale: float = 1.0):  # type: ignore[no-untyped-def]
    q = rng.uniform(-2, 2, n)
    v = rng.uniform(-3, 3, n)
    ref = ReferenceSample(
        v + scale * rng.uniform(-1, 1, n), rng.uniform(-20, 20, n), scale * rng.uniform(-1, 1, n)
    )
    return q, v, ref


# ------------------------------------------------------- every baseline on the exact model

#: L2_T [rad/s] over 0.1 s from rest on the exact model with the ideal drive. ID's 4e-6 is
#: the Euler error; pi has no feedforward, tde starts without an estimate (the arm sags for
#: a few ms) and smc chatters at the paper's delta even on the exact model.
EXACT_L2 = {
    "oracle": 1e-5,
    "id": 1e-5,
    "smc": 1e-2,
    "pi": 0.1,
    "bl-smc": 1e-5,
    "st-smc": 1e-5,
    "tde": 0.06,
}


@pytest.fixture(scope="module")
def exact() -> tuple[PaperExperiment, RobotModel, Plant]:
    cfg = PaperExperiment(
        inertia_scale=1.0,
        payload=0.0,
        drive=Drive("ideal"),
        settings=SimulationSettings(duration=0.1),
    )
    nominal = cfg.nominal()
    return cfg, nominal, cfg.plant(nominal)


@pytest.mark.parametrize("name", sorted(EXACT_L2))
def test_every_baseline_tracks_on_the_exact_model(name: str, exact) -> None:  # type: ignore[no-untyped-def]
    cfg, nominal, plant = exact
    ctrl = controller_factories(cfg, nominal, plant, names=[name])[name]()
    result = simulate(plant, ctrl, PaperReference(), cfg.settings)
    assert result.metrics.L2 < EXACT_L2[name]
    # and from an initial velocity error the error decays (to a tenth at least in 0.1 s)
    v0 = np.array([0.3, -0.2, 0.1])
    log = simulate(plant, ctrl, PaperReference(), cfg.settings, v0=v0).log
    # (pi, without feedforward, only stays within 0.2 rad/s of the reference)
    assert np.max(np.abs(log.error[-1])) < (0.2 if name == "pi" else 0.1 * 0.3)
    assert set(log.signals) >= {"xi", "tau"}  # signals are logged when recording


@pytest.mark.parametrize("name", ["pi", "bl-smc", "st-smc", "tde"])
def test_a_pickled_baseline_runs_the_same_trip(name: str, exact) -> None:  # type: ignore[no-untyped-def]
    cfg, nominal, plant = exact
    make = controller_factories(cfg, nominal, plant, names=[name])[name]
    s = SimulationSettings(duration=0.01)
    ctrl = make()
    a = simulate(plant, ctrl, PaperReference(), s, v0=[0.2, 0.1, 0.0])
    b = simulate(plant, pickle.loads(pickle.dumps(ctrl)), PaperReference(), s, v0=[0.2, 0.1, 0.0])
    np.testing.assert_array_equal(a.log.command, b.log.command)
    assert len(pickle.dumps(make)) < 100_000


# ---------------------------------------------------------------- PI + gravity


def test_pi_on_a_gravity_free_rotor_is_the_analytic_pi_loop() -> None:
    """J e' = -Kp e - Ki xi with Kp = 2wJ, Ki = w^2 J (the tuning rule): eq. (7)'s
    critically damped response, approached at first order in h."""
    J, v0 = 2.0, 0.5
    gains = PIGravityGains.from_velocity_gains(rotor(J), VelocityGains.critically_damped(OMEGA))
    assert gains.kp == (2 * OMEGA * J,) and gains.ki == (OMEGA**2 * J,)

    def deviation(h: float) -> float:
        log = run_rotor(PIGravityController(rotor(J), gains), J, v0, h).log
        return float(np.max(np.abs(log.error[:, 0] - critically_damped_error(log.t, -v0))))

    d1, d2 = deviation(2e-5), deviation(1e-5)
    assert d2 < 2e-3 * v0
    assert 1.8 < d1 / d2 < 2.2


def test_pi_is_gravity_plus_pi_and_its_rule_scales_by_diag_m(arm: RobotModel, rng) -> None:  # type: ignore[no-untyped-def]
    ctrl = PIGravityController.tuned(arm)
    np.testing.assert_allclose(ctrl.gains.kp, [540.0, 160.0, 20.0])  # 60 x (9, 8/3, 1/3)
    np.testing.assert_allclose(ctrl.gains.ki, [8100.0, 2400.0, 300.0])
    q0 = np.array([0.1, -0.2, 0.3])
    ctrl.reset(0.0, q0, np.zeros(3), 1e-5)
    for _ in range(5):
        q, v, ref = inputs(rng, 3)
        e, xi = ref.velocity - v, ref.integral - (q - q0)
        expected = arm.gravity(q) + np.array(ctrl.gains.kp) * e + np.array(ctrl.gains.ki) * xi
        np.testing.assert_allclose(ctrl.compute(0.0, q, v, ref), expected, rtol=1e-12, atol=1e-9)
    # on the paper's arm q = 0 (stretched out) is where every diagonal entry of M is largest
    grid = np.linspace(-np.pi, np.pi, 25)
    diag = [np.diag(arm.mass_matrix([0.0, a, b])) for a in grid for b in grid]
    np.testing.assert_allclose(np.max(diag, axis=0), np.diag(arm.mass_matrix(np.zeros(3))))


# ---------------------------------------------------------------- the oracle


def test_the_oracle_on_the_true_plant_gives_eq7_exactly() -> None:
    """The oracle is ID on the true plant's model: with the ideal drive the closed loop is
    eq. (7) on the perturbed arm itself (50 % heavier links, 3 kg payload)."""
    cfg = PaperExperiment(drive=Drive("ideal"), settings=SimulationSettings(duration=0.2))
    nominal = cfg.nominal()
    plant = cfg.plant(nominal)
    oracle = controller_factories(cfg, nominal, plant, names=["oracle"])["oracle"]()
    assert oracle.robot is plant.robot
    v0 = np.array([0.5, -0.3, 0.2])
    log = simulate(plant, oracle, PaperReference(), cfg.settings, v0=v0).log
    deviation = np.abs(log.error - critically_damped_error(log.t[:, None], -v0))
    assert np.max(deviation) < 2e-3 * 0.5
    # behind the motors, the oracle's model carries the rotor inertia too
    motor_plant = PaperExperiment().plant(nominal)
    oracle = controller_factories(PaperExperiment(), nominal, motor_plant, names=["oracle"])
    np.testing.assert_allclose(oracle["oracle"]().robot.armature, [2e-4] * 3)


# ---------------------------------------------------------------- boundary-layer SMC


def test_boundary_layer_rule_gives_the_id_bandwidth_and_the_bound() -> None:
    g = BoundaryLayerGains.from_velocity_gains(PAPER_VELOCITY_GAINS, 750.0, 420.0)
    assert g.lam == pytest.approx(30.0) and g.kd == pytest.approx(30.0)
    assert g.k == 750.0 and g.phi == pytest.approx(750.0 / 390.0)
    g2 = BoundaryLayerGains.from_velocity_gains(VelocityGains(kv=50.0, ki=400.0), 100.0, 100.0)
    assert (g2.lam, g2.kd) == pytest.approx((10.0, 40.0))  # roots of p^2 + 50 p + 400


def test_boundary_layer_inside_the_layer_is_id_with_known_gains(arm: RobotModel, rng) -> None:  # type: ignore[no-untyped-def]
    """Inside the layer the command is ID's with Kv = lam + kappa', Ki = lam kappa',
    kappa' = kappa + k/Phi; outside, ID's with (lam + kappa, lam kappa) plus M(q) k sign(s)."""
    g = BoundaryLayerGains(lam=30.0, kd=30.0, k=750.0, phi=2.0)
    kin = 30.0 + 750.0 / 2.0
    bl = BoundaryLayerSlidingModeController(arm, g)
    inside = InverseDynamicsVelocityController(arm, VelocityGains(30.0 + kin, 30.0 * kin))
    outside = InverseDynamicsVelocityController(arm, VelocityGains(60.0, 900.0))
    q0 = np.array([0.2, -0.1, 0.4])
    for c in (bl, inside, outside):
        c.reset(0.0, q0, np.zeros(3), 1e-5)
    for inside_layer in (True, False):
        for _ in range(20):
            q, v, ref = inputs(rng, 3)
            if inside_layer:  # small errors: |s| < Phi on every joint
                q = q0 + 0.1 * rng.uniform(-1, 1, 3)
                ref = ReferenceSample(
                    v + 0.5 * rng.uniform(-1, 1, 3),
                    ref.acceleration,
                    q - q0 + 0.01 * rng.uniform(-1, 1, 3),
                )
            s = ref.velocity - v + 30.0 * (ref.integral - (q - q0))
            tau = bl.compute(0.0, q, v, ref)
            if inside_layer:
                assert np.all(np.abs(s) < 2.0)
                expected = inside.compute(0.0, q, v, ref)
            else:
                sat = np.clip(s / 2.0, -1.0, 1.0)
                expected = outside.compute(0.0, q, v, ref) + arm.mass_matrix(q) @ (750.0 * sat)
            np.testing.assert_allclose(tau, expected, rtol=1e-10, atol=1e-8)
        assert inside_layer or np.any(np.abs(s) > 2.0)


def test_boundary_layer_on_a_rotor_follows_the_in_layer_linear_loop() -> None:
    """xi'' + (lam + kappa') xi' + lam kappa' xi = 0: e(t) = e0 (k' e^-k't - l e^-lt)/(k' - l)."""
    J, v0 = 1.5, 0.4  # |s(0)| = 0.4 < Phi
    g = BoundaryLayerGains.from_velocity_gains(PAPER_VELOCITY_GAINS, 750.0, 420.0)
    log = run_rotor(BoundaryLayerSlidingModeController(rotor(J), g), J, v0, duration=0.1).log
    lam, kp = 30.0, 420.0
    e0 = -v0
    analytic = e0 * (kp * np.exp(-kp * log.t) - lam * np.exp(-lam * log.t)) / (kp - lam)
    assert np.max(np.abs(log.error[:, 0] - analytic)) < 5e-3 * v0
    assert np.max(np.abs(log.signals["sat"])) < 1.0  # stayed inside the layer


# ---------------------------------------------------------------- super-twisting


def test_super_twisting_without_gains_is_id(arm: RobotModel, rng) -> None:  # type: ignore[no-untyped-def]
    st = SuperTwistingController(arm, PAPER_VELOCITY_GAINS, SuperTwistingGains(k1=0.0, k2=0.0))
    ident = InverseDynamicsVelocityController(arm, PAPER_VELOCITY_GAINS)
    q0 = np.array([0.1, 0.2, -0.1])
    for c in (st, ident):
        c.reset(0.0, q0, np.zeros(3), 1e-5)
    for _ in range(10):
        q, v, ref = inputs(rng, 3)
        np.testing.assert_array_equal(st.compute(0.0, q, v, ref), ident.compute(0.0, q, v, ref))


def test_super_twisting_integral_term_and_levant_rule(arm: RobotModel) -> None:
    g = SuperTwistingGains.levant(750.0)
    assert g.k1 == pytest.approx(1.5 * math.sqrt(750.0)) and g.k2 == pytest.approx(825.0)
    assert g.c == 60.0
    st = SuperTwistingController(arm, PAPER_VELOCITY_GAINS, g)
    st.reset(0.0, np.zeros(3), np.zeros(3), 1e-4)
    st.record = True
    ref = ReferenceSample(np.array([0.1, -0.1, 0.0]), np.zeros(3), np.zeros(3))
    for k in range(5):  # s = q_d' - q' has the sign of the reference, held
        st.compute(0.0, np.zeros(3), np.zeros(3), ref)
        np.testing.assert_allclose(st.signals()["w"], [k * 1e-4 * 825.0, -k * 1e-4 * 825.0, 0.0])
    u = st.signals()["u_st"]
    np.testing.assert_allclose(u[0], g.k1 * math.sqrt(0.1) + 4 * 1e-4 * 825.0)
    assert u[2] == 0.0  # sign(0) = 0


def test_super_twisting_command_is_continuous_where_the_sign_jumps(arm: RobotModel) -> None:
    """s swept through 0 in steps of 1e-8 rad/s: the super-twisting term moves by at most
    k1 (|s_k|^1/2 + |s_k+1|^1/2) + k2 Tc per step; the paper's term with the discontinuous
    sign jumps by 2 alpha."""
    tc = 1e-5
    g = SuperTwistingGains.levant(750.0)
    st = SuperTwistingController(arm, PAPER_VELOCITY_GAINS, g)
    sign = SlidingModeCompensatedController.paper(arm, switching="sign", law="reduced")
    for c in (st, sign):
        c.reset(0.0, np.zeros(3), np.zeros(3), tc)
        c.record = True
    du_st, du_sign = [], []
    sweep = np.linspace(-1e-6, 1e-6, 200)  # never exactly 0: the sign flips between samples
    ds = sweep[1] - sweep[0]
    for s in sweep:
        ref = ReferenceSample(np.full(3, s), np.zeros(3), np.zeros(3))
        st.compute(0.0, np.zeros(3), np.zeros(3), ref)
        sign.compute(0.0, np.zeros(3), np.zeros(3), ref)
        du_st.append(st.signals()["u_st"][0])
        du_sign.append(sign.signals()["u_sl"][0])
    jump_st = np.max(np.abs(np.diff(du_st)))
    bound = 2 * g.k1 * math.sqrt(ds) + g.k2 * tc
    assert jump_st <= bound + 1e-12
    assert jump_st < 0.02
    assert np.max(np.abs(np.diff(du_sign))) >= 2 * 750.0 - 1e-9


# ---------------------------------------------------------------- time-delay estimation


def test_tde_with_the_exact_inertia_reproduces_id_on_a_rotor() -> None:
    """M_bar = J on a frictionless rotor: the last sample's torque and acceleration cancel
    exactly what the model would, so TDE's commands are ID's (to round-off)."""
    J, v0 = 2.0, 0.5
    gains = VelocityGains.critically_damped(OMEGA)
    tde = run_rotor(TimeDelayEstimationController(1, TimeDelayGains(J), gains), J, v0).log
    ident = run_rotor(InverseDynamicsVelocityController(rotor(J), gains), J, v0).log
    np.testing.assert_allclose(tde.command, ident.command, rtol=0, atol=1e-8)
    np.testing.assert_allclose(tde.error, ident.error, rtol=0, atol=1e-10)


def test_tde_rule_and_its_stability_condition(arm: RobotModel) -> None:
    """M_bar = lambda_min(M_nominal) I meets ||I - M^-1 M_bar|| < 1 on the nominal and the
    perturbed arm; the diagonal of M(0) does not (this arm's M is strongly coupled)."""
    g = TimeDelayGains.from_model(arm)
    grid = np.linspace(-np.pi, np.pi, 25)
    configs = [[0.0, a, b] for a in grid for b in grid]
    assert g.mbar == pytest.approx(
        min(np.linalg.eigvalsh(arm.mass_matrix(q))[0] for q in configs), rel=1e-9
    )
    assert g.mbar == pytest.approx(0.0377680, rel=1e-5)
    true = arm.perturbed(1.5, payload=3.0)
    assert tde_spectral_radius(arm, g.mbar, configs) < 1.0
    assert tde_spectral_radius(true, g.mbar, configs) < 1.0
    diag = np.diag(arm.mass_matrix(np.zeros(3)))
    assert tde_spectral_radius(arm, diag, np.zeros(3)) == pytest.approx(42.19, rel=1e-3)


def test_tde_state_and_first_step(rng) -> None:  # type: ignore[no-untyped-def]
    mbar = [0.5, 0.2]
    c = TimeDelayEstimationController(2, TimeDelayGains(mbar), PAPER_VELOCITY_GAINS)
    q0, v0, tc = np.array([0.1, 0.2]), np.array([0.3, -0.1]), 1e-3
    c.reset(0.0, q0, v0, tc)
    c.record = True
    ref = ReferenceSample(np.array([0.4, 0.0]), np.array([1.0, 2.0]), np.array([0.01, 0.0]))
    tau0 = c.compute(0.0, q0, v0, ref)  # no estimate yet: M_bar v
    v_eq5 = ref.acceleration + 60 * (ref.velocity - v0) + 900 * ref.integral
    np.testing.assert_allclose(tau0, np.array(mbar) * v_eq5)
    v1 = v0 + np.array([0.002, 0.001])
    tau1 = c.compute(0.0, q0, v1, ref)
    a_hat = (v1 - v0) / tc
    v_eq5 = ref.acceleration + 60 * (ref.velocity - v1) + 900 * ref.integral
    np.testing.assert_allclose(tau1, tau0 - np.array(mbar) * a_hat + np.array(mbar) * v_eq5)
    np.testing.assert_allclose(c.signals()["a_hat"], a_hat)


def test_tde_with_the_diagonal_inertia_diverges_on_the_arm(arm: RobotModel) -> None:
    diag = np.diag(arm.mass_matrix(np.zeros(3)))
    ctrl = TimeDelayEstimationController(3, TimeDelayGains(diag), PAPER_VELOCITY_GAINS)
    from smcvel_pin.exceptions import SimulationDivergedError

    with pytest.raises(SimulationDivergedError):
        simulate(
            Plant(arm, drive=Drive("ideal")),
            ctrl,
            PaperReference(),
            SimulationSettings(duration=0.02),
        )


# ---------------------------------------------------------------- bad gains


@pytest.mark.parametrize(
    ("make", "text"),
    [
        (lambda: PIGravityGains(kp=-1.0, ki=0.0), "kp = -1.0 is not allowed: it must be >= 0"),
        (lambda: PIGravityGains(kp=1.0, ki=[1.0, float("nan")]), r"ki\[1\] = nan is not finite"),
        (lambda: BoundaryLayerGains(phi=0.0), "phi = 0.0 is not allowed: it must be > 0"),
        (lambda: BoundaryLayerGains(lam=-2.0), "lam = -2.0 is not allowed: it must be > 0"),
        (
            lambda: BoundaryLayerGains.from_velocity_gains(VelocityGains(kv=10.0, ki=900.0)),
            "kv = 10, ki = 900 .* kv\\^2 >= 4 ki",
        ),
        (
            lambda: BoundaryLayerGains.from_velocity_gains(layer_bandwidth=20.0),
            "layer_bandwidth = 20 rad/s is not allowed: it must be > κ = 30",
        ),
        (lambda: SuperTwistingGains(k1=-1.0), "k1 = -1.0 is not allowed: it must be >= 0"),
        (lambda: SuperTwistingGains(c=0.0), "c = 0.0 is not allowed: it must be > 0"),
        (lambda: SuperTwistingGains.levant(0.0), "bound = 0.0 is not allowed: it must be > 0"),
        (lambda: TimeDelayGains(mbar=0.0), "mbar = 0.0 is not allowed: it must be > 0"),
        (lambda: TimeDelayGains(mbar=[1.0, -1.0]), r"mbar\[1\] = -1.0 is not allowed"),
    ],
)
def test_bad_gains_are_refused_by_name(make, text: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InvalidInputError, match=text):
        make()


def test_wrong_sizes_and_types_are_refused(arm: RobotModel) -> None:
    with pytest.raises(DimensionError, match="mbar has 2 entries, the controller has nv = 3"):
        TimeDelayEstimationController(3, TimeDelayGains([1.0, 2.0]))
    with pytest.raises(DimensionError, match="kp has 2 entries, the controller has nv = 3"):
        PIGravityController(arm, PIGravityGains(kp=[1.0, 2.0], ki=0.0))
    with pytest.raises(InvalidInputError, match="gains must be a BoundaryLayerGains"):
        BoundaryLayerSlidingModeController(arm, PAPER_VELOCITY_GAINS)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="st must be a SuperTwistingGains"):
        SuperTwistingController(arm, PAPER_VELOCITY_GAINS, BoundaryLayerGains())  # type: ignore[arg-type]
