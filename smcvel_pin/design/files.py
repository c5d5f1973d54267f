"""The design file, ``design.json``: the designed gains and what they were designed for.

Written atomically (:mod:`smcvel_pin._io`); its ``"format"`` names it and its
``"designs"`` hold one entry per controller period, each with the fields of
:class:`~smcvel_pin.control.VelocityGains` and :class:`~smcvel_pin.control.SlidingModeGains`
plus the bounds, margins and conditions behind them. :func:`load_design` gives back the
two typed objects for a period (what ``smcvel-pin paper --gains`` and ``study`` use).

Its ``"designed_for"`` records the robot and the uncertainty set (the study's
``[uncertainty]``, ``[plant]`` and ``[motor]`` tables and their hash);
:func:`check_design` refuses a design for another robot, another study's set, or a plant
outside the set (:class:`ForeignDesignError`, whose message names the way out: the right
file or ``--force-gains``). Files written before this record are taken as they are.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import fields
from pathlib import Path
from typing import Any, NamedTuple

from .. import _validation as val
from .._io import write_json
from ..control import SlidingModeGains, VelocityGains
from ..exceptions import (
    DamagedDesignError,
    DesignFileError,
    ForeignDesignError,
    InvalidInputError,
)
from ..model.robots import PAPER_ARM_NAMES, robot_spec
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
        designed_for: the robot and uncertainty set (see :func:`designed_for`; empty in
            files written before it was recorded).
    """

    velocity_gains: VelocityGains
    smc: SlidingModeGains
    controller_period: float
    designed_for: Mapping[str, Any] = {}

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


def _robot_id(robot: Any) -> str:
    spec = str(robot_spec(robot))
    return PAPER_ARM_NAMES[0] if spec in PAPER_ARM_NAMES else spec


def _uncertainty_tables(study: Any) -> dict[str, Any]:
    d = study.to_dict()
    return {"uncertainty": d["uncertainty"], "plant": d["plant"], "motor": d["motor"]}


def _tables_hash(tables: Mapping[str, Any]) -> str:
    text = json.dumps(_json(tables), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def designed_for(study: Any) -> dict[str, Any]:
    """What a design made from ``study`` is for: its robot (name or absolute .urdf path),
    the study's name, its uncertainty tables and their hash."""
    tables = _uncertainty_tables(study)
    return {
        "robot": _robot_id(study.robot),
        "study": study.name,
        "uncertainty": _json(tables),
        "uncertainty_hash": _tables_hash(tables),
    }


@val.known_keywords
def save_design(
    designs: GainDesign | Sequence[GainDesign],
    path: str | Path,
    *,
    study: Any = None,
) -> Path:
    """Write one design, or one per controller period, to ``path`` (atomically); with
    ``study`` (the study that specified the uncertainty set), what they are for
    (:func:`designed_for`), which :func:`check_design` checks."""
    items = [designs] if isinstance(designs, GainDesign) else list(designs)
    if not items or not all(isinstance(d, GainDesign) for d in items):
        raise InvalidInputError("save_design needs one GainDesign or a list of them")
    body: dict[str, Any] = {"format": FORMAT, "version": VERSION}
    if study is not None:
        body["designed_for"] = designed_for(study)
    body["designs"] = [_json(d.as_dict()) for d in items]
    return write_json(path, body)


def _spans(tables: Mapping[str, Any]) -> dict[str, tuple[float, float]]:
    """The range of each uncertain plant parameter of a design's set: a grid's values, a
    uniform's [low, high], a normal's [min, max] (unbounded without them); a fixed
    ``[plant]`` value as a range of zero width."""
    spans: dict[str, tuple[float, float]] = {}
    unc = tables.get("uncertainty", {})
    for name, value in tables.get("plant", {}).items():
        values = value if isinstance(value, list) else [value]
        if values and all(isinstance(v, int | float) for v in values):
            spans[name] = (float(min(values)), float(max(values)))
    for name, values in unc.get("grid", {}).items():
        spans[name] = (float(min(values)), float(max(values)))
    for name, dist in unc.get("random", {}).items():
        if dist.get("dist") == "uniform":
            spans[name] = (float(dist["low"]), float(dist["high"]))
        else:
            lo, hi = dist.get("min"), dist.get("max")
            spans[name] = (-math.inf if lo is None else lo, math.inf if hi is None else hi)
    return spans


def _outside(
    made: Mapping[str, Any], spans: Mapping[str, tuple[float, float]], skip: Any = ()
) -> tuple[str, str, str] | None:
    """The first plant parameter whose range in ``spans`` is not inside the design's:
    (name, the design's range, the given one); None when all are inside. A parameter
    absent from either side is at its default (the nominal model)."""
    from ..studies.parameters import PARAMETERS

    design = _spans(made.get("uncertainty", {}))
    for key in sorted(set(design) | set(spans)):
        p = PARAMETERS.get(key)
        if p is None or p.section != "plant" or key in skip:
            continue
        point = (p.default, p.default) if p.default is not None else (0.0, 0.0)
        lo, hi = design.get(key, point)
        a, b = spans.get(key, point)
        if not (lo - 1e-12 * abs(lo) <= a and b <= hi + 1e-12 * abs(hi)):
            show = [f"{x:g}..{y:g}" if x != y else f"{x:g}" for x, y in ((lo, hi), (a, b))]
            return key, show[0], show[1]
    return None


@val.known_keywords
def check_design(
    design: DesignedGains,
    path: str | Path,
    *,
    robot: Any,
    study: Any = None,
    plant: Mapping[str, float | None] | None = None,
) -> None:
    """Refuse a design made for something else (:class:`ForeignDesignError`): another
    robot; with ``study``, a study whose plants (its uncertain plant parameters' ranges)
    or nominal motor are not those the design covers; with ``plant`` (a single
    experiment's plant: inertia_scale, payload, viscous, coulomb; None for the model's
    own), a plant outside the design's set. A design file without its ``designed_for``
    (written by an earlier smcvel-pin) is not checked."""
    made = design.designed_for
    if not made:
        return
    name = str(path)
    out = "(--force-gains to use it anyway)"
    if made.get("robot") != _robot_id(robot):
        raise ForeignDesignError(
            f"--gains {name!r} was designed for robot {made.get('robot')!r}, not "
            f"{_robot_id(robot)!r}: design for this robot with smcvel-pin design --robot "
            f"{robot} {out}"
        )
    if study is not None:
        theirs = _uncertainty_tables(study)
        if made.get("uncertainty", {}).get("motor") != _json(theirs["motor"]):
            raise ForeignDesignError(
                f"--gains {name!r} was designed for another nominal motor than study "
                f"{study.name!r}'s [motor]: design for it with smcvel-pin design --study "
                f"FILE {out}"
            )
        wide = _outside(made, _spans(theirs))
        if wide is not None:
            key, mine, given = wide
            raise ForeignDesignError(
                f"--gains {name!r} was designed for {key} in {mine} (study "
                f"{made.get('study')!r}); study {study.name!r} has {key} in {given}: outside "
                f"the set its gains were designed for; design for it with smcvel-pin design "
                f"--study FILE {out}"
            )
    if plant is not None:
        point = {k: (float(v), float(v)) for k, v in plant.items() if v is not None}
        wide = _outside(made, point, skip=[k for k, v in plant.items() if v is None])
        if wide is not None:
            key, mine, given = wide
            raise ForeignDesignError(
                f"--gains {name!r} was designed for {key} in {mine}, this plant has {key} = "
                f"{given}: outside the set its gains were designed for; design for it "
                f"(smcvel-pin design --{key.replace('_', '-')} LOW:HIGH) {out}"
            )


def _gains(entry: Any, where: str, made: Mapping[str, Any]) -> DesignedGains:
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
        return DesignedGains(VelocityGains(**vg), SlidingModeGains(**smc), period, made)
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
    except json.JSONDecodeError as exc:
        if exc.doc.lstrip().startswith("{") and '"format"' in exc.doc:
            end = " (it ends early: truncated?)" if exc.pos >= len(exc.doc.rstrip()) else ""
            raise DamagedDesignError(
                f"design file {str(p)!r} is damaged: not valid JSON at line {exc.lineno}, "
                f"column {exc.colno}{end}; write it again with smcvel-pin design"
            ) from exc
        raise DesignFileError(f"{str(p)!r} is not a design file: {exc}") from exc
    except (OSError, UnicodeDecodeError) as exc:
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
    made = data.get("designed_for", {})
    if not isinstance(made, Mapping):
        raise DesignFileError(f"{str(p)!r}: its 'designed_for' is not a table")
    return [_gains(e, f"{p.name}: designs[{k}]", made) for k, e in enumerate(entries)]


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
    "DamagedDesignError",
    "DesignedGains",
    "ForeignDesignError",
    "check_design",
    "designed_for",
    "load_design",
    "load_designs",
    "save_design",
]
