"""Conditions on the gains: Theorem 1 of the paper (eqs. 34, 51, 52)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .. import _validation as val
from .base import check_gain
from .sliding_mode import Gain


@val.known_keywords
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


@val.known_keywords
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
    bound of −p ξᵀCξ would use λmin(C). They agree for the paper's C = 60 I.) p is free:
    p = λmax(C)(β − β1) + γ − γ1 zeroes b, and Q is then positive definite for any β > β1.

    These are the paper's conditions, not a certificate: the proof behind them uses
    eq. (44), which the closed loop does not obey, and two bounds that do not hold in
    general (README, *Where the printed law comes from*).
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


__all__ = ["GainCondition", "check_gain_conditions"]
