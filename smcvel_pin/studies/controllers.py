"""Named controller factories: what a study's ``[controllers.<label>]`` tables build.

A factory is called as ``factory(nominal, **options)`` with the nominal
:class:`~smcvel_pin.model.robot.RobotModel` and the table's options, and returns a fresh
:class:`~smcvel_pin.control.Controller`; a factory with a ``context`` parameter is also
given the run's :class:`ControllerContext` (its true plant, settings, nominal motor and
drive: what an oracle or a tuning rule needs). Built in:

- ``"id"``: inverse-dynamics velocity control, eqs. (4)-(6); options ``kv`` [1/s],
  ``ki`` [1/s²] (default: the paper's 60 and 900);
- ``"smc"``: with the sliding-mode compensation, eq. (30); options ``kv``, ``ki`` and the
  fields of :class:`~smcvel_pin.control.SlidingModeGains` (``c``, ``alpha``, ``beta``,
  ``gamma``, ``delta``, ``switching``, ``law``, ``beta_on``; default: the paper's).

- the baselines of :mod:`smcvel_pin.experiments.compare` ("oracle", "pi", "bl-smc",
  "st-smc", "tde"), tuned by its rule from the study's settings (see
  :mod:`smcvel_pin.studies.baselines`), when that module is present.

More are added with :func:`register_controller`, or named in a study by import path,
``type = "package.module:factory"``.
Runs are rebuilt in worker processes from the study's spec, so a factory must be importable
there: a registered factory is shipped as its import path (a factory defined in
``__main__`` works with the serial backend only).
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import importlib
import inspect
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, fields
from typing import Any

from .. import _validation as val
from ..control import (
    PAPER_SLIDING_MODE_GAINS,
    PAPER_VELOCITY_GAINS,
    Controller,
    InverseDynamicsVelocityController,
    SlidingModeCompensatedController,
    SlidingModeGains,
    VelocityGains,
)
from ..exceptions import SmcvelError, StudyError
from ..model.robot import RobotModel
from . import schema

ControllerFactory = Callable[..., Controller]

_VELOCITY = tuple(schema.VelocityOptions.model_fields)
_SMC = tuple(f.name for f in fields(SlidingModeGains))
#: The declared options (their types, defaults and ranges) of the built-in types.
OPTION_MODELS: dict[str, type[schema.BaseModel]] = {
    "id": schema.VelocityOptions,
    "smc": schema.SlidingModeOptions,
}


@dataclass(frozen=True)
class ControllerContext:
    """What a factory may need besides the nominal model, for one run.

    Attributes:
        plant: the run's true plant (:class:`~smcvel_pin.sim.Plant`; an oracle's model).
        settings: the run's :class:`~smcvel_pin.sim.SimulationSettings`.
        motor: the nominal motor data (what the amplifier believes).
        drive: the :class:`~smcvel_pin.model.motor.Drive`.
        q0: the start pose [rad].
    """

    plant: Any
    settings: Any
    motor: Any
    drive: Any
    q0: Any


@dataclass(frozen=True)
class ControllerEntry:
    """A registered factory.

    Attributes:
        name: the ``type`` that selects it.
        factory: ``factory(nominal, **options) -> Controller``.
        options: the option names it accepts (None: not declared; checked by building).
        path: its import path "module:qualname", for worker processes.
    """

    name: str
    factory: ControllerFactory
    options: tuple[str, ...] | None
    path: str


def _velocity(options: Mapping[str, Any]) -> VelocityGains:
    return VelocityGains(
        kv=options.get("kv", PAPER_VELOCITY_GAINS.kv), ki=options.get("ki", PAPER_VELOCITY_GAINS.ki)
    )


def inverse_dynamics(nominal: RobotModel, **options: Any) -> Controller:
    """Eqs. (4)-(6) with gains ``kv``, ``ki`` (default: the paper's)."""
    return InverseDynamicsVelocityController(nominal, _velocity(options))


def sliding_mode(nominal: RobotModel, **options: Any) -> Controller:
    """Eq. (30) with ``kv``, ``ki`` and the :class:`SlidingModeGains` fields as options."""
    smc = {k: v for k, v in options.items() if k in _SMC}
    gains = SlidingModeGains(**{**PAPER_SLIDING_MODE_GAINS.as_dict(), **smc})
    return SlidingModeCompensatedController(nominal, _velocity(options), gains)


def _path(factory: Callable[..., Any]) -> str:
    return f"{factory.__module__}:{factory.__qualname__}"


_REGISTRY: dict[str, ControllerEntry] = {
    "id": ControllerEntry("id", inverse_dynamics, _VELOCITY, _path(inverse_dynamics)),
    "smc": ControllerEntry(
        "smc", sliding_mode, tuple(schema.SlidingModeOptions.model_fields), _path(sliding_mode)
    ),
}


def _register_baselines() -> None:
    """The comparison's baselines, when :mod:`smcvel_pin.experiments.compare` is there."""
    try:
        from . import baselines
    except ImportError:  # pragma: no cover - the comparison module is optional
        return
    for name, factory in baselines.FACTORIES.items():
        _REGISTRY[name] = ControllerEntry(name, factory, baselines.OPTIONS, _path(factory))
        OPTION_MODELS[name] = schema.BaselineOptions


@val.known_keywords
def register_controller(
    name: str,
    factory: ControllerFactory,
    *,
    options: tuple[str, ...] | None = None,
    replace: bool = False,
) -> None:
    """Make ``factory`` available to studies as ``type = name``.

    Args:
        name: the controller type (not "id" or "smc" unless ``replace``).
        factory: ``factory(nominal, **options) -> Controller``, defined at module level in an
            importable module (worker processes import it by its path).
        options: the option names it accepts, checked before any run (None: unchecked
            names, an unexpected one fails when the study builds its first controller).
        replace: allow replacing an existing registration.
    """
    if not isinstance(name, str) or not name or ":" in name:
        raise StudyError(f"controller name {name!r} is not allowed: a non-empty name without ':'")
    if not callable(factory):
        raise StudyError(f"the factory of controller {name!r} is not callable: {factory!r}")
    if name in _REGISTRY and not replace:
        raise StudyError(f"controller {name!r} is already registered (pass replace=True)")
    opts = None if options is None else tuple(str(o) for o in options)
    _REGISTRY[name] = ControllerEntry(name, factory, opts, _path(factory))


_register_baselines()


@val.known_keywords
def controller_names() -> tuple[str, ...]:
    """The registered controller types."""
    return tuple(sorted(_REGISTRY))


#: Whether a ControllerSpec finds its factory (False only to read saved rows: see
#: :func:`factories_unchecked`).
CHECK_FACTORIES: contextvars.ContextVar[bool] = contextvars.ContextVar(
    "check_factories", default=True
)


@contextlib.contextmanager
def factories_unchecked() -> Iterator[None]:
    """Build studies without importing their controllers' factories (a report that
    simulates nothing reads a study whose factory may not be importable here)."""
    token = CHECK_FACTORIES.set(False)
    try:
        yield
    finally:
        CHECK_FACTORIES.reset(token)


def resolve(kind: str, where: str) -> ControllerEntry:
    """The entry for a registered type or a "module:function" import path."""
    entry = _REGISTRY.get(kind)
    if entry is not None:
        return entry
    if isinstance(kind, str) and ":" in kind:
        factory = import_factory(kind, where)
        return ControllerEntry(kind, factory, None, kind)
    raise StudyError(
        f"unknown controller type {kind!r} in {where}; known: {', '.join(controller_names())} "
        "(or an import path 'package.module:factory')"
    )


def import_factory(path: str, where: str = "the study") -> ControllerFactory:
    """The callable at "module:qualname"."""
    module_name, _, qualname = path.partition(":")
    try:
        obj: Any = importlib.import_module(module_name)
        for part in qualname.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as exc:
        hint = ""
        if isinstance(exc, ModuleNotFoundError) and exc.name == module_name.split(".")[0]:
            hint = (
                f" (Python imports it from its path, not from the study file's folder: put "
                f"the folder that holds {module_name.split('.')[0]}.py on PYTHONPATH)"
            )
        raise StudyError(
            f"controller factory {path!r} in {where} cannot be imported: {exc}{hint}"
        ) from exc
    if not callable(obj):
        raise StudyError(f"controller factory {path!r} in {where} is not callable")
    return obj


def check_options(entry: ControllerEntry, options: Mapping[str, Any], where: str) -> None:
    """Unknown option names of a declared factory are refused, listing the known ones; the
    built-in types' values are checked against their models (:data:`OPTION_MODELS`)."""
    if entry.options is None:
        return
    unknown = sorted(set(options) - set(entry.options))
    if unknown:
        raise StudyError(
            f"unknown option(s) {', '.join(unknown)} for controller {where} "
            f"(type {entry.name!r}); known: {', '.join(entry.options)}"
        )
    model = OPTION_MODELS.get(entry.name)
    if model is not None and _REGISTRY.get(entry.name) is entry:
        schema.validate(model, options, where)


def build(
    path: str,
    nominal: RobotModel,
    options: Mapping[str, Any],
    label: str,
    context: ControllerContext | None = None,
) -> Controller:
    """Build a controller from its factory's import path (what workers do)."""
    factory = _by_path(path)
    extra = {"context": context} if _takes_context(factory) else {}
    try:
        controller = factory(nominal, **options, **extra)
    except TypeError as exc:
        raise StudyError(f"controller {label!r} could not be built from {path}: {exc}") from exc
    except SmcvelError as exc:
        raise StudyError(f"controller {label!r}: {exc}") from exc
    if not isinstance(controller, Controller):
        raise StudyError(
            f"controller {label!r}: {path} returned {type(controller).__name__}, not a Controller"
        )
    return controller


@functools.lru_cache(maxsize=64)
def _takes_context(factory: Callable[..., Any]) -> bool:
    try:
        return "context" in inspect.signature(factory).parameters
    except (TypeError, ValueError):
        return False


def _by_path(path: str) -> ControllerFactory:
    for entry in _REGISTRY.values():
        if entry.path == path:
            return entry.factory
    return import_factory(path)


__all__ = [
    "ControllerContext",
    "ControllerEntry",
    "ControllerFactory",
    "build",
    "check_options",
    "controller_names",
    "import_factory",
    "inverse_dynamics",
    "register_controller",
    "resolve",
    "sliding_mode",
]
