"""The checks of a run: its inputs before the first step, the memory its log will need,
and its per-step records as it goes (non-finite values and the runaway limits of
:class:`~smcvel_pin.sim.settings.SimulationSettings`).

Both loops (the Python one of :mod:`smcvel_pin.sim.loop` and the native one of
:mod:`smcvel_pin.sim.native`) use these functions, so that they refuse the same input and
report the same errors.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from .. import _validation as val
from ..control.base import Controller
from ..exceptions import (
    DimensionError,
    LogTooLargeError,
    SimulationDivergedError,
    SimulationStoppedError,
)
from .log import LOG_FIELDS
from .plant import Plant
from .references import Reference
from .sensing import Sensing
from .settings import SimulationSettings

#: The records checked for divergence: (unit, the SimulationSettings limit or None).
_LIMITS = {
    "command": ("", None),
    "voltage": ("V", "max_voltage"),
    "current": ("A", "max_current"),
    "velocity": ("rad/s", "max_speed"),
    "position": ("rad", "max_position"),
}


def _first_bad(
    vs: np.ndarray,
    cs: np.ndarray,
    Vs: np.ndarray,
    us: np.ndarray,
    ctrl_idx: np.ndarray,
    settings: SimulationSettings,
    qs: np.ndarray,
) -> tuple[int, int, int, str, float] | None:
    """The first bad record of a chunk, or None.

    Args:
        vs, cs, Vs, qs: velocity, mean current, voltage and position after each step, (B, n).
        us: the commands issued in the chunk, (C, n), at the steps ``ctrl_idx`` (C,).
        settings: the limits, ``max_speed``, ``max_position``, ``max_current``,
            ``max_voltage`` (a NaN is beyond any of them).

    Returns (good steps m, offset of the bad instant in steps, joint, quantity, value). A bad
    command is reported at the instant it was issued; a bad state after the step that made it;
    at one instant the cause comes first (command, voltage, current, velocity, position).
    """
    ok_u = np.isfinite(us)
    checks = (
        ("voltage", Vs, settings.max_voltage),
        ("current", cs, settings.max_current),
        ("velocity", vs, settings.max_speed),
        ("position", qs, settings.max_position),
    )
    oks = [np.abs(arr) <= limit for _, arr, limit in checks]  # False for NaN too
    if ok_u.all() and all(ok.all() for ok in oks):
        return None
    found = []  # (instant, priority, m, joint, quantity, value)
    if not ok_u.all():
        r, j = np.argwhere(~ok_u)[0]
        c = int(ctrl_idx[r])
        found.append((c, 0, c, int(j), "command", float(us[r, j])))
    for prio, ((name, arr, _), ok) in enumerate(zip(checks, oks), 1):
        if not ok.all():
            r, j = np.argwhere(~ok)[0]
            found.append((int(r) + 1, prio, int(r), int(j), name, float(arr[r, j])))
    instant, _, m, j, name, value = min(found)
    return m, instant, j, name, value


def abs_max(arr: np.ndarray) -> float:
    """max |x| over an array (0 when empty, NaN when it holds a NaN), from its max and
    min: no temporary array (the exact value of np.max(np.abs(arr)))."""
    if not arr.size:
        return 0.0
    hi, lo = float(arr.max()), float(arr.min())
    if hi != hi or lo != lo:
        return float("nan")
    return abs(hi) if hi >= -lo else abs(lo)


def within_limits(
    vs: np.ndarray,
    cs: np.ndarray,
    Vs: np.ndarray,
    us: np.ndarray,
    settings: SimulationSettings,
    qs: np.ndarray,
) -> tuple[bool, float, float]:
    """Whether a chunk's records are all fine (:func:`_first_bad` finds nothing), by their
    largest magnitudes; with max |V| and max |ī| (what the metrics need too)."""
    V, c = abs_max(Vs), abs_max(cs)
    fine = (
        V <= settings.max_voltage
        and c <= settings.max_current
        and abs_max(vs) <= settings.max_speed
        and abs_max(qs) <= settings.max_position
        and (not us.size or bool(np.isfinite(us.max()) and np.isfinite(us.min())))
    )
    return fine, V, c


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation (MemAvailable on Linux; psutil's
    figure where it is installed; else the free physical pages), or None if unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        import psutil

        return int(psutil.virtual_memory().available)
    except Exception:
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def log_bytes(settings: SimulationSettings, n: int, signals: int = 10) -> int:
    """An estimate of the memory a run's log takes at its peak [bytes]: rows × (t, the
    fields of LOG_FIELDS and ``signals`` controller signals per joint, the reference kept
    per row) × 8 bytes, twice (the chunks' arrays and the log they are joined into)."""
    rows = settings.n_steps // settings.log_every + 1
    values = 1 + (len(LOG_FIELDS) + signals + 3) * n
    return 2 * rows * values * 8


def check_log_fits(settings: SimulationSettings, n: int) -> None:
    """Refuse a trip whose log would not fit in the memory available, before any step
    (counting 10 controller signals per joint: the SMC logs 9)."""
    need = log_bytes(settings, n)
    free = available_memory()
    if free is None or need <= free:
        return
    rows = settings.n_steps // settings.log_every + 1
    raise LogTooLargeError(
        f"the log of this run would need about {_size(need)} ({rows:,} rows at log_rate = "
        f"{settings.log_rate:g} Hz over duration = {settings.duration:g} s, {n} joints), "
        f"more than the {_size(free)} of memory available; lower log_rate or duration"
    )


def _size(b: float) -> str:
    for unit in ("bytes", "kB", "MB", "GB", "TB"):
        if b < 1000 or unit == "TB":
            return f"{b:.3g} {unit}" if unit != "bytes" else f"{int(b)} bytes"
        b /= 1000
    return f"{b:.3g} PB"  # pragma: no cover


class _Crash(Exception):
    """User code failed inside the loop: which error to raise and what to say (the
    original exception is the ``__cause__``)."""

    def __init__(self, kind: type[SimulationStoppedError], message: str) -> None:
        super().__init__(message)
        self.kind, self.message = kind, message


def _rows(m: int) -> str:
    return f"{m} log row was" if m == 1 else f"{m} log rows were"


def _bad_command(name: str, u: Any, n: int) -> str:
    shown = repr(u) if len(repr(u)) < 80 else repr(u)[:77] + "..."
    return f"the controller {name} returned {shown}, expected a list of {n} numbers (one per joint)"


def check_inputs(
    plant: Plant,
    controller: Controller,
    reference: Reference,
    settings: SimulationSettings,
    sensing: Sensing,
    chunk: Any,
    q0: Any,
    v0: Any,
) -> tuple[np.ndarray, np.ndarray]:
    """Check the arguments of :func:`~smcvel_pin.sim.loop.simulate`; the initial state."""
    for name, value, kind in (
        ("plant", plant, Plant),
        ("controller", controller, Controller),
        ("reference", reference, Reference),
        ("settings", settings, SimulationSettings),
        ("sensing", sensing, Sensing),
    ):
        if not isinstance(value, kind):
            hint = f" (build one: {kind.__name__}(**values))" if isinstance(value, dict) else ""
            if isinstance(value, tuple) and value and isinstance(value[0], kind):
                example = ": reference, q0 = SinusoidReference.for_robot(robot)"
                hint = f" whose first item is a {kind.__name__}; unpack it" + (
                    example if name == "reference" else ""
                )
            raise val.InvalidInputError(
                f"{name} must be a {kind.__name__}, got {type(value).__name__}{hint}"
            )
        if name in ("controller", "reference") and not hasattr(value, "nv"):
            base = kind.__name__
            raise val.InvalidInputError(
                f"the {name} {type(value).__name__} has no nv: its __init__ must call "
                f"super().__init__(nv) ({base}.__init__ sets it)"
            )
    if isinstance(chunk, bool) or not isinstance(chunk, int | np.integer) or chunk < 1:
        raise val.InvalidInputError(f"chunk = {chunk!r} is not allowed: it must be an integer >= 1")
    end = reference.end
    if end is not None and end < settings.duration * (1.0 - 1e-12):
        raise val.InvalidInputError(
            f"the reference ends at t = {end:g} s, before the trip's duration = "
            f"{settings.duration:g} s: give it samples up to T (or SampledReference(..., "
            "extrapolate=True))"
        )
    n = plant.n
    for what, size in (("controller", controller.nv), ("reference", reference.nv)):
        if size != n:
            raise DimensionError(f"the {what} has nv = {size}, the plant has nv = {n}")
    owner = f"the plant has nv = {n}"
    q_init = val.vector(np.zeros(n) if q0 is None else q0, n, "q0", owner)
    v_init = val.vector(np.zeros(n) if v0 is None else v0, n, "v0", owner)
    return q_init, v_init


def diverged(
    plant: Plant,
    settings: SimulationSettings,
    bad: tuple[int, int, int, str, float],
    k0: int,
    t_bad: float,
    result: Any,
) -> SimulationDivergedError:
    """The error for the first bad record ``bad`` of :func:`_first_bad` in the chunk that
    starts at step k0, with the result recorded up to there."""
    _, instant, j, quantity, value = bad
    joint_name = plant.robot.joint_names[j]
    unit, limit = _LIMITS[quantity]
    bound = getattr(settings, limit) if limit else None
    beyond = (
        f", beyond the limit {bound:g} {unit}"
        if bound is not None and np.isfinite(value)
        else " (not finite)"
    )
    return SimulationDivergedError(
        f"the simulation diverged at t = {t_bad:.6g} s (step {k0 + instant}): the "
        f"{quantity} of joint {joint_name!r} is {value:.6g}{' ' + unit if unit else ''}"
        f"{beyond}; {_rows(len(result.log))} kept up to there",
        time=t_bad,
        joint=j,
        joint_name=joint_name,
        quantity=quantity,
        value=value,
        result=result,
        step=k0 + instant,
    )


__all__ = ["available_memory", "check_inputs", "check_log_fits", "log_bytes"]
