"""Preloaded into the embedded cluster's worker processes: Ctrl-C at the terminal reaches
the whole process group; the driver handles it (saves the rows, closes the cluster), so
the workers ignore it rather than print tracebacks while they are being closed."""

from __future__ import annotations

import signal
import threading
from typing import Any


def dask_setup(worker: Any) -> None:
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
