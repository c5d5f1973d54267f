"""The linearised loop inside the boundary layer, sampled at the controller period.

Inside |s| < δ the switching function of eq. (56) is φ(s) ≈ s/δ (its steepest slope, at
s = 0: the worst case), so Δu_sl ≈ k s with k = (α + β|q̃̇| + γ|ξ|)/δ, and the commanded
acceleration of every joint is, with e = q̃̇, ξ = ∫e, ζ = ∫ξ (trapezoid rule, as the
controller computes it) and s = e + Cξ,

    a = q̈_d + (Kv + k) e + (Ki − k_s1 + k C) ξ − k_s1 C ζ                (5), (46), (47)

(k_s1 = Ki for the printed law, 0 for the reduced one). The plant answers with
q̈ = λ τ_a, where τ_a lags a through the motor's current, τ_a = a / (1 + p L/R), and λ is
an eigenvalue of G = M′⁻¹ κ M̂ (:mod:`smcvel_pin.design.modelling_error`): in G's
eigenvector coordinates the loop is one scalar loop per eigenvalue. The controller runs
every Tc with a zero-order hold and no computation delay (the simulator's loop), plus
``delay`` whole periods (sensing delay). Breaking the loop at the commanded acceleration,

    P(p) = λ / (p (1 + p L/R)) → [q̇, q]      (continuous; discretised: ``c2d``, zoh)
    K(z) = [Kv + k,  Ki − k_s1 + kC − k_s1 C I(z)],   I(z) = (Tc/2)(z + 1)/(z − 1)
    L(z) = K(z) P(z) z^(−delay)                       (negative feedback: a = −L a)

built with python-control (``ss``, ``c2d``, ``series``) and measured with
``control.stability_margins`` on its frequency response up to the Nyquist frequency (gain
margin as a ratio, phase margin in degrees) and the closed loop's poles. With the printed
law the closed loop always has a slow unstable pole near z = e^(Tc Ki/(k + Kv)) (the docs'
"The paper read closely"); with the reduced law it is stable when the margins are positive.

For Tc ≪ L/R the loop is, near its crossover, λ(Kv + k)/(p² L/R) behind the hold, and its
stability boundary is λ(Kv + k)·Tc ≈ 2, whatever L/R: the README's hand rule.
"""

from __future__ import annotations

import functools
import math
import warnings
from typing import Any, NamedTuple

import control
import numpy as np

from .. import _validation as val
from ..control.sliding_mode import LAWS
from ..exceptions import InvalidInputError


@val.known_keywords
class LoopGains(NamedTuple):
    """The loop's gains per unit of plant gain λ.

    Attributes:
        high: Kv + a_e + k, on the velocity error [1/s].
        low: Ki + a_ξ − k_s1 + k C, on ξ [1/s²].
        integral: k_s1 C, on ζ = ∫ξ [1/s³] (0 but for the printed law).
    (u_sl = a_e q̃̇ + a_ξ ξ − k_s1 s1 + Δu_sl: (0, 0, Ki) for "paper", all 0 for "reduced",
    (C, Kv C − Ki, 0) for "theorem".)
    """

    high: float
    low: float
    integral: float = 0.0

    @classmethod
    @val.known_keywords
    def of(cls, kv: float, ki: float, c: float, k: float, law: str = "reduced") -> LoopGains:
        """From Kv [1/s], Ki [1/s²], C [1/s], the layer's gain k [1/s²·s/rad... = 1/s] and
        the law ("paper", "reduced" or "theorem")."""
        val.choice(law, "law", LAWS)
        ks1 = ki if law == "paper" else 0.0
        ae, ax = (c, kv * c - ki) if law == "theorem" else (0.0, 0.0)
        return cls(kv + ae + k, ki + ax - ks1 + k * c, ks1 * c)


@val.known_keywords
class Margins(NamedTuple):
    """Margins and stability of one loop.

    Attributes:
        gain_margin: factor by which the loop gain may grow (inf: none) [ratio].
        phase_margin: [deg] (inf: no gain crossover).
        phase_crossover: where the phase crosses −180° [rad/s] (nan: none).
        gain_crossover: where |L| = 1 [rad/s] (nan: none).
        stable: the closed loop's poles are inside the unit circle.
        spectral_radius: the largest pole modulus of the closed loop.
        unstable_rate: ln(spectral radius)/Tc, the fastest growth rate [1/s] (≤ 0: stable).
    """

    gain_margin: float
    phase_margin: float
    phase_crossover: float
    gain_crossover: float
    stable: bool
    spectral_radius: float
    unstable_rate: float

    @property
    def gain_margin_db(self) -> float:
        return 20.0 * math.log10(self.gain_margin) if self.gain_margin > 0 else -math.inf

    def meets(self, gain_margin: float, phase_margin: float) -> bool:
        """Stable with at least these margins (ratio, degrees)."""
        return self.stable and self.gain_margin >= gain_margin and self.phase_margin >= phase_margin

    def as_dict(self) -> dict[str, Any]:
        return {**self._asdict(), "gain_margin_db": self.gain_margin_db}


def plant_model(lam: float, time_constant: float) -> control.StateSpace:
    """P(p): commanded acceleration → [q̇, q] through the current lag (continuous).

    States: the lagged acceleration command τ_a, q̇, q; q̈ = λ τ_a.
    """
    lam = val.scalar(lam, "loop gain lambda", minimum=0.0, strict=True)
    tau = val.scalar(time_constant, "time_constant", minimum=0.0, strict=True, unit="s")
    A = np.array([[-1.0 / tau, 0.0, 0.0], [lam, 0.0, 0.0], [0.0, 1.0, 0.0]])
    B = np.array([[1.0 / tau], [0.0], [0.0]])
    C = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    return control.ss(A, B, C, np.zeros((2, 1)))


def controller_model(gains: LoopGains, period: float) -> control.StateSpace:
    """K(z): [q̇, q] → the commanded acceleration's feedback part (discrete, period Tc)."""
    T = period
    if gains.integral == 0.0:
        return control.ss([], [], [], [[gains.high, gains.low]], dt=T)
    # I(z) = T/2 + T/(z − 1): w_{k+1} = w_k + q_k, ∫q ≈ T w_k + (T/2) q_k
    kz = gains.integral
    return control.ss(
        [[1.0]], [[0.0, 1.0]], [[-kz * T]], [[gains.high, gains.low - kz * T / 2]], dt=T
    )


@functools.lru_cache(maxsize=64)
def _discrete_plant(lam: float, time_constant: float, period: float) -> control.StateSpace:
    """P(z): the zero-order-hold discretisation of P(p) (the same for every δ: kept)."""
    return control.c2d(plant_model(lam, time_constant), period, method="zoh")


@val.known_keywords
def loop_transfer(
    lam: float, time_constant: float, period: float, gains: LoopGains, delay: int = 0
) -> control.StateSpace:
    """L(z) = K(z) P(z) z^(−delay), the loop broken at the commanded acceleration."""
    T = val.scalar(period, "controller_period", minimum=0.0, strict=True, unit="s")
    if isinstance(delay, bool) or not isinstance(delay, int) or delay < 0:
        raise InvalidInputError(f"delay = {delay!r} is not allowed: it must be an integer >= 0")
    plant = _discrete_plant(float(lam), float(time_constant), T)
    loop = control.series(plant, controller_model(gains, T))
    if delay:
        shift = np.eye(delay, k=-1)
        first = np.zeros((delay, 1))
        first[0, 0] = 1.0
        last = np.zeros((1, delay))
        last[0, -1] = 1.0
        loop = control.series(control.ss(shift, first, last, [[0.0]], dt=T), loop)
    return loop


#: Frequencies of the response the margins are found on (log-spaced, 0.01 rad/s to Nyquist).
FREQUENCIES = 400


@val.known_keywords
def loop_margins(loop: control.StateSpace, *, margins: bool = True) -> Margins:
    """Closed-loop poles of L(z) and its margins: ``control.stability_margins`` on the
    loop's frequency response (``control.frd``, :data:`FREQUENCIES` points from 0.01 rad/s
    to the Nyquist frequency π/Tc, interpolated by python-control). ``margins=False``: the
    poles only (margins NaN), a few times faster."""
    poles = control.poles(control.feedback(loop, 1))
    radius = float(np.max(np.abs(poles))) if len(poles) else 0.0
    T = float(loop.dt)
    rate = math.log(radius) / T if radius > 0 else -math.inf
    if not margins:
        return Margins(math.nan, math.nan, math.nan, math.nan, bool(radius < 1.0), radius, rate)
    omega = np.logspace(-2.0, math.log10(math.pi / T), FREQUENCIES) * (1.0 - 1e-9)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # python-control's notes on its root finding
        gm, pm, _, wpc, wgc, _ = control.stability_margins(control.frd(loop, omega))

    def finite(x: Any, default: float) -> float:
        return float(x) if x is not None and np.isfinite(x) else default

    return Margins(
        finite(gm, math.inf),
        finite(pm, math.inf),
        finite(wpc, math.nan),
        finite(wgc, math.nan),
        bool(radius < 1.0),
        radius,
        rate,
    )


@val.known_keywords
def boundary_layer_margins(
    lam: float,
    time_constant: float,
    period: float,
    *,
    kv: float,
    ki: float,
    c: float,
    switching_gain: float,
    delta: float,
    law: str = "reduced",
    delay: int = 0,
    margins: bool = True,
) -> Margins:
    """Margins of the loop inside the layer for one plant gain λ and one L/R [s].

    ``switching_gain`` is α + β|q̃̇| + γ|ξ| [rad/s²] and ``delta`` δ [rad/s]; δ = inf is the
    inverse-dynamics part alone (k = 0); ``margins=False``: the closed-loop poles only.
    """
    d = val.scalar(delta, "delta", minimum=0.0, strict=True) if math.isfinite(delta) else delta
    k = 0.0 if not math.isfinite(d) else switching_gain / d
    gains = LoopGains.of(kv, ki, c, k, law)
    return loop_margins(loop_transfer(lam, time_constant, period, gains, delay), margins=margins)


__all__ = [
    "LoopGains",
    "Margins",
    "boundary_layer_margins",
    "controller_model",
    "loop_margins",
    "loop_transfer",
    "plant_model",
]
