"""How a run stops: it keeps what was good up to the failing step (metrics, log rows) and
raises the typed error with the time, the step and that partial result.

:class:`_Stops` is a part of :class:`~smcvel_pin.sim.loop._Run` (and so of the native and
hybrid runs, which inherit it): every loop stops through the same code.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np

from ..control.base import Controller
from ..exceptions import ControllerFailedError, SimulationStoppedError
from .checks import _bad_command, _Crash, _rows, diverged
from .metrics import MetricAccumulator
from .plant import Plant
from .records import _floats
from .settings import SimulationSettings

if TYPE_CHECKING:
    from .log import SimulationResult


class _Stops:
    """The failure paths of a run (a mixin of :class:`~smcvel_pin.sim.loop._Run`)."""

    acc: MetricAccumulator
    settings: SimulationSettings
    plant: Plant
    controller: Controller
    n: int

    if TYPE_CHECKING:  # provided by _Run

        def result(self, completed: bool) -> SimulationResult: ...

        def drop_rows(self, cutoff: float) -> None: ...

    def fail(
        self,
        k0: int,
        tab: np.ndarray,
        vs: np.ndarray,
        Vs: np.ndarray,
        cs: np.ndarray,
        us: np.ndarray,
        ctrl_idx: np.ndarray,
        bad: tuple[int, int, int, str, float],
    ) -> None:
        """Keep what was good in the chunk and raise SimulationDivergedError."""
        m, instant = bad[:2]  # m: steps of this chunk that were fine
        h = self.settings.step
        self.keep(m, tab, vs, Vs, cs, us, ctrl_idx)
        t_bad = (k0 + instant) * h
        self.drop_rows(t_bad - 0.5 * h)
        result = self.result(completed=False)
        raise diverged(self.plant, self.settings, bad, k0, t_bad, result)

    def keep(
        self,
        m: int,
        tab: np.ndarray,
        vs: np.ndarray,
        Vs: np.ndarray,
        cs: np.ndarray,
        us: np.ndarray,
        ctrl_idx: np.ndarray,
    ) -> None:
        """Fold the first m steps of the chunk into the metrics."""
        self.acc.add_errors(tab[1 : m + 1, 0] - vs[:m])
        self.acc.add_commands(us[: int(np.searchsorted(ctrl_idx, m, side="left"))])
        self.acc.add_steps(Vs[:m], cs[:m])

    def stop(
        self,
        kind: type[SimulationStoppedError],
        k: int,
        what: str,
        cause: BaseException | None,
        before_start: bool = False,
    ) -> NoReturn:
        """Raise ``kind`` at step k with what was recorded (the log rows before step k)."""
        h = self.settings.step
        t = k * h
        self.drop_rows(t - 0.5 * h)
        result = None if before_start else self.result(completed=False)
        kept = "" if result is None else f"; {_rows(len(result.log))} kept up to there"
        raise kind(
            f"{what} (at t = {t:.6g} s, step {k}){kept}", time=t, step=k, result=result
        ) from cause

    def plant_crash(self, exc: Exception, u: Any) -> _Crash:
        """What an exception from the plant's step means: a command that is not numbers
        is the controller's fault; anything else the plant's."""
        try:
            [float(x) for x in u]
        except (TypeError, ValueError):
            name = type(self.controller).__name__
            return _Crash(ControllerFailedError, _bad_command(name, u, self.n))
        crash = _Crash(
            SimulationStoppedError, f"the plant's step raised {type(exc).__name__}: {exc}"
        )
        crash.__cause__ = exc
        return crash

    def crash(
        self,
        k0: int,
        k: int,
        tab: np.ndarray,
        rec_v: list[float],
        rec_vi: list[float],
        rec_u: list[float],
        ctrl_idx: np.ndarray,
        crash: _Crash,
    ) -> NoReturn:
        """Keep the chunk's steps before step k, then raise the crash's error at step k."""
        n, m = self.n, k - k0
        vs = _floats(rec_v[: m * n]).reshape(m, n)
        vi = _floats(rec_vi[: 3 * m * n]).reshape(m, 3, n)
        count = int(np.searchsorted(ctrl_idx, m, side="left"))
        us = np.array(rec_u[: count * n], dtype=np.float64).reshape(-1, n)
        self.keep(m, tab, vs, vi[:, 0], vi[:, 1], us, ctrl_idx)
        self.stop(crash.kind, k, crash.message, crash.__cause__)


__all__: list[str] = []
