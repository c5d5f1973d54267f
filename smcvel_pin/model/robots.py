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
    robot: str | Path,
    *,
    tool_frame: str | None = None,
    locked_joints: Sequence[str] = (),
    package_dirs: Sequence[str | Path] | None = None,
    name: str | None = None,
) -> RobotModel:
    """The one way to load a robot: ``robot`` is "dd3dof" (or "paper", the paper's arm), an
    example-robot-data arm ("ur5", "panda", ...; see :func:`example_robot_names`) or the
    path of a .urdf file (a ``str`` ending in .urdf, or any :class:`~pathlib.Path`).

    ``tool_frame``: the frame a payload is attached to, instead of the robot's own (the
    shipped arms' tool, a URDF's last frame, which for a URDF without a tip link is the
    last joint's).

    ``locked_joints``: joint names held at zero and removed from the model (a gripper's
    jaw, say), besides those an example robot locks already (its fingers).

    ``package_dirs`` (a URDF file only): folders that its ``package://`` mesh paths are
    resolved against (default: the URDF's own folder and its parents). ``name``: a short
    name for tables and plots (default: the robot's name, or the URDF's robot name)."""
    from .robot import RobotModel

    tool_frame_name(tool_frame)
    if isinstance(locked_joints, str) or not all(isinstance(j, str) for j in locked_joints):
        raise InvalidInputError(
            f"locked_joints must be a list of joint names, got {locked_joints!r}"
        )
    locked = tuple(dict.fromkeys(locked_joints))
    if name is not None and (not isinstance(name, str) or not name):
        raise InvalidInputError(f"name must be a non-empty string, got {name!r}")
    if _is_urdf(robot) or (isinstance(robot, str) and Path(robot).is_dir()):
        # a folder too: the loader says what it holds
        return RobotModel._from_urdf(
            robot,
            tool_frame=tool_frame,
            package_dirs=package_dirs,
            locked_joints=locked,
            name=name,
        )
    if not isinstance(robot, str):
        raise InvalidInputError(f"robot must be a name or a .urdf path, got {robot!r}")
    if package_dirs is not None:
        raise InvalidInputError(
            f"package_dirs is for a .urdf file; robot {robot!r} is a shipped one (its meshes "
            "are found without it)"
        )
    if robot in PAPER_ARM_NAMES:
        path = paper_arm_urdf()
        return RobotModel._from_urdf(
            path,
            tool_frame=tool_frame or "tool",
            package_dirs=[path.parent],
            locked_joints=locked,
            name=name or "dd3dof",
        )
    entry = EXAMPLE_ROBOTS.get(robot)
    if entry is None:
        raise UnknownNameError(
            f"unknown robot {robot!r}; known: {', '.join(robot_names())} (or a .urdf file)"
        )
    root = example_robot_data_dir()
    # their URDFs say package://example-robot-data/robots/...: resolve against share/
    return RobotModel._from_urdf(
        root / entry.urdf,
        tool_frame=tool_frame or entry.tool_frame,
        package_dirs=[root.parent.parent],
        locked_joints=tuple(dict.fromkeys((*entry.locked_joints, *locked))),
        name=name or robot,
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
