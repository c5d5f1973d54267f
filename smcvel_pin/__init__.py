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
meshcat, HTML replays), :mod:`smcvel_pin.studies` (robustness studies: grids and Monte
Carlo over the uncertainty, on Dask), :mod:`smcvel_pin.design` (bounds of eq. 33, gains and
the boundary layer from them, verified by studies).
"""

from .control import (
    LAWS,
    PAPER_SLIDING_MODE_GAINS,
    PAPER_VELOCITY_GAINS,
    SWITCHING_FUNCTIONS,
    BoundaryLayerGains,
    BoundaryLayerSlidingModeController,
    ConstantCommand,
    Controller,
    FloatController,
    GainCondition,
    InverseDynamicsVelocityController,
    ModelBasedController,
    PIGravityController,
    PIGravityGains,
    SlidingModeCompensatedController,
    SlidingModeGains,
    SuperTwistingController,
    SuperTwistingGains,
    TimeDelayEstimationController,
    TimeDelayGains,
    VelocityGains,
    check_gain_conditions,
    phi,
)
from .exceptions import (
    DimensionError,
    InvalidInputError,
    LogFormatError,
    ModelNotFoundError,
    SchedulerUnavailableError,
    SimulationDivergedError,
    SmcvelError,
    StudyError,
    UnknownNameError,
)
from .experiments import PaperExperiment, run_comparison, run_paper_experiment, sweep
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
    SimulationResult,
    SimulationSettings,
    SinusoidReference,
    l2_norm,
    simulate,
)
from .studies import Study, StudySettings, report_study, run_study

__version__ = "0.2.0"

__all__ = [
    "BoundaryLayerGains",
    "BoundaryLayerSlidingModeController",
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
    "PIGravityController",
    "PIGravityGains",
    "PaperExperiment",
    "PaperReference",
    "Perturbation",
    "Plant",
    "Reference",
    "ReferenceSample",
    "RobotModel",
    "SWITCHING_FUNCTIONS",
    "SampledReference",
    "SchedulerUnavailableError",
    "Sensing",
    "SimulationDivergedError",
    "SimulationLog",
    "SimulationResult",
    "SimulationSettings",
    "SinusoidReference",
    "SlidingModeCompensatedController",
    "SlidingModeGains",
    "SmcvelError",
    "Study",
    "StudyError",
    "StudySettings",
    "SuperTwistingController",
    "SuperTwistingGains",
    "TimeDelayEstimationController",
    "TimeDelayGains",
    "UnknownNameError",
    "VelocityGains",
    "check_gain_conditions",
    "example_robot_names",
    "l2_norm",
    "load_robot",
    "phi",
    "report_study",
    "robot_names",
    "run_comparison",
    "run_paper_experiment",
    "run_study",
    "simulate",
    "sweep",
]
