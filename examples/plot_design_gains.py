"""
Gains from uncertainty bounds
=============================

Gains from uncertainty bounds, in Python: the design step the paper leaves out.

    python examples/plot_design_gains.py [--controller-period 1e-3] [--duration 4.0] [--plants 48]

The bounds of eq. 33 over the paper's arm with a payload of 0-10 kg and link masses and
inertias x0.5-1.5 (``run_design``: ``estimate_bounds``, then ``design_gains`` at the
controller period), then the paper's own true plant (links x1.5, 3 kg) under inverse
dynamics alone and under the designed compensation, at that period, both trips starting
held by the motors. With the defaults it prints alpha1 = 335.4 rad/s^2, delta = 0.9953
rad/s, L2_T = 0.3255 rad/s (id) and 0.007386 rad/s (designed): 44 times smaller, where
the paper's hand gains diverge (``smcvel-pin design --verify`` runs the study).
"""

from __future__ import annotations

import argparse

from smcvel_pin import (
    InverseDynamicsVelocityController,
    PaperReference,
    Plant,
    SimulationSettings,
    SlidingModeCompensatedController,
    load_robot,
    simulate,
)
from smcvel_pin.design import design_study, loop_figure, run_design

parser = argparse.ArgumentParser(
    description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
)
parser.add_argument("--controller-period", type=float, default=1e-3, help="Tc [s]")
parser.add_argument("--duration", type=float, default=4.0, help="trip time T [s]")
parser.add_argument("--plants", type=int, default=48, help="plants sampled for the bounds")
args = parser.parse_args()

# %%
# The uncertainty set, specified as for a robustness study; the bounds α₁, β₁, γ₁ of
# eq. 33 over it, then the gains at the controller period: α, β, γ above the bounds, δ
# the narrowest boundary layer whose sampled loop keeps its margins at the worst plant.
study = design_study("dd3dof", inertia_scale=(0.5, 1.5), payload=(0.0, 10.0))
run = run_design(study, [args.controller_period], plants=args.plants, figure=False)
b, design = run.bounds, run.designs[0]
print(
    f"bounds over {b.plants} plants: alpha1 = {b.alpha1:.4g} rad/s^2, "
    f"beta1 = {b.beta1:.4g} 1/s, gamma1 = {b.gamma1:.3g} 1/s^2"
)
smc = design.smc
print(
    f"Tc = {design.controller_period:g} s: alpha = {smc.alpha:.4g}, beta = {smc.beta:.4g}, "
    f"C = {smc.c:.4g}, delta = {smc.delta:.4g} rad/s ({smc.switching}, law {smc.law}); "
    f"worst gain margin {design.assessment.gain_margin:.3g}, "
    f"phase margin {design.assessment.phase_margin:.3g} deg"
)

# %%
# The designed loop's frequency response (what the margins were computed on).
fig_loop = loop_figure(design)

# %%
# The paper's own true plant at that controller period, inverse dynamics against the
# designed compensation, both trips starting held by the motors.
arm = load_robot("paper")
settings = SimulationSettings(
    duration=args.duration,
    controller_period=design.controller_period,
    initial_current="holding",
)
controllers = {
    "id": InverseDynamicsVelocityController(arm, design.velocity_gains),
    "designed": SlidingModeCompensatedController(arm, design.velocity_gains, smc),
}
l2 = {}
for name, controller in controllers.items():
    plant = Plant(arm.perturbed(1.5, payload=3.0))  # the paper's true plant
    l2[name] = simulate(plant, controller, PaperReference(), settings).metrics.L2
    print(f"{name:9s} L2_T = {l2[name]:.4g} rad/s")
print(f"L2_T(id) / L2_T(designed) = {l2['id'] / l2['designed']:.3g}")
