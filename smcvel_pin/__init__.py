"""smcvel-pin: inverse-dynamics velocity control with sliding-mode compensation, on Pinocchio.

Reproduces and extends Barai, Dey, Rudra, "Sliding mode compensation for model uncertainty,
payload variation and actuator dynamics for inverse dynamics velocity control of direct
drive robot manipulator". Quick start::

    from smcvel_pin import *
    arm = load_robot("paper")
    plant = Plant(arm.perturbed(inertia_scale=1.5, payload=3.0))      # true plant + motors
    ctrl = SlidingModeCompensatedController.paper(arm)              # on the nominal model
    result = simulate(plant, ctrl, PaperReference(), SimulationSettings(duration=0.5))
    print(result.metrics.L2)                                        # eq. 58 [rad/s]

The top level holds what a user needs to load a robot, build the paper's controllers, run a
trip, a batch of trips, the paper's experiment or a study. The rest is in the subpackages:
:mod:`smcvel_pin.model` (robots, motors, drives), :mod:`smcvel_pin.control` (controllers:
the baselines, gains, switching functions, compiled laws), :mod:`smcvel_pin.sim`
(references, plant, sensors, loops, log, metrics), :mod:`smcvel_pin.experiments` (the
paper's, comparisons, sweeps), :mod:`smcvel_pin.viz` (figures, meshcat, HTML replays),
:mod:`smcvel_pin.studies` (robustness studies: grids and Monte Carlo over the uncertainty,
on Dask), :mod:`smcvel_pin.design` (bounds of eq. 33, gains and the boundary layer from
them, verified by studies), :mod:`smcvel_pin.exceptions` (every error and warning).
"""

from ._version import __version__ as __version__
from .control import (
    Controller,
    FloatController,
    InverseDynamicsVelocityController,
    SlidingModeCompensatedController,
    SlidingModeGains,
    VelocityGains,
)
from .exceptions import (
    InvalidInputError,
    SimulationStoppedError,
    SmcvelError,
)
from .experiments import (
    PaperExperiment,
    run_comparison,
    run_paper_experiment,
)
from .model import (
    Drive,
    MotorParameters,
    Perturbation,
    RobotModel,
    load_robot,
    robot_names,
)
from .sim import (
    PaperReference,
    Plant,
    Reference,
    Run,
    Sensing,
    SimulationLog,
    SimulationResult,
    SimulationSettings,
    SinusoidReference,
    simulate,
    simulate_batch,
)
from .studies import (
    Study,
    report_study,
    run_study,
)

__all__ = [
    "Controller",
    "Drive",
    "FloatController",
    "InvalidInputError",
    "InverseDynamicsVelocityController",
    "MotorParameters",
    "PaperExperiment",
    "PaperReference",
    "Perturbation",
    "Plant",
    "Reference",
    "RobotModel",
    "Run",
    "Sensing",
    "SimulationLog",
    "SimulationResult",
    "SimulationSettings",
    "SimulationStoppedError",
    "SinusoidReference",
    "SlidingModeCompensatedController",
    "SlidingModeGains",
    "SmcvelError",
    "Study",
    "VelocityGains",
    "load_robot",
    "report_study",
    "robot_names",
    "run_comparison",
    "run_paper_experiment",
    "run_study",
    "simulate",
    "simulate_batch",
]
