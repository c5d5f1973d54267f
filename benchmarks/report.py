"""Reports: pyperf's JSON with the harness' figures, the table, the targets and comparisons.

A report file is a pyperf benchmark suite (``pyperf.BenchmarkSuite``): one benchmark per
robot and scenario, named ``"<robot>/<scenario>"``, whose runs are the rounds of the
interleaved measurement (values: per-call times [s] of the timed batches; ``loops`` = calls
per batch) or the trips (values: wall time per step [s]), with pyperf's system metadata
(CPU, Python, platform, load, ...). So ``python -m pyperf stats|hist|compare_to`` work on it
directly. The ratios to the floors, measured per round, are in each benchmark's metadata
(``ratio_rnea``, ``ratio_aba``, ``ratio_rnea_aba``), and every derived figure of the harness
(per-round medians, trips, the paper trip, its memory, the targets) in one extra top-level
key, ``"smcvel_bench"``, which pyperf ignores. The medians and percentiles are pyperf's.

:func:`read_report` also reads the report of the harness before the restructure ("smcvel-pin
bench 1", see :mod:`benchmarks.legacy`), so that ``--compare`` can state before/after ratios.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pyperf

from .config import MEASUREMENT_CALLS, BenchError

#: Format tag of the harness' figures (the ``smcvel_bench`` key of the pyperf JSON).
REPORT_FORMAT = "smcvel-pin bench 2"
#: The top-level key of the pyperf JSON that holds them.
EXTRAS_KEY = "smcvel_bench"
#: Targets of the issue: ratios measured in one run (reported, never asserted).
SMC_TARGET = 4.0  # SMC controller step / rnea
LOOP_TARGET = 4.0  # closed-loop step / (rnea + aba)
#: Closed-loop step / (rnea + aba), new over old: at most 5 % slower than before.
REGRESSION_TARGET = 1.05
NATIVE_FLOOR_TARGET = 1.5  # closed-loop step (native) / C++ floor loop
NATIVE_SPEEDUP_TARGET = 0.3  # closed-loop step (native) / closed-loop step (Python)
NATIVE_TRIP_SHARE = 0.2  # paper trip on the native loop: wall <= 0.2 x its duration (0.8 s)
#: pyperf metadata left out: ``mem_max_rss`` would be the harness' RSS, not a benchmark's.
_DROPPED_METADATA = ("mem_max_rss", "name", "unit")


@dataclass
class Report:
    """A report: the harness' figures (``data``, JSON-friendly) and the pyperf benchmarks
    with the raw values (empty for a report of the old harness)."""

    data: dict[str, Any]
    benchmarks: list[pyperf.Benchmark] = field(default_factory=list)
    system: dict[str, Any] = field(default_factory=dict)

    def suite(self) -> pyperf.BenchmarkSuite:
        return pyperf.BenchmarkSuite(self.benchmarks)


# ====================================================================== pyperf
def system_metadata() -> dict[str, Any]:
    """pyperf's system metadata (CPU, Python, platform, load, timer...), plus the numpy and
    Pinocchio versions."""
    probe = pyperf.Run([1.0], metadata={"name": "probe", "unit": "second"}, collect_metadata=True)
    md = {k: v for k, v in probe.get_metadata().items() if k not in _DROPPED_METADATA}
    md.update(numpy_version=np.__version__, pinocchio_version=str(pin.__version__))
    return md


def benchmark_of(
    name: str,
    runs: Sequence[Sequence[float]],
    loops: int,
    metadata: dict[str, Any],
    system: dict[str, Any] | None = None,
    *,
    unit: str = "second",
) -> pyperf.Benchmark:
    """A pyperf benchmark: one run per list of values (each > 0; [s] for unit "second"),
    ``loops`` calls per value, ``metadata`` and the ``system`` metadata on every run."""
    common = {**(system or {}), **metadata, "name": name, "unit": unit, "loops": int(loops)}
    return pyperf.Benchmark(
        [pyperf.Run(list(v), metadata=common, collect_metadata=False) for v in runs if len(v)]
    )


def stats_of(bench: pyperf.Benchmark) -> dict[str, float | None]:
    """pyperf's median, p95, p99, mean, stdev and min of a benchmark, in [us]."""
    values = bench.get_values()
    if not values:
        return dict.fromkeys(("median_us", "p95_us", "p99_us", "mean_us", "stdev_us", "min_us"))
    us = 1e6
    return {
        "median_us": bench.median() * us,
        "p95_us": bench.percentile(95) * us,
        "p99_us": bench.percentile(99) * us,
        "mean_us": bench.mean() * us,
        "stdev_us": bench.stdev() * us if len(values) > 1 else None,
        "min_us": min(values) * us,
    }


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` to a temporary file beside ``path``, then rename it over ``path``."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return target


def write_report(path: str | Path, report: Report) -> Path:
    """Write the report as pyperf JSON (with the ``smcvel_bench`` key), atomically."""
    buf = io.StringIO()
    report.suite().dump(buf, compact=True)
    data = json.loads(buf.getvalue())
    data[EXTRAS_KEY] = report.data
    return write_text_atomic(path, json.dumps(data, separators=(",", ":")) + "\n")


def read_report(path: str | Path) -> Report:
    """A report written by :func:`write_report`, or one of the old harness (converted)."""
    from .legacy import LEGACY_FORMAT, from_legacy

    try:
        text = Path(path).read_text(encoding="utf-8")
        data = json.loads(text)
    except (OSError, ValueError) as exc:
        raise BenchError(f"cannot read the report {str(path)!r}: {exc}") from exc
    if not isinstance(data, dict):
        raise BenchError(f"{str(path)!r} is not a benchmark report (not a JSON object)")
    if isinstance(data.get(EXTRAS_KEY), dict) and data[EXTRAS_KEY].get("format") == REPORT_FORMAT:
        try:
            benches = pyperf.BenchmarkSuite.loads(text).get_benchmarks()
        except (ValueError, KeyError, TypeError) as exc:
            raise BenchError(f"{str(path)!r}: its pyperf part is not valid: {exc}") from exc
        return Report(data[EXTRAS_KEY], list(benches))
    if data.get("format") == LEGACY_FORMAT:
        return Report(from_legacy(data))
    raise BenchError(
        f"{str(path)!r} is not a report of this harness ({REPORT_FORMAT!r}) nor of the old one "
        f"({LEGACY_FORMAT!r}); for other pyperf files use python -m pyperf compare_to"
    )


# ====================================================================== targets
def find(data: dict[str, Any], robot: str, scenario: str) -> dict[str, Any] | None:
    for r in data.get("results", []):
        if r["robot"] == robot and r["scenario"] == scenario:
            return dict(r)
    return None


def _target(
    robot: str, name: str, text: str, value: float | None, limit: float, unit: str, *,
    smoke: bool, strict: bool = False,
) -> dict[str, Any]:  # fmt: skip
    met = None
    if value is not None and not smoke:
        met = bool(value < limit if strict else value <= limit)
    return {
        "robot": robot,
        "target": name,
        "description": text,
        "value": value,
        "limit": limit,
        "op": "<" if strict else "<=",
        "unit": unit,
        "met": met,
    }


def evaluate_targets(data: dict[str, Any]) -> list[dict[str, Any]]:
    """Where the run lands against the issue's targets: measured facts, never asserted.

    On a smoke run (``data["smoke"]``) the values are given but ``met`` is None: a smoke
    run measures nothing.
    """
    smoke = bool(data.get("smoke"))
    h_us = data["config"]["step"] * 1e6
    trip = data["config"]["trip_duration"]
    out: list[dict[str, Any]] = []
    for robot in data["robots"]:
        smc, loop = find(data, robot, "smc_step"), find(data, robot, "closed_loop")
        inner = find(data, robot, "inner_step")
        ratios = [
            ("smc_step_over_rnea", "SMC controller step / rnea", smc, "rnea", SMC_TARGET),
            (
                "closed_loop_over_rnea_aba",
                "closed-loop step (simulate) / (rnea + aba)",
                loop,
                "rnea+aba",
                LOOP_TARGET,
            ),
            (
                "inner_step_over_rnea_aba",
                "bare inner step / (rnea + aba) (reference)",
                inner,
                "rnea+aba",
                LOOP_TARGET,
            ),
        ]
        for name, text, row, floor, limit in ratios:
            value = row["ratio"][floor] if row else None
            out.append(_target(robot, name, text, value, limit, "x", smoke=smoke))
        value = loop["median_us"] if loop else None
        text = f"closed-loop step ({trip:g} s trips) < h"
        out.append(_target(robot, "real_time", text, value, h_us, "us", smoke=smoke, strict=True))
        # the native loop: both sides are interleaved ratios to the same rounds' floors, so
        # their quotient is the ratio of the two, measured at the same times
        nat, cxx = find(data, robot, "closed_loop_native"), find(data, robot, "cxx_floor")
        if nat is not None:
            for name, text, other, limit in (
                ("native_over_cxx_floor", "closed-loop step (native) / C++ floor loop", cxx,
                 NATIVE_FLOOR_TARGET),
                ("native_over_python", "closed-loop step (native) / (Python)", loop,
                 NATIVE_SPEEDUP_TARGET),
            ):  # fmt: skip
                a = nat["ratio"]["rnea+aba"]
                b = other["ratio"]["rnea+aba"] if other is not None else None
                value = a / b if a is not None and b else None
                out.append(_target(robot, name, text, value, limit, "x", smoke=smoke))
    for row in data.get("results", []):
        o = row.get("once")
        if row["scenario"] == "paper_trip_native" and o:
            dur = o["duration_s"]
            text = f"{dur:g} s paper trip on the native loop, median wall of {o['repeats']} runs"
            limit = NATIVE_TRIP_SHARE * dur
            out.append(_target(row["robot"], "paper_trip_native_wall", text, o["wall_s"], limit,
                               "s", smoke=smoke))  # fmt: skip
            continue
        if row["scenario"] != "paper_trip" or not o:
            continue
        robot, dur = row["robot"], o["duration_s"]
        text = f"{dur:g} s paper trip step / (rnea + aba)"
        value = o["ratio_rnea_aba"]
        out.append(_target(robot, "paper_trip_over_rnea_aba", text, value, LOOP_TARGET, "x",
                           smoke=smoke))  # fmt: skip
        text = f"{dur:g} s paper trip, median wall of {o['repeats']} runs"
        t = _target(robot, "paper_trip_real_time", text, o["wall_s"], dur, "s", smoke=smoke,
                    strict=True)  # fmt: skip
        if t["met"] is not None:
            t["met"] = bool(o["faster_than_real_time"])
        out.append(t)
    return out


# ====================================================================== text
def _f(x: float | None, fmt: str = ".2f") -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def _verdict(t: dict[str, Any]) -> str:
    unit = "" if t["unit"] == "x" else " " + t["unit"]
    mark = {True: "met    ", False: "NOT met", None: "n/a    "}[t["met"]]
    return (
        f"  [{mark}] {t['robot']:<7} {t['description']}: {_f(t['value'])} {t['op']} "
        f"{t['limit']:g}{unit}"
    )


def format_report(data: dict[str, Any]) -> str:
    """The readable table: machine, per-call figures and ratios, trips, paper trip, targets."""
    m, c = data["machine"], data["config"]
    env = " ".join(f"{k}={v}" for k, v in m.get("env", {}).items())
    lines = [
        "smcvel-pin bench: per-call compute time [us], ratios to the floors of the same round",
        f"machine: {m['cpu']}, {m['cores']} cores ({m['usable_cores']} usable), {m['platform']}",
        f"         Python {m['python']}, numpy {m['numpy']}, pinocchio {m['pinocchio']}"
        + (f", {env}" if env else ""),
        f"         load average {m.get('load_average')} at start, "
        f"{data.get('load_average_end')} at end",
        f"run:     {data['created']}, {data['elapsed_s']:.0f} s; per scenario {c['rounds']} "
        f"rounds x {c['block']} batches x {c['batch']} calls (>= {c['calls']}),",
        f"         warm-up {c['warmup']} calls; timer+loop overhead "
        f"{data['timer_overhead_us']['start'] * 1000:.0f} ns/call (included in all figures)",
        f"         closed loop: simulate() of the SMC loop, {c['trip_repeats']} trips of "
        f"{c['trip_duration']:g} s at h = {c['step']:g} s (figures: wall time / steps per trip)",
    ]
    if data.get("smoke"):
        lines.append(
            f"SMOKE RUN ({c['calls']} calls per scenario, fewer than {MEASUREMENT_CALLS}, or "
            "--quick): it checks the instrument and measures nothing; no target is judged."
        )
    lines.append("")
    head = (
        f"{'robot':<7} {'nv':>2}  {'scenario':<31} {'median':>7} {'p95':>7} {'p99':>7}"
        f"  {'x rnea':>6} {'x aba':>6} {'x(r+a)':>6}"
    )
    lines += [head, "-" * len(head)]
    order = list(data["robots"])
    last = None
    for r in sorted(data["results"], key=lambda r: order.index(r["robot"])):
        if last is not None and r["robot"] != last:
            lines.append("")
        last = r["robot"]
        ra = r["ratio"]
        lines.append(
            f"{r['robot']:<7} {r['nv']:>2}  {r['label']:<31} {_f(r['median_us']):>7} "
            f"{_f(r['p95_us']):>7} {_f(r['p99_us']):>7}  {_f(ra['rnea']):>6} {_f(ra['aba']):>6} "
            f"{_f(ra['rnea+aba']):>6}"
        )
    for s in data.get("skipped", []):
        lines.append(f"(skipped {s['robot']} {s['scenario']}: {s['reason']})")
    if data.get("savings"):
        lines += ["", "naive baseline / library step (same law; median of per-round ratios):"]
        lines += [
            f"  {s['robot']:<7} {s['law']:<3} {_f(s['naive_over_library'])}x"
            for s in data["savings"]
        ]
    loops = [r for r in data["results"] if r.get("trips")]
    if loops:
        lines += [
            "",
            "closed-loop trips, wall time per step [us] (batch: per run-step) of whole trips "
            "and of 4096-step chunks;",
            "tail = after the last chunk (final row, log):",
        ]
        for r in loops:
            ch = r["chunk"]
            loop = r["label"]
            if loop.startswith("closed-loop step ("):
                loop = loop.removeprefix("closed-loop step (").removesuffix(")")
            lines.append(
                f"  {r['robot']:<7} {loop:<31} trips: median {_f(r['median_us'])} "
                f"(min {_f(r['min_us'])}, "
                f"{r['trips']} trips); chunks: median {_f(ch['median_us'])}, p95 "
                f"{_f(ch['p95_us'])}, p99 {_f(ch['p99_us'])} ({ch['count']}); tail "
                f"{_f(r['tail_ms'])} ms" + ("" if r["all_trips_completed"] else "; a trip DIVERGED")
            )
    for r in data["results"]:
        p = r.get("once")
        if not p:
            continue
        walls = ", ".join(f"{t['wall_s']:.2f}" for t in p["runs"])
        gc_ms = _f(p["gc_ms"], ".0f")
        lines += [
            "",
            f"paper trip ({r['robot']}, SMC, {p['duration_s']:g} s at h = {p['step_s']:g} s, "
            f"{p['runs'][0]['steps']} steps), {p['repeats']} runs: wall median "
            f"{p['wall_s']:.2f} s ({walls}),",
            f"  {_f(r['median_us'])} us/step = {_f(p['ratio_rnea_aba'])} x (rnea + aba) "
            f"measured around each run; real-time factor {_f(p['real_time_factor'])}; "
            f"garbage collection {gc_ms} ms per run" + ("" if p["completed"] else "; DIVERGED"),
        ]
        mem = p.get("memory") or {}
        if "error" in mem:
            lines.append(f"  memory: {mem['error']}")
        elif mem:
            lines.append(
                f"  memory (one more run, fresh process): peak RSS "
                f"{_f(mem['rss_before_mb'], '.1f')} -> {_f(mem['peak_rss_mb'], '.1f')} MB, "
                f"+{_f(mem['peak_growth_mb'], '.1f')} MB over the trip; its log "
                f"{_f(mem['log_mb'], '.1f')} MB ({mem['log_rows']} rows)"
            )
    lines.append("")
    if data.get("smoke"):
        lines.append("targets: not judged (smoke run)")
    else:
        lines.append("targets (this run; measured, not asserted):")
        lines += [_verdict(t) for t in data["targets"]]
    return "\n".join(lines)


def comparison_targets(new: dict[str, Any], old: dict[str, Any]) -> list[dict[str, Any]]:
    """Closed-loop step / (rnea + aba), new over old, per robot in both: <= 1.05 (the
    restructure may cost at most 5 %). Not judged when either run is a smoke run."""
    smoke = bool(new.get("smoke") or old.get("smoke"))
    out = []
    for robot in new["robots"]:
        n, o = find(new, robot, "closed_loop"), find(old, robot, "closed_loop")
        if not n or not o:
            continue
        rn, ro = n["ratio"]["rnea+aba"], o["ratio"]["rnea+aba"]
        value = rn / ro if rn and ro else None
        text = (
            f"closed-loop step / (rnea + aba), new/old: {_f(rn)} / {_f(ro)}"
            if value is not None
            else "closed-loop step / (rnea + aba), new/old"
        )
        name = "closed_loop_regression"
        out.append(_target(robot, name, text, value, REGRESSION_TARGET, "x", smoke=smoke))
    return out


def format_comparison(new: dict[str, Any], old: dict[str, Any], old_name: str = "old") -> str:
    """new/old of the median per-call time and of the ratio to each scenario's floor (the
    latter carries across machines and noisy periods better)."""
    lines = [
        f"comparison with {old_name} ({old.get('converted_from') or old.get('format', '?')}, "
        f"created "
        f"{old.get('created', '?')}, cpu {old.get('machine', {}).get('cpu', '?')}): new/old",
    ]
    head = (
        f"{'robot':<7} {'scenario':<31} {'old us':>8} {'new us':>8} {'new/old':>7}  "
        f"{'floor':>8} {'old x':>6} {'new x':>6} {'new/old':>7}"
    )
    lines += [head, "-" * len(head)]
    found = 0
    order = list(new["robots"])
    for r in sorted(new["results"], key=lambda r: order.index(r["robot"])):
        o = find(old, r["robot"], r["scenario"])
        if o is None:
            continue
        found += 1
        fl = r["floor"]
        rn, ro = r["ratio"].get(fl), o.get("ratio", {}).get(fl)
        t_new, t_old = r.get("median_us"), o.get("median_us")
        t_ratio = t_new / t_old if t_new and t_old else None
        f_ratio = rn / ro if rn and ro else None
        lines.append(
            f"{r['robot']:<7} {r['label']:<31} {_f(t_old):>8} {_f(t_new):>8} {_f(t_ratio):>7}  "
            f"{fl:>8} {_f(ro):>6} {_f(rn):>6} {_f(f_ratio):>7}"
        )
    if not found:
        lines.append("(no scenario in common)")
    targets = comparison_targets(new, old)
    if targets:
        if new.get("smoke") or old.get("smoke"):
            lines += ["", "regression target: not judged (a smoke run is compared)"]
        else:
            lines += ["", "regression target (measured, not asserted):"]
            lines += [_verdict(t) for t in targets]
    return "\n".join(lines)


__all__ = [
    "EXTRAS_KEY",
    "REPORT_FORMAT",
    "Report",
    "benchmark_of",
    "comparison_targets",
    "evaluate_targets",
    "find",
    "format_comparison",
    "format_report",
    "read_report",
    "stats_of",
    "system_metadata",
    "write_report",
    "write_text_atomic",
]
