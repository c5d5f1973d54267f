"""The plant's joint friction (viscous and Coulomb) and its public stepping interface."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import rotor

from smcvel_pin import Drive, MotorParameters, Plant, RobotModel, load_robot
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


def _paper_gravity(q: np.ndarray) -> np.ndarray:
    """The paper's g(q) (Sec. VIII-A, DESIGN.md fact 1), typed in independently."""
    c1, c12, c123 = np.cos(q[0]), np.cos(q[0] + q[1]), np.cos(q.sum())
    return 9.81 * np.array([25 * c1 + 15 * c12 + 5 * c123, 15 * c12 + 5 * c123, 5 * c123])


def test_the_holding_current_balances_the_papers_gravity(arm: RobotModel) -> None:
    q0 = np.array([0.3, -0.5, 0.8])
    plant = Plant(arm)  # the torque drive, the default motor
    plant.reset(q0, np.zeros(3))
    plant.configure(1e-5)
    km = plant.motor.torque_constant  # type: ignore[union-attr]
    np.testing.assert_allclose(
        km * np.array(plant.holding_current()), _paper_gravity(q0), rtol=1e-12
    )


def test_the_holding_current_leaves_no_acceleration_in_motion(arm: RobotModel) -> None:
    """At q̇ ≠ 0 it balances Coriolis, viscous and Coulomb friction too: ABA gives q̈ = 0."""
    import pinocchio as pin

    plant = Plant(arm.perturbed(1.5, payload=3.0, viscous=0.7, coulomb=2.0))
    q0, v0 = np.array([0.3, -0.5, 0.8]), np.array([0.4, -1.0, 0.2])
    plant.reset(q0, v0)
    plant.configure(1e-5)
    i0 = plant.holding_current()
    plant.reset(q0, v0, i0)
    tau = plant._torques(plant.i, plant.v)  # the joint torque of that current
    acc = pin.aba(plant.robot.model, plant.robot.model.createData(), q0, v0, np.array(tau))
    assert np.max(np.abs(acc)) < 1e-11 * np.max(np.abs(i0))


def test_a_trip_that_starts_held_stays_still_under_its_holding_command(arm: RobotModel) -> None:
    """The torque drive commanded g(q0) settles to the holding current: started there, the
    arm does not move (to round-off); started with zero current it sags for L/R."""
    from smcvel_pin.control import ConstantCommand
    from smcvel_pin.sim import PaperReference, SimulationSettings, simulate

    q0 = [0.3, -0.5, 0.8]
    hold = ConstantCommand(3, _paper_gravity(np.array(q0)).tolist())
    still, sag = (
        simulate(
            Plant(arm),
            hold,
            PaperReference(),
            SimulationSettings(duration=0.01, initial_current=start),
            q0=q0,
            loop="python",
        )
        for start in ("holding", "zero")
    )
    assert np.max(np.abs(still.log.v)) < 1e-9
    assert np.max(np.abs(sag.log.v)) > 1e-3  # about g·L/R / M: millimetres per second


def test_the_ideal_drive_has_no_holding_current(arm: RobotModel) -> None:
    from smcvel_pin.control import ConstantCommand
    from smcvel_pin.sim import PaperReference, SimulationSettings, simulate

    plant = Plant(arm, drive=Drive("ideal"))
    plant.configure(1e-5)
    with pytest.raises(SmcvelError, match="the ideal drive has no motor"):
        plant.holding_current()
    # a trip asked to start held runs as with zero current: there is no current to set
    runs = [
        simulate(
            Plant(arm, drive=Drive("ideal")),
            ConstantCommand(3, [1.0, 0.0, 0.0]),
            PaperReference(),
            SimulationSettings(duration=0.002, initial_current=start),
        ).metrics
        for start in ("holding", "zero")
    ]
    assert runs[0] == runs[1]


def test_a_plant_pickled_by_the_previous_version_steps_through_the_check() -> None:
    """Before, configure() bound the integrator to the instance's ``step``; such a pickle
    must not shadow the checked step."""
    from smcvel_pin.exceptions import DimensionError

    plant = Plant(load_robot("paper"))
    plant.configure(1e-5, "rk4")
    state = plant.__getstate__()
    state["step"] = state.pop("_advance")
    old = Plant.__new__(Plant)
    old.__setstate__(state)
    assert "step" not in vars(old)
    with pytest.raises(DimensionError, match="the command has 2 entries"):
        old.step([0.0, 0.0])
    old.step([0.0, 0.0, 0.0])
