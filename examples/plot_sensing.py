"""
Sensing non-idealities
======================

The paper measures q and q̇ exactly. Between the plant and the controller,
:class:`~smcvel_pin.sim.Sensing` puts an encoder (position quantized to 2π/counts), a
velocity differenced from the measured positions over the control period, white noise
and a delay of whole control periods; the same settings work in ``smcvel-pin paper``
(``--encoder-counts --velocity --velocity-noise --delay``) and in studies. Each case runs
the paper's controller on the paper's plant.

    python examples/plot_sensing.py [--duration 0.2]
"""

from __future__ import annotations

import argparse
import math

from matplotlib.figure import Figure

from smcvel_pin import (
    PaperReference,
    Plant,
    SimulationSettings,
    SlidingModeCompensatedController,
    load_robot,
    simulate,
)
from smcvel_pin.sim import Sensing

parser = argparse.ArgumentParser(
    description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
)
parser.add_argument("--duration", type=float, default=0.2, help="trip time T [s] (0.2)")
args = parser.parse_args()

# %%
# Five sensing set-ups, from the paper's exact measurement to a 20-bit encoder whose
# positions are differenced; the SMC at a wider boundary layer (δ = 0.05), which keeps
# it out of its chattering limit cycle.
cases = {
    "exact": Sensing(),
    "24-bit encoder, differenced": Sensing(
        encoder_resolution=2 * math.pi / 2**24, velocity="difference"
    ),
    "20-bit encoder, differenced": Sensing(
        encoder_resolution=2 * math.pi / 2**20, velocity="difference"
    ),
    "velocity noise 1e-3 rad/s": Sensing(velocity_noise=1e-3),
    "delay 2 periods": Sensing(delay=2),
}
arm = load_robot("paper")
settings = SimulationSettings(duration=args.duration, seed=1)
results = {}
for name, sensing in cases.items():
    controller = SlidingModeCompensatedController.paper(arm, delta=0.05, law="reduced")
    plant = Plant(arm.perturbed(inertia_scale=1.5, payload=3.0))
    result = simulate(plant, controller, PaperReference(), settings, sensing=sensing)
    results[name] = result
    m = result.metrics
    print(f"{name:<28} L2_T = {m.L2:.3g} rad/s  chattering = {m.chattering:.2g} N m/s")

# %%
# L2_T and the command's total variation per case.
fig = Figure(figsize=(8, 3.8), layout="constrained")
ax_l2, ax_ch = fig.subplots(1, 2)
names = list(results)
ax_l2.barh(names, [r.metrics.L2 for r in results.values()])
ax_l2.set(xlabel="L2_T [rad/s]", title="tracking")
ax_ch.barh(names, [r.metrics.chattering for r in results.values()])
ax_ch.set(xlabel="chattering [N m/s]", xscale="log", title="command variation")
ax_ch.set_yticklabels([])
