"""The uncertain parameters of a study, and the grid axes and distributions that vary them.

A study varies the true plant and the sensors, never the nominal model the controllers
believe in. Every parameter has a name, a unit, a domain and a *scope*: one value for the
whole arm ("common"), or one value per link or per joint.

Plant (the ``[plant]`` table holds fixed values, the defaults leave the nominal model):

- ``inertia_scale``: factor on each link's mass and rotational inertia (per link, > 0);
- ``payload``: point mass at the tool frame [kg] (>= 0);
- ``payload_x``, ``payload_y``, ``payload_z``: where it sits in the tool frame [m];
- ``viscous``, ``coulomb``: joint friction [N·m·s/rad], [N·m] (per joint, >= 0), which
  replace the URDF's ``<dynamics damping friction>``;
- ``static_ratio``: static over Coulomb friction f_s / f_c (per joint, >= 1; default 1:
  f_s = f_c), the break-away torque of Karnopp's law (``[plant] friction``);
- ``resistance_scale``, ``inductance_scale``, ``torque_constant_scale``,
  ``back_emf_scale``, ``rotor_inertia_scale``, ``motor_friction_scale``: factors on the
  study's motor data R, L, Km, Kb, Jm, B (per joint). The torque drive's amplifier keeps
  believing the nominal motor: a scaled motor is an amplifier calibration error too.

Sensing (the ``[sensing]`` table holds fixed values; default: exact measurements):

- ``encoder_counts``: counts per turn (an integer >= 1; the resolution is 2π/counts);
- ``position_noise`` [rad], ``velocity_noise`` [rad/s]: σ of white noise (>= 0);
- ``delay``: whole controller periods (an integer >= 0).

A grid axis lists values (or ``{start, stop, num}``, evenly spaced, ``scale = "log"`` for
geometric spacing); a value of a per-link or per-joint parameter applies to every link or
joint. A distribution is ``uniform`` (``low``, ``high``) or ``normal`` (``mean``, ``std``,
optionally truncated to ``[min, max]``), drawn once for the arm (``per = "common"``,
default) or independently per link or joint (``per = "link"`` or ``"joint"``, the same for
these arms: joint j moves link j). Integer parameters are rounded after drawing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.special import ndtr, ndtri

from .. import _validation as val
from ..exceptions import StudyError

#: Scopes of a parameter: one value, or one per link / per joint.
SCOPES = ("common", "link", "joint")
#: Where a distribution draws independent values.
PER = ("common", "link", "joint")


@dataclass(frozen=True)
class Parameter:
    """One uncertain quantity.

    Attributes:
        name: its name in study files and result columns.
        section: "plant" or "sensing".
        scope: "common", "link" or "joint".
        minimum: the lowest allowed value; strict: whether the minimum itself is excluded.
        unit: for messages and docs.
        integer: values are rounded to whole numbers.
        default: the value when a study fixes nothing (None: the nominal, or exact sensors).
    """

    name: str
    section: str
    scope: str
    minimum: float | None
    strict: bool
    unit: str
    integer: bool = False
    default: float | None = None

    def rule(self) -> str:
        """What a value must be, in words (">= 0", "> 0 (a whole number)")."""
        text = (
            "any number"
            if self.minimum is None
            else (f"{'>' if self.strict else '>='} {self.minimum:g}")
        )
        return text + (" (a whole number)" if self.integer else "")

    def allows(self, x: float) -> bool:
        if not math.isfinite(x):
            return False
        if self.minimum is None:
            return True
        return x > self.minimum if self.strict else x >= self.minimum

    def check(self, x: Any, where: str) -> float:
        """``x`` as a float, or a StudyError naming ``where`` and the rule."""
        if isinstance(x, bool) or not isinstance(x, int | float | np.integer | np.floating):
            raise StudyError(f"{where} = {x!r} is not allowed: it must be a number")
        value = float(x)
        if not self.allows(value):
            raise StudyError(
                f"{where} = {value:g} is not allowed: {self.name} must be {self.rule()}"
            )
        if self.integer and value != round(value):
            raise StudyError(f"{where} = {value:g} is not allowed: {self.name} is a whole number")
        return value


def _p(
    name: str, section: str, scope: str, minimum: float | None, strict: bool, unit: str, **kw: Any
) -> Parameter:
    return Parameter(name, section, scope, minimum, strict, unit, **kw)


_MOTOR = (
    "resistance",
    "inductance",
    "torque_constant",
    "back_emf",
    "rotor_inertia",
    "motor_friction",
)

#: Every parameter a study can fix or vary, by name.
PARAMETERS: dict[str, Parameter] = {
    p.name: p
    for p in (
        _p("inertia_scale", "plant", "link", 0.0, True, "", default=1.0),
        _p("payload", "plant", "common", 0.0, False, "kg", default=0.0),
        _p("payload_x", "plant", "common", None, False, "m", default=0.0),
        _p("payload_y", "plant", "common", None, False, "m", default=0.0),
        _p("payload_z", "plant", "common", None, False, "m", default=0.0),
        _p("viscous", "plant", "joint", 0.0, False, "N m s/rad"),
        _p("coulomb", "plant", "joint", 0.0, False, "N m"),
        _p("static_ratio", "plant", "joint", 1.0, False, ""),
        *(
            _p(
                f"{m}_scale",
                "plant",
                "joint",
                0.0,
                m in ("resistance", "inductance", "torque_constant"),
                "",
                default=1.0,
            )
            for m in _MOTOR
        ),
        _p("encoder_counts", "sensing", "common", 1.0, False, "counts/turn", integer=True),
        _p("position_noise", "sensing", "common", 0.0, False, "rad", default=0.0),
        _p("velocity_noise", "sensing", "common", 0.0, False, "rad/s", default=0.0),
        _p("delay", "sensing", "common", 0.0, False, "control periods", integer=True, default=0.0),
    )
}

#: The motor-data field each ``*_scale`` parameter multiplies.
MOTOR_FIELDS = {
    "resistance_scale": "resistance",
    "inductance_scale": "inductance",
    "torque_constant_scale": "torque_constant",
    "back_emf_scale": "back_emf",
    "rotor_inertia_scale": "rotor_inertia",
    "motor_friction_scale": "friction",
}


def parameter(name: Any, where: str) -> Parameter:
    """The parameter called ``name``, or a StudyError listing the known ones."""
    p = PARAMETERS.get(name) if isinstance(name, str) else None
    if p is None:
        raise StudyError(
            f"unknown parameter {name!r} in {where}; known: {', '.join(sorted(PARAMETERS))}"
        )
    return p


# ---------------------------------------------------------------------- distributions
@val.known_keywords
@dataclass(frozen=True)
class Uniform:
    """Uniform on [low, high] (low <= high; low = high is a constant)."""

    low: float
    high: float
    per: str = "common"

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return rng.uniform(self.low, self.high, size)

    def support(self) -> tuple[float, float]:
        return self.low, self.high

    def as_dict(self) -> dict[str, Any]:
        return {"dist": "uniform", "low": self.low, "high": self.high, "per": self.per}


@val.known_keywords
@dataclass(frozen=True)
class Normal:
    """Normal with mean and standard deviation std (>= 0), optionally truncated to
    [min, max] (drawn by the inverse CDF, so exactly one uniform number per value)."""

    mean: float
    std: float
    per: str = "common"
    min: float | None = None
    max: float | None = None

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        u = rng.uniform(0.0, 1.0, size)
        if self.std == 0.0:
            return np.full(size, self.mean)
        lo = 0.0 if self.min is None else float(ndtr((self.min - self.mean) / self.std))
        hi = 1.0 if self.max is None else float(ndtr((self.max - self.mean) / self.std))
        x = self.mean + self.std * ndtri(lo + u * (hi - lo))
        lo_x = -np.inf if self.min is None else self.min
        hi_x = np.inf if self.max is None else self.max
        return np.clip(x, lo_x, hi_x)  # ndtri(0) is -inf: the bounds themselves are allowed

    def support(self) -> tuple[float, float]:
        lo = -math.inf if self.min is None else self.min
        hi = math.inf if self.max is None else self.max
        if self.std == 0.0:
            return self.mean, self.mean
        return lo, hi

    def as_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"dist": "normal", "mean": self.mean, "std": self.std, "per": self.per}
        if self.min is not None:
            d["min"] = self.min
        if self.max is not None:
            d["max"] = self.max
        return d


Distribution = Uniform | Normal


def parse_distribution(name: str, value: Any, where: str) -> Distribution:
    """A distribution from its table, already checked key by key against
    :class:`~smcvel_pin.studies.schema.UniformTable` or ``NormalTable`` (an object with
    their attributes), checked here against the parameter's domain."""
    p = parameter(name, where)
    here = f"{where}.{name}"
    kind, per = value.dist, value.per
    if per != "common" and p.scope == "common":
        raise StudyError(
            f"{here}: per = {per!r} is not allowed: {name} is one value for the arm "
            '(per must be "common")'
        )
    dist: Distribution
    if kind == "uniform":
        low, high = float(value.low), float(value.high)
        if high < low:
            raise StudyError(f"{here}: the range is inverted: low = {low:g} > high = {high:g}")
        dist = Uniform(low, high, per)
    else:
        mean, std = float(value.mean), float(value.std)
        lo, hi = (None if b is None else float(b) for b in (value.min, value.max))
        if lo is not None and hi is not None and hi <= lo:
            raise StudyError(f"{here}: the truncation is empty: min = {lo:g} >= max = {hi:g}")
        if std > 0 and (
            (lo is not None and mean + 8 * std < lo) or (hi is not None and mean - 8 * std > hi)
        ):
            raise StudyError(f"{here}: [min, max] lies more than 8 std from the mean")
        dist = Normal(mean, std, per, lo, hi)
    lowest = dist.support()[0]
    if p.minimum is not None and not p.allows(lowest):
        hint = "" if kind == "uniform" else f"; truncate it with min {p.rule()}"
        raise StudyError(
            f"{here}: the {kind} distribution can draw {lowest:g}, but {name} must be "
            f"{p.rule()}{hint}"
        )
    return dist


def parse_axis(name: str, value: Any, where: str) -> tuple[float, ...]:
    """A grid axis: a list of values, or ``{start, stop, num[, scale = "log"]}`` already
    checked key by key against :class:`~smcvel_pin.studies.schema.GridRange` (an object
    with its attributes); the values are checked here against the parameter's domain."""
    p = parameter(name, where)
    here = f"{where}.{name}"
    if isinstance(value, list | tuple):
        if not value:
            raise StudyError(f"{here} is empty: give at least one value")
        values = [_number(x, f"{here}[{k}]") for k, x in enumerate(value)]
    elif hasattr(value, "num"):
        start, stop = float(value.start), float(value.stop)
        if stop < start:
            raise StudyError(f"{here}: the range is inverted: start = {start:g} > stop = {stop:g}")
        if value.scale == "log" and start <= 0:
            raise StudyError(f"{here}: a log axis needs start > 0, got {start:g}")
        space = np.geomspace if value.scale == "log" else np.linspace
        values = [float(x) for x in space(start, stop, value.num)]
        if p.integer:
            values = [float(round(x)) for x in values]
    else:
        raise StudyError(f"{here} must be a list of values or {{start, stop, num}}, got {value!r}")
    for k, x in enumerate(values):
        p.check(x, f"{here}[{k}]")
    if len(set(values)) != len(values):
        raise StudyError(f"{here} repeats a value: {values}")
    return tuple(values)


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise StudyError(f"{where} = {value!r} is not allowed: it must be a number")
    x = float(value)
    if not math.isfinite(x):
        raise StudyError(f"{where} = {x} is not allowed: it must be finite")
    return x


def check_fixed(name: str, value: Any, where: str) -> float | tuple[float, ...]:
    """A fixed value of a parameter: one number, or one per link/joint for those scopes."""
    p = parameter(name, where)
    here = f"{where}.{name}"
    if isinstance(value, list | tuple):
        if p.scope == "common":
            raise StudyError(f"{here} is one value for the arm, got a list {list(value)}")
        if not value:
            raise StudyError(f"{here} is empty: give one value or one per {p.scope}")
        return tuple(p.check(x, f"{here}[{k}]") for k, x in enumerate(value))
    return p.check(value, here)


__all__ = [
    "MOTOR_FIELDS",
    "PARAMETERS",
    "PER",
    "SCOPES",
    "Distribution",
    "Normal",
    "Parameter",
    "Uniform",
    "check_fixed",
    "parameter",
    "parse_axis",
    "parse_distribution",
]
