"""``smcvel-pin study run | report`` and ``smcvel-pin design``: robustness studies and
gain design."""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
from pathlib import Path
from typing import Any

from .._io import check_output_dir
from ..control import SWITCHING_FUNCTIONS
from ..exceptions import SmcvelError, StudyError, Terminated
from ..sim.settings import INITIAL_CURRENTS
from .args import (
    LOOP_POINTER,
    OptionGroup,
    joint_names,
    nonnegative,
    nonnegative_int,
    positive,
    positive_int,
    refuse_backend,
)

DESIGN_OUT = Path("results/design")


def study_source(text: str) -> str:
    """``text`` when it names a study file or a shipped study (what ``load_study`` reads);
    else a one-line :class:`StudyError` that lists the shipped studies, the close ones
    first."""
    import difflib

    from ..data import data_dir, shipped_study, shipped_study_names

    if Path(text).exists() or (Path(text).suffix == "" and shipped_study(text)):
        return text
    folder, names = data_dir("studies"), shipped_study_names()
    message = f"study file {text!r} does not exist"
    if names:
        stem = Path(text).name.removesuffix(".toml")
        close = difflib.get_close_matches(stem, names, n=3, cutoff=0.6)
        if close:
            message += f"; did you mean {' or '.join(close)}?"
        message += f" (the shipped studies, by name: {', '.join(names)}; files in {folder})"
    raise StudyError(message)


def _executor_option(parser: Any, group: Any, default: str, text: str) -> None:
    """``--executor``: where a study's runs run (``--backend`` refused, pointing to it)."""
    group.add_argument(
        "--executor", choices=("dask", "processes", "serial"), default=default, help=text
    )
    refuse_backend(parser, LOOP_POINTER)


def _with_design(study: Any, path: Path, force: bool = False) -> Any:
    """The study with the gains of a design file (``smcvel-pin design``) in place of the
    options of its "smc" controllers (the design for the study's control period). Those
    controllers all become the same one: the first keeps the gains, the others are dropped
    (with a note on stderr) rather than run twice."""
    import dataclasses

    from ..design.files import check_design, load_design
    from ..studies import ControllerSpec

    s = study.settings
    design = load_design(path, s.controller_period if s.controller_period else s.step)
    if not force:
        check_design(design, path, robot=study.robot, study=study)
    smc = [c for c in study.controllers if c.type == "smc"]
    if not smc:
        raise SmcvelError(f"--gains {path}: the study has no smc controller to take them")
    first = smc[0].label
    specs = tuple(
        ControllerSpec(c.label, c.type, design.options()) if c.label == first else c
        for c in study.controllers
        if c.type != "smc" or c.label == first
    )
    if len(smc) > 1:
        dropped = ", ".join(c.label for c in smc[1:])
        print(
            f"--gains: the smc controllers would all run the design's gains: {first} does, "
            f"{dropped} dropped",
            file=sys.stderr,
        )
    return dataclasses.replace(study, controllers=specs)


def cmd_study_run(args: argparse.Namespace) -> int:
    from ..studies import load_study, run_study

    study = load_study(study_source(args.file))
    if args.gains is not None:
        study = _with_design(study, args.gains, args.force_gains)
    if args.loop is not None:
        study = dataclasses.replace(
            study, settings=dataclasses.replace(study.settings, loop=args.loop)
        )
    out = args.out if args.out is not None else Path("results/studies") / study.name
    check_output_dir(out, "--out")
    before = _sessions(out)
    try:
        result = run_study(
            study,
            out,
            executor=args.executor,
            workers=args.workers,
            scheduler=args.scheduler,
            logs=args.log_runs or (),
            limit=args.limit,
            progress=not args.quiet,
            timeout=args.timeout,
            flush_interval=args.flush_interval,
        )
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM (Terminated): the same handling
        terminated = isinstance(exc, Terminated)
        word = "terminated" if terminated else "interrupted"
        print(f"{word}: {_saved(out, before)}", file=sys.stderr)
        return 143 if terminated else 130
    print(result.text())
    return 0


def _sessions(out: Any) -> int:
    """Sessions recorded in a study's folder (0: none yet, or no study there)."""
    from ..studies.store import read_metadata

    try:
        return len(read_metadata(out)["sessions"])
    except Exception:
        return 0


def _saved(out: Any, before: int) -> str:
    """What an interrupted session kept, from the entry it wrote as it stopped (none when
    it stopped before its first run: then what earlier sessions kept)."""
    from ..studies.store import read_metadata

    try:
        meta = read_metadata(out)
        sessions, total = meta["sessions"], meta["plan"]["n_runs"]
    except Exception:  # stopped before the folder was set up
        return f"nothing was saved in {out}/; run the same command again to start"
    resume = "; run the same command again to resume"
    if len(sessions) <= before:
        finished = sessions[-1]["finished"] if sessions else 0
        return f"no run finished in this session ({finished} of {total} saved in {out}/){resume}"
    session = sessions[-1]
    ran, finished = session["ran"], session["finished"]
    if finished >= total:
        return f"all {total} runs are saved in {out}/ (the last {ran} in this session)"
    if not ran:
        return f"no run finished in this session ({finished} of {total} saved in {out}/){resume}"
    return f"{ran} finished run(s) saved in {out}/ ({finished} of {total} in all){resume}"


def cmd_study_report(args: argparse.Namespace) -> int:
    from ..studies import report_study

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
    from ..data import shipped_study_names

    st = sub.add_parser(
        "study",
        help="robustness studies: grids and Monte Carlo over the uncertainty, on Dask",
        description="Run a study defined in a TOML file, or a shipped study by name ("
        + ", ".join(shipped_study_names())
        + "), into a resumable Parquet dataset, or report on one.",
    )
    ss = st.add_subparsers(dest="study_command", required=True)
    r = ss.add_parser("run", help="run a study's missing runs", formatter_class=formatter)
    r.add_argument("file", help="a study .toml file, or a shipped study's name")
    r.add_argument(
        "--out", type=Path, default=None, help="output folder (default: results/studies/<name>)"
    )
    _executor_option(r, r, "dask", "where the runs run")
    r.add_argument(
        "--loop",
        choices=("auto", "python", "native", "hybrid"),
        default=None,
        help="how each run is stepped, instead of the study's [settings] loop (every loop "
        "gives the same rows; default: the study's)",
    )
    r.add_argument(
        "--gains", type=Path, default=None, help="a design.json: its gains for the smc controllers"
    )
    r.add_argument(
        "--force-gains",
        action="store_true",
        help="with --gains: use a design made for another robot or uncertainty set",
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
    p.add_argument(
        "--controller",
        default=None,
        help="the compensated controller (default: smc, else the study's last one)",
    )
    p.add_argument(
        "--baseline", default=None, help="what it is compared with (default: id, if it ran)"
    )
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
    text = text.strip()  # a negative number's mark (see args.negative_values)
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
    from ..design import Tube, design_study, design_text, run_design
    from ..studies import StudySettings, load_study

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
        study = load_study(study_source(args.study))
        if args.locked_joints:
            study = dataclasses.replace(study, locked_joints=args.locked_joints)
    else:
        settings = StudySettings(step=args.step, duration=args.duration)
        study = design_study(
            args.robot,
            motor_spread=args.motor_spread,
            settings=settings,
            locked_joints=args.locked_joints,
            **ranges,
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
        switching=args.switching,
        bandwidth=args.bandwidth,
        max_delta=args.max_delta,
        law=args.law,
    )
    print(design_text(run))
    if args.verify:
        from ..design import verification_table, verify_designs

        result = verify_designs(
            run.designs,
            study,
            args.out / "verify",
            plants=args.verify,
            executor=args.executor,
            workers=args.workers,
            progress=not args.quiet,
            initial_current=args.initial_current,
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
    u = OptionGroup(d.add_argument_group("uncertainty set (ranges low:high, or a study file)"))
    u.add_argument("--robot", default="dd3dof", help="the arm")
    u.add_argument(
        "--locked-joints",
        type=joint_names,
        default=(),
        metavar="J1,J2",
        help="joints of the robot held at zero and removed from the model, comma-separated "
        "(default: none)",
    )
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
    t = OptionGroup(d.add_argument_group("bounds (eq. 33)"))
    t.add_argument("--tube-velocity", type=positive, default=0.05, help="|e_j| bound [rad/s]")
    t.add_argument("--tube-position", type=positive, default=0.01, help="|xi_j| bound [rad]")
    t.add_argument("--tube-acceleration", type=nonnegative, default=3.0, help="[rad/s^2]")
    t.add_argument("--samples", type=positive_int, default=48, help="plants sampled")
    t.add_argument("--seed", type=nonnegative_int, default=0, help="seed of the sampling")
    g = OptionGroup(d.add_argument_group("gains"))
    g.add_argument(
        "--controller-period", type=positive, nargs="+", default=[1e-5], help="Tc [s], one or more"
    )
    g.add_argument("--margin", type=positive, default=1.2, help="alpha, beta, gamma / bounds")
    g.add_argument("--gain-margin", type=positive, default=2.0, help="loop gain margin (ratio)")
    g.add_argument("--phase-margin", type=nonnegative, default=20.0, help="loop phase margin [deg]")
    g.add_argument("--surface", type=_surface, default="auto", help="C [1/s] or auto")
    g.add_argument(
        "--switching",
        choices=sorted(set(SWITCHING_FUNCTIONS) - {"sign"}),  # sign has no layer to design
        default="sat",
        help="phi of the design: the saturation, for which the design is exact, or the "
        "paper's eq. 56",
    )
    g.add_argument(
        "--law",
        choices=("reduced", "theorem"),
        default="reduced",
        help="u_sl of the design: reduced (u_sl = delta u_sl) or theorem (the law Theorem "
        "1's proof covers; never the printed law, unstable inside any layer)",
    )
    g.add_argument(
        "--bandwidth",
        type=positive,
        default=None,
        help="w [rad/s]: Kv = 2w, Ki = w^2, C = 2w (default: the paper's Kv, Ki, --surface)",
    )
    g.add_argument(
        "--max-delta", type=positive, default=None, help="widest delta [rad/s] (default: none)"
    )
    o = OptionGroup(d.add_argument_group("output and verification"))
    o.add_argument("--out", type=Path, default=DESIGN_OUT, help="output folder")
    o.add_argument("--no-figure", action="store_true", help="skip design_loop.png")
    o.add_argument("--verify", type=positive_int, default=None, metavar="N", help="plants")
    _executor_option(d, o, "processes", "where the verification's runs run")
    o.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        help=f"worker processes (default: the {os.cpu_count() or 1} cores)",
    )
    o.add_argument(
        "--initial-current",
        choices=INITIAL_CURRENTS,
        default="holding",
        help="motor currents at t = 0 in the verification's trips: holding (the arm held "
        "still by its motors) or zero (released at t = 0)",
    )
    o.add_argument("--quiet", action="store_true", help="no progress bar")
    d.set_defaults(func=cmd_design)
