"""The design file, ``design.json``: the designed gains and what they were designed for.

Written atomically (:mod:`smcvel_pin._io`); its ``"format"`` names it and its
``"designs"`` hold one entry per controller period, each with the fields of
:class:`~smcvel_pin.control.VelocityGains` and :class:`~smcvel_pin.control.SlidingModeGains`
plus the bounds, margins and conditions behind them. :func:`load_design` gives back the
two typed objects for a period (what ``smcvel-pin paper --gains`` and ``study`` use).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import fields
from pathlib import Path
from typing import Any, NamedTuple

from .. import _validation as val
from .._io import write_json
from ..control import SlidingModeGains, VelocityGains
from ..exceptions import DesignFileError, InvalidInputError
from .gains import GainDesign

#: The ``"format"`` entry of a design file.
FORMAT = "smcvel-pin design"
#: Its version.
VERSION = 1


@val.known_keywords
class DesignedGains(NamedTuple):
    """The controller gains of one design.

    Attributes:
        velocity_gains: Kv, Ki (eq. 5).
        smc: the compensation's settings (C, α, β, γ, δ, φ, law).
        controller_period: the period Tc they were designed for [s].
    """

    velocity_gains: VelocityGains
    smc: SlidingModeGains
    controller_period: float

    def options(self) -> dict[str, Any]:
        """The gains as a study's ``smc`` controller options (``kv``, ``ki`` and the
        :class:`~smcvel_pin.control.SlidingModeGains` fields)."""
        return {**self.velocity_gains.as_dict(), **self.smc.as_dict()}


def _json(value: Any) -> Any:
    """Infinities as strings, so that the file is strict JSON."""
    if isinstance(value, float) and not math.isfinite(value):
        return "inf" if value > 0 else ("-inf" if value < 0 else "nan")
    if isinstance(value, Mapping):
        return {str(k): _json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json(v) for v in value]
    return value


@val.known_keywords
def save_design(designs: GainDesign | Sequence[GainDesign], path: str | Path) -> Path:
    """Write one design, or one per controller period, to ``path`` (atomically)."""
    items = [designs] if isinstance(designs, GainDesign) else list(designs)
    if not items or not all(isinstance(d, GainDesign) for d in items):
        raise InvalidInputError("save_design needs one GainDesign or a list of them")
    body = {"format": FORMAT, "version": VERSION, "designs": [_json(d.as_dict()) for d in items]}
    return write_json(path, body)


def _gains(entry: Any, where: str) -> DesignedGains:
    if not isinstance(entry, Mapping):
        raise DesignFileError(f"{where} is not a table of gains")
    try:
        vg, smc = entry["velocity_gains"], entry["smc"]
        period = float(entry["controller_period"])
    except (KeyError, TypeError, ValueError) as exc:
        raise DesignFileError(
            f"{where} lacks velocity_gains, smc or controller_period ({exc})"
        ) from exc
    known = {f.name for f in fields(SlidingModeGains)}
    if not isinstance(vg, Mapping) or not isinstance(smc, Mapping) or set(smc) - known:
        raise DesignFileError(f"{where}: velocity_gains and smc must hold their gains' fields")
    try:
        return DesignedGains(VelocityGains(**vg), SlidingModeGains(**smc), period)
    except (TypeError, InvalidInputError) as exc:
        raise DesignFileError(f"{where}: {exc}") from exc


@val.known_keywords
def load_designs(path: str | Path) -> list[DesignedGains]:
    """Every design in a design file, in the file's order."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError as exc:
        raise DesignFileError(f"design file {str(p)!r} does not exist") from exc
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DesignFileError(f"{str(p)!r} is not a design file: {exc}") from exc
    if not isinstance(data, Mapping) or data.get("format") != FORMAT:
        got = data.get("format") if isinstance(data, Mapping) else type(data).__name__
        raise DesignFileError(
            f"{str(p)!r} is not a design file: its format is {got!r}, expected {FORMAT!r} "
            "(write one with smcvel-pin design)"
        )
    if data.get("version") != VERSION:
        raise DesignFileError(
            f"{str(p)!r} is design format version {data.get('version')!r}; this smcvel-pin "
            f"reads version {VERSION}"
        )
    entries = data.get("designs")
    if not isinstance(entries, list) or not entries:
        raise DesignFileError(f"{str(p)!r} holds no designs")
    return [_gains(e, f"{p.name}: designs[{k}]") for k, e in enumerate(entries)]


@val.known_keywords
def load_design(path: str | Path, controller_period: float | None = None) -> DesignedGains:
    """The gains of a design file: those designed for ``controller_period`` [s] (within
    0.1 %), or the file's only design when None."""
    designs = load_designs(path)
    if controller_period is None:
        if len(designs) > 1:
            periods = ", ".join(f"{d.controller_period:g}" for d in designs)
            raise DesignFileError(
                f"{str(path)!r} holds designs for several controller periods ({periods} s): "
                "say which one (--controller-period)"
            )
        return designs[0]
    for d in designs:
        if abs(d.controller_period - controller_period) <= 1e-3 * controller_period:
            return d
    periods = ", ".join(f"{d.controller_period:g}" for d in designs)
    raise DesignFileError(
        f"{str(path)!r} has no design for a controller period of {controller_period:g} s; "
        f"it has {periods} s"
    )


__all__ = [
    "FORMAT",
    "VERSION",
    "DesignFileError",
    "DesignedGains",
    "load_design",
    "load_designs",
    "save_design",
]
