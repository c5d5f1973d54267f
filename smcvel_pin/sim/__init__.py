"""Simulation: the references, the true plant, the fixed-step closed loop, its settings,
log and metrics."""

from .lockstep import simulate_lockstep
from .log import LOG_FIELDS, SimulationLog, SimulationResult
from .loop import BACKENDS, simulate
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
    "BACKENDS",
    "CachedReference",
    "CallableReference",
    "INTEGRATORS",
    "LOG_FIELDS",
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
    "SinusoidReference",
    "l2_norm",
    "simulate",
    "simulate_lockstep",
]
