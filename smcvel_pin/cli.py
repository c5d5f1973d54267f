"""Command line: ``smcvel-pin paper | compare | sweep | study | design | viz | info``.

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
from typing import Any, NoReturn

from . import __version__
from ._io import check_output_dir, check_output_file, write_json
from ._progress import progress_bar
from .control import LAWS, PAPER_VELOCITY_GAINS, SWITCHING_FUNCTIONS, SlidingModeGains
from .exceptions import SmcvelError
from .model.motor import DRIVE_KINDS, Drive
from .model.robots import robot_names
from .sim import INTEGRATORS, Sensing, SimulationSettings
from .sim.sensing import VELOCITY_SOURCES

PAPER_OUT = Path("results/paper")
COMPARE_OUT = Path("results/compare")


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
    g.add_argument(
        "--backend",
        choices=("auto", "native", "python"),
        default="auto",
        help="simulation loop: C++ (native), Python, or native when built (auto)",
    )
    f = p.add_argument_group("non-idealities (default: none, as in the paper)")
    f.add_argument(
        "--viscous", type=nonnegative, default=0.0, help="joint viscous friction [N m s/rad]"
    )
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
    g.add_argument(
        "--gains",
        type=Path,
        default=None,
        help="a design.json (smcvel-pin design): its Kv, Ki and sliding-mode gains for the "
        "controller period, instead of the paper's (overrides --delta, --law, --switching)",
    )


def experiment(args: argparse.Namespace) -> Any:
    """The :class:`~smcvel_pin.experiments.PaperExperiment` the options describe."""
    from .experiments import PaperExperiment

    law = args.law[0] if isinstance(args.law, list) else args.law
    counts = args.encoder_counts
    gains, smc = (
        PAPER_VELOCITY_GAINS,
        SlidingModeGains(delta=args.delta, law=law, switching=args.switching),
    )
    if getattr(args, "gains", None) is not None:
        from .design import load_design

        period = args.step if args.controller_period is None else args.controller_period
        gains, smc = load_design(args.gains, period)[:2]
    return PaperExperiment(
        robot=args.robot,
        payload=args.payload,
        inertia_scale=args.inertia_scale,
        viscous=args.viscous,
        coulomb=args.coulomb,
        drive=Drive(args.drive, args.voltage_limit),
        gains=gains,
        smc=smc,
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
        backend=args.backend,
    )


def _progress(quiet: bool, duration: float) -> Callable[[str], Callable[[float], None] | None]:
    return lambda label: None if quiet else progress_bar(label, duration, "sim s")


def cmd_paper(args: argparse.Namespace) -> int:
    from .experiments import format_table, run_paper_experiment, summarize, write_outputs

    check_output_dir(args.out, "--out")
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


def cmd_compare(args: argparse.Namespace) -> int:
    from .experiments.compare import (
        Tuning,
        format_comparison,
        run_comparison,
        summarize_comparison,
        write_comparison,
    )

    check_output_dir(args.out, "--out")
    if args.study is not None:
        return _compare_study(args)
    config = experiment(args)
    tuning = Tuning(bound=args.bound, layer_bandwidth=args.layer_bandwidth)
    t0 = time.perf_counter()
    runs = run_comparison(
        config,
        controllers=args.controllers,
        tuning=tuning,
        progress=_progress(args.quiet, config.settings.duration),
    )
    elapsed = time.perf_counter() - t0
    print(format_comparison(summarize_comparison(config, runs, tuning)))
    for run in runs.values():
        if run.diverged is not None:
            print(f"{run.name}: {run.diverged}", file=sys.stderr)
    written = write_comparison(config, runs, args.out, tuning=tuning, figures=not args.no_figures)
    print(
        f"simulated {len(runs)} x {config.settings.duration:g} s in {elapsed:.1f} s; "
        f"wrote {args.out}/: " + ", ".join(sorted(written))
    )
    return 1 if any(r.diverged is not None for r in runs.values()) else 0


def _compare_study(args: argparse.Namespace) -> int:
    """``compare --study FILE``: the comparison's controllers over a robustness study's
    plants (the study's own controllers are replaced; its settings are kept)."""
    import dataclasses

    from .studies import ControllerSpec, load_study, report_study, run_study

    study = load_study(args.study)
    options = {
        k: v
        for k, v in (("bound", args.bound), ("layer_bandwidth", args.layer_bandwidth))
        if v is not None
    }
    specs = tuple(
        ControllerSpec(name, options=options if name not in ("id", "smc") else {})
        for name in args.controllers
    )
    study = dataclasses.replace(study, controllers=specs, name=f"{study.name}-compare")
    run = run_study(study, args.out, workers=args.workers, progress=not args.quiet)
    print(run.text())
    rep = report_study(args.out, figures=not args.no_figures, worst=False)
    print(rep.text())
    return 0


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

    if args.json:
        check_output_file(args.json, "--json")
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


def _with_design(study: Any, path: Path) -> Any:
    """The study with the gains of a design file (``smcvel-pin design``) in place of the
    options of its "smc" controllers (the design for the study's control period)."""
    import dataclasses

    from .design import load_design
    from .studies import ControllerSpec

    s = study.settings
    design = load_design(path, s.controller_period if s.controller_period else s.step)
    specs = tuple(
        ControllerSpec(c.label, c.type, design.options()) if c.type == "smc" else c
        for c in study.controllers
    )
    if specs == study.controllers or all(c.type != "smc" for c in specs):
        raise SmcvelError(f"--gains {path}: the study has no smc controller to take them")
    return dataclasses.replace(study, controllers=specs)


def cmd_study_run(args: argparse.Namespace) -> int:
    from .studies import load_study, run_study

    study = load_study(args.file)
    if args.gains is not None:
        study = _with_design(study, args.gains)
    out = args.out if args.out is not None else Path("results/studies") / study.name
    check_output_dir(out, "--out")
    try:
        result = run_study(
            study,
            out,
            backend=args.backend,
            workers=args.workers,
            scheduler=args.scheduler,
            logs=args.log_runs or (),
            limit=args.limit,
            progress=not args.quiet,
            timeout=args.timeout,
            flush_interval=args.flush_interval,
        )
    except KeyboardInterrupt:
        print(
            f"interrupted: the finished runs are saved in {out}/; run the same command "
            "again to resume",
            file=sys.stderr,
        )
        return 130
    print(result.text())
    return 0


def cmd_study_report(args: argparse.Namespace) -> int:
    from .studies import report_study

    if args.dir.is_dir():  # (a missing or wrong folder: report_study says what it is)
        check_output_dir(args.dir / "report", "the report folder")
    rep = report_study(
        args.dir,
        controller=args.controller,
        baseline=args.baseline,
        axes=args.axes,
        figures=not args.no_figures,
        worst=not args.no_worst,
    )
    print(rep.text())
    print(f"wrote {args.dir}/report/: " + ", ".join(sorted(rep.files)))
    return 0


def add_study_parser(sub: Any, formatter: Any) -> None:
    """``study run FILE`` and ``study report DIR``."""
    st = sub.add_parser(
        "study",
        help="robustness studies: grids and Monte Carlo over the uncertainty, on Dask",
        description="Run a study defined in a TOML file (see studies/ for examples) into a "
        "resumable Parquet dataset, or report on one.",
    )
    ss = st.add_subparsers(dest="study_command", required=True)
    r = ss.add_parser("run", help="run a study's missing runs", formatter_class=formatter)
    r.add_argument("file", help="a study .toml file, or a shipped study's name")
    r.add_argument(
        "--out", type=Path, default=None, help="output folder (default: results/studies/<name>)"
    )
    r.add_argument("--backend", choices=("dask", "processes", "serial"), default="dask")
    r.add_argument(
        "--gains", type=Path, default=None, help="a design.json: its gains for the smc controllers"
    )
    r.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        help=f"local worker processes (default: the {os.cpu_count() or 1} cores)",
    )
    r.add_argument("--scheduler", default=None, help="an existing Dask scheduler, tcp://host:port")
    r.add_argument("--timeout", type=positive, default=5.0, help="seconds to wait for a scheduler")
    r.add_argument("--limit", type=positive_int, default=None, help="run at most N runs now")
    r.add_argument("--log-runs", type=nonnegative_int, nargs="+", help="run indices to log")
    r.add_argument(
        "--flush-interval",
        type=positive,
        default=10.0,
        help="seconds at most between two writes of finished rows",
    )
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=cmd_study_run)
    p = ss.add_parser(
        "report", help="statistics and figures of a study's results", formatter_class=formatter
    )
    p.add_argument("dir", type=Path, help="the study's output folder")
    p.add_argument("--controller", default=None, help="the compensated controller (smc)")
    p.add_argument("--baseline", default=None, help="what it is compared with (id)")
    p.add_argument(
        "--axes",
        nargs=2,
        default=None,
        metavar=("X", "Y"),
        help="two grid axes for the heatmaps (default: the first two)",
    )
    p.add_argument("--no-figures", action="store_true", help="no PNG figures")
    p.add_argument("--no-worst", action="store_true", help="do not re-simulate the worst runs")
    p.set_defaults(func=cmd_study_report)


def _span(text: str) -> tuple[float, float]:
    """An argparse type: "low:high" or one value (a range of zero width)."""
    parts = text.split(":")
    try:
        values = [float(x) for x in parts]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a range: give low:high or one value"
        ) from exc
    if len(values) not in (1, 2) or not all(math.isfinite(x) for x in values):
        raise argparse.ArgumentTypeError(f"{text!r} is not a range: give low:high or one value")
    return values[0], values[-1]


def _surface(text: str) -> Any:
    return "auto" if text == "auto" else positive(text)


def cmd_design(args: argparse.Namespace) -> int:
    from .design import Tube, design_study, design_text, run_design
    from .studies import StudySettings, load_study

    check_output_dir(args.out, "--out")
    ranges = {
        "inertia_scale": args.inertia_scale,
        "payload": args.payload,
        "viscous": args.viscous,
        "coulomb": args.coulomb,
    }
    if args.study is not None:
        given = [k for k, v in ranges.items() if v is not None] + (
            ["motor_spread"] if args.motor_spread else []
        )
        if given:
            raise SmcvelError(f"--study sets the uncertainty: drop --{given[0].replace('_', '-')}")
        study = load_study(args.study)
    else:
        settings = StudySettings(step=args.step, duration=args.duration)
        study = design_study(
            args.robot, motor_spread=args.motor_spread, settings=settings, **ranges
        )
    run = run_design(
        study,
        args.controller_period,
        out=args.out,
        tube=Tube(args.tube_velocity, args.tube_position, args.tube_acceleration),
        plants=args.samples,
        seed=args.seed,
        figure=not args.no_figure,
        margin=args.margin,
        gain_margin=args.gain_margin,
        phase_margin=args.phase_margin,
        c=args.surface,
        bandwidth=args.bandwidth,
        max_delta=args.max_delta,
    )
    print(design_text(run))
    if args.verify:
        from .design import verification_table, verify_designs

        result = verify_designs(
            run.designs,
            study,
            args.out / "verify",
            plants=args.verify,
            backend=args.backend,
            workers=args.workers,
            progress=not args.quiet,
        )
        print(verification_table(result))
        print(f"wrote {args.out / 'verify'}/")
    return 0


def add_design_parser(sub: Any, formatter: Any) -> None:
    """``design``: bounds, gains, boundary layer and margins for an uncertainty set."""
    d = sub.add_parser(
        "design",
        help="design the sliding-mode gains and delta for an uncertainty set",
        description="Estimate the uncertainty bounds of eq. 33 over a set of true plants "
        "(ranges below, or a study file), design alpha, beta, gamma, C and the smallest "
        "boundary layer delta whose sampled loop keeps the margins at each controller "
        "period; print them and write design.json and design_loop.png. --verify N runs "
        "studies of N plants comparing the design with the paper's gains.",
        formatter_class=formatter,
    )
    u = d.add_argument_group("uncertainty set (ranges low:high, or a study file)")
    u.add_argument("--robot", default="dd3dof", help="the arm")
    u.add_argument("--study", default=None, help="a study .toml (its uncertainty and settings)")
    u.add_argument("--inertia-scale", type=_span, default=None, help="link mass, inertia factor")
    u.add_argument("--payload", type=_span, default=None, help="tool payload [kg]")
    u.add_argument(
        "--motor-spread", type=nonnegative, default=0.0, help="R, L, Km, Kb, Jm, B +- this share"
    )
    u.add_argument("--viscous", type=_span, default=None, help="joint viscous friction [N m s/rad]")
    u.add_argument("--coulomb", type=_span, default=None, help="joint Coulomb friction [N m]")
    u.add_argument("--step", type=positive, default=1e-5, help="integration step h [s]")
    u.add_argument("--duration", type=positive, default=4.0, help="trip time T [s]")
    t = d.add_argument_group("bounds (eq. 33)")
    t.add_argument("--tube-velocity", type=positive, default=0.05, help="|e_j| bound [rad/s]")
    t.add_argument("--tube-position", type=positive, default=0.01, help="|xi_j| bound [rad]")
    t.add_argument("--tube-acceleration", type=nonnegative, default=3.0, help="[rad/s^2]")
    t.add_argument("--samples", type=positive_int, default=48, help="plants sampled")
    t.add_argument("--seed", type=nonnegative_int, default=0, help="seed of the sampling")
    g = d.add_argument_group("gains")
    g.add_argument(
        "--controller-period", type=positive, nargs="+", default=[1e-5], help="Tc [s], one or more"
    )
    g.add_argument("--margin", type=positive, default=1.2, help="alpha, beta, gamma / bounds")
    g.add_argument("--gain-margin", type=positive, default=2.0, help="loop gain margin (ratio)")
    g.add_argument("--phase-margin", type=nonnegative, default=20.0, help="loop phase margin [deg]")
    g.add_argument("--surface", type=_surface, default="auto", help="C [1/s] or auto")
    g.add_argument("--bandwidth", type=positive, default=None, help="Kv = 2w, Ki = w^2, C = 2w")
    g.add_argument("--max-delta", type=positive, default=None, help="widest delta [rad/s]")
    o = d.add_argument_group("output and verification")
    o.add_argument("--out", type=Path, default=Path("."), help="output folder")
    o.add_argument("--no-figure", action="store_true", help="skip design_loop.png")
    o.add_argument("--verify", type=positive_int, default=None, metavar="N", help="plants")
    o.add_argument("--backend", choices=("dask", "processes", "serial"), default="processes")
    o.add_argument("--workers", type=positive_int, default=None, help="worker processes")
    o.add_argument("--quiet", action="store_true", help="no progress bar")
    d.set_defaults(func=cmd_design)


def cmd_info(args: argparse.Namespace) -> int:
    from .model.robots import load_robot
    from .sim import native

    print(load_robot(args.robot).summary())
    print("robots: " + ", ".join(robot_names()) + " (or a .urdf file)")
    print(native.describe())
    return 0


def cmd_viz(args: argparse.Namespace) -> int:
    from .sim.log import SimulationLog

    if args.html is not None:
        check_output_file(args.html, "--html")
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


class _Parser(argparse.ArgumentParser):
    """argparse with the project's one-line errors: ``smcvel-pin: error: ...``, status 2,
    for every subcommand (its subparsers are of this class too)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{_error_line(message)} (see {self.prog} --help)\n")


def _error_line(message: object) -> str:
    """``smcvel-pin: error: <message>`` on one line."""
    text = "; ".join(line.strip() for line in str(message).splitlines() if line.strip())
    return f"smcvel-pin: error: {text}"


def _os_error_text(exc: OSError) -> str:
    if exc.filename is not None and exc.strerror:
        return f"{str(exc.filename)!r}: {exc.strerror}"
    return str(exc)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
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
    p.add_argument(
        "--csv", action="store_true", help="also write the logs as CSV (+ .meta.json each)"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_paper)

    from .experiments.compare import COMPARE_CONTROLLERS

    c = sub.add_parser(
        "compare",
        help="run the paper's controllers against the baselines, one table",
        description="Run the oracle (ID on the true model), ID, the paper's SMC, PI with "
        "gravity compensation, boundary-layer SMC, super-twisting and time-delay estimation "
        "on the paper's experiment, tuned by one stated rule (same error bandwidth as ID, "
        "same uncertainty bound as the paper's alpha); print the table and write table.txt, "
        "summary.json, compare_errors.png and the logs.",
        formatter_class=defaults,
    )
    add_experiment_options(c)
    c.add_argument(
        "--controllers",
        choices=COMPARE_CONTROLLERS,
        nargs="+",
        default=list(COMPARE_CONTROLLERS),
        help="the controllers to run",
    )
    c.add_argument(
        "--bound", type=positive, default=None, help="uncertainty bound [rad/s^2] (the alpha)"
    )
    c.add_argument(
        "--layer-bandwidth",
        type=positive,
        default=None,
        help="bl-smc in-layer bandwidth [rad/s] (min(R/(3L), 1/(5 Tc)))",
    )
    c.add_argument("--out", type=Path, default=COMPARE_OUT, help="output folder")
    c.add_argument(
        "--study",
        default=None,
        help="run the same controllers over a robustness study's plants (a .toml or a "
        "shipped study's name) instead of the paper's single plant",
    )
    c.add_argument(
        "--workers", type=positive_int, default=None, help="with --study: worker processes"
    )
    c.add_argument("--no-figures", action="store_true", help="skip the PNG figure")
    c.add_argument("--quiet", action="store_true", help="no progress bar")
    c.set_defaults(func=cmd_compare)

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

    add_study_parser(sub, defaults)
    add_design_parser(sub, defaults)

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
        print(_error_line(exc), file=sys.stderr)
        return 2
    except OSError as exc:  # an output or input the OS refused: the user's to fix
        print(_error_line(_os_error_text(exc)), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("smcvel-pin: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
