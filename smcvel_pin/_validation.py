"""Input checks shared by every module: clear errors that name the value and what is allowed.

:func:`known_keywords` is the one mechanism for misspelt keyword arguments: the public
dataclasses and functions are decorated with it, and ``SimulationSettings(delt=1)`` raises
:class:`~smcvel_pin.exceptions.UnknownKeywordError` (a ``TypeError`` too) listing the
valid names, instead of Python's bare ``TypeError``.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import inspect
import math
import os
import sys
import types
import warnings
from collections.abc import Callable, Iterable
from typing import Any, TypeVar

import numpy as np

from .exceptions import DimensionError, InvalidInputError, UnknownKeywordError, UnknownNameError

_T = TypeVar("_T")


def _keyword_names(fn: Callable[..., Any], skip_first: bool) -> tuple[str, ...] | None:
    """The names ``fn`` takes by keyword, or None when it takes ``**kwargs``."""
    params = list(inspect.signature(fn).parameters.values())
    if skip_first and params:
        params = params[1:]
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return None
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return tuple(p.name for p in params if p.kind in kinds)


#: Keywords that were renamed, (owner, old name) -> what to say instead: the refusal of the
#: old name points to the new one (no alias: the old name is refused).
RENAMED: dict[tuple[str, str], str] = {}


def renamed_keyword(owner: str, old: str, pointer: str) -> None:
    """Make ``owner``'s refusal of the keyword ``old`` say ``pointer`` (the new name)."""
    RENAMED[owner, old] = pointer


def unknown_keyword(owner: str, name: str, valid: Iterable[str]) -> UnknownKeywordError:
    """The error for a keyword ``name`` that ``owner`` does not take."""
    if (owner, name) in RENAMED:
        return UnknownKeywordError(f"{owner} has no keyword {name!r}: it is {RENAMED[owner, name]}")
    names = list(valid)
    close = difflib.get_close_matches(name, names, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return UnknownKeywordError(
        f"{owner} got an unknown keyword {name!r}{hint}; valid names: {', '.join(names)}"
    )


def check_keywords(owner: str, given: Iterable[str], valid: Iterable[str]) -> None:
    """Raise :class:`UnknownKeywordError` for the first of ``given`` not in ``valid``."""
    allowed = tuple(valid)
    for name in given:
        if name not in allowed:
            raise unknown_keyword(owner, name, allowed)


def known_keywords(obj: _T) -> _T:
    """Decorate a class (its ``__init__``) or a function so that a keyword argument it does
    not take raises :class:`UnknownKeywordError` listing the valid names.

    Only the names are checked, before the call (a set lookup per keyword); everything else
    (missing arguments, too many positional ones) is Python's own ``TypeError``.
    """
    if isinstance(obj, type) and issubclass(obj, tuple) and hasattr(obj, "_fields"):
        return _known_fields(obj)  # type: ignore[return-value]
    if isinstance(obj, type):
        cls = obj
        init = cls.__init__  # type: ignore[misc]
        if dataclasses.is_dataclass(cls):
            valid = tuple(f.name for f in dataclasses.fields(cls) if f.init)
        else:
            found = _keyword_names(init, skip_first=True)
            if found is None:
                return obj
            valid = found
        cls.__init__ = _checking(init, cls.__name__, valid, valid)  # type: ignore[misc]
        return obj
    fn: Callable[..., Any] = obj  # type: ignore[assignment]
    names = _keyword_names(fn, skip_first=False)
    if names is None:
        return obj
    valid = tuple(n for n in names if n not in ("self", "cls"))
    return _checking(fn, f"{fn.__qualname__}()", names, valid)  # type: ignore[return-value]


def _known_fields(cls: type) -> type:
    """:func:`known_keywords` for a ``NamedTuple``, whose fields are set by ``__new__``."""
    fields = tuple(cls._fields)  # type: ignore[attr-defined]
    checked = _checking(cls.__new__, cls.__name__, fields, fields)
    cls.__new__ = staticmethod(checked)  # type: ignore[method-assign]
    return cls


def _checking(
    call: Callable[..., Any], owner: str, allowed: Iterable[str], valid: tuple[str, ...]
) -> Callable[..., Any]:
    """``call`` behind the check of its keyword names (``valid``: those the error lists)."""
    names = frozenset(allowed)

    @functools.wraps(call)
    def checked(*args: Any, **kwargs: Any) -> Any:
        if not names.issuperset(kwargs):
            check_keywords(owner, kwargs, valid)
        return call(*args, **kwargs)

    return checked


def warn_user(message: str, category: type[Warning] = UserWarning) -> None:
    """``warnings.warn`` attributed to the first caller outside this package (the user's
    line), however deep in the package (and its keyword-checking wrappers) it is raised."""
    package = os.path.dirname(os.path.abspath(__file__)) + os.sep
    frame: types.FrameType | None = sys._getframe(1)
    level = 2  # stacklevel 2: the caller of warn_user
    while frame is not None and frame.f_code.co_filename.startswith(package):
        frame, level = frame.f_back, level + 1
    warnings.warn(message, category, stacklevel=level)


def element_view(arr: np.ndarray) -> Any:
    """A memoryview on a float64 array: writing one element through it is about twice as
    fast as through numpy (the hot loops write per joint)."""
    return memoryview(arr)  # type: ignore[arg-type]


def has_bool(value: Any) -> bool:
    """True when ``value`` is a boolean or holds booleans (an array of dtype bool, or a list
    or tuple with one): numpy would silently read them as 0 and 1."""
    return _holds(value, (bool, np.bool_), "b")


def has_string(value: Any) -> bool:
    """True when ``value`` is a string or holds one: numpy would silently parse "1.5"."""
    return _holds(value, (str, bytes), "SU")


def _holds(value: Any, kinds: tuple[type, ...], dtype_kinds: str) -> bool:
    """True when ``value`` is of ``kinds``, or an array (of such a dtype kind, or of objects),
    list or tuple holding one."""
    if isinstance(value, kinds):
        return True
    if isinstance(value, np.ndarray):
        return value.dtype.kind in dtype_kinds or (
            value.dtype == object and any(_holds(x, kinds, dtype_kinds) for x in value.ravel())
        )
    if isinstance(value, list | tuple):
        return any(_holds(x, kinds, dtype_kinds) for x in value)
    return False


_F64 = np.dtype(np.float64)


def fast_vector(value: Any, size: int) -> bool:
    """True when ``value`` is already what :func:`vector` returns: a contiguous float64
    numpy vector of ``size`` finite values (then :func:`vector` returns it as is).

    The hot path of the model calls made inside a loop: about 0.4 µs for a few values
    (finiteness checked on them as Python floats, several times cheaper than np.isfinite);
    False sends the value to the full checks, which name what is wrong.
    """
    if type(value) is not np.ndarray or value.shape != (size,) or value.strides != (8,):
        return False
    if value.dtype is not _F64 and value.dtype != _F64:
        return False
    if size <= 64:
        return all(map(math.isfinite, value.tolist()))
    return bool(np.isfinite(value).all())


def vector(value: Any, size: int, name: str, owner: str) -> np.ndarray:
    """Return ``value`` as a finite float64 vector of ``size`` entries.

    ``owner`` completes the message, e.g. "the model has nq = 3". Booleans are refused, as
    :func:`scalar` refuses them.
    """
    if fast_vector(value, size):
        return value
    if not (isinstance(value, np.ndarray) and value.dtype == np.float64):
        if value is None:
            raise InvalidInputError(f"{name} is None: give a vector of {size} numbers ({owner})")
        if has_bool(value):
            raise InvalidInputError(f"{name} must be a vector of numbers, got booleans: {value!r}")
        if has_string(value):
            raise InvalidInputError(f"{name} must be a vector of numbers, got strings: {value!r}")
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be a vector of numbers, got {value!r}") from exc
    if arr.ndim == 0:
        if size != 1:
            raise DimensionError(
                f"{name} is a single number ({value!r}), expected a vector of {size} ({owner})"
            )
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
    if isinstance(value, str | bytes):  # float("0.05") would pass: a TOML or JSON slip
        raise InvalidInputError(f"{name} must be a number, got the string {value!r}")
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


def seed(value: Any, name: str = "seed") -> int | None:
    """A seed of random numbers: None or an integer >= 0 (not a boolean, not a float)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise InvalidInputError(
            f"{name} = {value!r} is not allowed: it must be an integer >= 0 (or None)"
        )
    return int(value)


def choice(value: Any, name: str, allowed: Iterable[str]) -> str:
    """Check that ``value`` is one of the ``allowed`` names."""
    names = sorted(allowed)
    if not isinstance(value, str) or value not in names:
        raise UnknownNameError(f"unknown {name} {value!r}; known: {', '.join(names)}")
    return value
