"""smcvel-pin: inverse-dynamics velocity control with sliding-mode compensation, on Pinocchio."""
from .robot import RobotModel
__all__ = ["RobotModel"]
