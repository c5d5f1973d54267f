"""
Many runs in one call
=====================

``simulate_batch`` runs a list of runs and returns one outcome per run, in their order:
here inverse dynamics and the paper's compensation on eight true plants of the paper's
arm (payload 0 to 10 kg, links ×1.5), sixteen short trips in one call, then L2_T per plant.

    python examples/plot_batch.py [--duration 0.5] [--threads 2]

The native runs are stepped together, chunk by chunk, on a pool of threads with the GIL
released; a run the native loop cannot take goes alone on its own loop. Each outcome is
what ``simulate()`` gives that run alone, bit for bit (checked below on one run).
"""

from __future__ import annotations

import argparse

import numpy as np
from matplotlib.figure import Figure

from smcvel_pin import (
    InverseDynamicsVelocityController,
    PaperReference,
    Plant,
    SimulationSettings,
    SimulationStoppedError,
    SlidingModeCompensatedController,
    load_robot,
    simulate,
    simulate_batch,
)
from smcvel_pin.sim import Run

parser = argparse.ArgumentParser(
    description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
)
parser.add_argument("--duration", type=float, default=0.5, help="trip time T [s] (0.5)")
parser.add_argument("--threads", type=int, default=None, help="threads (the CPUs)")
args = parser.parse_args()

# %%
# One ``Run`` per trip: the arguments of ``simulate()`` (plant, controller, reference,
# settings, sensing, q0, v0). Each run needs its own plant and controller object; runs
# may share a reference (its table is then computed once per chunk).
arm = load_robot("paper")
payloads = np.linspace(0.0, 10.0, 8)
settings = SimulationSettings(duration=args.duration)
reference = PaperReference()
controllers = {
    "id": lambda: InverseDynamicsVelocityController.paper(arm),
    "smc": lambda: SlidingModeCompensatedController.paper(arm),
}
runs = [
    Run(Plant(arm.perturbed(inertia_scale=1.5, payload=m)), make(), reference, settings)
    for make in controllers.values()
    for m in payloads
]
outcomes = simulate_batch(runs, threads=args.threads)

# %%
# An outcome is a ``SimulationResult``, or the ``SimulationStoppedError`` the run stopped
# with (diverged, controller or reference failed), carrying ``time``, ``step`` and the
# partial ``result``: a failing run does not stop the others.
L2 = {name: [] for name in controllers}
for k, outcome in enumerate(outcomes):
    name = list(controllers)[k // len(payloads)]
    if isinstance(outcome, SimulationStoppedError):
        print(f"{name} payload {payloads[k % len(payloads)]:g} kg stopped: {outcome}")
        L2[name].append(np.nan)
    else:
        L2[name].append(outcome.metrics.L2)
print(
    f"{len(runs)} trips of T = {settings.duration:g} s, h = {settings.step:g} s "
    f"({outcomes[0].loop} loop)"
)
for i, m in enumerate(payloads):
    print(
        f"payload {m:5.2f} kg: L2_T = {L2['id'][i]:.4g} rad/s (id), {L2['smc'][i]:.4g} rad/s (smc)"
    )

# %%
# The batch gives what one call of ``simulate()`` gives, to the last bit.
alone = simulate(
    Plant(arm.perturbed(inertia_scale=1.5, payload=payloads[-1])),
    SlidingModeCompensatedController.paper(arm),
    reference,
    settings,
)
same = alone.metrics.L2 == outcomes[-1].metrics.L2 and np.array_equal(
    alone.log.command, outcomes[-1].log.command
)
print(f"the last run alone: L2_T = {alone.metrics.L2:.4g} rad/s, the same bits: {same}")

# %%
# L2_T per plant: the compensation's error stays far below inverse dynamics' at every
# payload.
fig = Figure(figsize=(6, 3.5), layout="constrained")
ax = fig.subplots()
for name, marker in (("id", "o"), ("smc", "s")):
    ax.semilogy(payloads, L2[name], marker=marker, label=name)
ax.set_xlabel("payload [kg] (links ×1.5)")
ax.set_ylabel("L2_T [rad/s]")
ax.set_title(f"L2_T per plant, {settings.duration:g} s trips")
ax.legend()
ax.grid(True, which="both", alpha=0.3)
