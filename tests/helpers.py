"""Small models and references shared by the tests."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import pytest

from smcvel_pin import RobotModel
from smcvel_pin.sim import native

#: CI sets SMCVEL_REQUIRE_NATIVE=1: there a missing extension fails the tests, not skips them
REQUIRED = os.environ.get("SMCVEL_REQUIRE_NATIVE", "") == "1"

#: Skips a test of the native loop when the extension is not built (but not on CI)
needs_native = pytest.mark.skipif(
    not native.available() and not REQUIRED,
    reason=f"the native loop is off: {native.unavailable_reason()}",
)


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


def gravity_pd(nominal: RobotModel, kv: float = 40.0) -> Any:
    """A study's controller factory (``type = "helpers:gravity_pd"``): a user's own
    controller, with no native form."""
    from smcvel_pin.control import FloatController

    class GravityPD(FloatController):
        def step(self, t, q, v, qa, va, ref):  # type: ignore[no-untyped-def]
            g = nominal.gravity(qa).tolist()
            return [g[j] + kv * (ref[j] - v[j]) for j in range(self.nv)]

    return GravityPD(nominal.nv)
