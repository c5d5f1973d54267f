#!/usr/bin/env python3
"""Peak resident memory of one paper trip, measured in a fresh process.

    python benchmarks/memory.py [STEP [DURATION [BACKEND]]]      # prints one JSON line

A fresh process, because a peak is never lowered: in the benchmark's own process an
earlier scenario may have set it. VmHWM of ``/proc/self/status``, because ``ru_maxrss``
carries the parent's peak into a child on Linux (it survives fork and exec).
:func:`memory_in_subprocess` runs this file and reads its line.
"""

from __future__ import annotations

import gc
import json
import subprocess
import sys
from pathlib import Path
from typing import Any


def peak_rss_bytes() -> float:
    """This process's peak resident set size [bytes]: VmHWM of /proc/self/status (Linux),
    else ``ru_maxrss``."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) * 1024.0  # kB
    except OSError:
        pass
    import resource

    scale = 1.0 if sys.platform == "darwin" else 1024.0  # ru_maxrss: bytes on macOS, else KiB
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale


def memory_probe(
    step: float = 1e-5, duration: float = 4.0, backend: str = "python"
) -> dict[str, Any]:
    """The peak RSS [MB] of this process after set-up and a 100-step warm-up trip, and after
    one paper trip (SMC, step [s], duration [s], on ``backend``); also the size of its log
    [MB], rows."""
    from smcvel_pin import PaperExperiment, PaperReference, simulate
    from smcvel_pin.sim import LOG_FIELDS

    exp = PaperExperiment().replace(**{"settings.step": step, "settings.duration": duration})
    nominal = exp.nominal()
    plant, ctrl = exp.plant(nominal), exp.controller("smc", nominal)
    warm = exp.replace(**{"settings.duration": 100 * step}).settings
    simulate(plant, ctrl, PaperReference(), warm, loop=backend)
    gc.collect()
    before = peak_rss_bytes()
    res = simulate(plant, ctrl, PaperReference(), exp.settings, loop=backend)
    after = peak_rss_bytes()
    log = res.log
    arrays = [log.t, *(getattr(log, f) for f in LOG_FIELDS), *log.signals.values()]
    mb = 1.0 / 2**20
    return {
        "rss_before_mb": before * mb,
        "peak_rss_mb": after * mb,
        "peak_growth_mb": (after - before) * mb,
        "log_mb": sum(a.nbytes for a in arrays) * mb,
        "log_rows": len(log),
        "steps": res.metrics.steps,
    }


def memory_in_subprocess(
    step: float, duration: float, timeout: float = 600.0, backend: str = "python"
) -> dict[str, Any]:
    """:func:`memory_probe` in a fresh interpreter; an ``error`` entry if that fails."""
    try:
        proc = subprocess.run(
            [sys.executable, str(Path(__file__).resolve()), repr(step), repr(duration), backend],
            capture_output=True,
            text=True,
            timeout=timeout,
            check=False,
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return {"error": f"the memory probe did not run: {exc}"}
    if proc.returncode != 0:
        tail = proc.stderr.strip().splitlines()[-1:] or ["no message"]
        return {"error": f"the memory probe failed (exit {proc.returncode}): {tail[0]}"}
    out: dict[str, Any] = json.loads(proc.stdout.strip().splitlines()[-1])
    return out


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    values = [1e-5, 4.0]  # step [s], duration [s]
    try:
        for k, text in enumerate(args[:2]):
            values[k] = float(text)
    except ValueError as exc:
        print(f"memory.py: {exc}", file=sys.stderr)
        return 2
    backend = args[2] if len(args) > 2 else "python"
    print(json.dumps(memory_probe(values[0], values[1], backend)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
