"""The named specs across the boundary: each Python spec (a frozen dataclass or a named
tuple) and the C++ struct of the same name have the same fields, and a spec's values reach
C++ as they are (to_native, then read back)."""

from __future__ import annotations

import dataclasses
import importlib.util
from typing import Any

import numpy as np
import pytest
from jitlaws import pd_gravity
from nativeutil import needs_native

from smcvel_pin import RobotModel
from smcvel_pin.control import (
    BoundaryLayerSlidingModeController,
    ConstantCommand,
    InverseDynamicsVelocityController,
    PIGravityController,
    PIGravityGains,
    SlidingModeCompensatedController,
    SuperTwistingController,
    TimeDelayEstimationController,
    TimeDelayGains,
)
from smcvel_pin.control.compiled import CompiledLaw
from smcvel_pin.model.motor import Drive
from smcvel_pin.sim import Sensing
from smcvel_pin.sim.native_specs import NATIVE_CONTROLLERS, spec_fields, to_native
from smcvel_pin.sim.plant import Plant
from smcvel_pin.sim.sensing import SensorSpec

pytestmark = needs_native
_HAS_NUMBA = importlib.util.find_spec("numba") is not None  # CI installs the jit extra


def _controllers(arm: RobotModel) -> list[Any]:
    return [
        InverseDynamicsVelocityController(arm),
        SlidingModeCompensatedController.paper(arm, switching="tanh", law="theorem"),
        PIGravityController(arm, PIGravityGains(kp=(10.0, 20.0, 30.0), ki=5.0)),
        BoundaryLayerSlidingModeController(arm),
        SuperTwistingController(arm),
        TimeDelayEstimationController(3, TimeDelayGains(mbar=(1.0, 0.5, 0.2))),
        ConstantCommand(3, [1.0, -2.0, 0.5]),
    ]


def _specs(arm: RobotModel) -> list[Any]:
    """Every kind of spec, reset or configured (nested ones found below)."""
    specs: list[Any] = []
    for ctrl in _controllers(arm):
        ctrl.reset(0.0, [0.1, 0.2, 0.3], [0.5, -0.5, 1.0], 2e-5)
        specs.append(ctrl.constants)
    assert {type(c) for c in _controllers(arm)} == set(NATIVE_CONTROLLERS)
    for drive in (
        Drive("torque", voltage_limit=40.0),
        Drive("torque", current_limit=3.0),
        Drive("ideal"),
    ):
        plant = Plant(arm.perturbed(1.5, payload=3.0, coulomb=2.0), drive=drive)
        plant.configure(1e-5, "rk4")
        specs.append(plant.constants)
    specs.append(SensorSpec.of(Sensing(encoder_resolution=1e-4, delay=2), 1e-5))
    specs.append(SensorSpec.of(Sensing(velocity="difference"), 1e-5))
    if _HAS_NUMBA:  # a user's law compiled by numba (cpp/compiled_law.hpp)
        law = CompiledLaw(pd_gravity, arm, params=[40.0, 400.0], state=[0.0] * 6, signals=["xi"])
        law.reset(0.0, [0.1, 0.2, 0.3], [0.5, -0.5, 1.0], 2e-5)
        specs.append(law.constants)
    return specs


def _nested(spec: Any) -> list[Any]:
    out = [spec]
    for name in spec_fields(spec) or ():
        value = getattr(spec, name)
        for x in value if isinstance(value, tuple) else (value,):
            if spec_fields(x) is not None:
                out.extend(_nested(x))
    return out


def _bound_fields(cls: type) -> set[str]:
    return {k for k, v in vars(cls).items() if not k.startswith("_") and isinstance(v, property)}


def _read_back(obj: Any) -> Any:
    if isinstance(obj, list):
        return tuple(_read_back(x) for x in obj)
    if type(obj).__module__.endswith("_native"):
        return {k: _read_back(getattr(obj, k)) for k in sorted(_bound_fields(type(obj)))}
    return obj


def _as_plain(spec: Any) -> Any:
    names = spec_fields(spec)
    if names is not None:
        return {k: _as_plain(getattr(spec, k)) for k in sorted(names)}
    if isinstance(spec, tuple):
        return tuple(_as_plain(x) for x in spec)
    return spec


def test_every_spec_has_a_cpp_struct_with_its_fields(arm: RobotModel) -> None:
    from smcvel_pin.sim.native import _native

    kinds: dict[str, Any] = {}  # name: an instance
    for spec in _specs(arm):
        for part in _nested(spec):
            kinds[type(part).__name__] = part
    # 7 laws (6 with joints), the plant (its spec and 3 joints), the sensors, the compiled law
    assert len(kinds) == 18 + _HAS_NUMBA, sorted(kinds)
    for name, part in kinds.items():
        if dataclasses.is_dataclass(part):
            assert type(part).__dataclass_params__.frozen, name  # type: ignore[attr-defined]
        assert _bound_fields(getattr(_native, name)) == set(spec_fields(part) or ()), name


def test_a_spec_reaches_cpp_as_it_is(arm: RobotModel) -> None:
    from smcvel_pin.sim.native import _native

    for spec in _specs(arm):
        native = to_native(spec, _native)
        assert _read_back(native) == _as_plain(spec), type(spec).__name__


def test_a_wrong_spec_is_refused_by_cpp(arm: RobotModel) -> None:
    """A spec that does not fit the run (one joint too few) is refused when the run is made."""
    from smcvel_pin.sim.native import _native, native_model

    ctrl = InverseDynamicsVelocityController(arm)
    ctrl.reset(0.0, np.zeros(3), np.zeros(3), 1e-5)
    plant = Plant(arm)
    plant.configure(1e-5)
    model = native_model(arm.model)
    short = dataclasses.replace(ctrl.constants, joints=ctrl.constants.joints[:2])
    z = np.zeros(3)
    kw = {"q0": z, "v0": z, "i0": z, "control_every": 1, "log_every": 1, "sensor": None}
    with pytest.raises(ValueError, match="2 joints of constants, expected n = 3"):
        _native.Run(
            model,
            model,
            plant=to_native(plant.constants, _native),
            controller=to_native(short, _native),
            **kw,
        )
