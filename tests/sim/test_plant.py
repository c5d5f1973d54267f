"""The plant's joint friction (viscous and Coulomb) and its public stepping interface."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import rotor

from smcvel_pin import Drive, MotorParameters, Plant, RobotModel
from smcvel_pin.exceptions import SmcvelError

J = 0.5  # [kg m^2]


def coast(plant: Plant, v0: float, h: float, steps: int) -> np.ndarray:
    """Velocities of a free rotor, zero command, owning the loop as a user would."""
    plant.reset([0.0], [v0])
    plant.configure(h)
    out = []
    for _ in range(steps):
        plant.step([0.0])
        out.append(plant.v[0])
    return np.array(out)


def test_coulomb_friction_decelerates_at_fc_over_J_then_holds() -> None:
    fc, h = 2.0, 1e-4
    plant = Plant(rotor(J).perturbed(coulomb=fc), drive=Drive("ideal"))
    v = coast(plant, 1.0, h, 3000)
    k = np.arange(1, 3001)
    expected = 1.0 - fc / J * h * k  # Euler is exact for a constant deceleration
    moving = expected > 0
    np.testing.assert_allclose(v[moving], expected[moving], rtol=1e-12, atol=1e-12)
    assert np.all(np.abs(v[~moving]) <= fc / J * h)  # then it chatters about rest, within a step


def test_viscous_friction_decays_at_d_over_J() -> None:
    d, h = 0.3, 1e-4
    plant = Plant(rotor(J).perturbed(viscous=d), drive=Drive("ideal"))
    v = coast(plant, 1.0, h, 5000)
    np.testing.assert_allclose(v, (1.0 - h * d / J) ** np.arange(1, 5001), rtol=1e-12)
    assert v[-1] == pytest.approx(np.exp(-d / J * 0.5), rel=1e-4)  # the continuous decay


def test_joint_friction_adds_to_the_motor_friction() -> None:
    b, d = 1e-3, 0.02
    motor = MotorParameters(friction=b)
    plant = Plant(rotor(J).perturbed(viscous=d), motor, Drive("voltage"))
    plant.reset([0.0], [2.0])
    plant.configure(1e-5)
    plant.step([0.0])  # no voltage: the back-EMF current, and both frictions
    i_mean = plant.mean_current[0]
    assert plant.torque[0] == pytest.approx(0.26 * i_mean - (b + d) * 2.0, rel=1e-12)


def test_the_urdf_damping_is_honoured_unless_switched_off(panda: RobotModel) -> None:
    assert Plant(panda).viscous == [0.003] * 7  # panda.urdf: <dynamics damping="0.003"/>
    assert Plant(panda, joint_friction=False).viscous == [0.0] * 7
    assert Plant(panda.perturbed(viscous=0.1)).viscous == [0.1] * 7


def test_stepping_needs_configure() -> None:
    plant = Plant(rotor(J))
    with pytest.raises(SmcvelError, match=r"configure\(step, integrator\) must be called"):
        plant.step([0.0])
    assert "Plant(robot='rotor'" in repr(plant) and len(repr(plant)) < 200
