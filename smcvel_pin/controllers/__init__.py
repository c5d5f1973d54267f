"""Controllers: the interface (base), eqs. 4-6 (inverse_dynamics), eqs. 30-47 (sliding_mode),
and the switching functions of eq. 56 (switching)."""

from .base import ConstantCommand, Controller, KernelController
from .inverse_dynamics import PAPER_VELOCITY_GAINS, InverseDynamicsVelocityController, VelocityGains
from .sliding_mode import (
    BETA_ON,
    LAWS,
    PAPER_SLIDING_MODE_GAINS,
    GainCondition,
    SlidingModeCompensatedController,
    SlidingModeGains,
    check_gain_conditions,
)
from .switching import SWITCHING_FUNCTIONS, SwitchingFunction, phi, switching_function

__all__ = [
    "BETA_ON",
    "LAWS",
    "PAPER_SLIDING_MODE_GAINS",
    "PAPER_VELOCITY_GAINS",
    "SWITCHING_FUNCTIONS",
    "ConstantCommand",
    "Controller",
    "GainCondition",
    "InverseDynamicsVelocityController",
    "KernelController",
    "SlidingModeCompensatedController",
    "SlidingModeGains",
    "SwitchingFunction",
    "VelocityGains",
    "check_gain_conditions",
    "phi",
    "switching_function",
]
