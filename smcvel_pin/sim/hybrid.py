"""The hybrid closed loop: a controller's Python ``step`` inside the native loop.

``simulate(..., backend="hybrid")`` runs the plant, motors, sensors and per-step records
in C++ (:mod:`smcvel_pin.sim.native`) and calls the controller, any
:class:`~smcvel_pin.control.Controller` (a user's own too), from there every control
period (``cpp/python_controller.hpp``). What a study of a Python controller runs on: its
runs equal the Python loop's bit for bit (``tests/native/test_hybrid.py``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .native import NativeRun
from .records import _log_signals


class HybridRun(NativeRun):
    """A :func:`simulate` run whose chunks run in C++ but for the controller: its Python
    ``step`` (any :class:`~smcvel_pin.control.Controller`, a user's own too) is called from
    the C++ loop every control period (``backend="hybrid"``).

    The call goes through :meth:`_Run.command`, the Python loop's own: the same arguments
    (q, q̇ as lists, as arrays, the reference row), the same signals, the same typed errors
    at the same step. The signals stay Python objects (any names, any count): each logged
    row takes those of the last control step that recorded them, as in the Python loop.
    As with the native loop, the :class:`~smcvel_pin.sim.plant.Plant` object is brought up
    to date when the run ends: a controller that reads the plant itself (not its
    measurements) during the run belongs on the Python loop.
    """

    backend = "hybrid"

    def controller_args(self, truth: Any) -> tuple[Any, dict[str, Any]]:
        self.signal_names = ()
        self.signal_history = []
        n = self.n
        spec: dict[str, Any] = {"controller": "python", "joint": np.zeros((n, 0))}
        spec |= {"params": np.zeros(0), "state": np.zeros(0)}
        spec |= {"command": self.command}
        spec |= {"qa": np.zeros(n), "va": np.zeros(n)}  # what the controller gets as qa, va
        return None, spec

    def log_signals(self, t: np.ndarray, log: np.ndarray) -> dict[str, np.ndarray]:
        history = self.signal_history
        assert history is not None
        # the last control step that recorded at or before each row (as _Run.signals)
        last = np.searchsorted([ti for ti, _ in history], t, side="right") - 1
        dicts = [history[i][1] if i >= 0 else {} for i in last.tolist()]
        del history[:-1]  # a later row may still take the last one
        return _log_signals(dicts, self.n)

    def close(self) -> None:
        super().close()
        # the C++ run holds self.command, a cycle the garbage collector cannot see into
        self.native = None


__all__ = ["HybridRun"]
