"""Controllers: the public interfaces (base), inverse-dynamics velocity control (eqs. 4-6),
its sliding-mode compensation (eqs. 30-47), the switching functions (eq. 56), the
conditions of Theorem 1 (eqs. 34, 52), and the baselines of the comparison (PI with
gravity compensation, boundary-layer sliding mode, super-twisting, time-delay estimation)."""

from .base import ConstantCommand, Controller, FloatController
from .boundary_layer import BoundaryLayerGains, BoundaryLayerSlidingModeController
from .compiled import CompiledLaw
from .conditions import GainCondition, check_gain_conditions
from .inverse_dynamics import (
    PAPER_VELOCITY_GAINS,
    InverseDynamicsVelocityController,
    ModelBasedController,
    VelocityGains,
)
from .pi_gravity import PIGravityController, PIGravityGains
from .sliding_mode import (
    BETA_ON,
    LAWS,
    PAPER_SLIDING_MODE_GAINS,
    SlidingModeCompensatedController,
    SlidingModeGains,
)
from .super_twisting import SuperTwistingController, SuperTwistingGains
from .switching import SWITCHING_FUNCTIONS, phi, switching_function
from .time_delay import TimeDelayEstimationController, TimeDelayGains, tde_spectral_radius

__all__ = [
    "BETA_ON",
    "LAWS",
    "PAPER_SLIDING_MODE_GAINS",
    "PAPER_VELOCITY_GAINS",
    "SWITCHING_FUNCTIONS",
    "BoundaryLayerGains",
    "BoundaryLayerSlidingModeController",
    "CompiledLaw",
    "ConstantCommand",
    "Controller",
    "FloatController",
    "GainCondition",
    "InverseDynamicsVelocityController",
    "ModelBasedController",
    "PIGravityController",
    "PIGravityGains",
    "SlidingModeCompensatedController",
    "SlidingModeGains",
    "SuperTwistingController",
    "SuperTwistingGains",
    "TimeDelayEstimationController",
    "TimeDelayGains",
    "VelocityGains",
    "check_gain_conditions",
    "phi",
    "switching_function",
    "tde_spectral_radius",
]
