"""Input checks shared by every module: clear errors that name the value and what is allowed."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from .exceptions import DimensionError, InvalidInputError, UnknownNameError


def element_view(arr: np.ndarray) -> Any:
    """A memoryview on a float64 array: writing one element through it is about twice as
    fast as through numpy (the hot loops write per joint)."""
    return memoryview(arr)  # type: ignore[arg-type]


def vector(value: Any, size: int, name: str, owner: str) -> np.ndarray:
    """Return ``value`` as a finite float64 vector of ``size`` entries.

    ``owner`` completes the message, e.g. "the model has nq = 3".
    """
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be a vector of numbers, got {value!r}") from exc
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise DimensionError(f"{name} must be a 1-D vector, got an array of shape {arr.shape}")
    if arr.shape[0] != size:
        raise DimensionError(f"{name} has {arr.shape[0]} entries, {owner}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise InvalidInputError(f"{name}[{bad}] = {arr[bad]} is not finite")
    return np.ascontiguousarray(arr)


def per_joint(
    value: Any,
    size: int,
    name: str,
    *,
    minimum: float | None = None,
    strict: bool = False,
    unit: str = "",
) -> tuple[float, ...]:
    """Broadcast a scalar or check a sequence of ``size`` values; return a tuple of floats.

    ``minimum`` with ``strict`` gives "must be > minimum", without it ">= minimum".
    """
    if np.ndim(value) == 0:
        values = [value] * size
    else:
        values = list(np.asarray(value, dtype=object).ravel())
        if len(values) != size:
            raise DimensionError(
                f"{name} has {len(values)} entries, expected one value or {size} (one per joint)"
            )
    out = []
    for k, v in enumerate(values):
        where = name if np.ndim(value) == 0 else f"{name}[{k}]"
        out.append(scalar(v, where, minimum=minimum, strict=strict, unit=unit))
    return tuple(out)


def scalar(
    value: Any,
    name: str,
    *,
    minimum: float | None = None,
    strict: bool = False,
    maximum: float | None = None,
    unit: str = "",
) -> float:
    """Check a finite real number against optional bounds and return it as a float."""
    if isinstance(value, bool):
        raise InvalidInputError(f"{name} must be a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be a number, got {value!r}") from exc
    suffix = f" {unit}" if unit else ""
    if not math.isfinite(x):
        raise InvalidInputError(f"{name} = {x} is not finite")
    if minimum is not None:
        if strict and not x > minimum:
            raise InvalidInputError(f"{name} = {x}{suffix} is not allowed: it must be > {minimum}")
        if not strict and not x >= minimum:
            raise InvalidInputError(f"{name} = {x}{suffix} is not allowed: it must be >= {minimum}")
    if maximum is not None and not x <= maximum:
        raise InvalidInputError(f"{name} = {x}{suffix} is not allowed: it must be <= {maximum}")
    return x


def choice(value: Any, name: str, allowed: Iterable[str]) -> str:
    """Check that ``value`` is one of the ``allowed`` names."""
    names = sorted(allowed)
    if not isinstance(value, str) or value not in names:
        raise UnknownNameError(f"unknown {name} {value!r}; known: {', '.join(names)}")
    return value
