"""Experiments: the paper's (Sec. VIII), sweeps around it, and their reports."""

from .paper import CONTROLLERS, PaperExperiment, Run, run_controller, run_paper_experiment
from .report import format_sweep, format_table, summarize, write_outputs
from .sweep import SWEEP_PARAMETERS, SweepRow, sweep

__all__ = [
    "CONTROLLERS",
    "SWEEP_PARAMETERS",
    "PaperExperiment",
    "Run",
    "SweepRow",
    "format_sweep",
    "format_table",
    "run_controller",
    "run_paper_experiment",
    "summarize",
    "sweep",
    "write_outputs",
]
