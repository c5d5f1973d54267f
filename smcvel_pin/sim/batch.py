"""Many runs in one call, :func:`simulate_batch`: the native runs' chunks stepped in C++ on
a pool of threads with the GIL released (as MuJoCo's ``rollout``: one batched C++ loop, a
thin Python function), the others each alone on their loop.

Each run's outcome is what :func:`~smcvel_pin.sim.loop.simulate` gives it alone, bit for
bit: the same start (:func:`~smcvel_pin.sim.loop.start`), the same chunks, the same Python
work around each chunk (its :class:`~smcvel_pin.sim.record.RunRecord`), the same C++
steps; only the steps of different runs overlap in time. What is the same for several
runs is done once: the reference table of runs that share a reference object and a step
(a :class:`~smcvel_pin.sim.references.Reference` gives the same table for the same times).
"""

from __future__ import annotations

import gc
import os
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np

from .. import _validation as val
from ..control.base import Controller
from ..exceptions import InvalidInputError, SimulationStoppedError
from . import native
from .checks import _Crash
from .log import SimulationResult
from .loop import Loop, finish, known_keywords_no_backend, start
from .native import NativeLoop
from .plant import Plant
from .references import Reference
from .sensing import Sensing
from .settings import SimulationSettings


@val.known_keywords
class Run(NamedTuple):
    """One run of a batch: the arguments of :func:`~smcvel_pin.sim.loop.simulate`."""

    plant: Plant
    controller: Controller
    reference: Reference
    settings: SimulationSettings | None = None
    sensing: Sensing | None = None
    q0: Any = None  # [rad], default zeros
    v0: Any = None  # [rad/s], default zeros


#: What a run of a batch gives: its result, or the typed error it stopped with (its
#: ``time``, ``step`` and partial ``result``), as :func:`simulate` would raise it.
Outcome = SimulationResult | SimulationStoppedError


@known_keywords_no_backend
def simulate_batch(
    runs: Sequence[Run],
    *,
    loop: str = "auto",
    threads: int | None = None,
    chunk: int = 4096,
    progress: Callable[[float], None] | None = None,
) -> list[Outcome]:
    """Simulate many runs; one outcome per run, in their order.

    Args:
        runs: the runs (:class:`Run`; plain tuples of its fields too). No two may share a
            plant or a controller object (each run resets and steps its own); they may
            share a reference.
        loop: as :func:`~smcvel_pin.sim.loop.simulate`'s, for every run: the native runs
            are stepped together, chunk by chunk, on ``threads`` threads; a run the native
            loop cannot take ("auto": a user's Python controller, a subclass) goes alone
            on the Python loop, and with ``loop="hybrid"`` every run goes alone on it.
        threads: threads of the native runs' steps (default: the CPUs this process may use).
        chunk: steps per chunk, as :func:`simulate`'s.
        progress: called with the fraction of all the runs' steps done, about once per
            round of chunks.

    Returns:
        Each run's :class:`~smcvel_pin.sim.log.SimulationResult`, or the
        :class:`~smcvel_pin.exceptions.SimulationStoppedError` (diverged, controller or
        reference failed) it stopped with, carrying ``time``, ``step`` and ``result``:
        what :func:`simulate` returns or raises for it alone, bit for bit.

    Raises:
        InvalidInputError (and the other errors of bad input :func:`simulate` raises):
            before any run is stepped.
    """
    runs = [Run(*r) if not isinstance(r, Run) else r for r in _sequence(runs)]
    if threads is None:
        threads = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
    if isinstance(threads, bool) or not isinstance(threads, int | np.integer) or threads < 1:
        raise InvalidInputError(f"threads = {threads!r} is not allowed: an integer >= 1")
    for what in ("plant", "controller"):
        seen: dict[int, int] = {}
        for i, r in enumerate(runs):
            j = seen.setdefault(id(getattr(r, what)), i)
            if j != i:
                raise InvalidInputError(
                    f"runs {j} and {i} share one {what} object: each run needs its own"
                )
    outcomes: list[Outcome | None] = [None] * len(runs)
    started: list[Loop | None] = [None] * len(runs)
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        for i, r in enumerate(runs):
            try:
                started[i] = start(
                    r.plant, r.controller, r.reference, r.settings, r.sensing, chunk, r.q0, r.v0,
                    loop,
                )  # fmt: skip
            except SimulationStoppedError as exc:  # the controller's reset, the reference at 0
                outcomes[i] = exc
        total = sum(r.record.settings.n_steps for r in started if r is not None) or 1
        done = [0]

        def advanced(steps: int) -> None:
            done[0] += steps
            if progress is not None:
                progress(min(1.0, done[0] / total))

        together = {i: r for i, r in enumerate(started) if isinstance(r, NativeLoop)}
        together = {i: r for i, r in together.items() if r.name == "native"}
        _step_together(dict(together), outcomes, int(threads), advanced)
        for i, r in enumerate(started):
            if r is not None and i not in together:
                started[i] = None
                try:
                    outcomes[i] = finish(r)
                except SimulationStoppedError as exc:
                    outcomes[i] = exc
                advanced(r.record.settings.n_steps)
    finally:
        for i, r in enumerate(started):
            if r is not None and outcomes[i] is None:  # stopped by an exception of ours
                _close(r)
        if gc_was_enabled:
            gc.enable()
    assert all(o is not None for o in outcomes)
    return outcomes  # type: ignore[return-value]


def _sequence(runs: Any) -> list[Any]:
    if isinstance(runs, Run) or not isinstance(runs, Sequence | list | tuple):
        raise InvalidInputError(
            f"runs must be a sequence of Run(plant, controller, reference, ...), got "
            f"{type(runs).__name__}"
        )
    return list(runs)


def _close(run: Loop) -> None:
    run.record.controller.record = False
    run.close()


def _step_together(
    runs: dict[int, NativeLoop],
    outcomes: list[Outcome | None],
    threads: int,
    advanced: Callable[[int], None],
) -> None:
    """Step the native runs chunk by chunk, a round of chunks at a time: each run's Python
    work before its chunk, all the chunks in C++ on the threads, each run's work after."""
    next_k = dict.fromkeys(runs, 0)
    while runs:
        tables: dict[tuple[Any, ...], Any] = {}
        ready: list[int] = []
        for i, run in list(runs.items()):
            rec = run.record
            K, k0 = rec.settings.n_steps, next_k[i]
            try:
                if k0 >= K:  # the run's steps are done: its last row, its result
                    del runs[i]
                    run.final_row()
                    _close(run)
                    outcomes[i] = rec.result(completed=True)
                    continue
                k1 = min(K, k0 + run.chunk)
                run.native.set_chunk(*run.begin(k0, k1, _shared_table(tables, rec, k0, k1)))
                ready.append(i)
            except SimulationStoppedError as exc:
                runs.pop(i, None)
                _close(run)
                outcomes[i] = exc
        if not ready:
            continue
        native._native.run_chunks([runs[i].native for i in ready], threads)
        for i in ready:
            run = runs[i]
            if run.native.error:  # a C++ check failed: a bug, not an outcome
                raise RuntimeError(f"run {i}: the native chunk failed: {run.native.error}")
            k0 = next_k[i]
            next_k[i] = min(run.record.settings.n_steps, k0 + run.chunk)
            try:
                raised = run.native.raised  # a compiled law's typed error, at failed_step
                if isinstance(raised, _Crash):
                    run.crashed(raised)
                elif raised is not None:  # not ours: as simulate() would let it through
                    raise raised
                run.end()
            except SimulationStoppedError as exc:
                del runs[i]
                _close(run)
                outcomes[i] = exc
            advanced(next_k[i] - k0)


def _shared_table(tables: dict[tuple[Any, ...], Any], rec: Any, k0: int, k1: int) -> Any:
    """The reference's table at steps k0 .. k1 of the run, made once for the runs of a
    round that share the reference and the step (None: the run makes its own, the table
    failed)."""
    h = rec.settings.step
    psi0 = rec.psi_last
    key = (id(rec.reference), h, k0, k1, None if psi0 is None else psi0.tobytes())
    if key not in tables:
        try:
            tables[key] = rec.reference.table(np.arange(k0, k1 + 1) * h, psi0=psi0)
        except Exception:
            tables[key] = None  # each run's own call fails alike, and says where
    return tables[key]


__all__ = ["Outcome", "Run", "simulate_batch"]
