"""A control law of one's own, written as a Python function over arrays and compiled once
with numba, so that the native loop calls it at each control period without the
interpreter (``pip install smcvel-pin[jit]`` brings numba).

The law is one function with this signature (the names are free, the order is not)::

    def law(t, q, v, ref, state, params, model, u):
        ...            # write the command into u[0 .. n-1]
        return 0       # or nothing; a nonzero int says the step failed

- ``t``: the time [s] of the control step; ``q`` [rad], ``v`` [rad/s]: the measured joint
  positions and velocities (n values); ``ref``: [q̇_d (n) [rad/s], q̈_d (n) [rad/s²],
  ψ_d (n) [rad]], the reference row of :class:`~smcvel_pin.control.FloatController`
  (ψ_d = ∫q̇_d, so ξ = ψ_d − (q − q0) is the integral of the velocity error);
- ``state``: the law's own state (its integrators, a previous value), set at each
  :meth:`~CompiledLaw.reset` from the initial state (or by the ``reset`` function) and
  carried from step to step; ``params``: its parameters (gains; the ``reset`` function
  may set some, the period Tc say);
- ``model``: the nominal model, to pass to :func:`rnea` (τ = M(q) a + C(q, q̇) q̇ + g(q),
  eq. 4, one Pinocchio RNEA) and :func:`gravity` (g(q)); None/null without a model;
- ``u``: the command, n values (a torque [N·m] for the torque drive, a voltage [V] for the
  voltage drive), NaN on entry: an entry the law does not write stays NaN, and the run stops
  as diverged at that step.

Why this shape: arrays in, the command written in place and an int code out are what a
C function can take and give, so the same function is the Python loop's law (run as is,
on numpy arrays) and, compiled by ``numba.njit`` inside a ``numba.cfunc`` entry point, the
native loop's (``cpp/compiled_law.hpp`` calls its address; the model calls go to C++
through a pointer, not through Python). The model is offered as two calls rather than as
precomputed terms so that a law pays for what it uses: PD + gravity one g(q), an inverse
dynamics or sliding-mode law one RNEA at the acceleration it chose (fact 3 of the design:
no law of this family needs M or C formed).

What the law may do: arithmetic on floats and float arrays, loops, ``math`` functions,
small numpy expressions, calls to :func:`rnea`, :func:`gravity` and other ``njit``
functions. What it may not: touch Python objects (lists, dicts, the RobotModel; numba
refuses them when it compiles, with the line), allocate in the hot loop (numpy
expressions that build arrays are allowed but each costs an allocation), keep ``q``,
``v`` or ``ref`` (they are copies made for the step: writing them has no effect on the
run), change ``params`` (allowed, but then the law is no longer what its description
says). An exception raised inside (an ``IndexError`` of an index out of bounds with
``boundscheck=True``, the default, or the law's own ``raise``) cannot cross compiled code:
the entry point turns it into the code −1, and the loop re-runs the law's Python form at
the same inputs to name the exception. Every failure is the loop's typed error, with the
time and the step, as for a built-in law: a nonzero code or an exception
:class:`~smcvel_pin.exceptions.ControllerFailedError`, a NaN or infinite command
:class:`~smcvel_pin.exceptions.SimulationDivergedError`.

Bit for bit: the native run equals the Python run of the same law (every log field,
``tests/native/test_compiled_law.py``) because numba performs the same IEEE operations in the
same order: it is compiled without fastmath (refused: it reassociates sums and fuses a*b+c
into one FMA: on this project's AMD EPYC, (1 + 2⁻³⁰)(1 − 2⁻³⁰) − 1 gives −2⁻⁶⁰ instead
of 0) and LLVM contracts nothing without it (no FMA
in the generated code, checked). What differs: numpy's own vectorised transcendental
functions on arrays (``np.tanh(x)`` on an array uses numpy's SIMD code, different from the
C library's tanh in the last bit for about 28 % of arguments; numba's calls the C
library): write ``math.tanh(x[j])`` per element, which both forms compute with the C
library; and reductions (``np.sum``, ``@``), which numpy sums pairwise and numba in order.

The state lives in C++ during a native run (the Python object's ``state`` is not updated;
the signals, the state's first blocks, are logged). Each run has its own state and model
workspace, so runs may step on several threads at once; the law must keep nothing else.

Without numba the same law runs on the Python loop (``loop="auto"``) or the hybrid
loop (``loop="hybrid"``: its Python form inside the native plant loop), and says so
once (a :class:`~smcvel_pin.exceptions.JitUnavailableWarning`).

In the native loop the law is a named spec as the built-in laws are: its
:attr:`~CompiledLaw.constants` is a :class:`CompiledLawSpec` (the entry point's address,
nv, the parameters, the state after reset, the signals' count, the error callback),
which the C++ struct of the same name mirrors (``cpp/compiled_law.hpp``; its
``make_controller`` overload is one line of ``controller_factories()`` in
``cpp/bindings.cpp``). :func:`~smcvel_pin.sim.batch.simulate_batch` steps compiled laws
beside built-in ones on its threads, the GIL released: each run owns its law's state,
parameters and model workspace, and only a failing step takes the GIL (to raise).
"""

from __future__ import annotations

import inspect
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _validation as val
from ..exceptions import (
    CompiledLawError,
    DimensionError,
    InvalidInputError,
    JitUnavailableWarning,
)
from ..model.robot import RobotModel
from .base import Array, FloatController, Floats
from .law_model import LawModel, gravity, register_numba_forms, rnea

#: The parameters of a law, in order (any names).
LAW_PARAMETERS = ("t", "q", "v", "ref", "state", "params", "model", "u")

#: The code the entry point returns for an exception raised inside the compiled law.
EXCEPTION_CODE = -1


# ---------------------------------------------------------------------------- numba
_LOCK = threading.Lock()
_WARNED = False
#: (law's Python function, n, state size, params size, boundscheck) -> (cfunc, address)
_COMPILED: dict[tuple[Any, ...], tuple[Any, int]] = {}


def jit_unavailable_reason() -> str | None:
    """Why a compiled law cannot be compiled here (None: numba is there). Whether the native
    loop is on is :func:`smcvel_pin.sim.native.supports`'s to say (it asks this then)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return "numba is not installed (pip install smcvel-pin[jit])"
    return None


def _warn_once(reason: str) -> None:
    global _WARNED
    if not _WARNED:
        _WARNED = True
        val.warn_user(
            f"compiled laws run on the Python loop (or loop='hybrid'): {reason}",
            JitUnavailableWarning,
        )


def _entry_point(law: Callable[..., Any], sizes: tuple[int, int, int], boundscheck: bool) -> Any:
    """The law compiled (``njit``, no fastmath) inside its C entry point (``cfunc``)."""
    import numba
    from numba import carray, types

    n, n_state, n_params = sizes
    jitted = numba.njit(law, fastmath=False, boundscheck=boundscheck, nogil=True)
    f64, ptr = types.float64, types.CPointer(types.float64)
    arr = types.Array(f64, 1, "C")
    args = (f64, arr, arr, arr, arr, arr, types.voidptr, arr)  # the law's, as in the module doc
    try:
        jitted.compile(args)
    except Exception as exc:
        raise CompiledLawError(
            f"numba cannot compile the law {_name(law)}: {type(exc).__name__}: {exc}"
        ) from exc
    returns = jitted.nopython_signatures[0].return_type
    if isinstance(returns, types.Integer | types.Boolean):
        code_of = numba.njit(lambda r: np.int32(r))
    elif returns == types.none:
        code_of = numba.njit(lambda r: np.int32(0))
    else:
        raise CompiledLawError(
            f"the law {_name(law)} returns {returns}: it must write the command into u and "
            "return nothing or an int code (0: success)"
        )
    m, s_size, p_size = 3 * n, n_state, n_params

    def entry(t, q, v, ref, state, params, model, u):
        try:
            r = jitted(
                t,
                carray(q, n),
                carray(v, n),
                carray(ref, m),
                carray(state, s_size),
                carray(params, p_size),
                model,
                carray(u, n),
            )
        except Exception:
            return EXCEPTION_CODE
        return code_of(r)

    signature = types.int32(f64, ptr, ptr, ptr, ptr, ptr, types.voidptr, ptr)
    return numba.cfunc(signature, nogil=True)(entry)


def _name(law: Callable[..., Any]) -> str:
    return f"{getattr(law, '__module__', '?')}:{getattr(law, '__qualname__', repr(law))}"


# ---------------------------------------------------------------------------- the controller
@val.known_keywords
class CompiledLaw(FloatController):
    """A controller from a law function (see the module docstring for its signature).

    Args:
        law: the law, a Python function (or a ``numba.njit`` one: its ``py_func`` is
            taken; one compiled with ``fastmath`` is refused).
        model: the nominal :class:`~smcvel_pin.model.robot.RobotModel` the law's
            ``model`` calls evaluate (None: a model-free law; then ``nv`` is needed).
        nv: the number of joints (default: ``model.nv``).
        params: the law's parameters, a 1-D array of floats (its gains...).
        state: its initial state, a 1-D array of floats (default: empty).
        signals: names of per-joint blocks of the state (the first ``len(signals)·nv``
            values, nv each, in order), logged as the controller's signals.
        reset: optional ``reset(t0, q0, v0, period, state, params)`` run in Python at each
            reset, after the state was set to its initial value (q0 [rad], v0 [rad/s],
            period Tc [s]): to store q0 or Tc in the state, say.
        boundscheck: compile with index checks (an index out of bounds is then the law's
            exception, not a read beside the array); the default, True.

    Raises:
        CompiledLawError: the law does not take the 8 arguments of the signature, or was
            compiled with fastmath; ``signals`` need more state than given.
        DimensionError: ``nv`` differs from the model's.
    """

    def __init__(
        self,
        law: Callable[..., Any],
        model: RobotModel | None = None,
        *,
        nv: int | None = None,
        params: Any = (),
        state: Any = (),
        signals: Sequence[str] = (),
        reset: Callable[..., Any] | None = None,
        boundscheck: bool = True,
    ) -> None:
        if model is not None and not isinstance(model, RobotModel):
            raise InvalidInputError(f"model must be a RobotModel or None, got {model!r}")
        if nv is None:
            if model is None:
                raise InvalidInputError("give nv (the number of joints) or a model")
            nv = model.nv
        super().__init__(nv)
        if model is not None and model.nv != self.nv:
            raise DimensionError(f"nv = {self.nv} but the model has nv = {model.nv}")
        self.law = _python_form(law)
        self.robot = model
        self.params = _floats(params, "params")
        self.state0 = _floats(state, "state")
        self.signal_names = tuple(str(s) for s in signals)
        if len(set(self.signal_names)) != len(self.signal_names):
            raise CompiledLawError(f"signals {self.signal_names} has a name twice")
        need = len(self.signal_names) * self.nv
        if need > self.state0.size:
            raise CompiledLawError(
                f"signals {self.signal_names} need {need} state values ({self.nv} per signal), "
                f"the state has {self.state0.size}"
            )
        if reset is not None and not callable(reset):
            raise CompiledLawError(f"reset must be a function or None, got {reset!r}")
        self.reset_law = reset
        self.boundscheck = bool(boundscheck)
        self._init_runtime()

    def _init_runtime(self) -> None:
        n = self.nv
        self.state = self.state0.copy()
        self._u = np.full(n, np.nan)
        self._model = None if self.robot is None else LawModel(self.robot)
        self._signals: dict[str, Any] = {}

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state.pop("_model", None)  # Pinocchio's data: made anew on the other side
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._model = None if self.robot is None else LawModel(self.robot)

    # -------------------------------------------------------------- the Python form
    def reset(self, t0: float, q0: Any, v0: Any, period: float) -> None:
        super().reset(t0, q0, v0, period)
        self.state = self.state0.copy()
        if self.reset_law is not None:
            assert self.period is not None
            self.reset_law(
                self.t0, self.q0.copy(), self.v0.copy(), self.period, self.state, self.params
            )
        self._signals = {}

    def step(self, t: float, q: Floats, v: Floats, qa: Array, va: Array, ref: Floats) -> Floats:
        u = self._u
        u.fill(np.nan)
        code = self.law(
            t, qa.copy(), va.copy(), np.array(ref), self.state, self.params, self._model, u
        )
        if code is not None and (not isinstance(code, int | np.integer) or code != 0):
            raise self.failure(code)
        if self.record:
            n = self.nv
            self._signals = {
                name: self.state[k * n : (k + 1) * n].tolist()
                for k, name in enumerate(self.signal_names)
            }
        return u.tolist()

    def failure(self, code: Any) -> CompiledLawError:
        """The error for a law's return value ``code`` that is not success."""
        if isinstance(code, int | np.integer):
            return CompiledLawError(f"the law {self.name} returned {int(code)} (0 is success)")
        return CompiledLawError(
            f"the law {self.name} returned {code!r}: it must write the command into u and "
            "return nothing or an int code (0: success)"
        )

    @property
    def name(self) -> str:
        return getattr(self.law, "__qualname__", repr(self.law))

    def signals(self) -> dict[str, np.ndarray]:
        return {k: np.array(v) for k, v in self._signals.items()}

    def describe(self) -> dict[str, Any]:
        return {
            "type": "CompiledLaw",
            "law": _name(self.law),
            "params": self.params.tolist(),
            "state": self.state0.tolist(),
            "signals": list(self.signal_names),
        }

    # -------------------------------------------------------------- the native form
    def native_unavailable(self) -> str | None:
        """Why this law cannot run on the native loop (None: it can; it is compiled now,
        once per process). Without numba it warns once and says so.

        Raises:
            CompiledLawError: numba is there but cannot compile the law.
        """
        reason = jit_unavailable_reason()
        if reason is not None:
            _warn_once(reason)
            return f"the controller is a CompiledLaw and {reason}"
        self.entry_point()
        return None

    def entry_point(self) -> int:
        """The address of the law's C entry point (compiled on first use, then cached)."""
        key = (self.law, self.nv, self.state0.size, self.params.size, self.boundscheck)
        with _LOCK:
            found = _COMPILED.get(key)
            if found is None:
                register_numba_forms()
                cf = _entry_point(self.law, key[1:4], self.boundscheck)
                found = _COMPILED[key] = (cf, int(cf.address))
        return found[1]

    @property
    def constants(self) -> CompiledLawSpec:
        """What the native loop steps this law with (after :meth:`reset`): its
        :class:`CompiledLawSpec`, the law compiled first (once per process)."""
        return CompiledLawSpec(
            address=self.entry_point(),
            nv=self.nv,
            params=tuple(self.params.tolist()),
            state=tuple(self.state.tolist()),
            n_signals=len(self.signal_names),
            on_error=_ErrorCallback(self),
        )


@dataclass(frozen=True)
class CompiledLawSpec:
    """What the C++ ``CompiledLaw`` steps with (mirrored by ``cpp/compiled_law.hpp``)."""

    address: int  # the law's C entry point, a numba.cfunc's address
    nv: int  # joints: q, v, u have nv values, ref 3 nv
    params: tuple[float, ...]  # the law's parameters (its gains...)
    state: tuple[float, ...]  # its state after reset() (the C++ law's own copy)
    n_signals: int  # the first n_signals·nv values of the state are the logged signals
    on_error: Callable[..., None]  # on_error(code, t, q, v, ref, state_before): raises


class _ErrorCallback:
    """What the C++ law calls when the compiled law's step fails: raises the loop's typed
    error (the Python loop's own message, found by running the law's Python form at the
    same inputs when the code says "an exception inside")."""

    def __init__(self, controller: CompiledLaw) -> None:
        self.controller = controller

    def __call__(
        self, code: int, t: float, q: Floats, v: Floats, ref: Floats, state: Floats
    ) -> None:
        from ..exceptions import CommandSizeError, ControllerFailedError
        from ..sim.checks import _Crash

        ctrl = self.controller
        name = type(ctrl).__name__
        exc: BaseException | None = None
        if code == EXCEPTION_CODE:
            model = None if ctrl.robot is None else LawModel(ctrl.robot)
            u = np.full(ctrl.nv, np.nan)
            try:
                ctrl.law(
                    t,
                    np.array(q),
                    np.array(v),
                    np.array(ref),
                    np.array(state),
                    ctrl.params.copy(),
                    model,
                    u,
                )
            except Exception as raised:
                exc = raised
            if exc is None:
                message = (
                    f"the controller {name}: its compiled law {ctrl.name} raised an exception "
                    "(compiled code cannot say which; its Python form does not raise at the "
                    "same inputs)"
                )
                raise _Crash(ControllerFailedError, message)
        else:
            exc = ctrl.failure(code)
        kind = CommandSizeError if isinstance(exc, DimensionError) else ControllerFailedError
        raise _Crash(kind, f"the controller {name} raised {type(exc).__name__}: {exc}") from exc


# ---------------------------------------------------------------------------- checks
def _python_form(law: Any) -> Callable[..., Any]:
    """The law's Python function, its signature checked (8 positional parameters)."""
    options = getattr(law, "targetoptions", None)
    if options is not None:  # a numba dispatcher
        if options.get("fastmath"):
            raise CompiledLawError(
                "the law was compiled with fastmath, which reorders and fuses floating-point "
                "operations (the native run would not equal the Python one): give the plain "
                "function or njit it without fastmath"
            )
        law = law.py_func
    if not inspect.isfunction(law):
        raise CompiledLawError(f"the law must be a Python function, got {law!r}")
    params = list(inspect.signature(law).parameters.values())
    positional = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    if len(params) != len(LAW_PARAMETERS) or any(p.kind not in positional for p in params):
        got = ", ".join(p.name for p in params)
        raise CompiledLawError(
            f"the law {law.__qualname__}({got}) must take the 8 arguments "
            f"({', '.join(LAW_PARAMETERS)}) in that order"
        )
    return law


def _floats(value: Any, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64) if np.size(value) else np.zeros(0)
    if arr.ndim != 1:
        raise DimensionError(f"{name} must be a 1-D array of floats, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise InvalidInputError(f"{name}[{bad}] = {arr[bad]} is not finite")
    return np.array(arr)


__all__ = [
    "EXCEPTION_CODE",
    "LAW_PARAMETERS",
    "CompiledLaw",
    "CompiledLawSpec",
    "CompiledLawError",
    "JitUnavailableWarning",
    "LawModel",
    "gravity",
    "jit_unavailable_reason",
    "rnea",
]
