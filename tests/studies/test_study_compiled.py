"""A study of a user's compiled law (smcvel_pin.control.compiled): its factory is named by
module path (``type = "jitlaws:factory"``), shipped to the workers of a 2-process Dask
cluster on 127.0.0.1, compiled there once per worker, and run on the native loop; its rows
equal those of the same study on the Python loop, bit for bit."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd
import pytest
from helpers import needs_native
from studyutil import local_cluster, stable

from smcvel_pin.studies import Study, StudySettings, read_rows, run_study

pytest.importorskip("numba")
pytestmark = needs_native


def _study(loop: str) -> Study:
    return Study(
        controllers={"pdg": {"type": "jitlaws:factory", "kd": 30.0}},
        grid={"payload": {"start": 0.0, "stop": 6.0, "num": 6}},
        settings=StudySettings(duration=0.02, loop=loop),
    )


def _worker_state() -> tuple[int, int]:
    from smcvel_pin.control import compiled

    return os.getpid(), len(compiled._COMPILED)


def test_a_compiled_law_on_two_dask_workers(tmp_path: Path) -> None:
    with local_cluster() as (_, client):
        result = run_study(_study("auto"), tmp_path / "dask", client=client)
        assert result.finished == 6 and not result.python_loop  # all ran natively
        states = client.run(_worker_state)
    rows = read_rows(tmp_path / "dask")
    ran = {int(w.split(":")[1]) for w in rows["worker"]}
    assert os.getpid() not in ran
    compiled_on = {pid: count for pid, count in states.values()}
    for pid in ran:  # each worker that ran the law compiled it once
        assert compiled_on[pid] == 1
    run_study(_study("python"), tmp_path / "python", executor="serial")
    pd.testing.assert_frame_equal(
        stable(tmp_path / "dask"), stable(tmp_path / "python"), check_exact=True
    )
