"""smcvel-pin: inverse-dynamics velocity control with sliding-mode compensation, on Pinocchio.

Reproduces and extends Barai, Dey, Rudra, "Sliding mode compensation for model uncertainty,
payload variation and actuator dynamics for inverse dynamics velocity control of direct
drive robot manipulator". Quick start::

    from smcvel_pin import *
    arm = RobotModel.paper_arm()
    plant = Plant(arm.perturbed(inertia_scale=1.5, payload=3.0))      # true plant + motors
    ctrl = SlidingModeCompensatedController.paper(arm)              # on the nominal model
    result = simulate(plant, ctrl, PaperReference(), SimulationSettings(duration=0.5))
    print(result.metrics.L2)                                        # eq. 58 [rad/s]
"""

from .actuators import DRIVE_KINDS, Drive, MotorParameters
from .controllers import (
    LAWS,
    PAPER_SLIDING_MODE_GAINS,
    PAPER_VELOCITY_GAINS,
    SWITCHING_FUNCTIONS,
    ConstantCommand,
    Controller,
    GainCondition,
    InverseDynamicsVelocityController,
    SlidingModeCompensatedController,
    SlidingModeGains,
    VelocityGains,
    check_gain_conditions,
    phi,
)
from .exceptions import (
    DimensionError,
    InvalidInputError,
    LogFormatError,
    ModelNotFoundError,
    SimulationDivergedError,
    SmcvelError,
    UnknownNameError,
)
from .experiments import PaperExperiment, run_paper_experiment, sweep
from .metrics import Metrics, l2_norm
from .plant import INTEGRATORS, Plant
from .references import (
    CallableReference,
    PaperReference,
    Reference,
    ReferenceSample,
    SampledReference,
)
from .robot import EXAMPLE_ROBOTS, Perturbation, RobotModel, example_robot_names
from .simulation import SimulationLog, SimulationResult, SimulationSettings, simulate

__version__ = "0.1.0"

__all__ = [
    "CallableReference",
    "ConstantCommand",
    "Controller",
    "DRIVE_KINDS",
    "DimensionError",
    "Drive",
    "EXAMPLE_ROBOTS",
    "GainCondition",
    "INTEGRATORS",
    "InvalidInputError",
    "InverseDynamicsVelocityController",
    "LAWS",
    "LogFormatError",
    "Metrics",
    "ModelNotFoundError",
    "MotorParameters",
    "PAPER_SLIDING_MODE_GAINS",
    "PAPER_VELOCITY_GAINS",
    "PaperExperiment",
    "PaperReference",
    "Perturbation",
    "Plant",
    "Reference",
    "ReferenceSample",
    "RobotModel",
    "SWITCHING_FUNCTIONS",
    "SampledReference",
    "SimulationDivergedError",
    "SimulationLog",
    "SimulationResult",
    "SimulationSettings",
    "SlidingModeCompensatedController",
    "SlidingModeGains",
    "SmcvelError",
    "UnknownNameError",
    "VelocityGains",
    "check_gain_conditions",
    "example_robot_names",
    "l2_norm",
    "phi",
    "run_paper_experiment",
    "simulate",
    "sweep",
]
