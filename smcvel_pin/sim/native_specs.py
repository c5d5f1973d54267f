"""What the native loop is given: the numbers of a Pinocchio model as named arrays, and
the named specs of a run (:class:`~smcvel_pin.sim.plant.PlantSpec`,
:class:`~smcvel_pin.sim.sensing.SensorSpec`, each built-in controller's ``constants``),
frozen dataclasses and named tuples that C++ structs of the same names mirror field by
field (``cpp/plant.hpp``, ``cpp/sensor.hpp``, ``cpp/controllers.hpp``, bound in
``cpp/bindings.cpp``; :func:`to_native` copies one into the other by field name).
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import numpy as np

from ..control import (
    BoundaryLayerSlidingModeController,
    ConstantCommand,
    Controller,
    InverseDynamicsVelocityController,
    PIGravityController,
    SlidingModeCompensatedController,
    SuperTwistingController,
    TimeDelayEstimationController,
)
from ..exceptions import NativeUnavailableError

#: Joint type codes shared with cpp/smcvel_native.hpp (enum JointType), by Pinocchio shortname.
JOINT_TYPE_CODES = {
    "JointModelRX": 0,
    "JointModelRY": 1,
    "JointModelRZ": 2,
    "JointModelRevoluteUnaligned": 3,
    "JointModelPX": 4,
    "JointModelPY": 5,
    "JointModelPZ": 6,
    "JointModelPrismaticUnaligned": 7,
}
_UNIT_AXIS = {0: (1.0, 0.0, 0.0), 1: (0.0, 1.0, 0.0), 2: (0.0, 0.0, 1.0)}
_UNALIGNED = (3, 7)

#: The built-in controllers that run natively: their signal names, in the order of each
#: Python controller's ``signals()`` (cpp/controllers.cpp), and whether the law evaluates
#: its nominal model. Each has ``constants`` after ``reset()``, the spec C++ steps with.
NATIVE_CONTROLLERS: dict[type[Controller], tuple[tuple[str, ...], bool]] = {
    InverseDynamicsVelocityController: (("xi", "v", "tau"), True),
    SlidingModeCompensatedController: (
        ("xi", "zeta", "s", "s1", "v", "du_sl", "u_sl", "a", "tau"),
        True,
    ),
    PIGravityController: (("xi", "g", "tau"), True),
    BoundaryLayerSlidingModeController: (("xi", "s", "sat", "a", "tau"), True),
    SuperTwistingController: (("xi", "s", "v", "w", "u_st", "a", "tau"), True),
    TimeDelayEstimationController: (("xi", "a_hat", "n_hat", "v", "tau"), False),
    ConstantCommand: ((), False),
}


@functools.cache
def _fields_of(kind: type) -> tuple[str, ...] | None:
    if dataclasses.is_dataclass(kind):
        return tuple(f.name for f in dataclasses.fields(kind))
    if issubclass(kind, tuple) and hasattr(kind, "_fields"):
        return tuple(kind._fields)
    return None


def spec_fields(spec: Any) -> tuple[str, ...] | None:
    """The field names of a spec (a frozen dataclass or a named tuple), None for a value."""
    return _fields_of(type(spec))


def to_native(spec: Any, module: Any) -> Any:
    """The C++ struct of the same name as the spec in ``module`` (``smcvel_pin._native``),
    its fields set one by one from the spec's (nested specs and tuples of them too)."""
    names = _fields_of(type(spec))
    if names is None:
        if isinstance(spec, tuple | list):
            return [to_native(x, module) for x in spec]
        return spec
    out = getattr(module, type(spec).__name__)()
    for name in names:
        setattr(out, name, to_native(getattr(spec, name), module))
    return out


def model_arrays(model: Any) -> dict[str, np.ndarray]:
    """The numbers of a fixed-base ``pinocchio.Model`` that rnea, aba and g(q) depend on.

    One row per joint 1..njoints-1: parent, joint type code, axis, joint placement
    (rotation, translation), body inertia (mass, lever = centre of mass in the joint frame,
    3x3 rotational inertia at the centre of mass); then the armature (nv) and gravity (6:
    linear, angular). The keys are the arguments of ``smcvel_pin._native.Model``, which
    rebuilds the model with the same numbers (rnea and aba then equal Python's bit for bit).

    Raises:
        NativeUnavailableError: a joint type the native module does not rebuild.
    """
    n = model.njoints - 1
    parents = np.empty(n, dtype=np.int64)
    types = np.empty(n, dtype=np.int64)
    axes = np.empty((n, 3))
    rotations = np.empty((n, 3, 3))
    translations = np.empty((n, 3))
    masses = np.empty(n)
    levers = np.empty((n, 3))
    inertias = np.empty((n, 3, 3))
    for i in range(1, model.njoints):
        joint = model.joints[i]
        name = joint.shortname()
        code = JOINT_TYPE_CODES.get(name)
        if code is None:
            raise NativeUnavailableError(
                f"joint {i} ({model.names[i]!r}) is a {name}: the native loop rebuilds "
                "revolute and prismatic joints (aligned or not) only"
            )
        k = i - 1
        parents[k] = model.parents[i]
        types[k] = code
        axes[k] = joint.extract().axis if code in _UNALIGNED else _UNIT_AXIS[code % 4]
        placement = model.jointPlacements[i]
        rotations[k] = placement.rotation
        translations[k] = placement.translation
        inertia = model.inertias[i]
        masses[k] = inertia.mass
        levers[k] = inertia.lever
        inertias[k] = inertia.inertia
    return {
        "parents": parents,
        "joint_types": types,
        "axes": axes,
        "rotations": rotations,
        "translations": translations,
        "masses": masses,
        "levers": levers,
        "inertias": inertias,
        "armature": np.array(model.armature, dtype=float),
        "gravity": np.concatenate([model.gravity.linear, model.gravity.angular]),
    }


__all__ = ["JOINT_TYPE_CODES", "NATIVE_CONTROLLERS", "model_arrays", "spec_fields", "to_native"]
