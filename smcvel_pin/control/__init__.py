"""Controllers: the public interfaces (base), inverse-dynamics velocity control (eqs. 4-6),
its sliding-mode compensation (eqs. 30-47), the switching functions (eq. 56) and the
conditions of Theorem 1 (eqs. 34, 52)."""

from .base import ConstantCommand, Controller, FloatController
from .conditions import GainCondition, check_gain_conditions
from .inverse_dynamics import (
    PAPER_VELOCITY_GAINS,
    InverseDynamicsVelocityController,
    ModelBasedController,
    VelocityGains,
)
from .sliding_mode import (
    BETA_ON,
    LAWS,
    PAPER_SLIDING_MODE_GAINS,
    SlidingModeCompensatedController,
    SlidingModeGains,
)
from .switching import SWITCHING_FUNCTIONS, phi, switching_function

__all__ = [
    "BETA_ON",
    "LAWS",
    "PAPER_SLIDING_MODE_GAINS",
    "PAPER_VELOCITY_GAINS",
    "SWITCHING_FUNCTIONS",
    "ConstantCommand",
    "Controller",
    "FloatController",
    "GainCondition",
    "InverseDynamicsVelocityController",
    "ModelBasedController",
    "SlidingModeCompensatedController",
    "SlidingModeGains",
    "VelocityGains",
    "check_gain_conditions",
    "phi",
    "switching_function",
]
