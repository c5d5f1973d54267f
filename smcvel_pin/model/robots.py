"""Where robots come from: the paper's arm, the arms shipped by example-robot-data, and
URDF files, behind one name resolver, :func:`load_robot`.

example-robot-data 6.x ships URDFs and meshes but no Python module: its folder is found
through the installed distribution (``cmeel.prefix/share/example-robot-data/robots``);
nothing is downloaded.
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._validation import known_keywords
from ..exceptions import InvalidInputError, ModelNotFoundError, UnknownNameError

if TYPE_CHECKING:
    from .robot import RobotModel

#: The paper arm's URDF file name, looked up in the source tree and the installed data.
PAPER_ARM_URDF = "dd3dof.urdf"
#: Names of the paper's arm accepted by :func:`load_robot`.
PAPER_ARM_NAMES = ("dd3dof", "paper")


@dataclass(frozen=True)
class ExampleRobot:
    """An arm shipped by example-robot-data.

    Attributes:
        urdf: path of the URDF below example-robot-data's ``robots`` folder.
        tool_frame: the frame a payload is attached to.
        locked_joints: joints held at zero (grippers), so the model is the arm alone.
    """

    urdf: str
    tool_frame: str
    locked_joints: tuple[str, ...] = ()


#: Arms from example-robot-data known by name.
EXAMPLE_ROBOTS: dict[str, ExampleRobot] = {
    "panda": ExampleRobot(
        "panda_description/urdf/panda.urdf",
        "panda_hand_tcp",
        ("panda_finger_joint1", "panda_finger_joint2"),
    ),
    "ur3": ExampleRobot("ur_description/urdf/ur3_robot.urdf", "tool0"),
    "ur5": ExampleRobot("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "ur10": ExampleRobot("ur_description/urdf/ur10_robot.urdf", "tool0"),
    "xarm7": ExampleRobot("xarm_description/urdf/xarm7.urdf", "link_eef"),
    "z1": ExampleRobot("z1_description/urdf/z1.urdf", "gripperStator", ("jointGripper",)),
}


@known_keywords
def example_robot_names() -> tuple[str, ...]:
    """Names of the example-robot-data arms known by name."""
    return tuple(sorted(EXAMPLE_ROBOTS))


@known_keywords
def robot_names() -> tuple[str, ...]:
    """Every name :func:`load_robot` accepts (besides a path to a .urdf file)."""
    return (PAPER_ARM_NAMES[0], *example_robot_names())


def example_robot_data_dir() -> Path:
    """The ``robots`` folder of the installed example-robot-data (nothing is downloaded)."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise ModelNotFoundError(
            "example-robot-data is not installed; install it with "
            "'pip install example-robot-data' (it ships the URDFs and meshes)"
        ) from exc
    root = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    if not root.is_dir():
        raise ModelNotFoundError(f"example-robot-data is installed but {root} does not exist")
    return root


def paper_arm_urdf() -> Path:
    """Path of ``dd3dof.urdf``, shipped in the package (:mod:`smcvel_pin.data`)."""
    from ..data import shipped_urdf

    return shipped_urdf(PAPER_ARM_URDF)


def _is_urdf(name: Any) -> bool:
    """A path of a URDF file (else a robot's name)."""
    return isinstance(name, Path) or (isinstance(name, str) and name.lower().endswith(".urdf"))


def robot_spec(name: Any, base: str | Path | None = None) -> Any:
    """``name`` as kept in an experiment or a study: a .urdf path made absolute (relative to
    ``base``, default the working folder, so that it means the same file anywhere later),
    anything else unchanged."""
    if _is_urdf(name):
        return str((Path(base or ".") / name).resolve())
    return name


def tool_frame_name(value: Any) -> str | None:
    """A tool frame option: None (the robot's own) or a frame's name."""
    if value is not None and not (isinstance(value, str) and value):
        raise InvalidInputError(f"tool_frame must be a frame's name (or None), got {value!r}")
    return value


@known_keywords
def load_robot(
    name: str | Path, *, tool_frame: str | None = None, locked_joints: Sequence[str] = ()
) -> RobotModel:
    """The robot called ``name``: "dd3dof" (or "paper"), an example-robot-data arm
    ("ur5", "panda", ...; see :func:`example_robot_names`) or the path of a .urdf file.

    ``tool_frame``: the frame a payload is attached to, instead of the robot's own (the
    shipped arms' tool, a URDF's last frame, which for a URDF without a tip link is the
    last joint's).

    ``locked_joints``: joint names held at zero and removed from the model (a gripper's
    jaw, say), besides those an example robot locks already (its fingers)."""
    from .robot import RobotModel

    tool_frame_name(tool_frame)
    if isinstance(locked_joints, str) or not all(isinstance(j, str) for j in locked_joints):
        raise InvalidInputError(
            f"locked_joints must be a list of joint names, got {locked_joints!r}"
        )
    locked = tuple(dict.fromkeys(locked_joints))
    if _is_urdf(name):
        return RobotModel.from_urdf(name, tool_frame=tool_frame, locked_joints=locked)
    if not isinstance(name, str):
        raise InvalidInputError(f"robot must be a name or a .urdf path, got {name!r}")
    if name in PAPER_ARM_NAMES:
        path = paper_arm_urdf()
        return RobotModel.from_urdf(
            path,
            tool_frame=tool_frame or "tool",
            package_dirs=[path.parent],
            locked_joints=locked,
            name="dd3dof",
        )
    entry = EXAMPLE_ROBOTS.get(name)
    if entry is None and Path(name).is_dir():  # a folder: from_urdf says what it holds
        return RobotModel.from_urdf(name, tool_frame=tool_frame)
    if entry is None:
        raise UnknownNameError(
            f"unknown robot {name!r}; known: {', '.join(robot_names())} (or a .urdf file)"
        )
    root = example_robot_data_dir()
    # their URDFs say package://example-robot-data/robots/...: resolve against share/
    return RobotModel.from_urdf(
        root / entry.urdf,
        tool_frame=tool_frame or entry.tool_frame,
        package_dirs=[root.parent.parent],
        locked_joints=tuple(dict.fromkeys((*entry.locked_joints, *locked))),
        name=name,
    )


__all__ = [
    "EXAMPLE_ROBOTS",
    "robot_spec",
    "tool_frame_name",
    "PAPER_ARM_NAMES",
    "ExampleRobot",
    "example_robot_data_dir",
    "example_robot_names",
    "load_robot",
    "paper_arm_urdf",
    "robot_names",
]
