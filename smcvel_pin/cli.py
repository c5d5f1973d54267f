"""Command line: ``smcvel-pin paper | sweep | viz | bench | info``."""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from . import __version__
from ._io import write_json
from ._progress import ProgressBar
from .actuators import DRIVE_KINDS
from .controllers import LAWS, SWITCHING_FUNCTIONS
from .exceptions import SmcvelError
from .experiments import SWEEP_PARAMETERS, PaperExperiment
from .plant import INTEGRATORS


def _number(convert: Callable[[str], Any], ok: Callable[[Any], bool], rule: str) -> Any:
    """An argparse type: ``convert(text)``, refused with a clear message unless ``ok``."""
    what = "an integer" if convert is int else "a number"

    def parse(text: str) -> Any:
        try:
            x = convert(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from exc
        if not ok(x):
            raise argparse.ArgumentTypeError(f"{text!r} is not allowed: it must be {rule}")
        return x

    return parse


_positive = _number(float, lambda x: x > 0, "> 0")
_nonnegative = _number(float, lambda x: x >= 0, ">= 0")
_positive_int = _number(int, lambda k: k >= 1, ">= 1")


def _add_experiment_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("experiment (defaults: the paper's)")
    g.add_argument("--payload", type=_nonnegative, default=3.0, help="payload at the tool [kg] (3)")
    g.add_argument(
        "--inertia-scale", type=_positive, default=1.5, help="true/nominal link inertia (1.5)"
    )
    g.add_argument("--delta", type=_positive, default=1e-3, help="boundary layer of eq. 56 (1e-3)")
    g.add_argument("--law", choices=LAWS, default="paper", help="reading of eq. 46 (paper)")
    g.add_argument(
        "--switching", choices=sorted(SWITCHING_FUNCTIONS), default="eq56", help="phi (eq56)"
    )
    g.add_argument("--drive", choices=DRIVE_KINDS, default="torque", help="drive (torque)")
    g.add_argument("--voltage-limit", type=_positive, default=None, help="|V| limit [V] (none)")
    g.add_argument("--step", type=_positive, default=1e-5, help="integration step h [s] (1e-5)")
    g.add_argument(
        "--controller-period", type=_positive, default=None, help="control period [s] (= step)"
    )
    g.add_argument("--duration", type=_positive, default=4.0, help="trip time T [s] (4)")
    g.add_argument("--integrator", choices=INTEGRATORS, default="euler", help="(euler)")
    g.add_argument("--log-rate", type=_positive, default=1000.0, help="log rows per second (1000)")


def _config(args: argparse.Namespace) -> PaperExperiment:
    return PaperExperiment(
        payload=args.payload,
        inertia_scale=args.inertia_scale,
        delta=args.delta,
        law=args.law,
        switching=args.switching,
        drive=args.drive,
        voltage_limit=args.voltage_limit,
        step=args.step,
        duration=args.duration,
        controller_period=args.controller_period,
        integrator=args.integrator,
        log_rate=args.log_rate,
    )


def _progress(quiet: bool) -> Callable[[str], ProgressBar | None]:
    return lambda label: None if quiet else ProgressBar(label)


def cmd_paper(args: argparse.Namespace) -> int:
    from .experiments import format_table, run_paper_experiment, summarize, write_outputs

    config = _config(args)
    t0 = time.perf_counter()
    runs = run_paper_experiment(config, progress=_progress(args.quiet))
    elapsed = time.perf_counter() - t0
    summary = summarize(config, runs)
    print(format_table(summary))
    for run in runs.values():
        if run.diverged is not None:
            print(f"{run.name}: {run.diverged}", file=sys.stderr)
    written = write_outputs(
        config, runs, args.out, figures=not args.no_figures, html=not args.no_html, csv=args.csv
    )
    print(
        f"simulated {len(runs)} x {config.duration:g} s in {elapsed:.1f} s; wrote {args.out}/: "
        + ", ".join(sorted(written))
    )
    return 1 if any(r.diverged is not None for r in runs.values()) else 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from .experiments import format_sweep, sweep

    config = _config(args)
    defaults = {
        "delta": [1e-3, 1e-2, 1e-1, 1.0],
        "controller_period": [1e-5, 1e-4, 1e-3],
        "step": [1e-5, 5e-6, 2.5e-6],
        "payload": [0.0, 3.0, 10.0],
        "inertia_scale": [1.0, 1.5, 2.0],
    }
    if not args.values and args.parameter not in defaults:
        raise SmcvelError(f"give --values for {args.parameter}")
    values = args.values or defaults[args.parameter]
    rows = sweep(
        args.parameter,
        values,
        laws=args.laws,
        controllers=args.controllers,
        config=config,
        progress=_progress(args.quiet),
        jobs=args.jobs,
    )
    print(format_sweep(rows))
    if args.json:
        write_json(
            args.json,
            {
                "parameter": args.parameter,
                "settings": config.as_dict(),
                "rows": [r.as_dict() for r in rows],
            },
        )
        print(f"wrote {args.json}")
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    from .robot import RobotModel, example_robot_names

    robot = (
        RobotModel.paper_arm() if args.robot == "dd3dof" else RobotModel.example_robot(args.robot)
    )
    print(robot.summary())
    print("example robots: " + ", ".join(example_robot_names()))
    return 0


def cmd_viz(args: argparse.Namespace) -> int:
    from .visualization import run_viz

    return int(run_viz(args))


def cmd_bench(args: argparse.Namespace) -> int:
    from .benchmarks import run_bench

    return int(run_bench(args))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="smcvel-pin",
        description="Inverse-dynamics velocity control with sliding-mode compensation "
        "(Barai, Dey, Rudra) on Pinocchio.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("paper", help="run the paper's experiment (ID vs ID + SMC)")
    _add_experiment_options(p)
    p.add_argument("--out", type=Path, default=Path("results/paper"), help="output folder")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--no-html", action="store_true", help="skip the HTML animations")
    p.add_argument("--csv", action="store_true", help="also write the logs as CSV")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_paper)

    s = sub.add_parser("sweep", help="vary one setting of the experiment (delta, period...)")
    s.add_argument("parameter", choices=SWEEP_PARAMETERS)
    s.add_argument("--values", type=_nonnegative, nargs="+", help="values to run")
    s.add_argument("--laws", choices=LAWS, nargs="+", default=list(LAWS), help="SMC laws")
    s.add_argument("--controllers", choices=("id", "smc"), nargs="+", default=["smc"], help="(smc)")
    s.add_argument("--json", type=Path, help="write the rows as JSON")
    s.add_argument(
        "--jobs",
        type=_positive_int,
        default=1,
        help="points run at once, one process each (1; this machine has "
        f"{os.cpu_count() or 1} cores)",
    )
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_experiment_options(s)
    s.set_defaults(func=cmd_sweep)

    i = sub.add_parser("info", help="describe a robot model")
    i.add_argument("robot", nargs="?", default="dd3dof", help="dd3dof or an example robot name")
    i.set_defaults(func=cmd_info)

    v = sub.add_parser("viz", help="show a saved log in meshcat, or export it as HTML")
    try:
        from .visualization import add_viz_arguments

        add_viz_arguments(v)
    except ImportError:  # pragma: no cover - meshcat missing
        pass
    v.set_defaults(func=cmd_viz)

    b = sub.add_parser("bench", help="per-step compute-time benchmarks")
    try:
        from .benchmarks import add_bench_arguments

        add_bench_arguments(b)
    except ImportError:  # pragma: no cover
        pass
    b.set_defaults(func=cmd_bench)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except SmcvelError as exc:
        print(f"smcvel-pin: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
