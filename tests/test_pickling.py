"""Models, plants, controllers and settings pickle (studies ship them to other processes):
an object that went through pickle runs the same trip to the last bit."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from smcvel_pin import (
    Drive,
    InverseDynamicsVelocityController,
    MotorParameters,
    PaperExperiment,
    PaperReference,
    Plant,
    RobotModel,
    SimulationSettings,
    SlidingModeCompensatedController,
    simulate,
)
from smcvel_pin.control import ConstantCommand


def roundtrip(obj):  # type: ignore[no-untyped-def]
    return pickle.loads(pickle.dumps(obj))


def test_models_pickle_without_their_meshes(ur5: RobotModel) -> None:
    true = ur5.perturbed(1.2, payload=2.0)
    back = roundtrip(true)
    assert back.perturbation == true.perturbation and back.tool_frame == true.tool_frame
    q = np.linspace(-1, 1, 6)
    np.testing.assert_array_equal(back.mass_matrix(q), true.mass_matrix(q))
    assert len(pickle.dumps(true)) < 100_000  # the meshes stay behind...
    assert back.visual_model is not None  # ...and are reloaded from the URDF when asked


@pytest.mark.parametrize(
    "make",
    [
        lambda arm: SlidingModeCompensatedController.paper(arm, delta=0.01),
        lambda arm: InverseDynamicsVelocityController.paper(arm),
    ],
)
def test_a_pickled_plant_and_controller_run_the_same_trip(arm: RobotModel, make) -> None:  # type: ignore[no-untyped-def]
    settings = SimulationSettings(duration=0.01, log_rate=10_000.0)
    plant = Plant(arm.perturbed(1.5, payload=3.0), MotorParameters(inductance=2e-3), Drive())
    ctrl = make(arm)
    plant.configure(1e-5)  # a configured plant pickles too
    a = simulate(plant, ctrl, PaperReference(), settings)
    b = simulate(roundtrip(plant), roundtrip(ctrl), PaperReference(), settings)
    np.testing.assert_array_equal(a.log.q, b.log.q)
    assert a.metrics == b.metrics
    assert len(pickle.dumps(ctrl)) < 30_000  # Pinocchio's workspace is not shipped


def test_settings_and_experiments_pickle() -> None:
    for obj in (
        SimulationSettings(step=2e-5, duration=0.2),
        PaperExperiment(),
        Drive("voltage", 40.0),
        ConstantCommand(3, 1.0),
    ):
        assert repr(roundtrip(obj)) == repr(obj)
