"""
Your own control law at native speed
====================================

A control law of your own, written as one Python function over arrays, compiled once by
numba and called by the native loop at each control period without the interpreter
(:mod:`smcvel_pin.control.compiled`; ``pip install smcvel-pin[jit]``). Two laws here: a
PD on the velocity error with gravity compensation, and an SMC variant of one's own
(inverse dynamics plus a boundary-layer switching term on s = q̃̇ + λξ), compared with the
built-in inverse-dynamics law and the paper's SMC on the paper's arm (inertia ×1.5, 3 kg
payload, DC motors).

    python examples/plot_own_law.py [--duration 0.5] [--out own_law.png]

Each law prints its L2_T and the loop it ran on. Without numba the two laws run on the
Python loop (one warning says so) and give the same numbers.
"""

# %%
# The laws. ``ref`` is [q̇_d, q̈_d, ψ_d] (n values each), ξ = ψ_d − (q − q0) the integral
# of the velocity error; ``u`` is the torque command to write. ``gravity(model, q, g)``
# and ``rnea(model, q, v, a, tau)`` evaluate the nominal model (in C++ when compiled).
from __future__ import annotations

import argparse
import math

import numpy as np

from smcvel_pin import (
    InverseDynamicsVelocityController,
    PaperReference,
    Plant,
    SimulationSettings,
    SlidingModeCompensatedController,
    load_robot,
    simulate,
)
from smcvel_pin.control.compiled import CompiledLaw, gravity, rnea


def pd_gravity(t, q, v, ref, state, params, model, u):  # type: ignore[no-untyped-def]
    """τ = g(q) + Kd q̃̇ + Kp ξ; params (Kd, Kp); state: q0."""
    n = q.shape[0]
    gravity(model, q, u)
    for j in range(n):
        xi = ref[2 * n + j] - q[j] + state[j]
        u[j] += params[0] * (ref[j] - v[j]) + params[1] * xi


def my_smc(t, q, v, ref, state, params, model, u):  # type: ignore[no-untyped-def]
    """a = q̈_d + Kv q̃̇ + Ki ξ + k tanh(s/Φ), s = q̃̇ + λ ξ; τ = RNEA(q, q̇, a).
    params (Kv, Ki, λ, k, Φ); state: q0, s, a (n each; s is logged)."""
    n = q.shape[0]
    kv, ki, lam, k, phi = params[0], params[1], params[2], params[3], params[4]
    s, a = state[n : 2 * n], state[2 * n : 3 * n]
    for j in range(n):
        e = ref[j] - v[j]
        xi = ref[2 * n + j] - q[j] + state[j]
        s[j] = e + lam * xi
        a[j] = ref[n + j] + kv * e + ki * xi + k * math.tanh(s[j] / phi)
    rnea(model, q, v, a, u)


def store_q0(t0, q0, v0, period, state, params):  # type: ignore[no-untyped-def]
    """Run at each reset, in Python: q0 into the first n state values."""
    state[: q0.shape[0]] = q0


# %%
# Run them beside the built-in laws (the paper's arm and experiment).
def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--duration", type=float, default=0.5, help="trip time T [s] (0.5)")
    parser.add_argument("--out", default=None, help="save the figure there (PNG)")
    args = parser.parse_args()
    arm = load_robot("paper")
    n = arm.nv
    true = arm.perturbed(inertia_scale=1.5, payload=3.0)
    settings = SimulationSettings(duration=args.duration)
    laws = {
        "PD + gravity (own)": CompiledLaw(
            pd_gravity, arm, params=[40.0, 400.0], state=np.zeros(n), reset=store_q0
        ),
        "ID + tanh SMC (own)": CompiledLaw(
            my_smc,
            arm,
            params=[60.0, 900.0, 30.0, 200.0, 0.05],
            state=np.zeros(3 * n),
            reset=store_q0,
        ),
        "ID (built-in)": InverseDynamicsVelocityController.paper(arm),
        "paper SMC (built-in)": SlidingModeCompensatedController.paper(arm),
    }
    runs = {}
    for name, law in laws.items():
        result = simulate(Plant(true), law, PaperReference(), settings)
        runs[name] = result
        print(
            f"{name:<22} L2_T = {result.metrics.L2:.4g} rad/s  ({result.wall_time:.2f} s wall, "
            f"{result.loop} loop)"
        )

    # %%
    # The velocity-error norm of each, over the trip.
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for name, result in runs.items():
        log = result.log
        ax.semilogy(log.t[1:], np.linalg.norm(log.error[1:], axis=1), lw=0.9, label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("velocity error norm [rad/s]")
    ax.set_title("Own laws (compiled) beside the built-in ones")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    if args.out:
        fig.savefig(args.out, dpi=120)
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
