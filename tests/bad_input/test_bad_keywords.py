"""A misspelt keyword anywhere in the public API: UnknownKeywordError listing the valid
names, before any work (the README's promise), never Python's bare TypeError.

Walks every name in the ``__all__`` of the package and its subpackages (classes, their
alternate constructors, functions), the abstract bases through a concrete subclass, and
the methods that take options on the objects a user holds first."""

from __future__ import annotations

import importlib
import inspect
import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

import smcvel_pin
from smcvel_pin import (
    Controller,
    FloatController,
    PaperReference,
    Plant,
    Reference,
    SimulationSettings,
    SlidingModeCompensatedController,
    load_robot,
    simulate,
)
from smcvel_pin.control import ModelBasedController
from smcvel_pin.design import Requirements
from smcvel_pin.exceptions import UnknownKeywordError

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("model", "control", "sim", "experiments", "studies", "design", "viz")
BOGUS = "zzz_not_a_keyword"


def _public_callables() -> dict[str, Callable[..., Any]]:
    found: dict[str, Callable[..., Any]] = {}
    seen: set[int] = set()
    for name in ("smcvel_pin", *(f"smcvel_pin.{p}" for p in PACKAGES)):
        module = importlib.import_module(name)
        for attr in module.__all__:
            obj = getattr(module, attr)
            if not callable(obj) or id(obj) in seen:
                continue
            if isinstance(obj, type) and issubclass(obj, BaseException):
                continue
            seen.add(id(obj))
            if not (isinstance(obj, type) and inspect.isabstract(obj)):
                found[f"{name}.{attr}"] = obj
            if isinstance(obj, type):
                for key, raw in vars(obj).items():
                    if not key.startswith("_") and isinstance(raw, classmethod | staticmethod):
                        found[f"{name}.{attr}.{key}"] = getattr(obj, key)
    return found


PUBLIC = _public_callables()


def test_the_walk_finds_the_api() -> None:
    assert len(PUBLIC) > 120
    from smcvel_pin.design import run_design
    from smcvel_pin.studies import Study

    for obj in (simulate, Study, Study.from_toml, run_design, Requirements):
        assert obj in PUBLIC.values()


def _positional(name: str) -> tuple[Any, ...]:
    """What the callables that take ``**options`` (checked inside) need before them."""
    return {
        "smcvel_pin.SlidingModeCompensatedController.paper": (load_robot("paper"),),
        "smcvel_pin.design.run_design": ("paper_robustness", 1e-4),
    }.get(name, ())


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_every_public_callable_names_a_misspelt_keyword(name: str, monkeypatch: Any) -> None:
    import smcvel_pin.design.report as design_report

    def no_work(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("the bounds were estimated before the keyword was checked")

    monkeypatch.setattr(design_report, "estimate_bounds", no_work)
    monkeypatch.chdir(ROOT)
    with pytest.raises(UnknownKeywordError, match=BOGUS):
        PUBLIC[name](*_positional(name), **{BOGUS: 1})


class _Law(Controller):
    def compute(self, t: float, q: Any, v: Any, ref: Any) -> Any:
        return [0.0] * self.nv


class _FloatLaw(FloatController):
    def step(self, t: float, q: Any, v: Any, qa: Any, va: Any, ref: Any) -> Any:
        return [0.0] * self.nv


class _ModelLaw(ModelBasedController):
    def step(self, t: float, q: Any, v: Any, qa: Any, va: Any, ref: Any) -> Any:
        return [0.0] * self.nv


class _Ref(Reference):
    def velocity(self, t: Any) -> Any:
        return [0.0]

    def acceleration(self, t: Any) -> Any:
        return [0.0]


@pytest.mark.parametrize("cls", [_Law, _FloatLaw, _ModelLaw, _Ref], ids=lambda c: c.__name__)
def test_the_abstract_bases_name_a_misspelt_keyword(cls: type) -> None:
    assert inspect.isabstract(cls.__mro__[1])
    with pytest.raises(UnknownKeywordError, match=BOGUS):
        cls(**{BOGUS: 1})


def _held_objects() -> dict[str, Any]:
    arm = load_robot("paper")
    plant = Plant(arm)
    result = simulate(
        plant,
        SlidingModeCompensatedController.paper(arm),
        PaperReference(),
        SimulationSettings(duration=1e-3),
    )
    return {
        "arm": arm,
        "plant": plant,
        "result": result,
        "log": result.log,
        "reference": PaperReference(),
        "experiment": smcvel_pin.PaperExperiment(),
    }


def test_methods_with_options_name_a_misspelt_keyword() -> None:
    """Every public method of these objects with a parameter that has a default (an
    option a user may misspell)."""
    checked = []
    for label, obj in _held_objects().items():
        for name in dir(obj):
            method = getattr(obj, name)
            if name.startswith("_") or not callable(method) or isinstance(method, type):
                continue
            params = inspect.signature(method).parameters.values()
            if not any(p.default is not p.empty or p.kind is p.KEYWORD_ONLY for p in params):
                continue
            with pytest.raises(UnknownKeywordError, match=BOGUS):
                method(**{BOGUS: 1})
            checked.append(f"{label}.{name}")
    for name in ("plant.reset", "plant.configure", "result.plot", "log.plot", "reference.table"):
        assert name in checked


def test_a_new_users_slips_say_what_was_meant() -> None:
    from smcvel_pin.design import design_study
    from smcvel_pin.studies import Study

    cases: list[tuple[Callable[[], Any], str]] = [
        (lambda: Study(robot="ur5", gird={}), "did you mean 'grid'"),
        (lambda: design_study("dd3dof", payloads=(0, 5)), "did you mean 'payload'"),
        (
            lambda: smcvel_pin.InverseDynamicsVelocityController.paper(load_robot("paper"), kvv=1),
            "valid names: robot",
        ),
        (lambda: load_robot("ur5", tool_fram="x"), "did you mean .tool_frame."),
    ]
    for call, text in cases:
        with pytest.raises(UnknownKeywordError, match=text):
            call()


def test_named_tuples_keep_working_when_checked() -> None:
    r = Requirements(gain_margin=2.0, phase_margin=20.0, delay=0)
    assert r == Requirements(2.0, 20.0, 0)
    assert r._replace(delay=1).delay == 1
    assert pickle.loads(pickle.dumps(r)) == r
    with pytest.raises(UnknownKeywordError, match="did you mean 'delay'"):
        Requirements(2.0, 20.0, dealy=0)
