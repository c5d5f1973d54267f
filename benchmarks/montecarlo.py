"""The Monte Carlo study end to end (``run.py montecarlo``, opt-in: minutes).

Runs the shipped ``montecarlo_1000`` study (or ``--study``; ``--limit`` runs) through its
executor (embedded Dask cluster by default) into a temporary folder and measures:

- the wall time, end to end (cluster start included) and the study's own (first
  submission to last row saved);
- a run-step per busy worker = study wall × workers / Σ steps of the runs [µs], against the
  single-process C++ floor (``floor_loop``, rnea + aba + Euler, on the study's robot and the
  paper's plant) measured in this process before and after: issue 23's target ratio;
- the peak memory of the whole process tree (this process, the scheduler, nannies and
  workers): the largest sum of their RSS, sampled every 0.2 s with psutil (a lower bound
  of the true peak, which may fall between samples).
"""

from __future__ import annotations

import statistics
import tempfile
import threading
import time
from collections.abc import Callable
from typing import Any

import psutil


class TreeMemory:
    """Samples the summed RSS [bytes] of this process and its descendants in a thread."""

    def __init__(self, interval: float = 0.2) -> None:
        self.interval, self.peak, self._stop = interval, 0, threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def sample(self) -> int:
        me = psutil.Process()
        total = 0
        for p in (me, *me.children(recursive=True)):
            try:
                total += p.memory_info().rss
            except psutil.Error:  # a worker that just ended
                pass
        self.peak = max(self.peak, total)
        return total

    def _run(self) -> None:
        while not self._stop.wait(self.interval):
            self.sample()

    def __enter__(self) -> TreeMemory:
        self.sample()
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.sample()


def measure(b: Any, floor_trip: Callable[[Any, Any], Callable[[], float]]) -> dict[str, Any]:
    """The study's figures (see the module docstring) and the target ratio; ``b`` is the
    scenarios' bench, ``floor_trip(b, robot)`` gives a sample of the C++ floor [s/step]."""
    from smcvel_pin.studies import load_study, read_rows, run_study

    cfg = b.config
    study = load_study(cfg.study)
    rs = b.robot(str(study.robot))
    floor = floor_trip(b, rs)
    floor()  # warm-up
    before = [floor() for _ in range(5)]
    b.log(f"montecarlo: {study.name}, limit {cfg.limit}, {cfg.executor}...")
    with tempfile.TemporaryDirectory() as out, TreeMemory() as mem:
        t0 = time.perf_counter()
        r = run_study(study, out, limit=cfg.limit, progress=True, executor=cfg.executor)
        end_to_end = time.perf_counter() - t0
        steps = int(read_rows(out)["steps"].sum())
    after = [floor() for _ in range(5)]
    floor_s = statistics.median(before + after)
    per = r.wall_time * r.workers / steps
    return {
        "study": study.name,
        "executor": cfg.executor,
        "workers": r.workers,
        "ran": r.ran,
        "diverged": r.diverged,
        "run_steps": steps,
        "end_to_end_s": end_to_end,
        "startup_s": r.startup_time,
        "wall_s": r.wall_time,
        "overhead": r.overhead,
        "per_run_step_us": per * 1e6,
        "floor_us": floor_s * 1e6,
        "floor_before_after_us": [statistics.median(before) * 1e6, statistics.median(after) * 1e6],
        "ratio": per / floor_s,
        "peak_tree_rss_mb": mem.peak / 2**20,
        "python_loop": list(r.python_loop),
    }
