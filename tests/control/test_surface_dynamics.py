"""The sliding surface's own dynamics, measured: ṡ by finite differences of a logged run on
the exact model, against the closed forms the README states (*Where the printed law comes
from*).

On the exact model (ideal drive, nominal = true) q̈ = v + u_sl, and with q̇_r = q̇_d + Cξ
the surface s = q̃̇ + Cξ obeys ṡ = (C − Kv) q̃̇ − Ki ξ − u_sl, whatever u_sl is. So:

- the printed law (u_sl = −Ki s1 + Δu_sl): ṡ = (C − Kv) q̃̇ + Ki C ζ − Δu_sl;
- the reduced law (u_sl = Δu_sl): ṡ = (C − Kv) q̃̇ − Ki ξ − Δu_sl;
- neither obeys the paper's eq. (44) with its eq. (46), ṡ = −Kv s − Δu_sl, on which the
  proof of Theorem 1 rests; law="theorem", u_sl = C q̃̇ + (Kv C − Ki) ξ + Δu_sl, does.

C ≠ Kv here (the paper's C = Kv = 60 would hide the first term), δ = 1 keeps φ smooth,
and the run starts off the surface (q̇(0) ≠ q̇_d(0)).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from smcvel_pin import (
    Drive,
    PaperReference,
    Plant,
    SimulationSettings,
    SlidingModeCompensatedController,
    SlidingModeGains,
    VelocityGains,
    load_robot,
    simulate,
)

KV, KI, C, ALPHA, BETA, GAMMA, DELTA = 60.0, 900.0, 25.0, 5.0, 2.0, 1.0, 1.0
H = 1e-5


def _run(controller: Any, backend: str = "auto") -> Any:
    arm = load_robot("paper")
    plant = Plant(arm, drive=Drive("ideal"))
    s = SimulationSettings(step=H, duration=0.02, log_rate=1.0 / H, integrator="rk4")
    return simulate(plant, controller, PaperReference(), s, v0=[1.0, -1.0, 0.5], loop=backend).log


def _surface(log: Any) -> dict[str, np.ndarray]:
    """e, ξ, ζ (trapezoid), s, Δu_sl and the finite-difference ṡ at the rows 0 .. K−2."""
    e, xi = log.error, log.q_ref - log.q
    zeta = np.concatenate([np.zeros((1, 3)), np.cumsum(0.5 * H * (xi[1:] + xi[:-1]), axis=0)])
    s = e + C * xi
    du = (ALPHA + BETA * np.abs(e) + GAMMA * np.abs(xi)) * s / (np.abs(s) + DELTA)
    ds = np.diff(s, axis=0) / H
    cut = slice(0, len(ds))
    return {"e": e[cut], "xi": xi[cut], "zeta": zeta[cut], "s": s[cut], "du": du[cut], "ds": ds}


def _misfit(measured: np.ndarray, predicted: np.ndarray) -> float:
    """Median |ṡ − prediction| over rows and joints, relative to the median |ṡ|."""
    return float(np.median(np.abs(measured - predicted)) / np.median(np.abs(measured)))


def _paper_gains(law: str) -> SlidingModeCompensatedController:
    arm = load_robot("paper")
    smc = SlidingModeGains(c=C, alpha=ALPHA, beta=BETA, gamma=GAMMA, delta=DELTA, law=law)
    return SlidingModeCompensatedController(arm, VelocityGains(kv=KV, ki=KI), smc)


@pytest.mark.parametrize("law", ["paper", "reduced"])
def test_neither_reading_of_eq46_gives_the_surface_dynamics_of_the_proof(law: str) -> None:
    x = _surface(_run(_paper_gains(law)))
    closed_loop = (C - KV) * x["e"] - x["du"]
    closed_loop += KI * C * x["zeta"] if law == "paper" else -KI * x["xi"]
    theorem = -KV * x["s"] - x["du"]  # eq. 44 with eq. 46
    assert _misfit(x["ds"], closed_loop) < 1e-3
    assert _misfit(x["ds"], theorem) > 0.1


@pytest.mark.parametrize("backend", ["python", "auto"])
def test_the_law_the_theorem_covers_has_the_proofs_surface_dynamics(backend: str) -> None:
    """law="theorem": u_sl = C q̃̇ + (Kv C − Ki) ξ + Δu_sl (on either loop)."""
    x = _surface(_run(_paper_gains("theorem"), backend))
    assert _misfit(x["ds"], -KV * x["s"] - x["du"]) < 1e-3
