"""Every arm on the shelf: each fixed-base arm of example-robot-data loads and runs a short
SMC trip on the Python and native loops, bit for bit, or is refused with its reason.

The robots folder of example-robot-data 6.x holds 72 URDFs (``find robots -name
'*.urdf'``). :data:`FIXED_BASE_ARMS` are the fixed-base arms among them (one or more
serial chains bolted to the ground); :data:`NOT_ARMS` the rest, with the reason they are
not run: a floating base (legged robots, humanoids, flying robots), a wheeled base, or no
arm at all (a hand, a drone). The joints that mimic another (a gripper's second finger)
are locked. An arm that is refused is listed in :data:`REFUSED` with the
text its error must carry, so that the table changes only on purpose.
"""

from __future__ import annotations

from xml.etree import ElementTree

import numpy as np
import pytest
from helpers import needs_native
from native.nativeutil import assert_same

from smcvel_pin import Plant, load_robot
from smcvel_pin.control import SlidingModeCompensatedController, SlidingModeGains, VelocityGains
from smcvel_pin.exceptions import ModelError, SimulationStoppedError
from smcvel_pin.model.robots import example_robot_data_dir
from smcvel_pin.sim import SimulationSettings, SinusoidReference, simulate

#: The fixed-base arms of example-robot-data (paths below its robots folder).
FIXED_BASE_ARMS = (
    "asr_twodof_description/urdf/TwoDofs.urdf",
    "baxter_description/urdf/baxter.urdf",
    "double_pendulum_description/urdf/double_pendulum.urdf",
    "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
    "double_pendulum_description/urdf/double_pendulum_simple.urdf",
    "finger_edu_description/robots/finger_edu.urdf",
    "kinova_description/robots/kinova.urdf",
    "panda_description/urdf/panda.urdf",
    "panda_description/urdf/panda_collision.urdf",
    "so_arm_description/urdf/so100.urdf",
    "so_arm_description/urdf/so101.urdf",
    "talos_data/robots/talos_left_arm.urdf",
    "ur_description/urdf/ur10_joint_limited_robot.urdf",
    "ur_description/urdf/ur10_robot.urdf",
    "ur_description/urdf/ur3.urdf",
    "ur_description/urdf/ur3_gripper.urdf",
    "ur_description/urdf/ur3_joint_limited_robot.urdf",
    "ur_description/urdf/ur3_robot.urdf",
    "ur_description/urdf/ur5_gripper.urdf",
    "ur_description/urdf/ur5_joint_limited_robot.urdf",
    "ur_description/urdf/ur5_robot.urdf",
    "xarm_description/urdf/xarm7.urdf",
    "z1_description/urdf/z1.urdf",
)

#: Fixed-base arms that are refused, and what their error says.
REFUSED = {
    "double_pendulum_description/urdf/double_pendulum_continuous.urdf": "'continuous'",
    "kinova_description/robots/kinova.urdf": "'continuous'",
    "ur_description/urdf/ur3.urdf": "could not be parsed",  # no robot name: not a URDF
}

_FLOATING = "floating base"
#: The other URDFs of the folder, and why they are not fixed-base arms.
NOT_ARMS = {
    "a1_description/urdf/a1.urdf": _FLOATING + " (quadruped)",
    "alex_description/urdf/alex_nub_hands.urdf": _FLOATING + " (humanoid upper body)",
    "alex_description/urdf/alex_psyonic_hands.urdf": _FLOATING + " (humanoid upper body)",
    "alex_description/urdf/alex_sake_hands.urdf": _FLOATING + " (humanoid upper body)",
    "alexander_description/urdf/alexander_v1.lowerBodyOnly.urdf": _FLOATING + " (legs)",
    "allegro_hand_description/urdf/allegro_left_hand.urdf": "no arm (a hand)",
    "allegro_hand_description/urdf/allegro_right_hand.urdf": "no arm (a hand)",
    "anymal_b_simple_description/robots/anymal-kinova.urdf": _FLOATING + " (quadruped)",
    "anymal_b_simple_description/robots/anymal.urdf": _FLOATING + " (quadruped)",
    "anymal_c_simple_description/urdf/anymal.urdf": _FLOATING + " (quadruped)",
    "b1_description/urdf/b1-z1.urdf": _FLOATING + " (quadruped with an arm)",
    "b1_description/urdf/b1.urdf": _FLOATING + " (quadruped)",
    "bolt_description/robots/bolt.urdf": _FLOATING + " (biped)",
    "borinot_description/urdf/borinot_flying_arm_2.urdf": _FLOATING + " (aerial manipulator)",
    "centauro_description/urdf/centauro.urdf": _FLOATING + " (legged, wheeled)",
    "g1_description/urdf/g1_29dof_rev_1_0.urdf": _FLOATING + " (humanoid)",
    "g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf": _FLOATING + " (humanoid)",
    "go1_description/urdf/go1.urdf": _FLOATING + " (quadruped)",
    "go2_description/urdf/go2.urdf": _FLOATING + " (quadruped)",
    "hector_description/robots/quadrotor_base.urdf": _FLOATING + ", no arm (quadrotor)",
    "hextilt_description/urdf/hextilt_flying_arm_5.urdf": _FLOATING + " (aerial manipulator)",
    "human_description/robots/human.urdf": _FLOATING + " (human body)",
    "hyq_description/robots/hyq_no_sensors.urdf": _FLOATING + " (quadruped)",
    "icub_description/robots/icub.urdf": _FLOATING + " (humanoid)",
    "icub_description/robots/icub_reduced.urdf": _FLOATING + " (humanoid)",
    "iris_description/robots/iris.urdf": _FLOATING + ", no arm (quadrotor)",
    "iris_description/robots/iris_simple.urdf": _FLOATING + ", no arm (quadrotor)",
    "laikago_description/urdf/laikago.urdf": _FLOATING + " (quadruped)",
    "pr2_description/urdf/pr2.urdf": "wheeled base (mobile manipulator)",
    "quadruped_description/urdf/quadruped.urdf": _FLOATING + " (quadruped)",
    "romeo_description/urdf/romeo.urdf": _FLOATING + " (humanoid)",
    "romeo_description/urdf/romeo_laas_small.urdf": _FLOATING + " (humanoid)",
    "romeo_description/urdf/romeo_small.urdf": _FLOATING + " (humanoid)",
    "simple_humanoid_description/urdf/simple_humanoid.urdf": _FLOATING + " (humanoid)",
    "simple_humanoid_description/urdf/simple_humanoid_classical.urdf": _FLOATING + " (humanoid)",
    "solo_description/robots/solo.urdf": _FLOATING + " (quadruped)",
    "solo_description/robots/solo12.urdf": _FLOATING + " (quadruped)",
    "talos_data/robots/talos_full_v2.urdf": _FLOATING + " (humanoid)",
    "talos_data/robots/talos_full_v2_box.urdf": _FLOATING + " (humanoid)",
    "talos_data/robots/talos_reduced.urdf": _FLOATING + " (humanoid)",
    "talos_data/robots/talos_reduced_box.urdf": _FLOATING + " (humanoid)",
    "talos_data/robots/talos_reduced_corrected.urdf": _FLOATING + " (humanoid)",
    "tiago_description/robots/tiago.urdf": "wheeled base (mobile manipulator)",
    "tiago_description/robots/tiago_dual.urdf": "wheeled base (mobile manipulator)",
    "tiago_description/robots/tiago_no_hand.urdf": "wheeled base (mobile manipulator)",
    "tiago_pro_description/robots/tiago_pro.urdf": "wheeled base (mobile manipulator)",
}

TRIP = SimulationSettings(duration=0.02)


def _name(path: str) -> str:
    return path.split("/")[-1].removesuffix(".urdf")


def test_the_table_covers_every_urdf_of_the_folder() -> None:
    found = {str(p.relative_to(example_robot_data_dir())) for p in _urdfs()}
    listed = set(FIXED_BASE_ARMS) | set(NOT_ARMS)
    assert found == listed, (sorted(found - listed), sorted(listed - found))
    assert not set(FIXED_BASE_ARMS) & set(NOT_ARMS)
    assert set(REFUSED) <= set(FIXED_BASE_ARMS)


def _urdfs() -> list:
    return sorted(example_robot_data_dir().rglob("*.urdf"))


def _mimic_joints(path: str) -> tuple[str, ...]:
    """The joints of the URDF that mimic another (a gripper's second finger): refused
    unless locked (smcvel_pin.model.checks), so the trip locks them."""
    root = ElementTree.parse(example_robot_data_dir() / path).getroot()
    return tuple(
        str(j.get("name"))
        for j in root.iter("joint")
        if j.find("mimic") is not None and j.get("type") != "fixed"
    )


def _setup(path: str):  # type: ignore[no-untyped-def]
    nominal = load_robot(example_robot_data_dir() / path, locked_joints=_mimic_joints(path))
    reference, q0 = SinusoidReference.for_robot(nominal)

    def make():  # type: ignore[no-untyped-def]
        true = nominal.perturbed(1.2, payload=0.2)
        controller = SlidingModeCompensatedController(
            nominal, VelocityGains(kv=60.0, ki=900.0), SlidingModeGains()
        )
        return Plant(true), controller, reference

    return make, q0


def _run(make, q0, loop: str):  # type: ignore[no-untyped-def]
    try:
        return simulate(*make(), TRIP, q0=q0, loop=loop)
    except SimulationStoppedError as exc:
        return exc


@needs_native
@pytest.mark.parametrize(
    "path",
    [
        pytest.param(
            p, id=p.split("/")[-1].removesuffix(".urdf") + ("-refused" if p in REFUSED else "")
        )
        for p in FIXED_BASE_ARMS
    ],
)
def test_every_fixed_base_arm_runs_an_smc_trip_on_both_loops(path: str) -> None:
    if path in REFUSED:
        with pytest.raises(ModelError, match=REFUSED[path]):
            load_robot(example_robot_data_dir() / path)
        return
    make, q0 = _setup(path)
    py, nat = _run(make, q0, "python"), _run(make, q0, "native")
    assert_same(py, nat)
    assert not isinstance(py, Exception), py  # 20 ms of the SMC trip on every arm
    assert np.all(np.isfinite(py.log.v))
