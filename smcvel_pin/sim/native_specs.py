"""What the native loop is given: the numbers of a Pinocchio model, of a configured
:class:`~smcvel_pin.sim.plant.Plant` and of a reset built-in controller, as the arrays
the extension ``smcvel_pin._native`` takes (see :mod:`smcvel_pin.sim.native`), and the
codes shared with ``cpp/``. Plain data conversion: no native code is needed here.
"""

from __future__ import annotations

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
from .plant import Plant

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

#: Switching-function codes shared with cpp/switching.hpp (enum Switching).
SWITCHING_CODES = {"eq56": 0, "sat": 1, "sign": 2, "tanh": 3}

#: The built-in controllers that run natively: C++ name and signal names, in the order of
#: each Python controller's ``signals()`` (cpp/controllers.hpp).
NATIVE_CONTROLLERS: dict[type[Controller], tuple[str, tuple[str, ...]]] = {
    InverseDynamicsVelocityController: ("id", ("xi", "v", "tau")),
    SlidingModeCompensatedController: (
        "smc",
        ("xi", "zeta", "s", "s1", "v", "du_sl", "u_sl", "a", "tau"),
    ),
    PIGravityController: ("pi", ("xi", "g", "tau")),
    BoundaryLayerSlidingModeController: ("bl-smc", ("xi", "s", "sat", "a", "tau")),
    SuperTwistingController: ("st-smc", ("xi", "s", "v", "w", "u_st", "a", "tau")),
    TimeDelayEstimationController: ("tde", ("xi", "a_hat", "n_hat", "v", "tau")),
    ConstantCommand: ("constant", ()),
}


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


def plant_spec(plant: Plant) -> dict[str, Any]:
    """The plant's constants as :meth:`Plant.configure` precomputed them, and its state."""
    n = plant.n
    torque = np.array(plant._torque_coeffs, dtype=float).reshape(n, 3)
    if plant.motor is None:
        drive, exact, lawson, limit = np.zeros((0, 2)), np.zeros((0, 4)), np.zeros((0, 4)), None
    else:
        drive = np.array(plant._drive_coeffs, dtype=float).reshape(n, 2)
        exact = np.array(plant._exact, dtype=float).reshape(n, 4)
        lawson = np.array(plant._lawson, dtype=float).reshape(n, 4)
        limit = plant._limit
    return {
        "h": plant.h,
        "motor": plant.motor is not None,
        "rk4": plant.integrator == "rk4",
        "drive": drive,
        "voltage_limit": limit,
        "exact": exact,
        "lawson": lawson,
        "torque": torque,
        # Karnopp's law: (f_s, dv) per joint (f_s = 0: none), no rows when no joint has it
        "stick": (
            np.array(list(zip(plant.static, plant.stick_velocity)), dtype=float).reshape(n, 2)
            if plant._stick
            else np.zeros((0, 2))
        ),
        # the amplifier's current limit as a command limit per joint; none: no entries
        "command_limit": (
            np.zeros(0)
            if plant.motor is None or plant._command_limit is None
            else np.array(plant._command_limit, dtype=float)
        ),
        "q0": np.array(plant.q, dtype=float),
        "v0": np.array(plant.v, dtype=float),
        "i0": np.array(plant.i, dtype=float),
    }


def controller_spec(controller: Controller) -> dict[str, Any]:
    """The controller's C++ name, the per-joint constants its ``reset()`` precomputed (one
    row per joint, without the reference indices), its scalars and initial state, and the
    model it evaluates (None for the model-free ones). ``reset()`` must have been called."""
    kind, _ = NATIVE_CONTROLLERS[type(controller)]
    n = controller.nv
    params: list[float] = []
    state: list[float] = []
    c: Any = controller
    if kind == "id":  # (Kv, Ki, q0, jv, ja, jp)
        joint = [row[:3] for row in c._joint]
    elif kind == "smc":  # (Kv + a_e, Ki + a_ξ − ks1, ks1 C, C, α, β, γ, δ, q0, jv, ja, jp)
        joint = [
            (*row[:9], c._ki[j], c._ks1[j], c._kv[j], c._ae[j], c._ax[j])
            for j, row in enumerate(c._joint)
        ]
        params = [
            c._half_period,
            1.0 if c.smc.beta_on == "error" else 0.0,
            float(SWITCHING_CODES[c.smc.switching]),
        ]
    elif kind == "pi":  # (Kp, Ki, q0, jv, jp)
        joint = [row[:3] for row in c._joint]
    elif kind == "bl-smc":  # (λ, κ, k, 1/Φ, q0, jv, ja, jp)
        joint = [row[:5] for row in c._joint]
    elif kind == "st-smc":  # (Kv, Ki, C, k1, Tc k2, q0, jv, ja, jp)
        joint = [row[:6] for row in c._joint]
    elif kind == "tde":  # (M̄, Kv, Ki, q0, jv, ja, jp)
        joint = [row[:4] for row in c._joint]
        params = [c._inv_period]
        state = list(c._v_prev)
    else:  # constant
        joint = [(x,) for x in c.command]
    table = np.array(joint, dtype=float).reshape(n, -1)
    robot = getattr(controller, "robot", None) if kind not in ("tde", "constant") else None
    return {
        "controller": kind,
        "joint": np.ascontiguousarray(table),
        "params": np.array(params, dtype=float),
        "state": np.array(state, dtype=float),
        "robot": robot,
    }


__all__ = [
    "JOINT_TYPE_CODES",
    "NATIVE_CONTROLLERS",
    "SWITCHING_CODES",
    "controller_spec",
    "model_arrays",
    "plant_spec",
]
