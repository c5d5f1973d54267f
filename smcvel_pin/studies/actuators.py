"""A study's actuators: the ``[motor]`` table (the motor's data, or ``actuators =
"geared" | "direct"``) and the ``[drive]`` limits, resolved against the robot (see
:mod:`smcvel_pin.studies.spec`; each key alone is checked by :mod:`.schema`). Each
mistake is a StudyError."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..exceptions import SmcvelError, StudyError
from ..model.motor import Drive, MotorParameters, geared_actuators

#: [plant] keys that are options of the plant, not parameters: the dry-friction law and
#: Karnopp's stick band [rad/s] (smcvel_pin.sim.plant.Plant).
PLANT_OPTIONS = ("friction", "stick_velocity")


def motor_table(table: Mapping[str, Any], given: bool) -> Any:
    """The ``[motor]`` table (its keys checked by :class:`.schema.MotorTable`) as Study's
    ``motor``: a MotorParameters, a name, or None when the file has no such table (the
    robot's default)."""
    motor = dict(table)
    actuators = motor.pop("actuators", None)
    if actuators is not None and motor:
        raise StudyError(
            f"[motor] actuators = {actuators!r} and the motor's data "
            f"({', '.join(motor)}): give one or the other"
        )
    if actuators is not None:
        return actuators
    if not given:
        return None
    try:
        return MotorParameters(**motor)
    except (SmcvelError, TypeError) as exc:
        raise StudyError(f"[motor]: {exc}") from exc


def resolve_motor(
    choice: Any, robot: str, tool_frame: str | None, locked_joints: tuple[str, ...] = ()
) -> tuple[MotorParameters, Drive | None]:
    """Study's ``motor`` resolved: (the motor, the geared actuators' drive or None).
    None means "geared" for example-robot-data arms, "direct" for the others."""
    from ..model.robots import EXAMPLE_ROBOTS, load_robot

    if choice is None:
        choice = "geared" if robot in EXAMPLE_ROBOTS else "direct"
    if isinstance(choice, MotorParameters):
        return choice, None
    if choice == "direct":
        return MotorParameters(), None
    if choice != "geared":
        raise StudyError(
            f'[motor] actuators = {choice!r} is not allowed: "geared" or "direct" '
            "(or give the motor's data)"
        )
    try:
        arm = load_robot(robot, tool_frame=tool_frame, locked_joints=locked_joints)
        return geared_actuators(arm.model.effortLimit, arm.model.velocityLimit)
    except SmcvelError as exc:
        raise StudyError(f'[motor] actuators = "geared": {exc}') from None


def drive_table(drive: dict[str, Any], geared: Drive | None) -> dict[str, Any]:
    """The ``[drive]`` table checked, with the geared actuators' limits unless given."""
    drive.setdefault("kind", "torque")
    if geared is not None:
        drive.setdefault("voltage_limit", geared.voltage_limit)
        if drive["kind"] == "torque" and geared.current_limit is not None:
            drive.setdefault("current_limit", list(geared.current_limit))  # type: ignore[arg-type]
    if isinstance(drive.get("current_limit"), tuple):
        drive["current_limit"] = list(drive["current_limit"])
    try:
        Drive(drive["kind"], drive.get("voltage_limit"), current_limit=drive.get("current_limit"))
    except (SmcvelError, TypeError) as exc:
        raise StudyError(f"[drive]: {exc}") from exc
    return drive


__all__ = ["PLANT_OPTIONS", "drive_table", "motor_table", "resolve_motor"]
