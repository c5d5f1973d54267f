"""The naive baseline: the library's own control laws with textbook dynamics.

The built-in controllers evaluate eq. (4) / eq. (30) as one RNEA call at (q, q̇, a). The
baseline forms the terms instead,

    τ = M(q) a + C(q, q̇) q̇ + g(q)   [N·m]

with M from CRBA (upper triangle, symmetrized), C from ``computeCoriolisMatrix``, g from
``computeGeneralizedGravity`` and the products in numpy: what the single RNEA call saves.
The laws themselves (eqs. 5, 35, 46, 47) are not re-implemented: the classes below
subclass the library's controllers and override only ``ModelBasedController.torque_for``, so the
two differ in the dynamics and nowhere else. :func:`check_naive` checks (untimed) that
they give the same τ.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from smcvel_pin import (
    InverseDynamicsVelocityController,
    ModelBasedController,
    RobotModel,
    SlidingModeCompensatedController,
)

#: Largest relative difference ‖τ_naive − τ‖∞ / ‖τ‖∞ allowed for a fair comparison.
NAIVE_TOLERANCE = 1e-9


class TextbookDynamics:
    """Mixin for a :class:`~smcvel_pin.ModelBasedController`: τ = M a + C q̇ + g formed
    explicitly (three Pinocchio calls and numpy products) instead of one RNEA call."""

    robot: RobotModel

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._textbook_data = self.robot.model.createData()

    def torque_for(self, qa: np.ndarray, va: np.ndarray, acc: list[float]) -> list[float]:
        """M(q) a + C(q, q̇) q̇ + g(q) on the nominal model [N·m]; qa [rad], va [rad/s],
        acc [rad/s²]."""
        model, data = self.robot.model, self._textbook_data
        m = pin.crba(model, data, qa)
        m = np.triu(m) + np.triu(m, 1).T
        c = pin.computeCoriolisMatrix(model, data, qa, va)
        g = pin.computeGeneralizedGravity(model, data, qa)
        tau: list[float] = (m @ np.array(acc) + c @ va + g).tolist()
        return tau


class NaiveInverseDynamicsController(TextbookDynamics, InverseDynamicsVelocityController):
    """:class:`~smcvel_pin.InverseDynamicsVelocityController` (eqs. 4-6) with textbook
    dynamics."""


class NaiveSlidingModeController(TextbookDynamics, SlidingModeCompensatedController):
    """:class:`~smcvel_pin.SlidingModeCompensatedController` (eq. 30) with textbook
    dynamics."""


def naive_twin(ctrl: ModelBasedController) -> ModelBasedController:
    """The naive twin of a built-in controller: same model, gains and law."""
    if isinstance(ctrl, SlidingModeCompensatedController):
        return NaiveSlidingModeController(ctrl.robot, ctrl.gains, ctrl.smc)
    if isinstance(ctrl, InverseDynamicsVelocityController):
        return NaiveInverseDynamicsController(ctrl.robot, ctrl.gains)
    raise TypeError(f"no naive twin for {type(ctrl).__name__}")


def check_naive(
    ctrl: ModelBasedController,
    q0: np.ndarray,
    q: np.ndarray,
    v: np.ndarray,
    ref: np.ndarray,
    period: float,
    steps: int = 8,
    seed: int = 1,
) -> float:
    """Largest relative difference ‖τ_naive − τ‖∞ / ‖τ‖∞ over ``steps`` control steps.

    Both controllers are reset alike (at q0 [rad], control period ``period`` [s]), then
    stepped on the same varied states around (q [rad], v [rad/s]) and reference rows
    around ``ref`` = [q̇_d, q̈_d, ψ_d]; ``ctrl`` is left reset-and-stepped.
    """
    naive = naive_twin(ctrl)
    n = ctrl.nv
    for c in (ctrl, naive):
        c.reset(0.0, q0, v, period)
    rng = np.random.default_rng(seed)
    worst = 0.0
    for k in range(steps):
        qa = q + rng.uniform(-0.2, 0.2, n)
        va = v + rng.uniform(-0.2, 0.2, n)
        row = (ref + rng.uniform(-0.01, 0.01, 3 * n)).tolist()
        t = k * period
        lib = np.array(ctrl.step(t, qa.tolist(), va.tolist(), qa, va, row))
        tn = np.array(naive.step(t, qa.tolist(), va.tolist(), qa, va, row))
        scale = max(float(np.max(np.abs(lib))), 1e-300)
        worst = max(worst, float(np.max(np.abs(tn - lib))) / scale)
    return worst


__all__ = [
    "NAIVE_TOLERANCE",
    "NaiveInverseDynamicsController",
    "NaiveSlidingModeController",
    "TextbookDynamics",
    "check_naive",
    "naive_twin",
]
