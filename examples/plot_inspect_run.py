"""
Inspecting a saved log
======================

Look at a run: its one-line summary, its log as a pandas table and as a CSV file that
plain ``pandas.read_csv`` reads, and a figure of any logged signal per joint.

    python examples/plot_inspect_run.py [--duration 0.5] [--out results/inspect]

Writes ``smc.csv`` (with its side file ``smc.meta.json``: settings, controller, what each
column is) and ``signals.png`` (the velocity error and the sliding variable s with its
boundary layer ±δ, per joint) into ``--out`` (default: a new temporary folder).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import pandas as pd

from smcvel_pin import (
    PaperReference,
    Plant,
    SimulationLog,
    SimulationSettings,
    SlidingModeCompensatedController,
    load_robot,
    simulate,
)
from smcvel_pin.sim.log import SIGNALS

parser = argparse.ArgumentParser(
    description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
)
parser.add_argument("--duration", type=float, default=0.5, help="trip time T [s] (0.5)")
parser.add_argument("--out", type=Path, default=None, help="folder (a temporary one)")
args = parser.parse_args()
out = args.out if args.out is not None else Path(tempfile.mkdtemp(prefix="smcvel-inspect-"))

# %%
# One run of the paper's controller; ``print`` gives one line for the result and one for
# its log, and :data:`~smcvel_pin.sim.log.SIGNALS` describes the controller's signals.
arm = load_robot("paper")
plant = Plant(arm.perturbed(inertia_scale=1.5, payload=3.0))
controller = SlidingModeCompensatedController.paper(arm)
settings = SimulationSettings(duration=args.duration)
result = simulate(plant, controller, PaperReference(), settings)
print(result)  # one line: robot, controller, trip, L2_T, ...
print(result.log)  # rows, time span and the controller's signals
for name in result.log.signals:
    description, unit = SIGNALS[name]
    print(f"  {name:<6} {description} [{unit}]")

# %%
# Saved as CSV, the log is a plain table; its metadata is in the side file
# ``smc.meta.json``, which ``SimulationLog.load`` reads with it.
csv = result.log.save(out / "smc.csv")
table = pd.read_csv(csv)  # a plain call: the metadata is in smc.meta.json
print(f"{csv.name}: {table.shape[0]} rows x {table.shape[1]} columns, e.g. {list(table)[1:4]}")
print(table[["t", "error_joint1", "signal_s_joint1"]].tail(3).to_string(index=False))
again = SimulationLog.load(csv)
print(f"loaded again: {again}")

# %%
# Any logged field or signal, one row per joint (a matplotlib Figure: a notebook shows
# it); ``s`` is drawn with its boundary layer ±δ.
fig = result.plot(signals=["error", "s"])
fig.savefig(out / "signals.png", dpi=100)
print(f"wrote {(out / 'signals.png').name} in {out}")
