"""Where a study's runs execute: in this process, in local processes, or on Dask.

Every executor takes tasks (tuples of run indices, :func:`~smcvel_pin.studies.runner.tasks`:
batches of runs, each stepped by one ``simulate_batch`` call) and yields ``(row, log)`` per
run as tasks finish, in any order (rows carry their run index; nothing depends on the
order). At most a few tasks per worker are in flight, so memory does not grow with the
number of runs.

- :class:`SerialExecutor`: one run after the other, here.
- :class:`ProcessExecutor`: a ``ProcessPoolExecutor`` ("spawn"); a worker that dies breaks
  the pool: the study stops with its finished rows saved (run again to resume).
- :class:`DaskExecutor`: ``dask.distributed``. By default an embedded ``LocalCluster``
  (one single-threaded worker process per core, on 127.0.0.1, no dashboard); with a
  scheduler address or a ``Client`` an existing cluster is used unchanged. A task whose
  worker dies is run again elsewhere (the scheduler's ``allowed-failures``), and a task
  that raises is retried (``retries``). The embedded cluster and its client are closed at
  the end and on Ctrl-C; a cluster given is left running.

In a script, create a process or embedded-cluster executor under
``if __name__ == "__main__":`` (workers are started with "spawn").
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import sys
import threading
import time
import uuid
from collections.abc import Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from ..exceptions import SchedulerUnavailableError, SmcvelError, StudyError
from .runner import Prepared, execute_points, execute_task
from .schema import LOOPS

#: Executor names of :func:`~smcvel_pin.studies.run_study`.
EXECUTORS = ("dask", "processes", "serial")

Result = tuple[dict[str, Any], Any]


class SerialExecutor:
    """Runs in this process."""

    name = "serial"

    def __init__(self, prepared: Prepared) -> None:
        self.prepared = prepared
        self.threads = 1

    def map(self, tasks: Iterable[tuple[int, ...]], logs: set[int]) -> Iterator[Result]:
        for task in tasks:
            yield from execute_points(self.prepared, task, logs)

    def close(self) -> None:
        pass


class ProcessExecutor:
    """Runs in ``workers`` local processes (started with "spawn")."""

    name = "processes"

    def __init__(self, prepared: Prepared, workers: int) -> None:
        self.payload = prepared.payload()
        self.threads = workers
        context = multiprocessing.get_context("spawn")
        self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=context)
        self.finished = 0

    def map(self, tasks: Iterable[tuple[int, ...]], logs: set[int]) -> Iterator[Result]:
        todo = iter(tasks)
        window = 4 * self.threads
        pending: set[Any] = set()
        while True:
            for task in todo:
                wanted = tuple(i for i in task if i in logs)
                pending.add(self.pool.submit(execute_task, self.payload, task, wanted))
                if len(pending) >= window:
                    break
            if not pending:
                return
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                try:
                    results = future.result()
                    self.finished += 1
                    yield from results
                except Exception as exc:
                    if type(exc).__name__ == "BrokenProcessPool":
                        raise SmcvelError(
                            "a worker process died; the finished rows are saved: run the "
                            "study again to resume (the dask executor retries lost runs)"
                            + (_script_hint() if not self.finished else "")
                        ) from exc
                    raise

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


#: What a script that starts workers needs (they re-import it: "spawn").
GUARD_HINT = 'a script that runs a study must call it under if __name__ == "__main__":'


def refuse_worker_import() -> None:
    """Refuse to start a study while a spawned worker process imports the user's script.

    Workers start with "spawn": each runs the main script again to find its functions. A
    call at the script's top level (no ``if __name__ == "__main__":``) would, in every
    worker, run its studies again and start workers of its own. ``_inheriting`` is how
    :mod:`multiprocessing` itself detects this (``spawn._check_not_importing_main``).
    """
    if getattr(multiprocessing.current_process(), "_inheriting", False):
        raise StudyError(f"a worker process is importing your script: {GUARD_HINT}")


def _script_hint() -> str:
    """The guard hint when __main__ is a script file (else nothing)."""
    main = sys.modules.get("__main__")
    return f"; {GUARD_HINT}" if getattr(main, "__file__", None) else ""


def _normalize_address(address: str) -> str:
    if not isinstance(address, str) or not address.strip():
        raise SchedulerUnavailableError(f"scheduler address {address!r} is not an address")
    address = address.strip()
    if "://" not in address:
        address = f"tcp://{address}"
    proto, _, rest = address.partition("://")
    host, _, port = rest.rpartition(":")
    if proto not in ("tcp", "tls", "inproc", "ws", "wss") or not host or not port.isdigit():
        raise SchedulerUnavailableError(
            f"scheduler address {address!r} is not allowed: give tcp://host:port"
        )
    return address


class DaskExecutor:
    """Runs on a Dask cluster: an embedded LocalCluster, a scheduler address, or a client.

    Args:
        prepared: the study.
        workers: worker processes of the embedded cluster (default: the cores).
        scheduler: an existing scheduler's address, "tcp://host:port".
        client: an existing ``dask.distributed.Client`` (left open at the end).
        retries: how often a run that raised is tried again.
        timeout: seconds to wait for a scheduler to answer, and for a first worker.
        allowed_failures: worker deaths a run survives (the embedded cluster only).
    """

    name = "dask"

    def __init__(
        self,
        prepared: Prepared,
        *,
        workers: int | None = None,
        scheduler: str | None = None,
        client: Any = None,
        retries: int = 2,
        timeout: float = 5.0,
        allowed_failures: int = 5,
    ) -> None:
        import dask
        from distributed import Client, LocalCluster

        self.payload = prepared.payload()
        self.retries = retries
        self.session = uuid.uuid4().hex[:8]
        self._own_client = self._own_cluster = False
        self._live: dict[Any, tuple[int, ...]] = {}
        self.cluster: Any = None
        if sum(x is not None for x in (scheduler, client)) > 1:
            raise StudyError("give a scheduler address or a client, not both")
        if client is not None:
            self.client = client
        elif scheduler is not None:
            address = _normalize_address(scheduler)
            try:
                _probe(address, timeout)
                self.client = Client(address, timeout=f"{timeout}s", set_as_default=False)
            except SchedulerUnavailableError:
                raise
            except (OSError, TimeoutError) as exc:
                raise SchedulerUnavailableError(
                    f"the scheduler at {address} did not answer within {timeout:g} s ({exc})"
                ) from exc
            except Exception as exc:  # something else listens there, and answered garbage
                raise SchedulerUnavailableError(
                    f"what answers at {address} is not a Dask scheduler "
                    f"({type(exc).__name__}: {exc})"
                ) from exc
            self._own_client = True
        else:
            n = workers or os.cpu_count() or 1
            with (
                dask.config.set({"distributed.scheduler.allowed-failures": allowed_failures}),
                _starting("the embedded Dask cluster"),
            ):
                self.cluster = LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                    # no dashboard; its bare HTTP server on a free port of 127.0.0.1
                    scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
                    silence_logs=logging.ERROR,
                    preload=["smcvel_pin.studies._worker"],
                )
            self._own_cluster = True
            self.client = Client(self.cluster, set_as_default=False)
            self._own_client = True
        try:
            self.client.wait_for_workers(1, timeout=max(timeout, 30.0 if self._own_cluster else 0))
        except (OSError, TimeoutError) as exc:
            self.close()
            raise SchedulerUnavailableError(
                f"the scheduler at {self.client.scheduler.address} has no workers "
                f"(none joined within {timeout:g} s)"
            ) from exc
        self.threads = sum(self.client.nthreads().values())

    def map(self, tasks: Iterable[tuple[int, ...]], logs: set[int]) -> Iterator[Result]:
        from distributed import as_completed

        todo = iter(tasks)
        window = max(8, 4 * self.threads)
        live = self._live

        def submit(task: tuple[int, ...]) -> Any:
            future = self.client.submit(
                execute_task,
                self.payload,
                task,
                tuple(i for i in task if i in logs),
                key=f"smcvel-run-{self.session}-{task[0]}",
                pure=False,
                retries=self.retries,
            )
            live[future] = task
            return future

        first = [submit(i) for _, i in zip(range(window), todo)]
        queue = as_completed(first, loop=self.client.loop)
        checked = time.monotonic()
        for future in queue:
            if time.monotonic() - checked > 2.0:  # workers may join (or leave) a cluster
                self.threads = max(self.threads, sum(self.client.nthreads().values()))
                checked = time.monotonic()
            task = live.pop(future)
            try:
                results = future.result()
            except Exception as exc:
                what = f"run {task[0]}"
                if len(task) > 1:
                    what = f"the {len(task)} runs {task[0]}..{task[-1]}"
                raise SmcvelError(f"{what} failed on the cluster: {exc!r}") from exc
            finally:
                future.release()
            yield from results
            for j in todo:
                queue.add(submit(j))
                break
        live.clear()

    def close(self) -> None:
        """Close what this executor opened (a client given to it is left open, with this
        study's unfinished tasks cancelled)."""
        if self._live:
            self.client.cancel(list(self._live))
            self._live.clear()
        if self._own_client:
            self.client.close()
        if self._own_cluster and self.cluster is not None:
            self.cluster.close()
            self.cluster = None


def _probe(address: str, timeout: float) -> None:
    """Raise unless a Dask scheduler answers the handshake at ``address`` within about
    ``timeout`` s.

    Dask's own timeout covers a refused or unanswered connection, not a server that takes it
    and never answers (another program's port): there its handshake waits for ever, in
    ``Client`` as in ``distributed.comm.connect``. The probe bounds the handshake with
    ``asyncio.wait_for``, whose cancellation closes the connection (no thread nor socket
    left behind), on an event loop of its own (a caller may be running one: Jupyter).
    """
    import asyncio

    from distributed.comm import connect

    async def handshake() -> None:
        comm = await asyncio.wait_for(connect(address, timeout=timeout), timeout + 1.0)
        await comm.close()

    box: dict[str, BaseException] = {}

    def run() -> None:
        try:
            asyncio.run(handshake())
        except BaseException as exc:  # handed over to the caller
            box["error"] = exc

    thread = threading.Thread(target=run, name="smcvel-scheduler-probe", daemon=True)
    thread.start()
    thread.join(timeout + 5.0)
    error = box.get("error")
    if thread.is_alive() or isinstance(error, TimeoutError):  # wait_for gave up
        raise SchedulerUnavailableError(
            f"what listens at {address} took the connection but did not answer as a Dask "
            f"scheduler within {timeout:g} s (another program's port?)"
        )
    if error is not None:
        raise error


@contextlib.contextmanager
def _starting(what: str) -> Iterator[None]:
    """A worker process that fails to start: one line, with the likely cause."""
    try:
        yield
    except RuntimeError as exc:
        raise StudyError(f"{what} could not start its workers ({exc}){_script_hint()}") from exc


def make_executor(
    name: str,
    prepared: Prepared,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client: Any = None,
    retries: int = 2,
    timeout: float = 5.0,
) -> SerialExecutor | ProcessExecutor | DaskExecutor:
    """The executor called ``name`` (see :data:`EXECUTORS`)."""
    check_executor(name, prepared, workers=workers, scheduler=scheduler, client=client)
    if name == "serial":
        return SerialExecutor(prepared)
    if name == "processes":
        return ProcessExecutor(prepared, workers or os.cpu_count() or 1)
    return DaskExecutor(
        prepared,
        workers=workers,
        scheduler=scheduler,
        client=client,
        retries=retries,
        timeout=timeout,
    )


def check_executor(
    name: str,
    prepared: Prepared,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client: Any = None,
) -> None:
    """The typed error for an executor ``name`` or options it refuses (before anything is
    started or written)."""
    if name not in EXECUTORS:
        loop = (
            " (the loop, auto, python, native or hybrid, is the study's [settings] loop)"
            if name in LOOPS
            else ""
        )
        raise StudyError(f"unknown executor {name!r}; known: {', '.join(EXECUTORS)}{loop}")
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise StudyError(f"workers = {workers!r} is not allowed: an integer >= 1")
    if name == "serial" and workers not in (None, 1):
        raise StudyError(
            f"workers = {workers} with the serial executor, which runs in this process: "
            "--workers is for the processes and dask executors"
        )
    if (scheduler is not None or client is not None) and name != "dask":
        raise StudyError(f"a scheduler or a client needs the dask executor, not {name!r}")
    if (scheduler is not None or client is not None) and workers is not None:
        raise StudyError("--workers is for the embedded cluster; an existing cluster keeps its own")
    if name != "serial":
        local = sorted(lbl for lbl, p in prepared.factories.items() if p.startswith("__main__:"))
        if local:
            raise StudyError(
                f"controller(s) {', '.join(local)} come from a factory defined in __main__, "
                f"which {name} workers cannot import; move it to a module or use the serial "
                "executor"
            )


__all__ = [
    "EXECUTORS",
    "DaskExecutor",
    "ProcessExecutor",
    "SerialExecutor",
    "check_executor",
    "make_executor",
]
