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

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from .. import _unroll
from .. import _validation as val
from ..exceptions import InvalidInputError
from ..robot import RobotModel
from .base import KernelController, check_gain, gain_vector

Gain = float | Sequence[float]


def _unpack(snapshots: list[tuple[Any, ...]], n: int) -> list[np.ndarray]:
    """Kernel snapshots (q, v, ref row, τ, ...) as (m, n) arrays: q, v, q̇_d, q̈_d, ψ_d, τ, ..."""
    rows = [[s[0], s[1], s[2][:n], s[2][n : 2 * n], s[2][2 * n :], *s[3:]] for s in snapshots]
    return list(np.array(rows, dtype=np.float64).transpose(1, 0, 2))


def _rnea_kernel(
    ctrl: Any,
    cls: type[KernelController],
    per_joint: list[str],
    joints: list[dict[str, Any]],
    last: str,
    bound: dict[str, Any] | None = None,
) -> Callable[..., list[float]] | None:
    """The straight-line kernel of a built-in controller (see :mod:`smcvel_pin._unroll`):
    ``per_joint`` fills the acceleration ``aa`` joint by joint, one RNEA call on the nominal
    model turns it into τ, and ``ctrl._last = <last>`` keeps the step for its signals.

    None (the controller's own loop) when a subclass of ``cls`` changed ``_kernel``, or
    the robot has more joints than :data:`smcvel_pin._unroll.UNROLL_MAX_DOF`.
    """
    if type(ctrl)._kernel is not cls._kernel or not _unroll.enabled(ctrl.nv):
        return None
    return _unroll.straight_line(
        f"{cls.__name__}_kernel",
        "t, q, v, qa, va, ref",
        [
            per_joint,
            "tau = rnea(model, data, qa, va, aa_arr).tolist()",
            f"ctrl._last = {last}",
            "return tau",
        ],
        joints,
        {
            "aa": ctrl._ma,
            "aa_arr": ctrl._aa,
            "rnea": pin.rnea,
            "model": ctrl._model,
            "data": ctrl._data,
            "ctrl": ctrl,
            **{f"q0_{j}": float(ctrl.q0[j]) for j in range(ctrl.nv)},
            **(bound or {}),
        },
    )


def _plain(g: Any) -> Any:
    """A gain for JSON: a float or a list."""
    return list(g) if isinstance(g, tuple) else g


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
    def critically_damped(cls, omega: Gain) -> VelocityGains:
        """Kv = 2ω, Ki = ω² (eq. 7 critically damped), ω in [rad/s]."""
        w = check_gain(omega, "omega", strict=True)
        if isinstance(w, float):
            return cls(kv=2.0 * w, ki=w * w)
        return cls(kv=tuple(2.0 * x for x in w), ki=tuple(x * x for x in w))

    def as_dict(self) -> dict[str, Any]:
        return {"kv": _plain(self.kv), "ki": _plain(self.ki)}


#: The paper's gains (Sec. VIII-A): Kv = 60, Ki = 900 for every joint (ω = 30 rad/s).
PAPER_VELOCITY_GAINS = VelocityGains(kv=60.0, ki=900.0)


class InverseDynamicsVelocityController(KernelController):
    """Eqs. (4)-(6) on the nominal model: τ = RNEA(q, q̇, q̈_d + Kv q̃̇ + Ki ξ).

    Args:
        robot: the *nominal* model the controller believes in.
        gains: Kv, Ki (default: the paper's).

    Signals (see :meth:`signals`): ``error`` q̃̇, ``xi`` ξ, ``v`` (eq. 5), ``tau``.
    """

    def __init__(self, robot: RobotModel, gains: VelocityGains = PAPER_VELOCITY_GAINS) -> None:
        super().__init__(robot.nv)
        if not isinstance(gains, VelocityGains):
            raise InvalidInputError(f"gains must be a VelocityGains, got {gains!r}")
        self.robot = robot
        self.gains = gains
        self._kv = list(gain_vector(gains.kv, self.nv, "kv"))
        self._ki = list(gain_vector(gains.ki, self.nv, "ki"))
        self._model = robot.model
        self._data = robot.model.createData()
        self._aa = np.zeros(self.nv)
        self._ma = val.element_view(self._aa)  # fast element writes
        self._joint_params: list[tuple[Any, ...]] = []

    @classmethod
    def paper(cls, robot: RobotModel) -> InverseDynamicsVelocityController:
        """The paper's controller: Kv = 60, Ki = 900."""
        return cls(robot, PAPER_VELOCITY_GAINS)

    def reset(self, t0: float, q0: Any, v0: Any, period: float) -> None:
        super().reset(t0, q0, v0, period)
        n = self.nv
        # per joint: Kv, Ki, q0 and the offsets of q̇_d, q̈_d, ψ_d in the reference row
        self._joint_params = [
            (self._kv[j], self._ki[j], float(self.q0[j]), j, n + j, 2 * n + j) for j in range(n)
        ]
        self._last = None
        # :meth:`_kernel` with its joint loop written out (same operations, same order)
        self._fast = _rnea_kernel(
            self,
            InverseDynamicsVelocityController,
            [
                "aa[{j}] = ref[{ja}] + {kv} * (ref[{jv}] - v[{j}])"
                " + {ki} * (ref[{jp}] - q[{j}] + q0_{j})"
            ],
            [
                {"kv": kv, "ki": ki, "jv": jv, "ja": ja, "jp": jp}
                for kv, ki, _, jv, ja, jp in self._joint_params
            ],
            "(q, v, ref, tau)",
        )

    def _kernel(
        self,
        t: float,
        q: list[float],
        v: list[float],
        qa: np.ndarray,
        va: np.ndarray,
        ref: list[float],
    ) -> list[float]:
        # v = q̈_d + Kv (q̇_d − q̇) + Ki (ψ_d − (q − q0)); ref = [q̇_d, q̈_d, ψ_d]
        aa = self._ma
        j = 0
        for kv, ki, q0, jv, ja, jp in self._joint_params:
            aa[j] = ref[ja] + kv * (ref[jv] - v[j]) + ki * (ref[jp] - q[j] + q0)
            j += 1
        tau: list[float] = pin.rnea(self._model, self._data, qa, va, self._aa).tolist()
        self._last = (q, v, ref, tau)
        return tau

    def _signals_from(self, snapshots: list[tuple[Any, ...]]) -> dict[str, np.ndarray]:
        """q̃̇ (``error``), ξ (``xi``), v of eq. 5 and τ, recomputed in numpy (eqs. 5, 6)."""
        q, v, vd, ad, psid, tau = _unpack(snapshots, self.nv)
        e = vd - v
        xi = psid - (q - self.q0)
        return {
            "error": e,
            "xi": xi,
            "v": ad + np.array(self._kv) * e + np.array(self._ki) * xi,
            "tau": tau,
        }

    def describe(self) -> dict[str, Any]:
        return {"type": "InverseDynamicsVelocityController", **self.gains.as_dict()}
