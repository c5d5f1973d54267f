"""Shared fixtures: models are loaded once per session (loading meshes is the slow part)."""

from __future__ import annotations

import numpy as np
import pytest

from smcvel_pin import RobotModel


@pytest.fixture(scope="session")
def arm() -> RobotModel:
    return RobotModel.paper_arm()


@pytest.fixture(scope="session")
def ur5() -> RobotModel:
    return RobotModel.example_robot("ur5")


@pytest.fixture(scope="session")
def panda() -> RobotModel:
    return RobotModel.example_robot("panda")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


def rotor(inertia: float = 1.0) -> RobotModel:
    """One revolute joint about the vertical axis (no gravity torque), body inertia [kg m^2]."""
    import pinocchio as pin

    model = pin.Model()
    model.name = "rotor"
    j = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "rotor_joint")
    model.appendBodyToJoint(
        j, pin.Inertia(1.0, np.zeros(3), np.diag([inertia, inertia, inertia])), pin.SE3.Identity()
    )
    model.addBodyFrame("rotor_body", j, pin.SE3.Identity(), 0)
    return RobotModel(model, name="rotor")
