"""Inverse-dynamics velocity control, eqs. (4)-(6) of the paper.

    τ = M(q) v + C(q, q̇) q̇ + g(q)                       (4)
    v = −Kv q̇ − Ki ψ + r                                 (5)
    r = q̈_d + Kv q̇_d + Ki ψ_d                            (6)

with ψ̇ = q̇ and ψ̇_d = q̇_d, i.e. v = q̈_d + Kv q̃̇ + Ki ξ, where q̃̇ = q̇_d − q̇ is the velocity
error and ξ = ψ_d − ψ its integral. On an exact model the closed loop is linear and
decoupled, ξ̈ + Kv ξ̇ + Ki ξ = 0 (eq. 7); Kv = 2ω, Ki = ω² make it critically damped.

Eq. (4) is one RNEA call on the nominal model at (q, q̇, v): M and C are never formed.
ψ = ∫q̇ is taken as q − q(0), its exact value (the position is measured anyway, for M(q)).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from .._validation import known_keywords
from ..exceptions import InvalidInputError
from ..model.robot import RobotModel
from .base import Array, FloatController, Floats, check_gain, gain_vector, plain

Gain = float | Sequence[float]


@known_keywords
@dataclass(frozen=True)
class VelocityGains:
    """Gains of eq. (5): one value for all joints, or one per joint.

    Attributes:
        kv: velocity gain Kv in [1/s], >= 0.
        ki: integral gain Ki in [1/s²], >= 0.
    """

    kv: Gain = 60.0
    ki: Gain = 900.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "kv", check_gain(self.kv, "kv"))
        object.__setattr__(self, "ki", check_gain(self.ki, "ki"))

    @classmethod
    @known_keywords
    def critically_damped(cls, omega: Gain) -> VelocityGains:
        """Kv = 2ω, Ki = ω² (eq. 7 critically damped), ω in [rad/s]."""
        w = check_gain(omega, "omega", strict=True)
        if isinstance(w, float):
            return cls(kv=2.0 * w, ki=w * w)
        return cls(kv=tuple(2.0 * x for x in w), ki=tuple(x * x for x in w))

    def as_dict(self) -> dict[str, Any]:
        return {"kv": plain(self.kv), "ki": plain(self.ki)}


#: The paper's gains (Sec. VIII-A): Kv = 60, Ki = 900 for every joint (ω = 30 rad/s).
PAPER_VELOCITY_GAINS = VelocityGains(kv=60.0, ki=900.0)


class InverseDynamicsJoint(NamedTuple):
    """A joint's constants of eqs. (4)-(6), as :meth:`InverseDynamicsVelocityController.reset`
    computes them (mirrored by ``cpp/controllers.hpp``)."""

    kv: float  # Kv [1/s]
    ki: float  # Ki [1/s²]
    q0: float  # q(0) [rad], for ψ = q − q(0)
    jv: int  # where q̇_d, q̈_d, ψ_d of the joint are in the reference row
    ja: int
    jp: int


@dataclass(frozen=True)
class InverseDynamicsSpec:
    """What :class:`InverseDynamicsVelocityController` steps with, after ``reset``."""

    joints: tuple[InverseDynamicsJoint, ...]


@known_keywords
class ModelBasedController(FloatController):
    """A float controller that evaluates τ = RNEA(q, q̇, a) on the nominal model it holds.

    Args:
        robot: the *nominal* model the controller believes in.
    """

    def __init__(self, robot: RobotModel) -> None:
        if not isinstance(robot, RobotModel):
            raise InvalidInputError(f"robot must be a RobotModel, got {robot!r}")
        super().__init__(robot.nv)
        self.robot = robot
        self._data = robot.model.createData()
        self._acc = np.zeros(self.nv)
        self._signals: dict[str, Any] = {}

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        del state["_data"]  # Pinocchio's workspace: made anew on the other side
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._data = self.robot.model.createData()

    def torque_for(self, qa: np.ndarray, va: np.ndarray, acc: list[float]) -> list[float]:
        """τ = M(q) a + C(q, q̇) q̇ + g(q) on the nominal model [N·m], one RNEA call.

        The one place a model-based law turns its acceleration command a [rad/s²] into a
        torque: override it to evaluate the model another way (the benchmarks' textbook
        baseline forms M, C and g instead) while keeping the law itself.
        """
        self._acc[:] = acc
        tau: list[float] = pin.rnea(self.robot.model, self._data, qa, va, self._acc).tolist()
        return tau

    def signals(self) -> dict[str, np.ndarray]:
        return {k: np.array(v) for k, v in self._signals.items()}


@known_keywords
class InverseDynamicsVelocityController(ModelBasedController):
    """Eqs. (4)-(6) on the nominal model: τ = RNEA(q, q̇, q̈_d + Kv q̃̇ + Ki ξ).

    Args:
        robot: the *nominal* model the controller believes in (give it the true plant's
            model for the oracle, "what perfect identification would give").
        gains: Kv, Ki (default: the paper's).

    Signals (see :meth:`signals`): ``xi`` ξ, ``v`` (eq. 5), ``tau``.
    """

    def __init__(self, robot: RobotModel, gains: VelocityGains = PAPER_VELOCITY_GAINS) -> None:
        super().__init__(robot)
        if not isinstance(gains, VelocityGains):
            raise InvalidInputError(f"gains must be a VelocityGains, got {gains!r}")
        self.gains = gains
        self._kv = gain_vector(gains.kv, self.nv, "kv")
        self._ki = gain_vector(gains.ki, self.nv, "ki")

    @classmethod
    @known_keywords
    def paper(cls, robot: RobotModel) -> InverseDynamicsVelocityController:
        """The paper's controller: Kv = 60, Ki = 900."""
        return cls(robot, PAPER_VELOCITY_GAINS)

    def reset(self, t0: float, q0: Any, v0: Any, period: float) -> None:
        super().reset(t0, q0, v0, period)
        n = self.nv
        self.constants = InverseDynamicsSpec(
            tuple(
                InverseDynamicsJoint(
                    self._kv[j], self._ki[j], float(self.q0[j]), j, n + j, 2 * n + j
                )
                for j in range(n)
            )
        )
        self._signals = {}

    def step(self, t: float, q: Floats, v: Floats, qa: Array, va: Array, ref: Floats) -> Floats:
        acc, xis = [], []
        for j, (kv, ki, q0, jv, ja, jp) in enumerate(self.constants.joints):
            xi = ref[jp] - q[j] + q0  # ξ = ψ_d − ψ, with ψ = q − q(0)
            acc.append(ref[ja] + kv * (ref[jv] - v[j]) + ki * xi)  # v of eq. 5
            xis.append(xi)
        tau = self.torque_for(qa, va, acc)  # eq. 4
        if self.record:
            self._signals = {"xi": xis, "v": acc, "tau": tau}
        return tau

    def describe(self) -> dict[str, Any]:
        return {"type": "InverseDynamicsVelocityController", **self.gains.as_dict()}


__all__ = [
    "PAPER_VELOCITY_GAINS",
    "InverseDynamicsJoint",
    "InverseDynamicsSpec",
    "InverseDynamicsVelocityController",
    "ModelBasedController",
    "VelocityGains",
]
