"""Settings of one benchmark run (:class:`BenchConfig`) and the harness' user error.

Every count and duration is checked when the config is made; a bad one raises
:class:`BenchError` with a message that names the setting, its value and what is
allowed (the command line turns it into one line and exit status 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

#: Robots benchmarked by default: the paper's arm, and two arms of example-robot-data.
DEFAULT_ROBOTS = ("dd3dof", "ur5", "panda")
#: Timed calls per scenario below which a run is a smoke test, not a measurement.
MEASUREMENT_CALLS = 100_000
#: Perturbation of the true plant (the paper's: 50 % inertia variation, 3 kg payload).
PLANT_INERTIA_SCALE = 1.5
PLANT_PAYLOAD = 3.0  # [kg]


class BenchError(Exception):
    """A user error of the harness (bad setting, unknown name, unreadable report)."""


@dataclass(frozen=True)
class BenchConfig:
    """Settings of one run.

    Attributes:
        robots: robot names ("dd3dof"/"paper" or an example-robot-data arm).
        scenarios: scenario names (empty: the default ones); the floors are always added.
        exclude: scenario names left out.
        calls: timed calls per "call" scenario, at least; also the steps per trip set.
        batch: calls per timed batch.
        block: timed batches per scenario per round.
        warmup: untimed calls per scenario before the rounds.
        step: integration step h [s].
        trip_duration: simulated time of one closed-loop trip [s].
        trip_repeats: closed-loop trips per robot; None: enough for ``calls`` steps (>= 10).
        paper_trip_duration: simulated time of the paper trip [s] (the paper's 4 s).
        paper_trip_repeats: timed runs of the paper trip.
        seed: seed of the random states.
        quick: the run is a smoke test (set by :meth:`quick_config`).
    """

    robots: tuple[str, ...] = DEFAULT_ROBOTS
    scenarios: tuple[str, ...] = ()
    exclude: tuple[str, ...] = ()
    calls: int = MEASUREMENT_CALLS
    batch: int = 16
    block: int = 25
    warmup: int = 2000
    step: float = 1e-5
    trip_duration: float = 0.2
    trip_repeats: int | None = None
    paper_trip_duration: float = 4.0
    paper_trip_repeats: int = 3
    seed: int = 20240501
    quick: bool = False

    def __post_init__(self) -> None:
        for name in ("calls", "batch", "block", "paper_trip_repeats"):
            _count(name, getattr(self, name), 1)
        _count("warmup", self.warmup, 0)
        if self.trip_repeats is not None:
            _count("trip_repeats", self.trip_repeats, 1)
        _count("seed", self.seed, 0)
        for name, unit in (("step", "s"), ("trip_duration", "s"), ("paper_trip_duration", "s")):
            _positive(name, getattr(self, name), unit)
        for name in ("trip_duration", "paper_trip_duration"):
            steps = getattr(self, name) / self.step
            if round(steps) < 1 or abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
                raise BenchError(
                    f"{name} = {getattr(self, name)!r} s is not allowed: it must be a "
                    f"whole number (>= 1) of steps h = {self.step:g} s"
                )
        if not self.robots:
            raise BenchError("robots is empty: name at least one robot")

    @classmethod
    def quick_config(cls, **changes: Any) -> BenchConfig:
        """The --quick configuration (a smoke test of seconds), with ``changes`` applied."""
        return replace(cls(**QUICK), **changes)

    @property
    def smoke(self) -> bool:
        """True when this run is a smoke test: its figures are no measurement."""
        return self.quick or self.calls < MEASUREMENT_CALLS

    @property
    def rounds(self) -> int:
        """Rounds of the interleaved measurement: enough for ``calls`` timed calls."""
        return max(1, math.ceil(self.calls / (self.batch * self.block)))

    @property
    def trip_steps(self) -> int:
        """Integration steps of one closed-loop trip."""
        return round(self.trip_duration / self.step)

    @property
    def repeats(self) -> int:
        """Closed-loop trips per robot."""
        if self.trip_repeats is not None:
            return self.trip_repeats
        return max(10, math.ceil(self.calls / self.trip_steps))

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly settings, with the derived counts."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d.update(robots=list(self.robots), scenarios=list(self.scenarios))
        d.update(exclude=list(self.exclude), rounds=self.rounds, trip_repeats=self.repeats)
        return d


#: --quick: the paper arm, a few hundred calls, two 2 ms trips, no paper trip (seconds).
QUICK: dict[str, Any] = {
    "robots": ("dd3dof",),
    "calls": 96,
    "batch": 4,
    "block": 3,
    "warmup": 20,
    "trip_duration": 0.002,
    "trip_repeats": 2,
    "exclude": ("paper_trip", "paper_trip_native"),
    "quick": True,
}


def _count(name: str, value: Any, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise BenchError(f"{name} = {value!r} is not allowed: it must be an integer >= {minimum}")


def _positive(name: str, value: Any, unit: str) -> None:
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if not ok or not math.isfinite(value) or value <= 0:
        raise BenchError(f"{name} = {value!r} is not allowed: it must be a number > 0 [{unit}]")


__all__ = [
    "DEFAULT_ROBOTS",
    "MEASUREMENT_CALLS",
    "PLANT_INERTIA_SCALE",
    "PLANT_PAYLOAD",
    "QUICK",
    "BenchConfig",
    "BenchError",
]
