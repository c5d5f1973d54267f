"""DC motor and drives: closed forms of the armature circuit and the drive laws."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import rotor

from smcvel_pin.control import ConstantCommand
from smcvel_pin.exceptions import DimensionError, InvalidInputError, UnknownNameError
from smcvel_pin.model.motor import Drive, MotorParameters
from smcvel_pin.sim import SimulationSettings, simulate
from smcvel_pin.sim.plant import Plant
from smcvel_pin.sim.references import CallableReference

R, L, KB, KM, B = 1.26, 1e-3, 0.26, 0.26, 1e-3
TAU_E = L / R


def zero_ref(n: int = 1) -> CallableReference:
    return CallableReference(lambda t: np.zeros((len(t), n)), n, vectorized=True)


def run_constant(plant: Plant, command: float, T: float, h: float, integrator: str = "euler"):
    T = max(1, round(T / h)) * h  # a whole number of steps
    settings = SimulationSettings(step=h, duration=T, integrator=integrator, log_rate=1.0 / h)
    return simulate(plant, ConstantCommand(plant.n, command), zero_ref(plant.n), settings)


def test_defaults_are_the_documented_representative_motor() -> None:
    m = MotorParameters().for_joints(3)
    np.testing.assert_allclose(m.resistance, [R] * 3)
    np.testing.assert_allclose(m.inductance, [L] * 3)
    np.testing.assert_allclose(m.back_emf, [KB] * 3)
    np.testing.assert_allclose(m.torque_constant, [KM] * 3)
    np.testing.assert_allclose(m.rotor_inertia, [2e-4] * 3)
    np.testing.assert_allclose(m.friction, [B] * 3)
    np.testing.assert_allclose(m.time_constant, [TAU_E] * 3)


@pytest.mark.parametrize("h", [1e-5, TAU_E / 4, TAU_E])
def test_current_step_response_is_the_first_order_lag(h: float) -> None:
    """Blocked rotor (huge inertia), voltage drive: i(t) = V/R (1 - exp(-t R/L)), exactly."""
    plant = Plant(rotor(1e12), MotorParameters(friction=0.0), Drive("voltage"))
    V = 12.0
    T = round(10 * TAU_E / h) * h
    log = run_constant(plant, V, T, h).log
    expected = V / R * (1.0 - np.exp(-log.t * R / L))
    np.testing.assert_allclose(log.current[:, 0], expected, rtol=1e-9, atol=1e-9)
    assert log.current[-1, 0] == pytest.approx(V / R, rel=1e-4)  # the stall current


def test_rk4_current_lag_stays_accurate_at_h_equal_L_over_R() -> None:
    plant = Plant(rotor(1e12), MotorParameters(friction=0.0), Drive("voltage"))
    log = run_constant(plant, 12.0, 10 * TAU_E, TAU_E, integrator="rk4").log
    expected = 12.0 / R * (1.0 - np.exp(-log.t * R / L))
    np.testing.assert_allclose(log.current[:, 0], expected, rtol=1e-3, atol=1e-3)


def exact_current_step(i, V, v, h, m):  # type: ignore[no-untyped-def]
    """The closed form of L di/dt = V - R i - Kb v over h, V and v held: i(h) and its mean."""
    lam = m.resistance / m.inductance
    i_inf = (V - m.back_emf * v) / m.resistance
    return i_inf + (i - i_inf) * np.exp(-lam * h), i_inf + (i - i_inf) * -np.expm1(-lam * h) / (
        lam * h
    )


def test_stall_current_is_V_over_R() -> None:
    plant = Plant(rotor(1e12), MotorParameters(), Drive("voltage"))
    log = run_constant(plant, 24.0, 0.03, 1e-4).log  # about 38 time constants
    assert log.current[-1, 0] == pytest.approx(24.0 / R, rel=1e-12)
    assert log.torque[-1, 0] == pytest.approx(KM * 24.0 / R, rel=1e-9)


def test_no_load_speed_under_constant_voltage() -> None:
    """Free rotor: steady speed w = Km V / (R B + Km Kb); with B = 0, V / Kb."""
    J = 1e-3
    plant = Plant(rotor(J), MotorParameters(), Drive("voltage"))
    tau_m = R * (J + 2e-4) / (KM * KB + R * B)  # electromechanical time constant
    log = run_constant(plant, 10.0, 12 * tau_m, 1e-4).log
    w = KM * 10.0 / (R * B + KM * KB)
    assert log.v[-1, 0] == pytest.approx(w, rel=1e-4)
    # at that speed the current only overcomes friction
    assert log.current[-1, 0] == pytest.approx(B * w / KM, rel=1e-3)


def test_torque_drive_delivers_the_command_in_steady_state() -> None:
    plant = Plant(rotor(1e12), MotorParameters(), Drive("torque"))
    log = run_constant(plant, 5.0, 12 * TAU_E, 1e-5).log
    assert log.torque[-1, 0] == pytest.approx(5.0, rel=1e-5)
    assert log.current[-1, 0] == pytest.approx(5.0 / KM, rel=1e-5)
    # and the torque lags the command as a first-order system with time constant L/R; the
    # torque applied over [t, t + h] comes from the exact mean current over that step
    h = 1e-5
    mean_lag = 1.0 - np.exp(-log.t / TAU_E) * (TAU_E / h) * -math.expm1(-h / TAU_E)
    np.testing.assert_allclose(log.torque[:-1, 0], 5.0 * mean_lag[:-1], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(
        log.current[:, 0], 5.0 / KM * (1 - np.exp(-log.t / TAU_E)), rtol=1e-9, atol=1e-12
    )


def test_torque_drive_cancels_back_emf_at_any_speed() -> None:
    """Spinning rotor: V - Kb w = (R/Km) tau, so the current still settles at tau/Km."""
    plant = Plant(rotor(1.0), MotorParameters(friction=0.0), Drive("torque"))
    log = run_constant(plant, 2.0, 0.02, 1e-5).log
    assert log.v[-1, 0] > 0.01
    assert log.current[-1, 0] == pytest.approx(2.0 / KM, rel=1e-6)


def test_voltage_limit_clips() -> None:
    plant = Plant(rotor(1e12), MotorParameters(), Drive("voltage", voltage_limit=5.0))
    result = run_constant(plant, 12.0, 20 * TAU_E, 1e-5)
    assert result.metrics.peak_voltage == pytest.approx(5.0)
    assert result.log.current[-1, 0] == pytest.approx(5.0 / R, rel=1e-6)


def test_miscalibrated_torque_drive_uses_its_own_motor_model() -> None:
    """The amplifier believes R = 2.52: it applies twice the voltage, twice the torque."""
    drive = Drive("torque", nominal_motor=MotorParameters(resistance=2 * R))
    plant = Plant(rotor(1e12), MotorParameters(), drive)
    log = run_constant(plant, 1.0, 12 * TAU_E, 1e-5).log
    assert log.torque[-1, 0] == pytest.approx(2.0, rel=1e-5)


def test_ideal_drive_has_no_motor() -> None:
    plant = Plant(rotor(2.0), drive=Drive("ideal"))
    log = run_constant(plant, 3.0, 0.01, 1e-4).log
    np.testing.assert_allclose(log.current, 0.0)
    np.testing.assert_allclose(log.torque[:, 0], 3.0)
    assert plant.robot.armature[0] == 0.0  # no rotor inertia added
    # q'' = tau / J exactly: v = 1.5 t
    np.testing.assert_allclose(log.v[:, 0], 1.5 * log.t, rtol=1e-12, atol=1e-15)


def test_rotor_inertia_is_added_to_the_plant_armature() -> None:
    plant = Plant(rotor(1.0), MotorParameters(rotor_inertia=[3e-4]))
    assert plant.robot.armature[0] == pytest.approx(3e-4)


@pytest.mark.parametrize(
    ("kwargs", "error", "text"),
    [
        (
            {"resistance": 0.0},
            InvalidInputError,
            "resistance = 0.0 ohm is not allowed: it must be > 0",
        ),
        ({"inductance": -1e-3}, InvalidInputError, "inductance = -0.001 H"),
        ({"torque_constant": [0.2, -0.1]}, InvalidInputError, r"torque_constant\[1\] = -0.1"),
        ({"friction": float("nan")}, InvalidInputError, "friction = nan is not finite"),
        ({"back_emf": "x"}, InvalidInputError, "back_emf must be a number"),
    ],
)
def test_bad_motor_parameters(kwargs, error, text) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(error, match=text):
        MotorParameters(**kwargs)


def test_per_joint_values_must_match_the_joint_count() -> None:
    with pytest.raises(
        DimensionError, match="motor resistance has 2 entries, expected one value or 3"
    ):
        MotorParameters(resistance=[1.0, 2.0]).for_joints(3)


def test_bad_drives() -> None:
    with pytest.raises(
        UnknownNameError, match="unknown drive 'current'; known: ideal, torque, voltage"
    ):
        Drive("current")
    with pytest.raises(InvalidInputError, match="voltage_limit = -1.0 V is not allowed"):
        Drive("torque", voltage_limit=-1.0)
    with pytest.raises(InvalidInputError, match="nominal_motor must be a MotorParameters"):
        Drive("torque", nominal_motor=3)  # type: ignore[arg-type]
