#!/usr/bin/env python3
"""Why the harness interleaves by hand: the spread of one ratio, pyperf vs interleaved.

    python benchmarks/interleave_check.py [--repeats 8] [--calls 1000000]
                                          [--pyperf-args="--fast"] [--json FILE]

Measures the same ratio, SMC controller step / rnea on the paper arm (the same scenario
code as ``run.py``), ``--repeats`` times in two ways, alternately:

- *pyperf, sequential*: a ``pyperf.Runner`` script with the two benchmarks
  (``bench_time_func``), pyperf's worker processes, calibration and warm-ups; the ratio is
  the quotient of the two medians. pyperf runs one benchmark after the other, each in its
  own processes: the two are never measured at the same time;
- *interleaved*: ``run.py``'s rounds (``--calls`` timed calls per scenario), the ratio the
  median of the per-round ratios.

It prints each repeat's ratios, then per method the median, the range and the relative
spread (max − min) / median over the repeats. On a quiet, tuned machine the two agree;
on a shared one a slow spell that falls on one of pyperf's two benchmarks moves its ratio,
while it hits both sides of an interleaved round alike.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

if __name__ == "__main__" and not __package__:  # run as a script: import the harness
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

WORKER_FLAG = "--pyperf-worker"
PAIR = ("rnea", "smc_step")


def pyperf_worker() -> None:
    """The pyperf script (run with ``--pyperf-worker`` and pyperf's own options)."""
    import pyperf

    from benchmarks.config import BenchConfig
    from benchmarks.scenarios import SCENARIOS, Timed, load_setup

    sys.argv.remove(WORKER_FLAG)
    runner = pyperf.Runner(program_args=(sys.argv[0], WORKER_FLAG))
    rs = load_setup("dd3dof", seed=BenchConfig().seed)
    for name in PAIR:
        item = SCENARIOS[name].build(rs, BenchConfig())
        assert isinstance(item, Timed)

        def time_func(loops: int, item: Timed = item) -> float:
            item.reset()
            t0 = time.perf_counter()
            item.run(loops)
            return time.perf_counter() - t0

        runner.bench_time_func(name, time_func)


def pyperf_ratio(pyperf_args: list[str]) -> dict[str, Any]:
    """One pyperf run of the pair in a subprocess: the medians [s] and their ratio."""
    import pyperf

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "pair.json"
        cmd = [sys.executable, str(Path(__file__).resolve()), WORKER_FLAG, "--quiet"]
        t0 = time.perf_counter()
        subprocess.run([*cmd, *pyperf_args, "-o", str(out)], check=True, stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        suite = pyperf.BenchmarkSuite.load(str(out))
    med = {name: suite.get_benchmark(name).median() for name in PAIR}
    return {"ratio": med["smc_step"] / med["rnea"], "median_s": med, "wall_s": wall}


def interleaved_ratio(calls: int) -> dict[str, Any]:
    """One interleaved measurement of the pair (run.py's rounds): the per-round ratio."""
    from benchmarks.config import BenchConfig
    from benchmarks.measure import run_benchmark
    from benchmarks.report import find

    cfg = BenchConfig(robots=("dd3dof",), scenarios=("smc_step",), calls=calls)
    t0 = time.perf_counter()
    data = run_benchmark(cfg).data
    wall = time.perf_counter() - t0
    smc, rnea = find(data, "dd3dof", "smc_step"), find(data, "dd3dof", "rnea")
    assert smc is not None and rnea is not None
    med = {"rnea": rnea["median_us"] / 1e6, "smc_step": smc["median_us"] / 1e6}
    return {"ratio": smc["ratio"]["rnea"], "median_s": med, "wall_s": wall}


def summary(ratios: list[float]) -> dict[str, float]:
    med = statistics.median(ratios)
    return {
        "median": med,
        "min": min(ratios),
        "max": max(ratios),
        "spread": (max(ratios) - min(ratios)) / med,
        "cv": statistics.stdev(ratios) / statistics.mean(ratios) if len(ratios) > 1 else 0.0,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="interleave_check.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--repeats", type=int, default=8, help="measurements per method (8)")
    p.add_argument("--calls", type=int, default=1_000_000, help="interleaved calls (1e6)")
    p.add_argument("--pyperf-args", default="--fast", help="pyperf options ('--fast')")
    p.add_argument("--json", type=Path, help="write the figures here")
    args = p.parse_args(argv)
    if args.repeats < 2 or args.calls < 1:
        print("interleave_check.py: error: --repeats must be >= 2, --calls >= 1", file=sys.stderr)
        return 2
    pyperf_args = shlex.split(args.pyperf_args)
    rows: list[dict[str, Any]] = []
    print(f"SMC controller step / rnea on dd3dof, {args.repeats} repeats; pyperf {pyperf_args}")
    print(f"{'#':>2}  {'pyperf':>7} {'wall s':>6}  {'interl.':>7} {'wall s':>6}  load")
    for i in range(args.repeats):
        a = pyperf_ratio(pyperf_args)
        b = interleaved_ratio(args.calls)
        load = os.getloadavg()[0]
        rows.append({"pyperf": a, "interleaved": b, "load_1min": load})
        print(
            f"{i + 1:>2}  {a['ratio']:>7.3f} {a['wall_s']:>6.1f}  {b['ratio']:>7.3f} "
            f"{b['wall_s']:>6.1f}  {load:.2f}",
            flush=True,
        )
    out = {
        method: summary([r[method]["ratio"] for r in rows]) for method in ("pyperf", "interleaved")
    }
    for method, s in out.items():
        print(
            f"{method:<12} median {s['median']:.3f}, range {s['min']:.3f} - {s['max']:.3f}, "
            f"spread (max-min)/median {100 * s['spread']:.1f} %, CV {100 * s['cv']:.1f} %"
        )
    if args.json is not None:
        args.json.write_text(json.dumps({"repeats": rows, "summary": out}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    if WORKER_FLAG in sys.argv:
        pyperf_worker()
    else:
        sys.exit(main())
