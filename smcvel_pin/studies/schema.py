"""The study file's tables as declared models (pydantic): what each key is, and the check.

One model per table. Each field carries its type, its default, what is allowed (bounds,
choices) and a description with its unit in brackets; :func:`key_reference` renders them
as the rows of the study-file reference, and :func:`validate` checks a table against its
model, turning pydantic's report into one :class:`~smcvel_pin.exceptions.StudyError` line
that names the key, the value and what is allowed.

The models check each key alone (type, range, choice, unknown keys); what depends on
several keys or on the robot (a duration that is a whole multiple of the step, one value
per joint, a distribution that stays within a parameter's domain) is checked where the
study is built (:mod:`smcvel_pin.studies.spec`, :mod:`smcvel_pin.studies.parameters`).
"""

from __future__ import annotations

import types
import typing
from collections.abc import Mapping
from typing import Annotated, Any, Literal, NamedTuple, TypeVar, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model
from pydantic.fields import FieldInfo

from .._validation import known_keywords
from ..control.sliding_mode import BETA_ON, LAWS, SWITCHING_FUNCTIONS
from ..exceptions import StudyError
from ..model.motor import DRIVE_KINDS
from ..sim.friction import FRICTION_LAWS, STICK_VELOCITY
from ..sim.plant import INTEGRATORS
from ..sim.sensing import VELOCITY_SOURCES
from ..sim.settings import INITIAL_CURRENTS
from .parameters import PARAMETERS, Parameter

#: How a run is stepped (``[settings] loop``): "auto" picks native where it can.
LOOPS = ("auto", "python", "native", "hybrid")
#: The old ``[settings] backend`` values, read as ``loop`` ("lockstep" as "auto").
OLD_BACKENDS = {"native": "native", "python": "python", "hybrid": "hybrid", "lockstep": "auto"}

_M = TypeVar("_M", bound=BaseModel)

# ------------------------------------------------------------------ value types
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
PositiveList = Annotated[list[Positive], Field(min_length=1)]
NonNegativeList = Annotated[list[NonNegative], Field(min_length=1)]


def _literal(names: tuple[str, ...]) -> Any:
    return Literal[names]  # type: ignore[valid-type]


class _Table(BaseModel):
    """A table of a study file: unknown keys refused, no silent conversion ("1" is no 1)."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)
    #: The table's name in a study file, e.g. "[settings]".
    TABLE: typing.ClassVar[str] = ""


def _f(default: Any, description: str) -> Any:
    return Field(default, description=description)


# ------------------------------------------------------------------ the tables
class StudyTable(_Table):
    TABLE = "[study]"
    name: str = _f("study", "the study's name in reports (default: the file's stem)")
    description: str = _f("", "free text for reports")
    robot: str = _f(
        "dd3dof",
        "'dd3dof' (the paper's arm), an example-robot-data name or a .urdf path "
        "(relative to the study file's folder)",
    )
    tool_frame: str | None = _f(None, "the frame payloads hang on (unset: the robot's tool)")
    locked_joints: list[str] = _f(
        [], "joints held at zero and removed from the model, e.g. ['gripper']"
    )
    seed: Annotated[int, Field(ge=0)] = _f(
        0, "the study's seed: each run's draws and noise derive from (seed, plant index)"
    )
    samples: Annotated[int, Field(ge=1)] = _f(1, "random draws per grid point")


class ReferenceTable(_Table):
    TABLE = "[reference]"
    kind: Literal["default", "paper", "sinusoid"] = _f(
        "default",
        "the trajectory: 'default' is 'paper' on dd3dof, else a sinusoid within the robot's limits",
    )
    speed_fraction: Positive | None = _f(
        None, "of a sinusoid: its peak speed as a fraction of the joints' velocity limits"
    )
    max_speed: Positive | None = _f(None, "of a sinusoid: its peak joint speed [rad/s]")


class SettingsTable(_Table):
    TABLE = "[settings]"
    step: Positive = _f(1e-5, "integration step h [s]")
    duration: Positive = _f(4.0, "trip time T [s], a whole multiple of step")
    controller_period: Positive | None = _f(
        None, "control period Tc [s], a whole multiple of step (unset: step)"
    )
    integrator: _literal(INTEGRATORS) = _f("euler", "the plant's integrator")  # type: ignore[valid-type]
    max_speed: Positive = _f(1e4, "a joint speed beyond this counts as divergence [rad/s]")
    loop: _literal(LOOPS) = _f(  # type: ignore[valid-type]
        "auto",
        "how each run is stepped: 'auto' natively where it can, else in Python; "
        "every loop gives the same rows, bit for bit",
    )
    backend: _literal(tuple(OLD_BACKENDS)) | None = _f(  # type: ignore[valid-type]
        None, "the old name of loop, read from old files ('lockstep' reads as 'auto')"
    )
    initial_current: _literal(INITIAL_CURRENTS) = _f(  # type: ignore[valid-type]
        "zero",
        "the motors' currents at t = 0: 'zero' (released at rest) or 'holding' (those that "
        "hold the true arm still)",
    )


class DriveTable(_Table):
    TABLE = "[drive]"
    kind: _literal(DRIVE_KINDS) = _f(  # type: ignore[valid-type]
        "torque",
        "how a command becomes an armature voltage: 'torque' (the amplifier inverts the "
        "nominal motor), 'voltage' (the command is the voltage), 'ideal' (no motor)",
    )
    voltage_limit: Positive | None = _f(None, "the amplifier's saturation [V] (unset: none)")
    current_limit: Positive | PositiveList | None = _f(
        None,
        "the amplifier's current limit I_max [A], one value or one per joint (torque drive "
        "only): the torque command is clipped to ±η N Km I_max of the nominal motor (unset: "
        "none; the geared actuators' own with [motor] actuators = 'geared')",
    )


class MotorTable(_Table):
    TABLE = "[motor]"
    resistance: Positive | PositiveList = _f(1.26, "armature resistance R [Ω]")
    inductance: Positive | PositiveList = _f(1e-3, "armature inductance L [H]")
    back_emf: NonNegative | NonNegativeList = _f(0.26, "back-EMF constant Kb [V·s/rad]")
    torque_constant: Positive | PositiveList = _f(0.26, "torque constant Km [N·m/A]")
    rotor_inertia: NonNegative | NonNegativeList = _f(2e-4, "rotor inertia on the joint Jm [kg·m²]")
    friction: NonNegative | NonNegativeList = _f(1e-3, "motor viscous friction B [N·m·s/rad]")
    gear_ratio: Positive | PositiveList = _f(
        1.0, "gear ratio N, motor turns per joint turn (1: the paper's direct drive)"
    )
    efficiency: (
        Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)]
        | Annotated[
            list[Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)]], Field(min_length=1)
        ]
    ) = _f(1.0, "the gear's torque efficiency η")
    actuators: Literal["geared", "direct"] | None = _f(
        None,
        "instead of the motor's data: 'geared' (representative geared actuators sized from "
        "the URDF's effort and velocity limits, with their amplifier's voltage and current "
        "limits) or 'direct' (the paper's direct-drive motor); unset with no [motor] table: "
        "'geared' for example-robot-data arms, 'direct' for the others",
    )


_PARAMETER_TEXT = {
    "inertia_scale": "factor on each link's mass and rotational inertia",
    "payload": "point mass at the tool frame [kg]",
    "payload_x": "where the payload sits in the tool frame, x [m]",
    "payload_y": "where the payload sits in the tool frame, y [m]",
    "payload_z": "where the payload sits in the tool frame, z [m]",
    "viscous": "joint viscous friction [N·m·s/rad] (replaces the URDF's damping)",
    "coulomb": "joint Coulomb friction [N·m] (replaces the URDF's friction)",
    "static_ratio": "static over Coulomb friction f_s / f_c, the break-away torque of "
    "Karnopp's law (1: f_s = f_c)",
    "resistance_scale": "factor on the motor's R in the true plant",
    "inductance_scale": "factor on the motor's L in the true plant",
    "torque_constant_scale": "factor on the motor's Km in the true plant",
    "back_emf_scale": "factor on the motor's Kb in the true plant",
    "rotor_inertia_scale": "factor on the motor's Jm in the true plant",
    "motor_friction_scale": "factor on the motor's B in the true plant",
    "encoder_counts": "encoder counts per turn (resolution 2π/counts; unset: exact)",
    "position_noise": "σ of white position noise [rad]",
    "velocity_noise": "σ of white velocity noise [rad/s]",
    "delay": "measurement delay in whole controller periods",
}


def _parameter_type(p: Parameter) -> Any:
    bound: dict[str, Any] = {}
    if p.minimum is not None:
        bound = {"gt" if p.strict else "ge": p.minimum}
    one: Any = Annotated[float, Field(allow_inf_nan=False, **bound)]
    if p.scope == "common":
        return one
    return one | Annotated[list[one], Field(min_length=1)]  # type: ignore[valid-type]


def _parameter_fields(section: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, p in PARAMETERS.items():
        if p.section == section:
            per = "" if p.scope == "common" else f"; one value or one per {p.scope}"
            whole = " (a whole number)" if p.integer else ""
            text = _PARAMETER_TEXT[name] + whole + per + "; fixed here, or varied in [uncertainty]"
            out[name] = (_parameter_type(p), Field(p.default, description=text))
    return out


PlantTable = create_model(
    "PlantTable",
    __base__=_Table,
    __doc__="[plant]: fixed values of the true plant's parameters.",
    joint_friction=(
        bool,
        Field(True, description="the URDF's own joint damping and friction in the true plant"),
    ),
    friction=(
        _literal(FRICTION_LAWS),
        Field(
            "karnopp",
            description="the dry-friction law: 'karnopp' (stick-slip: a held joint rests) or "
            "'coulomb' (f_c sign(q̇), no stiction)",
        ),
    ),
    stick_velocity=(
        Positive,
        Field(STICK_VELOCITY, description="Karnopp's stick band dv [rad/s]"),
    ),
    **_parameter_fields("plant"),
)
PlantTable.TABLE = "[plant]"

SensingTable = create_model(
    "SensingTable",
    __base__=_Table,
    __doc__="[sensing]: fixed values of the sensors' parameters (default: exact).",
    velocity=(
        _literal(VELOCITY_SOURCES),
        Field(
            "measured",
            description="the measured velocity: 'measured' (a tachometer) or 'difference' "
            "(of the encoder's positions)",
        ),
    ),
    **_parameter_fields("sensing"),
)
SensingTable.TABLE = "[sensing]"

Gain = Annotated[float, Field(ge=0, allow_inf_nan=False)]
PositiveGain = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Gains = Gain | Annotated[list[Gain], Field(min_length=1)]
PositiveGains = PositiveGain | Annotated[list[PositiveGain], Field(min_length=1)]


class VelocityOptions(_Table):
    """Options of ``type = "id"`` (eqs. 4-6)."""

    TABLE = "[controllers.<label>] id"
    kv: Gains = _f(60.0, "velocity gain Kv [1/s], eq. 5; one value or one per joint")
    ki: Gains = _f(900.0, "integral gain Ki [1/s²], eq. 5; one value or one per joint")


class SlidingModeOptions(VelocityOptions):
    """Options of ``type = "smc"`` (eq. 30): the velocity gains and SlidingModeGains."""

    TABLE = "[controllers.<label>] smc"
    c: PositiveGains = _f(60.0, "sliding-surface slope C [1/s], eq. 35")
    alpha: Gains = _f(750.0, "constant switching gain α [rad/s²], eq. 47")
    beta: Gains = _f(1650.0, "gain on |q̃̇| β [1/s], eq. 47")
    gamma: Gains = _f(7.5, "gain on |ξ| γ [1/s²], eq. 47")
    delta: PositiveGains = _f(1e-3, "boundary-layer width δ [rad/s], eq. 56")
    switching: _literal(tuple(SWITCHING_FUNCTIONS)) = _f(  # type: ignore[valid-type]
        "eq56", "the switching function φ"
    )
    law: _literal(LAWS) = _f(  # type: ignore[valid-type]
        "paper",
        "'paper' (eq. 46 as printed), 'reduced' (u_sl = Δu_sl) or 'theorem' "
        "(u_sl = C q̃̇ + (Kv C − Ki) ξ + Δu_sl)",
    )
    beta_on: _literal(BETA_ON) = _f(  # type: ignore[valid-type]
        "error", "what β multiplies: 'error' (|q̃̇|) or 'velocity' (|q̇|, eq. 47 as printed)"
    )


class BaselineOptions(SlidingModeOptions):
    """Options of the comparison's baselines (oracle, pi, bl-smc, st-smc, tde)."""

    TABLE = "[controllers.<label>] baseline"
    bound: Positive | None = _f(
        None, "the tuning rule's bound on the disturbance [rad/s²] (unset: the rule's)"
    )
    layer_bandwidth: Positive | None = _f(
        None, "the tuning rule's boundary-layer bandwidth [rad/s] (unset: the rule's)"
    )


class ControllerTable(BaseModel):
    """[controllers.<label>]: one controller; its other keys are the type's options."""

    model_config = ConfigDict(extra="allow", strict=True, frozen=True)
    TABLE: typing.ClassVar[str] = "[controllers.<label>]"
    type: str | None = _f(
        None,
        "the factory: 'id', 'smc', a baseline (oracle, pi, bl-smc, st-smc, tde), a "
        "registered name or an import path 'package.module:factory' (unset: the label)",
    )


class UncertaintyTable(_Table):
    TABLE = "[uncertainty]"
    grid: dict[str, Any] = _f(
        {}, "parameter = [values] or {start, stop, num, scale}: the runs cover every point"
    )
    random: dict[str, Any] = _f(
        {}, "parameter = {dist = 'uniform' | 'normal', ...}: drawn per run, samples per point"
    )


class GridRange(_Table):
    TABLE = "[uncertainty.grid.<parameter>]"
    start: Finite = _f(..., "the first value")
    stop: Finite = _f(..., "the last value (>= start)")
    num: Annotated[int, Field(ge=1)] = _f(..., "how many values")
    scale: Literal["linear", "log"] = _f("linear", "even spacing, or geometric ('log')")


class UniformTable(_Table):
    TABLE = "[uncertainty.random.<parameter>] uniform"
    dist: Literal["uniform"] = _f(..., "the distribution")
    low: Finite = _f(..., "the lowest value")
    high: Finite = _f(..., "the highest value (>= low)")
    per: Literal["common", "link", "joint"] = _f(
        "common", "one draw for the arm, or one per link or joint"
    )


class NormalTable(_Table):
    TABLE = "[uncertainty.random.<parameter>] normal"
    dist: Literal["normal"] = _f(..., "the distribution")
    mean: Finite = _f(..., "the mean")
    std: Annotated[float, Field(ge=0, allow_inf_nan=False)] = _f(..., "the standard deviation")
    per: Literal["common", "link", "joint"] = _f(
        "common", "one draw for the arm, or one per link or joint"
    )
    min: Finite | None = _f(None, "truncated below at this value (unset: not)")
    max: Finite | None = _f(None, "truncated above at this value (unset: not)")


class StudyFile(_Table):
    """A whole study file: its tables."""

    TABLE = "the study file"
    study: dict[str, Any] = _f({}, "the study's name, robot, seed and samples")
    reference: dict[str, Any] = _f({}, "the reference trajectory")
    settings: dict[str, Any] = _f({}, "how each run is stepped")
    drive: dict[str, Any] = _f({}, "how commands reach the motors")
    motor: dict[str, Any] = _f({}, "the nominal motor (what the amplifier believes)")
    plant: dict[str, Any] = _f({}, "fixed values of the true plant's parameters")
    sensing: dict[str, Any] = _f({}, "fixed values of the sensors' parameters")
    controllers: dict[str, Any] = _f(..., "the controllers, one table each")
    uncertainty: dict[str, Any] = _f({}, "the grid axes and the distributions")


#: Every table model, in the order of the reference.
MODELS: tuple[type[BaseModel], ...] = (
    StudyFile,
    StudyTable,
    ReferenceTable,
    SettingsTable,
    DriveTable,
    MotorTable,
    PlantTable,
    SensingTable,
    ControllerTable,
    VelocityOptions,
    SlidingModeOptions,
    BaselineOptions,
    UncertaintyTable,
    GridRange,
    UniformTable,
    NormalTable,
)


# ------------------------------------------------------------------ describing a field
def _bounds(metadata: Any) -> list[str]:
    out = []
    for m in metadata:
        if isinstance(m, FieldInfo):
            out += _bounds(m.metadata)
            continue
        for attr, sign in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            x = getattr(m, attr, None)
            if x is not None:
                out.append(f"{sign} {x:g}")
    return out


def _listed(name: str, allowed: str) -> str:
    """ "a list of numbers > 0" from a number's "a number > 0"."""
    plural = {"a number": "numbers", "an integer": "integers"}
    for one, many in plural.items():
        if allowed.startswith(one):
            return f"a list of {many}{allowed[len(one) :]}"
    return f"a list of {plural.get(_NUMBER.get(name, ''), name)} {allowed}".rstrip()


_NUMBER = {"float": "a number", "int": "an integer"}


def _describe(tp: Any) -> tuple[str, str]:
    """(type, allowed) of an annotation, in words."""
    origin = typing.get_origin(tp)
    if origin is Annotated:
        base, *meta = typing.get_args(tp)
        name, allowed = _describe(base)
        bounds = _bounds(meta)
        if name.startswith("list"):
            empty = any(getattr(m, "min_length", None) for f in meta for m in f.metadata)
            return name, allowed + (" (not empty)" if empty else "")
        if bounds and name in ("float", "int"):
            return name, f"{_NUMBER[name]} {' and '.join(bounds)}"
        return name, ", ".join(bounds) if bounds else allowed
    if origin in (Union, types.UnionType):
        parts = [a for a in typing.get_args(tp) if a is not type(None)]
        described = [_describe(a) for a in parts]
        names = list(dict.fromkeys(d[0] for d in described))
        scalars = [d for d in described if not d[0].startswith("list")]
        lists = [d for d in described if d[0].startswith("list")]
        if len(scalars) == 1 and len(lists) == 1 and lists[0][1].startswith(_listed(*scalars[0])):
            text = f"{scalars[0][1]}, or a list of them"
        else:
            text = "; or ".join(dict.fromkeys(d[1] for d in described if d[1]))
        name = " | ".join(names)
        if len(parts) < len(typing.get_args(tp)):
            text = f"{text}; or unset" if text else "or unset"
        return name, text
    if origin is Literal:
        return "str", ", ".join(repr(a) for a in typing.get_args(tp))
    if origin is list:
        (item,) = typing.get_args(tp) or (Any,)
        name, allowed = _describe(item)
        if name == "str" and not allowed:
            return "list[str]", "a list of names"
        return f"list[{name}]", _listed(name, allowed)
    if origin is dict or tp is dict:
        return "table", ""
    if tp is bool:
        return "bool", "true, false"
    if tp is Any:
        return "any", ""
    return getattr(tp, "__name__", str(tp)), ""


def _field_doc(info: FieldInfo) -> tuple[str, str]:
    name, allowed = _describe(
        Annotated[(info.annotation, *info.metadata)] if info.metadata else info.annotation
    )
    if name in ("float", "int") and allowed in ("", "or unset"):
        number = "any finite number" if name == "float" else "any integer"
        allowed = f"{number}; {allowed}" if allowed else number
    if name == "str" and allowed in ("", "or unset"):
        allowed = f"a name; {allowed}" if allowed else "a name"
    if name == "table" and not allowed:
        allowed = "a table"
    return name, allowed


def allowed(model: type[BaseModel], key: str) -> str:
    """What ``key`` of ``model``'s table may be, in words (as in the reference)."""
    return _field_doc(model.model_fields[key])[1]


@known_keywords
class KeyDoc(NamedTuple):
    """One key of a study file (a row of the study-file reference)."""

    table: str
    key: str
    type: str
    default: str
    allowed: str
    description: str


def _default(info: FieldInfo) -> str:
    if info.is_required():
        return "required"
    if info.default is None:
        return "unset"
    d = info.default
    return repr(d) if isinstance(d, str) else str(d).lower() if isinstance(d, bool) else str(d)


@known_keywords
def key_reference() -> list[KeyDoc]:
    """Every key of every table of a study file, from the models (see :data:`MODELS`)."""
    rows = []
    for model in MODELS:
        for key, info in model.model_fields.items():
            name, text = _field_doc(info)
            rows.append(
                KeyDoc(model.TABLE, key, name, _default(info), text, info.description or "")
            )
    return rows


# ------------------------------------------------------------------ checking a table
def plain(value: Any) -> Any:
    """A table's values as TOML would give them: numpy scalars as Python numbers, tuples
    and arrays as lists (the Python form of a study passes those)."""
    if isinstance(value, Mapping):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [plain(v) for v in value]
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def _show(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:g}"
    return repr(value)


def validate(model: type[_M], table: Any, where: str | None = None) -> _M:
    """``table`` checked against ``model``, or a one-line StudyError naming the key, the
    value and what is allowed (the first of pydantic's findings)."""
    where = where or typing.cast(Any, model).TABLE
    if table is None:
        table = {}
    if not isinstance(table, Mapping):
        raise StudyError(f"{where} must be a table, got {table!r}")
    data = plain(table)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise StudyError(_one_line(model, data, exc, where)) from None


def _one_line(
    model: type[BaseModel], data: Mapping[str, Any], exc: ValidationError, where: str
) -> str:
    errors = exc.errors(include_url=False)
    error = min(errors, key=lambda e: e["type"] != "extra_forbidden")  # unknown keys first
    key = str(error["loc"][0]) if error["loc"] else ""
    known = ", ".join(model.model_fields)
    if error["type"] == "extra_forbidden":
        return f"unknown key {key!r} in {where}; known: {known}"
    if error["type"] == "missing":
        return f"{where} needs {key}"
    if key not in model.model_fields:
        return f"{where}: {error['msg']}"
    return f"{where} {key} = {_show(data.get(key))} is not allowed: {allowed(model, key)}"


__all__ = [
    "LOOPS",
    "MODELS",
    "OLD_BACKENDS",
    "BaselineOptions",
    "ControllerTable",
    "DriveTable",
    "GridRange",
    "KeyDoc",
    "MotorTable",
    "NormalTable",
    "PlantTable",
    "ReferenceTable",
    "SensingTable",
    "SettingsTable",
    "SlidingModeOptions",
    "StudyFile",
    "StudyTable",
    "UncertaintyTable",
    "UniformTable",
    "VelocityOptions",
    "allowed",
    "key_reference",
    "plain",
    "validate",
]
