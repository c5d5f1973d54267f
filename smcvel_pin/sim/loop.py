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

How a run is stepped is its *loop*, picked by name from :data:`LOOPS` (as qpsolvers picks
a solver): "python" (:mod:`smcvel_pin.sim.python_loop`, every step in Python floats, the
readable reference), "native" (:mod:`smcvel_pin.sim.native`, the hot loop in C++) or
"hybrid" (the controller's Python step inside the C++ loop); "auto" takes the native one
where the run has a native form. Every loop steps a run chunk by chunk (4096 steps by
default) and hands each chunk's records to the run's one
:class:`~smcvel_pin.sim.record.RunRecord` (checks, metrics, log, failures), so that all
give the same results and errors. The chunk size changes no state and no log value; the
metrics that are sums over the trip (L2_T, rms, energy, chattering) are summed chunk by
chunk, so another chunk size can move them in the last bits (about 1e-16 relative).
Many runs at once: :func:`~smcvel_pin.sim.batch.simulate_batch`.
"""

from __future__ import annotations

import functools
import gc
from collections.abc import Callable
from typing import Any, Protocol, TypeVar

from .. import _validation as val
from ..control.base import Controller
from ..exceptions import (
    ControllerFailedError,
    NativeUnavailableError,
    SmcvelError,
    UnknownKeywordError,
)
from . import native
from .checks import check_inputs, check_log_fits
from .log import SimulationResult
from .native import HybridLoop, NativeLoop
from .plant import Plant
from .python_loop import PythonLoop
from .record import RunRecord
from .references import Reference
from .sensing import Sensing
from .settings import SimulationSettings

ProgressCallback = Callable[[float], None]


class Loop(Protocol):
    """How a run is stepped: one of :data:`LOOPS`, made from the run's record and chunk."""

    name: str
    record: RunRecord
    chunk: int

    def chunk_steps(self, k0: int, k1: int) -> None: ...

    def final_row(self) -> None: ...

    def close(self) -> None: ...


#: The loops a run can be stepped by, by name: ``simulate(..., loop=name)``.
LOOPS: dict[str, Callable[[RunRecord, int], Loop]] = {
    "python": PythonLoop,
    "native": NativeLoop,
    "hybrid": HybridLoop,
}
#: What ``loop=`` takes: a name of :data:`LOOPS`, or "auto".
LOOP_NAMES = ("auto", *LOOPS)


_F = TypeVar("_F", bound=Callable[..., Any])


def known_keywords_no_backend(fn: _F) -> _F:
    """:func:`~smcvel_pin._validation.known_keywords` for a function that once took
    ``backend=``: that keyword is refused with one line that says what took its place."""
    owner = f"{fn.__name__}()"
    checked = val.known_keywords(fn)

    @functools.wraps(fn)
    def call(*args: Any, **kwargs: Any) -> Any:
        if "backend" in kwargs:
            raise UnknownKeywordError(
                f"backend={kwargs['backend']!r} is not a keyword of {owner} any more: the loop "
                "is loop='auto' | 'python' | 'native' | 'hybrid' (where a study's runs run is "
                "its executor)"
            )
        return checked(*args, **kwargs)

    return call  # type: ignore[return-value]


def pick_loop(
    loop: str,
    plant: Plant,
    controller: Controller,
    reference: Reference,
    sensing: Sensing,
    settings: SimulationSettings,
) -> str:
    """The name of the loop that steps this run for ``loop`` ("auto": natively where the
    run has a native form, else in Python).

    Raises:
        NativeUnavailableError: ``loop="native"`` or ``"hybrid"`` for a run it cannot take.
    """
    val.choice(loop, "loop", LOOP_NAMES)
    if loop == "python":
        return loop
    hybrid = loop == "hybrid"
    reason = native.supports(
        plant, controller, reference, sensing, settings, python_controller=hybrid
    )
    if reason is None:
        return "hybrid" if hybrid else "native"
    if loop != "auto":
        raise NativeUnavailableError(f"loop={loop!r} cannot run this simulation: {reason}")
    return "python"


@known_keywords_no_backend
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
    loop: str = "auto",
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
        loop: how the run is stepped (:data:`LOOPS`): "native" in C++
            (:mod:`smcvel_pin.sim.native`), "python" in Python, "hybrid" the controller's
            Python ``step`` (any controller, a user's own too) inside the C++ loop of
            plant, motors and sensors; "auto" (default) natively when every part of the
            run has a native form and the extension is built, else in Python;
            ``result.loop`` says which ran. All give the same results (bit for bit where
            tested) and the same errors.

    Raises:
        SimulationDivergedError: a state or the command went non-finite, or a speed,
            position, current or voltage went beyond the limits of ``settings``.
        ControllerFailedError: the controller raised (the exception is chained) or returned
            a command of the wrong size.
        ReferenceFailedError: the reference raised, or gave a value that is not finite.
            These three carry ``time`` [s], ``step`` and ``result``, what was recorded
            until then.
        LogTooLargeError: the log would not fit in the memory available (before any step).
        NativeUnavailableError: ``loop="native"`` (or ``"hybrid"``) for a run with no
            native form (the message names the part), or the extension is not built.
        UnknownKeywordError: an unknown keyword; ``backend=``, the old name of ``loop=``,
            with a pointer to it.
    """
    run = start(plant, controller, reference, settings, sensing, chunk, q0, v0, loop)
    return finish(run, progress)


def start(
    plant: Plant,
    controller: Controller,
    reference: Reference,
    settings: SimulationSettings | None,
    sensing: Sensing | None,
    chunk: Any,
    q0: Any,
    v0: Any,
    loop: str,
) -> Loop:
    """Check a run's inputs, pick its loop, reset the plant and the controller for it and
    make its record (every run starts here, :func:`simulate` and
    :func:`~smcvel_pin.sim.batch.simulate_batch` alike); the loop, ready to step."""
    val.choice(loop, "loop", LOOP_NAMES)
    settings = settings if settings is not None else SimulationSettings()
    sensing = sensing if sensing is not None else Sensing()
    q_init, v_init = check_inputs(plant, controller, reference, settings, sensing, chunk, q0, v0)
    name = pick_loop(loop, plant, controller, reference, sensing, settings)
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
        kind = type(controller).__name__
        raise ControllerFailedError(
            f"the controller {kind} raised {type(exc).__name__} in reset(), before the first "
            f"step: {exc}",
            time=0.0,
            step=0,
        ) from exc
    record = RunRecord(plant, controller, reference, settings, sensing, q_init, name)
    return LOOPS[name](record, int(chunk))


def finish(run: Loop, progress: ProgressCallback | None = None) -> SimulationResult:
    """Step a started run to its end (its result), or to its typed error."""
    # The loop allocates many short-lived lists and makes no reference cycles: the cyclic
    # garbage collector would only spend time scanning them (about 7 % of a 4 s trip).
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        K = run.record.settings.n_steps
        k0 = 0
        while k0 < K:
            k1 = min(K, k0 + run.chunk)
            run.chunk_steps(k0, k1)
            k0 = k1
            if progress is not None:
                progress(k0 / K)
        run.final_row()
    finally:
        run.record.controller.record = False
        run.close()
        if gc_was_enabled:
            gc.enable()
    return run.record.result(completed=True)


__all__ = ["LOOPS", "LOOP_NAMES", "Loop", "known_keywords_no_backend", "pick_loop", "simulate"]
