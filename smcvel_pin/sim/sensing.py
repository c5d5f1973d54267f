"""What the controller measures: the plant's state through encoders, noise and delay.

The paper's controller is fed the exact joint positions and velocities. Real ones are not
(the paper itself names numerical differentiation and the discrete implementation):

- **encoder quantization**: the position is read to a resolution r [rad], q_m = r·round(q/r);
- **velocity**: from a tachometer (the state, plus its noise) or, with
  ``velocity="difference"``, by differencing the measured positions over the control
  period, q̇_m(k) = (q_m(k) − q_m(k−1)) / Tc;
- **white noise**: Gaussian, standard deviations σ_q [rad] on q and σ_v [rad/s] on q̇
  (the noise on q enters before the quantization);
- **delay**: the controller acts on what was measured d whole control periods earlier
  (before the first d periods, on the first measurement).

The noise is drawn from ``numpy.random.default_rng(seed)`` (``SimulationSettings.seed``),
(σ_q, σ_v)·N(0, 1) per control step and joint, in that order; a run is reproducible, and
the native loop is given the same samples.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .. import _validation as val

#: Where the measured velocity comes from.
VELOCITY_SOURCES = ("measured", "difference")


@val.known_keywords
@dataclass(frozen=True)
class Sensing:
    """The sensors between the plant and the controller; the defaults measure exactly.

    Attributes:
        encoder_resolution: position quantum r [rad] (2π / counts per turn), None: exact.
        velocity: "measured" (the state plus noise) or "difference" (of measured positions).
        position_noise: σ_q of white noise on q [rad], >= 0.
        velocity_noise: σ_v of white noise on the measured q̇ [rad/s], >= 0.
        delay: whole control periods between measuring and acting, >= 0.
    """

    encoder_resolution: float | None = None
    velocity: str = "measured"
    position_noise: float = 0.0
    velocity_noise: float = 0.0
    delay: int = 0

    def __post_init__(self) -> None:
        if self.encoder_resolution is not None:
            r = val.scalar(
                self.encoder_resolution, "encoder_resolution", minimum=0.0, strict=True, unit="rad"
            )
            object.__setattr__(self, "encoder_resolution", r)
        val.choice(self.velocity, "velocity source", VELOCITY_SOURCES)
        for name in ("position_noise", "velocity_noise"):
            object.__setattr__(self, name, val.scalar(getattr(self, name), name, minimum=0.0))
        d = self.delay
        if isinstance(d, bool) or not isinstance(d, int | np.integer) or d < 0:
            raise val.InvalidInputError(
                f"delay = {d!r} is not allowed: it must be a whole number of control periods >= 0"
            )
        object.__setattr__(self, "delay", int(d))

    @property
    def ideal(self) -> bool:
        """True when the controller sees the plant's state exactly."""
        return self == Sensing()

    @property
    def noisy(self) -> bool:
        return self.position_noise > 0.0 or self.velocity_noise > 0.0

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class SensorSpec:
    """What the sensors of a run are, at its control period (mirrored by ``cpp/sensor.hpp``)."""

    resolution: float | None  # encoder resolution r [rad]; None: not quantized
    difference: bool  # q̇ differenced from the positions (else measured)
    period: float  # the control period Tc [s], for the differenced velocity
    delay: int  # whole control periods between measuring and acting

    @classmethod
    def of(cls, sensing: Sensing, period: float) -> SensorSpec:
        return cls(
            sensing.encoder_resolution, sensing.velocity == "difference", period, sensing.delay
        )


class Sensor:
    """One run's sensors: turns the plant's state into the controller's measurements.

    Args:
        sensing: what to model.
        q0: the initial position [rad] (the first measurement, also what the delay holds).
        period: the control period Tc [s] (for the differenced velocity).
    """

    def __init__(self, sensing: Sensing, q0: list[float], v0: list[float], period: float) -> None:
        self.sensing, self.period = sensing, period
        self.n = len(q0)
        self.q_prev = self._quantize(list(q0))
        first = (self.q_prev, [0.0] * self.n if sensing.velocity == "difference" else list(v0))
        self.queue: deque[tuple[list[float], list[float]]] = deque([first] * sensing.delay)
        self.qa, self.va = np.zeros(self.n), np.zeros(self.n)

    def _quantize(self, q: list[float]) -> list[float]:
        r = self.sensing.encoder_resolution
        if r is None:
            return list(q)
        try:
            return [r * round(x / r) for x in q]
        except (ValueError, OverflowError):  # a NaN or infinite state: passed on, so that
            return [r * round(x / r) if math.isfinite(x) else x for x in q]  # the loop reports it

    def measure(
        self, q: list[float], v: list[float], noise: list[float] | None
    ) -> tuple[list[float], list[float], np.ndarray, np.ndarray]:
        """(q_m, q̇_m) as lists and arrays, from the state and this step's noise samples
        [σ_q·N (n values), σ_v·N (n)] (None: no noise)."""
        n = self.n
        if noise is not None:
            q = [x + w for x, w in zip(q, noise[:n])]
        qm = self._quantize(q)
        if self.sensing.velocity == "difference":
            vm = [(x - y) / self.period for x, y in zip(qm, self.q_prev)]
        else:
            vm = list(v) if noise is None else [x + w for x, w in zip(v, noise[n:])]
        self.q_prev = qm
        if self.queue:
            self.queue.append((qm, vm))
            qm, vm = self.queue.popleft()
        self.qa[:], self.va[:] = qm, vm
        return qm, vm, self.qa, self.va


def noise_samples(sensing: Sensing, rng: np.random.Generator, steps: int, n: int) -> np.ndarray:
    """The noise of ``steps`` control steps, (steps, 2n): σ_q·N for q, then σ_v·N for q̇."""
    z = rng.standard_normal((steps, 2, n))
    z[:, 0] *= sensing.position_noise
    z[:, 1] *= sensing.velocity_noise
    return z.reshape(steps, 2 * n)


__all__ = ["VELOCITY_SOURCES", "Sensing", "Sensor", "SensorSpec", "noise_samples"]
