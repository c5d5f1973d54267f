"""
Baselines compared
==================

The controllers a reviewer asks for, on the paper's set-up: inverse dynamics on the true
model (``oracle``) and on the nominal one (``id``), the paper's compensation (``smc``), a
PI loop with gravity compensation (``pi``), boundary-layer sliding mode (``bl-smc``),
super-twisting (``st-smc``) and time-delay estimation (``tde``), each tuned by one stated
rule. ``smcvel-pin compare`` runs the same over the 4 s trip.

    python examples/plot_baselines.py [--duration 0.3]
"""

from __future__ import annotations

import argparse

from smcvel_pin import load_robot
from smcvel_pin.control import PIGravityController, PIGravityGains
from smcvel_pin.experiments import PaperExperiment, format_comparison, run_comparison
from smcvel_pin.experiments.compare import comparison_figure, summarize_comparison
from smcvel_pin.sim import SimulationSettings

parser = argparse.ArgumentParser(
    description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
)
parser.add_argument("--duration", type=float, default=0.3, help="trip time T [s] (0.3)")
args = parser.parse_args()

# %%
# Every controller on a fresh true plant (links ×1.5, 3 kg payload); the table ends with
# the tuning rule and the gains it gave.
config = PaperExperiment(settings=SimulationSettings(duration=args.duration))
runs = run_comparison(config)
print(format_comparison(summarize_comparison(config, runs)))

# %%
# The velocity-error norms overlaid.
fig = comparison_figure(runs)

# %%
# A baseline built by hand in Python: its gains come from the velocity gains by the
# same rule (``PIGravityController(arm)`` alone would lack them).
arm = load_robot("paper")
pi = PIGravityController(arm, PIGravityGains.from_velocity_gains(arm))
print(pi.describe())
