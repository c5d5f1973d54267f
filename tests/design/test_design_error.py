"""The modelling error f (eq. 28) for this library's plant, and the plant family adapter."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from smcvel_pin import InvalidInputError, MotorParameters, RobotModel
from smcvel_pin.design import ModellingError, PlantFamily, design_study, plant_family
from smcvel_pin.design.uncertainty import TruePlant
from smcvel_pin.model.motor import Drive
from smcvel_pin.studies import Normal, Study, prepare
from smcvel_pin.studies.plan import RunPoint
from smcvel_pin.studies.runner import _objects

WIDE = design_study(
    inertia_scale=(0.5, 1.5), payload=(0.0, 10.0), motor_spread=0.2, viscous=(0, 1), coulomb=(0, 2)
)


def _motion(rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    return rng.normal(size=3), rng.normal(size=3), 5 * rng.normal(size=3), 20 * rng.normal(size=3)


def test_command_reproduces_the_motion_in_the_simulated_plant(arm, rng):
    """τ_cmd from the inversion, fed to the simulated plant (drive, motor, rigid body) from
    the consistent current, gives the motion's acceleration: the inversion is exact."""
    family = PlantFamily(arm, WIDE)
    true = family.plant(rng.random(family.dimension))
    me = ModellingError(arm, true)
    q, v, a, jerk = _motion(rng)
    h = 1e-7
    now = me.evaluate(q, v, a, jerk)
    later = me.evaluate(q + h * v + h * h / 2 * a, v + h * a + h * h / 2 * jerk, a + h * jerk, jerk)
    plant = true.plant()
    model = pin.Model(true.robot.model)
    model.armature = true.robot.armature + true.motor.for_joints(3).rotor_inertia
    data = model.createData()
    m = true.motor.for_joints(3)
    km_i = pin.rnea(model, data, q, v, a) + (m.friction + model.damping) * v
    km_i += model.friction * np.sign(v)
    plant.reset(q, v, km_i / m.torque_constant)
    plant.configure(h, "rk4")
    plant.step(list(0.5 * (now.tau_cmd + later.tau_cmd)))
    acc = (np.array(plant.v) - v) / h
    np.testing.assert_allclose(acc, a + h / 2 * jerk, rtol=1e-5, atol=1e-5)
    # f = a_cmd − q̈ with a_cmd the acceleration the nominal model reads in τ_cmd (eq. 30)
    a_cmd = pin.aba(arm.model, arm.model.createData(), q, v, now.tau_cmd)
    np.testing.assert_allclose(now.f, a_cmd - a, rtol=1e-12, atol=1e-9)


def _rigid_only(arm: RobotModel, scale: float, payload: float) -> TruePlant:
    """A plant whose only uncertainty is rigid-body: calibrated, lag-free, frictionless motor."""
    motor = MotorParameters(inductance=1e-12, rotor_inertia=0.0, friction=0.0)
    robot = arm.perturbed(scale, payload)
    return TruePlant(robot, motor, Drive(nominal_motor=motor), np.zeros(1), {})


def test_rigid_body_part_is_eq_27(arm, rng):
    """With an ideal motor, M̂ f = ΔM q̈ + ΔC q̇ + Δg = RNEA′ − RNEÂ (eq. 27, d = 0)."""
    true = _rigid_only(arm, 1.5, 3.0)
    me = ModellingError(arm, true)
    q, v, a, jerk = _motion(rng)
    f = me.evaluate(q, v, a, jerk).f
    h = true.robot.inverse_dynamics(q, v, a) - arm.inverse_dynamics(q, v, a)
    np.testing.assert_allclose(arm.mass_matrix(q) @ f, h, rtol=1e-9, atol=1e-9)
    # a uniform scale k without payload: M′ = k M̂, so the loop gains are 1/k
    np.testing.assert_allclose(
        ModellingError(arm, _rigid_only(arm, 1.5, 0.0)).loop_gains(q), 1 / 1.5, rtol=1e-12
    )


def test_eq34_derivative_against_finite_differences(arm, rng):
    """∂f/∂q̇ (eq. 34) equals central differences of f when the current lag is negligible."""
    family = PlantFamily(arm, design_study(inertia_scale=(0.5, 1.5), payload=(0, 10)))
    true = family.plant(rng.random(family.dimension))
    true = true._replace(motor=MotorParameters(inductance=1e-9), drive=Drive())
    me = ModellingError(arm, true)
    q, v, a, jerk = _motion(rng)
    eps = 1e-6
    fd = np.column_stack(
        [
            (me.evaluate(q, v + eps * e, a, jerk).f - me.evaluate(q, v - eps * e, a, jerk).f)
            / (2 * eps)
            for e in np.eye(3)
        ]
    )
    np.testing.assert_allclose(me.evaluate(q, v, a, jerk).jacobian, fd, rtol=1e-5, atol=1e-6)


def test_voltage_drive_and_limits_are_refused(arm):
    family = PlantFamily(arm, WIDE)
    true = family.plant(np.zeros(family.dimension))
    with pytest.raises(InvalidInputError, match="torque drive"):
        ModellingError(arm, true._replace(drive=Drive("voltage")))
    with pytest.raises(InvalidInputError, match="voltage_limit"):
        ModellingError(arm, true._replace(drive=Drive("torque", 100.0)))


def test_family_builds_the_plants_the_studies_build(arm, rng):
    """The adapter's plant at x equals the robustness study's plant for the same values."""
    study = Study(
        robot="dd3dof",
        controllers=("id",),
        random={**WIDE.random, "payload_x": {"dist": "uniform", "low": 0.0, "high": 0.05}},
        samples=2,
    )
    family = PlantFamily(arm, study)
    x = rng.random(family.dimension)
    mine = family.plant(x)
    prepared = prepare(study, check=False)
    point = RunPoint(0, 0, 0, 0, "id", 0, mine.values)
    theirs = _objects(prepared, point)[0]
    ours = mine.plant()
    for j in range(1, arm.model.njoints):
        a, b = ours.robot.model.inertias[j], theirs.robot.model.inertias[j]
        assert np.allclose(a.toDynamicParameters(), b.toDynamicParameters(), rtol=1e-14)
    for name in ("armature", "damping", "friction"):
        np.testing.assert_array_equal(
            getattr(ours.robot.model, name), getattr(theirs.robot.model, name)
        )
    assert ours.motor_parameters == theirs.motor_parameters
    assert ours.drive == theirs.drive
    assert set(mine.values) >= {"inertia_scale", "payload", "payload_x", "resistance_scale"}


def test_family_coordinates_and_corners(arm):
    family = plant_family(arm, design_study(inertia_scale=(0.5, 1.5), payload=(0.0, 10.0)))
    assert family.names == ("inertia_scale[0]", "inertia_scale[1]", "inertia_scale[2]", "payload")
    xs = family.sample(40, seed=1)  # 2^4 corners fit in half of 40
    assert xs.shape == (40, 4)
    assert len(family.sample(20, seed=1)) == 20
    assert {tuple(x) for x in xs[:16]} == {tuple(float(b) for b in f"{k:04b}") for k in range(16)}
    assert family.quantities(np.ones(4)) == {
        "inertia_scale[0]": 1.5,
        "inertia_scale[1]": 1.5,
        "inertia_scale[2]": 1.5,
        "payload": 10.0,
    }
    normal = Study(controllers=("id",), random={"payload": Normal(3.0, 1.0, min=0.0)})
    lo, hi = PlantFamily(arm, normal).describe()["coordinates"]["payload"]
    assert (lo, hi) == (0.0, 6.0)  # truncated below, mean + 3 std above


def test_degenerate_and_empty_sets_are_refused(arm):
    with pytest.raises(InvalidInputError, match="single plant"):
        plant_family(arm, design_study())
    with pytest.raises(InvalidInputError, match="single plant"):
        plant_family(arm, design_study(payload=(3.0, 3.0)))
    with pytest.raises(InvalidInputError, match="empty range"):
        design_study(payload=(10.0, 0.0))
    with pytest.raises(InvalidInputError, match="must be a Study"):
        plant_family(arm, 3.0)
