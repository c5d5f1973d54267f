"""The model calls a compiled law makes (:mod:`smcvel_pin.control.compiled`): τ = RNEA(q,
q̇, a) (eq. 4) and g(q) on the nominal model, written into an array the law gives.

Each is one function with two forms: the Python one below (Pinocchio's Python bindings,
what the law calls on the Python loop, with ``model`` a :class:`LawModel`) and, registered
with numba by :func:`register_numba_forms`, a ctypes call of the C++ functions of
``cpp/compiled_law.hpp`` (what the compiled law calls, with ``model`` the address of the
run's C++ workspace of the nominal model). Both evaluate the same Pinocchio algorithm on
the same numbers, bit for bit. Neither validates more than sizes: these are the
checked-once calls of a loop (the law's arrays are made by the library).
"""

from __future__ import annotations

import ctypes
import importlib
from typing import Any

import numpy as np

from ..exceptions import InvalidInputError
from ..model.robot import RobotModel

_OVERLOADED = False


class LawModel:
    """What a law's ``model`` argument is on the Python loop: the nominal model and a
    Pinocchio data of its own (the native loop passes a pointer to its C++ twin)."""

    __slots__ = ("data", "model", "nv")

    def __init__(self, robot: RobotModel) -> None:
        self.model = robot.model
        self.data = robot.model.createData()
        self.nv = robot.nv


def _no_model(name: str) -> InvalidInputError:
    return InvalidInputError(
        f"the law calls {name}(model, ...) but has no model: give CompiledLaw(..., model=robot)"
    )


def rnea(model: Any, q: np.ndarray, v: np.ndarray, a: np.ndarray, tau: np.ndarray) -> None:
    """τ = M(q) a + C(q, q̇) q̇ + g(q) [N·m] on the nominal model (eq. 4, Pinocchio's RNEA),
    written into ``tau``; q [rad], v [rad/s], a [rad/s²], each n float64 values.

    Inside a compiled law this calls the C++ RNEA directly (a wrong size raises
    ValueError, which the law reports as its exception).
    """
    import pinocchio as pin

    if model is None:
        raise _no_model("rnea")
    tau[:] = pin.rnea(model.model, model.data, q, v, a)


def gravity(model: Any, q: np.ndarray, g: np.ndarray) -> None:
    """The generalized gravity g(q) [N·m] on the nominal model, written into ``g``."""
    import pinocchio as pin

    if model is None:
        raise _no_model("gravity")
    g[:] = pin.computeGeneralizedGravity(model.model, model.data, q)


def register_numba_forms() -> None:
    """numba's forms of :func:`rnea` and :func:`gravity`: ctypes calls of the C++
    functions of ``cpp/compiled_law.hpp`` (their addresses from the native module)."""
    global _OVERLOADED
    if _OVERLOADED:
        return
    from numba import types
    from numba.core.errors import TypingError
    from numba.extending import overload

    # the extension itself (smcvel_pin.sim.native, which decides whether the native loop is
    # on, imports this package: importing it back would close a circle)
    extension = importlib.import_module(f"{__package__.rpartition('.')[0]}._native")
    symbols = extension.compiled_law_symbols()
    p = ctypes.c_void_p
    c_rnea = ctypes.CFUNCTYPE(ctypes.c_int, p, ctypes.c_int64, p, p, p, p)(symbols["rnea"])
    c_gravity = ctypes.CFUNCTYPE(ctypes.c_int, p, ctypes.c_int64, p, p)(symbols["gravity"])

    def check(name: str, **arrays: Any) -> None:
        for arg, ty in arrays.items():
            ok = isinstance(ty, types.Array) and ty.ndim == 1 and ty.dtype == types.float64
            if not ok or ty.layout != "C":
                raise TypingError(
                    f"{name}: {arg} must be a contiguous 1-D float64 array, got {ty} "
                    "(a slice a[i:j] is contiguous, a[::k] is not)"
                )

    @overload(rnea)
    def _rnea(model: Any, q: Any, v: Any, a: Any, tau: Any) -> Any:
        check("rnea", q=q, v=v, a=a, tau=tau)

        def impl(model: Any, q: Any, v: Any, a: Any, tau: Any) -> None:  # pragma: no cover
            n = q.shape[0]
            if v.shape[0] != n or a.shape[0] != n or tau.shape[0] != n:
                raise ValueError("rnea: q, v, a and tau must have the same size")
            if c_rnea(model, n, q.ctypes.data, v.ctypes.data, a.ctypes.data, tau.ctypes.data):
                raise ValueError("rnea: the arrays do not have nv values (or no model)")

        return impl

    @overload(gravity)
    def _gravity(model: Any, q: Any, g: Any) -> Any:
        check("gravity", q=q, g=g)

        def impl(model: Any, q: Any, g: Any) -> None:  # pragma: no cover
            n = q.shape[0]
            if g.shape[0] != n:
                raise ValueError("gravity: q and g must have the same size")
            if c_gravity(model, n, q.ctypes.data, g.ctypes.data):
                raise ValueError("gravity: the arrays do not have nv values (or no model)")

        return impl

    _OVERLOADED = True


__all__ = ["LawModel", "gravity", "register_numba_forms", "rnea"]
