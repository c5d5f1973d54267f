"""The scenario registry: name -> function, each measuring one thing of the library.

A scenario ``fn(bench)`` gets the :class:`Bench` (config and robots) and returns either
probes (:class:`Probe`: ``sample()`` times one call or one trip and returns seconds per
call or per step), which the harness measures in interleaved rounds, or a dict of figures
it measured itself (``once``: the paper trip, memory, the interleaving check, the Monte
Carlo). A scenario that cannot run here raises :class:`Unavailable` with the reason.

The true plant everywhere is the paper's perturbation of the nominal model (inertia × 1.5,
3 kg payload); the law the SMC of eq. 30 with the paper's gains; the paper arm follows the
paper's reference (Sec. VIII-A), the other arms ``SinusoidReference.for_robot``.
"""

from __future__ import annotations

import inspect
import json
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import repeat
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

import smcvel_pin
from smcvel_pin import (
    PaperExperiment,
    PaperReference,
    Plant,
    Reference,
    RobotModel,
    SimulationSettings,
    SinusoidReference,
    SlidingModeCompensatedController,
    load_robot,
    simulate,
)

INERTIA_SCALE, PAYLOAD = 1.5, 3.0  # the paper's plant: inertia x 1.5, 3 kg payload [kg]
BATCH_RUNS, BATCH_THREADS = 64, 2  # issue 23's batch: 64 runs on 2 threads


class Unavailable(Exception):
    """A scenario that cannot run here (the message says why, e.g. "not in this build")."""


@dataclass(frozen=True)
class Config:
    """Settings of one run (times in [s]).

    Attributes:
        robots: robots of the per-step scenarios (the paper arm first).
        rounds: interleaved rounds; every probe gives one value a round.
        trip: simulated time of one timed trip of a closed loop [s].
        calls: pinocchio calls per timed rnea/aba value.
        step: integration step h [s].
        paper_duration, paper_repeats, paper_loops: the paper trip (4 s), timed runs, loops.
        check_repeats: repeats of the interleaving check.
        study, limit, executor: the Monte Carlo (a study file or name, runs, executor).
    """

    robots: tuple[str, ...] = ("dd3dof", "ur5", "panda")
    rounds: int = 15
    trip: float = 0.2
    calls: int = 2000
    step: float = 1e-5
    paper_duration: float = 4.0
    paper_repeats: int = 3
    paper_loops: tuple[str, ...] = ("native", "python")
    check_repeats: int = 6
    study: Any = str(Path(__file__).resolve().parent.parent / "studies" / "montecarlo_1000.toml")
    limit: int | None = None
    executor: str = "dask"

    @property
    def trip_steps(self) -> int:
        return max(1, round(self.trip / self.step))


#: ``--quick``: the paper arm (and the largest arm's two native probes), short trips, the
#: native paper trip once; under a minute.
QUICK = Config(robots=("dd3dof",), rounds=7, trip=0.05, paper_repeats=1, paper_loops=("native",))


@dataclass
class Setup:
    """A robot under test: nominal and true model, reference, start q0 [rad], and a state
    (q [rad], v [rad/s], a [rad/s²]) on the reference at t = 0.5 s for the single calls."""

    name: str
    nominal: RobotModel
    true: RobotModel
    reference: Reference
    q0: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray


def setup(name: str) -> Setup:
    nominal = load_robot(name)
    reference: Reference
    if nominal.nv == 3 and name in ("dd3dof", "paper"):
        name, reference, q0 = "dd3dof", PaperReference(), np.zeros(3)
    else:
        reference, q0 = SinusoidReference.for_robot(nominal)
    true = nominal.perturbed(inertia_scale=INERTIA_SCALE, payload=PAYLOAD)
    s = reference.sample(0.5)
    q = q0 + np.asarray(s.integral)
    return Setup(name, nominal, true, reference, q0, q, np.array(s.velocity), np.array(s.acceleration))


def largest_arm() -> str:
    """The example-robot-data arm with the most joints that loads (ties: first by name)."""
    best: tuple[int, str] | None = None
    for name in smcvel_pin.example_robot_names():
        try:
            nv = load_robot(name).nv
        except smcvel_pin.SmcvelError:
            continue
        if best is None or nv > best[0]:
            best = (nv, name)
    if best is None:
        raise Unavailable("no example-robot-data arm loads here")
    return best[1]


@dataclass
class Bench:
    """What a scenario gets: the config and the robots (loaded once, on first use)."""

    config: Config
    log: Callable[[str], None] = print
    largest: str | None = None  # the largest arm's name, once the ``largest`` scenario ran
    _setups: dict[str, Setup] = field(default_factory=dict)

    def robot(self, name: str) -> Setup:
        if name not in self._setups:
            self._setups[name] = setup(name)
        return self._setups[name]

    @property
    def settings(self) -> SimulationSettings:
        return SimulationSettings(duration=self.config.trip_steps * self.config.step, step=self.config.step)


@dataclass
class Probe:
    """One interleaved measurement: ``sample()`` -> seconds per call (or per step, or per
    run-step); ``robot`` and ``what`` name it ("dd3dof", "native")."""

    robot: str
    what: str
    sample: Callable[[], float]

    @property
    def name(self) -> str:
        return f"{self.robot}/{self.what}"


@dataclass(frozen=True)
class Scenario:
    name: str
    fn: Callable[[Bench], Any]
    doc: str
    once: bool  # measures itself (after the rounds) instead of returning probes
    default: bool  # run by ``make bench``
    quick: bool  # run by ``--quick``


SCENARIOS: dict[str, Scenario] = {}


def scenario(
    once: bool = False, default: bool = True, quick: bool = True
) -> Callable[[Callable[[Bench], Any]], Any]:
    """Register ``fn`` under its name (a decorator); its docstring's first line is its doc."""

    def register(fn: Callable[[Bench], Any]) -> Callable[[Bench], Any]:
        doc = (fn.__doc__ or "").strip().split("\n")[0]
        SCENARIOS[fn.__name__] = Scenario(fn.__name__, fn, doc, once, default, default and quick)
        return fn

    return register


def loop_option(name: str) -> dict[str, str]:
    """The keyword of ``simulate`` that picks the loop ("loop", formerly "backend")."""
    key = "loop" if "loop" in inspect.signature(simulate).parameters else "backend"
    return {key: name}


def native() -> Any:
    from smcvel_pin.sim import native as nat

    if not nat.available():
        raise Unavailable(f"the native loop is off: {nat.unavailable_reason()}")
    return nat


def timed_trip(run: Callable[[], Any], steps: int) -> Callable[[], float]:
    def sample() -> float:
        t0 = time.perf_counter()
        run()
        return (time.perf_counter() - t0) / steps

    return sample


def loop_trip(b: Bench, rs: Setup, loop: str, controller: Any = None) -> Callable[[], float]:
    """One trip of ``simulate`` on ``loop``: seconds per step (set-up, log, metrics in)."""
    ctrl = controller or SlidingModeCompensatedController(rs.nominal)
    plant, settings, kw = Plant(rs.true), b.settings, loop_option(loop)
    return timed_trip(lambda: simulate(plant, ctrl, rs.reference, settings, q0=rs.q0, **kw), settings.n_steps)


def floor_trip(b: Bench, rs: Setup) -> Callable[[], float]:
    """The C++ floor: per step rnea (nominal) + aba (true) + semi-implicit Euler, nothing else."""
    nat = native()
    nominal, true = nat.native_model(rs.nominal.model), nat.native_model(rs.true.model)
    K, v0, h = b.config.trip_steps, np.zeros(rs.nominal.nv), b.config.step
    loop = nat._native.floor_loop
    return timed_trip(lambda: loop(nominal, true, h, K, rs.q0, v0, rs.a), K)


# ====================================================================== interleaved probes
@scenario()
def pinocchio(b: Bench) -> list[Probe]:
    """pinocchio.rnea and pinocchio.aba from Python, per call."""
    out = []
    for name in b.config.robots:
        rs = b.robot(name)
        model, n = rs.nominal.model, b.config.calls
        data = model.createData()
        tau = np.array(rs.nominal.gravity(rs.q))
        for what, fn, last in (("rnea", pin.rnea, rs.a), ("aba", pin.aba, tau)):

            def sample(fn: Any = fn, args: tuple[Any, ...] = (model, data, rs.q, rs.v, last)) -> float:
                t0 = time.perf_counter()
                for _ in repeat(None, n):
                    fn(*args)
                return (time.perf_counter() - t0) / n

            out.append(Probe(rs.name, what, sample))
    return out


@scenario()
def floor(b: Bench) -> list[Probe]:
    """The C++ floor (smcvel_pin._native.floor_loop), per step, on trips."""
    return [Probe(b.robot(n).name, "cxx_floor", floor_trip(b, b.robot(n))) for n in b.config.robots]


@scenario()
def loops(b: Bench) -> list[Probe]:
    """The closed-loop step of simulate() per loop (python, native, hybrid), on trips."""
    out = []
    for name in b.config.robots:
        rs = b.robot(name)
        out.append(Probe(rs.name, "python", loop_trip(b, rs, "python")))
        try:
            native()
        except Unavailable as exc:
            b.log(f"loops on {rs.name}: native and hybrid skipped: {exc}")
            continue
        out += [Probe(rs.name, w, loop_trip(b, rs, w)) for w in ("native", "hybrid")]
    return out


@scenario()
def largest(b: Bench) -> list[Probe]:
    """The C++ floor and the native step on the largest example-robot-data arm."""
    rs = b.robot(largest_arm())
    b.largest = rs.name  # the harness keeps one probe of a name (floor and loops may have it)
    return [Probe(rs.name, "cxx_floor", floor_trip(b, rs)), Probe(rs.name, "native", loop_trip(b, rs, "native"))]


@scenario()
def batch(b: Bench) -> list[Probe]:
    """simulate_batch of 64 SMC runs on 2 threads on the paper arm, per run-step."""
    if not hasattr(smcvel_pin, "simulate_batch"):
        raise Unavailable("batch: not in this build")
    rs, s = b.robot("dd3dof"), b.settings
    plants = [Plant(rs.nominal.perturbed(INERTIA_SCALE * (1 + 1e-3 * r), payload=PAYLOAD)) for r in range(BATCH_RUNS)]
    ctrls = [SlidingModeCompensatedController(rs.nominal) for _ in plants]

    def run() -> Any:  # the lead adapts this call to the batch API when it lands
        return smcvel_pin.simulate_batch(plants, ctrls, rs.reference, s, q0=rs.q0, threads=BATCH_THREADS)

    return [Probe(rs.name, "batch", timed_trip(run, BATCH_RUNS * s.n_steps))]


@scenario()
def user_law(b: Bench) -> list[Probe]:
    """A user's compiled PD + gravity law on the native loop, beside the built-in ID law."""
    make = getattr(smcvel_pin, "compiled_pd_gravity", None)  # the lead wires issue 27's law here
    if make is None:
        raise Unavailable("user law: not in this build")
    rs = b.robot("dd3dof")
    ident = smcvel_pin.InverseDynamicsVelocityController(rs.nominal)
    return [
        Probe(rs.name, "user_law", loop_trip(b, rs, "native", make(rs.nominal))),
        Probe(rs.name, "native_id", loop_trip(b, rs, "native", ident)),
    ]


# ====================================================================== once
def paper_run(loop: str, duration: float) -> Callable[[], Any]:
    exp = PaperExperiment().replace(**{"settings.duration": duration})
    nominal = exp.nominal()
    plant, ctrl, kw = exp.plant(nominal), exp.controller("smc", nominal), loop_option(loop)
    return lambda: simulate(plant, ctrl, PaperReference(), exp.settings, **kw)


@scenario(once=True)
def paper_trip(b: Bench) -> dict[str, Any]:
    """The paper trip (SMC, 4 s at h = 1e-5 s), wall time per loop."""
    c, out = b.config, {}
    for loop in c.paper_loops:
        if loop != "python":
            native()
        run = paper_run(loop, c.paper_duration)
        walls = []
        for _ in range(c.paper_repeats):
            t0 = time.perf_counter()
            run()
            walls.append(time.perf_counter() - t0)
        out[loop] = {"wall_s": statistics.median(walls), "walls_s": walls, "duration_s": c.paper_duration}
        b.log(f"paper trip ({loop}): {statistics.median(walls):.2f} s for {c.paper_duration:g} s")
    return out


def peak_rss_mb() -> float:
    """This process's peak resident set size [MB] (VmHWM: ru_maxrss survives fork + exec)."""
    with open("/proc/self/status", encoding="ascii") as f:
        return next(float(x.split()[1]) / 1024 for x in f if x.startswith("VmHWM:"))


def memory_probe(loop: str, duration: float) -> dict[str, float]:
    """Peak RSS [MB] after a warm-up and after one paper trip of ``duration`` [s]."""
    paper_run(loop, 0.001)()
    before = peak_rss_mb()
    res = paper_run(loop, duration)()
    return {"before_mb": before, "peak_rss_mb": peak_rss_mb(), "log_rows": len(res.log)}


@scenario(once=True, quick=False)
def memory(b: Bench) -> dict[str, Any]:
    """Peak RSS of one paper trip, per loop, each in a fresh process."""
    out = {}
    for loop in b.config.paper_loops:
        code = f"from benchmarks.scenarios import memory_probe as m; import json; print(json.dumps(m({loop!r}, {b.config.paper_duration!r})))"
        root = str(Path(__file__).resolve().parent.parent)
        proc = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, check=True)
        out[loop] = json.loads(proc.stdout.splitlines()[-1])
        b.log(f"memory ({loop}): peak RSS {out[loop]['peak_rss_mb']:.0f} MB ({out[loop]['before_mb']:.0f} before the trip)")
    return out


@scenario(once=True, quick=False)
def interleave(b: Bench) -> dict[str, Any]:
    """Why the rounds interleave: native / floor measured sequentially vs interleaved."""
    rs, k = b.robot("dd3dof"), 5
    a, f = loop_trip(b, rs, "native"), floor_trip(b, rs)
    seq, inter = [], []
    for _ in range(b.config.check_repeats):
        na, fa = [a() for _ in range(k)], [f() for _ in range(k)]  # pyperf's order: A, then B
        seq.append(statistics.median(na) / statistics.median(fa))
        inter.append(statistics.median(a() / f() for _ in range(k)))

    def spread(x: list[float]) -> float:
        return (max(x) - min(x)) / statistics.median(x)

    out = {"sequential": seq, "interleaved": inter, "spread_sequential": spread(seq), "spread_interleaved": spread(inter)}
    b.log(
        f"interleaving check, native/floor on dd3dof, {len(seq)} repeats of {k} + {k} trips: spread "
        f"(max-min)/median {100 * out['spread_sequential']:.1f} % sequential (A then B, as pyperf), "
        f"{100 * out['spread_interleaved']:.1f} % interleaved"
    )
    return out


@scenario(once=True, default=False)
def montecarlo(b: Bench) -> dict[str, Any]:
    """The Monte Carlo study end to end (opt-in): wall, run-step per busy worker, peak RSS."""
    from benchmarks.montecarlo import measure

    return measure(b)
