#!/usr/bin/env python3
"""The benchmarks of smcvel-pin (``make bench``, ``make bench-quick``).

    python benchmarks/run.py [SCENARIO ...] [--quick] [--rounds N] [--trip T]
                             [--json FILE] [--figure FILE] [--docs] [--list]
    python benchmarks/run.py montecarlo [--limit N] [--executor dask] [--study FILE]

Runs the scenarios (default: all but the opt-in ``montecarlo``; ``--list``), measuring
their probes in interleaved rounds: in every round each probe gives one value, in an order
that rotates, so that a slow spell of the shared machine hits both sides of a ratio alike;
a ratio is the median over the rounds of the two sides' quotient in the same round (the
``interleave`` scenario prints what measuring them one after the other, as pyperf does,
would spread). Then the scenarios that measure themselves (the paper trip, memory). It
writes pyperf's JSON and the figure, prints a table and one line per current target, met
or not. The targets are reported, never asserted: the exit status is 0 unless the command
line is wrong (2).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

if __name__ == "__main__" and not __package__:  # run as a script: import the harness
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import smcvel_pin
from benchmarks import report
from benchmarks.scenarios import QUICK, SCENARIOS, Bench, Config, Probe, Unavailable

DOCS_FIGURE = Path(__file__).resolve().parent.parent / "docs" / "figures" / "benchmarks.png"


def chosen(names: Sequence[str], quick: bool) -> list[str]:
    """The scenarios to run, in registry order (unknown names: ValueError naming them)."""
    unknown = [n for n in names if n not in SCENARIOS]
    if unknown:
        raise ValueError(f"unknown scenario {unknown[0]!r}; known: {', '.join(SCENARIOS)}")
    if names:
        return [n for n in SCENARIOS if n in names]
    return [n for n, s in SCENARIOS.items() if (s.quick if quick else s.default)]


def measure(
    cfg: Config, names: Sequence[str], log: Callable[[str], None] = print
) -> dict[str, Any]:
    """Run the scenarios ``names``: the probes' values per round [s], the once-figures, what
    was skipped and why, and the targets."""
    bench = Bench(cfg, log)
    probes: dict[str, Probe] = {}
    skipped: dict[str, str] = {}
    for name in (n for n in names if not SCENARIOS[n].once):
        try:
            for p in SCENARIOS[name].fn(bench):
                probes.setdefault(p.name, p)  # one probe of a name (the largest arm's, say)
        except Unavailable as exc:
            skipped[name] = str(exc)
            log(str(exc))
    plist = list(probes.values())
    values: dict[str, list[float]] = {p.name: [] for p in plist}
    if plist:
        log(f"{len(plist)} probes, {cfg.rounds} interleaved rounds (trips of {cfg.trip:g} s)...")
        for p in plist:  # warm-up, untimed
            p.sample()
        t0 = time.perf_counter()
        for r in range(cfg.rounds):
            shift = r % len(plist)
            for p in plist[shift:] + plist[:shift]:
                values[p.name].append(p.sample())
        log(f"rounds done in {time.perf_counter() - t0:.0f} s")
    figures: dict[str, Any] = {}
    for name in (n for n in names if SCENARIOS[n].once):
        try:
            figures[name] = SCENARIOS[name].fn(bench)
        except Unavailable as exc:
            skipped[name] = str(exc)
            log(str(exc))
    targets = report.evaluate(values, skipped, names, bench.largest, figures)
    nv = {n.split("/")[0]: bench.robot(n.split("/")[0]).nominal.nv for n in values}
    return {"values": values, "figures": figures, "skipped": skipped, "targets": targets,
            "largest": bench.largest, "nv": nv}  # fmt: skip


def benchmarks_of(out: dict[str, Any]) -> list[Any]:
    """pyperf benchmarks of a run: the probes, the paper trip's walls and peak RSS."""
    system = report.system_metadata()
    benches = [report.benchmark(k, v, system) for k, v in out["values"].items()]
    for loop, f in out["figures"].get("paper_trip", {}).items():
        benches.append(report.benchmark(f"dd3dof/paper_trip_{loop}", f["walls_s"], system))
    for loop, f in out["figures"].get("memory", {}).items():
        benches.append(
            report.benchmark(f"dd3dof/peak_rss_{loop}", [f["peak_rss_mb"] * 2**20], system, "byte")
        )
    mc = out["figures"].get("montecarlo")
    if mc is not None:
        benches.append(
            report.benchmark("montecarlo/run_step", [mc["per_run_step_us"] / 1e6], system)
        )
        benches.append(report.benchmark("montecarlo/wall", [mc["end_to_end_s"]], system))
        mb = mc["peak_tree_rss_mb"] * 2**20
        benches.append(report.benchmark("montecarlo/peak_tree_rss", [mb], system, "byte"))
    return benches


def positive(kind: type) -> Callable[[str], Any]:
    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            value = 0
        if not value > 0:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not allowed: it must be a {kind.__name__} > 0"
            )
        return value

    return parse


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="run.py", description=__doc__.split("\n\n")[0])
    add, d, q = p.add_argument, Config(), QUICK
    add("scenarios", nargs="*", metavar="SCENARIO", help="what to run (default: all but opt-in)")
    add(
        "--quick", action="store_true", help="paper arm, 5 rounds, native paper trip once (< 1 min)"
    )
    add("--rounds", type=positive(int), help=f"interleaved rounds ({d.rounds}; quick {q.rounds})")
    add("--trip", type=positive(float), help=f"a timed trip [s] ({d.trip:g}; quick {q.trip:g})")
    add("--json", metavar="FILE", help="pyperf JSON (default results/bench[-quick].json)")
    add("--figure", metavar="FILE", help="PNG figure (default results/bench[-quick].png)")
    add("--docs", action="store_true", help="also write the figure to docs/figures/")
    add("--study", help="montecarlo: a study file or shipped name (montecarlo_1000)")
    add("--limit", type=positive(int), help="montecarlo: only the first N runs (all)")
    add("--executor", choices=("dask", "processes", "serial"), help="montecarlo: (dask)")
    add("--list", action="store_true", help="list the scenarios and exit")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run, write the JSON and the figure, print the table and the target lines; 0, or 2
    for a bad command line (one line on stderr)."""
    args = parser().parse_args(argv)
    if args.list:
        for s in SCENARIOS.values():
            print(f"{s.name:<12} {s.doc}" + ("" if s.default else "  (opt-in)"))
        return 0
    opts = {k: getattr(args, k) for k in ("rounds", "trip", "study", "limit", "executor")}
    cfg = replace(QUICK if args.quick else Config(), **{k: v for k, v in opts.items() if v})
    try:
        names = chosen(args.scenarios, args.quick)
        if "montecarlo" in names:  # a bad study file fails now, not after the rounds
            from smcvel_pin.studies import load_study

            load_study(cfg.study)
    except (ValueError, smcvel_pin.SmcvelError) as exc:
        print(f"run.py: error: {exc}", file=sys.stderr)
        return 2
    stem = "results/bench" + "-quick" * args.quick + "".join(f"-{n}" for n in args.scenarios)
    m = report.machine()
    out = measure(cfg, names, lambda msg: print(msg, file=sys.stderr, flush=True))
    info = {"format": report.FORMAT, "machine": m, "config": {**asdict(cfg), "scenarios": names},
            "step": cfg.step, "trip": cfg.trip, "rounds": cfg.rounds, "nv": out["nv"],
            "load_average_end": report.machine()["load_average"],
            "medians_us": report.medians_us(out["values"]),
            **{k: out[k] for k in ("figures", "skipped", "targets", "largest")}}  # fmt: skip
    benches, written = benchmarks_of(out), []
    if benches:  # pyperf's suite holds one benchmark at least (make profile has none)
        written.append(report.write_json(args.json or f"{stem}.json", benches, info))
    if out["values"]:
        figures = [Path(args.figure or f"{stem}.png"), *([DOCS_FIGURE] * args.docs)]
        report.figure(out["values"], info, figures)
        written += figures
        print(report.table(out["values"]))
    for line in report.once_lines(out["figures"]):
        print(line)
    files = ", ".join(map(str, written)) or "no file"
    print(f"machine: {m['cpu']}, {m['cores']} cores, load {m['load_average']} at start, "
          f"{info['load_average_end']} at end; wrote {files}")  # fmt: skip
    for t in out["targets"]:
        print(report.target_line(t))
    return 0


if __name__ == "__main__":
    sys.exit(main())
