"""The fixed-step closed loop, :func:`simulate`.

One run goes, every integration step h (default 1e-5 s, the paper's):

    reference → controller (nominal model) → drive → motor → true plant (ABA) → state → ...

The controller runs every control period Tc = N·h (default N = 1) and its command is held
in between (zero-order hold). The plant is advanced by semi-implicit Euler (default) or
RK4 (see :mod:`smcvel_pin.sim.plant`). The run starts at rest unless told otherwise.

Metrics (:mod:`smcvel_pin.sim.metrics`) are accumulated from every step; the log keeps
rows at ``log_rate`` (default 1 kHz), so a 4 s trip at 100 kHz stays small; a trip whose
log would not fit in the memory available is refused before it starts
(:class:`~smcvel_pin.exceptions.LogTooLargeError`, with the estimate). A run that diverges
(a non-finite state or command; a speed, position, current or voltage beyond the limits of
:class:`~smcvel_pin.sim.settings.SimulationSettings`) stops with
:class:`~smcvel_pin.exceptions.SimulationDivergedError`; an exception raised by the
controller or the reference, or a reference value that is not finite, with
:class:`~smcvel_pin.exceptions.ControllerFailedError` or
:class:`~smcvel_pin.exceptions.ReferenceFailedError` (the original exception chained).
Each says when (time and step) and carries the result recorded up to there.

The loop works on Python floats (see :mod:`smcvel_pin.sim.plant`); per-step records go
into flat lists that are turned into arrays, checked and folded into the metrics once per
chunk of steps (4096 by default), and the chunk's log rows become arrays too, so memory
grows with the log's arrays only. The chunk size changes no state and no log value; the
metrics that are sums over the trip (L2_T, rms, energy, chattering) are summed chunk by
chunk, so another chunk size can move them in the last bits (about 1e-16 relative).
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from .. import _validation as val
from ..control.base import CommandShapeError, CommandValueError, Controller, step_function
from ..exceptions import (
    CommandSizeError,
    ControllerFailedError,
    DimensionError,
    NativeUnavailableError,
    ReferenceFailedError,
    SmcvelError,
)
from .checks import _bad_command, _Crash, _first_bad, check_inputs, check_log_fits
from .log import SimulationResult
from .metrics import MetricAccumulator
from .plant import Plant
from .records import _build_log, _floats, _LogPart
from .references import Reference
from .sensing import Sensing, Sensor, noise_samples
from .settings import SimulationSettings
from .stops import _Stops

ProgressCallback = Callable[[float], None]

#: The loops ``simulate(..., backend=...)`` can run: "native" (all in C++), "hybrid" (the
#: controller's Python step in the C++ loop), "python" (all in Python), "auto".
BACKENDS = ("auto", "native", "hybrid", "python")


@val.known_keywords
def simulate(
    plant: Plant,
    controller: Controller,
    reference: Reference,
    settings: SimulationSettings | None = None,
    *,
    q0: Any = None,
    v0: Any = None,
    sensing: Sensing | None = None,
    progress: ProgressCallback | None = None,
    chunk: int = 4096,
    backend: str = "auto",
) -> SimulationResult:
    """Run the closed loop from t = 0 and return its log and metrics.

    Args:
        plant: the true plant (its state is reset to (q0, v0), with zero current or the
            holding current of ``settings.initial_current``).
        controller: any :class:`~smcvel_pin.control.Controller`.
        reference: the velocity reference (its nv must match).
        settings: step, duration, controller period, integrator, log rate, seed.
        q0, v0: initial state [rad], [rad/s]; default: zeros (at rest, q = 0).
        sensing: encoders, noise and delay between the plant and the controller
            (:class:`~smcvel_pin.sim.sensing.Sensing`); default: exact measurements.
        progress: called with the fraction done, about once per chunk.
        chunk: steps per chunk (records are checked and folded into metrics per chunk).
        backend: "native" runs the loop in C++ (:mod:`smcvel_pin.sim.native`), "python"
            in Python, "hybrid" the controller's Python ``step`` (any controller, a user's
            own too) inside the C++ loop of plant, motors and sensors; "auto" (default)
            natively when every part of the run has a native form and the extension is
            built, else in Python; ``result.backend`` says which ran. All give the same
            results (bit for bit where tested) and the same errors.

    Raises:
        SimulationDivergedError: a state or the command went non-finite, or a speed,
            position, current or voltage went beyond the limits of ``settings``.
        ControllerFailedError: the controller raised (the exception is chained) or returned
            a command of the wrong size.
        ReferenceFailedError: the reference raised, or gave a value that is not finite.
            These three carry ``time`` [s], ``step`` and ``result``, what was recorded
            until then.
        LogTooLargeError: the log would not fit in the memory available (before any step).
        NativeUnavailableError: ``backend="native"`` (or ``"hybrid"``) for a run with no
            native form (the message names the part), or the extension is not built.
    """
    val.choice(backend, "backend", BACKENDS)
    settings = settings if settings is not None else SimulationSettings()
    sensing = sensing if sensing is not None else Sensing()
    q_init = start(plant, controller, reference, settings, sensing, chunk, q0, v0)
    run_class = _Run
    if backend != "python":
        from . import hybrid, native

        python_controller = backend == "hybrid"
        reason = native.supports(
            plant, controller, reference, sensing, settings, python_controller=python_controller
        )
        if reason is None:
            run_class = hybrid.HybridRun if python_controller else native.NativeRun
        elif backend != "auto":
            raise NativeUnavailableError(
                f"backend={backend!r} cannot run this simulation: {reason}"
            )
    run = run_class(plant, controller, reference, settings, q_init, int(chunk), sensing)
    # The loop allocates many short-lived lists and makes no reference cycles: the cyclic
    # garbage collector would only spend time scanning them (about 7 % of a 4 s trip).
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        K = settings.n_steps
        k0 = 0
        while k0 < K:
            k1 = min(K, k0 + run.chunk)
            run.chunk_steps(k0, k1)
            k0 = k1
            if progress is not None:
                progress(k0 / K)
        run.final_row()
    finally:
        controller.record = False
        run.close()
        if gc_was_enabled:
            gc.enable()
    return run.result(completed=True)


def start(
    plant: Plant,
    controller: Controller,
    reference: Reference,
    settings: SimulationSettings,
    sensing: Sensing,
    chunk: Any,
    q0: Any,
    v0: Any,
) -> np.ndarray:
    """Check a run's inputs, then reset the plant and the controller for it (every loop
    starts a run here, :func:`simulate` and :func:`~smcvel_pin.sim.lockstep.simulate_lockstep`
    alike); the initial configuration."""
    q_init, v_init = check_inputs(plant, controller, reference, settings, sensing, chunk, q0, v0)
    check_log_fits(settings, plant.n)
    plant.reset(q_init, v_init)
    plant.configure(settings.step, settings.integrator)
    if settings.initial_current == "holding" and plant.motor is not None:
        plant.reset(q_init, v_init, plant.holding_current())
    try:
        controller.reset(0.0, q_init, v_init, settings.control_every * settings.step)
    except SmcvelError:
        raise
    except Exception as exc:
        name = type(controller).__name__
        raise ControllerFailedError(
            f"the controller {name} raised {type(exc).__name__} in reset(), before the first "
            f"step: {exc}",
            time=0.0,
            step=0,
        ) from exc
    return q_init


class _Run(_Stops):
    """The state of one :func:`simulate` call, advanced chunk by chunk."""

    #: which loop runs the steps ("native" in :class:`~smcvel_pin.sim.native.NativeRun`)
    backend = "python"

    def __init__(
        self,
        plant: Plant,
        controller: Controller,
        reference: Reference,
        settings: SimulationSettings,
        q_init: np.ndarray,
        chunk: int,
        sensing: Sensing,
    ) -> None:
        n = plant.n
        self.sensing = sensing
        self.sensor = (
            None
            if sensing.ideal
            else Sensor(sensing, plant.q, plant.v, settings.control_every * settings.step)
        )
        self.rng = np.random.default_rng(settings.seed)
        self.noise: list[list[float]] | None = None
        self.plant, self.controller, self.reference = plant, controller, reference
        self.settings, self.q_init, self.n = settings, q_init, n
        self.chunk = chunk
        self.step = step_function(controller)
        self.acc = MetricAccumulator(n, settings.step)
        self.rows: list[tuple[Any, ...]] = []  # log rows of the current chunk (Python objects)
        self.parts: list[_LogPart] = []  # earlier chunks' rows, as arrays (8 bytes a value)
        self.row_ref: list[np.ndarray] = []  # (m, 3, n) reference rows of the logged instants
        self.u: list[float] = [0.0] * n
        self.signals: dict[str, Any] = {}
        #: (t, signals) of each control step that recorded them, when a loop wants them
        #: all (the hybrid one; None: only the last, ``signals``)
        self.signal_history: list[tuple[float, dict[str, Any]]] | None = None
        self.psi_last: np.ndarray | None = None
        self.wall0 = time.perf_counter()
        self.acc.add_errors(self.reference_table(0, 0, first=True)[:, 0] - np.array([plant.v]))

    def compact(self) -> None:
        """Turn the current chunk's log rows into arrays (memory: a few times less)."""
        if self.rows:
            self.parts.append(_LogPart.of(self.rows, self.n))
            self.rows = []

    def result(self, completed: bool) -> SimulationResult:
        self.compact()
        log = _build_log(
            self.parts,
            self.row_ref,
            self.plant,
            self.controller,
            self.settings,
            self.sensing,
            self.q_init,
            self.backend,
        )
        wall = time.perf_counter() - self.wall0
        return SimulationResult(
            log, self.acc.result(), self.settings, wall, completed, backend=self.backend
        )

    def drop_rows(self, cutoff: float) -> None:
        """Forget the current chunk's log rows at or after ``cutoff`` [s] (a failure)."""
        self.rows[:] = [r for r in self.rows if r[0] < cutoff]

    def close(self) -> None:
        """Called when the run ends, however it ends (the native run syncs its state)."""

    def control(self, k: int, ci: int, ref_row: list[float], record: bool) -> list[float]:
        """The controller's step at step k, the chunk's ci-th control step (its signals
        kept when they will be logged)."""
        plant = self.plant
        q, v, qa, va = plant.q, plant.v, plant.qa, plant.va
        if self.sensor is not None:
            q, v, qa, va = self.sensor.measure(q, v, None if self.noise is None else self.noise[ci])
        return self.command(k * self.settings.step, q, v, qa, va, ref_row, record)

    def command(
        self,
        t: float,
        q: list[float],
        v: list[float],
        qa: np.ndarray,
        va: np.ndarray,
        ref_row: list[float],
        record: bool,
    ) -> list[float]:
        """The controller's command at time t [s] from the measurements (its signals kept
        when ``record``), or the typed error (a :class:`_Crash`) when it raises or the
        command has the wrong size. The hybrid loop calls this from C++."""
        ctrl = self.controller
        try:
            if not record:
                u = self.step(t, q, v, qa, va, ref_row)
            else:
                ctrl.record = True
                u = self.step(t, q, v, qa, va, ref_row)
                ctrl.record = False
                self.signals = ctrl.signals()
                if self.signal_history is not None:
                    self.signal_history.append((t, self.signals))
        except Exception as exc:
            ctrl.record = False
            name = type(ctrl).__name__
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
        if size != self.n:
            raise _Crash(CommandSizeError, _bad_command(type(ctrl).__name__, u, self.n))
        try:
            # floats in a list of its own: a controller may return a tuple, an array (of
            # float32, say) or the same list mutated each time; the plant computes in
            # double and the log keeps each step's values
            return [float(x) for x in u]
        except (TypeError, ValueError):
            raise _Crash(
                ControllerFailedError, _bad_command(type(ctrl).__name__, u, self.n)
            ) from None

    def chunk_steps(self, k0: int, k1: int) -> None:
        """Steps k0 .. k1-1: the hot loop, then checks and metrics for the chunk."""
        plant, n = self.plant, self.n
        h = self.settings.step
        N, D = self.settings.control_every, self.settings.log_every
        B = k1 - k0
        tab = self.reference_table(k0, k1)
        self.psi_last = tab[-1, 2]
        first_ctrl = -(-k0 // N) * N
        ctrl_idx = np.arange(first_ctrl - k0, B, N)
        # one flat row [q̇_d, q̈_d, ψ_d] per control instant (fewer lists: cheaper)
        ref_rows = tab[ctrl_idx].reshape(-1, 3 * n).tolist()
        if self.sensing.noisy:
            self.noise = noise_samples(self.sensing, self.rng, len(ctrl_idx), n).tolist()
        first_log = -(-k0 // D) * D
        self.row_ref.append(tab[np.arange(first_log - k0, B, D)])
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
            crash = exc if isinstance(exc, _Crash) else self.plant_crash(exc, u)
            self.crash(k0, k, tab, rec_v, rec_vi, rec_u, ctrl_idx, crash)
        self.u = u
        # ---- check the chunk, then fold it into the metrics
        vs = _floats(rec_v).reshape(B, n)
        vi = _floats(rec_vi).reshape(B, 3, n)
        Vs, cs, qs = vi[:, 0], vi[:, 1], vi[:, 2]
        us = _floats(rec_u).reshape(-1, n)
        self.fold(k0, tab, vs, Vs, cs, qs, us, ctrl_idx)

    def fold(
        self,
        k0: int,
        tab: np.ndarray,
        vs: np.ndarray,
        Vs: np.ndarray,
        cs: np.ndarray,
        qs: np.ndarray,
        us: np.ndarray,
        ctrl_idx: np.ndarray,
    ) -> None:
        """Check a chunk's records (raise at the first bad one), then fold them into the
        metrics and the chunk's log rows into the log (both backends)."""
        bad = _first_bad(vs, cs, Vs, us, ctrl_idx, self.settings, qs)
        if bad is not None:
            self.fail(k0, tab, vs, Vs, cs, us, ctrl_idx, bad)
        self.acc.add_errors(tab[1:, 0] - vs)
        self.acc.add_commands(us)
        self.acc.add_steps(Vs, cs)
        self.compact()

    def reference_table(self, k0: int, k1: int, *, first: bool = False) -> np.ndarray:
        """The reference's (q̇_d, q̈_d, ψ_d) at steps k0 .. k1, checked: an exception, a
        table of the wrong shape or a value that is not finite raises ReferenceFailedError
        (after running the steps whose reference was good)."""
        n, h = self.n, self.settings.step
        times = np.arange(k0, k1 + 1) * h
        name = type(self.reference).__name__
        psi0 = None if first else self.psi_last
        try:
            tab = np.asarray(self.reference.table(times, psi0=psi0), dtype=np.float64)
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
                self.chunk_steps(k0, k0 + good)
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
                self.chunk_steps(k0, k0 + r - 1)  # the steps whose reference was good
            what = ("velocity q̇_d", "acceleration q̈_d", "integral ψ_d")[part]
            self.stop(
                ReferenceFailedError,
                k0 + r,
                f"the reference {name} gave a value that is not finite: its {what} of joint "
                f"{self.plant.robot.joint_names[j]!r} is {tab[r, part, j]}",
                None,
                first,
            )
        return tab

    def final_row(self) -> None:
        """The log row at t = T, when T is a log instant (the command there is not applied)."""
        s = self.settings
        K, N, D, h = s.n_steps, s.control_every, s.log_every, s.step
        if K % D:
            return
        plant = self.plant
        tab = self.reference_table(K, K)
        if K % N == 0:
            if self.sensing.noisy:
                self.noise = noise_samples(self.sensing, self.rng, 1, self.n).tolist()
            try:
                self.u = self.control(K, 0, tab[0].reshape(-1).tolist(), True)
            except _Crash as crash:
                self.stop(crash.kind, K, crash.message, crash.__cause__)
        try:
            V_end, tau_end = plant.outputs(self.u)
        except Exception as exc:  # a command that is not numbers, say
            bad = self.plant_crash(exc, self.u)
            self.stop(bad.kind, K, bad.message, bad.__cause__)
        self.rows.append(
            (K * h, plant.q[:], plant.v[:], plant.i[:], self.u, V_end, tau_end, self.signals)
        )
        self.row_ref.append(tab)


__all__ = ["BACKENDS", "simulate"]
