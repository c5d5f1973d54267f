"""Simulation: the references, the true plant, the fixed-step closed loop, its settings,
log and metrics."""

from .log import LOG_FIELDS, SimulationLog, SimulationResult
from .loop import simulate
from .metrics import Metrics, l2_norm
from .plant import INTEGRATORS, Plant
from .references import (
    CallableReference,
    PaperReference,
    Reference,
    ReferenceSample,
    SampledReference,
)
from .sensing import Sensing
from .settings import SimulationSettings

__all__ = [
    "INTEGRATORS",
    "LOG_FIELDS",
    "CallableReference",
    "Metrics",
    "PaperReference",
    "Plant",
    "Reference",
    "ReferenceSample",
    "SampledReference",
    "Sensing",
    "SimulationLog",
    "SimulationResult",
    "SimulationSettings",
    "l2_norm",
    "simulate",
]
