"""The record of one run, whichever loop steps it: the reference table of each chunk
(checked), the checks of the chunk's per-step records (divergence and runaway limits), the
metrics, the log assembled from its chunks, and how a run stops (it keeps what was good up
to the failing step and raises the typed error with the time, the step and that partial
result).

Every loop (:data:`~smcvel_pin.sim.loop.LOOPS`: the Python one, the native one and the
hybrid one) has one :class:`RunRecord` and hands it each chunk's records as a
:class:`ChunkRecords` and each chunk's log rows as a :class:`LogPart`, so that all report
the same errors and build the same log.
"""

from __future__ import annotations

import struct
import time
from collections.abc import Callable
from typing import Any, NamedTuple, NoReturn

import numpy as np

from ..control.base import Controller
from ..exceptions import ControllerFailedError, ReferenceFailedError, SimulationStoppedError
from .checks import _bad_command, _Crash, _first_bad, _rows, diverged, within_limits
from .log import LOG_FIELDS, SimulationLog, SimulationResult
from .metrics import MetricAccumulator
from .plant import Plant
from .references import Reference
from .sensing import Sensing
from .settings import SimulationSettings

#: The per-joint log fields a loop records, in the order of a native chunk's log columns.
ROW_FIELDS = ("q", "v", "current", "command", "voltage", "torque")


def floats(values: list[float]) -> np.ndarray:
    """A list of floats as a (read-only) float64 array: packing them with struct is about
    three times faster than np.fromiter or np.array on lists of thousands of floats."""
    return np.frombuffer(struct.pack(f"{len(values)}d", *values), np.float64)


class ChunkRecords(NamedTuple):
    """What a chunk of steps k0 .. k0 + B − 1 recorded (arrays of shape (B, n) unless said)."""

    k0: int  # the chunk's first step
    table: np.ndarray  # (B + 1, 3, n) the reference (q̇_d, q̈_d, ψ_d) at steps k0 .. k0 + B
    q: np.ndarray  # position after each step [rad]
    v: np.ndarray  # velocity after each step [rad/s]
    voltage: np.ndarray  # armature voltage over each step [V]
    current: np.ndarray  # mean armature current over each step [A]
    commands: np.ndarray  # (C, n) the command of each control step of the chunk
    control_steps: np.ndarray  # (C,) their offsets in the chunk


class LogPart(NamedTuple):
    """Log rows of one chunk as arrays: t (m,), the fields of :data:`ROW_FIELDS` and the
    controller's per-joint signals, (m, n) each (a signal NaN in every row is dropped when
    the part is kept)."""

    t: np.ndarray
    fields: dict[str, np.ndarray]
    signals: dict[str, np.ndarray]

    @classmethod
    def of_rows(cls, rows: list[tuple[Any, ...]], n: int) -> LogPart:
        """From the Python loop's rows (t, q, q̇, i, command, V, τ, the signals' dict)."""
        m = len(rows)

        def col(k: int) -> np.ndarray:
            return np.array([r[k] for r in rows], dtype=np.float64).reshape(m, n)

        fields = {name: col(k) for k, name in enumerate(ROW_FIELDS, start=1)}
        t = np.array([r[0] for r in rows], dtype=np.float64)
        return cls(t, fields, signal_arrays([r[7] for r in rows], n))

    def before(self, cutoff: float) -> LogPart:
        """The rows before ``cutoff`` [s]."""
        keep = self.t < cutoff
        return LogPart(
            self.t[keep],
            {k: a[keep] for k, a in self.fields.items()},
            {k: a[keep] for k, a in self.signals.items()},
        )


def signal_arrays(dicts: list[dict[str, Any]], n: int) -> dict[str, np.ndarray]:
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
    return {k: np.array([per_joint(d.get(k, nan)) for d in dicts]).reshape(m, n) for k in names}


def _all_nan(a: np.ndarray) -> bool:
    """Whether every value of a signal's rows is NaN (a look at its first value first:
    most signals are numbers from the first row on)."""
    return not a.size or (bool(np.isnan(a.flat[0])) and bool(np.all(np.isnan(a))))


#: What steps the good part of a chunk before a failure: steps(k0, k1).
Steps = Callable[[int, int], None]


def _no_steps(k0: int, k1: int) -> None:  # pragma: no cover - one row has no good steps
    raise AssertionError("no steps before the first")


class RunRecord:
    """The record of one run (see the module docstring); ``loop`` names the loop."""

    def __init__(
        self,
        plant: Plant,
        controller: Controller,
        reference: Reference,
        settings: SimulationSettings,
        sensing: Sensing,
        q_init: np.ndarray,
        loop: str,
    ) -> None:
        self.plant, self.controller, self.reference = plant, controller, reference
        self.settings, self.sensing, self.q_init, self.loop = settings, sensing, q_init, loop
        self.n = plant.n
        self.acc = MetricAccumulator(self.n, settings.step)
        self.parts: list[LogPart] = []  # earlier chunks' rows (8 bytes a value)
        self.pending: LogPart | None = None  # the current chunk's rows
        self.row_ref: list[np.ndarray] = []  # (m, 3, n) reference rows of the logged instants
        self.psi_last: np.ndarray | None = None
        self.wall0 = time.perf_counter()
        start = self.reference_table(0, 0, _no_steps, first=True)
        self.acc.add_errors(start[:, 0] - np.array([plant.v]))

    # ------------------------------------------------------------------ the reference
    def reference_table(
        self,
        k0: int,
        k1: int,
        steps: Steps,
        *,
        first: bool = False,
        table: np.ndarray | None = None,
    ) -> np.ndarray:
        """The reference's (q̇_d, q̈_d, ψ_d) at steps k0 .. k1, checked: an exception, a
        table of the wrong shape or a value that is not finite raises ReferenceFailedError
        (after ``steps`` ran the steps whose reference was good). ``table``: the
        reference's table, already made (a batch shares it between runs)."""
        n, h = self.n, self.settings.step
        times = np.arange(k0, k1 + 1) * h
        name = type(self.reference).__name__
        psi0 = None if first else self.psi_last
        try:
            if table is None:
                table = self.reference.table(times, psi0=psi0)
            tab = np.asarray(table, dtype=np.float64)
        except Exception as exc:
            # find the first step it fails at (bisection on the rows), run the steps before
            good, bad = -1, k1 - k0  # table(k0 .. k0 + good) works, up to k0 + bad it fails
            while bad - good > 1:
                mid = (good + bad) // 2
                try:
                    self.reference.table(times[: mid + 1], psi0=psi0)
                    good = mid
                except Exception:
                    bad = mid
            if good >= 1:
                steps(k0, k0 + good)
            self.stop(
                ReferenceFailedError,
                k0 + good + 1,
                f"the reference {name} raised {type(exc).__name__}: {exc}",
                exc,
                first,
            )
        if tab.shape != (len(times), 3, n):
            self.stop(
                ReferenceFailedError,
                k0,
                f"the reference {name} gave a table of shape {tab.shape}, expected "
                f"({len(times)}, 3, {n}): (q̇_d, q̈_d, ψ_d) for {n} joints",
                None,
                first,
            )
        ok = np.isfinite(tab)
        if not ok.all():
            r, part, j = (int(x) for x in np.argwhere(~ok)[0])
            if r >= 2:
                steps(k0, k0 + r - 1)  # the steps whose reference was good
            what = ("velocity q̇_d", "acceleration q̈_d", "integral ψ_d")[part]
            self.stop(
                ReferenceFailedError,
                k0 + r,
                f"the reference {name} gave a value that is not finite: its {what} of joint "
                f"{self.plant.robot.joint_names[j]!r} is {tab[r, part, j]}",
                None,
                first,
            )
        # ψ_d at the table's last step: where the next table starts (the first chunk's too,
        # from the start's row: no second quadrature from t = 0, the same floats)
        self.psi_last = tab[-1, 2]
        return tab

    # ------------------------------------------------------------------ a chunk
    def fold(self, chunk: ChunkRecords) -> None:
        """Check a chunk's records (raise at the first bad one), then fold them into the
        metrics and the chunk's log rows into the log."""
        fine, V_peak, c_peak = within_limits(
            chunk.v, chunk.current, chunk.voltage, chunk.commands, self.settings, chunk.q
        )
        bad = None
        if not fine:
            bad = _first_bad(
                chunk.v,
                chunk.current,
                chunk.voltage,
                chunk.commands,
                chunk.control_steps,
                self.settings,
                chunk.q,
            )
        if bad is not None:
            m, instant = bad[:2]  # m: steps of this chunk that were fine
            h = self.settings.step
            self.keep(chunk, m)
            t_bad = (chunk.k0 + instant) * h
            self.drop_rows(t_bad - 0.5 * h)
            result = self.result(completed=False)
            raise diverged(self.plant, self.settings, bad, chunk.k0, t_bad, result)
        # q̇_d − q̇ written straight into one row per joint (what add_errors would copy it to)
        error = np.empty((self.n, len(chunk.v)))
        np.subtract(chunk.table[1:, 0].T, chunk.v.T, out=error)
        self.acc.add_errors_by_joint(error)
        self.acc.add_commands(chunk.commands)
        self.acc.add_steps(chunk.voltage, chunk.current, (V_peak, c_peak))
        self.compact()

    def keep(self, chunk: ChunkRecords, m: int) -> None:
        """Fold the first m steps of the chunk into the metrics."""
        self.acc.add_errors(chunk.table[1 : m + 1, 0] - chunk.v[:m])
        count = int(np.searchsorted(chunk.control_steps, m, side="left"))
        self.acc.add_commands(chunk.commands[:count])
        self.acc.add_steps(chunk.voltage[:m], chunk.current[:m])

    # ------------------------------------------------------------------ stopping
    def stop(
        self,
        kind: type[SimulationStoppedError],
        k: int,
        what: str,
        cause: BaseException | None,
        before_start: bool = False,
    ) -> NoReturn:
        """Raise ``kind`` at step k with what was recorded (the log rows before step k)."""
        h = self.settings.step
        t = k * h
        self.drop_rows(t - 0.5 * h)
        result = None if before_start else self.result(completed=False)
        kept = "" if result is None else f"; {_rows(len(result.log))} kept up to there"
        raise kind(
            f"{what} (at t = {t:.6g} s, step {k}){kept}", time=t, step=k, result=result
        ) from cause

    def stop_at(self, chunk: ChunkRecords, k: int, crash: _Crash) -> NoReturn:
        """Keep the chunk's steps before step k, then raise the crash's error at step k."""
        self.keep(chunk, k - chunk.k0)
        self.stop(crash.kind, k, crash.message, crash.__cause__)

    def plant_crash(self, exc: Exception, u: Any) -> _Crash:
        """What an exception from the plant's step means: a command that is not numbers
        is the controller's fault; anything else the plant's."""
        try:
            [float(x) for x in u]
        except (TypeError, ValueError):
            name = type(self.controller).__name__
            return _Crash(ControllerFailedError, _bad_command(name, u, self.n))
        crash = _Crash(
            SimulationStoppedError, f"the plant's step raised {type(exc).__name__}: {exc}"
        )
        crash.__cause__ = exc
        return crash

    # ------------------------------------------------------------------ the log
    def drop_rows(self, cutoff: float) -> None:
        """Forget the current chunk's log rows at or after ``cutoff`` [s] (a failure)."""
        if self.pending is not None:
            self.pending = self.pending.before(cutoff)

    def compact(self) -> None:
        """Keep the current chunk's log rows (a signal NaN in all of them left out)."""
        part = self.pending
        if part is not None:
            self.pending = None
            if len(part.t):
                signals = {k: a for k, a in part.signals.items() if not _all_nan(a)}
                self.parts.append(LogPart(part.t, part.fields, signals))

    def result(self, completed: bool) -> SimulationResult:
        """The run's log and metrics so far."""
        self.compact()
        wall = time.perf_counter() - self.wall0
        return SimulationResult(
            self.log(), self.acc.result(), self.settings, wall, completed, loop=self.loop
        )

    def log(self) -> SimulationLog:
        """The log of the rows kept so far."""
        n, parts, plant = self.n, self.parts, self.plant
        m = sum(len(p.t) for p in parts)
        refs = np.concatenate(self.row_ref, axis=0)[:m] if self.row_ref else np.zeros((0, 3, n))
        if parts:
            t = np.concatenate([p.t for p in parts])
            f = {k: np.concatenate([p.fields[k] for p in parts]) for k in ROW_FIELDS}
        else:
            t, f = np.zeros(0), {k: np.zeros((0, n)) for k in ROW_FIELDS}
        # a signal missing from some chunks (a user controller's signals() may vary) is NaN
        signal_names: list[str] = []
        for p in parts:
            signal_names.extend(k for k in p.signals if k not in signal_names)
        signals = {
            k: np.concatenate([p.signals.get(k, np.full((len(p.t), n), np.nan)) for p in parts])
            for k in signal_names
        }
        fields = {**f, "q_ref": self.q_init[None, :] + refs[:, 2], "v_ref": refs[:, 0]}
        fields["error"] = refs[:, 0] - f["v"]
        perturbation = plant.robot.perturbation
        return SimulationLog(
            t=t,
            **{k: fields[k] for k in LOG_FIELDS},
            signals=signals,
            joint_names=plant.robot.joint_names,
            robot_name=plant.robot.name,
            metadata={
                "settings": self.settings.as_dict(),
                "sensing": self.sensing.as_dict(),
                "controller": self.controller.describe(),
                "drive": plant.drive.kind,
                "voltage_limit": plant.drive.voltage_limit,
                "motor": plant.motor_parameters.as_dict() if plant.drive.uses_motor else None,
                "perturbation": None if perturbation is None else perturbation.as_dict(),
                "robot": plant.robot.source(),  # the URDF, so that a replay draws this arm
                "loop": self.loop,
            },
        )


__all__ = ["ROW_FIELDS", "ChunkRecords", "LogPart", "RunRecord", "floats", "signal_arrays"]
