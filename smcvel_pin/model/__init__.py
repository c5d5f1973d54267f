"""Models: the rigid body (RobotModel, true plants), the PMDC motors and drives, and the
robot name resolver."""

from .motor import DRIVE_KINDS, Drive, MotorParameters, geared_actuators
from .robot import Perturbation, RobotModel
from .robots import EXAMPLE_ROBOTS, example_robot_names, load_robot, robot_names

__all__ = [
    "DRIVE_KINDS",
    "EXAMPLE_ROBOTS",
    "Drive",
    "MotorParameters",
    "Perturbation",
    "RobotModel",
    "example_robot_names",
    "geared_actuators",
    "load_robot",
    "robot_names",
]
