"""How a closed-loop run is stepped: integration step, trip time, control period,
integrator, log rate, seed and the divergence limits.

The limits (speed, position, current, voltage) only catch a run that has blown up: their
defaults are far above what a sane run reaches. The paper's experiment peaks at 5.2e4 V and
8.9e3 A (the compensated run, torque drive, default motor), 5 rad/s and 2.9 rad; the
defaults are 1e4 rad/s, 1e6 rad, 1e6 A and 1e7 V, two orders of magnitude above.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .. import _validation as val
from .plant import INTEGRATORS

#: How the motors' currents start (see :class:`SimulationSettings`).
INITIAL_CURRENTS = ("zero", "holding")


def _multiple(value: float, step: float, name: str) -> int:
    """value / step as an integer, or a clear error."""
    ratio = value / step
    k = round(ratio)
    if k < 1 or abs(ratio - k) > 1e-6 * max(1.0, ratio):
        raise val.InvalidInputError(
            f"{name} = {value:g} s is not allowed: it must be a whole multiple of the "
            f"step h = {step:g} s"
        )
    return int(k)


@val.known_keywords
@dataclass(frozen=True)
class SimulationSettings:
    """How to run the closed loop.

    Attributes:
        step: integration step h in [s] (> 0).
        duration: trip time T in [s], a multiple of h.
        controller_period: control period Tc in [s], a multiple of h; None means h.
        integrator: "euler" (semi-implicit) or "rk4".
        log_rate: rows per second in the log [Hz]; 1/log_rate must be a multiple of h.
        max_speed: a joint speed beyond this [rad/s] counts as divergence.
        max_position: a joint position beyond ± this [rad] counts as divergence (1e6 rad:
            float64 still resolves 1e-10 rad there, and the speed limit takes 100 s to get
            there).
        max_current: an armature current beyond ± this [A] counts as divergence.
        max_voltage: an armature voltage beyond ± this [V] counts as divergence.
        seed: seed of the run's random numbers (the sensors' noise), an integer >= 0.
        initial_current: the motors' currents at t = 0: "zero" (the arm at rest with no
            current, released at t = 0: it sags under gravity until the current builds up,
            L/R ≈ 0.8 ms with the default motor; the paper's experiment as reproduced) or
            "holding" (the currents that hold the true arm still at its start state,
            :meth:`~smcvel_pin.sim.Plant.holding_current`, as when a trip starts from a
            servoed standstill). No effect with the ideal drive, which has no current.
    """

    step: float = 1e-5
    duration: float = 4.0
    controller_period: float | None = None
    integrator: str = "euler"
    log_rate: float = 1000.0
    max_speed: float = 1e4
    seed: int = 0
    max_position: float = 1e6
    max_current: float = 1e6
    max_voltage: float = 1e7
    initial_current: str = "zero"

    def __post_init__(self) -> None:
        h = val.scalar(self.step, "step", minimum=0.0, strict=True, unit="s")
        object.__setattr__(self, "step", h)
        T = val.scalar(self.duration, "duration", minimum=0.0, strict=True, unit="s")
        object.__setattr__(self, "duration", T)
        _multiple(T, h, "duration")
        if self.controller_period is not None:
            tc = val.scalar(self.controller_period, "controller_period", minimum=0.0, strict=True)
            object.__setattr__(self, "controller_period", tc)
            _multiple(tc, h, "controller_period")
        val.choice(self.integrator, "integrator", INTEGRATORS)
        rate = val.scalar(self.log_rate, "log_rate", minimum=0.0, strict=True, unit="Hz")
        object.__setattr__(self, "log_rate", rate)
        if 1.0 / rate < h * (1 - 1e-9):
            raise val.InvalidInputError(
                f"log_rate = {rate:g} Hz is not allowed: at most 1/h = {1.0 / h:g} Hz"
            )
        try:
            _multiple(1.0 / rate, h, "the log period 1/log_rate")
        except val.InvalidInputError as exc:
            k = max(1, round(1.0 / (rate * h)))
            raise val.InvalidInputError(
                f"{exc} (log_rate = {rate:g} Hz{', the default' if rate == 1000.0 else ''}; "
                f"log_rate = {1.0 / (k * h):.10g} Hz would fit)"
            ) from None
        for name, unit in (
            ("max_speed", "rad/s"),
            ("max_position", "rad"),
            ("max_current", "A"),
            ("max_voltage", "V"),
        ):
            limit = val.scalar(getattr(self, name), name, minimum=0.0, strict=True, unit=unit)
            object.__setattr__(self, name, limit)
        seed = self.seed
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise val.InvalidInputError(
                f"seed = {seed!r} is not allowed: it must be an integer >= 0"
            )
        object.__setattr__(self, "seed", int(seed))
        val.choice(self.initial_current, "initial_current", INITIAL_CURRENTS)

    @property
    def n_steps(self) -> int:
        """Integration steps in the trip, K = T / h."""
        return _multiple(self.duration, self.step, "duration")

    @property
    def control_every(self) -> int:
        """N = Tc / h."""
        if self.controller_period is None:
            return 1
        return _multiple(self.controller_period, self.step, "controller_period")

    @property
    def log_every(self) -> int:
        """D = (1 / log_rate) / h."""
        return _multiple(1.0 / self.log_rate, self.step, "the log period 1/log_rate")

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["controller_period"] = self.control_every * self.step
        return d


__all__ = ["INITIAL_CURRENTS", "SimulationSettings"]
