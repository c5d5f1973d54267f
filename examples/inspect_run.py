"""Look at a run: its one-line summary, its log as a pandas table and as a CSV file that
plain ``pandas.read_csv`` reads, and a figure of any logged signal per joint.

    python examples/inspect_run.py [--duration 0.5] [--out results/inspect]

Writes ``smc.csv`` (with its side file ``smc.meta.json``: settings, controller, what each
column is) and ``signals.png`` (the velocity error and the sliding variable s with its
boundary layer ±δ, per joint) into ``--out``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from smcvel_pin import (
    PaperReference,
    Plant,
    RobotModel,
    SimulationSettings,
    SlidingModeCompensatedController,
    simulate,
)
from smcvel_pin.sim.log import SIGNALS


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--duration", type=float, default=0.5, help="trip time T [s] (0.5)")
    parser.add_argument("--out", type=Path, default=Path("results/inspect"), help="folder")
    args = parser.parse_args()
    arm = RobotModel.paper_arm()
    plant = Plant(arm.perturbed(inertia_scale=1.5, payload=3.0))
    controller = SlidingModeCompensatedController.paper(arm)
    settings = SimulationSettings(duration=args.duration)
    result = simulate(plant, controller, PaperReference(), settings)
    print(result)  # one line: robot, controller, trip, L2_T, ...
    print(result.log)  # rows, time span and the controller's signals
    for name in result.log.signals:
        description, unit = SIGNALS[name]
        print(f"  {name:<6} {description} [{unit}]")

    csv = result.log.save(args.out / "smc.csv")
    table = pd.read_csv(csv)  # a plain call: the metadata is in smc.meta.json
    print(f"{csv}: {table.shape[0]} rows x {table.shape[1]} columns, e.g. {list(table)[1:4]}")
    print(table[["t", "error_joint1", "signal_s_joint1"]].tail(3).to_string(index=False))

    fig = result.plot(signals=["error", "s"])  # a matplotlib Figure (a notebook shows it)
    fig.savefig(args.out / "signals.png", dpi=100)
    print(f"wrote {args.out / 'signals.png'}")


if __name__ == "__main__":
    main()
