"""A study's definition, :class:`Study`, read from a TOML file or built in Python.

The file's tables (every one optional but ``[controllers]``; defaults: the paper's)::

    [study]            name, description, robot, tool_frame, locked_joints, seed,
                       samples (random draws per grid point)
    [reference]        kind = "default" | "paper" | "sinusoid"; speed_fraction, max_speed
    [settings]         step [s], controller_period [s], duration [s], integrator,
                       max_speed [rad/s], loop = "auto" | "python" | "native" | "hybrid",
                       initial_current = "zero" | "holding"
    [drive]            kind = "torque" | "voltage" | "ideal"; voltage_limit [V]; current_limit [A]
    [motor]            the nominal motor: resistance [Ω], inductance [H], back_emf [V·s/rad],
                       torque_constant [N·m/A], rotor_inertia [kg·m²], friction [N·m·s/rad],
                       gear_ratio, efficiency; or actuators = "geared" | "direct" (default:
                       geared for example-robot-data arms; :mod:`.actuators`)
    [plant]            fixed values of plant parameters; joint_friction = true | false;
                       friction = "karnopp" | "coulomb"; stick_velocity [rad/s]
    [sensing]          fixed values of sensing parameters; velocity = "measured" | "difference"
    [controllers.<label>]   type (default: the label) and the factory's options
    [uncertainty.grid]      parameter = [values] or {start, stop, num, scale}
    [uncertainty.random]    parameter = {dist = "uniform" | "normal", ..., per}

Every table is declared as a model in :mod:`smcvel_pin.studies.schema` (each key's type,
default, allowed values and unit; :func:`~smcvel_pin.studies.schema.key_reference` lists
them); parameter names are those of :mod:`smcvel_pin.studies.parameters`. Every mistake is
a :class:`~smcvel_pin.exceptions.StudyError` with one line naming the key, the value and
what is allowed; a file that does not parse names its line.

Old files keep loading: ``[settings] backend = "native" | "python" | "hybrid"`` is read as
``loop`` (the old name), and ``backend = "lockstep"`` (a loop that is being removed) as
``loop = "auto"``. :meth:`Study.to_dict` gives the
normalized tables back (what result metadata records and what workers receive).
"""

from __future__ import annotations

import dataclasses
import json
import math
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from .. import _validation as val
from .._validation import known_keywords
from ..data import shipped_study
from ..exceptions import SmcvelError, StudyError
from ..model.motor import MotorParameters
from ..model.robots import robot_spec, tool_frame_name
from ..sim.settings import SimulationSettings
from . import controllers as registry
from . import schema
from .actuators import PLANT_OPTIONS, drive_table, motor_table, resolve_motor
from .parameters import (
    Distribution,
    Normal,
    Uniform,
    check_fixed,
    parse_axis,
    parse_distribution,
)

TABLES = tuple(schema.StudyFile.model_fields)


def _given(model: type[schema.BaseModel], table: Any, where: str | None = None) -> dict[str, Any]:
    """``table`` checked against its model: the keys it sets, with their values."""
    checked = schema.validate(model, table, where)
    given = checked.model_fields_set
    return {k: getattr(checked, k) for k in (table or {}) if k in given}  # the table's order


def _wrap(where: str, build: Any, *args: Any, **kw: Any) -> Any:
    """Call a core constructor; its typed error becomes a StudyError naming the table."""
    try:
        return build(*args, **kw)
    except StudyError:
        raise
    except (SmcvelError, TypeError) as exc:
        raise StudyError(f"{where}: {exc}") from exc


def _axis(name: str, value: Any) -> tuple[float, ...]:
    if isinstance(value, Mapping):
        value = schema.validate(schema.GridRange, value, f"[uncertainty.grid].{name}")
    return parse_axis(name, value, "[uncertainty.grid]")


def _distribution(name: str, value: Any) -> Distribution:
    where = f"[uncertainty.random].{name}"
    if isinstance(value, Uniform | Normal):
        value = value.as_dict()
    if not isinstance(value, Mapping):
        raise StudyError(
            f'{where} must be a table such as {{dist = "uniform", low = ..., high = ...}}, '
            f"got {value!r}"
        )
    models = {"uniform": schema.UniformTable, "normal": schema.NormalTable}
    model = models.get(value.get("dist"))
    if model is None:
        raise StudyError(
            f"{where}: unknown distribution {value.get('dist')!r}; known: normal, uniform"
        )
    return parse_distribution(name, schema.validate(model, value, where), "[uncertainty.random]")


@known_keywords
@dataclass(frozen=True)
class StudySettings:
    """How each run is stepped (see :class:`~smcvel_pin.sim.SimulationSettings`).

    Attributes:
        step: integration step h [s]; duration: trip time T [s] (a multiple of h);
        controller_period: Tc [s] (a multiple of h), None: h;
        integrator: "euler" or "rk4"; max_speed: divergence limit [rad/s];
        loop: how each run is stepped, "native", "hybrid" or "python" (passed to
            ``simulate``); None or "auto" (read as None): natively where it can, else in
            Python. Every loop gives the same rows, bit for bit. (Study files may still
            say ``backend``, the old name; ``"lockstep"`` is read as "auto".)
        initial_current: "zero" or "holding" (None: "zero"), as in SimulationSettings.
    """

    step: float = 1e-5
    duration: float = 4.0
    controller_period: float | None = None
    integrator: str = "euler"
    max_speed: float = 1e4
    loop: str | None = None
    initial_current: str | None = None

    def __post_init__(self) -> None:
        schema.validate(schema.SettingsTable, self.as_dict())
        if self.loop == "auto":
            object.__setattr__(self, "loop", None)
        s = _wrap("[settings]", self.simulation, 0, None)
        object.__setattr__(self, "step", s.step)
        object.__setattr__(self, "duration", s.duration)
        object.__setattr__(self, "max_speed", s.max_speed)
        if self.controller_period is not None:
            object.__setattr__(self, "controller_period", s.controller_period)

    def simulation(self, seed: int, log_rate: float | None) -> SimulationSettings:
        """The run's settings; ``log_rate`` None logs only at t = 0 and T (metrics only)."""
        return SimulationSettings(
            step=self.step,
            duration=self.duration,
            controller_period=self.controller_period,
            integrator=self.integrator,
            log_rate=self._metrics_rate() if log_rate is None else log_rate,
            max_speed=self.max_speed,
            seed=seed,
            initial_current=self.initial_current or "zero",
        )

    def _metrics_rate(self) -> float:
        """One log row per trip (t = 0 and T), from a duration not yet checked."""
        return 1.0 / val.scalar(self.duration, "duration", minimum=0.0, strict=True, unit="s")

    def as_dict(self) -> dict[str, Any]:
        return {
            f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None
        }


@known_keywords
@dataclass(frozen=True)
class ControllerSpec:
    """One controller of a study: a label (its name in the results), the factory's type
    (default: the label) and the factory's options."""

    label: str
    type: str | None = None
    options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.label, str) or not self.label:
            raise StudyError(f"a controller label must be a non-empty name, got {self.label!r}")
        kind = self.label if self.type is None else self.type
        if not isinstance(kind, str):
            raise StudyError(f"[controllers.{self.label}] type must be a name, got {kind!r}")
        object.__setattr__(self, "type", kind)
        where = f"[controllers.{self.label}]"
        if not isinstance(self.options, Mapping):
            raise StudyError(f"{where} must be a table, got {self.options!r}")
        object.__setattr__(self, "options", dict(self.options))
        if registry.CHECK_FACTORIES.get():
            entry = registry.resolve(kind, f"[controllers.{self.label}]")
            registry.check_options(entry, self.options, f"[controllers.{self.label}]")

    def as_dict(self) -> dict[str, Any]:
        return {"type": self.type, **self.options}


def _controllers(value: Any) -> tuple[ControllerSpec, ...]:
    if isinstance(value, Mapping):
        specs = []
        for label, options in value.items():
            options = _given(schema.ControllerTable, options, f"[controllers.{label}]")
            kind = options.pop("type", None)
            specs.append(ControllerSpec(label, kind, options))
        out = tuple(specs)
    elif isinstance(value, str):
        out = (ControllerSpec(value),)
    elif isinstance(value, Sequence):
        out = tuple(c if isinstance(c, ControllerSpec) else ControllerSpec(c) for c in value)
    else:
        raise StudyError(f"[controllers] must be a table of controllers, got {value!r}")
    if not out:
        raise StudyError("[controllers] is empty: give at least one, e.g. [controllers.smc]")
    labels = [c.label for c in out]
    if len(set(labels)) != len(labels):
        raise StudyError(f"controller labels repeat: {labels}")
    return out


@known_keywords
@dataclass(frozen=True)
class Study:
    """A robustness study: a robot, its controllers, the uncertainty, the run settings.

    Attributes:
        robot: "dd3dof" (the paper's arm), an example-robot-data name or a .urdf path
            (in a TOML, relative to its folder).
        tool_frame: the frame payloads are attached to (None: the robot's tool).
        controllers: labels, or :class:`ControllerSpec`, or a mapping label -> options.
        grid: parameter -> values (or ``{start, stop, num}``); the runs cover every point.
        random: parameter -> distribution (:class:`Uniform`, :class:`Normal` or its table).
        samples: random draws per grid point (>= 1).
        seed: the study's seed; each run's draws and noise derive from (seed, plant index).
        settings: :class:`StudySettings`.
        plant: fixed plant parameter values, and ``joint_friction`` (the URDF's own
            damping and friction in the true plant, default True).
        sensing: fixed sensing parameter values, and ``velocity`` ("measured" or "difference").
        motor: the nominal motor (the amplifier's belief; perturbed in the plant by scales),
            or "geared" / "direct" (see the module docstring), or None (default): "geared"
            for example-robot-data arms, else "direct". Resolved to a MotorParameters.
        drive: ``kind``, ``voltage_limit`` [V] and ``current_limit`` [A] of the drive
            (geared actuators: their own limits unless given).
        reference: ``kind`` "default" (the paper's for dd3dof, else a sinusoid within the
            robot's limits), "paper" or "sinusoid" (``speed_fraction``, ``max_speed`` [rad/s]).
        name, description: for reports.
        locked_joints: joint names held at zero and removed from the model the controllers
            and the plant use (``load_robot(..., locked_joints=...)``).

    The order of the grid axes and of the controllers is the order of the runs (see
    :mod:`smcvel_pin.studies.plan`); it is part of what identifies a study's results.
    """

    robot: str = "dd3dof"
    controllers: Any = ("id", "smc")
    grid: Mapping[str, Any] = field(default_factory=dict)
    random: Mapping[str, Any] = field(default_factory=dict)
    samples: int = 1
    seed: int = 0
    settings: StudySettings = field(default_factory=StudySettings)
    plant: Mapping[str, Any] = field(default_factory=dict)
    sensing: Mapping[str, Any] = field(default_factory=dict)
    motor: MotorParameters = None  # type: ignore[assignment]  # resolved by __post_init__
    drive: Mapping[str, Any] = field(default_factory=dict)
    reference: Mapping[str, Any] = field(default_factory=dict)
    name: str = "study"
    description: str = ""
    tool_frame: str | None = None
    locked_joints: Sequence[str] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.robot, str | Path) or not str(self.robot):
            raise StudyError(
                f"[study] robot must be a robot name or a .urdf path, got {self.robot!r}"
            )
        object.__setattr__(self, "robot", str(robot_spec(self.robot)))
        try:
            tool_frame_name(self.tool_frame)
        except SmcvelError as exc:
            raise StudyError(f"[study] {exc}") from None
        head = _given(
            schema.StudyTable,
            {
                "name": self.name,
                "description": self.description,
                "seed": self.seed,
                "samples": self.samples,
                "locked_joints": self.locked_joints,
            },
        )
        object.__setattr__(self, "locked_joints", tuple(head["locked_joints"]))
        object.__setattr__(self, "controllers", _controllers(self.controllers))
        if not isinstance(self.settings, StudySettings):
            raise StudyError(f"settings must be a StudySettings, got {self.settings!r}")
        motor, geared = resolve_motor(
            self.motor, self.robot, self.tool_frame, tuple(self.locked_joints)
        )
        object.__setattr__(self, "motor", motor)
        unc = _given(schema.UncertaintyTable, {"grid": self.grid, "random": self.random})
        grid = {n: _axis(n, v) for n, v in unc["grid"].items()}
        rand = {n: _distribution(n, v) for n, v in unc["random"].items()}
        object.__setattr__(self, "grid", grid)
        object.__setattr__(self, "random", rand)
        both = sorted(set(grid) & set(rand))
        if both:
            raise StudyError(f"{', '.join(both)}: both a grid axis and a distribution; pick one")
        object.__setattr__(
            self, "plant", self._fixed(schema.PlantTable, "joint_friction", PLANT_OPTIONS)
        )
        object.__setattr__(self, "sensing", self._fixed(schema.SensingTable, "velocity"))
        drive = drive_table(_given(schema.DriveTable, self.drive), geared)
        object.__setattr__(self, "drive", drive)
        ref = {"kind": "default", **_given(schema.ReferenceTable, self.reference)}
        object.__setattr__(self, "reference", ref)
        if self.n_runs > 10_000_000:
            raise StudyError(f"the study has {self.n_runs} runs; at most 10 000 000")

    def _fixed(
        self, model: type[schema.BaseModel], option: str, options: tuple[str, ...] = ()
    ) -> dict[str, Any]:
        """A [plant] or [sensing] table: its ``option`` (always there), its ``options``
        (when given) and fixed values."""
        where = typing.cast(Any, model).TABLE
        table = _given(model, getattr(self, where.strip("[]")))
        out: dict[str, Any] = {option: model.model_fields[option].default}
        for name, value in table.items():
            if name == option or name in options:
                out[name] = value
                continue
            if name in self.grid or name in self.random:
                raise StudyError(f"{name} is fixed in {where} and varied in [uncertainty]")
            out[name] = check_fixed(name, value, where)
        return out

    # ----------------------------------------------------------------- sizes
    @property
    def grid_shape(self) -> tuple[int, ...]:
        return tuple(len(v) for v in self.grid.values())

    @property
    def n_points(self) -> int:
        return math.prod(self.grid_shape)

    @property
    def n_plants(self) -> int:
        """Distinct true plants (with their noise seed): grid points × samples."""
        return self.n_points * self.samples

    @property
    def n_runs(self) -> int:
        return self.n_plants * len(self.controllers)

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(c.label for c in self.controllers)

    # ----------------------------------------------------------------- I/O
    @classmethod
    @known_keywords
    def from_dict(cls, data: Mapping[str, Any]) -> Study:
        """A study from the tables of a study file (see the module docstring)."""
        if not isinstance(data, Mapping):
            raise StudyError(f"a study is a table of tables, got {type(data).__name__}")
        if isinstance(data, Mapping) and "controllers" not in data:
            raise StudyError(
                "the study has no [controllers]; e.g. [controllers.id] and [controllers.smc]"
            )
        tables = schema.validate(schema.StudyFile, data)
        head = _given(schema.StudyTable, tables.study)
        unc = _given(schema.UncertaintyTable, tables.uncertainty)
        settings = _given(schema.SettingsTable, tables.settings)
        old = settings.pop("backend", None)
        if old is not None:
            if "loop" in settings:
                raise StudyError(
                    f"[settings] has loop = {settings['loop']!r} and backend = {old!r}, its "
                    "old name: keep loop only"
                )
            settings["loop"] = schema.OLD_BACKENDS[old]
        motor = _given(schema.MotorTable, tables.motor)
        return cls(
            robot=head.get("robot", "dd3dof"),
            controllers=tables.controllers,
            grid=unc.get("grid", {}),
            random=unc.get("random", {}),
            samples=head.get("samples", 1),
            seed=head.get("seed", 0),
            settings=_wrap("[settings]", StudySettings, **settings),
            plant=tables.plant,
            sensing=tables.sensing,
            motor=motor_table(motor, "motor" in data),
            drive=tables.drive,
            reference=tables.reference,
            name=head.get("name", "study"),
            description=head.get("description", ""),
            tool_frame=head.get("tool_frame"),
            locked_joints=head.get("locked_joints", ()),
        )

    @classmethod
    @known_keywords
    def from_toml(cls, path: str | Path) -> Study:
        """Read a study file (``tomllib``); a syntax error names its line."""
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError as exc:
            raise StudyError(f"study file {str(path)!r} does not exist") from exc
        except (OSError, UnicodeDecodeError) as exc:
            raise StudyError(f"study file {str(path)!r} cannot be read: {exc}") from exc
        toml = _toml()
        try:
            data = toml.loads(text)
        except toml.TOMLDecodeError as exc:
            raise StudyError(f"{path}: not valid TOML: {exc}") from exc
        head = data.get("study")
        if isinstance(head, dict) and "robot" in head:  # a .urdf relative to this file
            data["study"] = {**head, "robot": robot_spec(head["robot"], path.parent)}
        try:
            study = cls.from_dict(data)
        except StudyError as exc:
            raise StudyError(f"{path}: {exc}") from exc
        if "name" not in data.get("study", {}):
            study = _replace_name(study, path.stem)
        return study

    def to_dict(self) -> dict[str, Any]:
        """The normalized tables (JSON-friendly); ``Study.from_dict`` reads them back."""
        motor = self.motor.as_dict()
        return {
            "study": {
                "name": self.name,
                "description": self.description,
                "robot": self.robot,
                **({} if self.tool_frame is None else {"tool_frame": self.tool_frame}),
                **({"locked_joints": list(self.locked_joints)} if self.locked_joints else {}),
                "seed": self.seed,
                "samples": self.samples,
            },
            "reference": dict(self.reference),
            "settings": self.settings.as_dict(),
            "drive": {k: v for k, v in self.drive.items() if v is not None},
            "motor": motor,
            "plant": {k: list(v) if isinstance(v, tuple) else v for k, v in self.plant.items()},
            "sensing": {k: list(v) if isinstance(v, tuple) else v for k, v in self.sensing.items()},
            "controllers": {c.label: c.as_dict() for c in self.controllers},
            "uncertainty": {
                "grid": {n: list(v) for n, v in self.grid.items()},
                "random": {n: d.as_dict() for n, d in self.random.items()},
            },
        }

    def to_json(self) -> str:
        """Canonical JSON of :meth:`to_dict` (what identifies a study's results)."""
        return json.dumps(self.to_dict(), separators=(",", ":"))  # order matters: not sorted


def _toml() -> Any:
    """``tomllib`` (Python >= 3.11), or ``tomli`` where it is installed."""
    import importlib

    for name in ("tomllib", "tomli"):
        try:
            return importlib.import_module(name)
        except ModuleNotFoundError:  # pragma: no cover - Python 3.10 without tomli
            continue
    raise StudyError("reading a study file needs Python >= 3.11 or 'pip install tomli'")


def _replace_name(study: Study, name: str) -> Study:
    return dataclasses.replace(study, name=name)


@known_keywords
def load_study(source: str | Path | Study | Mapping[str, Any]) -> Study:
    """A :class:`Study` from itself, its tables, a TOML file, or the name of a shipped study
    (e.g. "paper_robustness": see :func:`smcvel_pin.data.shipped_study`)."""
    if isinstance(source, Study):
        return source
    if isinstance(source, Mapping):
        return Study.from_dict(source)
    path = Path(source)
    if not path.exists() and path.suffix == "" and (shipped := shipped_study(str(source))):
        path = shipped
    return Study.from_toml(path)


__all__ = [
    "ControllerSpec",
    "Distribution",
    "Normal",
    "Study",
    "StudySettings",
    "Uniform",
    "load_study",
    "shipped_study",
]
