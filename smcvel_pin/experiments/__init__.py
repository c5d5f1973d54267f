"""Experiments: the paper's (Sec. VIII), sweeps around it, the comparison with the
baselines, and their reports."""

from .compare import (
    COMPARE_CONTROLLERS,
    Tuning,
    controller_factories,
    format_comparison,
    run_comparison,
    write_comparison,
)
from .paper import CONTROLLERS, PaperExperiment, Run, run_controller, run_paper_experiment
from .report import format_sweep, format_table, summarize, write_outputs
from .sweep import SWEEP_PARAMETERS, SweepRow, sweep

__all__ = [
    "COMPARE_CONTROLLERS",
    "CONTROLLERS",
    "SWEEP_PARAMETERS",
    "PaperExperiment",
    "Run",
    "SweepRow",
    "Tuning",
    "controller_factories",
    "format_comparison",
    "format_sweep",
    "format_table",
    "run_comparison",
    "run_controller",
    "run_paper_experiment",
    "summarize",
    "sweep",
    "write_comparison",
    "write_outputs",
]
