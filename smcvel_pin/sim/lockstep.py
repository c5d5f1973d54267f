"""Many runs in Python at once: :func:`simulate_lockstep`.

A study runs thousands of trips that differ only in their plant (and noise). In the
Python loop of :func:`~smcvel_pin.sim.loop.simulate` a step of one run costs about 10 µs,
most of it the interpreter, not Pinocchio. Stepping N runs together on (N, n) arrays
pays the interpreter once per step for all of them: what is left per run is one ABA call
for its own true plant and its share of one ``rneaInParallel`` call on the nominal model,
about 2.9 µs a run-step at N = 64 on the paper's arm (``make bench``), 0.27x the Python
loop's step.

Each run still gets exactly what :func:`simulate` would give it, bit for bit: its log
rows, its metrics (folded per chunk by the same code, so use the same ``chunk``), its
divergence with the time, step and partial result; only ``wall_time`` is the run's share
of the group's time. The plant, the drive, the motors and the sensors are written here
on arrays, in the same order of operations as :class:`~smcvel_pin.sim.plant.Plant` and
:class:`~smcvel_pin.sim.sensing.Sensor`; the laws in :mod:`smcvel_pin.control.lockstep`.
``tests/sim/test_lockstep.py`` compares every run with :func:`simulate`.

What it steps together: the built-in inverse-dynamics and sliding-mode controllers
(exactly those classes), on :class:`Plant` s with the Euler integrator, any drive,
motor, friction and sensors. Any other run (another controller, RK4) runs by itself
through :func:`simulate`'s Python loop; so does every run of a group whose reference
fails (a user's reference is called once per chunk for the whole group).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from .. import _validation as val
from ..control.base import Controller
from ..control.lockstep import LOCKSTEP_LAWS, lockstep_key
from ..exceptions import DimensionError, InvalidInputError, SimulationStoppedError
from .checks import check_inputs, check_log_fits
from .lockstep_group import _FALLBACK, Outcome, _Group, _Member
from .loop import simulate
from .plant import Plant
from .references import Reference
from .sensing import Sensing
from .settings import SimulationSettings


@val.known_keywords
def simulate_lockstep(
    plants: Sequence[Plant],
    controllers: Sequence[Controller],
    reference: Reference,
    settings: SimulationSettings | None = None,
    *,
    q0: Any = None,
    v0: Any = None,
    sensing: Sensing | Sequence[Sensing] | None = None,
    seeds: Sequence[int] | None = None,
    chunk: int = 4096,
) -> list[Outcome]:
    """Run ``simulate(plants[r], controllers[r], reference, settings, ...)`` for every r,
    the runs that can be stepped together on arrays (see the module docstring).

    Args:
        plants, controllers: one per run, in lists. An object may be in several runs: each
            run starts from its reset (the same outcomes), and it ends in its last run's
            state.
        reference, settings, q0, v0, chunk: as :func:`simulate`, shared by the runs.
        sensing: one :class:`Sensing` for all, or one per run.
        seeds: one seed per run (replaces ``settings.seed``: the sensors' noise).

    Returns:
        One entry per run, in order: its :class:`SimulationResult`, or the
        :class:`~smcvel_pin.exceptions.SimulationStoppedError` it stopped with (a
        divergence, say; ``.result`` holds what it recorded up to there).

    Raises:
        InvalidInputError, DimensionError: lists of different lengths, or a run's input
            that :func:`simulate` would refuse (before any step).
    """
    plants = _listed(plants, "plants", Plant)
    controllers = _listed(controllers, "controllers", Controller)
    count = len(plants)
    if count == 0:
        raise InvalidInputError("no runs: give at least one plant and one controller")
    if len(controllers) != count:
        raise DimensionError(
            f"give one controller per plant: {count} plant(s), {len(controllers)} controller(s)"
        )
    settings = settings if settings is not None else SimulationSettings()
    runs_settings = _per_run_settings(settings, seeds, count)
    sensings = _per_run_sensing(sensing, count)
    outcomes: list[Outcome | None] = [None] * count
    groups: dict[tuple[Any, ...], list[tuple[int, _Member]]] = {}
    alone: list[int] = []
    for r in range(count):  # every run's input checked before any step
        args = (plants[r], controllers[r], reference, runs_settings[r], sensings[r], chunk, q0, v0)
        key = _group_key(plants[r], controllers[r], sensings[r], runs_settings[r])
        if key is None:  # started by simulate, later: here only checked
            check_inputs(*args)
            check_log_fits(runs_settings[r], plants[r].n)
            alone.append(r)
            continue
        try:
            groups.setdefault(key, []).append((r, _Member.started(*args)))
        except SimulationStoppedError as exc:  # its reset() raised, its reference at t = 0
            outcomes[r] = exc.with_traceback(None)
    for pairs in groups.values():
        rows = [r for r, _ in pairs]
        for r, outcome in zip(rows, _Group([m for _, m in pairs]).run(), strict=True):
            outcomes[r] = outcome
    for r in alone + [r for r, x in enumerate(outcomes) if x is _FALLBACK]:
        outcomes[r] = _alone(
            plants[r], controllers[r], reference, runs_settings[r], sensings[r], chunk, q0, v0
        )
    return outcomes  # type: ignore[return-value]


def lockstep_supported(plant: Plant, controller: Controller, settings: SimulationSettings) -> bool:
    """True when :func:`simulate_lockstep` steps this run with others (not by itself)."""
    return lockstep_reason(plant, controller, settings) is None


def lockstep_reason(
    plant: Plant, controller: Controller, settings: SimulationSettings
) -> str | None:
    """Why :func:`simulate_lockstep` would run this run by itself (None: it steps it with
    others)."""
    if lockstep_key(controller) is None:
        names = ", ".join(c.__name__ for c in LOCKSTEP_LAWS)
        return f"{type(controller).__name__} has no lockstep form (those that have: {names})"
    if type(plant) is not Plant:
        return f"the plant is a {type(plant).__name__}, not a Plant"
    if settings.integrator != "euler":
        return f'the lockstep loop integrates with "euler" only, not {settings.integrator!r}'
    if plant.friction == "karnopp" and any(fs > 0.0 for fs in plant.static):
        return (
            "the lockstep loop has no stick-slip friction (Karnopp's law with f_s > 0; "
            'friction="coulomb" has none)'
        )
    if plant.drive.current_limit is not None:
        return "the lockstep loop has no current limit"
    return None


def _listed(items: Any, name: str, kind: type) -> list[Any]:
    """``items`` as a list of ``kind``, or the typed error (a bare object, say)."""
    if isinstance(items, kind) or not isinstance(items, Sequence):
        raise InvalidInputError(
            f"{name} must be a list of {kind.__name__} objects, one per run, got {items!r}"
        )
    out = list(items)
    for k, x in enumerate(out):
        if not isinstance(x, kind):
            raise InvalidInputError(f"{name}[{k}] must be a {kind.__name__}, got {x!r}")
    return out


def _per_run_settings(
    settings: SimulationSettings, seeds: Sequence[int] | None, count: int
) -> list[SimulationSettings]:
    if not isinstance(settings, SimulationSettings):
        shared = " shared by every run (seeds= gives each run its own seed)"
        kind = type(settings).__name__
        raise InvalidInputError(f"settings must be one SimulationSettings{shared}, got a {kind}")
    if seeds is None:
        return [settings] * count
    seeds = list(seeds)
    if len(seeds) != count:
        raise DimensionError(f"give one seed per run: {len(seeds)} seed(s) for {count} run(s)")
    return [replace(settings, seed=s) for s in seeds]


def _per_run_sensing(sensing: Sensing | Sequence[Sensing] | None, count: int) -> list[Sensing]:
    if sensing is None or isinstance(sensing, Sensing):
        return [sensing if sensing is not None else Sensing()] * count
    out = list(sensing)
    if len(out) != count or not all(isinstance(s, Sensing) for s in out):
        raise InvalidInputError(
            f"sensing must be one Sensing or one per run ({count}), got {len(out)} item(s)"
        )
    return out


def _group_key(
    plant: Plant, controller: Controller, sensing: Sensing, settings: SimulationSettings
) -> tuple[Any, ...] | None:
    """What runs stepped together share (None: this run runs by itself)."""
    if lockstep_reason(plant, controller, settings) is not None:
        return None
    return (
        lockstep_key(controller),
        plant.n,
        plant.motor is None,
        plant.drive.voltage_limit is None,
        sensing.ideal,
        sensing.encoder_resolution is None,
        sensing.velocity,
        sensing.delay,
        sensing.noisy,
        replace(settings, seed=0),
    )


def _alone(*args: Any) -> Outcome:
    try:
        return simulate(*args[:4], sensing=args[4], chunk=args[5], q0=args[6], v0=args[7],
                        backend="python")  # fmt: skip
    except SimulationStoppedError as exc:
        return exc.with_traceback(None)


__all__ = ["lockstep_reason", "lockstep_supported", "simulate_lockstep"]
