"""PI velocity loop with gravity compensation: the independent-joint baseline.

Per joint j, on the velocity error q̃̇ = q̇_d − q̇ and its integral ξ = ψ_d − ψ:

    τ_j = ĝ_j(q) + Kp_j q̃̇_j + Ki_j ξ_j                                     [N·m]

with ĝ the generalized gravity of the *nominal* model (one Pinocchio call,
``computeGeneralizedGravity``). There is no inertia, Coriolis or acceleration feedforward:
each joint is a PI loop that sees the rest of the arm as a disturbance. This is the
classical decentralized scheme with gravity compensation (Takegaki & Arimoto 1981 for the
PD + gravity form; Spong, Hutchinson & Vidyasagar, *Robot Modeling and Control*, 2006,
ch. 8, for independent-joint PI(D) control); here it closes the loop on velocity, as the
paper's controllers do.

Tuning rule (:meth:`PIGravityGains.from_velocity_gains`): on a single joint of constant
inertia m̄, τ = Kp q̃̇ + Ki ξ gives m̄ ξ̈ + Kp ξ̇ + Ki ξ = m̄ q̈_d, the error dynamics of
eq. (7) with Kv = Kp/m̄, Ki = Ki/m̄. So the torque gains are the velocity gains scaled by
an inertia, Kp_j = m̄_j Kv_j, Ki_j = m̄_j Ki_j, with m̄ = diag M̂(q_ref) the diagonal of the
nominal inertia matrix at a reference configuration (default the neutral one; for the
paper's arm q = 0, the arm stretched out, where every diagonal entry is largest:
m̄ = (9, 8/3, 1/3) kg·m²). With the paper's Kv = 60, Ki = 900 that is the same error
bandwidth ω = 30 rad/s as the paper's inverse dynamics, joint by joint.

ψ = ∫q̇ is taken as q − q(0), as in :mod:`.inverse_dynamics`: the law has no state
between steps (nothing to reset but q(0)).

Per step, in order: ĝ(q) (one call); per joint, ξ_j = ψ_d,j − q_j + q0_j, e_j = q̇_d,j − q̇_j,
τ_j = ĝ_j + Kp_j e_j + Ki_j ξ_j.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from .. import _validation as val
from ..exceptions import InvalidInputError
from ..model.robot import RobotModel
from .base import Array, Floats, check_gain, gain_vector, plain
from .inverse_dynamics import PAPER_VELOCITY_GAINS, ModelBasedController, VelocityGains

Gain = float | Sequence[float]


@val.known_keywords
@dataclass(frozen=True)
class PIGravityGains:
    """Torque-space gains of the PI loop: one value for all joints, or one per joint.

    Attributes:
        kp: proportional gain on the velocity error q̃̇ in [N·m·s/rad], >= 0.
        ki: gain on its integral ξ in [N·m/rad], >= 0.
    """

    kp: Gain
    ki: Gain

    def __post_init__(self) -> None:
        object.__setattr__(self, "kp", check_gain(self.kp, "kp"))
        object.__setattr__(self, "ki", check_gain(self.ki, "ki"))

    @classmethod
    @val.known_keywords
    def from_velocity_gains(
        cls,
        robot: RobotModel,
        gains: VelocityGains = PAPER_VELOCITY_GAINS,
        q: Any = None,
    ) -> PIGravityGains:
        """The tuning rule: Kp_j = m̄_j Kv_j, Ki_j = m̄_j Ki_j, m̄ = diag M̂(q).

        Args:
            robot: the nominal model.
            gains: the velocity-loop gains Kv [1/s], Ki [1/s²] to match (default: the
                paper's, ω = 30 rad/s).
            q: configuration [rad] where the inertia is read (default: the neutral one).
        """
        if not isinstance(robot, RobotModel):
            raise InvalidInputError(f"robot must be a RobotModel, got {robot!r}")
        if not isinstance(gains, VelocityGains):
            raise InvalidInputError(f"gains must be a VelocityGains, got {gains!r}")
        n = robot.nv
        m = reference_inertia(robot, q)
        kv, ki = gain_vector(gains.kv, n, "kv"), gain_vector(gains.ki, n, "ki")
        return cls(
            kp=tuple(m[j] * kv[j] for j in range(n)), ki=tuple(m[j] * ki[j] for j in range(n))
        )

    def as_dict(self) -> dict[str, Any]:
        return {"kp": plain(self.kp), "ki": plain(self.ki)}


def reference_inertia(robot: RobotModel, q: Any = None) -> list[float]:
    """diag M̂(q) of the nominal model in [kg·m²] (default q: the neutral configuration)."""
    qq = (
        robot.neutral()
        if q is None
        else val.vector(q, robot.nq, "q", f"the model has nq = {robot.nq}")
    )
    diag: list[float] = np.diag(robot.mass_matrix(qq)).tolist()
    return diag


class PIGravityJoint(NamedTuple):
    """A joint's constants of the PI + gravity law, as :meth:`PIGravityController.reset`
    computes them (mirrored by ``cpp/controllers.hpp``)."""

    kp: float  # Kp [N·m·s/rad]
    ki: float  # Ki [N·m/rad]
    q0: float  # q(0) [rad]
    jv: int  # where q̇_d and ψ_d of the joint are in the reference row
    jp: int


@dataclass(frozen=True)
class PIGravitySpec:
    """What :class:`PIGravityController` steps with, after ``reset``."""

    joints: tuple[PIGravityJoint, ...]


@val.known_keywords
class PIGravityController(ModelBasedController):
    """τ = ĝ(q) + Kp q̃̇ + Ki ξ on the nominal model (see the module docstring).

    Args:
        robot: the nominal model (its gravity is compensated).
        gains: Kp, Ki in torque units (e.g. :meth:`PIGravityGains.from_velocity_gains`).

    Signals: ``xi`` ξ, ``g`` ĝ(q), ``tau``.
    """

    def __init__(self, robot: RobotModel, gains: PIGravityGains) -> None:
        super().__init__(robot)
        if not isinstance(gains, PIGravityGains):
            raise InvalidInputError(f"gains must be a PIGravityGains, got {gains!r}")
        self.gains = gains
        self._kp = gain_vector(gains.kp, self.nv, "kp")
        self._ki = gain_vector(gains.ki, self.nv, "ki")

    @classmethod
    @val.known_keywords
    def tuned(
        cls, robot: RobotModel, gains: VelocityGains = PAPER_VELOCITY_GAINS, q: Any = None
    ) -> PIGravityController:
        """The controller with the tuning rule of :meth:`PIGravityGains.from_velocity_gains`."""
        return cls(robot, PIGravityGains.from_velocity_gains(robot, gains, q))

    def reset(self, t0: float, q0: Any, v0: Any, period: float) -> None:
        super().reset(t0, q0, v0, period)
        n = self.nv
        # per joint: Kp, Ki, q0 and where q̇_d and ψ_d are in the reference row
        self.constants = PIGravitySpec(
            tuple(
                PIGravityJoint(self._kp[j], self._ki[j], float(self.q0[j]), j, 2 * n + j)
                for j in range(n)
            )
        )
        self._signals = {}

    def step(self, t: float, q: Floats, v: Floats, qa: Array, va: Array, ref: Floats) -> Floats:
        g = pin.computeGeneralizedGravity(self.robot.model, self._data, qa).tolist()
        tau, xis = [], []
        for j, (kp, ki, q0, jv, jp) in enumerate(self.constants.joints):
            xi = ref[jp] - q[j] + q0  # ξ = ψ_d − ψ, with ψ = q − q(0)
            tau.append(g[j] + kp * (ref[jv] - v[j]) + ki * xi)
            xis.append(xi)
        if self.record:
            self._signals = {"xi": xis, "g": g, "tau": tau}
        return tau

    def describe(self) -> dict[str, Any]:
        return {"type": "PIGravityController", **self.gains.as_dict()}


__all__ = [
    "PIGravityController",
    "PIGravityGains",
    "PIGravityJoint",
    "PIGravitySpec",
    "reference_inertia",
]
