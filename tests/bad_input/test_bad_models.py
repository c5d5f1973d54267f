"""Family 3 of the bad-input battery: models that are not physical, or not fixed-base arms
of one-degree-of-freedom joints, give a ModelError that names the link or joint."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from badutil import PAPER_URDF, sub, urdf_variant

from smcvel_pin import InvalidInputError, RobotModel, load_robot
from smcvel_pin.exceptions import ModelError

URDF_CASES = {
    "mass zero with an inertia": (
        sub(r'mass value="[^"]*"', 'mass value="0"'),
        "link 'link3' has mass 0 but a rotational inertia",
    ),
    "mass negative": (
        sub(r'mass value="[^"]*"', 'mass value="-5"'),
        "link 'link3' has mass -5 kg; a mass must be > 0",
    ),
    "mass not a number": (
        sub(r'mass value="[^"]*"', 'mass value="1OO"'),
        "link 'link3': mass = '1OO' is not a finite number",
    ),
    "mass nan": (sub(r'mass value="[^"]*"', 'mass value="nan"'), "mass = 'nan' is not a finite"),
    "massless on a moving joint": (
        lambda s: sub(r'mass value="[^"]*"', 'mass value="0"')(
            sub(r'iyy="[^"]*"', 'iyy="0"')(
                sub(r'izz="[^"]*"', 'izz="0"')(sub(r'ixx="[^"]*"', 'ixx="0"')(s))
            )
        ),
        "link 'link3' has mass 0 but joint 'joint3' moves it",
    ),
    "inertia not positive definite": (
        sub(r'izz="[^"]*"', 'izz="-0.08"'),
        "link 'link3' has an inertia that is not physical: principal moments (-0.08",
    ),
    "inertia off the diagonal": (
        sub(r'ixy="[^"]*"', 'ixy="0.5"'),
        "link 'link3' has an inertia that is not physical",
    ),
    "triangle inequality": (
        sub(r'ixx="[^"]*"', 'ixx="1.0"'),
        "breaking the triangle inequality",
    ),
    "inertia term missing": (sub(r'iyz="[^"]*"', ""), "link 'link3': inertia iyz is missing"),
    "no inertia element": (sub(r"<inertia [^>]*/>", ""), "link 'link3' has an <inertial> without"),
}


@pytest.mark.parametrize("case", list(URDF_CASES))
def test_a_link_that_is_not_physical(tmp_path: Path, case: str, capfd) -> None:  # type: ignore[no-untyped-def]
    edit, what = URDF_CASES[case]
    path = urdf_variant(tmp_path, "arm", edit)
    with pytest.raises(ModelError) as info:
        load_robot(path)
    assert what in str(info.value)
    assert str(path) in str(info.value)
    assert capfd.readouterr().err == ""  # refused before Pinocchio prints a C++ warning


@pytest.mark.parametrize(
    ("kind", "what"),
    [
        ("floating", "joint 'joint1' is 'floating': a floating base is not supported"),
        ("planar", "joint 'joint1' is 'planar'"),
        ("continuous", "joint 'joint1' of model 'dd3dof' is a 'continuous'"),
    ],
)
def test_a_joint_that_is_not_one_degree_of_freedom(tmp_path: Path, kind: str, what: str) -> None:
    old = '<joint name="joint1" type="revolute">'
    path = urdf_variant(
        tmp_path, kind, lambda s: s.replace(old, f'<joint name="joint1" type="{kind}">'), whole=True
    )
    with pytest.raises(ModelError, match=what.replace("(", r"\(")):
        load_robot(path)


def test_a_floating_base_is_called_so() -> None:
    model = pin.buildModelFromUrdf(str(PAPER_URDF), pin.JointModelFreeFlyer())
    with pytest.raises(ModelError) as info:
        RobotModel(model)
    message = str(info.value)
    assert "has a floating base (its joint 'root_joint'" in message
    assert "continuous" not in message


def test_a_spherical_joint_is_named() -> None:
    model = pin.Model()
    model.name = "ball"
    j = model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "shoulder")
    model.appendBodyToJoint(j, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    with pytest.raises(ModelError, match="joint 'shoulder' of model 'ball' is a spherical joint"):
        RobotModel(model)


def test_a_mass_matrix_that_is_singular_is_refused_at_load() -> None:
    model = pin.Model()
    model.name = "stick"
    j = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "spin")
    # a point mass on the axis: no inertia about it, M(q) = 0
    model.appendBodyToJoint(j, pin.Inertia(1.0, np.zeros(3), np.zeros((3, 3))), pin.SE3.Identity())
    model.addBodyFrame("stick_link", j, pin.SE3.Identity(), 0)
    with pytest.raises(ModelError) as info:
        RobotModel(model, name="stick")
    message = str(info.value)
    assert "the mass matrix M(q) is not positive definite" in message
    assert "joint 'spin' (link 'stick_link')" in message


def test_a_negative_mass_in_code_is_refused() -> None:
    model = pin.Model()
    model.name = "neg"
    j = model.addJoint(0, pin.JointModelRY(), pin.SE3.Identity(), "hinge")
    model.appendBodyToJoint(j, pin.Inertia(-2.0, np.zeros(3), np.eye(3)), pin.SE3.Identity())
    model.addBodyFrame("arm_link", j, pin.SE3.Identity(), 0)
    with pytest.raises(ModelError, match=r"link 'arm_link' \(moved by joint 'hinge'\) has mass -2"):
        RobotModel(model)


def test_a_file_that_is_not_xml(tmp_path: Path) -> None:
    path = tmp_path / "garbage.urdf"
    path.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ModelError, match=r"garbage\.urdf' could not be parsed"):
        load_robot(path)


def test_model_errors_are_input_errors_and_the_shipped_arms_load() -> None:
    assert issubclass(ModelError, InvalidInputError)
    for name in ("dd3dof", "ur5", "panda"):  # massless links on fixed joints are fine
        assert load_robot(name).nv >= 3
