"""run_study: rows as runs finish, resume after an interruption, the same rows on every
executor and any number of workers, logs on request, and errors before any run."""

from __future__ import annotations

import json
import socket
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import needs_native
from studyutil import stable, tiny_study

from smcvel_pin.exceptions import SchedulerUnavailableError, StudyError, UnknownKeywordError
from smcvel_pin.sim.log import SimulationLog
from smcvel_pin.studies import read_rows, run_study
from smcvel_pin.studies.runner import HEAD_COLUMNS, metric_columns


def test_serial_rows_metadata_and_csv(tmp_path: Path) -> None:
    out = tmp_path / "tiny"
    result = run_study(tiny_study(), out, executor="serial", logs=[3])
    assert (result.ran, result.skipped, result.finished, result.ok) == (16, 0, 16, 16)
    df = read_rows(out)
    assert list(df["run"]) == list(range(16))
    for column in [
        *HEAD_COLUMNS,
        "payload",
        "inertia_scale_2",
        "resistance_scale_0",
        "coulomb",
        *metric_columns(3),
        "status",
        "diverged_at",
        "wall_time",
    ]:
        assert column in df.columns, column
    assert (df["status"] == "ok").all() and df["diverged_at"].isna().all()
    assert (df["L2"] > 0).all() and (df["peak_current"] > 0).all() and (df["energy"] != 0).all()
    meta = json.loads((out / "study.json").read_text())
    assert set(meta["versions"]) >= {"smcvel_pin", "pinocchio", "numpy"}
    assert meta["study"]["study"]["name"] == "tiny" and meta["plan"]["n_runs"] == 16
    assert meta["sessions"][-1]["ran"] == 16 and not meta["sessions"][-1]["interrupted"]
    csv = pd.read_csv(out / "runs.csv")  # plain pandas reads it right
    assert list(csv.columns) == list(df.columns)
    assert (
        np.allclose(csv["L2"], df["L2"]) and csv["controller"].tolist() == df["controller"].tolist()
    )
    log = SimulationLog.load(out / "logs" / "run-000003.npz")
    assert len(log) > 10 and not (out / "logs" / "run-000002.npz").exists()


def test_interrupted_study_resumes(tmp_path: Path) -> None:
    out = tmp_path / "resume"

    def interrupt(done: int, todo: int) -> None:
        if done == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(tiny_study(), out, executor="serial", batch_size=2, progress=interrupt)
    kept = read_rows(out)["run"].tolist()  # every finished row was kept (in any order:
    assert len(kept) == len(set(kept)) == 5  # batches finish together)
    again = run_study(tiny_study(), out, executor="serial")
    assert (again.skipped, again.ran, again.finished) == (5, 11, 16)
    nothing = run_study(tiny_study(), out, executor="serial")
    assert nothing.ran == 0 and nothing.finished == 16
    whole = tmp_path / "whole"
    run_study(tiny_study(), whole, executor="serial")
    pd.testing.assert_frame_equal(stable(out), stable(whole), check_exact=True)
    sessions = json.loads((out / "study.json").read_text())["sessions"]
    assert [s["interrupted"] for s in sessions] == [True, False, False]


def test_a_second_ctrl_c_while_the_rows_are_saved_waits_for_them(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A terminal's Ctrl-C twice: the second lands while the finished rows are written.
    It is held back until they are on disk, then raised; no row is lost or written twice."""
    import os
    import signal

    from smcvel_pin.studies.store import ResultStore

    out = tmp_path / "twice"
    real_append = ResultStore.append

    def append_under_fire(self, rows):  # type: ignore[no-untyped-def]
        os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C again, in the middle of the write
        time.sleep(0.01)
        return real_append(self, rows)

    def interrupt(done: int, todo: int) -> None:
        if done == 5:
            monkeypatch.setattr(ResultStore, "append", append_under_fire)
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(tiny_study(), out, executor="serial", batch_size=2, progress=interrupt)
    monkeypatch.setattr(ResultStore, "append", real_append)
    kept = sorted(read_rows(out)["run"])
    assert len(kept) == len(set(kept)) == 5
    parts = pd.read_parquet(out / "rows")
    assert sorted(parts["run"]) == kept  # on disk once each, not only after dedup
    sessions = json.loads((out / "study.json").read_text())["sessions"]
    assert [(x["interrupted"], x["finished"]) for x in sessions] == [(True, 5)]
    assert "ended" in sessions[0]


def test_limit_runs_part_of_a_study(tmp_path: Path) -> None:
    first = run_study(tiny_study(), tmp_path, executor="serial", limit=3)
    assert first.finished == 3 and "run the same command again" in first.text()
    assert run_study(tiny_study(), tmp_path, executor="serial").ran == 13


def test_same_rows_on_every_executor_and_worker_count(tmp_path: Path) -> None:
    study = tiny_study()
    reference = stable(_run(study, tmp_path / "serial", executor="serial"))
    for name, kw in (("processes", {"workers": 1}), ("dask", {"workers": 2})):
        out = tmp_path / name
        _run(study, out, executor=name, **kw)
        pd.testing.assert_frame_equal(stable(out), reference, check_exact=True)
    assert read_rows(tmp_path / "dask")["worker"].nunique() == 2


@needs_native
def test_same_rows_on_every_simulation_loop(tmp_path: Path) -> None:
    """[settings] loop: the Python loop, the native one and the hybrid one (the
    controllers' Python steps in the native loop) give the same rows, bit for bit."""
    import dataclasses

    study = tiny_study()
    frames = {}
    for loop in ("python", "native", "hybrid"):
        settings = dataclasses.replace(study.settings, loop=loop)
        out = tmp_path / loop
        run_study(dataclasses.replace(study, settings=settings), out, executor="serial")
        frames[loop] = stable(out)
    pd.testing.assert_frame_equal(frames["native"], frames["python"], check_exact=True)
    pd.testing.assert_frame_equal(frames["hybrid"], frames["python"], check_exact=True)


def test_batches_give_the_python_loops_rows(tmp_path: Path) -> None:
    """A task is a batch of runs (one ``simulate_batch`` call) on any executor; the same
    rows, bit for bit, as one by one in Python, half of them diverging at different steps
    (a speed limit of 1 rad/s)."""
    import dataclasses

    from smcvel_pin.studies.runner import prepare, tasks

    study = tiny_study(duration=0.03)
    frames = {}
    for loop, backend, kw in (
        ("python", "serial", {}),
        ("native", "serial", {}),
        (None, "dask", {"workers": 2}),
    ):
        settings = dataclasses.replace(study.settings, loop=loop, max_speed=1.0)
        out = tmp_path / f"{loop}-{backend}"
        run_study(dataclasses.replace(study, settings=settings), out, executor=backend, **kw)
        frames[loop, backend] = stable(out)
    python = frames["python", "serial"]
    assert (python["status"] == "diverged").sum() == 8 and python["diverged_at"].nunique() > 4
    pd.testing.assert_frame_equal(frames["native", "serial"], python, check_exact=True)
    pd.testing.assert_frame_equal(frames[None, "dask"], python, check_exact=True)
    prepared = prepare(study)
    work = tasks(prepared, list(range(16)), {3}, workers=2)
    assert sorted(i for t in work for i in t) == list(range(16))
    assert sorted(len(t) for t in work) == [8, 8]  # at least 8 a batch
    many = tasks(prepared, list(range(200)), set(), workers=2)  # 50 a batch: 4 of them
    assert sorted(len(t) for t in many) == [50] * 4
    assert sorted(len(t) for t in tasks(prepared, list(range(300)), set(), 1)) == [60] * 5


def test_without_the_extension_the_hybrid_loop_is_not_offered(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """With no native loop a user's own controller runs on the Python loop without a hint
    at the hybrid loop it cannot use."""
    import dataclasses

    from smcvel_pin.sim import native
    from smcvel_pin.studies import ControllerSpec
    from smcvel_pin.studies.runner import prepare

    monkeypatch.setattr(native, "available", lambda: False)
    mine = (ControllerSpec("mine", "helpers:gravity_pd", {}),)
    study = dataclasses.replace(tiny_study(), controllers=mine)
    assert prepare(study).python_loop == ()


@needs_native
def test_a_controller_on_the_python_loop_is_named(tmp_path: Path) -> None:
    """A user's controller has no native form: the summary says so and names the hybrid
    loop, which gives the same rows."""
    import dataclasses

    from smcvel_pin.studies import ControllerSpec

    mine = (ControllerSpec("mine", "helpers:gravity_pd", {}),)
    study = dataclasses.replace(tiny_study(), controllers=mine)
    result = run_study(study, tmp_path / "auto", executor="serial")
    assert result.python_loop == ("mine",)
    assert 'mine ran on the Python loop (no native form): [settings] loop = "hybrid"' in (
        result.text()
    )
    hybrid = dataclasses.replace(study.settings, loop="hybrid")
    again = run_study(
        dataclasses.replace(study, settings=hybrid), tmp_path / "hybrid", executor="serial"
    )
    assert again.python_loop == () and "Python loop" not in again.text()
    pd.testing.assert_frame_equal(
        stable(tmp_path / "hybrid"), stable(tmp_path / "auto"), check_exact=True
    )


def _run(study, out, **kw):  # type: ignore[no-untyped-def]
    run_study(study, out, **kw)
    return out


def test_diverging_and_failing_runs_are_rows(tmp_path: Path) -> None:
    from smcvel_pin.sim.sensing import Sensing, Sensor
    from smcvel_pin.studies import Study, StudySettings

    # a gain far too high behind a quantized encoder: the state runs away within 20 ms
    study = Study(
        controllers={"id": {"kv": 5e5, "ki": 0.0}, "smc": {"law": "reduced"}},
        sensing={"encoder_counts": 2**16},
        settings=StudySettings(duration=0.05),
    )
    run_study(study, tmp_path, executor="serial")
    df = read_rows(tmp_path).set_index("controller")
    assert list(df["status"]) == ["diverged", "ok"]
    div = df.loc["id"]
    assert 0 < div["diverged_at"] < 0.05 and div["diverged_joint"] >= 0
    # the voltage limit (SimulationSettings.max_voltage) trips before the speed limit
    assert div["diverged_quantity"] in ("voltage", "velocity") and "diverged" in div["message"]
    assert np.isfinite(div["L2"]) and div["steps"] < 5000  # the metrics up to there
    # a NaN state goes through the encoder (the loop then reports the divergence)
    sensor = Sensor(Sensing(encoder_resolution=1e-3), [0.0, 0.0], [0.0, 0.0], 1e-5)
    q = sensor._quantize([float("nan"), 0.0012])
    assert np.isnan(q[0]) and q[1] == 1e-3


def test_a_study_resumes_on_another_loop(tmp_path: Path) -> None:
    """The loop is not part of a study's identity (every loop gives the same rows): begun
    in Python, resumed on the default loop, the rows are those of one session."""
    import dataclasses

    study = tiny_study()

    def on(loop: str):  # type: ignore[no-untyped-def]
        return dataclasses.replace(study, settings=dataclasses.replace(study.settings, loop=loop))

    run_study(on("python"), tmp_path / "mixed", executor="serial", limit=5)
    again = run_study(on("auto"), tmp_path / "mixed", executor="serial")
    assert (again.skipped, again.ran) == (5, 11)
    run_study(study, tmp_path / "whole", executor="serial")
    pd.testing.assert_frame_equal(
        stable(tmp_path / "mixed"), stable(tmp_path / "whole"), check_exact=True
    )


def test_a_folder_of_another_study_is_refused(tmp_path: Path) -> None:
    run_study(tiny_study(), tmp_path, executor="serial", limit=1)
    with pytest.raises(StudyError, match=r"another study .* differs in \[study\] seed\)"):
        run_study(tiny_study(seed=8), tmp_path, executor="serial")
    with pytest.raises(StudyError, match=r"differs in \[settings\] duration\)"):
        run_study(tiny_study(duration=0.02), tmp_path, executor="serial")


def test_out_that_cannot_be_written(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for out in (blocker, blocker / "sub"):
        with pytest.raises(StudyError, match="--out"):
            run_study(tiny_study(), out, executor="serial")


def test_scheduler_that_does_not_answer_fails_fast(tmp_path: Path) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # closed again: nothing listens there
    t0 = time.perf_counter()
    with pytest.raises(SchedulerUnavailableError, match=f"127.0.0.1:{port} did not answer"):
        run_study(tiny_study(), tmp_path, scheduler=f"tcp://127.0.0.1:{port}", timeout=2.0)
    assert time.perf_counter() - t0 < 10.0
    assert not list((tmp_path / "rows").glob("*.parquet"))
    for bad in ("", "tcp://127.0.0.1", "http://host:1"):
        with pytest.raises(SchedulerUnavailableError, match="address"):
            run_study(tiny_study(), tmp_path, scheduler=bad)


def test_a_server_that_takes_the_connection_and_never_answers(tmp_path: Path) -> None:
    """Another program's port (it accepts, then says nothing): Dask's handshake would wait
    for ever; the study gives up after its timeout, with one typed line, and leaves no
    thread nor connection behind."""
    import os
    import threading

    fds = len(os.listdir("/proc/self/fd"))
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen()  # the kernel completes the connection; nobody ever answers
        port = server.getsockname()[1]
        t0 = time.perf_counter()
        for _ in range(2):
            with pytest.raises(SchedulerUnavailableError, match="^what listens at .* did not"):
                run_study(tiny_study(), tmp_path, scheduler=f"tcp://127.0.0.1:{port}", timeout=1)
        assert time.perf_counter() - t0 < 12.0
        assert [t.name for t in threading.enumerate() if t.name.startswith("smcvel")] == []
        assert len(os.listdir("/proc/self/fd")) <= fds + 1  # the server's own socket
    assert not list((tmp_path / "rows").glob("*.parquet"))


def test_bad_call_arguments(tmp_path: Path) -> None:
    with pytest.raises(StudyError, match="unknown executor 'mpi'"):
        run_study(tiny_study(), tmp_path / "fresh", executor="mpi")
    assert not (tmp_path / "fresh").exists()  # refused before anything is written
    with pytest.raises(
        StudyError, match=r"known: dask, processes, serial \(the loop, .*\[settings\]"
    ):
        run_study(tiny_study(), tmp_path, executor="native")
    with pytest.raises(StudyError, match="run index 16 is not allowed"):
        run_study(tiny_study(), tmp_path, executor="serial", logs=[16])
    with pytest.raises(StudyError, match="needs the dask executor"):
        run_study(tiny_study(), tmp_path, executor="serial", scheduler="tcp://127.0.0.1:1")
    with pytest.raises(StudyError, match="workers = 0"):
        run_study(tiny_study(), tmp_path, executor="processes", workers=0)
    with pytest.raises(StudyError, match="workers = 2 with the serial executor"):
        run_study(tiny_study(), tmp_path, executor="serial", workers=2)
    with pytest.raises(
        UnknownKeywordError,
        match=r"^run_study\(\) has no keyword 'backend': it is executor= now \(where the "
        r"runs run: serial, processes or dask\); how each run is stepped is the study's "
        r"\[settings\] loop$",
    ):
        run_study(tiny_study(), tmp_path, backend="serial")


def test_one_session_at_a_time_per_folder(tmp_path: Path) -> None:
    from smcvel_pin.studies.runner import prepare
    from smcvel_pin.studies.store import ResultStore

    study = tiny_study()
    holder = ResultStore(tmp_path, study.to_json(), prepare(study).columns())
    try:
        with pytest.raises(StudyError, match="another session is writing"):
            run_study(study, tmp_path, executor="serial")
    finally:
        holder.close()
    assert run_study(study, tmp_path, executor="serial", limit=1).ran == 1


def test_an_interruption_says_what_it_kept(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Ctrl-C before any run finished: the message says nothing new was saved, and runs.csv
    still has the study's columns (pandas reads it); after some runs, how many were kept."""
    from studyutil import write_tiny

    from smcvel_pin import cli
    from smcvel_pin.studies import executors

    real = executors.execute_points
    calls = {"n": 0, "stop_at": 1}

    def interrupted(*args, **kw):  # type: ignore[no-untyped-def]
        calls["n"] += 1
        if calls["n"] >= calls["stop_at"]:
            raise KeyboardInterrupt
        return real(*args, **kw)

    monkeypatch.setattr(executors, "execute_points", interrupted)
    toml = write_tiny(tmp_path / "tiny.toml")
    argv = ["study", "run", str(toml), "--executor", "serial", "--quiet"]
    empty = tmp_path / "empty"
    assert cli.main([*argv, "--out", str(empty)]) == 130
    assert "no run finished in this session (0 of 16 saved" in capsys.readouterr().err
    csv = pd.read_csv(empty / "runs.csv")
    assert len(csv) == 0 and list(csv.columns)[:2] == ["run", "plant"]
    calls.update(n=0, stop_at=2)  # after the first task: a batch of runs
    some = tmp_path / "some"
    assert cli.main([*argv, "--out", str(some)]) == 130
    err = capsys.readouterr().err
    kept = len(read_rows(some))
    assert kept >= 1 and f"{kept} finished run(s) saved in {some}/ ({kept} of 16 in all)" in err
    calls.update(n=0, stop_at=1)  # again, stopped before any run: not the last session's count
    assert cli.main([*argv, "--out", str(some)]) == 130
    assert f"no run finished in this session ({kept} of 16 saved" in capsys.readouterr().err
