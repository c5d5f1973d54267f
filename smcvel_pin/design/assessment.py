"""How a set of gains fares against bounds: the boundary-layer loop at the set's extremes
and the conditions of Theorem 1.

- The loop (:mod:`smcvel_pin.design.loop`) is checked at every extreme of the set, plant
  gain |λ| ∈ {min, max} and motor L/R ∈ {min, max}, with the layer's gain at the tube's
  edge, k = (α + β ē + γ ξ̄)/δ; the phase margin required is raised by the largest |arg λ|
  of G = M′⁻¹ κ M̂ (a complex plant gain turns the loop's phase).
- Eq. (34)/(51): α > α₁, β > β₁. Eq. (52) with the Lyapunov weight p that zeroes its cross
  term, p = λmax(C)(β − β₁) + γ − γ₁ (floored at 1e-12), checked with
  :func:`~smcvel_pin.control.check_gain_conditions`.
- The ultimate bound of |s|: beyond it the switching term b φ(s) (b = α + β ē + γ ξ̄, b₁
  the bound at the tube's edge, r = b₁/b) outweighs the uncertainty: δ r for the
  saturation, δ atanh(r) for tanh, δ r/(1 − r) for eq. (56), whose s/(|s| + δ) is only
  1/2 at |s| = δ (with the margin m = 1.2: 0.83 δ, 1.2 δ and 5 δ).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

from .. import _validation as val
from ..control import GainCondition, SlidingModeGains, VelocityGains, check_gain_conditions
from ..control.base import gain_vector
from ..exceptions import InvalidInputError
from .bounds import UncertaintyBounds
from .loop import Margins, boundary_layer_margins


@val.known_keywords
class Corner(NamedTuple):
    """One extreme of the set for the loop: plant gain |λ|, motor L/R [s], its margins."""

    lam: float
    time_constant: float
    margins: Margins


@val.known_keywords
class Requirements(NamedTuple):
    """What the boundary-layer loop must meet.

    Attributes:
        gain_margin: minimum gain margin [ratio] (2 = 6 dB), >= 1.
        phase_margin: minimum phase margin [deg], >= 0 (raised by the largest |arg λ|).
        delay: sensing delay in whole controller periods, >= 0.
    """

    gain_margin: float = 2.0
    phase_margin: float = 20.0
    delay: int = 0


@val.known_keywords
class Assessment(NamedTuple):
    """How a set of gains fares against the bounds and the sampled loop.

    Attributes:
        corners: the loop's margins at every extreme of the set.
        gain_margin, phase_margin: the worst over the corners [ratio], [deg].
        stable: every corner's closed loop is stable.
        unstable_rate: the fastest growth rate over the corners [1/s] (≤ 0: stable).
        meets: stable with the required margins everywhere.
        alpha_ok: α > α₁ (eq. 34/51); beta_ok: β > β₁ (eq. 34, 52).
        conditions: eq. (52) with p (:class:`~smcvel_pin.control.GainCondition`).
        p: the Lyapunov weight used in eq. (52).
        layer_error_bound: |s| beyond which the switching term outweighs the bound, for
            the gains' φ (module docstring; eq. (56): δ b₁/(b − b₁)) [rad/s] (inf when
            the gains do not exceed the bound).
    """

    corners: tuple[Corner, ...]
    gain_margin: float
    phase_margin: float
    stable: bool
    unstable_rate: float
    meets: bool
    alpha_ok: bool
    beta_ok: bool
    conditions: GainCondition
    p: float
    layer_error_bound: float

    def as_dict(self) -> dict[str, Any]:
        out = self._asdict()
        out["corners"] = [
            {"lam": c.lam, "time_constant": c.time_constant, **c.margins.as_dict()}
            for c in self.corners
        ]
        cond = self.conditions
        out["conditions"] = {
            "alpha_ok": cond.alpha_ok,
            "Q": cond.Q.tolist(),
            "eigenvalues": cond.eigenvalues.tolist(),
            "q_positive_definite": cond.q_positive_definite,
            "ok": cond.ok,
        }
        return out


class _Gains(NamedTuple):
    """Per-joint gains reduced to the scalars the loop analysis uses."""

    kv: float
    ki: float
    c: float
    alpha: float  # the smallest (conditions) ...
    beta: float
    gamma: float
    edge: float  # ... and the largest switching gain at the tube's edge, α + β ē + γ ξ̄
    delta: float  # the narrowest layer
    law: str
    switching: str

    @classmethod
    def of(cls, n: int, gains: VelocityGains, smc: SlidingModeGains, tube: Any) -> _Gains:
        def vec(value: Any, name: str) -> list[float]:
            return gain_vector(value, n, name)

        a, b, g = vec(smc.alpha, "alpha"), vec(smc.beta, "beta"), vec(smc.gamma, "gamma")
        edge = max(
            x + y * tube.velocity_error + z * tube.position_error for x, y, z in zip(a, b, g)
        )
        return cls(
            max(vec(gains.kv, "kv")),
            max(vec(gains.ki, "ki")),
            max(vec(smc.c, "c")),
            min(a),
            min(b),
            min(g),
            edge,
            min(vec(smc.delta, "delta")),
            smc.law,
            smc.switching,
        )


def _edge(alpha: float, beta: float, gamma: float, bounds: UncertaintyBounds) -> float:
    """α + β ē + γ ξ̄: a switching gain at the tube's edge [rad/s²]."""
    return alpha + beta * bounds.tube.velocity_error + gamma * bounds.tube.position_error


def _corners(
    bounds: UncertaintyBounds, T: float, g: _Gains, delta: float, delay: int
) -> tuple[Corner, ...]:
    """The loop's margins at the extremes |λ| ∈ {min, max}, L/R ∈ {min, max} (δ = inf:
    the inverse-dynamics part alone)."""
    return tuple(
        Corner(
            lam,
            tau,
            boundary_layer_margins(
                lam,
                tau,
                T,
                kv=g.kv,
                ki=g.ki,
                c=g.c,
                switching_gain=g.edge,
                delta=delta,
                law=g.law,
                delay=delay,
            ),
        )
        for lam in sorted(set(bounds.loop_gain))
        for tau in sorted(set(bounds.time_constant))
    )


def _meets(bounds: UncertaintyBounds, T: float, g: _Gains, req: Requirements, delta: float) -> bool:
    """Whether every corner is stable with the required margins (what the searches ask):
    the largest plant gain first, the poles before the margins, stopping at a failure."""
    pm_needed = req.phase_margin + bounds.loop_gain_phase
    only_poles = req.gain_margin <= 1.0 and pm_needed <= 0.0
    gains: dict[str, Any] = {
        "kv": g.kv,
        "ki": g.ki,
        "c": g.c,
        "switching_gain": g.edge,
        "delta": delta,
        "law": g.law,
        "delay": req.delay,
    }
    for lam in sorted(set(bounds.loop_gain), reverse=True):
        for tau in sorted(set(bounds.time_constant)):
            if not boundary_layer_margins(lam, tau, T, **gains, margins=False).stable:
                return False
            if only_poles:
                continue
            m = boundary_layer_margins(lam, tau, T, **gains)
            if not m.meets(req.gain_margin, pm_needed):
                return False
    return True


def _assess(
    bounds: UncertaintyBounds, T: float, g: _Gains, req: Requirements, delta: float
) -> Assessment:
    corners = _corners(bounds, T, g, delta, req.delay)
    gm = min(x.margins.gain_margin for x in corners)
    pm = min(x.margins.phase_margin for x in corners)
    stable = all(x.margins.stable for x in corners)
    a1, b1, g1 = bounds.alpha1, bounds.beta1, bounds.gamma1
    # p zeroing the cross term of eq. 52 for these β, γ (floored: p > 0)
    p = max(g.c * (g.beta - b1) + g.gamma - g1, 1e-12)
    conditions = check_gain_conditions(a1, b1, g1, p, g.c, g.alpha, g.beta, g.gamma)
    need, have = _edge(a1, b1, g1, bounds), _edge(g.alpha, g.beta, g.gamma, bounds)
    return Assessment(
        corners=corners,
        gain_margin=gm,
        phase_margin=pm,
        stable=stable,
        unstable_rate=max(x.margins.unstable_rate for x in corners),
        meets=bool(
            stable and gm >= req.gain_margin and pm >= req.phase_margin + bounds.loop_gain_phase
        ),
        alpha_ok=bool(g.alpha > a1),
        beta_ok=bool(g.beta > b1),
        conditions=conditions,
        p=p,
        layer_error_bound=_layer_bound(g.switching, delta, need, have),
    )


def _layer_bound(switching: str, delta: float, need: float, have: float) -> float:
    """|s| beyond which have·|φ(s)| > need (module docstring); inf when have <= need."""
    if have <= need:
        return math.inf
    r = need / have
    if switching == "sign":
        return 0.0
    if switching == "sat":
        return delta * r
    if switching == "tanh":
        return delta * math.atanh(r)
    return delta * r / (1.0 - r)  # eq56


@val.known_keywords
def assess_gains(
    bounds: UncertaintyBounds,
    controller_period: float,
    velocity_gains: VelocityGains,
    smc: SlidingModeGains,
    requirements: Requirements | None = None,
) -> Assessment:
    """Check any gains (the paper's hand gains, say) against the bounds and the loop at the
    controller period Tc [s]. Per-joint gains are reduced to the worst joint (largest Kv,
    Ki, C and switching gain for the loop; smallest α, β, γ, δ for the conditions)."""
    if not isinstance(bounds, UncertaintyBounds):
        raise InvalidInputError(f"bounds must be an UncertaintyBounds, got {bounds!r}")
    T = val.scalar(controller_period, "controller_period", minimum=0.0, strict=True, unit="s")
    req = requirements if requirements is not None else Requirements()
    g = _Gains.of(bounds.nv, velocity_gains, smc, bounds.tube)
    return _assess(bounds, T, g, req, g.delta)


__all__ = ["Assessment", "Corner", "Requirements", "assess_gains"]
