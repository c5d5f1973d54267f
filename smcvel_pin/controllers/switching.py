"""Switching functions φ(s) for the sliding-mode term, and the continuous sign of eq. (56).

The compensation Δu_sl of eq. (47) multiplies a gain by sign(s). Its discontinuity makes
the command chatter; Sec. VII replaces it by the continuous approximation (eq. 56)

    sign(s_i) → s_i / (|s_i| + δ_i),   δ_i > 0.

All functions here are odd, bounded by 1 and, but for ``"sign"``, continuous:

- ``"sign"``: the discontinuous sign (δ unused), sign(0) = 0;
- ``"eq56"``: s / (|s| + δ), the paper's choice (default);
- ``"sat"``: the saturation s/δ clipped to [−1, 1] (boundary layer of width δ);
- ``"tanh"``: tanh(s/δ).

Each comes as a vectorized numpy function and a scalar one (for the per-joint fast path).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from .._validation import choice


def _sign_array(s: np.ndarray, delta: np.ndarray) -> np.ndarray:
    return np.sign(s)


def _sign_scalar(s: float, delta: float) -> float:
    return 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)


def _eq56_array(s: np.ndarray, delta: np.ndarray) -> np.ndarray:
    return s / (np.abs(s) + delta)


def _eq56_scalar(s: float, delta: float) -> float:
    return s / (abs(s) + delta)


def _sat_array(s: np.ndarray, delta: np.ndarray) -> np.ndarray:
    return np.clip(s / delta, -1.0, 1.0)


def _sat_scalar(s: float, delta: float) -> float:
    x = s / delta
    return 1.0 if x > 1.0 else (-1.0 if x < -1.0 else x)


def _tanh_array(s: np.ndarray, delta: np.ndarray) -> np.ndarray:
    return np.tanh(s / delta)


def _tanh_scalar(s: float, delta: float) -> float:
    return math.tanh(s / delta)


class SwitchingFunction(NamedTuple):
    """A switching function φ(s; δ) in two forms."""

    name: str
    array: Callable[[np.ndarray, np.ndarray], np.ndarray]
    scalar: Callable[[float, float], float]


SWITCHING_FUNCTIONS: dict[str, SwitchingFunction] = {
    "eq56": SwitchingFunction("eq56", _eq56_array, _eq56_scalar),
    "sat": SwitchingFunction("sat", _sat_array, _sat_scalar),
    "sign": SwitchingFunction("sign", _sign_array, _sign_scalar),
    "tanh": SwitchingFunction("tanh", _tanh_array, _tanh_scalar),
}


def switching_function(name: str) -> SwitchingFunction:
    """The switching function called ``name`` (one of :data:`SWITCHING_FUNCTIONS`)."""
    return SWITCHING_FUNCTIONS[choice(name, "switching function", SWITCHING_FUNCTIONS)]


def phi(s: np.ndarray, delta: float | np.ndarray = 1e-3, name: str = "eq56") -> np.ndarray:
    """φ(s; δ) elementwise, for analysis and plots."""
    fn = switching_function(name)
    return fn.array(np.asarray(s, dtype=float), np.asarray(delta, dtype=float))
