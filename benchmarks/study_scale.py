"""Measurements behind the README's study figures (a benchmark, not a test).

    python benchmarks/study_scale.py rss [N ...]            # driver peak RSS at 100 and 1000 runs
    python benchmarks/study_scale.py mc [LIMIT [BACKEND]]   # part of montecarlo_1000 on Dask

``rss``: a study of N short trips (1 ms, 100 steps: the question is the number of runs,
not their length) through the embedded Dask cluster, each N in a fresh interpreter, which
prints its own peak RSS (``getrusage``; the workers are other processes).

``mc``: the first LIMIT (60) runs of the shipped ``montecarlo_1000`` through the embedded
cluster (or BACKEND "processes"); prints the measured wall time, the runs' own time,
the backend's overhead (wall × workers / Σ run wall − 1) and the extrapolation to all
1000 runs, with the load average before and after (the machine may be shared).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _rss_child(runs: int, workers: int) -> None:
    from smcvel_pin.studies import Study, StudySettings, run_study

    study = Study(
        name=f"rss_{runs}",
        controllers={"smc": {"law": "reduced"}},
        random={"payload": {"dist": "uniform", "low": 0.0, "high": 10.0}},
        samples=runs,
        settings=StudySettings(duration=1e-3),
    )
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        result = run_study(study, out, workers=workers)
        wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(
        json.dumps(
            {
                "runs": runs,
                "finished": result.finished,
                "driver_peak_rss_mb": peak,
                "wall_s": wall,
                "workers": result.workers,
            }
        )
    )


def cmd_rss(runs: list[int], workers: int = 2) -> None:
    for n in runs:
        out = subprocess.run(
            [sys.executable, __file__, "_rss", str(n), str(workers)],
            capture_output=True,
            text=True,
            check=True,
        )
        print(out.stdout.strip().splitlines()[-1], flush=True)


def cmd_mc(limit: int, backend: str = "dask", out: str | None = None) -> None:
    from smcvel_pin.studies import load_study, run_study

    study = load_study("montecarlo_1000")  # a shipped study
    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        r = run_study(study, Path(out or tmp), backend=backend, limit=limit, progress=True)
    load1 = os.getloadavg()
    per_run = r.run_time / r.ran
    n = study.n_runs
    print(
        json.dumps(
            {
                "backend": r.backend,
                "workers": r.workers,
                "ran": r.ran,
                "startup_s": r.startup_time,
                "wall_s": r.wall_time,
                "run_time_s": r.run_time,
                "mean_run_s": per_run,
                "overhead": r.overhead,
                "diverged": r.diverged,
                "extrapolated_wall_1000_s": r.startup_time
                + n * per_run / r.workers * (1 + r.overhead),
                "loadavg_before": load0,
                "loadavg_after": load1,
            },
            indent=1,
        )
    )


def main(argv: list[str]) -> None:
    """``rss [N ...]``, ``mc [LIMIT [BACKEND [OUT]]]`` (no option parser: see the docstring)."""
    cmd, rest = (argv[0], argv[1:]) if argv else ("", [])
    if cmd == "rss":
        cmd_rss([int(x) for x in rest] or [100, 1000])
    elif cmd == "_rss":
        _rss_child(int(rest[0]), int(rest[1]))
    elif cmd == "mc":
        cmd_mc(int(rest[0]) if rest else 60, *rest[1:3])
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv[1:])
