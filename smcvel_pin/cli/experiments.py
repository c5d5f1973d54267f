"""``smcvel-pin paper | compare | sweep``: the paper's experiment, the baselines, sweeps."""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

from .._io import check_output_dir, check_output_file, write_json
from ..control import LAWS, PAPER_VELOCITY_GAINS, SWITCHING_FUNCTIONS, SlidingModeGains
from ..exceptions import SmcvelError
from ..model.motor import DRIVE_KINDS, Drive
from ..model.robots import robot_names
from ..sim import INTEGRATORS, LOOP_NAMES, Sensing, SimulationSettings
from ..sim.plant import FRICTION_LAWS, STICK_VELOCITY
from ..sim.sensing import VELOCITY_SOURCES
from ..sim.settings import INITIAL_CURRENTS
from .args import (
    LOOP_POINTER,
    OptionGroup,
    _progress,
    joint_names,
    nonnegative,
    nonnegative_int,
    positive,
    positive_int,
    refuse_backend,
)

PAPER_OUT = Path("results/paper")


COMPARE_OUT = Path("results/compare")


def add_experiment_options(p: argparse.ArgumentParser, *, many_laws: bool = False) -> None:
    """The options of the paper experiment (defaults: the paper's)."""
    g = OptionGroup(p.add_argument_group("experiment (defaults: the paper's)"))
    g.add_argument(
        "--robot",
        default="dd3dof",
        help="the arm: dd3dof (the paper's), " + ", ".join(robot_names()[1:]) + " or a .urdf",
    )
    add_locked_joints(g)
    g.add_argument(
        "--tool-frame",
        default=None,
        help="the frame the payload is attached to (default: the robot's tool; a URDF's "
        "last frame)",
    )
    g.add_argument("--payload", type=nonnegative, default=3.0, help="payload at the tool [kg]")
    g.add_argument("--inertia-scale", type=positive, default=1.5, help="true/nominal link inertia")
    g.add_argument("--delta", type=positive, default=1e-3, help="boundary layer of eq. 56")
    if many_laws:
        g.add_argument(
            "--law",
            "--laws",
            dest="law",
            choices=LAWS,
            nargs="+",
            default=["paper"],
            help="law(s) for u_sl (paper, reduced, theorem: see --law of paper), one run each",
        )
    else:
        g.add_argument(
            "--law",
            choices=LAWS,
            default="paper",
            help="u_sl: paper (eq. 46 as printed), reduced (without its -Ki s1) or theorem "
            "(the law Theorem 1's proof covers)",
        )
    g.add_argument(
        "--switching",
        choices=sorted(SWITCHING_FUNCTIONS),
        default="eq56",
        help="switching function phi",
    )
    g.add_argument("--drive", choices=DRIVE_KINDS, default="torque", help="the motor's drive")
    g.add_argument(
        "--voltage-limit", type=positive, default=None, help="|V| limit [V] (default: none)"
    )
    g.add_argument("--step", type=positive, default=1e-5, help="integration step h [s]")
    g.add_argument(
        "--controller-period",
        type=positive,
        default=None,
        help="control period [s] (default: the step)",
    )
    g.add_argument("--duration", type=positive, default=4.0, help="trip time T [s]")
    g.add_argument("--integrator", choices=INTEGRATORS, default="euler", help="the integrator")
    g.add_argument(
        "--initial-current",
        choices=INITIAL_CURRENTS,
        default="zero",
        help="motor currents at t = 0: zero (the arm released at t = 0) or holding (held "
        "still by its motors)",
    )
    g.add_argument("--log-rate", type=positive, default=1000.0, help="log rows per second")
    g.add_argument("--seed", type=nonnegative_int, default=0, help="seed of the sensor noise")
    g.add_argument(
        "--loop",
        choices=LOOP_NAMES,
        default="auto",
        help="how the runs are stepped: native (C++), python, hybrid (the Python "
        "controllers in the C++ loop) or auto (native when built)",
    )
    refuse_backend(p, LOOP_POINTER)
    f = OptionGroup(
        p.add_argument_group(
            "non-idealities (default: none on the paper arm, as in the paper; a URDF's own joint "
            "friction on other arms)"
        )
    )
    f.add_argument(
        "--viscous",
        type=nonnegative,
        default=None,
        help="joint viscous friction of the true plant, every joint [N m s/rad] (default: "
        "the URDF's <dynamics damping>; none on the paper arm)",
    )
    f.add_argument(
        "--coulomb",
        type=nonnegative,
        default=None,
        help="joint Coulomb friction of the true plant, every joint [N m] (default: the "
        "URDF's <dynamics friction>; none on the paper arm)",
    )
    f.add_argument(
        "--static",
        type=nonnegative,
        default=None,
        help="joint static (break-away) friction of the true plant, every joint [N m], >= "
        "the Coulomb friction (default: the Coulomb friction)",
    )
    f.add_argument(
        "--friction",
        choices=FRICTION_LAWS,
        default="karnopp",
        help="dry-friction law: karnopp (stiction: a held joint rests) or coulomb "
        "(f_c sign(q_dot), no stiction)",
    )
    f.add_argument(
        "--stick-velocity",
        type=positive,
        default=STICK_VELOCITY,
        help=f"Karnopp's stick band [rad/s] (default {STICK_VELOCITY:g})",
    )
    f.add_argument(
        "--actuators",
        choices=("auto", "geared", "direct"),
        default="auto",
        help="motors: geared ones sized from the URDF's effort and velocity limits, with "
        "their amplifier's voltage and current limits, or the paper's direct drive (auto: "
        "geared for the example-robot-data arms)",
    )
    f.add_argument(
        "--encoder-counts",
        type=positive_int,
        default=None,
        help="encoder counts per turn (default: none, exact positions)",
    )
    f.add_argument(
        "--velocity",
        choices=VELOCITY_SOURCES,
        default="measured",
        help="measured q_dot, or differenced positions",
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
    g.add_argument(
        "--force-gains",
        action="store_true",
        help="with --gains: use a design made for another robot or uncertainty set",
    )


def add_locked_joints(group: Any) -> None:
    """``--locked-joints J1,J2``, beside each ``--robot``."""
    group.add_argument(
        "--locked-joints",
        type=joint_names,
        default=(),
        metavar="J1,J2",
        help="joints of the robot held at zero and removed from the model (a gripper's "
        "jaw, say), comma-separated (default: none)",
    )


def experiment(args: argparse.Namespace) -> Any:
    """The :class:`~smcvel_pin.experiments.PaperExperiment` the options describe."""
    from ..experiments import PaperExperiment

    law = args.law[0] if isinstance(args.law, list) else args.law
    counts = args.encoder_counts
    gains, smc = (
        PAPER_VELOCITY_GAINS,
        SlidingModeGains(delta=args.delta, law=law, switching=args.switching),
    )
    if getattr(args, "gains", None) is not None:
        from ..design.files import check_design, load_design

        period = args.step if args.controller_period is None else args.controller_period
        design = load_design(args.gains, period)
        if not args.force_gains:
            plant = {"inertia_scale": args.inertia_scale, "payload": args.payload}
            plant.update(viscous=args.viscous, coulomb=args.coulomb)
            check_design(design, args.gains, robot=args.robot, plant=plant)
        gains, smc = design[:2]
    return PaperExperiment(
        robot=args.robot,
        tool_frame=args.tool_frame,
        payload=args.payload,
        inertia_scale=args.inertia_scale,
        viscous=args.viscous,
        coulomb=args.coulomb,
        static=args.static,
        friction=args.friction,
        stick_velocity=args.stick_velocity,
        # a name or None, a Drive or None: resolved by PaperExperiment
        motor=None if args.actuators == "auto" else args.actuators,  # type: ignore[arg-type]
        # the torque drive without a voltage limit: the actuators' own limits (if geared)
        drive=(
            None  # type: ignore[arg-type]
            if args.drive == "torque" and args.voltage_limit is None
            else Drive(args.drive, args.voltage_limit)
        ),
        gains=gains,
        smc=smc,
        settings=SimulationSettings(
            step=args.step,
            duration=args.duration,
            controller_period=args.controller_period,
            integrator=args.integrator,
            initial_current=args.initial_current,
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
        loop=args.loop,
        locked_joints=args.locked_joints,
    )


def cmd_paper(args: argparse.Namespace) -> int:
    from ..experiments import format_table, run_paper_experiment, summarize, write_outputs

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
    from ..experiments.compare import (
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
    plants. The study's controllers are replaced, but its settings are kept and so are the
    options of its first sliding-mode controller: they play the experiment's gains, as in
    ``compare`` (smc runs with them, id with their kv and ki, the baselines are tuned from
    them)."""
    import dataclasses

    from ..studies import ControllerSpec, load_study, report_study, run_study
    from .studies import study_source

    study = load_study(study_source(args.study))
    smc = next((dict(c.options) for c in study.controllers if c.type == "smc"), {})
    tuning = {
        k: v
        for k, v in (("bound", args.bound), ("layer_bandwidth", args.layer_bandwidth))
        if v is not None
    }
    velocity = {k: smc[k] for k in ("kv", "ki") if k in smc}
    options = {"smc": smc, "id": velocity}
    specs = tuple(
        ControllerSpec(name, options=options.get(name, {**smc, **tuning}))
        for name in args.controllers
    )
    if smc:
        print(
            "the experiment's gains, from the study's smc: "
            + ", ".join(f"{k} = {v}" for k, v in smc.items())
        )
    study = dataclasses.replace(study, controllers=specs, name=f"{study.name}-compare")
    if args.loop != "auto":
        study = dataclasses.replace(
            study, settings=dataclasses.replace(study.settings, loop=args.loop)
        )
    if args.locked_joints:
        study = dataclasses.replace(study, locked_joints=args.locked_joints)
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
    from ..experiments import format_sweep, sweep
    from ..experiments.sweep import sweep_parameter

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


def add_parsers(sub: Any, defaults: Any) -> None:
    """The ``paper``, ``compare`` and ``sweep`` subcommands."""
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

    from ..experiments.compare import COMPARE_CONTROLLERS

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
        "--bound",
        type=positive,
        default=None,
        help="uncertainty bound [rad/s^2] (default: the paper's alpha)",
    )
    c.add_argument(
        "--layer-bandwidth",
        type=positive,
        default=None,
        help="bl-smc in-layer bandwidth [rad/s] (default: min(R/(3L), 1/(5 Tc)))",
    )
    c.add_argument("--out", type=Path, default=COMPARE_OUT, help="output folder")
    c.add_argument(
        "--study",
        default=None,
        help="run the same controllers over a robustness study's plants (a .toml or a "
        "shipped study's name) instead of the paper's single plant",
    )
    c.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        help=f"with --study: worker processes (default: the {os.cpu_count() or 1} cores)",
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
    s.add_argument(
        "--values",
        type=nonnegative,
        nargs="+",
        help="values to run (default: three or four preset ones; voltage_limit needs them)",
    )
    s.add_argument(
        "--controllers",
        choices=("id", "smc"),
        nargs="+",
        default=["smc"],
        help="the controllers to run",
    )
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
