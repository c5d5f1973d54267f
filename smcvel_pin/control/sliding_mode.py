"""Inverse-dynamics velocity control with sliding-mode compensation (Sec. VI of the paper).

    τ = M(q)[v + u_sl] + C(q, q̇) q̇ + g(q)                   (30)
    s  = q̃̇ + C ξ                                            (35)
    s1 = ψ_r − ψ = ξ + C ∫ξ,  with q̇_r = q̇_d + C ξ            (38), (41)
    u_sl = −Ki s1 + Δu_sl                                     (46)
    Δu_sl = [α + β |q̃̇| + γ |ξ|] φ(s)                         (47), elementwise

with φ the switching function, by default the continuous sign of eq. (56),
φ(s) = s / (|s| + δ). Eq. (30) is one RNEA call on the nominal model at
(q, q̇, v + u_sl).

Three laws for u_sl, chosen by ``law``:

- ``"paper"`` (as printed): u_sl = −Ki s1 + Δu_sl. Since s1 = ξ + C∫ξ, the −Ki s1
  cancels the Ki ξ inside v and leaves −Ki C ∫ξ: with z = ∫ξ the linear part becomes
  z''' + Kv z'' − Ki C z = 0, which has a positive real root. Only the high gain of the
  switching term (≈ α/δ near s = 0) masks the instability; with a wide boundary layer
  (large δ) this law diverges.
- ``"reduced"``: u_sl = Δu_sl alone, i.e. eq. (7) plus the robust term: its linear
  part is Hurwitz for any δ > 0 (in continuous time; sampled at h with δ = 0.001 it
  chatters as the printed law does).

- ``"theorem"``: u_sl = C q̃̇ + (Kv C − Ki) ξ + Δu_sl, the law whose surface obeys the
  ṡ = −Kv s − Δu_sl + f that the proof of Theorem 1 uses (not in the paper).

Why the print has −Ki s1: to cancel the −Ki s1 of eq. (44), which rests on eq. (43)'s
"q_r satisfies eq. 7". It does not: on the exact model ṡ = (C − Kv) q̃̇ − Ki ξ − u_sl, so
neither reading of eq. (46) gives the proof's ṡ; ``"theorem"`` does. README, *Where the
printed law comes from*.

Eq. (47) prints β|q̇|, while the proof (eqs. 33, 49-51) bounds the uncertainty with the
velocity error; ``beta_on="error"`` (default) uses β|q̃̇|, ``beta_on="velocity"`` the print.

The integral ∫ξ of s1 is advanced by the trapezoid rule at the control period.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields, replace
from typing import Any, NamedTuple

from .. import _validation as val
from ..exceptions import InvalidInputError, UnknownKeywordError
from ..model.robot import RobotModel
from .base import Array, Floats, check_gain, gain_vector, plain
from .inverse_dynamics import PAPER_VELOCITY_GAINS, ModelBasedController, VelocityGains
from .switching import SWITCHING_FUNCTIONS, switching_function

Gain = float | Sequence[float]

#: Laws for u_sl: eq. (46) as printed, without its −Ki s1, and the one Theorem 1 covers.
LAWS = ("paper", "reduced", "theorem")
#: What β multiplies in eq. (47).
BETA_ON = ("error", "velocity")


@val.known_keywords
@dataclass(frozen=True)
class SlidingModeGains:
    """Settings of the compensation, eqs. (35), (46), (47) and (56). Gains take one value
    for all joints, or one per joint.

    Attributes:
        c: sliding-surface slope C in [1/s], > 0.
        alpha: constant switching gain α in [rad/s²], >= 0.
        beta: gain on |q̃̇| in [1/s], >= 0.
        gamma: gain on |ξ| in [1/s²], >= 0.
        delta: boundary-layer width δ of φ in [rad/s], > 0 (unused by ``"sign"``).
        switching: φ, one of "eq56" (default), "sat", "tanh", "sign".
        law: "paper" (eq. 46 as printed, default), "reduced" (u_sl = Δu_sl) or "theorem"
            (u_sl = C q̃̇ + (Kv C − Ki) ξ + Δu_sl).
        beta_on: "error" (β|q̃̇|, default) or "velocity" (β|q̇| as printed in eq. 47).
    """

    c: Gain = 60.0
    alpha: Gain = 750.0
    beta: Gain = 1650.0
    gamma: Gain = 7.5
    delta: Gain = 1e-3
    switching: str = "eq56"
    law: str = "paper"
    beta_on: str = "error"

    def __post_init__(self) -> None:
        for name in ("alpha", "beta", "gamma"):
            object.__setattr__(self, name, check_gain(getattr(self, name), name))
        for name in ("c", "delta"):
            object.__setattr__(self, name, check_gain(getattr(self, name), name, strict=True))
        val.choice(self.switching, "switching function", SWITCHING_FUNCTIONS)
        val.choice(self.law, "law", LAWS)
        val.choice(self.beta_on, "beta_on", BETA_ON)

    def as_dict(self) -> dict[str, Any]:
        return {k: plain(v) for k, v in asdict(self).items()}


#: The paper's settings (Sec. VIII-A, 3 kg payload): C = 60, α = 750, β = 1650, γ = 7.5,
#: δ = 0.001 for every joint.
PAPER_SLIDING_MODE_GAINS = SlidingModeGains(c=60.0, alpha=750.0, beta=1650.0, gamma=7.5, delta=1e-3)


class SlidingModeJoint(NamedTuple):
    """A joint's constants of eqs. (30), (35), (46), (47), as
    :meth:`SlidingModeCompensatedController.reset` computes them (mirrored by
    ``cpp/controllers.hpp``). v + u_sl = q̈_d + kv_e q̃̇ + ki_e ξ − kz ζ + Δu_sl (ζ = ∫ξ)."""

    kv_e: float  # Kv + a_e [1/s]
    ki_e: float  # Ki + a_ξ − ks1 [1/s²] (the printed law's Ki ξ − Ki ξ cancels exactly)
    kz: float  # ks1·C [1/s³]
    c: float  # C [1/s], eq. 35
    alpha: float  # α [rad/s²], eq. 47
    beta: float  # β [1/s]
    gamma: float  # γ [1/s²]
    delta: float  # δ [rad/s], of φ
    q0: float  # q(0) [rad]
    jv: int  # where q̇_d, q̈_d, ψ_d of the joint are in the reference row
    ja: int
    jp: int
    kv: float  # Kv [1/s], for the signals (eq. 5)
    ki: float  # Ki [1/s²]
    ks1: float  # the law's gain on s1 [1/s²]: Ki as printed, else 0
    ae: float  # a_e [1/s]: C for the theorem's law, else 0
    ax: float  # a_ξ [1/s²]: Kv C − Ki for the theorem's law, else 0


@dataclass(frozen=True)
class SlidingModeSpec:
    """What :class:`SlidingModeCompensatedController` steps with, after ``reset``."""

    joints: tuple[SlidingModeJoint, ...]
    half_period: float  # Tc/2 [s], the trapezoid rule of ζ = ∫ξ
    beta_on_error: bool  # β|q̃̇| (True) or β|q̇| (False), eq. 47
    switching: str  # φ: "eq56", "sat", "sign" or "tanh"


def _replace(smc: SlidingModeGains, changes: dict[str, Any]) -> SlidingModeGains:
    """``dataclasses.replace`` with a typed error for a misspelt field."""
    known = [f.name for f in fields(SlidingModeGains)]
    unknown = sorted(set(changes) - set(known))
    if unknown:
        raise UnknownKeywordError(
            f"unknown sliding-mode setting(s) {', '.join(unknown)}; known: {', '.join(known)}"
        )
    return replace(smc, **changes)


@val.known_keywords
class SlidingModeCompensatedController(ModelBasedController):
    """Eq. (30): the inverse-dynamics velocity controller plus the sliding-mode term u_sl.

    Args:
        robot: the nominal model.
        gains: Kv, Ki of eq. (5) (default: the paper's).
        smc: C, α, β, γ, δ, φ, the law and what β multiplies (default: the paper's).

    Signals: ``xi`` ξ, ``zeta`` ∫ξ, ``s`` (eq. 35), ``s1`` (eq. 41), ``v`` (eq. 5),
    ``du_sl`` Δu_sl (eq. 47), ``u_sl`` (eq. 46), ``a`` = v + u_sl, ``tau`` (eq. 30).
    """

    def __init__(
        self,
        robot: RobotModel,
        gains: VelocityGains = PAPER_VELOCITY_GAINS,
        smc: SlidingModeGains = PAPER_SLIDING_MODE_GAINS,
    ) -> None:
        super().__init__(robot)
        if not isinstance(gains, VelocityGains):
            raise InvalidInputError(f"gains must be a VelocityGains, got {gains!r}")
        if not isinstance(smc, SlidingModeGains):
            raise InvalidInputError(f"smc must be a SlidingModeGains, got {smc!r}")
        self._phi = switching_function(smc.switching)
        self.gains, self.smc = gains, smc
        n = self.nv
        self._kv, self._ki = gain_vector(gains.kv, n, "kv"), gain_vector(gains.ki, n, "ki")
        names = ("c", "alpha", "beta", "gamma", "delta")
        self._c, self._alpha, self._beta, self._gamma, self._delta = (
            gain_vector(getattr(smc, k), n, k) for k in names
        )
        # u_sl = a_e q̃̇ + a_ξ ξ − ks1 s1 + Δu_sl: (0, 0, Ki) as printed, (0, 0, 0) reduced,
        # (C, Kv C − Ki, 0) for the theorem's law
        self._ks1 = list(self._ki) if smc.law == "paper" else [0.0] * n
        theorem = smc.law == "theorem"
        self._ae = list(self._c) if theorem else [0.0] * n
        self._ax = [kv * c - ki for kv, c, ki in zip(self._kv, self._c, self._ki, strict=True)]
        self._ax = self._ax if theorem else [0.0] * n
        self._zeta = [0.0] * n
        self._xi_prev = [0.0] * n

    @classmethod
    @val.known_keywords
    def paper(cls, robot: RobotModel, **smc: Any) -> SlidingModeCompensatedController:
        """The paper's controller and gains; keyword overrides of the fields of
        :class:`SlidingModeGains` allowed (``delta=0.01, law="reduced"``...)."""
        return cls(robot, PAPER_VELOCITY_GAINS, _replace(PAPER_SLIDING_MODE_GAINS, smc))

    def reset(self, t0: float, q0: Any, v0: Any, period: float) -> None:
        super().reset(t0, q0, v0, period)
        assert self.period is not None
        n = self.nv
        # v + u_sl = q̈_d + Kv q̃̇ + Ki ξ + a_e q̃̇ + a_ξ ξ − ks1 (ξ + C ζ) + Δu_sl
        #          = q̈_d + (Kv + a_e) q̃̇ + (Ki + a_ξ − ks1) ξ − ks1 C ζ + Δu_sl  (ζ = ∫ξ)
        kv, ki, c, ks1, ae, ax = self._kv, self._ki, self._c, self._ks1, self._ae, self._ax
        joints = tuple(
            SlidingModeJoint(
                kv[j] + ae[j],
                ki[j] + ax[j] - ks1[j],
                ks1[j] * c[j],
                c[j],
                self._alpha[j],
                self._beta[j],
                self._gamma[j],
                self._delta[j],
                float(self.q0[j]),
                j,
                n + j,
                2 * n + j,
                kv[j],
                ki[j],
                ks1[j],
                ae[j],
                ax[j],
            )
            for j in range(n)
        )
        self.constants = SlidingModeSpec(
            joints, 0.5 * self.period, self.smc.beta_on == "error", self.smc.switching
        )
        self._zeta[:] = [0.0] * n
        self._xi_prev[:] = [0.0] * n
        self._signals = {}

    def step(self, t: float, q: Floats, v: Floats, qa: Array, va: Array, ref: Floats) -> Floats:
        spec = self.constants
        zeta, xi_prev, hh, phi = self._zeta, self._xi_prev, spec.half_period, self._phi
        on_error = spec.beta_on_error
        acc, parts = [], []
        for j, (kv, kx, kz, c, alpha, beta, gamma, delta, q0, jv, ja, jp, *_) in enumerate(
            spec.joints
        ):
            e = ref[jv] - v[j]  # q̃̇
            xi = ref[jp] - q[j] + q0  # ξ = ψ_d − ψ, with ψ = q − q(0)
            z = zeta[j] + hh * (xi + xi_prev[j])  # ζ = ∫ξ by the trapezoid rule
            zeta[j] = z
            xi_prev[j] = xi
            s = e + c * xi  # eq. 35
            du = (alpha + beta * abs(e if on_error else v[j]) + gamma * abs(xi)) * phi(s, delta)
            acc.append(ref[ja] + kv * e + kx * xi - kz * z + du)  # v + u_sl, eqs. 5, 46, 47
            parts.append((e, xi, z, s, du))
        tau = self.torque_for(qa, va, acc)  # eq. 30
        if self.record:
            self._record(ref, parts, acc, tau)
        return tau

    def _record(
        self, ref: Floats, parts: Sequence[tuple[float, ...]], acc: Floats, tau: Floats
    ) -> None:
        """The signals of the step (eqs. 5, 41, 46) from its intermediate values."""
        e, xi, zeta, s, du = (list(x) for x in zip(*parts, strict=True))
        joints = self.constants.joints
        s1 = [x + p.c * z for x, p, z in zip(xi, joints, zeta, strict=True)]
        u_sl = [
            d - p.ks1 * y + (p.ae * x + p.ax * z)
            for d, p, y, x, z in zip(du, joints, s1, e, xi, strict=True)
        ]
        v = [ref[p.ja] + p.kv * x + p.ki * z for p, x, z in zip(joints, e, xi, strict=True)]
        self._signals = {
            "xi": xi,
            "zeta": zeta,
            "s": s,
            "s1": s1,
            "v": v,
            "du_sl": du,
            "u_sl": u_sl,
            "a": acc,
            "tau": tau,
        }

    def describe(self) -> dict[str, Any]:
        return {
            "type": "SlidingModeCompensatedController",
            **self.gains.as_dict(),
            **self.smc.as_dict(),
        }


__all__ = [
    "BETA_ON",
    "LAWS",
    "PAPER_SLIDING_MODE_GAINS",
    "SlidingModeCompensatedController",
    "SlidingModeGains",
    "SlidingModeJoint",
    "SlidingModeSpec",
]
