"""``smcvel-pin info | viz``: a robot's description, replays of saved logs."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from .._io import check_output_file
from ..exceptions import InvalidInputError
from ..model.robots import robot_names
from .args import joint_names, positive


def cmd_info(args: argparse.Namespace) -> int:
    from ..model.robots import load_robot
    from ..sim import native

    if args.positional_robot is not None:
        raise InvalidInputError(
            f"info takes the robot as --robot, as every command: smcvel-pin info --robot "
            f"{args.positional_robot}"
        )
    print(load_robot(args.robot, locked_joints=args.locked_joints).summary())
    print("robots: " + ", ".join(robot_names()) + " (or a .urdf file)")
    print(native.describe())
    return 0


def cmd_viz(args: argparse.Namespace) -> int:
    from ..sim.log import SimulationLog

    if args.html is not None:
        live = [
            f
            for f, on in (
                ("--speed", args.speed != 1.0),
                ("--wait", args.wait),
                ("--zmq-url", args.zmq_url is not None),
            )
            if on
        ]
        if live:
            raise InvalidInputError(
                f"{', '.join(live)}: for the live viewer, not --html (its page has its own "
                "play controls; --once plays it once)"
            )
        check_output_file(args.html, "--html")
    log = SimulationLog.load(args.log)
    robot: Any = args.robot
    if args.locked_joints:
        from ..model.robots import load_robot

        logged = str(getattr(log, "robot_name", "") or "dd3dof")
        robot = load_robot(robot or logged, locked_joints=args.locked_joints)
    if args.html is not None:
        from ..viz.html import export_log_html

        path = export_log_html(
            log,
            args.html,
            robot=robot,
            fps=args.fps,
            ghost=args.ghost,
            trail=args.trail,
            loop=not args.once,
        )
        print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")
        if args.open:
            import webbrowser

            webbrowser.open(path.resolve().as_uri(), new=2)
        return 0
    from ..viz.meshcat import replay_log

    try:
        replay_log(
            log,
            robot=robot,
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


def add_parsers(sub: Any, defaults: Any) -> None:
    """The ``info`` and ``viz`` subcommands."""
    i = sub.add_parser("info", help="describe a robot model", formatter_class=defaults)
    i.add_argument("--robot", default="dd3dof", help="a robot name or a .urdf file")
    i.add_argument(
        "--locked-joints",
        type=joint_names,
        default=(),
        metavar="J1,J2",
        help="joints held at zero and removed from the model, comma-separated (default: none)",
    )
    # the robot as a word, as before --robot: refused with a pointer (cmd_info)
    i.add_argument("positional_robot", nargs="?", default=None, help=argparse.SUPPRESS)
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
    v.add_argument(
        "--locked-joints",
        type=joint_names,
        default=(),
        metavar="J1,J2",
        help="joints of the arm held at zero and removed from the model, comma-separated, as "
        "in the run that wrote the log (default: none)",
    )
    v.add_argument("--html", type=Path, default=None, help="write an offline HTML replay and exit")
    v.add_argument("--speed", type=positive, default=1.0, help="replay speed factor")
    v.add_argument("--fps", type=positive, default=30.0, help="frames per second")
    v.add_argument("--no-ghost", dest="ghost", action="store_false", help="no reference ghost")
    v.add_argument("--no-trail", dest="trail", action="store_false", help="no tool trails")
    v.add_argument("--open", action="store_true", help="open the page in the web browser")
    v.add_argument("--wait", action="store_true", help="wait for a browser before replaying")
    v.add_argument(
        "--once",
        action="store_true",
        help="exit after the replay (default: hold); with --html, a page that plays once",
    )
    v.add_argument("--zmq-url", default=None, help="use a running meshcat server at this address")
    v.set_defaults(func=cmd_viz)
