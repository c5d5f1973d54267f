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

Layout: :mod:`smcvel_pin.model` (robots, motors, drives), :mod:`smcvel_pin.control`
(controllers), :mod:`smcvel_pin.sim` (references, plant, loop, log, metrics),
:mod:`smcvel_pin.experiments` (the paper's, sweeps), :mod:`smcvel_pin.viz` (figures,
meshcat, HTML replays).
"""

from .control import (
    LAWS,
    PAPER_SLIDING_MODE_GAINS,
    PAPER_VELOCITY_GAINS,
    SWITCHING_FUNCTIONS,
    ConstantCommand,
    Controller,
    FloatController,
    GainCondition,
    InverseDynamicsVelocityController,
    ModelBasedController,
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
from .model import (
    DRIVE_KINDS,
    EXAMPLE_ROBOTS,
    Drive,
    MotorParameters,
    Perturbation,
    RobotModel,
    example_robot_names,
    load_robot,
    robot_names,
)
from .sim import (
    INTEGRATORS,
    CallableReference,
    Metrics,
    PaperReference,
    Plant,
    Reference,
    ReferenceSample,
    SampledReference,
    Sensing,
    SimulationLog,
    SinusoidReference,
    SimulationResult,
    SimulationSettings,
    l2_norm,
    simulate,
)

__version__ = "0.2.0"

__all__ = [
    "CallableReference",
    "ConstantCommand",
    "Controller",
    "DRIVE_KINDS",
    "DimensionError",
    "Drive",
    "EXAMPLE_ROBOTS",
    "FloatController",
    "GainCondition",
    "INTEGRATORS",
    "InvalidInputError",
    "InverseDynamicsVelocityController",
    "LAWS",
    "LogFormatError",
    "Metrics",
    "ModelBasedController",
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
    "Sensing",
    "SimulationDivergedError",
    "SimulationLog",
    "SimulationResult",
    "SimulationSettings",
    "SinusoidReference",
    "SlidingModeCompensatedController",
    "SlidingModeGains",
    "SmcvelError",
    "UnknownNameError",
    "VelocityGains",
    "check_gain_conditions",
    "example_robot_names",
    "l2_norm",
    "load_robot",
    "phi",
    "robot_names",
    "run_paper_experiment",
    "simulate",
    "sweep",
]
