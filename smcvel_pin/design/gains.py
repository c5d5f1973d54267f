"""Gain design: from the bounds of eq. (33) to α, β, γ, C, Kv, Ki and the boundary layer δ.

- **Switching gains** (eqs. 34, 51): α = m α₁, β = m β₁, γ = m γ₁ with the margin m > 1.
  Eq. (52) is then met with the Lyapunov weight p = (m − 1)(λmax(C) β₁ + γ₁), which zeroes
  the cross term b = λmax(C)(β₁ − β) + γ₁ − γ + p and leaves Q = diag(β − β₁, p λmax(C)),
  positive definite. Both are checked with :func:`~smcvel_pin.control.check_gain_conditions`.
- **Velocity gains and surface** (eqs. 5, 35): kept as given (the paper's Kv = 60,
  Ki = 900, C = 60), or from an error bandwidth ω [rad/s]: Kv = 2ω, Ki = ω² (eq. 7
  critically damped) and C = 2ω (the paper's ratio: ω = 30 gives its gains). With
  ``c="auto"`` the surface slope is chosen too: C = 60·2^(k/2) 1/s for k = 0, 1, ...,
  each with its smallest δ, keeping the C whose linear layer loop answers a step of the
  uncertainty with the least ∫q̃̇² dt, ∝ 1/((Kv + k)(Ki + kC)) (the search stops when
  that score falls).
- **Boundary layer**: δ is the smallest width for which the loop inside the layer
  (:mod:`smcvel_pin.design.loop`), with the layer's gain at the tube's edge,
  k = (α + β ē + γ ξ̄)/δ, is stable with at least the required gain margin (a ratio,
  default 2 = 6 dB) and phase margin (default 20°, raised by the largest |arg λ| of G) at
  every extreme of the set: plant gain |λ| ∈ {min, max} and L/R ∈ {min, max}. The search
  brackets δ by doubling and halving from λmax·(α + β ē + γ ξ̄)·Tc, then bisects in log δ
  to 0.5 %. The margins only improve as δ grows, towards those of inverse dynamics alone
  (k = 0): when even those fail, or when the δ found exceeds ``max_delta``, no δ is
  possible and :class:`InfeasibleDesignError` says which margin fails, by how much, and
  the period that would satisfy it.

The design uses the reduced law (u_sl = Δu_sl) by default, or ``law="theorem"`` (u_sl =
C q̃̇ + (Kv C − Ki) ξ + Δu_sl, the one Theorem 1's proof covers); never the printed law, whose
hidden root (the docs: "The paper read closely") makes its loop unstable for any δ
(:func:`~smcvel_pin.design.assess_gains` reports it for the paper's hand gains).

The designed φ is the saturation by default, not eq. (56)'s s/(|s| + δ). Both steps above
are exact for it: the reaching condition α > α₁ holds with the full α as soon as |s| ≥ δ,
and inside the layer its slope is 1/δ throughout, the gain the loop was sized for. Eq. (56)
gives only half of α at |s| = δ and a quarter of the slope there, so |s| settles within
5 δ (with m = 1.2) instead of 0.83 δ, and the error is larger: over the paper's set,
by 15-26 % in L2_T at each period (README, "Designing gains"). ``switching="eq56"``
keeps the paper's φ.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

from .. import _validation as val
from ..control import PAPER_VELOCITY_GAINS, SlidingModeGains, VelocityGains
from ..exceptions import InfeasibleDesignError, InvalidInputError
from ..model.motor import MotorParameters
from .assessment import Assessment, Requirements, _assess, _Gains, _meets
from .bounds import UncertaintyBounds


@val.known_keywords
@dataclass(frozen=True)
class GainDesign:
    """A designed controller: its gains, what they were designed for, and how they fare.

    Attributes:
        velocity_gains: Kv, Ki (eq. 5).
        smc: C, α, β, γ, δ, φ, law of the compensation.
        controller_period: Tc [s].
        margin: the factor m on the bounds.
        requirements: the loop's required margins.
        delta_stable: the smallest δ with a stable loop everywhere (margins 1 and 0°) [rad/s].
        assessment: the designed gains against the bounds and the loop.
        bounds: the bounds designed for.
        motor: the nominal motor (the amplifier's).
    """

    velocity_gains: VelocityGains
    smc: SlidingModeGains
    controller_period: float
    margin: float
    requirements: Requirements
    delta_stable: float
    assessment: Assessment
    bounds: UncertaintyBounds
    motor: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """Everything, JSON-friendly (the design file's body)."""
        return {
            "velocity_gains": self.velocity_gains.as_dict(),
            "smc": self.smc.as_dict(),
            "controller_period": self.controller_period,
            "margin": self.margin,
            "requirements": self.requirements._asdict(),
            "delta_stable": self.delta_stable,
            "assessment": self.assessment.as_dict(),
            "bounds": self.bounds.as_dict(),
            "motor": self.motor,
        }


class _Options(NamedTuple):
    T: float
    m: float
    gain_margin: float
    phase_margin: float
    velocity_gains: VelocityGains
    auto: bool
    c0: float
    limit: float


@val.known_keywords
def design_options(
    controller_period: float,
    *,
    margin: float = 1.2,
    gain_margin: float = 2.0,
    phase_margin: float = 20.0,
    bandwidth: float | None = None,
    velocity_gains: VelocityGains = PAPER_VELOCITY_GAINS,
    c: float | str = "auto",
    switching: str = "sat",
    delay: int | None = None,
    max_delta: float | None = None,
    law: str = "reduced",
) -> _Options:
    """The checked options of :func:`design_gains` (same names and meaning), without the
    bounds: :func:`~smcvel_pin.design.run_design` checks them before it estimates any."""
    T = val.scalar(controller_period, "controller_period", minimum=0.0, strict=True, unit="s")
    m = val.scalar(margin, "margin", minimum=1.0, strict=True)
    if delay is not None and (isinstance(delay, bool) or not isinstance(delay, int) or delay < 0):
        raise InvalidInputError(f"delay = {delay!r} is not allowed: it must be an integer >= 0")
    gm = val.scalar(gain_margin, "gain_margin", minimum=1.0)
    pm = val.scalar(phase_margin, "phase_margin", minimum=0.0, maximum=89.0, unit="deg")
    if switching == "sign":
        raise InvalidInputError(
            "switching 'sign' has no boundary layer to design; use sat, eq56 or tanh"
        )
    val.choice(switching, "switching function", ("sat", "eq56", "tanh"))
    if law == "paper":
        raise InvalidInputError(
            "law 'paper' has a slow unstable root inside any boundary layer; design for "
            "'reduced' or 'theorem'"
        )
    val.choice(law, "law", ("reduced", "theorem"))
    if bandwidth is not None:
        w = val.scalar(bandwidth, "bandwidth", minimum=0.0, strict=True, unit="rad/s")
        velocity_gains, c = VelocityGains.critically_damped(w), 2.0 * w
    if not isinstance(velocity_gains, VelocityGains):
        raise InvalidInputError(f"velocity_gains must be a VelocityGains, got {velocity_gains!r}")
    auto = isinstance(c, str)
    if auto and c != "auto":
        raise InvalidInputError(f"c = {c!r} is not allowed: give a number > 0 [1/s] or 'auto'")
    c0 = 60.0 if auto else val.scalar(c, "c", minimum=0.0, strict=True, unit="1/s")
    limit = (
        math.inf
        if max_delta is None
        else val.scalar(max_delta, "max_delta", minimum=0.0, strict=True, unit="rad/s")
    )
    return _Options(T, m, gm, pm, velocity_gains, auto, c0, limit)


@val.known_keywords
def design_gains(
    bounds: UncertaintyBounds,
    controller_period: float,
    motor: MotorParameters | None = None,
    *,
    margin: float = 1.2,
    gain_margin: float = 2.0,
    phase_margin: float = 20.0,
    bandwidth: float | None = None,
    velocity_gains: VelocityGains = PAPER_VELOCITY_GAINS,
    c: float | str = "auto",
    switching: str = "sat",
    delay: int | None = None,
    max_delta: float | None = None,
    law: str = "reduced",
) -> GainDesign:
    """Design the compensation's gains for the bounds at a controller period (module doc).

    Args:
        bounds: from :func:`~smcvel_pin.design.estimate_bounds`.
        controller_period: Tc [s].
        motor: the nominal motor (the amplifier's), recorded in the design.
        margin: m > 1, the factor on α₁, β₁, γ₁.
        gain_margin: required gain margin of the layer's loop [ratio], >= 1.
        phase_margin: required phase margin [deg], in [0, 89].
        bandwidth: error bandwidth ω [rad/s] (Kv = 2ω, Ki = ω², C = 2ω), or None to keep
            ``velocity_gains`` and ``c``.
        velocity_gains, c: Kv, Ki and C [1/s] when no bandwidth is given; c = "auto" (the
            default, as ``smcvel-pin design``) tries C = 60·2^(k/2) 1/s, each with its
            smallest δ, and keeps the one whose layer loop answers a step of f with the
            least squared error (:func:`_step_score`); a number keeps that C.
        switching: φ: "sat" (the default, module docstring), "eq56" (the paper's) or
            "tanh".
        delay: sensing delay [controller periods], an integer >= 0 (default: the set's
            largest, ``bounds.sensing_delay``).
        max_delta: the widest boundary layer allowed [rad/s], or None.
        law: "reduced" (default) or "theorem" (module docstring).

    Raises:
        InfeasibleDesignError: no δ (<= max_delta) meets the margins at this period.
    """
    if not isinstance(bounds, UncertaintyBounds):
        raise InvalidInputError(f"bounds must be an UncertaintyBounds, got {bounds!r}")
    o = design_options(
        controller_period,
        margin=margin,
        gain_margin=gain_margin,
        phase_margin=phase_margin,
        bandwidth=bandwidth,
        velocity_gains=velocity_gains,
        c=c,
        switching=switching,
        delay=delay,
        max_delta=max_delta,
        law=law,
    )
    T, m, velocity_gains, auto, c0, limit = o.T, o.m, o.velocity_gains, o.auto, o.c0, o.limit
    req = Requirements(
        o.gain_margin, o.phase_margin, bounds.sensing_delay if delay is None else delay
    )
    stable_only = Requirements(1.0, 0.0, req.delay)
    best: tuple[float, SlidingModeGains, _Gains] | None = None
    failure = ""
    for k in range(_AUTO_STEPS if auto else 1):
        base = SlidingModeGains(
            c=c0 * 2.0 ** (k / 2),
            alpha=m * bounds.alpha1,
            beta=m * bounds.beta1,
            gamma=m * bounds.gamma1,
            delta=1.0,
            switching=switching,
            law=law,
        )
        g = _Gains.of(bounds.nv, velocity_gains, base, bounds.tube)
        if not _meets(bounds, T, g, req, math.inf):
            at_limit = _assess(bounds, T, g, req, math.inf)
            failure = failure or _infeasible(bounds, T, g, req, at_limit)
            break  # a steeper surface only costs phase at low frequency

        def ok(d: float, g: _Gains = g) -> bool:
            return _meets(bounds, T, g, req, d)

        if best is None:
            delta = _smallest(ok, max(bounds.loop_gain[1] * g.edge * T, 1e-12))
        else:  # only a δ below the one that would tie with the best score can do better
            tie = _tie_delta(g, best[0])
            if not ok(tie):
                break  # the score falls from here on: C past its best
            delta = _smallest(ok, tie)
        if delta > limit:
            failure = failure or (
                f"at Tc = {T:g} s the boundary layer needs delta >= {delta:.4g} rad/s for gain "
                f"margin {req.gain_margin:g} and phase margin {req.phase_margin:g} deg, more "
                f"than max_delta = {limit:g} ({delta / limit:.3g} times); "
                + _period_hint(_longest_period(_meets_at(bounds, g, req, limit), T))
            )
            continue
        score = _step_score(g, delta)
        if best is None or score > best[0]:
            best = (score, dataclasses.replace(base, delta=delta), g)
        else:
            break
    if best is None:
        raise InfeasibleDesignError(failure)
    _, smc, g = best
    delta = float(smc.delta)  # type: ignore[arg-type]
    delta_stable = _smallest(lambda d: _meets(bounds, T, g, stable_only, d), delta / 2)
    return GainDesign(
        velocity_gains=velocity_gains,
        smc=smc,
        controller_period=T,
        margin=m,
        requirements=req,
        delta_stable=delta_stable,
        assessment=_assess(bounds, T, g, req, delta),
        bounds=bounds,
        motor=(motor if motor is not None else MotorParameters()).as_dict(),
    )


#: Surface slopes tried by c="auto": C0·2^(k/2), k = 0 .. 7 (60 to 679 1/s).
_AUTO_STEPS = 8


def _step_score(g: _Gains, delta: float) -> float:
    """(Kv + k)(Ki + kC), k = (α + β ē + γ ξ̄)/δ: the layer's linear loop (lag left out)
    answers a step f₀ of the uncertainty with ∫q̃̇² dt = f₀² / (2 λ² (Kv + k)(Ki + kC)),
    so c="auto" keeps the C with the largest score."""
    k = g.edge / delta
    return (g.kv + k) * (g.ki + k * g.c)


def _tie_delta(g: _Gains, score: float) -> float:
    """The δ at which surface g's :func:`_step_score` equals ``score`` (larger δ: lower)."""
    # (Kv + k)(Ki + kC) = score  ⇔  C k² + (Ki + Kv C) k + Kv Ki − score = 0
    a, b, c = g.c, g.ki + g.kv * g.c, g.kv * g.ki - score
    k = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    return g.edge / k if k > 0 else math.inf


def _smallest(ok: Callable[[float], bool], start: float) -> float:
    """The smallest δ with ok(δ), ok being monotone in δ and true for large δ: bracket by
    doubling / halving from ``start``, then bisect in log δ to 0.5 %."""
    hi = start
    for _ in range(200):
        if ok(hi):
            break
        hi *= 2.0
    lo = hi / 2.0
    while lo > 1e-12 and ok(lo):
        hi, lo = lo, lo / 2.0
    while hi / lo > 1.005:
        mid = math.sqrt(hi * lo)
        hi, lo = (mid, lo) if ok(mid) else (hi, mid)
    return hi


def _period_hint(period: float) -> str:
    if period > 0.0:
        return f"Tc <= {period:.3g} s would allow it"
    return (
        "no controller period would: the motor's current lag alone costs that phase "
        "(lower the phase margin or widen max_delta)"
    )


def _meets_at(bounds: Any, g: _Gains, req: Requirements, delta: float) -> Callable[[float], bool]:
    """Whether the gains meet the requirements at a period [s], with this δ."""
    return lambda period: _meets(bounds, period, g, req, delta)


def _longest_period(ok: Callable[[float], bool], T: float) -> float:
    """The longest period below T with ok(period), ok being true for short periods (halve
    until it holds, then bisect in log to 1 %)."""
    lo = T
    for _ in range(30):
        lo /= 2.0
        if ok(lo):
            break
    else:
        return 0.0  # not even 1e-9 T: the period is not what limits
    hi = 2.0 * lo
    while hi / lo > 1.01:
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def _infeasible(
    bounds: UncertaintyBounds, T: float, g: _Gains, req: Requirements, at_limit: Assessment
) -> str:
    """Why no δ works at period T, by how much, and the period that would."""
    pm_needed = req.phase_margin + bounds.loop_gain_phase
    fails = []
    if not at_limit.stable:
        fails.append(f"an unstable loop (growth {at_limit.unstable_rate:.3g} 1/s)")
    if at_limit.gain_margin < req.gain_margin:
        fails.append(
            f"gain margin {at_limit.gain_margin:.3g} < {req.gain_margin:g} "
            f"(short by a factor {req.gain_margin / at_limit.gain_margin:.3g})"
        )
    if at_limit.phase_margin < pm_needed:
        fails.append(
            f"phase margin {at_limit.phase_margin:.3g} deg < {pm_needed:.3g} deg "
            f"(short by {pm_needed - at_limit.phase_margin:.3g} deg)"
        )

    hint = _period_hint(_longest_period(lambda t: _meets(bounds, t, g, req, math.inf), T))
    return (
        f"at Tc = {T:g} s no boundary layer meets gain margin {req.gain_margin:g} and phase "
        f"margin {pm_needed:.3g} deg: even delta -> inf (inverse dynamics alone, Kv = "
        f"{g.kv:g}, Ki = {g.ki:g}) has " + "; ".join(fails) + f"; {hint} (or lower Kv, Ki)"
    )


__all__ = ["GainDesign", "InfeasibleDesignError", "design_gains"]
