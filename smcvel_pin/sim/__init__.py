"""Simulation: the references, the true plant, the fixed-step closed loop, its settings,
log and metrics."""

from .batch import Outcome, Run, simulate_batch
from .log import LOG_FIELDS, SimulationLog, SimulationResult
from .loop import LOOP_NAMES, LOOPS, simulate
from .metrics import Metrics, l2_norm
from .plant import INTEGRATORS, Plant
from .references import (
    CachedReference,
    CallableReference,
    PaperReference,
    Reference,
    ReferenceSample,
    SampledReference,
    SinusoidReference,
)
from .sensing import Sensing
from .settings import SimulationSettings

__all__ = [
    "LOOPS",
    "LOOP_NAMES",
    "CachedReference",
    "CallableReference",
    "INTEGRATORS",
    "LOG_FIELDS",
    "Metrics",
    "Outcome",
    "PaperReference",
    "Plant",
    "Reference",
    "ReferenceSample",
    "Run",
    "SampledReference",
    "Sensing",
    "SimulationLog",
    "SimulationResult",
    "SimulationSettings",
    "SinusoidReference",
    "l2_norm",
    "simulate",
    "simulate_batch",
]
