"""Straight-line versions of the per-joint hot loops, generated for a given robot.

The controllers' kernels and the plant's Euler step loop over the joints on Python floats.
For a handful of joints the loop's own cost (iterating, unpacking a dozen per-joint
constants, the index counter) is about a sixth of the step. :func:`straight_line` writes the
same statements once per joint with the constants as literals and compiles them, so the
body is the loop's arithmetic in the loop's order: the results are identical to the last
bit (the tests compare both on random inputs).

Floats become literals through ``repr``, which round-trips exactly. Objects the function
needs (lists updated in place, memoryviews, pinocchio's model and data, values that change
from run to run) become closure variables.

Robots with more than :data:`UNROLL_MAX_DOF` joints keep the loops (the generated code grows
with n; past a dozen joints the loop overhead is small next to rnea/aba).
"""

from __future__ import annotations

import hashlib
import linecache
import math
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from types import CodeType
from typing import Any

#: Robots with up to this many joints get straight-line kernels; above it, the loops.
UNROLL_MAX_DOF = 12


def enabled(n: int) -> bool:
    """Whether a robot with n joints gets straight-line code (read at each generation)."""
    return 0 < n <= UNROLL_MAX_DOF


def literal(value: Any) -> str:
    """A Python literal that evaluates to exactly ``value`` (a finite float or an int)."""
    if isinstance(value, bool):
        raise TypeError(f"not a number: {value!r}")
    if isinstance(value, int):
        return repr(value)
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"cannot inline the non-finite constant {x!r}")
    return f"({x!r})"


def straight_line(
    name: str,
    params: str,
    body: Sequence[str | Sequence[str]],
    joints: Sequence[Mapping[str, Any]],
    bound: Mapping[str, Any],
) -> Callable[..., Any]:
    """Compile ``def name(params): body``, where the joint loops of ``body`` are unrolled.

    ``body`` holds plain lines (a ``str``) and per-joint blocks (a sequence of ``str.format``
    templates, written once per joint: each joint's mapping in ``joints`` fills them, ``j``
    is the joint's index, floats are written with :func:`literal`). ``bound`` maps names to
    the objects the function uses (lists updated in place, memoryviews, pinocchio's model
    and data, values that change from run to run): they become its closure variables,
    which Python reads about as fast as locals and which cost nothing per call. The source
    is registered with :mod:`linecache`, so tracebacks through the function show its lines.
    """
    lines = [f"def _make({', '.join(bound)}):", f"    def {name}({params}):"]
    for part in body:
        if isinstance(part, str):
            lines.append(f"        {part}")
            continue
        for j, consts in enumerate(joints):
            fields = {"j": j, **{k: literal(v) for k, v in consts.items()}}
            lines += [f"        {line.format(**fields)}" for line in part]
    lines.append(f"    return {name}")
    code = _compile("\n".join(lines) + "\n", name)
    namespace: dict[str, Any] = {}
    exec(code, namespace)  # our own templates, filled with numbers only
    fn: Callable[..., Any] = namespace["_make"](**bound)
    return fn


#: Compiled sources kept (and shown in tracebacks); the oldest go first.
CACHE_SIZE = 256
_compiled: OrderedDict[str, CodeType] = OrderedDict()


def _compile(source: str, name: str) -> CodeType:
    """Compile once per distinct source (one per robot, gains and step, not per run); the
    :data:`CACHE_SIZE` most recent are kept, with their lines in :mod:`linecache`."""
    code = _compiled.get(source)
    if code is not None:
        _compiled.move_to_end(source)
        return code
    digest = hashlib.sha1(source.encode(), usedforsecurity=False).hexdigest()[:12]
    filename = f"<smcvel_pin generated {name} {digest}>"
    code = compile(source, filename, "exec")
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    _compiled[source] = code
    while len(_compiled) > CACHE_SIZE:
        _, old = _compiled.popitem(last=False)
        linecache.cache.pop(old.co_filename, None)
    return code


__all__ = ["UNROLL_MAX_DOF", "enabled", "literal", "straight_line"]
