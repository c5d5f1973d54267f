"""
The paper's experiment, ID against SMC
======================================

The set-up of Sec. VIII: the paper's 3-DOF direct-drive arm as the controller's model, a
true plant with link masses and inertias ×1.5 and a 3 kg payload, behind DC motors with a
torque drive; inverse dynamics alone (eqs. 4-6) and with the sliding-mode compensation
(eqs. 30-47, δ = 0.001) at h = 1e-5 s. ``smcvel-pin paper`` runs the same for the full
4 s trip; here the trip is short.

    python examples/plot_paper_trip.py [--duration 0.5]
"""

from __future__ import annotations

import argparse

from smcvel_pin.experiments import PaperExperiment, run_controller
from smcvel_pin.sim import SimulationSettings

parser = argparse.ArgumentParser(
    description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
)
parser.add_argument("--duration", type=float, default=0.5, help="trip time T [s] (0.5)")
args = parser.parse_args()

# %%
# The experiment is a frozen dataclass: every setting of the paper, each one a field.
config = PaperExperiment(settings=SimulationSettings(duration=args.duration))
runs = {name: run_controller(config, name) for name in ("id", "smc")}
for name, run in runs.items():
    m = run.result.metrics
    print(
        f"{name:<4} L2_T = {m.L2:.3g} rad/s  max|e| = {m.max_abs_error:.3g} rad/s  "
        f"chattering = {m.chattering:.2g} N m/s  ({run.result.loop} loop, "
        f"{run.result.wall_time:.2f} s wall)"
    )
print(f"L2_T(id) / L2_T(smc) = {runs['id'].result.metrics.L2 / runs['smc'].result.metrics.L2:.3g}")

# %%
# The velocity error per joint, as in the paper's Figs. 4 and 5: inverse dynamics alone
# leaves the error the unmodelled inertia, payload and motor lag cause; the compensation
# removes most of it (the band is its chattering, drawn by the 1 kHz log's envelope).
fig_id = runs["id"].result.plot(signals=["error"])
fig_smc = runs["smc"].result.plot(signals=["error"])
