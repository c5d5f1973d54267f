"""Tiny studies and helpers shared by the study tests (short trips: a handful of ms each)."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pandas as pd

from smcvel_pin.studies import Study, StudySettings, read_rows
from smcvel_pin.studies.runner import VOLATILE_COLUMNS

TINY_TOML = """
[study]
name = "tiny"
robot = "dd3dof"
seed = 7
samples = 2

[settings]
step = 1e-5
duration = {duration}

[sensing]
encoder_counts = 16777216
velocity = "difference"
position_noise = 1e-7

[controllers.smc]
law = "reduced"
[controllers.id]

[uncertainty.grid]
payload = [0.0, 5.0]
coulomb = [0.0, 2.0]

[uncertainty.random]
inertia_scale = {{ dist = "uniform", low = 0.5, high = 1.5, per = "link" }}
resistance_scale = {{ dist = "normal", mean = 1.0, std = 0.1, min = 0.5, per = "joint" }}
"""


def tiny_study(duration: float = 0.01, **changes: Any) -> Study:
    """(2 payloads x 2 Coulomb frictions) x 2 draws x 2 controllers = 16 runs with every kind
    of uncertainty; neither the grid axes nor the controllers are in alphabetical order."""
    import dataclasses

    import tomllib

    study = Study.from_dict(tomllib.loads(TINY_TOML.format(duration=duration)))
    return dataclasses.replace(study, **changes) if changes else study


def write_tiny(path: Path, duration: float = 0.01) -> Path:
    path.write_text(TINY_TOML.format(duration=duration))
    return path


def grid_study(n_payloads: int, duration: float = 0.01) -> Study:
    """A one-controller grid with ``n_payloads`` points (for longer or bigger studies)."""
    return Study(
        controllers={"smc": {"law": "reduced"}},
        grid={"payload": {"start": 0.0, "stop": 10.0, "num": n_payloads}},
        settings=StudySettings(duration=duration),
    )


def stable(out: Path) -> pd.DataFrame:
    """The rows without the columns that change between executions (timing, worker)."""
    return read_rows(out).drop(columns=list(VOLATILE_COLUMNS))


def stop_group(proc: subprocess.Popen, timeout: float = 10.0) -> None:
    """Stop a process started with ``start_new_session=True`` and everything in its group."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            continue
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and group_alive(proc.pid):
            time.sleep(0.1)
        if not group_alive(proc.pid):
            break
    proc.wait(timeout=timeout)


def group_alive(pgid: int) -> bool:
    """True while a process of group ``pgid`` is alive (zombies do not count)."""
    import psutil

    for p in psutil.process_iter(["pid", "status"]):
        try:
            if os.getpgid(p.pid) == pgid and p.info["status"] != psutil.STATUS_ZOMBIE:
                return True
        except (ProcessLookupError, psutil.Error):
            continue
    return False


def ps_session(sid: int) -> list[str]:
    """``ps`` lines of the processes of session ``sid`` (what a test must leave empty)."""
    out = subprocess.run(["ps", "-eo", "pid,sid,stat,args"], capture_output=True, text=True).stdout
    lines = []
    for line in out.splitlines()[1:]:
        parts = line.split(None, 3)
        if len(parts) >= 3 and parts[1] == str(sid) and not parts[2].startswith("Z"):
            lines.append(line)
    return lines


@contextmanager
def local_cluster() -> Iterator[tuple[Any, Any]]:
    """A 2-worker embedded Dask cluster on 127.0.0.1 (no dashboard) and its client, both
    closed at the end."""
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=50,
            scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
        ) as cluster,
        Client(cluster, set_as_default=False) as client,
    ):
        yield cluster, client
