"""Inverse-dynamics velocity control with sliding-mode compensation (Sec. VI of the paper).

    τ = M(q)[v + u_sl] + C(q, q̇) q̇ + g(q)                   (30)
    s  = q̃̇ + C ξ                                            (35)
    s1 = ψ_r − ψ = ξ + C ∫ξ,  with q̇_r = q̇_d + C ξ            (38), (41)
    u_sl = −Ki s1 + Δu_sl                                     (46)
    Δu_sl = [α + β |q̃̇| + γ |ξ|] φ(s)                         (47), elementwise

with φ the switching function, by default the continuous sign of eq. (56),
φ(s) = s / (|s| + δ). Eq. (30) is one RNEA call on the nominal model at
(q, q̇, v + u_sl).

Two readings of eq. (46), chosen by ``law``:

- ``"paper"`` (as printed): u_sl = −Ki s1 + Δu_sl. Since s1 = ξ + C∫ξ, the −Ki s1
  cancels the Ki ξ inside v and leaves −Ki C ∫ξ: with z = ∫ξ the linear part becomes
  z''' + Kv z'' − Ki C z = 0, which has a positive real root. Only the high gain of the
  switching term (≈ α/δ near s = 0) masks the instability; with a wide boundary layer
  (large δ) this law diverges.
- ``"reduced"``: u_sl = Δu_sl alone, i.e. eq. (7) plus the robust term; stable for
  any δ > 0.

Eq. (47) prints β|q̇|, while the proof (eqs. 33, 49-51) bounds the uncertainty with the
velocity error; ``beta_on="error"`` (default) uses β|q̃̇|, ``beta_on="velocity"`` the print.

The integral ∫ξ of s1 is advanced by the trapezoid rule at the control period.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from .. import _validation as val
from ..exceptions import InvalidInputError
from ..robot import RobotModel
from .base import KernelController, check_gain, gain_vector
from .inverse_dynamics import (
    PAPER_VELOCITY_GAINS,
    VelocityGains,
    _plain,
    _rnea_kernel,
    _unpack,
)
from .switching import SWITCHING_FUNCTIONS, _eq56_scalar, switching_function

Gain = float | Sequence[float]

#: Readings of eq. (46).
LAWS = ("paper", "reduced")
#: What β multiplies in eq. (47).
BETA_ON = ("error", "velocity")


@dataclass(frozen=True)
class SlidingModeGains:
    """Gains of eqs. (35), (47) and (56): one value for all joints, or one per joint.

    Attributes:
        c: sliding-surface slope C in [1/s], > 0.
        alpha: constant switching gain α in [rad/s²], >= 0.
        beta: gain on |q̃̇| in [1/s], >= 0.
        gamma: gain on |ξ| in [1/s²], >= 0.
        delta: boundary-layer width δ of φ in [rad/s], > 0 (unused by ``"sign"``).
    """

    c: Gain = 60.0
    alpha: Gain = 750.0
    beta: Gain = 1650.0
    gamma: Gain = 7.5
    delta: Gain = 1e-3

    def __post_init__(self) -> None:
        for name in ("alpha", "beta", "gamma"):
            object.__setattr__(self, name, check_gain(getattr(self, name), name))
        for name in ("c", "delta"):
            object.__setattr__(self, name, check_gain(getattr(self, name), name, strict=True))

    def as_dict(self) -> dict[str, Any]:
        return {k: _plain(getattr(self, k)) for k in ("c", "alpha", "beta", "gamma", "delta")}


#: The paper's settings (Sec. VIII-A, 3 kg payload): C = 60, α = 750, β = 1650, γ = 7.5,
#: δ = 0.001 for every joint.
PAPER_SLIDING_MODE_GAINS = SlidingModeGains(c=60.0, alpha=750.0, beta=1650.0, gamma=7.5, delta=1e-3)


class SlidingModeCompensatedController(KernelController):
    """Eq. (30): the inverse-dynamics velocity controller plus the sliding-mode term u_sl.

    Args:
        robot: the nominal model.
        gains: Kv, Ki of eq. (5) (default: the paper's).
        smc: C, α, β, γ, δ (default: the paper's).
        switching: φ, one of "eq56" (default), "sat", "tanh", "sign".
        law: "paper" (eq. 46 as printed, default) or "reduced" (u_sl = Δu_sl).
        beta_on: "error" (β|q̃̇|, default) or "velocity" (β|q̇| as printed in eq. 47).

    Signals: ``error`` q̃̇, ``xi`` ξ, ``zeta`` ∫ξ, ``s``, ``s1``, ``v`` (eq. 5),
    ``du_sl`` Δu_sl, ``u_sl``, ``a`` = v + u_sl, ``tau``.
    """

    def __init__(
        self,
        robot: RobotModel,
        gains: VelocityGains = PAPER_VELOCITY_GAINS,
        smc: SlidingModeGains = PAPER_SLIDING_MODE_GAINS,
        *,
        switching: str = "eq56",
        law: str = "paper",
        beta_on: str = "error",
    ) -> None:
        super().__init__(robot.nv)
        if not isinstance(gains, VelocityGains):
            raise InvalidInputError(f"gains must be a VelocityGains, got {gains!r}")
        if not isinstance(smc, SlidingModeGains):
            raise InvalidInputError(f"smc must be a SlidingModeGains, got {smc!r}")
        self.law = val.choice(law, "law", LAWS)
        self.beta_on = val.choice(beta_on, "beta_on", BETA_ON)
        self.switching = switching_function(switching)
        self.robot, self.gains, self.smc = robot, gains, smc
        n = self.nv
        self._kv = list(gain_vector(gains.kv, n, "kv"))
        self._ki = list(gain_vector(gains.ki, n, "ki"))
        self._c = list(gain_vector(smc.c, n, "c", strict=True))
        self._alpha = list(gain_vector(smc.alpha, n, "alpha"))
        self._beta = list(gain_vector(smc.beta, n, "beta"))
        self._gamma = list(gain_vector(smc.gamma, n, "gamma"))
        self._delta = list(gain_vector(smc.delta, n, "delta", strict=True))
        # coefficient of s1 in u_sl: Ki for the printed law, 0 for the reduced one
        self._ks1 = list(self._ki) if self.law == "paper" else [0.0] * n
        self._on_error = self.beta_on == "error"
        self._joint_params: list[tuple[Any, ...]] = []  # set by reset()
        self._model = robot.model
        self._data = robot.model.createData()
        self._aa = np.zeros(n)
        self._ma = val.element_view(self._aa)  # fast element writes
        self._zeta = [0.0] * n
        self._xi_prev = [0.0] * n
        self._half_period = 0.0

    @classmethod
    def paper(
        cls, robot: RobotModel, *, switching: str = "eq56", law: str = "paper", **smc: Any
    ) -> SlidingModeCompensatedController:
        """The paper's controller and gains; keyword overrides of C, α, β, γ, δ allowed."""
        from dataclasses import replace

        return cls(
            robot,
            PAPER_VELOCITY_GAINS,
            replace(PAPER_SLIDING_MODE_GAINS, **smc),
            switching=switching,
            law=law,
        )

    def reset(self, t0: float, q0: Any, v0: Any, period: float) -> None:
        super().reset(t0, q0, v0, period)
        assert self.period is not None
        n = self.nv
        # per joint: Kv, Ki − ks1, ks1·C, C, α, β, γ, δ, q0, offsets of q̇_d, q̈_d, ψ_d in ref
        self._joint_params = [
            (
                self._kv[j],
                self._ki[j] - self._ks1[j],
                self._ks1[j] * self._c[j],
                self._c[j],
                self._alpha[j],
                self._beta[j],
                self._gamma[j],
                self._delta[j],
                float(self.q0[j]),
                j,
                n + j,
                2 * n + j,
            )
            for j in range(n)
        ]
        self._zeta = [0.0] * self.nv
        self._xi_prev = [0.0] * self.nv
        self._half_period = 0.5 * self.period
        self._last = None
        self._fast = self._straight_line_kernel()

    def _straight_line_kernel(self) -> Callable[..., list[float]] | None:
        """:meth:`_kernel` with its joint loop written out (same operations, same order)."""
        eq56 = self.switching.scalar is _eq56_scalar
        per_joint = [
            "e = ref[{jv}] - v[{j}]",
            "xi = ref[{jp}] - q[{j}] + q0_{j}",
            "z = zeta[{j}] + hh * (xi + xi_prev[{j}])",
            "zeta[{j}] = z",
            "xi_prev[{j}] = xi",
            "s = e + {c} * xi",
            "sw = s / (abs(s) + {delta})" if eq56 else "sw = phi(s, {delta})",
            "aa[{j}] = ref[{ja}] + {kv} * e + {kx} * xi - {kz} * z"
            " + ({alpha} + {beta} * abs(" + ("e" if self._on_error else "v[{j}]") + ")"
            " + {gamma} * abs(xi)) * sw",
        ]
        keys = ("kv", "kx", "kz", "c", "alpha", "beta", "gamma", "delta")
        joints = [
            {**dict(zip(keys, p[:8], strict=True)), "jv": p[9], "ja": p[10], "jp": p[11]}
            for p in self._joint_params
        ]
        bound = {
            "zeta": self._zeta,
            "xi_prev": self._xi_prev,
            "hh": self._half_period,
            "phi": self.switching.scalar,
        }
        return _rnea_kernel(
            self,
            SlidingModeCompensatedController,
            per_joint,
            joints,
            "(q, v, ref, tau, zeta)",
            bound,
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
        # v + u_sl = q̈_d + Kv e + Ki ξ + Δu_sl − ks1 (ξ + C ζ) = q̈_d + Kv e + kx ξ − kz ζ + Δu_sl
        zeta, xi_prev, hh, aa = self._zeta, self._xi_prev, self._half_period, self._ma
        phi = self.switching.scalar
        eq56 = phi is _eq56_scalar
        on_error = self._on_error
        j = 0
        for kv, kx, kz, c, alpha, beta, gamma, delta, q0, jv, ja, jp in self._joint_params:
            e = ref[jv] - v[j]
            xi = ref[jp] - q[j] + q0
            z = zeta[j] + hh * (xi + xi_prev[j])
            zeta[j] = z
            xi_prev[j] = xi
            s = e + c * xi
            sw = s / (abs(s) + delta) if eq56 else phi(s, delta)
            gain = alpha + beta * abs(e if on_error else v[j]) + gamma * abs(xi)
            aa[j] = ref[ja] + kv * e + kx * xi - kz * z + gain * sw
            j += 1
        tau: list[float] = pin.rnea(self._model, self._data, qa, va, self._aa).tolist()
        self._last = (q, v, ref, tau, zeta)
        return tau

    def _snapshot(self) -> tuple[Any, ...] | None:
        last = self._last
        if last is None:
            return None
        return (last[0][:], last[1][:], last[2], last[3], last[4][:])  # q, v, ζ change in place

    def _signals_from(self, snapshots: list[tuple[Any, ...]]) -> dict[str, np.ndarray]:
        """Signals recomputed in numpy from the steps' inputs (eqs. 5, 35, 41, 46, 47)."""
        q, v, vd, ad, psid, tau, zeta = _unpack(snapshots, self.nv)
        kv, ki, c = np.array(self._kv), np.array(self._ki), np.array(self._c)
        e = vd - v
        xi = psid - (q - self.q0)
        s = e + c * xi
        s1 = xi + c * zeta
        gain = (
            np.array(self._alpha)
            + np.array(self._beta) * np.abs(e if self.beta_on == "error" else v)
            + np.array(self._gamma) * np.abs(xi)
        )
        du = gain * self.switching.array(s, np.array(self._delta))
        u_sl = du - np.array(self._ks1) * s1
        v_cmd = ad + kv * e + ki * xi
        return {
            "error": e,
            "xi": xi,
            "zeta": zeta,
            "s": s,
            "s1": s1,
            "v": v_cmd,
            "du_sl": du,
            "u_sl": u_sl,
            "a": v_cmd + u_sl,
            "tau": tau,
        }

    def describe(self) -> dict[str, Any]:
        return {
            "type": "SlidingModeCompensatedController",
            **self.gains.as_dict(),
            **self.smc.as_dict(),
            "switching": self.switching.name,
            "law": self.law,
            "beta_on": self.beta_on,
        }


class GainCondition(NamedTuple):
    """Result of :func:`check_gain_conditions`.

    Attributes:
        alpha_ok: α > α1 (eq. 34 / 51), for every joint.
        Q: the 2×2 matrix of eq. (52).
        eigenvalues: eigenvalues of Q, ascending.
        q_positive_definite: both eigenvalues > 0.
        ok: alpha_ok and q_positive_definite.
    """

    alpha_ok: bool
    Q: np.ndarray
    eigenvalues: np.ndarray
    q_positive_definite: bool
    ok: bool


def check_gain_conditions(
    alpha1: float,
    beta1: float,
    gamma1: float,
    p: float,
    c: Gain,
    alpha: Gain,
    beta: float,
    gamma: float,
) -> GainCondition:
    """The stability conditions of Theorem 1 (eqs. 34, 51, 52), as printed.

    Given the uncertainty bounds α1, β1, γ1 of eq. (33), the Lyapunov weight p > 0
    (P = pI in eq. 48), the surface slopes C and the gains α, β, γ, report whether
    α > α1 and whether

        Q = [[β − β1,  −b/2], [−b/2,  p λmax(C)]],
        b = λmax(C) β1 − λmax(C) β + γ1 − γ + p,

    is positive definite. (The printed bound uses λmax(C) in the (2, 2) entry; a strict
    bound of −p ξᵀCξ would use λmin(C). They agree for the paper's C = 60 I.)
    """
    a1 = val.scalar(alpha1, "alpha1", minimum=0.0)
    b1 = val.scalar(beta1, "beta1", minimum=0.0)
    g1 = val.scalar(gamma1, "gamma1", minimum=0.0)
    pp = val.scalar(p, "p", minimum=0.0, strict=True)
    cs = check_gain(c, "c", strict=True)
    lam = max(cs) if isinstance(cs, tuple) else cs
    al = check_gain(alpha, "alpha")
    be = val.scalar(beta, "beta", minimum=0.0)
    ga = val.scalar(gamma, "gamma", minimum=0.0)
    alpha_ok = (min(al) if isinstance(al, tuple) else al) > a1
    b = lam * b1 - lam * be + g1 - ga + pp
    Q = np.array([[be - b1, -0.5 * b], [-0.5 * b, pp * lam]])
    eig = np.linalg.eigvalsh(Q)
    pd = bool(eig[0] > 0.0)
    return GainCondition(bool(alpha_ok), Q, eig, pd, bool(alpha_ok and pd))


__all__ = [
    "BETA_ON",
    "LAWS",
    "PAPER_SLIDING_MODE_GAINS",
    "SWITCHING_FUNCTIONS",
    "GainCondition",
    "SlidingModeCompensatedController",
    "SlidingModeGains",
    "check_gain_conditions",
]
