"""Command line: ``smcvel-pin paper | sweep | viz | info``.

Every argparse parser of the project is here; the library takes typed arguments only.
A user's error prints one line, ``smcvel-pin: error: ...``, and exits with status 2; a
run that diverged exits with status 1.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from . import __version__
from ._io import write_json
from ._progress import progress_bar
from .control import LAWS, SWITCHING_FUNCTIONS, SlidingModeGains
from .exceptions import SmcvelError
from .model.motor import DRIVE_KINDS, Drive
from .model.robots import robot_names
from .sim import INTEGRATORS, Sensing, SimulationSettings
from .sim.sensing import VELOCITY_SOURCES

PAPER_OUT = Path("results/paper")


def _number(convert: Callable[[str], Any], ok: Callable[[Any], bool], rule: str) -> Any:
    """An argparse type: ``convert(text)``, refused with a clear message unless ``ok``."""
    what = "an integer" if convert is int else "a number"

    def parse(text: str) -> Any:
        try:
            x = convert(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from exc
        if not (math.isfinite(x) and ok(x)):
            raise argparse.ArgumentTypeError(f"{text!r} is not allowed: it must be {rule}")
        return x

    return parse


positive = _number(float, lambda x: x > 0, "> 0")
nonnegative = _number(float, lambda x: x >= 0, ">= 0")
positive_int = _number(int, lambda k: k >= 1, ">= 1")
nonnegative_int = _number(int, lambda k: k >= 0, ">= 0")


def add_experiment_options(p: argparse.ArgumentParser, *, many_laws: bool = False) -> None:
    """The options of the paper experiment (defaults: the paper's)."""
    g = p.add_argument_group("experiment (defaults: the paper's)")
    g.add_argument(
        "--robot",
        default="dd3dof",
        help="the arm: dd3dof (the paper's), " + ", ".join(robot_names()[1:]) + " or a .urdf",
    )
    g.add_argument("--payload", type=nonnegative, default=3.0, help="payload at the tool [kg] (3)")
    g.add_argument(
        "--inertia-scale", type=positive, default=1.5, help="true/nominal link inertia (1.5)"
    )
    g.add_argument("--delta", type=positive, default=1e-3, help="boundary layer of eq. 56 (1e-3)")
    if many_laws:
        g.add_argument(
            "--law",
            "--laws",
            dest="law",
            choices=LAWS,
            nargs="+",
            default=["paper"],
            help="reading(s) of eq. 46, one run each (paper)",
        )
    else:
        g.add_argument("--law", choices=LAWS, default="paper", help="reading of eq. 46 (paper)")
    g.add_argument(
        "--switching", choices=sorted(SWITCHING_FUNCTIONS), default="eq56", help="phi (eq56)"
    )
    g.add_argument("--drive", choices=DRIVE_KINDS, default="torque", help="drive (torque)")
    g.add_argument("--voltage-limit", type=positive, default=None, help="|V| limit [V] (none)")
    g.add_argument("--step", type=positive, default=1e-5, help="integration step h [s] (1e-5)")
    g.add_argument(
        "--controller-period", type=positive, default=None, help="control period [s] (= step)"
    )
    g.add_argument("--duration", type=positive, default=4.0, help="trip time T [s] (4)")
    g.add_argument("--integrator", choices=INTEGRATORS, default="euler", help="(euler)")
    g.add_argument("--log-rate", type=positive, default=1000.0, help="log rows per second (1000)")
    g.add_argument("--seed", type=nonnegative_int, default=0, help="seed of the sensor noise (0)")
    f = p.add_argument_group("non-idealities (default: none, as in the paper)")
    f.add_argument("--viscous", type=nonnegative, default=0.0, help="joint viscous friction [N m s/rad]")
    f.add_argument("--coulomb", type=nonnegative, default=0.0, help="joint Coulomb friction [N m]")
    f.add_argument(
        "--encoder-counts", type=positive_int, default=None, help="encoder counts per turn (exact)"
    )
    f.add_argument(
        "--velocity",
        choices=VELOCITY_SOURCES,
        default="measured",
        help="measured q_dot, or differenced positions (measured)",
    )
    f.add_argument("--position-noise", type=nonnegative, default=0.0, help="sigma on q [rad]")
    f.add_argument("--velocity-noise", type=nonnegative, default=0.0, help="sigma on q_dot [rad/s]")
    f.add_argument("--delay", type=nonnegative_int, default=0, help="delay [control periods]")


def experiment(args: argparse.Namespace) -> Any:
    """The :class:`~smcvel_pin.experiments.PaperExperiment` the options describe."""
    from .experiments import PaperExperiment

    law = args.law[0] if isinstance(args.law, list) else args.law
    counts = args.encoder_counts
    return PaperExperiment(
        robot=args.robot,
        payload=args.payload,
        inertia_scale=args.inertia_scale,
        viscous=args.viscous,
        coulomb=args.coulomb,
        drive=Drive(args.drive, args.voltage_limit),
        smc=SlidingModeGains(delta=args.delta, law=law, switching=args.switching),
        settings=SimulationSettings(
            step=args.step,
            duration=args.duration,
            controller_period=args.controller_period,
            integrator=args.integrator,
            log_rate=args.log_rate,
            seed=args.seed,
        ),
        sensing=Sensing(
            encoder_resolution=None if counts is None else 2 * math.pi / counts,
            velocity=args.velocity,
            position_noise=args.position_noise,
            velocity_noise=args.velocity_noise,
            delay=args.delay,
        ),
    )


def _progress(quiet: bool, duration: float) -> Callable[[str], Callable[[float], None] | None]:
    return lambda label: None if quiet else progress_bar(label, duration, "sim s")


def cmd_paper(args: argparse.Namespace) -> int:
    from .experiments import format_table, run_paper_experiment, summarize, write_outputs

    config = experiment(args)
    t0 = time.perf_counter()
    runs = run_paper_experiment(config, progress=_progress(args.quiet, config.settings.duration))
    elapsed = time.perf_counter() - t0
    summary = summarize(config, runs)
    print(format_table(summary))
    for run in runs.values():
        if run.diverged is not None:
            print(f"{run.name}: {run.diverged}", file=sys.stderr)
    written = write_outputs(
        config, runs, args.out, figures=not args.no_figures, html=not args.no_html, csv=args.csv
    )
    simulated = len(runs) * config.settings.duration
    print(
        f"simulated {len(runs)} x {config.settings.duration:g} s in {elapsed:.1f} s "
        f"({simulated / elapsed:.2g} x real time); wrote {args.out}/: " + ", ".join(sorted(written))
    )
    return 1 if any(r.diverged is not None for r in runs.values()) else 0


#: Values a sweep runs when none are given.
SWEEP_DEFAULTS = {
    "delta": [1e-3, 1e-2, 1e-1, 1.0],
    "controller_period": [1e-5, 1e-4, 1e-3],
    "step": [1e-5, 5e-6, 2.5e-6],
    "payload": [0.0, 3.0, 10.0],
    "inertia_scale": [1.0, 1.5, 2.0],
}


def cmd_sweep(args: argparse.Namespace) -> int:
    from .experiments import format_sweep, sweep
    from .experiments.sweep import sweep_parameter

    config = experiment(args)
    parameter = sweep_parameter(args.parameter)
    if not args.values and parameter not in SWEEP_DEFAULTS:
        raise SmcvelError(f"give --values for {parameter}")
    values = args.values or SWEEP_DEFAULTS[parameter]
    rows = sweep(
        parameter,
        values,
        laws=args.law,
        controllers=args.controllers,
        config=config,
        progress=_progress(args.quiet, config.settings.duration),
        jobs=args.jobs,
    )
    print(format_sweep(rows))
    if args.json:
        write_json(args.json, {"parameter": parameter, "rows": [r.as_dict() for r in rows]})
        print(f"wrote {args.json}")
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    from .model.robots import load_robot

    print(load_robot(args.robot).summary())
    print("robots: " + ", ".join(robot_names()) + " (or a .urdf file)")
    return 0


def cmd_viz(args: argparse.Namespace) -> int:
    from .sim.log import SimulationLog

    log = SimulationLog.load(args.log)
    if args.html is not None:
        from .viz.html import export_log_html

        path = export_log_html(
            log, args.html, robot=args.robot, fps=args.fps, ghost=args.ghost, trail=args.trail
        )
        print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")
        if args.open:
            import webbrowser

            webbrowser.open(path.resolve().as_uri(), new=2)
        return 0
    from .viz.meshcat import replay_log

    try:
        replay_log(
            log,
            robot=args.robot,
            speed=args.speed,
            fps=args.fps,
            ghost=args.ghost,
            trail=args.trail,
            open_browser=args.open,
            wait=args.wait,
            hold=not args.once,
            zmq_url=args.zmq_url,
            say=lambda text: print(text, flush=True),
        )
    except KeyboardInterrupt:
        print("stopped", file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="smcvel-pin",
        description="Inverse-dynamics velocity control with sliding-mode compensation "
        "(Barai, Dey, Rudra) on Pinocchio.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    defaults = argparse.ArgumentDefaultsHelpFormatter

    p = sub.add_parser(
        "paper",
        help="run the paper's experiment (ID vs ID + SMC)",
        description="Run the paper's experiment (Sec. VIII): inverse dynamics alone (id) and "
        "with sliding-mode compensation (smc) on the perturbed arm behind DC motors; print "
        "the table and write summary.json, logs, figures and HTML replays.",
        formatter_class=defaults,
    )
    add_experiment_options(p)
    p.add_argument("--out", type=Path, default=PAPER_OUT, help="output folder")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--no-html", action="store_true", help="skip the HTML animations")
    p.add_argument("--csv", action="store_true", help="also write the logs as CSV")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_paper)

    s = sub.add_parser(
        "sweep",
        help="vary one setting of the experiment (delta, period...)",
        description="Run the experiment for several values of one setting.",
        formatter_class=defaults,
    )
    s.add_argument(
        "parameter",
        help="delta, controller_period, step, payload, inertia_scale or voltage_limit "
        "(dashes or underscores)",
    )
    s.add_argument("--values", type=nonnegative, nargs="+", help="values to run")
    s.add_argument("--controllers", choices=("id", "smc"), nargs="+", default=["smc"])
    s.add_argument("--json", type=Path, help="write the rows as JSON")
    s.add_argument(
        "--jobs",
        type=positive_int,
        default=1,
        help=f"points run at once, one process each (this machine has {os.cpu_count() or 1} cores)",
    )
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    add_experiment_options(s, many_laws=True)
    s.set_defaults(func=cmd_sweep)

    i = sub.add_parser("info", help="describe a robot model", formatter_class=defaults)
    i.add_argument("robot", nargs="?", default="dd3dof", help="a robot name or a .urdf file")
    i.set_defaults(func=cmd_info)

    v = sub.add_parser(
        "viz",
        help="replay a saved log in meshcat, or export it as HTML",
        description="Replay a log in a meshcat viewer served on 127.0.0.1 (held until Ctrl-C "
        "unless --once), or write a self-contained offline HTML replay with --html.",
        formatter_class=defaults,
    )
    v.add_argument("log", type=Path, help="simulation log (.npz or .csv) written by smcvel-pin")
    v.add_argument(
        "--robot", default=None, help="arm to draw: a robot name or a .urdf (default: the log's)"
    )
    v.add_argument("--html", type=Path, default=None, help="write an offline HTML replay and exit")
    v.add_argument("--speed", type=positive, default=1.0, help="replay speed factor")
    v.add_argument("--fps", type=positive, default=30.0, help="frames per second")
    v.add_argument("--no-ghost", dest="ghost", action="store_false", help="no reference ghost")
    v.add_argument("--no-trail", dest="trail", action="store_false", help="no tool trails")
    v.add_argument("--open", action="store_true", help="open the page in the web browser")
    v.add_argument("--wait", action="store_true", help="wait for a browser before replaying")
    v.add_argument("--once", action="store_true", help="exit after the replay (default: hold)")
    v.add_argument("--zmq-url", default=None, help="use a running meshcat server at this address")
    v.set_defaults(func=cmd_viz)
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
