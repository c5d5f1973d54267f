"""The interleaved measurement, made for a noisy shared machine.

Every "call" scenario is warmed up, then the run goes in *rounds*: in each round every
scenario of every robot is measured in turn (the order rotates from round to round) over
``block`` batches of ``batch`` calls, each batch timed with ``time.perf_counter_ns``,
after one untimed batch that re-warms the caches. A slow spell of the machine thus hits
all scenarios alike, and the ratio of a scenario to a floor is taken per round (its
median over the round divided by the floor's), then the median over the rounds is
reported. The closed-loop trips are spread over the rounds and divided by the floors of
the round they ran in. The "once" scenarios (the paper trip) run after the rounds, with
floors measured around each of their runs. Garbage collection stays on (part of the cost).

This is hand-written because pyperf runs one benchmark after the other, each in its own
worker processes, and cannot interleave (see benchmarks/README.md for the measurement
that shows what that costs here). pyperf does the rest: the statistics, the JSON format,
the system metadata and ``python -m pyperf compare_to`` (see :mod:`benchmarks.report`).
"""

from __future__ import annotations

import gc
import os
import platform
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from datetime import datetime, timezone
from itertools import repeat
from typing import Any

import numpy as np
import pinocchio as pin
import pyperf

from smcvel_pin import robot_names

from .config import PLANT_INERTIA_SCALE, PLANT_PAYLOAD, BenchConfig, BenchError
from .report import REPORT_FORMAT, Report, benchmark_of, evaluate_targets, stats_of, system_metadata
from .scenarios import (
    PAPER_ARM_NAMES,
    SCENARIOS,
    Once,
    RobotSetup,
    ScenarioSpec,
    Timed,
    Trip,
    TripSample,
    Unavailable,
    load_setup,
    resolve,
)

Log = Callable[[str], None]


def _silent(_msg: str) -> None:
    return None


@dataclass
class Entry:
    """One scenario on one robot, and what was measured.

    ``runs``: per round, the per-call times of its batches [ns] (a trip: one value per
    trip, the wall time per step); ``points``: (round, per-call time [ns]) pairs, the
    round's median or one trip, for the per-round ratios.
    """

    setup: RobotSetup
    spec: ScenarioSpec
    item: Timed | Trip | Once
    runs: list[list[float]] = field(default_factory=list)
    points: list[tuple[int, float]] = field(default_factory=list)
    trips: list[TripSample] = field(default_factory=list)
    once: dict[str, Any] | None = None

    @property
    def key(self) -> str:
        return f"{self.setup.name}/{self.spec.name}"


def check_robots(names: Sequence[str]) -> None:
    """Raise :class:`BenchError` for a robot name that is not known (.urdf paths pass)."""
    known = (*PAPER_ARM_NAMES, *(n for n in robot_names() if n not in PAPER_ARM_NAMES))
    for name in names:
        if name not in known and not name.lower().endswith(".urdf"):
            raise BenchError(f"unknown robot {name!r}; known: {', '.join(known)}")


def timer_overhead(batch: int, batches: int = 2000) -> float:
    """Per-call time [ns] of an empty batch loop plus the timer (in every figure)."""
    pc = time.perf_counter_ns

    def run(n: int) -> None:
        for _ in repeat(None, n):
            pass

    out = []
    for _ in range(batches):
        t0 = pc()
        run(batch)
        out.append((pc() - t0) / batch)
    return float(np.median(out))


def trip_schedule(rounds: int, repeats: int) -> dict[int, int]:
    """round -> number of trips run in it, spread evenly over the rounds."""
    sched: dict[int, int] = {}
    for i in range(repeats):
        r = min(rounds - 1, (i * rounds) // repeats + rounds // (2 * repeats))
        sched[r] = sched.get(r, 0) + 1
    return sched


def time_block(item: Timed, batch: int, block: int) -> list[float]:
    """One untimed batch, then ``block`` timed batches: per-call time of each [ns]."""
    pc = time.perf_counter_ns
    run = item.run
    run(batch)  # re-warm after the other scenarios
    out = []
    for _ in range(block):
        t0 = pc()
        run(batch)
        t1 = pc()
        out.append((t1 - t0) / batch)
    return out


def measure_rounds(entries: list[Entry], cfg: BenchConfig, log: Log = _silent) -> None:
    """The interleaved rounds over the "call" and "trip" entries (results stored in them)."""
    log(f"warming up {len(entries)} scenarios...")
    for e in entries:
        if isinstance(e.item, Trip):
            e.item.warm()
        elif isinstance(e.item, Timed):
            e.item.reset()
            e.item.run(cfg.warmup)
    gc.collect()
    rounds = cfg.rounds
    sched = trip_schedule(rounds, cfg.repeats)
    every = max(1, rounds // 10)
    t_start = time.perf_counter()
    for r in range(rounds):
        if r % every == 0:
            log(f"round {r + 1}/{rounds} ({time.perf_counter() - t_start:.0f} s)")
        shift = r % len(entries)
        for e in entries[shift:] + entries[:shift]:
            item = e.item
            if isinstance(item, Trip):
                for _ in range(sched.get(r, 0)):
                    trip = item.run()
                    e.trips.append(trip)
                    if trip.steps:
                        e.runs.append([trip.wall_ns / trip.steps])
                        e.points.append((r, trip.wall_ns / trip.steps))
            elif isinstance(item, Timed):
                item.reset()
                block = time_block(item, cfg.batch, cfg.block)
                e.runs.append(block)
                e.points.append((r, float(np.median(block))))


def floor_probe(rnea: Timed, aba: Timed, cfg: BenchConfig) -> Callable[[], tuple[float, float]]:
    """A function that measures one block of each floor now: (rnea, aba) [ns per call]."""

    def probe() -> tuple[float, float]:
        return tuple(  # type: ignore[return-value]
            float(np.median(time_block(f, cfg.batch, cfg.block))) for f in (rnea, aba)
        )

    return probe


def machine_info() -> dict[str, Any]:
    """What pyperf's metadata does not say: usable cores, library versions, the
    environment that affects timing, the three load averages."""
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = os.cpu_count() or 0
    try:
        load = [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        load = None
    names = ("OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
    return {
        "platform": platform.platform(),
        "cores": os.cpu_count(),
        "usable_cores": usable,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pinocchio": str(pin.__version__),
        "env": {k: os.environ[k] for k in names if k in os.environ},
        "load_average": load,
    }


def _median(values: Sequence[float]) -> float | None:
    return float(statistics.median(values)) if values else None


def _ratios(e: Entry, floors: dict[str, dict[int, float]]) -> dict[str, float | None]:
    """Median over the points of the entry's time over the floors of the same round."""
    out: dict[str, float | None] = {}
    for key, parts in (("rnea", ("rnea",)), ("aba", ("aba",)), ("rnea+aba", ("rnea", "aba"))):
        vals = [
            x / sum(floors[p][r] for p in parts)
            for r, x in e.points
            if all(r in floors[p] for p in parts)
        ]
        out[key] = _median(vals)
    return out


def _sig(x: float, digits: int = 5) -> float:
    return float(f"{x:.{digits}g}")


def _once_figures(e: Entry) -> dict[str, Any]:
    """The figures of a "once" entry (the paper trip) from its runs."""
    assert e.once is not None
    o = e.once
    runs = o["runs"]
    for r in runs:
        r["per_step_us"] = r["wall_s"] / r["steps"] * 1e6 if r["steps"] else float("nan")
        r["ratio_rnea_aba"] = r["per_step_us"] * 1e3 / (r["rnea_ns"] + r["aba_ns"])
    e.runs = [[r["wall_s"] / r["steps"] * 1e9] for r in runs if r["steps"]]
    walls = [r["wall_s"] for r in runs]
    done = all(r["completed"] for r in runs)
    wall = float(statistics.median(walls))
    return {
        **o,
        "repeats": len(runs),
        "wall_s": wall,
        "min_wall_s": min(walls),
        "ratio_rnea_aba": float(statistics.median(r["ratio_rnea_aba"] for r in runs)),
        "gc_ms": float(statistics.median(r["gc"]["total_ms"] for r in runs)),
        "real_time_factor": o["duration_s"] / wall,
        "faster_than_real_time": bool(done and wall < o["duration_s"]),
        "completed": done,
    }


def _row(
    e: Entry, cfg: BenchConfig, floors: dict[str, dict[int, float]], system: dict[str, Any]
) -> tuple[dict[str, Any], pyperf.Benchmark]:
    """The report row of an entry (figures in [us]), with its pyperf benchmark."""
    spec, rs = e.spec, e.setup
    row: dict[str, Any] = {
        "robot": rs.name,
        "nv": rs.nv,
        "scenario": spec.name,
        "label": spec.label,
        "kind": spec.kind,
        "floor": spec.floor,
    }
    if isinstance(e.item, Once):
        row["once"] = _once_figures(e)
        row["ratio"] = {"rnea": None, "aba": None, "rnea+aba": row["once"]["ratio_rnea_aba"]}
        loops = max(1, row["once"]["runs"][0]["steps"])
    else:
        row["ratio"] = _ratios(e, floors)
        loops = cfg.batch if spec.kind == "call" else cfg.trip_steps
    row["calls"] = sum(len(r) for r in e.runs) * loops
    row.update(e.item.info)
    if e.trips:
        chunks = [x for t in e.trips for x in t.chunk_ns]
        row["trips"] = len(e.trips)
        row["trip_wall_per_step_us"] = [_sig(t.wall_ns / t.steps / 1e3) for t in e.trips if t.steps]
        row["chunk"] = {
            "size": 4096,
            "count": len(chunks),
            "median_us": float(np.median(chunks)) / 1e3 if chunks else None,
            "p95_us": float(np.percentile(chunks, 95)) / 1e3 if chunks else None,
            "p99_us": float(np.percentile(chunks, 99)) / 1e3 if chunks else None,
        }
        row["tail_ms"] = float(np.median([t.tail_ns for t in e.trips])) / 1e6
        row["all_trips_completed"] = all(t.completed for t in e.trips)
    row["round_median_us"] = [_sig(x / 1e3) for _, x in e.points]
    metadata: dict[str, Any] = {
        k: row[k] for k in ("robot", "nv", "scenario", "label", "kind", "floor")
    }
    metadata.update(
        {f"ratio_{k.replace('+', '_')}": v for k, v in row["ratio"].items() if v is not None}
    )
    bench = benchmark_of(e.key, [[x / 1e9 for x in r] for r in e.runs], loops, metadata, system)
    row.update(stats_of(bench))
    return row, bench


def run_benchmark(cfg: BenchConfig, log: Log = _silent) -> Report:
    """Run the benchmark of ``cfg``; the report holds the figures and the pyperf suite."""
    names = resolve(cfg)
    check_robots(cfg.robots)
    started = datetime.now(timezone.utc).isoformat(timespec="seconds")
    t_run = time.perf_counter()
    machine, system = machine_info(), system_metadata()
    setups: list[RobotSetup] = []
    for k, rname in enumerate(cfg.robots):
        log(f"loading {rname}...")
        rs = load_setup(rname, seed=cfg.seed + k)
        if rs.name not in {s.name for s in setups}:
            setups.append(rs)
    entries: list[Entry] = []
    skipped: list[dict[str, str]] = []
    for s in names:  # scenario-major, robot-minor: robots interleave inside each round
        spec = SCENARIOS[s]
        for rs in setups:
            if spec.robots is not None and rs.name not in spec.robots:
                continue
            try:
                entries.append(Entry(rs, spec, spec.build(rs, cfg)))
            except Unavailable as exc:
                skipped.append({"robot": rs.name, "scenario": s, "reason": str(exc)})
    overhead = timer_overhead(cfg.batch)
    measure_rounds([e for e in entries if not isinstance(e.item, Once)], cfg, log)
    by_key = {e.key: e for e in entries}
    for e in entries:
        if isinstance(e.item, Once):
            rnea, aba = (by_key[f"{e.setup.name}/{f}"].item for f in ("rnea", "aba"))
            assert isinstance(rnea, Timed) and isinstance(aba, Timed)
            e.once = e.item.run(floor_probe(rnea, aba, cfg), log)
    overhead_end = timer_overhead(cfg.batch)

    floors = {
        rs.name: {f: dict(by_key[f"{rs.name}/{f}"].points) for f in ("rnea", "aba")}
        for rs in setups
    }
    rows, benches = [], []
    for e in entries:
        row, bench = _row(e, cfg, floors[e.setup.name], system)
        rows.append(row)
        benches.append(bench)
    peak = benchmark_of_memory(rows, system)
    if peak is not None:
        benches.append(peak)

    savings = []
    for rs in setups:
        for law in ("id", "smc"):
            step, naive = by_key.get(f"{rs.name}/{law}_step"), by_key.get(f"{rs.name}/{law}_naive")
            if step is not None and naive is not None:
                st = dict(step.points)
                vals = [x / st[r] for r, x in naive.points if r in st]
                savings.append(
                    {"robot": rs.name, "law": law.upper(), "naive_over_library": _median(vals)}
                )

    data: dict[str, Any] = {
        "format": REPORT_FORMAT,
        "created": started,
        "elapsed_s": time.perf_counter() - t_run,
        "smoke": cfg.smoke,
        "machine": {**machine, "cpu": system.get("cpu_model_name", "unknown")},
        "load_average_end": machine_info()["load_average"],
        "config": {**cfg.as_dict(), "scenarios": names},
        "timer_overhead_us": {"start": overhead / 1e3, "end": overhead_end / 1e3},
        "robots": {
            rs.name: {
                "nv": rs.nv,
                "load_time_s": rs.load_time,
                "plant": {"inertia_scale": PLANT_INERTIA_SCALE, "payload_kg": PLANT_PAYLOAD},
                "reference": rs.reference.describe(),
            }
            for rs in setups
        },
        "results": rows,
        "skipped": skipped,
        "savings": savings,
    }
    data["targets"] = evaluate_targets(data)
    return Report(data, benches, system)


def benchmark_of_memory(
    rows: list[dict[str, Any]], system: dict[str, Any]
) -> pyperf.Benchmark | None:
    """A pyperf benchmark (unit byte) of the paper trip's peak RSS, if it was measured."""
    for row in rows:
        mem = (row.get("once") or {}).get("memory") or {}
        if "peak_rss_mb" in mem:
            metadata = {k: row[k] for k in ("robot", "nv", "kind")}
            metadata["scenario"] = f"{row['scenario']}_peak_rss"
            name = f"{row['robot']}/{row['scenario']}_peak_rss"
            peak = [[mem["peak_rss_mb"] * 2**20]]
            return benchmark_of(name, peak, 1, metadata, system, unit="byte")
    return None


__all__ = [
    "Entry",
    "check_robots",
    "floor_probe",
    "machine_info",
    "measure_rounds",
    "run_benchmark",
    "time_block",
    "timer_overhead",
    "trip_schedule",
]
