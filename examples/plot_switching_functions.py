"""
Switching functions and the boundary layer δ
============================================

The robust term ``Δu_sl = [α + β|q̃̇| + γ|ξ|] φ(s)`` (eq. 47) switches with φ. The
paper's eq. 56 is the continuous sign ``s/(|s| + δ)``; ``sat`` is the saturation of s/δ. Inside the
layer ``|s| < δ`` the loop gain is about α/δ: the paper's δ = 0.001 is so narrow that the
sampled loop is unstable inside it and chatters; a wider δ is smooth and, up to a point,
more accurate (see the page on the paper, "what the figures say").

    python examples/plot_switching_functions.py [--duration 0.2]
"""

from __future__ import annotations

import argparse

import numpy as np
from matplotlib.figure import Figure

from smcvel_pin import (
    PaperReference,
    Plant,
    SimulationSettings,
    SlidingModeCompensatedController,
    load_robot,
    simulate,
)
from smcvel_pin.control import SWITCHING_FUNCTIONS, phi

parser = argparse.ArgumentParser(
    description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
)
parser.add_argument("--duration", type=float, default=0.2, help="trip time T [s] (0.2)")
args = parser.parse_args()

# %%
# The functions φ(s) for δ = 1, on s/δ from -4 to 4.
s = np.linspace(-4.0, 4.0, 801)
fig_phi = Figure(figsize=(6, 3.5), layout="constrained")
ax = fig_phi.subplots()
for name in SWITCHING_FUNCTIONS:
    ax.plot(s, phi(s, 1.0, name), label=name)
ax.axvspan(-1.0, 1.0, color="0.9", label="|s| < δ")
ax.set(xlabel="s / δ", ylabel="φ(s)", title="switching functions, δ = 1")
ax.legend()

# %%
# The same SMC with three boundary layers on the paper's plant: L2_T (eq. 58) and the
# command's total variation (chattering).
arm = load_robot("paper")
runs = {}
for delta in (0.001, 0.01, 0.1):
    controller = SlidingModeCompensatedController.paper(arm, delta=delta)
    plant = Plant(arm.perturbed(inertia_scale=1.5, payload=3.0))
    runs[delta] = simulate(
        plant, controller, PaperReference(), SimulationSettings(duration=args.duration)
    )
    m = runs[delta].metrics
    print(f"delta = {delta:<6g} L2_T = {m.L2:.3g} rad/s  chattering = {m.chattering:.2g} N m/s")

# %%
# Joint 1's sliding variable s with its layer ±δ: at δ = 0.001 it rides outside the
# layer in a limit cycle; at δ = 0.1 it settles inside.
fig_s = Figure(figsize=(7, 5), layout="constrained")
axes = fig_s.subplots(len(runs), 1, sharex=True)
for ax, (delta, result) in zip(axes, runs.items()):
    log = result.log
    ax.plot(log.t, log.signal("s")[:, 0], lw=0.8)
    ax.axhspan(-delta, delta, color="tab:green", alpha=0.25)
    ax.set(ylabel="s₁ [rad/s]", title=f"δ = {delta:g}")
    ax.set_ylim(-5 * delta, 5 * delta)
axes[-1].set_xlabel("t [s]")
