"""The controller interfaces: what a user implements to plug a controller into the simulator.

A controller is a discrete-time system run every control period Tc (a multiple of the
integration step; the command is held in between, zero-order hold). It owns its
integrator states. The simulator calls

    controller.reset(t0, q0, v0, period)          once, before the run
    u = controller.compute(t, q, v, ref)          every control period (Controller)
    u = controller.step(t, q, v, qa, va, ref)     every control period (FloatController)

with the measured joint positions q [rad], velocities v = q̇ [rad/s] and the reference
(q̇_d, q̈_d, ψ_d). ``u`` is the drive's command: a torque in [N·m] for the torque and ideal
drives, a voltage in [V] for the voltage drive.

Two ways to write one:

- :class:`Controller`: implement ``compute(t, q, v, ref)`` on numpy arrays, ``ref`` a
  :class:`~smcvel_pin.sim.references.ReferenceSample`. The simplest; each call converts
  arrays in and out (about 2 µs a step).
- :class:`FloatController`: implement ``step(t, q, v, qa, va, ref)`` on Python floats:
  q, v are lists, qa, va the same values as float64 arrays (for Pinocchio calls; do not
  write them) and ref the flat list [q̇_d (nv values), q̈_d (nv), ψ_d (nv)]. It returns
  the command as a list. For a handful of joints this is several times faster (a numpy
  call on a 3-vector costs more than the arithmetic); the built-in controllers are
  written this way, and ``compute`` comes for free.

Both may implement ``signals()`` (a dict of per-joint arrays, logged at the log rate;
the simulator sets ``record = True`` on the control steps whose signals it logs, so a
controller can skip building them otherwise) and ``describe()`` (settings for summaries).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _validation as val
from ..exceptions import (
    CommandShapeError,
    CommandValueError,
    DimensionError,
    InvalidInputError,
    SmcvelError,
)

if TYPE_CHECKING:
    from ..sim.references import ReferenceSample

#: The per-joint values a float controller works on, and their array twins (for Pinocchio).
Floats = list[float]
Array = np.ndarray


def check_gain(value: Any, name: str, *, strict: bool = False) -> float | tuple[float, ...]:
    """A gain given as a scalar, a sequence or a diagonal matrix, as a float or a tuple.

    Every entry must be finite and >= 0 (> 0 with ``strict``).
    """
    if np.ndim(value) == 0:
        return val.scalar(value, name, minimum=0.0, strict=strict)
    if val.has_bool(value):
        raise InvalidInputError(f"{name} must be numbers, got booleans: {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be numbers, got {value!r}") from exc
    if arr.ndim == 2:
        if arr.shape[0] != arr.shape[1] or np.any(arr - np.diag(np.diag(arr))):
            raise InvalidInputError(
                f"{name} must be a scalar, one value per joint or a diagonal matrix, "
                f"got a {arr.shape[0]}x{arr.shape[1]} matrix that is not diagonal"
            )
        arr = np.diag(arr)
    if arr.ndim != 1 or arr.size == 0:
        raise InvalidInputError(
            f"{name} must be a scalar, one value per joint or a diagonal matrix"
        )
    return tuple(
        val.scalar(x, f"{name}[{k}]", minimum=0.0, strict=strict) for k, x in enumerate(arr)
    )


def gain_vector(value: float | Sequence[float], n: int, name: str) -> list[float]:
    """A checked gain (see :func:`check_gain`) resolved to one value per joint."""
    if not isinstance(value, int | float):
        if len(value) != n:
            raise DimensionError(f"{name} has {len(value)} entries, the controller has nv = {n}")
        return list(value)
    return [float(value)] * n


def plain(g: Any) -> Any:
    """A gain for JSON: a float or a list."""
    return list(g) if isinstance(g, tuple) else g


@val.known_keywords
class Controller(ABC):
    """Base class of every controller; see the module docstring for the protocol.

    Attributes:
        nv: number of joints it commands.
        period: control period Tc in [s] (set by :meth:`reset`).
        t0, q0, v0: the instant, configuration and velocity of the last reset.
        record: True during the control steps whose :meth:`signals` the simulator logs.
    """

    record: bool = False

    def __init__(self, nv: int) -> None:
        if isinstance(nv, bool) or not isinstance(nv, int | np.integer) or nv < 1:
            raise InvalidInputError(f"nv = {nv!r} is not allowed: it must be an integer >= 1")
        self.nv = int(nv)
        self.period: float | None = None
        self.t0 = 0.0
        self.q0 = np.zeros(self.nv)
        self.v0 = np.zeros(self.nv)

    def reset(self, t0: float, q0: Any, v0: Any, period: float) -> None:
        """Start a run at time t0 [s] from (q0, v0), stepping every ``period`` [s].

        Subclasses that override this must call ``super().reset(...)`` and then zero their
        own integrators.
        """
        owner = f"the controller has nv = {self.nv}"
        self.t0 = val.scalar(t0, "t0", unit="s")
        self.q0 = val.vector(q0, self.nv, "q0", owner)
        self.v0 = val.vector(v0, self.nv, "v0", owner)
        self.period = val.scalar(period, "period", minimum=0.0, strict=True, unit="s")

    @abstractmethod
    def compute(self, t: float, q: np.ndarray, v: np.ndarray, ref: ReferenceSample) -> np.ndarray:
        """The command for the drive at time t [s] (advances the integrators by one period)."""

    def signals(self) -> dict[str, np.ndarray]:
        """The last step's internal signals, by name (empty by default)."""
        return {}

    def describe(self) -> dict[str, Any]:
        """Settings for summaries (JSON-friendly)."""
        return {"type": type(self).__name__}

    def __repr__(self) -> str:
        d = self.describe()
        items = ", ".join(f"{k}={v!r}" for k, v in d.items() if k != "type")
        return f"{type(self).__name__}(nv={self.nv}{', ' if items else ''}{items})"


class FloatController(Controller):
    """A controller that steps on Python floats; see the module docstring.

    Subclasses implement :meth:`step`; :meth:`compute` checks its numpy input and calls it.
    """

    @abstractmethod
    def step(self, t: float, q: Floats, v: Floats, qa: Array, va: Array, ref: Floats) -> Floats:
        """One control step at time t [s]: the command (nv floats).

        Args:
            q, v: joint positions [rad] and velocities [rad/s] as lists (do not keep or
                write them: the simulator updates them in place, and without sensors they
                may be the plant's own state).
            qa, va: the same values as float64 arrays, for Pinocchio calls (read-only).
            ref: [q̇_d (nv values) [rad/s], q̈_d (nv) [rad/s²], ψ_d (nv) [rad]].
        """

    def compute(self, t: float, q: np.ndarray, v: np.ndarray, ref: ReferenceSample) -> np.ndarray:
        if self.period is None:
            raise SmcvelError(
                f"{type(self).__name__}.reset(t0, q0, v0, period) must be called before compute()"
            )
        n = self.nv
        owner = f"the controller has nv = {n}"
        qa = val.vector(q, n, "q", owner)
        va = val.vector(v, n, "v", owner)
        row = [
            x
            for name, part in zip(("velocity", "acceleration", "integral"), ref, strict=True)
            for x in val.vector(part, n, f"ref.{name}", owner).tolist()
        ]
        return np.array(self.step(float(t), qa.tolist(), va.tolist(), qa, va, row))


@val.known_keywords
class ConstantCommand(FloatController):
    """A constant command (open loop); zero by default. Useful for tests and free motion."""

    def __init__(self, nv: int, command: Any = 0.0) -> None:
        super().__init__(nv)
        self.command = list(val.per_joint(command, self.nv, "command"))

    def step(self, t: float, q: Floats, v: Floats, qa: Array, va: Array, ref: Floats) -> Floats:
        return self.command

    @property
    def constants(self) -> ConstantSpec:
        """What the command is (the native loop's :class:`ConstantSpec`)."""
        return ConstantSpec(tuple(self.command))

    def describe(self) -> dict[str, Any]:
        return {"type": "ConstantCommand", "command": list(self.command)}


@dataclass(frozen=True)
class ConstantSpec:
    """What :class:`ConstantCommand` steps with (mirrored by ``cpp/controllers.hpp``)."""

    command: tuple[float, ...]  # [N·m] or [V], as the drive takes it


#: The per-step function the loop calls: (t, q, v, qa, va, ref) -> command.
StepFunction = Callable[[float, Floats, Floats, Array, Array, Floats], Floats]


def step_function(controller: Controller) -> StepFunction:
    """What the loop calls every control period: a float controller's ``step``, or an
    adapter that calls ``compute`` with numpy arrays."""
    if isinstance(controller, FloatController):
        return controller.step
    from ..sim.references import ReferenceSample  # once, not per step

    n, name = controller.nv, type(controller).__name__
    make_sample, compute, f64 = ReferenceSample._make, controller.compute, np.float64

    def adapter(
        t: float, q: list[float], v: list[float], qa: Any, va: Any, ref: list[float]
    ) -> list[float]:
        r = np.array(ref)
        sample = make_sample((r[:n], r[n : 2 * n], r[2 * n :]))  # per step: unchecked
        # q, v: copies of the measured arrays (the controller may keep them)
        value = compute(t, qa.copy(), va.copy(), sample)
        if type(value) is np.ndarray and value.dtype == f64:  # the common case: no checks
            out = value
        else:
            try:
                out = np.asarray(value)
                if out.dtype.kind not in "fiu":  # strings, booleans, objects: not a command
                    raise TypeError
                out = out.astype(f64, copy=False)
            except (TypeError, ValueError):
                shown = repr(value) if len(repr(value)) < 80 else repr(value)[:77] + "..."
                raise CommandValueError(
                    f"{name}.compute returned {shown}, expected {n} numbers (one per joint, "
                    "an array of floats)"
                ) from None
        if out.shape != (n,):
            raise CommandShapeError(f"{name}.compute returned shape {out.shape}, expected ({n},)")
        result: list[float] = out.tolist()
        return result

    return adapter


__all__ = [
    "Array",
    "ConstantCommand",
    "ConstantSpec",
    "Controller",
    "FloatController",
    "Floats",
    "StepFunction",
    "check_gain",
    "gain_vector",
    "plain",
    "step_function",
]
