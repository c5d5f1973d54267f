"""The Python loop: every step of a run in Python floats (the readable reference of the
native loop, which must give its numbers bit for bit).

Per step: the sensors, the controller every control period (its command held in between),
the plant's step (:mod:`smcvel_pin.sim.plant`); the per-step records go into flat lists
that become arrays once per chunk (:class:`~smcvel_pin.sim.record.ChunkRecords`), and the
chunk's log rows a :class:`~smcvel_pin.sim.record.LogPart`, both handed to the run's
:class:`~smcvel_pin.sim.record.RunRecord`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..control.base import Controller, StepFunction, step_function
from ..exceptions import (
    CommandShapeError,
    CommandSizeError,
    CommandValueError,
    ControllerFailedError,
    DimensionError,
)
from .checks import _bad_command, _Crash
from .record import ChunkRecords, LogPart, RunRecord, floats
from .sensing import Sensor, noise_samples


def call_controller(
    controller: Controller,
    step: StepFunction,
    n: int,
    t: float,
    q: list[float],
    v: list[float],
    qa: np.ndarray,
    va: np.ndarray,
    ref_row: list[float],
    record: bool,
) -> tuple[list[float], dict[str, Any] | None]:
    """The controller's command at time t [s] from the measurements and its signals when
    ``record`` (else None), or the typed error (a :class:`_Crash`) when it raises or the
    command has the wrong size. Every loop calls the controller's Python step through here
    (the hybrid one from C++)."""
    signals = None
    try:
        if not record:
            u = step(t, q, v, qa, va, ref_row)
        else:
            controller.record = True
            u = step(t, q, v, qa, va, ref_row)
            controller.record = False
            signals = controller.signals()
    except Exception as exc:
        controller.record = False
        name = type(controller).__name__
        if isinstance(exc, CommandShapeError):
            raise _Crash(CommandSizeError, f"the controller {exc}") from exc
        if isinstance(exc, CommandValueError):
            raise _Crash(ControllerFailedError, f"the controller {exc}") from exc
        kind = CommandSizeError if isinstance(exc, DimensionError) else ControllerFailedError
        raise _Crash(kind, f"the controller {name} raised {type(exc).__name__}: {exc}") from exc
    try:
        size = len(u)
    except TypeError:
        size = -1
    if size != n:
        raise _Crash(CommandSizeError, _bad_command(type(controller).__name__, u, n))
    try:
        # floats in a list of its own: a controller may return a tuple, an array (of
        # float32, say) or the same list mutated each time; the plant computes in
        # double and the log keeps each step's values
        return [float(x) for x in u], signals
    except (TypeError, ValueError):
        raise _Crash(ControllerFailedError, _bad_command(type(controller).__name__, u, n)) from None


class PythonLoop:
    """One run stepped in Python, chunk by chunk (``loop="python"``)."""

    name = "python"

    def __init__(self, record: RunRecord, chunk: int) -> None:
        self.record, self.chunk = record, chunk
        plant, settings, sensing = record.plant, record.settings, record.sensing
        n = self.n = record.n
        self.sensor = (
            None
            if sensing.ideal
            else Sensor(sensing, plant.q, plant.v, settings.control_every * settings.step)
        )
        self.rng = np.random.default_rng(settings.seed)
        self.noise: list[list[float]] | None = None
        self.step = step_function(record.controller)
        self.rows: list[tuple[Any, ...]] = []  # log rows of the current chunk
        self.u: list[float] = [0.0] * n
        self.signals: dict[str, Any] = {}

    def control(self, k: int, ci: int, ref_row: list[float], record: bool) -> list[float]:
        """The controller's step at step k, the chunk's ci-th control step (its signals
        kept when they will be logged)."""
        plant = self.record.plant
        q, v, qa, va = plant.q, plant.v, plant.qa, plant.va
        if self.sensor is not None:
            q, v, qa, va = self.sensor.measure(q, v, None if self.noise is None else self.noise[ci])
        rec = self.record
        u, signals = call_controller(
            rec.controller, self.step, self.n, k * rec.settings.step, q, v, qa, va, ref_row, record
        )
        if signals is not None:
            self.signals = signals
        return u

    def chunk_steps(self, k0: int, k1: int) -> None:
        """Steps k0 .. k1-1: the hot loop, then checks and metrics for the chunk."""
        rec = self.record
        plant, n = rec.plant, self.n
        h = rec.settings.step
        N, D = rec.settings.control_every, rec.settings.log_every
        B = k1 - k0
        tab = rec.reference_table(k0, k1, self.chunk_steps)
        first_ctrl = -(-k0 // N) * N
        ctrl_idx = np.arange(first_ctrl - k0, B, N)
        # one flat row [q̇_d, q̈_d, ψ_d] per control instant (fewer lists: cheaper)
        ref_rows = tab[ctrl_idx].reshape(-1, 3 * n).tolist()
        if rec.sensing.noisy:
            self.noise = noise_samples(rec.sensing, self.rng, len(ctrl_idx), n).tolist()
        first_log = -(-k0 // D) * D
        rec.row_ref.append(tab[np.arange(first_log - k0, B, D)])
        plant_step, control = plant._advance, self.control  # the command is checked in control
        q, v, cur, V, tau = plant.q, plant.v, plant.i, plant.voltage, plant.torque
        mean = plant.mean_current
        rows, u = self.rows, self.u
        rec_v: list[float] = []
        rec_vi: list[float] = []
        rec_u: list[float] = []
        next_ctrl, next_log, ci = first_ctrl, first_log, 0
        k = k0
        try:
            for k in range(k0, k1):
                if k == next_ctrl:
                    # the signals are logged at the log instants of this control period
                    u = control(k, ci, ref_rows[ci], next_log < k + N)
                    ci += 1
                    next_ctrl += N
                    rec_u.extend(u)
                if k == next_log:
                    before = (k * h, q[:], v[:], cur[:], u)
                    plant_step(u)
                    rows.append((*before, V[:], tau[:], self.signals))
                    next_log += D
                else:
                    plant_step(u)
                rec_v.extend(v)
                rec_vi.extend(V)
                rec_vi.extend(mean)
                rec_vi.extend(q)
        except Exception as exc:
            crash = exc if isinstance(exc, _Crash) else rec.plant_crash(exc, u)
            self.flush_rows()
            m = k - k0
            vi = floats(rec_vi[: 3 * m * n]).reshape(m, 3, n)
            count = int(np.searchsorted(ctrl_idx, m, side="left"))
            us = np.array(rec_u[: count * n], dtype=np.float64).reshape(-1, n)
            vs = floats(rec_v[: m * n]).reshape(m, n)
            partial = ChunkRecords(k0, tab, vi[:, 2], vs, vi[:, 0], vi[:, 1], us, ctrl_idx)
            rec.stop_at(partial, k, crash)
        self.u = u
        self.flush_rows()
        vs = floats(rec_v).reshape(B, n)
        vi = floats(rec_vi).reshape(B, 3, n)
        us = floats(rec_u).reshape(-1, n)
        rec.fold(ChunkRecords(k0, tab, vi[:, 2], vs, vi[:, 0], vi[:, 1], us, ctrl_idx))

    def flush_rows(self) -> None:
        """Hand the chunk's log rows to the record (as arrays: a few times less memory)."""
        if self.rows:
            self.record.pending = LogPart.of_rows(self.rows, self.n)
            self.rows = []

    def final_row(self) -> None:
        """The log row at t = T, when T is a log instant (the command there is not applied)."""
        rec = self.record
        s = rec.settings
        K, N, D, h = s.n_steps, s.control_every, s.log_every, s.step
        if K % D:
            return
        plant = rec.plant
        tab = rec.reference_table(K, K, self.chunk_steps)
        if K % N == 0:
            if rec.sensing.noisy:
                self.noise = noise_samples(rec.sensing, self.rng, 1, self.n).tolist()
            try:
                self.u = self.control(K, 0, tab[0].reshape(-1).tolist(), True)
            except _Crash as crash:
                rec.stop(crash.kind, K, crash.message, crash.__cause__)
        try:
            V_end, tau_end = plant.outputs(self.u)
        except Exception as exc:  # a command that is not numbers, say
            bad = rec.plant_crash(exc, self.u)
            rec.stop(bad.kind, K, bad.message, bad.__cause__)
        self.rows.append(
            (K * h, plant.q[:], plant.v[:], plant.i[:], self.u, V_end, tau_end, self.signals)
        )
        self.flush_rows()
        rec.row_ref.append(tab)

    def close(self) -> None:
        """Called when the run ends, however it ends (nothing to sync: the plant is ours)."""


__all__ = ["PythonLoop", "call_controller"]
