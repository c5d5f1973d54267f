"""Dask: a worker killed mid-study costs no row; a real ``dask scheduler`` and two
``dask worker`` processes on 127.0.0.1 run a study through ``--scheduler``; Ctrl-C on the
command line keeps the finished rows, closes the embedded cluster, and the study resumes.
Every process a test starts, it stops (checked with ps)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from studyutil import (
    grid_study,
    group_alive,
    local_cluster,
    ps_session,
    stable,
    stop_group,
    write_tiny,
)

from smcvel_pin import cli
from smcvel_pin.studies import read_rows, run_study

BIN = Path(sys.executable).parent


def test_a_killed_worker_costs_no_row(tmp_path: Path) -> None:
    study = grid_study(12, duration=0.05)
    killed: list[int] = []
    in_flight: list[int] = []  # runs the killed worker held when it died
    with local_cluster() as (_, client):
        pids = client.run(os.getpid)

        def kill_a_busy_worker(done: int, todo: int) -> None:
            if killed or done < 2:
                return
            processing = client.processing()
            busy = [w for w, keys in processing.items() if keys and w in pids]
            target = busy[0] if busy else next(iter(pids))
            os.kill(pids[target], signal.SIGKILL)
            killed.append(pids[target])
            in_flight.extend(int(str(k).rsplit("-", 1)[1]) for k in processing.get(target, ()))

        result = run_study(study, tmp_path / "dask", client=client, progress=kill_a_busy_worker)
        assert killed and result.finished == study.n_runs == 12
        assert client.status == "running"  # a client given is left open
    run_study(study, tmp_path / "serial", executor="serial")
    pd.testing.assert_frame_equal(
        stable(tmp_path / "dask"), stable(tmp_path / "serial"), check_exact=True
    )
    rows = read_rows(tmp_path / "dask").set_index("run")
    assert in_flight  # the killed worker was running a study's task...
    for i in in_flight:  # ...which ran again elsewhere
        assert int(rows.loc[i, "worker"].split(":")[1]) != killed[0]


def _start(args: list[str], log: Path) -> subprocess.Popen:
    return subprocess.Popen(
        args, stdout=log.open("w"), stderr=subprocess.STDOUT, start_new_session=True
    )


def test_external_scheduler_and_two_workers(tmp_path: Path) -> None:
    file = tmp_path / "scheduler.json"
    procs: list[subprocess.Popen] = []
    try:
        local = ["--host", "127.0.0.1", "--no-dashboard", "--dashboard-address", "127.0.0.1:0"]
        scheduler = [str(BIN / "dask"), "scheduler", *local, "--port", "0"]
        procs.append(_start([*scheduler, "--scheduler-file", str(file)], tmp_path / "sched.log"))
        deadline = time.monotonic() + 60
        while not file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        worker = [str(BIN / "dask"), "worker", address, *local, "--nthreads", "1"]
        for k in range(2):
            procs.append(_start([*worker, "--name", f"w{k}"], tmp_path / f"worker{k}.log"))
        from distributed import Client

        with Client(address, set_as_default=False) as client:  # both workers have joined
            client.wait_for_workers(2, timeout=60)
        study = write_tiny(tmp_path / "tiny.toml")
        out = tmp_path / "out"
        code = cli.main(
            [
                "study",
                "run",
                str(study),
                "--out",
                str(out),
                "--scheduler",
                address,
                "--timeout",
                "60",
                "--quiet",
            ]
        )
        assert code == 0
        df = read_rows(out)
        assert len(df) == 16 and df["worker"].nunique() == 2  # both workers ran some
        assert os.getpid() not in {int(w.split(":")[1]) for w in df["worker"]}
        meta = json.loads((out / "study.json").read_text())
        assert meta["sessions"][-1]["executor"] == "dask" and meta["sessions"][-1]["workers"] == 2
        code = cli.main(["study", "report", str(out), "--no-worst"])
        assert code == 0 and (out / "report" / "ecdf_L2.png").is_file()
    finally:
        for p in reversed(procs):
            stop_group(p)
    for p in procs:
        assert not group_alive(p.pid) and not ps_session(p.pid)


def test_ctrl_c_keeps_rows_closes_the_cluster_and_resumes(tmp_path: Path) -> None:
    study = tmp_path / "many.toml"
    study.write_text(
        "[study]\nname = 'many'\n[settings]\nduration = 0.02\n[controllers.smc]\nlaw = 'reduced'\n"
        "[uncertainty.grid]\npayload = {start = 0, stop = 10, num = 400}\n"
    )
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [
            str(BIN / "smcvel-pin"),
            "study",
            "run",
            str(study),
            "--out",
            str(out),
            "--workers",
            "2",
            "--flush-interval",
            "0.2",
            "--quiet",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and not list((out / "rows").glob("part-*.parquet")):
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.1)
        os.kill(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 130, err
        assert "run the same command again to resume" in err
        deadline = time.monotonic() + 20
        while group_alive(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not ps_session(proc.pid), ps_session(proc.pid)  # the cluster is gone
    finally:
        if proc.poll() is None or group_alive(proc.pid):
            stop_group(proc)
    saved = len(read_rows(out))
    assert 0 < saved < 400
    result = run_study(study, out, executor="serial", limit=3)
    assert result.skipped == saved and result.ran == 3


@pytest.mark.parametrize("workers", [1])
def test_embedded_cluster_through_the_cli(tmp_path: Path, capsys, workers: int) -> None:  # type: ignore[no-untyped-def]
    study = write_tiny(tmp_path / "tiny.toml")
    out = tmp_path / "out"
    assert (
        cli.main(
            [
                "study",
                "run",
                str(study),
                "--out",
                str(out),
                "--workers",
                str(workers),
                "--log-runs",
                "1",
                "--quiet",
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert "16 runs done (16 ok" in printed and "overhead" in printed
    assert (out / "logs" / "run-000001.npz").is_file() and (out / "runs.csv").is_file()
    assert (
        cli.main(["study", "run", str(study), "--out", str(out), "--quiet", "--executor", "serial"])
        == 0
    )
    assert "0 runs done" in capsys.readouterr().out
    assert cli.main(["study", "run", str(tmp_path / "none.toml")]) == 2
    assert "does not exist" in capsys.readouterr().err
