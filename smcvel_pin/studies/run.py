"""Running a study: :func:`run_study`, on any executor, resumable, rows saved as they finish.

Everything that can be wrong with the input is checked before the first run: the study
(and the robot, its controllers built once), the output folder, the executor and the
scheduler. Then the runs not yet in the output folder are sent to the executor; finished
rows are buffered and written as one Parquet part per batch (``batch_size`` rows or
``flush_interval`` seconds), and on Ctrl-C or an error the rows already finished are
written before the executor is closed. Running the same study into the same folder again
resumes: saved runs are skipped.

The driver keeps no rows, only counts, so its memory does not grow with the number of runs.
"""

from __future__ import annotations

import contextlib
import datetime
import math
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from .._validation import known_keywords, renamed_keyword
from ..exceptions import StudyError, Terminated
from .executors import check_executor, make_executor, refuse_worker_import
from .runner import execute_point, prepare, tasks
from .spec import Study, load_study
from .store import LOGS_DIR, ResultStore, check_writable, export_csv, session_entry

ProgressCallback = Callable[[int, int], None]


@known_keywords
@dataclass(frozen=True)
class StudyRun:
    """What a call of :func:`run_study` did.

    Attributes:
        out: the output folder.
        n_runs: runs in the study; finished: runs saved in the folder now (all sessions);
        ran: runs done in this call; skipped: runs found already saved.
        ok, diverged, errors: statuses of the runs done in this call.
        executor, workers: where they ran (workers: worker threads).
        startup_time: seconds to start the executor (an embedded cluster) [s].
        wall_time: seconds from the first submission to the last row saved [s].
        run_time: the sum of the runs' own wall times [s].
        overhead: wall_time × workers / run_time − 1 (the executor's cost; NaN if no run).
        python_loop: the controllers that ran on the Python loop because they have no
            native form (``[settings] loop = "hybrid"`` runs them in the native loop).
    """

    out: Path
    n_runs: int
    finished: int
    ran: int
    skipped: int
    ok: int
    diverged: int
    errors: int
    executor: str
    workers: int
    startup_time: float
    wall_time: float
    run_time: float
    overhead: float
    python_loop: tuple[str, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["out"] = str(self.out)
        return d

    def text(self) -> str:
        """A few lines for the terminal."""
        lines = [
            f"{self.ran} runs done ({self.ok} ok, {self.diverged} diverged, {self.errors} "
            f"errors), {self.skipped} found already saved; {self.finished} of {self.n_runs} "
            f"in {self.out}/",
        ]
        if self.ran:
            lines.append(
                f"{self.executor} on {self.workers} worker(s): {self.wall_time:.1f} s wall "
                f"(+{self.startup_time:.1f} s start-up), runs' own time {self.run_time:.1f} s, "
                f"overhead {100 * self.overhead:.1f} % (wall x workers / run time - 1"
                + ("; runs this short are mostly start-up)" if self.run_time < 1.0 else ")")
            )
        if self.ran and self.python_loop:
            names = ", ".join(self.python_loop)
            lines.append(
                f"{names} ran on the Python loop (no native form): [settings] loop = "
                '"hybrid" calls it from the native loop, about twice as fast, the same rows'
            )
        if self.finished < self.n_runs:
            lines.append("run the same command again to run the rest")
        else:
            lines.append(f"next: smcvel-pin study report {self.out}")
        return "\n".join(lines)


def _indices(values: Iterable[int], n: int, what: str) -> set[int]:
    out = set()
    for v in values:
        if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < n:
            raise StudyError(f"{what}: run index {v!r} is not allowed: 0 .. {n - 1}")
        out.add(int(v))
    return out


def _positive(value: Any, name: str, *, integer: bool) -> None:
    kind = int if integer else (int, float)
    if (
        isinstance(value, bool)
        or not isinstance(value, kind)
        or not value > 0
        or (not integer and not math.isfinite(value))
    ):
        raise StudyError(
            f"{name} = {value!r} is not allowed: it must be {'an integer ' if integer else ''}> 0"
        )


@known_keywords
def run_study(
    study: Study | str | Path | Mapping[str, Any],
    out: str | Path,
    *,
    executor: str = "dask",
    workers: int | None = None,
    scheduler: str | None = None,
    client: Any = None,
    logs: Iterable[int] = (),
    limit: int | None = None,
    batch_size: int = 64,
    flush_interval: float = 10.0,
    progress: bool | ProgressCallback = False,
    retries: int = 2,
    timeout: float = 5.0,
    csv: bool = True,
) -> StudyRun:
    """Run the study's runs not yet saved in ``out``.

    Args:
        study: a :class:`Study`, its tables, a TOML file or a shipped study's name.
        out: the output folder (see :mod:`smcvel_pin.studies.store`).
        executor: where the runs run, "dask" (default), "processes" or "serial" (how each
            run is stepped is the study's ``[settings] loop``).
        workers: local worker processes (embedded cluster, process pool); default: cores.
        scheduler: a Dask scheduler's address ("tcp://host:port"), used unchanged.
        client: a ``dask.distributed.Client`` to use (left open).
        logs: run indices whose log to keep (``logs/run-NNNNNN.npz``).
        limit: run at most this many runs in this call (the rest on a later call).
        batch_size, flush_interval: rows per Parquet part, and the longest wait [s] before
            finished rows are written.
        progress: True for a bar with rate and ETA, or a callback ``(done, todo)``.
        retries: tries again for a Dask task that raised.
        timeout: seconds to wait for a scheduler, and for its first worker.
        csv: write ``runs.csv`` at the end.

    Raises:
        StudyError: bad input, before any run (SchedulerUnavailableError for a scheduler;
            ForeignPartError for a file in ``rows/`` of another study).
        KeyboardInterrupt: Ctrl-C; :class:`~smcvel_pin.exceptions.Terminated` (one) for
            SIGTERM, which the call handles as Ctrl-C while it runs (in the main thread):
            the finished rows are saved and the workers stopped first.

    Warns:
        DamagedFileWarning: a part of ``rows/`` could not be read; it was moved to
            ``rows/damaged/`` and its runs are run again.
    """
    refuse_worker_import()
    study = load_study(study)
    prepared = prepare(study)
    _positive(batch_size, "batch_size", integer=True)
    _positive(flush_interval, "flush_interval", integer=False)
    if limit is not None:
        _positive(limit, "limit", integer=True)
    want_logs = _indices(logs, study.n_runs, "logs")
    check_executor(executor, prepared, workers=workers, scheduler=scheduler, client=client)
    check_writable(out)
    store = ResultStore(out, study.to_json(), prepared.columns())
    try:
        options = {
            "workers": workers,
            "scheduler": scheduler,
            "client": client,
            "retries": retries,
            "timeout": timeout,
        }
        with _sigterm_as_interrupt():
            return _session(
                prepared,
                store,
                executor,
                options,
                want_logs,
                limit,
                batch_size,
                flush_interval,
                progress,
                csv,
            )
    finally:
        store.close()


def _raise_terminated(number: int, frame: Any) -> None:
    raise Terminated(f"terminated by signal {number}")


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """Within the block SIGTERM raises :class:`~smcvel_pin.exceptions.Terminated` (a
    KeyboardInterrupt) where Ctrl-C raises KeyboardInterrupt: the session saves its finished
    rows and stops its workers alike."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


renamed_keyword(
    "run_study()",
    "backend",
    "executor= now (where the runs run: serial, processes or dask); how each run is stepped "
    "is the study's [settings] loop",
)


@contextlib.contextmanager
def _deferred_interrupt() -> Iterator[None]:
    """Hold Ctrl-C (SIGINT) and SIGTERM back while the block runs, then raise the first:
    rows on disk and in memory stay in step (none lost to a second signal, none written
    twice)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    previous = {
        number: signal.signal(number, lambda number, frame: held.append(number))
        for number in (signal.SIGINT, signal.SIGTERM)
    }
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
    if held and held[0] == signal.SIGTERM:
        raise Terminated(f"terminated by signal {held[0]}")
    if held:
        raise KeyboardInterrupt


def _session(
    prepared: Any,
    store: ResultStore,
    executor: str,
    options: dict[str, Any],
    want_logs: set[int],
    limit: int | None,
    batch_size: int,
    flush_interval: float,
    progress: bool | ProgressCallback,
    csv: bool,
) -> StudyRun:
    """One call's work on a locked store: connect, run what is missing, save, report."""
    study = prepared.study
    done_before = store.finished()
    todo = [i for i in range(study.n_runs) if i not in done_before]
    if limit is not None:
        todo = todo[:limit]
    t_start = time.perf_counter()
    runner = make_executor(executor, prepared, **options)  # a bad scheduler fails here
    startup = time.perf_counter() - t_start
    meta = _metadata(store, study, prepared.plan.describe(), prepared.columns())
    started = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    counts = {"ok": 0, "diverged": 0, "error": 0}
    batch: list[dict[str, Any]] = []
    run_time, ran, interrupted = 0.0, 0, True
    report = _reporter(progress, len(todo), study.name)
    t0 = last_flush = time.perf_counter()
    try:
        store.write_metadata(meta)
        for i in sorted(want_logs & done_before):  # saved rows whose log is missing
            if not (store.out / LOGS_DIR / f"run-{i:06d}.npz").is_file():
                store.save_log(i, execute_point(prepared, i, log=True)[1])
        work = tasks(prepared, todo, want_logs, runner.threads)
        for row, log in runner.map(work, want_logs):
            if log is not None:
                store.save_log(int(row["run"]), log)
            batch.append(row)
            counts[row["status"]] += 1
            run_time += float(row["wall_time"])
            ran += 1
            now = time.perf_counter()
            if len(batch) >= batch_size or now - last_flush >= flush_interval:
                with _deferred_interrupt():  # written and forgotten together, never twice
                    store.append(batch)
                    batch, last_flush = [], now
            if report is not None:
                report(ran, len(todo))
        interrupted = False
    finally:
        with _deferred_interrupt():  # a second Ctrl-C waits until the rows are saved
            if isinstance(report, _Bar):
                report.close()
            store.append(batch)
            wall = time.perf_counter() - t0
            runner.close()
            threads = runner.threads
            overhead = wall * threads / run_time - 1.0 if run_time > 0 else math.nan
            result = StudyRun(
                store.out,
                study.n_runs,
                len(done_before) + ran,
                ran,
                len(done_before),
                counts["ok"],
                counts["diverged"],
                counts["error"],
                runner.name,
                threads,
                startup,
                wall,
                run_time,
                overhead,
                prepared.python_loop,
            )
            fields = {k: v for k, v in result.as_dict().items() if k != "out"}
            meta["sessions"].append(
                session_entry(started=started, interrupted=interrupted, **fields)
            )
            store.write_metadata(meta)
            if csv and (ran or not (store.out / "runs.csv").exists()):
                export_csv(store.out)
    return result


def _metadata(
    store: ResultStore, study: Study, plan: dict[str, Any], columns: list[str]
) -> dict[str, Any]:
    from ..experiments.report import machine_info

    try:
        old = store.read_metadata()
    except StudyError:
        old = {}
    now = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    return {
        "study": study.to_dict(),
        "plan": plan,
        "columns": columns,
        "versions": machine_info(),
        "created": old.get("created", now),
        "sessions": list(old.get("sessions", [])),
    }


class _Bar:
    """A tqdm bar counting runs (rate and ETA), closed at the end or on an interruption."""

    def __init__(self, total: int, name: str) -> None:
        from tqdm.auto import tqdm

        self.bar = tqdm(total=total, desc=name, unit="run", mininterval=0.5, smoothing=0.05)

    def __call__(self, done: int, todo: int) -> None:
        self.bar.update(done - self.bar.n)

    def close(self) -> None:
        self.bar.close()


def _reporter(progress: bool | ProgressCallback, total: int, name: str) -> ProgressCallback | None:
    if callable(progress):
        return progress
    if not progress or total == 0:
        return None
    return _Bar(total, name)


__all__ = ["StudyRun", "run_study"]
