"""Super-twisting compensation: a second-order sliding mode in place of the paper's u_sl.

Levant, "Sliding order and sliding accuracy in sliding mode control", Int. J. Control
58(6), 1993 (the algorithm and its gain rule); Moreno & Osorio, "A Lyapunov approach to
second-order sliding mode controllers and observers", IEEE CDC 2008 (the Lyapunov proof).
The inverse-dynamics velocity law of eqs. (4)-(6) plus, per joint,

    s    = q̃̇ + C ξ                                      eq. (35) [rad/s]
    u_st = k1 |s|^(1/2) sign(s) + w,    ẇ = k2 sign(s)    [rad/s²]
    τ    = M̂(q) [v + u_st] + Ĉ(q, q̇) q̇ + ĝ(q) = RNEA_nominal(q, q̇, v + u_st)    eq. (30)

with v = q̈_d + Kv q̃̇ + Ki ξ (eq. 5). u_st replaces the whole u_sl of eq. (46): there is no −Ki s1
term (the printed law's unstable mode: the docs' "The paper read closely"). Signs follow the
paper's: s > 0 means the joint is too slow and u_st pushes it forward. The command is continuous in
time (|s|^(1/2) sign(s) is continuous, w is an integral): the discontinuity of sign(s) sits under an
integrator, which is the point of a second-order sliding mode, no boundary layer needed.

With the exact model, ṡ = −u_st + ρ where ρ = (C − Kv) q̃̇ − Ki ξ + (model error); if
|ρ̇| <= L, s = ṡ = 0 is reached in finite time for Levant's gains k1 = 1.5 √L,
k2 = 1.1 L (:meth:`SuperTwistingGains.levant`).

Tuning rule: the paper's C = 60 1/s, Kv, Ki unchanged (same error bandwidth as inverse
dynamics), and L = the paper's α = 750, the same number the paper's switching gain stands
for. (Levant's L bounds the *derivative* of the perturbation, in [rad/s³]; the paper's α
bounds the perturbation itself, in [rad/s²]. No separate bound is known for this
set-up, so the same number is used. On the paper's set-up the reaching phase then lasts
about 0.2 s and dominates L2_T; L = 1e4 shortens it, at 10x the chattering.)

State between steps: w per joint [rad/s²], 0 at reset. Per step, in order, per joint:
e = q̇_d − q̇, ξ = ψ_d − q + q0, s = e + C ξ, σ = sign(s) (sign(0) = 0),
u_st = k1 √|s| σ + w, a = q̈_d + Kv e + Ki ξ + u_st, then w ← w + Tc k2 σ (forward Euler
over the control period Tc: the command at t_k uses w(t_k)); then one RNEA at (q, q̇, a).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any, NamedTuple

from .. import _validation as val
from ..exceptions import InvalidInputError
from ..model.robot import RobotModel
from .base import Array, Floats, check_gain, gain_vector, plain
from .inverse_dynamics import PAPER_VELOCITY_GAINS, ModelBasedController, VelocityGains

Gain = float | Sequence[float]


@val.known_keywords
@dataclass(frozen=True)
class SuperTwistingGains:
    """Settings of the super-twisting term: one value for all joints, or one per joint.

    Attributes:
        c: sliding-surface slope C in [1/s], > 0 (eq. 35).
        k1: gain on |s|^(1/2) sign(s) in [rad^(1/2)/s^(3/2)], >= 0.
        k2: rate of the integral term w in [rad/s³], >= 0.
    """

    c: Gain = 60.0
    k1: Gain = 1.5 * math.sqrt(750.0)
    k2: Gain = 1.1 * 750.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "c", check_gain(self.c, "c", strict=True))
        object.__setattr__(self, "k1", check_gain(self.k1, "k1"))
        object.__setattr__(self, "k2", check_gain(self.k2, "k2"))

    @classmethod
    @val.known_keywords
    def levant(cls, bound: float = 750.0, c: Gain = 60.0) -> SuperTwistingGains:
        """Levant's rule k1 = 1.5 √L, k2 = 1.1 L for the bound L = ``bound`` (> 0)."""
        L = val.scalar(bound, "bound", minimum=0.0, strict=True)
        return cls(c=c, k1=1.5 * math.sqrt(L), k2=1.1 * L)

    def as_dict(self) -> dict[str, Any]:
        return {k: plain(v) for k, v in asdict(self).items()}


class SuperTwistingJoint(NamedTuple):
    """A joint's constants of the super-twisting law, as :meth:`SuperTwistingController.reset`
    computes them (mirrored by ``cpp/controllers.hpp``)."""

    kv: float  # Kv [1/s]
    ki: float  # Ki [1/s²]
    c: float  # C [1/s]
    k1: float  # k1 [rad^½/s^(3/2)]
    dk2: float  # Tc·k2 [rad/s²], the step of w over a control period
    q0: float  # q(0) [rad]
    jv: int  # where q̇_d, q̈_d, ψ_d of the joint are in the reference row
    ja: int
    jp: int


@dataclass(frozen=True)
class SuperTwistingSpec:
    """What :class:`SuperTwistingController` steps with, after ``reset``."""

    joints: tuple[SuperTwistingJoint, ...]


@val.known_keywords
class SuperTwistingController(ModelBasedController):
    """Eq. (30) with u_sl replaced by the super-twisting u_st (see the module docstring).

    Args:
        robot: the nominal model.
        gains: Kv, Ki of eq. (5) (default: the paper's).
        st: C, k1, k2 (default: Levant's rule for L = 750, C = 60).

    Signals: ``xi`` ξ, ``s``, ``v`` (eq. 5), ``w`` (the value used in the step),
    ``u_st``, ``a`` = v + u_st, ``tau``.
    """

    def __init__(
        self,
        robot: RobotModel,
        gains: VelocityGains = PAPER_VELOCITY_GAINS,
        st: SuperTwistingGains | None = None,
    ) -> None:
        super().__init__(robot)
        st = st if st is not None else SuperTwistingGains()
        if not isinstance(gains, VelocityGains):
            raise InvalidInputError(f"gains must be a VelocityGains, got {gains!r}")
        if not isinstance(st, SuperTwistingGains):
            raise InvalidInputError(f"st must be a SuperTwistingGains, got {st!r}")
        self.gains, self.st = gains, st
        n = self.nv
        self._kv, self._ki = gain_vector(gains.kv, n, "kv"), gain_vector(gains.ki, n, "ki")
        self._c, self._k1, self._k2 = (gain_vector(getattr(st, k), n, k) for k in ("c", "k1", "k2"))
        self._w = [0.0] * n

    def reset(self, t0: float, q0: Any, v0: Any, period: float) -> None:
        super().reset(t0, q0, v0, period)
        assert self.period is not None
        n = self.nv
        self.constants = SuperTwistingSpec(
            tuple(
                SuperTwistingJoint(
                    self._kv[j],
                    self._ki[j],
                    self._c[j],
                    self._k1[j],
                    self.period * self._k2[j],
                    float(self.q0[j]),
                    j,
                    n + j,
                    2 * n + j,
                )
                for j in range(n)
            )
        )
        self._w[:] = [0.0] * n
        self._signals = {}

    def step(self, t: float, q: Floats, v: Floats, qa: Array, va: Array, ref: Floats) -> Floats:
        w_state = self._w
        acc, parts = [], []
        for j, (kv, ki, c, k1, dk2, q0, jv, ja, jp) in enumerate(self.constants.joints):
            e = ref[jv] - v[j]  # q̃̇
            xi = ref[jp] - q[j] + q0  # ξ = ψ_d − ψ, with ψ = q − q(0)
            s = e + c * xi  # eq. 35
            sg = 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
            w = w_state[j]
            u = k1 * math.sqrt(abs(s)) * sg + w
            w_state[j] = w + dk2 * sg  # ẇ = k2 sign(s), forward Euler over Tc
            vj = ref[ja] + kv * e + ki * xi  # eq. 5
            acc.append(vj + u)
            parts.append((xi, s, vj, w, u))
        tau = self.torque_for(qa, va, acc)  # eq. 30
        if self.record:
            xi_, s_, v_, w_, u_ = (list(p) for p in zip(*parts, strict=True))
            self._signals = {"xi": xi_, "s": s_, "v": v_, "w": w_, "u_st": u_, "a": acc, "tau": tau}
        return tau

    def describe(self) -> dict[str, Any]:
        return {"type": "SuperTwistingController", **self.gains.as_dict(), **self.st.as_dict()}


__all__ = [
    "SuperTwistingController",
    "SuperTwistingGains",
    "SuperTwistingJoint",
    "SuperTwistingSpec",
]
