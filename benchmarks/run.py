#!/usr/bin/env python3
"""Per-call compute time of the controllers, the plant and the closed loop (``make bench``).

    python benchmarks/run.py [--robots dd3dof ur5 panda] [--scenarios NAME ...]
                             [--calls 100000] [--json FILE] [--compare OLD.json]
                             [--quick] [--list] [--load FILE]

Times every scenario of :mod:`benchmarks.scenarios` (``--list``) on each robot as ratios to
bare rnea/aba calls measured in the same interleaved rounds (:mod:`benchmarks.measure`),
prints a table, and with ``--json`` writes pyperf's JSON (``python -m pyperf compare_to
A.json B.json`` works on it); ``--compare`` reads such a file or one of the harness before
the restructure. ``--quick`` is a smoke test of seconds: it judges no target. A bad option
prints one line and exits with status 2. See benchmarks/README.md.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

if __name__ == "__main__" and not __package__:  # run as a script: import the harness
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.config import DEFAULT_ROBOTS, QUICK, BenchConfig, BenchError
from benchmarks.measure import check_robots, run_benchmark
from benchmarks.report import format_comparison, format_report, read_report, write_report
from benchmarks.scenarios import SCENARIOS, resolve
from smcvel_pin import SmcvelError, robot_names

PROG = "run.py"


class UsageError(Exception):
    """A bad command line (one line, exit status 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors, raised (not printed) so that main() returns 2."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(message)


def _integer(minimum: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not allowed: it must be an integer >= {minimum}"
            )
        return value

    return parse


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: it must be a number > 0 [s]")
    return value


def _names(values: Sequence[str] | None) -> tuple[str, ...] | None:
    if values is None:
        return None
    return tuple(x for v in values for x in v.split(",") if x)


def build_parser() -> argparse.ArgumentParser:
    d = BenchConfig()
    p = _Parser(
        prog=PROG,
        description="Per-call compute time of the ID and SMC controllers, the plant and the "
        "closed loop, as ratios to bare rnea/aba calls measured in the same run.",
    )
    add = p.add_argument
    add(
        "--robots",
        nargs="+",
        metavar="NAME",
        help=f"robots, space- or comma-separated (default: {','.join(DEFAULT_ROBOTS)}; "
        f"known: paper, {', '.join(robot_names())})",
    )
    add(
        "--scenarios",
        nargs="+",
        metavar="NAME",
        help="scenarios (default: the default ones; the rnea and aba floors always run); --list",
    )
    add("--exclude", nargs="+", metavar="NAME", help="scenarios to leave out (e.g. paper_trip)")
    add("--calls", type=_integer(1), metavar="N", help=f"timed calls per scenario ({d.calls})")
    add("--batch", type=_integer(1), metavar="N", help=f"calls per timed batch ({d.batch})")
    add("--block", type=_integer(1), metavar="N", help=f"batches per round ({d.block})")
    add("--warmup", type=_integer(0), metavar="N", help=f"warm-up calls ({d.warmup})")
    add("--step", type=_seconds, metavar="H", help=f"integration step h [s] ({d.step:g})")
    add(
        "--trip-duration",
        type=_seconds,
        metavar="T",
        help=f"simulated time of one closed-loop trip [s] ({d.trip_duration:g})",
    )
    add(
        "--trip-repeats",
        type=_integer(1),
        metavar="N",
        help="closed-loop trips per robot (default: enough for --calls steps, >= 10)",
    )
    add(
        "--paper-trip-duration",
        type=_seconds,
        metavar="T",
        help=f"simulated time of the paper trip [s] ({d.paper_trip_duration:g})",
    )
    add(
        "--paper-trip-repeats",
        type=_integer(1),
        metavar="N",
        help=f"timed runs of the paper trip ({d.paper_trip_repeats})",
    )
    add("--seed", type=_integer(0), metavar="N", help="seed of the random states")
    add("--json", metavar="FILE", help="write the report (pyperf JSON), atomically")
    add(
        "--load",
        metavar="FILE",
        help="measure nothing: print the table of a saved report (with --compare, compare it)",
    )
    add(
        "--compare",
        metavar="OLD.json",
        help="print new/old ratios against an earlier report (this harness' or the old one's)",
    )
    add(
        "--quick",
        action="store_true",
        help="smoke test of seconds (paper arm, a few hundred calls, no paper trip): "
        "measures nothing, judges no target",
    )
    add("--quiet", action="store_true", help="no progress messages on stderr")
    add("--list", action="store_true", help="list the scenarios and exit")
    return p


def config_from_args(args: argparse.Namespace) -> BenchConfig:
    """The :class:`BenchConfig` of parsed options (--quick first; explicit options win)."""
    base: dict[str, Any] = dict(QUICK) if args.quick else {}
    opts = {
        "robots": _names(args.robots),
        "scenarios": _names(args.scenarios),
        "exclude": _names(args.exclude),
        "calls": args.calls,
        "batch": args.batch,
        "block": args.block,
        "warmup": args.warmup,
        "step": args.step,
        "trip_duration": args.trip_duration,
        "trip_repeats": args.trip_repeats,
        "paper_trip_duration": args.paper_trip_duration,
        "paper_trip_repeats": args.paper_trip_repeats,
        "seed": args.seed,
    }
    base.update({k: v for k, v in opts.items() if v is not None})
    paper = {"paper_trip", "paper_trip_native"}
    if args.scenarios and paper & set(base["scenarios"]) and args.exclude is None:
        base["exclude"] = ()  # asked for by name: --quick does not drop it
    return BenchConfig(**base)


def list_scenarios() -> str:
    lines = []
    for name, s in SCENARIOS.items():
        flag = "" if s.default else "  (not run by default)"
        only = f"  ({', '.join(s.robots)} only)" if s.robots else ""
        lines.append(f"{name:<12} {s.kind:<5} vs {s.floor:<9} {s.label}{only}{flag}")
    return "\n".join(lines)


def _error(message: str) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return 2


def main(argv: Sequence[str] | None = None) -> int:
    """Run the harness; 0 on success, 2 on a user error (one line on stderr).

    The targets do not change the status: they are reported, never asserted.
    """
    try:
        args = build_parser().parse_args(argv)
    except UsageError as exc:
        return _error(str(exc))
    if args.list:
        print(list_scenarios())
        return 0
    try:
        cfg = config_from_args(args)
        check_robots(cfg.robots)
        resolve(cfg)
        old = read_report(args.compare) if args.compare else None
        saved = read_report(args.load) if args.load else None
    except BenchError as exc:
        return _error(str(exc))
    if saved is not None:
        print(format_report(saved.data))
        if old is not None:
            print()
            print(format_comparison(saved.data, old.data, str(args.compare)))
        return 0

    def log(msg: str) -> None:
        if not args.quiet:
            print(msg, file=sys.stderr, flush=True)

    try:
        report = run_benchmark(cfg, log)
    except (BenchError, SmcvelError) as exc:
        return _error(str(exc))
    print(format_report(report.data))
    if old is not None:
        print()
        print(format_comparison(report.data, old.data, str(args.compare)))
    if args.json:
        try:
            path = write_report(args.json, report)
        except OSError as exc:
            return _error(f"--json {args.json}: {exc}")
        print(f"\nJSON report (pyperf format): {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
