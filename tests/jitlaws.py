"""Laws written for smcvel_pin.control.compiled, at module level so that worker processes
import them by path (the study tests): a PD + gravity law, an ID + boundary-layer SMC
variant with an integrator in its state, and laws that fail in each way a law can."""

from __future__ import annotations

import math

from smcvel_pin import RobotModel
from smcvel_pin.control.compiled import CompiledLaw, gravity, rnea


def pd_gravity(t, q, v, ref, state, params, model, u):  # type: ignore[no-untyped-def]
    """τ = g(q) + Kd q̃̇ + Kp ξ, ξ = ψ_d − (q − q0); params (Kd, Kp); state: ξ (n), q0 (n)."""
    n = q.shape[0]
    gravity(model, q, u)
    for j in range(n):
        xi = ref[2 * n + j] - (q[j] - state[n + j])
        state[j] = xi
        u[j] += params[0] * (ref[j] - v[j]) + params[1] * xi


def store_q0(t0, q0, v0, period, state, params):  # type: ignore[no-untyped-def]
    """reset(): q0 into state[n:2n]."""
    n = q0.shape[0]
    state[n : 2 * n] = q0


def id_smc(t, q, v, ref, state, params, model, u):  # type: ignore[no-untyped-def]
    """Inverse dynamics with a boundary-layer sliding term and an integrator of s:
    a = q̈_d + Kv q̃̇ + Ki ξ + k tanh(s/Φ) + kz z, s = q̃̇ + λ ξ, z += Tc s;
    τ = RNEA(q, q̇, a). params (Kv, Ki, λ, k, Φ, kz, Tc); state: s, z, a, q0 (n each)."""
    n = q.shape[0]
    kv, ki, lam, k, phi, kz, tc = (
        params[0],
        params[1],
        params[2],
        params[3],
        params[4],
        params[5],
        params[6],
    )
    a = state[2 * n : 3 * n]
    for j in range(n):
        e = ref[j] - v[j]
        xi = ref[2 * n + j] - (q[j] - state[3 * n + j])
        s = e + lam * xi
        state[j] = s
        state[n + j] += tc * s
        a[j] = ref[n + j] + kv * e + ki * xi + k * math.tanh(s / phi) + kz * state[n + j]
    rnea(model, q, v, a, u)
    return 0


def store_q0_last(t0, q0, v0, period, state, params):  # type: ignore[no-untyped-def]
    n = q0.shape[0]
    state[3 * n : 4 * n] = q0
    params[6] = period


def pd_gravity_law(robot: RobotModel, kd: float = 40.0, kp: float = 400.0) -> CompiledLaw:
    return CompiledLaw(
        pd_gravity,
        robot,
        params=[kd, kp],
        state=[0.0] * (2 * robot.nv),
        signals=("xi",),
        reset=store_q0,
    )


def id_smc_law(robot: RobotModel, **kw: float) -> CompiledLaw:
    p = {"kv": 60.0, "ki": 900.0, "lam": 30.0, "k": 50.0, "phi": 0.05, "kz": 100.0} | kw
    return CompiledLaw(
        id_smc,
        robot,
        params=[*p.values(), 0.0],
        state=[0.0] * (4 * robot.nv),
        signals=("s", "z", "a"),
        reset=store_q0_last,
    )


def factory(nominal: RobotModel, **options: float) -> CompiledLaw:
    """A study's controller factory ("jitlaws:factory")."""
    return pd_gravity_law(nominal, **options)


# ---- laws that fail (the time they fail at: params[0])
def returns_code(t, q, v, ref, state, params, model, u):  # type: ignore[no-untyped-def]
    gravity(model, q, u)
    if t >= params[0]:
        return 7
    return 0


def raises(t, q, v, ref, state, params, model, u):  # type: ignore[no-untyped-def]
    gravity(model, q, u)
    if t >= params[0]:
        raise ZeroDivisionError("the law divides by zero")


def out_of_bounds(t, q, v, ref, state, params, model, u):  # type: ignore[no-untyped-def]
    gravity(model, q, u)
    if t >= params[0]:
        u[0] = state[5]


def leaves_nan(t, q, v, ref, state, params, model, u):  # type: ignore[no-untyped-def]
    gravity(model, q, u)
    if t >= params[0]:
        u[1] = math.nan


def skips_a_joint(t, q, v, ref, state, params, model, u):  # type: ignore[no-untyped-def]
    for j in range(q.shape[0] - 1):
        u[j] = 0.0
