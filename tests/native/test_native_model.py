"""The model rebuilt from numbers in C++: rnea, aba and g(q) equal Python pinocchio's bit for
bit (what makes the native loop's numbers the Python loop's)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from nativeutil import needs_native

from smcvel_pin import RobotModel
from smcvel_pin.exceptions import NativeUnavailableError
from smcvel_pin.sim import native

pytestmark = needs_native


def models(robot: RobotModel) -> list[RobotModel]:
    """The nominal model, the paper's perturbation (×1.5, 3 kg payload) with rotor armature."""
    return [robot, robot.perturbed(1.5, payload=3.0, armature=2e-4)]


@pytest.mark.parametrize("name", ["arm", "ur5", "panda"])
def test_rnea_aba_gravity_are_bit_identical(name: str, request: pytest.FixtureRequest) -> None:
    rng = np.random.default_rng(7)
    for robot in models(request.getfixturevalue(name)):
        model, data = robot.model, robot.model.createData()
        nm = native.native_model(model)
        assert nm.nv == model.nv
        for _ in range(20):
            q, v, a = (rng.uniform(-2.0, 2.0, model.nv) for _ in range(3))
            tau = pin.rnea(model, data, q, v, a).copy()
            np.testing.assert_array_equal(nm.rnea(q, v, a), tau)
            np.testing.assert_array_equal(nm.aba(q, v, tau), pin.aba(model, data, q, v, tau))
            np.testing.assert_array_equal(
                nm.gravity(q), pin.computeGeneralizedGravity(model, data, q)
            )


def test_model_arrays_shapes(arm: RobotModel) -> None:
    arrays = native.model_arrays(arm.model)
    assert arrays["parents"].tolist() == [0, 1, 2]
    assert arrays["rotations"].shape == (3, 3, 3) and arrays["gravity"].shape == (6,)
    assert all(a.flags.c_contiguous for a in arrays.values())


def test_a_joint_without_native_form_is_named() -> None:
    model = pin.Model()
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(NativeUnavailableError, match="JointModelSpherical"):
        native.model_arrays(model)


def test_nan_propagates_no_fast_math(arm: RobotModel) -> None:
    info = native.build_info()
    assert info is not None and info["fast_math"] is False and info["fma"] is False
    assert info["pinocchio_version"] == pin.__version__ == "4.1.0"
    assert "-ffp-contract=off" in info["cxx_flags"] and "march=native" not in info["cxx_flags"]
    nm = native.native_model(arm.model)
    assert np.isnan(nm.aba(np.zeros(3), np.array([0.0, np.nan, 0.0]), np.zeros(3))).any()


def test_floor_loop_is_the_python_loop(arm: RobotModel) -> None:
    """The benchmarks' C++ floor: rnea on the nominal, aba on the true plant, Euler."""
    truth = arm.perturbed(1.5, payload=3.0)
    n_nom, n_true = native.native_model(arm.model), native.native_model(truth.model)
    q, v, a, h = np.zeros(3), np.zeros(3), np.array([0.3, -0.2, 0.1]), 1e-4
    qn, vn = native._native.floor_loop(n_nom, n_true, h, 200, q, v, a)
    dn, dt = arm.model.createData(), truth.model.createData()
    for _ in range(200):
        tau = pin.rnea(arm.model, dn, q, v, a)
        acc = pin.aba(truth.model, dt, q, v, tau)
        v = v + h * acc
        q = q + h * v
    np.testing.assert_array_equal(qn, q)
    np.testing.assert_array_equal(vn, v)
