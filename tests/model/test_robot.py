"""RobotModel: the paper's closed forms, rigid-body identities, perturbed plants, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from smcvel_pin import RobotModel, load_robot
from smcvel_pin.exceptions import (
    DimensionError,
    InvalidInputError,
    ModelNotFoundError,
    SmcvelError,
    UnknownNameError,
)
from smcvel_pin.model.robots import example_robot_names, paper_arm_urdf

G = 9.81


def paper_M(q: np.ndarray) -> np.ndarray:
    """Sec. VIII-A, with 1.67 -> 5/3, 0.33 -> 1/3 and the missing M33 = 1/3."""
    _, q2, q3 = q
    c2, c3, c23 = np.cos(q2), np.cos(q3), np.cos(q2 + q3)
    m11 = 4 + 3 * c2 + c23 + c3
    m12 = 5 / 3 + 1.5 * c2 + 0.5 * c23 + c3
    m13 = 1 / 3 + 0.5 * c23 + 0.5 * c3
    m22 = 5 / 3 + c3
    m23 = 1 / 3 + 0.5 * c3
    m33 = 1 / 3
    return np.array([[m11, m12, m13], [m12, m22, m23], [m13, m23, m33]])


def paper_g(q: np.ndarray) -> np.ndarray:
    q1, q2, q3 = q
    c1, c12, c123 = np.cos(q1), np.cos(q1 + q2), np.cos(q1 + q2 + q3)
    return G * np.array([25 * c1 + 15 * c12 + 5 * c123, 15 * c12 + 5 * c123, 5 * c123])


def paper_M_printed(q: np.ndarray) -> np.ndarray:
    """The matrix exactly as printed (two-decimal rounding)."""
    M = paper_M(q)
    M[0, 1] = M[1, 0] = M[0, 1] - 5 / 3 + 1.67
    M[1, 1] += 1.67 - 5 / 3
    for i, j in [(0, 2), (2, 0), (1, 2), (2, 1)]:
        M[i, j] += 0.33 - 1 / 3
    M[2, 2] = 0.33
    return M


angles = st.floats(-np.pi, np.pi, allow_nan=False)
q3 = arrays(np.float64, 3, elements=angles)
v3 = arrays(np.float64, 3, elements=st.floats(-8, 8, allow_nan=False))


@given(q=q3)
@settings(max_examples=200, deadline=None)
def test_mass_matrix_and_gravity_match_the_paper(arm: RobotModel, q: np.ndarray) -> None:
    np.testing.assert_allclose(arm.mass_matrix(q), paper_M(q), atol=1e-12)
    assert np.max(np.abs(arm.mass_matrix(q) - paper_M_printed(q))) <= 0.005
    np.testing.assert_allclose(arm.gravity(q), paper_g(q), atol=1e-10)


def test_arm_geometry(arm: RobotModel) -> None:
    assert arm.nq == arm.nv == 3
    assert arm.joint_names == ("joint1", "joint2", "joint3")
    np.testing.assert_allclose(arm.tool_position(np.zeros(3)), [0.3, 0.0, 0.0], atol=1e-15)
    # joint 1 at +90 deg points the arm straight up
    np.testing.assert_allclose(arm.tool_position([np.pi / 2, 0, 0]), [0, 0, 0.3], atol=1e-15)
    np.testing.assert_allclose(arm.link_masses, [100.0, 100.0, 100.0])


@given(q=q3)
@settings(max_examples=50, deadline=None)
def test_payload_adds_a_point_mass_beyond_joint_3(arm: RobotModel, q: np.ndarray) -> None:
    m = 3.0
    plant = arm.perturbed(payload=m)
    q1, q2, q3_ = q
    # point at r = 0.1 (cos q1 + cos q12 + cos q123, sin ...) in the vertical plane
    J = 0.1 * np.array(
        [
            [
                -np.sin(q1) - np.sin(q1 + q2) - np.sin(q1 + q2 + q3_),
                -np.sin(q1 + q2) - np.sin(q1 + q2 + q3_),
                -np.sin(q1 + q2 + q3_),
            ],
            [
                np.cos(q1) + np.cos(q1 + q2) + np.cos(q1 + q2 + q3_),
                np.cos(q1 + q2) + np.cos(q1 + q2 + q3_),
                np.cos(q1 + q2 + q3_),
            ],
        ]
    )
    np.testing.assert_allclose(plant.mass_matrix(q) - arm.mass_matrix(q), m * J.T @ J, atol=1e-12)
    np.testing.assert_allclose(plant.gravity(q) - arm.gravity(q), m * G * J[1], atol=1e-11)


def test_inertia_scale_scales_M_C_and_g(arm: RobotModel, rng: np.random.Generator) -> None:
    plant = arm.perturbed(inertia_scale=1.5)
    for _ in range(20):
        q, v = rng.uniform(-3, 3, 3), rng.uniform(-5, 5, 3)
        np.testing.assert_allclose(plant.mass_matrix(q), 1.5 * arm.mass_matrix(q), rtol=1e-13)
        np.testing.assert_allclose(
            plant.coriolis_matrix(q, v), 1.5 * arm.coriolis_matrix(q, v), rtol=1e-12, atol=1e-13
        )
        np.testing.assert_allclose(plant.gravity(q), 1.5 * arm.gravity(q), rtol=1e-12, atol=1e-12)


def test_per_link_scale_and_original_untouched(arm: RobotModel) -> None:
    before = arm.mass_matrix([0.3, 0.2, 0.1])
    plant = arm.perturbed(inertia_scale=[1.0, 2.0, 0.5], payload=3.0, armature=2e-4)
    np.testing.assert_allclose(plant.link_masses, [100.0, 200.0, 53.0])
    np.testing.assert_allclose(plant.armature, [2e-4] * 3)
    np.testing.assert_array_equal(arm.mass_matrix([0.3, 0.2, 0.1]), before)
    np.testing.assert_allclose(arm.link_masses, [100.0] * 3)
    assert plant.perturbation is not None and plant.perturbation.payload == 3.0
    # armature adds to the diagonal of M exactly
    q = np.array([0.3, -0.4, 1.1])
    np.testing.assert_allclose(
        plant.mass_matrix(q) - arm.perturbed([1.0, 2.0, 0.5], 3.0).mass_matrix(q),
        np.diag([2e-4] * 3),
        atol=1e-14,
    )


def test_random_perturbation_is_seeded_and_in_range(arm: RobotModel) -> None:
    a = arm.randomly_perturbed(0.5, seed=7)
    b = arm.randomly_perturbed(0.5, seed=7)
    c = arm.randomly_perturbed(0.5, seed=8)
    assert a.perturbation is not None and b.perturbation is not None and c.perturbation
    assert a.perturbation.inertia_scale == b.perturbation.inertia_scale
    assert a.perturbation.inertia_scale != c.perturbation.inertia_scale
    assert all(0.5 <= k <= 1.5 for k in a.perturbation.inertia_scale)
    np.testing.assert_allclose(a.link_masses, 100.0 * np.array(a.perturbation.inertia_scale))


def _identities(robot: RobotModel, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> None:
    M = robot.mass_matrix(q)
    C = robot.coriolis_matrix(q, v)
    g = robot.gravity(q)
    tau = robot.inverse_dynamics(q, v, a)
    scale = 1.0 + np.abs(tau).max()
    # RNEA = M a + C v + g
    np.testing.assert_allclose(tau, M @ a + C @ v + g, atol=1e-10 * scale)
    np.testing.assert_allclose(robot.nonlinear_effects(q, v), C @ v + g, atol=1e-10 * scale)
    # ABA inverts RNEA
    np.testing.assert_allclose(robot.forward_dynamics(q, v, tau), a, atol=1e-8 * (1 + abs(a).max()))
    # eq. 3: Mdot = C + C^T, Mdot by central differences along v
    eps = 1e-6
    Mdot = (robot.mass_matrix(q + eps * v) - robot.mass_matrix(q - eps * v)) / (2 * eps)
    np.testing.assert_allclose(Mdot, C + C.T, atol=1e-6 * (1 + np.abs(Mdot).max()))
    # eq. 2: x^T (Mdot/2 - C) x = 0 for all x, i.e. Mdot - 2C is skew
    S = Mdot - 2 * C
    np.testing.assert_allclose(S, -S.T, atol=1e-6 * (1 + np.abs(S).max()))
    x = np.linspace(-1.0, 2.0, robot.nv)
    assert abs(x @ (0.5 * Mdot - C) @ x) < 1e-6 * (1 + np.abs(Mdot).max())
    # M symmetric positive definite
    np.testing.assert_array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0


@given(q=q3, v=v3, a=v3)
@settings(max_examples=100, deadline=None)
def test_identities_paper_arm(arm: RobotModel, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> None:
    _identities(arm, q, v, a)
    _identities(arm.perturbed(1.5, 3.0, 2e-4), q, v, a)


@pytest.mark.parametrize("name", ["ur5", "panda"])
@given(seed=st.integers(0, 2**32 - 1))
@settings(max_examples=30, deadline=None)
def test_identities_example_robots(name: str, seed: int, request: pytest.FixtureRequest) -> None:
    robot = request.getfixturevalue(name)
    rng = np.random.default_rng(seed)
    n = robot.nv
    _identities(robot, rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.uniform(-5, 5, n))


def test_example_robots_load_as_arms() -> None:
    for name in example_robot_names():
        robot = load_robot(name)
        assert robot.nq == robot.nv >= 6, name
        assert robot.visual_model is not None and len(robot.visual_model.geometryObjects) > 0
    panda = load_robot("panda")
    assert panda.nv == 7 and all("finger" not in j for j in panda.joint_names)


def test_payload_on_an_example_robot(ur5: RobotModel) -> None:
    plant = ur5.perturbed(payload=2.0)
    assert plant.link_masses.sum() == pytest.approx(ur5.link_masses.sum() + 2.0)
    q = np.array([0.1, -1.0, 1.2, 0.3, 0.5, 0.0])
    assert plant.potential_energy(q) - ur5.potential_energy(q) == pytest.approx(
        2.0 * G * ur5.tool_position(q)[2], rel=1e-10, abs=1e-10
    )


@pytest.mark.parametrize(
    ("call", "error", "text"),
    [
        (
            lambda r: r.mass_matrix([0.0, 0.0]),
            DimensionError,
            "q has 2 entries, the model has nq = 3",
        ),
        (lambda r: r.gravity([0.0, np.nan, 0.0]), InvalidInputError, "q[1] = nan is not finite"),
        (lambda r: r.coriolis_matrix([0, 0, 0], [1, 2]), DimensionError, "v has 2 entries"),
        (
            lambda r: r.inverse_dynamics([0, 0, 0], [0, 0, 0], [1]),
            DimensionError,
            "a has 1 entries",
        ),
        (
            lambda r: r.forward_dynamics([0, 0, 0], [0, 0, 0], np.ones(4)),
            DimensionError,
            "tau has 4",
        ),
        (
            lambda r: r.forward_dynamics([0, 0, 0], [0, 0, 0], [np.inf, 0, 0]),
            InvalidInputError,
            "tau[0]",
        ),
        (
            lambda r: r.perturbed(payload=-1.0),
            InvalidInputError,
            "payload = -1.0 kg is not allowed",
        ),
        (lambda r: r.perturbed(inertia_scale=-0.5), InvalidInputError, "inertia_scale = -0.5"),
        (
            lambda r: r.perturbed(inertia_scale=[1, 1]),
            DimensionError,
            "inertia_scale has 2 entries",
        ),
        (
            lambda r: r.perturbed(inertia_scale=[1, 0, 1]),
            InvalidInputError,
            "inertia_scale[1] = 0.0",
        ),
        (lambda r: r.perturbed(armature=-1e-4), InvalidInputError, "armature = -0.0001"),
        (lambda r: r.randomly_perturbed(1.2), InvalidInputError, "spread = 1.2"),
    ],
)
def test_bad_input_is_named(arm: RobotModel, call, error, text: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(error, match=text.replace("[", r"\[").replace("]", r"\]")):
        call(arm)


def test_missing_files_and_names() -> None:
    with pytest.raises(ModelNotFoundError, match="does not exist"):
        load_robot("/nonexistent/robot.urdf")
    with pytest.raises(UnknownNameError, match="unknown robot 'talos'; known: dd3dof, panda, ur10"):
        load_robot("talos")
    with pytest.raises(UnknownNameError, match="tool frame 'nope'"):
        load_robot(paper_arm_urdf(), tool_frame="nope")
    with pytest.raises(SmcvelError):
        load_robot("")


def test_continuous_joints_are_refused(tmp_path) -> None:  # type: ignore[no-untyped-def]
    urdf = tmp_path / "c.urdf"
    urdf.write_text(
        '<robot name="c"><link name="a"/><link name="b"><inertial><mass value="1"/>'
        '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'
        '<joint name="j" type="continuous"><parent link="a"/><child link="b"/>'
        '<axis xyz="0 0 1"/></joint></robot>'
    )
    with pytest.raises(InvalidInputError, match="nq = 2 but nv = 1"):
        load_robot(urdf)
