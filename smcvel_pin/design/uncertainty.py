"""The set of true plants a design covers: the robustness studies' specification, adapted.

The uncertainty is specified as for the robustness studies, by a
:class:`~smcvel_pin.studies.Study` (a TOML file, its tables, or the object): its
``[uncertainty.grid]`` axes and ``[uncertainty.random]`` distributions, its fixed
``[plant]`` values, its nominal ``[motor]`` and its ``[drive]``. :func:`design_study` builds
one from ranges for the common case. The bound estimation and the verification need one
thing from it, a map from the unit cube to true plants,

    x ∈ [0, 1]^d  ↦  (true rigid body with its joint friction, true motor, torque drive),

so that plants can be sampled (corners, then a Latin hypercube) and searched
(``scipy.optimize`` over x). :class:`PlantFamily` is that adapter, and the only code here
that reads a study. Each coordinate of x is one varied quantity with a range of non-zero
width: a grid axis from its smallest to its largest value, a distribution over its
support (a normal distribution without truncation over mean ± 3 std, clipped to the
parameter's domain), one coordinate per link or joint when drawn ``per = "link"`` /
``"joint"``. The plant is built as the studies build theirs (link scales, payload and its
position, joint friction; motor data = the nominal motor × the ``*_scale`` factors; the
torque drive's amplifier keeps the nominal motor). Sensing does not enter the modelling
error f; the largest sensing delay of the set is kept for the loop design.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
from scipy.stats import qmc

from .. import _validation as val
from ..exceptions import InvalidInputError
from ..model.motor import Drive, MotorParameters
from ..model.robot import RobotModel
from ..sim.plant import Plant
from ..studies.parameters import MOTOR_FIELDS, PARAMETERS, Normal, Uniform
from ..studies.spec import Study, StudySettings, load_study

#: A normal distribution without truncation is designed for over mean ± this many std.
NORMAL_SPAN = 3.0


@val.known_keywords
class TruePlant(NamedTuple):
    """One true plant of the set.

    Attributes:
        robot: the true rigid body (perturbed copy of the nominal), its joint friction set.
        motor: the true motor data.
        drive: the drive, its amplifier set for the nominal motor.
        x: the plant's coordinates in the unit cube of its family.
        values: the study's parameters at x (name → a value, or one per link/joint).
    """

    robot: RobotModel
    motor: MotorParameters
    drive: Drive
    x: np.ndarray
    values: dict[str, Any]

    def plant(self) -> Plant:
        """The simulated plant (drive → motors → rigid body)."""
        return Plant(self.robot, self.motor, self.drive)


class _Coordinate(NamedTuple):
    name: str  # the study's parameter
    joint: int | None  # the link/joint, or None for one value on every link/joint
    low: float
    high: float


def _support(name: str, dist: Any) -> tuple[float, float]:
    lo, hi = dist.support()
    if isinstance(dist, Normal) and not (math.isfinite(lo) and math.isfinite(hi)):
        lo = max(lo, dist.mean - NORMAL_SPAN * dist.std)
        hi = min(hi, dist.mean + NORMAL_SPAN * dist.std)
        p = PARAMETERS[name]
        if p.minimum is not None:
            lo = max(lo, p.minimum + (1e-9 if p.strict else 0.0))
    return float(lo), float(hi)


@val.known_keywords
class PlantFamily:
    """True plants as a function of x ∈ [0, 1]^d (see the module docstring).

    Args:
        nominal: the nominal model (the controller's).
        study: the uncertainty specification (a :class:`~smcvel_pin.studies.Study`).
    """

    def __init__(self, nominal: RobotModel, study: Study) -> None:
        if not isinstance(nominal, RobotModel):
            raise InvalidInputError(f"nominal must be a RobotModel, got {nominal!r}")
        if not isinstance(study, Study):
            raise InvalidInputError(f"study must be a Study, got {study!r}")
        self.nominal, self.study = nominal, study
        n = nominal.nv
        coords = [_Coordinate(k, None, min(v), max(v)) for k, v in study.grid.items()]
        for name, dist in study.random.items():
            lo, hi = _support(name, dist)
            many = dist.per != "common"
            coords += [
                _Coordinate(name, j if many else None, lo, hi) for j in range(n if many else 1)
            ]
        coords = [c for c in coords if PARAMETERS[c.name].section == "plant"]
        self._coords = [c for c in coords if c.high > c.low]
        self._fixed = {k: v for k, v in study.plant.items() if k != "joint_friction"}
        self._fixed.update({c.name: c.low for c in coords if c.high == c.low})
        if not self._coords:
            raise InvalidInputError(
                "the uncertainty set is a single plant: no plant parameter of [uncertainty] "
                "has a range of non-zero width; give at least one, e.g. payload from 0 to 10 kg"
            )
        self.motor = study.motor
        self.drive = Drive(
            study.drive["kind"],
            study.drive.get("voltage_limit"),
            nominal_motor=study.motor,
            current_limit=study.drive.get("current_limit"),
        )
        delays = [float(study.sensing.get("delay", 0))]
        for name in ("delay",):
            if name in study.grid:
                delays += list(study.grid[name])
            if name in study.random:
                delays.append(_support(name, study.random[name])[1])
        self.delay = round(max(delays))

    @property
    def dimension(self) -> int:
        """d: the number of varied quantities with a range of non-zero width."""
        return len(self._coords)

    @property
    def names(self) -> tuple[str, ...]:
        """The quantity each coordinate of x stands for ("payload", "inertia_scale[0]"...)."""
        return tuple(c.name if c.joint is None else f"{c.name}[{c.joint}]" for c in self._coords)

    def values(self, x: Any) -> dict[str, Any]:
        """The study's plant parameters at x (as a run's ``RunPoint.values``, fixed ones too)."""
        d = self.dimension
        x = np.clip(val.vector(x, d, "x", f"the plant family has d = {d}"), 0.0, 1.0)
        n = self.nominal.nv
        out: dict[str, Any] = {}
        for name, v in self._fixed.items():
            per_joint = PARAMETERS[name].scope != "common"
            out[name] = list(np.broadcast_to(v, n)) if per_joint and v is not None else v
        for c, xk in zip(self._coords, x):
            value = c.low + float(xk) * (c.high - c.low)
            if c.joint is None:
                out[c.name] = value
            else:  # every index of a per-link/joint draw is a coordinate: all get filled
                if not isinstance(out.get(c.name), list):
                    out[c.name] = [value] * n
                out[c.name][c.joint] = value
        return {k: tuple(float(y) for y in v) if isinstance(v, list) else v for k, v in out.items()}

    def quantities(self, x: Any) -> dict[str, float]:
        """The varied quantities at x, by coordinate name."""
        v = self.values(x)
        return {
            name: float(v[c.name] if c.joint is None else v[c.name][c.joint])
            for name, c in zip(self.names, self._coords)
        }

    def plant(self, x: Any) -> TruePlant:
        """The true plant at x ∈ [0, 1]^d."""
        v = self.values(x)
        friction = self.study.plant["joint_friction"]
        robot = self.nominal.perturbed(
            v.get("inertia_scale", 1.0),
            v.get("payload", 0.0),
            payload_offset=tuple(v.get(f"payload_{a}", 0.0) for a in "xyz"),
            viscous=v.get("viscous") if friction else 0.0,
            coulomb=v.get("coulomb") if friction else 0.0,
        )
        n = self.nominal.nv
        base = self.motor.for_joints(n)
        motor = MotorParameters(
            **{
                field: tuple((getattr(base, field) * np.broadcast_to(v.get(name, 1.0), n)).tolist())
                for name, field in MOTOR_FIELDS.items()
            },
            gear_ratio=tuple(base.gear_ratio.tolist()),
            efficiency=tuple(base.efficiency.tolist()),
        )
        return TruePlant(robot, motor, self.drive, np.asarray(x, dtype=float), v)

    def sample(self, count: int, seed: int | np.random.Generator | None = 0) -> np.ndarray:
        """``count`` points of [0, 1]^d: corners first (x = 0, x = 1, then the other 2^d − 2
        when they fit in half of ``count``), then a Latin hypercube (every range split in as
        many strata as there are points left)."""
        if isinstance(count, bool) or not isinstance(count, int | np.integer) or count < 1:
            raise InvalidInputError(f"count = {count!r} is not allowed: it must be an integer >= 1")
        d, count = self.dimension, int(count)
        corners = [np.zeros(d), np.ones(d)]
        if d <= 16 and 2**d <= count // 2:
            bits = (np.arange(1, 2**d - 1)[:, None] >> np.arange(d)) & 1
            corners += list(bits.astype(float))
        chosen = np.array(corners[:count])
        rest = count - len(chosen)
        if rest <= 0:
            return chosen
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        return np.vstack([chosen, qmc.LatinHypercube(d=d, seed=rng).random(rest)])

    def describe(self) -> dict[str, Any]:
        s = self.study.to_dict()
        return {
            "uncertainty": s["uncertainty"],
            "plant": s["plant"],
            "nominal_motor": s["motor"],
            "drive": s["drive"],
            "coordinates": {name: [c.low, c.high] for name, c in zip(self.names, self._coords)},
        }


@val.known_keywords
def plant_family(nominal: RobotModel, uncertainty: Any) -> PlantFamily:
    """The adapter: a :class:`PlantFamily` from a study (a :class:`~smcvel_pin.studies.Study`,
    its tables, a TOML file or a shipped study's name), or a family (returned as is)."""
    if isinstance(uncertainty, PlantFamily):
        return uncertainty
    if isinstance(uncertainty, Study | Mapping | str) or hasattr(uncertainty, "__fspath__"):
        return PlantFamily(nominal, load_study(uncertainty))
    raise InvalidInputError(
        f"uncertainty must be a Study (or its tables or file), got {type(uncertainty).__name__}"
    )


def _span(value: Any, name: str) -> tuple[float, float]:
    pair = [value, value] if np.ndim(value) == 0 else list(np.asarray(value, dtype=float).ravel())
    if len(pair) != 2:
        raise InvalidInputError(f"{name} must be a number or a (low, high) pair, got {value!r}")
    low, high = (val.scalar(x, name) for x in pair)
    if low > high:
        raise InvalidInputError(f"{name} = ({low:g}, {high:g}) is an empty range: low > high")
    return low, high


@val.known_keywords
def design_study(
    robot: str = "dd3dof",
    *,
    inertia_scale: Any = None,
    payload: Any = None,
    motor_spread: float = 0.0,
    viscous: Any = None,
    coulomb: Any = None,
    motor: MotorParameters | None = None,
    settings: StudySettings | None = None,
    controllers: Any = ("id", "smc"),
    samples: int = 1,
    seed: int = 0,
    name: str = "design",
    locked_joints: Sequence[str] = (),
) -> Study:
    """A study whose plants are uniform over ranges: each a (low, high) pair or one value.

    Args:
        robot: the robot's name or .urdf.
        inertia_scale: factor on each link's mass and inertia, drawn per link.
        payload: the tool's point mass [kg].
        motor_spread: s in [0, 1): R, L, Km, Kb, Jm, B each × U(1 − s, 1 + s) per joint.
        viscous, coulomb: joint friction [N·m·s/rad], [N·m], drawn per joint.
        motor: the nominal motor (default: the representative set).
        settings, controllers, samples, seed, name, locked_joints: as in
            :class:`~smcvel_pin.studies.Study`.
    """
    random: dict[str, Uniform] = {}
    for key, value, per in (
        ("inertia_scale", inertia_scale, "link"),
        ("payload", payload, "common"),
        ("viscous", viscous, "joint"),
        ("coulomb", coulomb, "joint"),
    ):
        if value is not None:
            random[key] = Uniform(*_span(value, key), per=per)
    s = val.scalar(motor_spread, "motor_spread", minimum=0.0, maximum=0.99)
    if s > 0:
        random.update({k: Uniform(1.0 - s, 1.0 + s, per="joint") for k in MOTOR_FIELDS})
    return Study(
        robot=robot,
        controllers=controllers,
        random=random,
        samples=samples,
        seed=seed,
        settings=settings if settings is not None else StudySettings(),
        motor=motor if motor is not None else MotorParameters(),
        name=name,
        locked_joints=locked_joints,
    )


__all__ = ["NORMAL_SPAN", "PlantFamily", "TruePlant", "design_study", "plant_family"]
