"""Geared actuators: a gear ratio N and an efficiency η per joint, the amplifier's current
limit, and the representative geared motors sized from a URDF's limits."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import rotor

from smcvel_pin import Drive, MotorParameters, Plant, load_robot
from smcvel_pin.exceptions import InvalidInputError
from smcvel_pin.model.motor import BUS_VOLTAGE, RATED_SPEED, geared_actuators


def test_the_gear_reflects_torque_back_emf_and_rotor_inertia() -> None:
    m = MotorParameters(gear_ratio=(100.0, 50.0), efficiency=0.9).for_joints(2)
    np.testing.assert_array_equal(m.joint_torque_constant, 0.9 * np.array([100.0, 50.0]) * 0.26)
    np.testing.assert_array_equal(m.joint_back_emf, np.array([100.0, 50.0]) * 0.26)
    np.testing.assert_array_equal(m.reflected_inertia, np.array([1e4, 2500.0]) * 2e-4)
    direct = MotorParameters().for_joints(1)  # N = η = 1: exactly the paper's motor
    assert direct.joint_torque_constant[0] == 0.26 and direct.reflected_inertia[0] == 2e-4


def test_a_geared_plant_turns_current_into_eta_n_km_torque_and_drives_n_kb() -> None:
    """The torque drive inverts the geared motor: V = R/(η N Km) τ + Kb N q̇; at a held
    current the joint torque is η N Km i − B q̇; the rotor adds N² Jm to the armature."""
    N, eta, J = 80.0, 0.85, 0.5
    motor = MotorParameters(gear_ratio=N, efficiency=eta)
    plant = Plant(rotor(J), motor)
    assert plant.robot.armature[0] == pytest.approx(N * N * 2e-4, rel=1e-15)
    plant.reset([0.0], [0.3])
    plant.configure(1e-5)
    V = plant.outputs([2.0])[0]
    assert V[0] == pytest.approx(1.26 / (eta * N * 0.26) * 2.0 + 0.26 * N * 0.3, rel=1e-14)
    plant.reset([0.0], [0.3], [1.5])
    assert plant.outputs([0.0])[1][0] == pytest.approx(eta * N * 0.26 * 1.5 - 1e-3 * 0.3, rel=1e-14)


def test_the_current_limit_clips_the_torque_command() -> None:
    motor = MotorParameters(gear_ratio=100.0, efficiency=0.9)
    plant = Plant(rotor(0.5), motor, Drive(current_limit=2.0))
    plant.reset([0.0], [0.1])
    plant.configure(1e-5)
    kt = 0.9 * 100.0 * 0.26  # the torque of 1 A on the joint
    for u, i_cmd in ((1e3, 2.0), (-1e3, -2.0), (0.5 * kt, 0.5)):
        V = plant.outputs([u])[0][0]
        assert V == pytest.approx(1.26 * i_cmd + 0.26 * 100.0 * 0.1, rel=1e-14)
    with pytest.raises(InvalidInputError, match="current_limit .* needs the torque drive"):
        Drive("voltage", current_limit=2.0)
    with pytest.raises(InvalidInputError, match="current_limit"):
        Drive(current_limit=0.0)
    with pytest.raises(InvalidInputError, match=r"efficiency = 1.5 is not allowed"):
        MotorParameters(efficiency=1.5)


def test_the_sized_actuators_follow_their_rule_on_ur5() -> None:
    ur5 = load_robot("ur5")
    effort, speed = ur5.model.effortLimit, ur5.model.velocityLimit
    motor, drive = geared_actuators(effort, speed)
    m = motor.for_joints(6)
    np.testing.assert_allclose(m.gear_ratio * speed, RATED_SPEED, rtol=1e-14)  # ≈ 100
    assert np.all((m.gear_ratio > 95) & (m.gear_ratio < 105))
    i_max = np.array(drive.current_limit)
    np.testing.assert_allclose(m.joint_torque_constant * i_max, effort, rtol=1e-14)
    # the peak torque at the velocity limit takes the whole bus: R I_max + N Kb q̇_max = V_bus
    np.testing.assert_allclose(m.resistance * i_max + m.joint_back_emf * speed, BUS_VOLTAGE)
    assert drive.voltage_limit == BUS_VOLTAGE and drive.kind == "torque"
    with pytest.raises(InvalidInputError, match="finite effort and velocity limits"):
        geared_actuators([1.0, 0.0], [1.0, 1.0])
