#!/usr/bin/env python3
"""Where the time of one closed-loop trip goes: the paper experiment under pyinstrument.

    python benchmarks/profile_trip.py [--controller smc] [--duration 0.5] [--html FILE]

Runs ``simulate()`` for the paper's arm (perturbed plant, paper gains) with the statistical
profiler pyinstrument (installed with the ``dev`` extra, ``make`` installs it) and prints
its call tree; ``--html FILE`` also writes the interactive page (made offline: its web
font link is removed). Use it before optimising a controller of your own: swap the
controller in :func:`run` (or pass ``--controller id``). A sampling profiler adds little
overhead, but the figures are shares, not timings: the per-call times come from
``benchmarks/run.py``.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

if __name__ == "__main__" and not __package__:  # run as a script: import the harness
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.report import write_atomic
from smcvel_pin import PaperExperiment, PaperReference, SimulationResult, SmcvelError, simulate


def run(controller: str, duration: float) -> SimulationResult:
    """One paper trip of ``duration`` [s] with controller "id" or "smc"."""
    exp = PaperExperiment().replace(**{"settings.duration": duration})
    nominal = exp.nominal()
    ctrl = exp.controller(controller, nominal)
    return simulate(exp.plant(nominal), ctrl, PaperReference(), exp.settings)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="profile_trip.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--controller", choices=("id", "smc"), default="smc", help="(smc)")
    p.add_argument("--duration", type=float, default=0.5, help="simulated time [s] (0.5)")
    p.add_argument("--interval", type=float, default=1e-4, help="sampling interval [s] (1e-4)")
    p.add_argument("--html", type=Path, help="also write pyinstrument's HTML page here")
    args = p.parse_args(argv)
    try:
        from pyinstrument import Profiler
    except ImportError:
        print("profile_trip.py: pyinstrument is not installed (pip install pyinstrument)")
        return 2
    try:
        run(args.controller, min(args.duration, 0.01))  # warm-up: imports, first calls
    except SmcvelError as exc:  # a bad --duration, say
        print(f"profile_trip.py: {exc}", file=sys.stderr)
        return 2
    profiler = Profiler(interval=args.interval)
    with profiler:
        result = run(args.controller, args.duration)
    steps = result.metrics.steps
    print(
        f"{args.controller}: {steps} steps in {result.wall_time:.3f} s, "
        f"{1e6 * result.wall_time / steps:.2f} us/step (under the profiler)"
    )
    print(profiler.output_text(unicode=True, color=False, show_all=False))
    if args.html is not None:
        # pyinstrument's page would fetch its fonts from the web when opened: keep it offline
        page = re.sub(
            r"https?://fonts\.googleapis\.com/[^\"']*", "data:text/css,", profiler.output_html()
        )
        write_atomic(args.html, page.encode())
        print(f"wrote {args.html}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
