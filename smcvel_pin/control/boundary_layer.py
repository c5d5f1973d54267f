"""Classical boundary-layer sliding-mode control on the velocity error (Slotine & Li).

Slotine & Li, "On the adaptive control of robot manipulators", Int. J. Robotics Research
6(3), 1987, and *Applied Nonlinear Control*, Prentice Hall, 1991, ch. 7 (sliding surfaces,
the boundary layer, the bandwidth limits) and ch. 9 (robot manipulators). With the paper's
signs (q̃̇ = q̇_d − q̇, ξ = ψ_d − ψ = ∫q̃̇), per joint:

    q̇_r = q̇_d + λ ξ,   q̈_r = q̈_d + λ q̃̇              reference velocity, acceleration
    s   = q̇_r − q̇ = q̃̇ + λ ξ                         sliding variable [rad/s]
    a   = q̈_r + κ s + k sat(s/Φ)                       [rad/s²]
    τ   = M̂(q) a + Ĉ(q, q̇) q̇ + ĝ(q) = RNEA_nominal(q, q̇, a)        [N·m]

with sat(x) = x clipped to [−1, 1]. This is Slotine & Li's τ = M̂ q̈_r + Ĉ q̇_r + ĝ + K_D s
+ K sat(s/Φ) (their s has the opposite sign) written as one RNEA call on the nominal model,
with two choices, stated:

- **Ĉ q̇ instead of Ĉ q̇_r.** One RNEA call at (q, q̇, a) gives Ĉ(q, q̇) q̇; Ĉ q̇_r would need
  C formed (or a second pass). The difference Ĉ s vanishes on the surface and is small
  next to the κ s term near it; their adaptive proof needs Ĉ q̇_r (skew-symmetry), the
  robust law with a boundary layer does not. M and C are never formed (one RNEA call, as
  for eqs. 4 and 30).
- **Gains scaled by M̂(q), not constant diagonal matrices.** K_D = M̂(q) κ and
  K = M̂(q) k, so κ [1/s] and k [rad/s²] are in acceleration units, k the same kind of
  bound as the paper's α. A constant diagonal K_D, K scaled by diag M̂(0) was tried on the
  paper's arm: its M is strongly coupled (eigenvalues 0.04 to 11.7 kg·m² at q = 0,
  diagonal 9, 8/3, 1/3), so diagonal torque gains make its light mode tens of times faster
  than intended, and thin layers chatter (over 0.5 s, Φ = 0.0075 rad/s: L2_T = 0.23 rad/s
  and 8e7 N·m/s against 0.0014 rad/s and 7e5 N·m/s in the form used here).

No feedforward beyond the nominal model: the law knows M̂, Ĉ, ĝ and the bound k only.

On the exact model, τ gives ṡ = −κ s − k sat(s/Φ): outside the layer (|s| > Φ) s reaches
it in finite time; inside, the loop is linear, ṡ = −(κ + k/Φ) s, ξ̇ = −λ ξ + s, i.e.
ξ̈ + (λ + κ') ξ̇ + λ κ' ξ = 0 with κ' = κ + k/Φ: the command equals the inverse-dynamics
one of eq. (4) with Kv = λ + κ', Ki = λ κ'.

Tuning rule (:meth:`BoundaryLayerGains.from_velocity_gains`): λ and κ are the two roots of
inverse dynamics' characteristic polynomial p² + Kv p + Ki (λ the smaller), so the linear
part alone has eq. (7)'s error dynamics (for Kv = 60, Ki = 900: λ = κ = ω = 30 rad/s);
k is the uncertainty bound in acceleration units (the paper's α = 750 rad/s²); Φ is
sized so that the in-layer bandwidth κ + k/Φ equals the largest bandwidth λ_A the
unmodelled dynamics allow, Φ = k / (λ_A − κ). Slotine & Li (1991, ch. 7) bound the
bandwidth of a boundary-layer design by 1/(3 T_A) for an unmodelled lag T_A and by a
fifth of the sampling rate; the comparison takes λ_A = min(R/(3L), 1/(5 Tc)) with the
motor's electrical time constant L/R (≈ 420 rad/s, Φ ≈ 1.92 rad/s for the default motor).

No state between steps (ψ = q − q(0), as in :mod:`.inverse_dynamics`). Per step, in
order, per joint: e = q̇_d − q̇, ξ = ψ_d − q + q0, s = e + λ ξ, x = s/Φ clipped to [−1, 1],
a = q̈_d + λ e + κ s + k x; then one RNEA at (q, q̇, a).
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
class BoundaryLayerGains:
    """Settings of the boundary-layer law: one value for all joints, or one per joint.

    Attributes:
        lam: surface slope λ in [1/s], > 0 (s = q̃̇ + λ ξ).
        kd: linear gain κ on s in [1/s], >= 0 (K_D = M̂(q) κ).
        k: switching gain in [rad/s²], >= 0 (K = M̂(q) k): the uncertainty bound.
        phi: boundary-layer width Φ in [rad/s], > 0.
    """

    lam: Gain = 30.0
    kd: Gain = 30.0
    k: Gain = 750.0
    phi: Gain = 1.92

    def __post_init__(self) -> None:
        for name, strict in (("lam", True), ("kd", False), ("k", False), ("phi", True)):
            object.__setattr__(self, name, check_gain(getattr(self, name), name, strict=strict))

    @classmethod
    @val.known_keywords
    def from_velocity_gains(
        cls,
        gains: VelocityGains = PAPER_VELOCITY_GAINS,
        bound: Gain = 750.0,
        layer_bandwidth: float = 420.0,
    ) -> BoundaryLayerGains:
        """The tuning rule of the module docstring.

        Args:
            gains: Kv [1/s], Ki [1/s²] of inverse dynamics; p² + Kv p + Ki must have real
                roots (Kv² >= 4 Ki), which become λ (the smaller) and κ.
            bound: the uncertainty bound k in [rad/s²] (the paper's α).
            layer_bandwidth: the in-layer bandwidth λ_A = κ + k/Φ in [rad/s], > κ.
        """
        if not isinstance(gains, VelocityGains):
            raise InvalidInputError(f"gains must be a VelocityGains, got {gains!r}")
        wa = val.scalar(layer_bandwidth, "layer_bandwidth", minimum=0.0, strict=True, unit="rad/s")
        kb = check_gain(bound, "bound")
        per_joint = [isinstance(x, tuple) for x in (gains.kv, gains.ki, kb)]
        n = max([len(x) for x in (gains.kv, gains.ki, kb) if isinstance(x, tuple)], default=1)
        kv, ki = gain_vector(gains.kv, n, "kv"), gain_vector(gains.ki, n, "ki")
        ks = gain_vector(kb, n, "bound")
        lam, kd, phi = [], [], []
        for j in range(n):
            disc = kv[j] * kv[j] - 4.0 * ki[j]
            if disc < 0.0:
                raise InvalidInputError(
                    f"kv = {kv[j]:g}, ki = {ki[j]:g} (joint {j}) are not allowed: the boundary-"
                    "layer rule needs real roots of p^2 + kv p + ki, i.e. kv^2 >= 4 ki"
                )
            root = math.sqrt(disc)
            slow, fast = 0.5 * (kv[j] - root), 0.5 * (kv[j] + root)
            if slow <= 0.0:
                raise InvalidInputError(
                    f"ki = {ki[j]:g} (joint {j}) is not allowed: the surface slope λ would be "
                    "0; it must be > 0"
                )
            if wa <= fast:
                raise InvalidInputError(
                    f"layer_bandwidth = {wa:g} rad/s is not allowed: it must be > κ = {fast:g} "
                    "rad/s"
                )
            lam.append(slow)
            kd.append(fast)
            phi.append(ks[j] / (wa - fast) if ks[j] > 0.0 else 1.0)
        if not any(per_joint):
            return cls(lam=lam[0], kd=kd[0], k=ks[0], phi=phi[0])
        return cls(lam=tuple(lam), kd=tuple(kd), k=tuple(ks), phi=tuple(phi))

    def as_dict(self) -> dict[str, Any]:
        return {k: plain(v) for k, v in asdict(self).items()}


class BoundaryLayerJoint(NamedTuple):
    """A joint's constants of the boundary-layer law, as
    :meth:`BoundaryLayerSlidingModeController.reset` computes them (mirrored by
    ``cpp/controllers.hpp``)."""

    lam: float  # λ [1/s]
    kd: float  # κ [1/s]
    k: float  # k [rad/s²]
    inv_phi: float  # 1/Φ [s/rad]
    q0: float  # q(0) [rad]
    jv: int  # where q̇_d, q̈_d, ψ_d of the joint are in the reference row
    ja: int
    jp: int


@dataclass(frozen=True)
class BoundaryLayerSpec:
    """What :class:`BoundaryLayerSlidingModeController` steps with, after ``reset``."""

    joints: tuple[BoundaryLayerJoint, ...]


@val.known_keywords
class BoundaryLayerSlidingModeController(ModelBasedController):
    """τ = RNEA_nominal(q, q̇, q̈_d + λ q̃̇ + κ s + k sat(s/Φ)) (see the module docstring).

    Args:
        robot: the nominal model.
        gains: λ, κ, k, Φ (e.g. :meth:`BoundaryLayerGains.from_velocity_gains`).

    Signals: ``xi`` ξ, ``s``, ``sat`` sat(s/Φ), ``a``, ``tau``.
    """

    def __init__(self, robot: RobotModel, gains: BoundaryLayerGains | None = None) -> None:
        super().__init__(robot)
        gains = gains if gains is not None else BoundaryLayerGains()
        if not isinstance(gains, BoundaryLayerGains):
            raise InvalidInputError(f"gains must be a BoundaryLayerGains, got {gains!r}")
        self.gains = gains
        n = self.nv
        self._lam, self._kd, self._k, self._phi = (
            gain_vector(getattr(gains, k), n, k) for k in ("lam", "kd", "k", "phi")
        )

    def reset(self, t0: float, q0: Any, v0: Any, period: float) -> None:
        super().reset(t0, q0, v0, period)
        n = self.nv
        self.constants = BoundaryLayerSpec(
            tuple(
                BoundaryLayerJoint(
                    self._lam[j],
                    self._kd[j],
                    self._k[j],
                    1.0 / self._phi[j],
                    float(self.q0[j]),
                    j,
                    n + j,
                    2 * n + j,
                )
                for j in range(n)
            )
        )
        self._signals = {}

    def step(self, t: float, q: Floats, v: Floats, qa: Array, va: Array, ref: Floats) -> Floats:
        acc, parts = [], []
        for j, (lam, kd, k, inv_phi, q0, jv, ja, jp) in enumerate(self.constants.joints):
            e = ref[jv] - v[j]  # q̃̇
            xi = ref[jp] - q[j] + q0  # ξ = ψ_d − ψ, with ψ = q − q(0)
            s = e + lam * xi
            x = s * inv_phi
            x = 1.0 if x > 1.0 else (-1.0 if x < -1.0 else x)  # sat(s/Φ)
            acc.append(ref[ja] + lam * e + kd * s + k * x)
            parts.append((xi, s, x))
        tau = self.torque_for(qa, va, acc)
        if self.record:
            xi_, s_, x_ = (list(p) for p in zip(*parts, strict=True))
            self._signals = {"xi": xi_, "s": s_, "sat": x_, "a": acc, "tau": tau}
        return tau

    def describe(self) -> dict[str, Any]:
        return {"type": "BoundaryLayerSlidingModeController", **self.gains.as_dict()}


__all__ = [
    "BoundaryLayerGains",
    "BoundaryLayerJoint",
    "BoundaryLayerSlidingModeController",
    "BoundaryLayerSpec",
]
