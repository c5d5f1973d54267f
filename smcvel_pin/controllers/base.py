"""The controller interface: what a user implements to plug a controller into the simulator.

A controller is a discrete-time system run every control period Tc (a multiple of the
integration step; the command is held in between, zero-order hold). It owns its
integrator states. The simulator calls

    controller.reset(t0, q0, v0, period)          once, before the run
    u = controller.compute(t, q, v, ref)          every control period

with the measured joint positions q [rad], velocities v = q̇ [rad/s] and the reference
sample ``ref`` (q̇_d, q̈_d, ψ_d; see :class:`~smcvel_pin.references.ReferenceSample`).
``u`` is the drive's command: a torque in [N·m] for the torque and ideal drives, a
voltage in [V] for the voltage drive. ``signals()`` returns the controller's last internal
signals (for logs) and ``describe()`` its settings (for summaries).

Minimal example (a velocity PI on top of gravity compensation)::

    class GravityPI(Controller):
        def __init__(self, robot, kp, ki):
            super().__init__(robot.nv)
            self.robot, self.kp, self.ki = robot, kp, ki

        def reset(self, t0, q0, v0, period):
            super().reset(t0, q0, v0, period)
            self.z = np.zeros(self.nv)              # ∫ velocity error

        def compute(self, t, q, v, ref):
            e = ref.velocity - v
            self.z += self.period * e
            return self.robot.gravity(q) + self.kp * e + self.ki * self.z

The built-in controllers also implement a private per-joint float kernel used by the
simulator (numpy calls on 3-vectors cost more than the arithmetic); their public
``compute`` is the same computation.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any

import numpy as np

from .. import _validation as val
from ..exceptions import DimensionError, InvalidInputError, SmcvelError
from ..references import ReferenceSample


def check_gain(value: Any, name: str, *, strict: bool = False) -> float | tuple[float, ...]:
    """A gain given as a scalar, a sequence or a diagonal matrix, as a float or a tuple.

    Every entry must be finite and >= 0 (> 0 with ``strict``).
    """
    if np.ndim(value) == 0:
        return val.scalar(value, name, minimum=0.0, strict=strict)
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


def gain_vector(value: Any, n: int, name: str, *, strict: bool = False) -> tuple[float, ...]:
    """A gain resolved to one value per joint (see :func:`check_gain`)."""
    g = check_gain(value, name, strict=strict)
    if isinstance(g, float):
        return (g,) * n
    if len(g) != n:
        raise DimensionError(f"{name} has {len(g)} entries, the controller has nv = {n}")
    return g


class Controller(ABC):
    """Base class of every controller; see the module docstring for the protocol.

    Attributes:
        nv: number of joints it commands.
        period: control period Tc in [s] (set by :meth:`reset`).
        t0, q0, v0: the instant, configuration and velocity of the last reset.
    """

    def __init__(self, nv: int) -> None:
        if not isinstance(nv, int | np.integer) or nv < 1:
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
        self.t0 = val.scalar(t0, "t0", unit="s")
        self.q0 = val.vector(q0, self.nv, "q0", f"the controller has nv = {self.nv}")
        self.v0 = val.vector(v0, self.nv, "v0", f"the controller has nv = {self.nv}")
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


class KernelController(Controller):
    """A controller whose step is a per-joint float kernel (the built-in ones).

    Subclasses implement ``_kernel(t, q, v, qa, va, ref) -> list[float]`` where q, v are
    lists of floats, qa, va the same q, v as float64 arrays (read-only) and ref the flat
    list [q̇_d (nv values), q̈_d (nv), ψ_d (nv)]. :meth:`compute` wraps it for numpy
    callers; the simulator calls the kernel directly.

    A subclass may also set ``_fast`` in :meth:`reset` to a function with the kernel's
    signature and results (the built-in ones compile a straight-line copy of their joint
    loop for the robot, see :mod:`smcvel_pin._unroll`); :meth:`_step_function` picks it.
    """

    _last: tuple[Any, ...] | None = None  # the last step's inputs and output (kernel)
    _fast: Callable[..., list[float]] | None = None  # the kernel as straight-line code

    def _step_function(self) -> Callable[..., list[float]]:
        """What the simulator calls each control step (after :meth:`reset`)."""
        return self._fast if self._fast is not None else self._kernel

    def _snapshot(self) -> tuple[Any, ...] | None:
        """The last step's inputs and output, frozen; cheap (the simulator keeps one per
        log row and turns them into signals at the end, all rows at once). q and v are
        copied: the simulator's lists change in place."""
        last = self._last
        if last is None:
            return None
        return (last[0][:], last[1][:], *last[2:])

    def _signals_from(self, snapshots: list[tuple[Any, ...]]) -> dict[str, np.ndarray]:
        """Signals of several steps from their snapshots: name -> (m, nv) arrays."""
        return {}

    def signals(self) -> dict[str, np.ndarray]:
        snap = self._snapshot()
        if snap is None:
            return {}
        return {k: v[0] for k, v in self._signals_from([snap]).items()}

    def _require_reset(self) -> None:
        if self.period is None:
            raise SmcvelError(
                f"{type(self).__name__}.reset(t0, q0, v0, period) must be called before compute()"
            )

    def compute(self, t: float, q: np.ndarray, v: np.ndarray, ref: ReferenceSample) -> np.ndarray:
        self._require_reset()
        n = self.nv
        owner = f"the controller has nv = {n}"
        qa = val.vector(q, n, "q", owner)
        va = val.vector(v, n, "v", owner)
        vd = val.vector(ref.velocity, n, "ref.velocity", owner)
        ad = val.vector(ref.acceleration, n, "ref.acceleration", owner)
        psid = val.vector(ref.integral, n, "ref.integral", owner)
        ref_row = vd.tolist() + ad.tolist() + psid.tolist()
        step = self._step_function()
        return np.array(step(float(t), qa.tolist(), va.tolist(), qa, va, ref_row))

    @abstractmethod
    def _kernel(
        self,
        t: float,
        q: list[float],
        v: list[float],
        qa: np.ndarray,
        va: np.ndarray,
        ref: list[float],
    ) -> list[float]:
        """One control step on plain floats; returns the command."""


class ConstantCommand(Controller):
    """A constant command (open loop); zero by default. Useful for tests and free motion."""

    def __init__(self, nv: int, command: Any = 0.0) -> None:
        super().__init__(nv)
        self.command = np.array(val.per_joint(command, self.nv, "command"), dtype=np.float64)

    def compute(self, t: float, q: np.ndarray, v: np.ndarray, ref: ReferenceSample) -> np.ndarray:
        return self.command.copy()

    def describe(self) -> dict[str, Any]:
        return {"type": "ConstantCommand", "command": self.command.tolist()}
