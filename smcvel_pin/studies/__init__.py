"""Robustness studies at scale: grids and Monte Carlo over the uncertainty, any robot.

A :class:`Study` (a TOML file or the same in Python) names a robot, its controllers, the
uncertain parameters of the true plant and the sensors (grid axes and random
distributions) and the run settings; :func:`run_study` runs it serially, in local
processes or on Dask (an embedded ``LocalCluster`` or an existing scheduler) into a
resumable Parquet dataset; :func:`report_study` summarizes it and draws its figures.
"""

from .controllers import controller_names, register_controller
from .executors import EXECUTORS
from .parameters import PARAMETERS, Normal, Uniform
from .plan import RunPlan, RunPoint
from .report import StudyReport, report_study
from .run import StudyRun, run_study
from .runner import prepare
from .schema import KeyDoc, key_reference
from .spec import ControllerSpec, Study, StudySettings, load_study
from .store import read_rows

__all__ = [
    "EXECUTORS",
    "PARAMETERS",
    "ControllerSpec",
    "KeyDoc",
    "Normal",
    "RunPlan",
    "RunPoint",
    "Study",
    "StudyReport",
    "StudyRun",
    "StudySettings",
    "Uniform",
    "controller_names",
    "key_reference",
    "load_study",
    "prepare",
    "read_rows",
    "register_controller",
    "report_study",
    "run_study",
]
