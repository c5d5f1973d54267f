"""Dry friction on the joints of the true plant: the laws of
:class:`~smcvel_pin.sim.plant.Plant` (``friction=``).

The joint j has Coulomb friction f_c (the URDF's ``<dynamics friction>``) and static
(break-away) friction f_s >= f_c (:attr:`RobotModel.static_friction`, f_c unless set):

- ``"karnopp"`` (default): Karnopp's stick band. Out of the band |q̇| < dv it is
  τ_f = f_c sign(q̇). In the band it is the torque that holds the joint,
  τ_f = sat(τ_a − b_j, ±f_s), where τ_a = Km ī − B q̇ is the motor's torque on the joint and
  b_j = RNEA(q, q̇, 0)_j the Coriolis and gravity torque it must hold; if |τ_a − b_j| <= f_s
  the joint is *stuck*: the step ends with q̇_j = 0 (q_j unchanged), else it breaks away
  under τ_a − f_s sign(τ_a − b_j). A sliding joint whose velocity would change sign over a
  step stops at q̇_j = 0 instead (friction cannot reverse a motion; the next step decides
  whether it sticks): so the band need not be wider than the velocity change of one step.
  The decision is joint by joint: b_j is the torque that holds joint j when *no* joint
  accelerates, so the reaction of the other joints' accelerations through M(q) is left out
  (exact for one joint, and when every joint is stuck, as in an arm at rest; the exact
  multi-joint answer is a complementarity problem on M(q), an O(h)-short transient here,
  since a stuck joint's velocity is reset at every step). With RK4 the band, the stuck
  joints and their friction torque are decided at the first stage and held over the step.
  Joints with f_s = 0 have no dry friction at all (the same numbers as without it).
- ``"coulomb"``: the earlier model, τ_f = f_c sign(q̇) with sign(0) = 0 and no stiction (a
  round-off velocity draws a full ±f_c: an arm held at rest chatters).

The step's use of the modes (in :class:`~smcvel_pin.sim.plant.Plant`, and the same in
``cpp/plant.cpp``): a STUCK joint ends the step at q̇ = 0 with q unchanged; a SLIDING
joint whose new velocity has the other sign than the old ends it at q̇ = 0.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

#: Dry-friction laws of :class:`~smcvel_pin.sim.plant.Plant`.
FRICTION_LAWS = ("karnopp", "coulomb")
#: Default stick band dv of Karnopp's law [rad/s].
STICK_VELOCITY = 1e-4
#: Karnopp modes of a joint over a step: no dry friction or breaking away, sliding (out
#: of the band), stuck.
FREE, SLIDING, STUCK = 0, 1, 2


def karnopp(
    stick: Sequence[tuple[int, float, float]],
    coeffs: Sequence[Any],
    x: Sequence[float],
    v: Sequence[float],
    tau: list[float],
    bias: Callable[[], list[float]],
) -> tuple[list[int], dict[int, float]]:
    """Karnopp's law at the present state (q, q̇).

    Args:
        stick: (j, f_s [N·m], dv [rad/s]) of the joints with static friction.
        coeffs: per joint the torque law (k, B, ...) of τ = k x − B q̇ − f_c sign(q̇)
            (:class:`~smcvel_pin.sim.plant.TorqueJoint`).
        x: the motor current [A] (or the ideal drive's command [N·m]); v: q̇ [rad/s].
        tau: the joint torques of the sliding law [N·m], changed in place for the joints in
            the band: τ_j = τ_a − sat(τ_a − b_j, ±f_s), τ_a = k x_j − B q̇_j.
        bias: gives b = RNEA(q, q̇, 0) [N·m] (called only when a joint is in the band).

    Returns:
        each joint's mode (FREE, SLIDING, STUCK) and the friction torque of the band's
        joints [N·m].
    """
    modes = [FREE] * len(v)
    band: list[tuple[int, float]] = []
    for j, fs, dv in stick:
        if -dv < v[j] < dv:
            band.append((j, fs))
        else:
            modes[j] = SLIDING
    held: dict[int, float] = {}
    if band:
        b_q = bias()  # the Coriolis and gravity torque at no acceleration
        for j, fs in band:
            c = coeffs[j]
            ta = c.k * x[j] - c.b * v[j]
            net = ta - b_q[j]
            f = min(max(net, -fs), fs)
            held[j] = f
            tau[j] = ta - f
            if -fs <= net <= fs:
                modes[j] = STUCK
    return modes, held


__all__ = ["FREE", "FRICTION_LAWS", "SLIDING", "STICK_VELOCITY", "STUCK", "karnopp"]
