"""What a run keeps of its steps: the checks of the per-step records (divergence and
runaway limits), the memory a log needs, and the log assembled from its chunks.

Both loops (the Python one of :mod:`smcvel_pin.sim.loop` and the native one of
:mod:`smcvel_pin.sim.native`) hand their records to these functions, so that they report
the same errors and build the same log.
"""

from __future__ import annotations

import struct
from typing import Any

import numpy as np

from ..control.base import Controller
from .log import LOG_FIELDS, SimulationLog
from .plant import Plant
from .sensing import Sensing
from .settings import SimulationSettings


def _floats(values: list[float]) -> np.ndarray:
    """A list of floats as a (read-only) float64 array: packing them with struct is about
    three times faster than np.fromiter or np.array on lists of thousands of floats."""
    return np.frombuffer(struct.pack(f"{len(values)}d", *values), np.float64)


class _LogPart:
    """Log rows of one chunk as arrays: t (m,), the per-joint fields and signals (m, n)."""

    def __init__(
        self, t: np.ndarray, fields: dict[str, np.ndarray], signals: dict[str, np.ndarray]
    ):
        self.t, self.fields, self.signals = t, fields, signals

    @classmethod
    def of(cls, rows: list[tuple[Any, ...]], n: int) -> _LogPart:
        m = len(rows)

        def col(k: int) -> np.ndarray:
            return np.array([r[k] for r in rows], dtype=np.float64).reshape(m, n)

        # row: (t, q, q̇, i, command, V, τ, the controller's signals)
        names = ("q", "v", "current", "command", "voltage", "torque")
        fields = {name: col(k) for k, name in enumerate(names, start=1)}
        t = np.array([r[0] for r in rows], dtype=np.float64)
        return cls(t, fields, _log_signals([r[7] for r in rows], n))


def _log_signals(dicts: list[dict[str, Any]], n: int) -> dict[str, np.ndarray]:
    """The controller's signals at the log rows as (m, n) arrays; only per-joint signals
    (n values) are kept, NaN where a row lacks one."""
    m = len(dicts)
    nan = np.full(n, np.nan)

    def per_joint(x: Any) -> np.ndarray:
        arr = np.asarray(x, dtype=np.float64).reshape(-1)
        return arr if arr.shape == (n,) else nan

    names: list[str] = []
    for d in dicts:
        names.extend(k for k in d if k not in names)
    out = {k: np.array([per_joint(d.get(k, nan)) for d in dicts]).reshape(m, n) for k in names}
    return {k: a for k, a in out.items() if not np.all(np.isnan(a))}


def _build_log(
    parts: list[_LogPart],
    row_ref: list[np.ndarray],
    plant: Plant,
    controller: Controller,
    settings: SimulationSettings,
    sensing: Sensing,
    q0: np.ndarray,
    backend: str = "python",
) -> SimulationLog:
    n = plant.n
    m = sum(len(p.t) for p in parts)
    refs = np.concatenate(row_ref, axis=0)[:m] if row_ref else np.zeros((0, 3, n))
    names = ("q", "v", "current", "command", "voltage", "torque")
    if parts:
        t = np.concatenate([p.t for p in parts])
        f = {k: np.concatenate([p.fields[k] for p in parts]) for k in names}
    else:
        t, f = np.zeros(0), {k: np.zeros((0, n)) for k in names}
    # a signal missing from some chunks (a user controller's signals() may vary) is NaN there
    signal_names: list[str] = []
    for p in parts:
        signal_names.extend(k for k in p.signals if k not in signal_names)
    signals = {
        k: np.concatenate([p.signals.get(k, np.full((len(p.t), n), np.nan)) for p in parts])
        for k in signal_names
    }
    fields = {**f, "q_ref": q0[None, :] + refs[:, 2], "v_ref": refs[:, 0]}
    fields["error"] = refs[:, 0] - f["v"]
    perturbation = plant.robot.perturbation
    return SimulationLog(
        t=t,
        **{k: fields[k] for k in LOG_FIELDS},
        signals=signals,
        joint_names=plant.robot.joint_names,
        robot_name=plant.robot.name,
        metadata={
            "settings": settings.as_dict(),
            "sensing": sensing.as_dict(),
            "controller": controller.describe(),
            "drive": plant.drive.kind,
            "voltage_limit": plant.drive.voltage_limit,
            "motor": plant.motor_parameters.as_dict() if plant.drive.uses_motor else None,
            "perturbation": None if perturbation is None else perturbation.as_dict(),
            "robot": plant.robot.source(),  # the URDF, so that a replay draws this arm
            "backend": backend,
        },
    )


__all__: list[str] = []
