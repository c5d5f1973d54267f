"""Switching functions φ(s; δ) for the sliding-mode term, and the continuous sign of eq. (56).

The compensation Δu_sl of eq. (47) multiplies a gain by sign(s). Its discontinuity makes
the command chatter; Sec. VII replaces it by the continuous approximation (eq. 56)

    sign(s_i) → s_i / (|s_i| + δ_i),   δ_i > 0.

All functions here are odd, bounded by 1 and, but for ``"sign"``, continuous:

- ``"sign"``: the discontinuous sign (δ unused), sign(0) = 0;
- ``"eq56"``: s / (|s| + δ), the paper's choice (default);
- ``"sat"``: the saturation s/δ clipped to [−1, 1] (boundary layer of width δ);
- ``"tanh"``: tanh(s/δ).

Each is one function on floats (what the controllers call per joint); :func:`phi` applies
it elementwise to arrays, for analysis and plots.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .. import _validation as val


def sign(s: float, delta: float) -> float:
    """sign(s), with sign(0) = 0 (δ unused)."""
    return 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)


def eq56(s: float, delta: float) -> float:
    """s / (|s| + δ), eq. (56)."""
    return s / (abs(s) + delta)


def sat(s: float, delta: float) -> float:
    """s/δ clipped to [−1, 1]."""
    x = s / delta
    return 1.0 if x > 1.0 else (-1.0 if x < -1.0 else x)


def tanh(s: float, delta: float) -> float:
    """tanh(s/δ)."""
    return math.tanh(s / delta)


#: The switching functions by name.
SWITCHING_FUNCTIONS: dict[str, Callable[[float, float], float]] = {
    "eq56": eq56,
    "sat": sat,
    "sign": sign,
    "tanh": tanh,
}


@val.known_keywords
def switching_function(name: str) -> Callable[[float, float], float]:
    """The switching function called ``name`` (one of :data:`SWITCHING_FUNCTIONS`)."""
    return SWITCHING_FUNCTIONS[val.choice(name, "switching function", SWITCHING_FUNCTIONS)]


@val.known_keywords
def phi(s: Any, delta: Any = 1e-3, name: str = "eq56") -> np.ndarray:
    """φ(s; δ) elementwise on arrays (δ > 0 broadcasts against s)."""
    fn = switching_function(name)
    arrays = []
    for label, value in (("s", s), ("delta", delta)):
        try:
            if val.has_bool(value):
                raise ValueError
            arrays.append(np.asarray(value, dtype=float))
        except (TypeError, ValueError) as exc:
            raise val.InvalidInputError(f"{label} must be numbers, got {value!r}") from exc
    x, d = arrays
    if not np.all(d > 0.0):  # False for NaN too
        raise val.InvalidInputError(f"delta = {delta!r} is not allowed: it must be > 0")
    try:
        np.broadcast_shapes(x.shape, d.shape)
    except ValueError as exc:
        raise val.DimensionError(
            f"delta has shape {d.shape}, which does not broadcast against s of shape {x.shape}"
        ) from exc
    out: np.ndarray = np.vectorize(fn, otypes=[float])(x, d)
    return out


__all__ = ["SWITCHING_FUNCTIONS", "eq56", "phi", "sat", "sign", "switching_function", "tanh"]
