"""The user's laws the benchmarks time (issue 27): a PD + gravity law written as one
function over arrays and compiled by numba (:mod:`smcvel_pin.control.compiled`), with the
factory a study names it by (``type = "benchmarks.compiled_law:factory"``). The timings
are the registry's ``user_law`` and ``user_law_study`` scenarios (benchmarks/scenarios.py).
"""

from __future__ import annotations

from smcvel_pin import RobotModel
from smcvel_pin.control.compiled import CompiledLaw, gravity


def pd_gravity(t, q, v, ref, state, params, model, u):  # type: ignore[no-untyped-def]
    """τ = g(q) + Kd q̃̇ + Kp ξ, ξ = ψ_d − (q − q0); params (Kd, Kp); state: q0."""
    n = q.shape[0]
    gravity(model, q, u)
    for j in range(n):
        xi = ref[2 * n + j] - q[j] + state[j]
        u[j] += params[0] * (ref[j] - v[j]) + params[1] * xi


def _store_q0(t0, q0, v0, period, state, params):  # type: ignore[no-untyped-def]
    state[: q0.shape[0]] = q0


def factory(nominal: RobotModel, kd: float = 40.0, kp: float = 400.0) -> CompiledLaw:
    """The compiled PD + gravity law (a study's ``type = "benchmarks.compiled_law:factory"``)."""
    return CompiledLaw(
        pd_gravity, nominal, params=[kd, kp], state=[0.0] * nominal.nv, reset=_store_q0
    )
