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
import re
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import repeat
from pathlib import Path
from typing import Any, NamedTuple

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
    Study,
    load_robot,
    run_study,
    simulate,
)

INERTIA_SCALE, PAYLOAD = 1.5, 3.0  # the paper's plant: inertia x 1.5, 3 kg payload [kg]
BATCH_RUNS, BATCH_THREADS = 64, 2  # issue 23's batch: 64 runs on 2 threads


class Unavailable(Exception):
    """A scenario that cannot run here (the message says why, e.g. "not in this build")."""


@dataclass(frozen=True)
class Config:
    """Settings of one run: robots (the paper arm first), interleaved rounds (a value per
    probe each), trip [s] (simulated time of a timed trip), calls per rnea/aba value, step
    h [s], the paper trip (duration [s], timed runs, loops), repeats of the interleaving
    check, the Monte Carlo (study file or name, runs, executor)."""

    robots: tuple[str, ...] = ("dd3dof", "ur5", "panda")
    rounds: int = 15
    trip: float = 0.2
    calls: int = 20000  # a value lasts about as long as a trip: both see the same contention
    step: float = 1e-5
    paper_duration: float = 4.0
    paper_repeats: int = 3
    paper_loops: tuple[str, ...] = ("native", "python")
    check_repeats: int = 6
    study: Any = "montecarlo_1000"  # a shipped study's name, a TOML file or a Study
    limit: int | None = None
    executor: str = "dask"

    @property
    def trip_steps(self) -> int:
        return max(1, round(self.trip / self.step))


#: ``--quick``: the paper arm (and the largest arm's two native probes), fewer rounds, the
#: native paper trip once; under a minute.
QUICK = Config(robots=("dd3dof",), rounds=5, trip=0.2, paper_repeats=1, paper_loops=("native",))


@dataclass
class Setup:
    """A robot: nominal and true model, reference, start q0 [rad], and the state on the
    reference at t = 0.5 s for single calls (q [rad], v [rad/s], a [rad/s²])."""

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
    v, a, psi = (np.array(x) for x in reference.sample(0.5))
    return Setup(name, nominal, true, reference, q0, q0 + psi, v, a)


def largest_arm() -> str:
    """The example-robot-data arm with the most joints that loads (ties: first by name)."""
    best: tuple[int, str] | None = None
    for name in smcvel_pin.model.example_robot_names():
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
        c = self.config
        return SimulationSettings(duration=c.trip_steps * c.step, step=c.step)


class Probe(NamedTuple):
    """One interleaved measurement, named "<robot>/<what>": ``sample()`` -> seconds per
    call, per step or per run-step."""

    name: str
    sample: Callable[[], float]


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


def loop_option(name: str) -> dict[str, Any]:
    """The keyword of ``simulate`` that picks the loop ("loop", formerly "backend")."""
    key = "loop" if "loop" in inspect.signature(simulate).parameters else "backend"
    return {key: name}


def native() -> Any:
    from smcvel_pin.sim import native as nat

    if not nat.available():
        raise Unavailable(f"the native loop is off: {nat.unavailable_reason()}")
    return nat


def usable(loop: str) -> bool:
    """False for a loop of the extension when it is off (the Python loop is always there)."""
    try:
        return loop == "python" or native() is not None
    except Unavailable:
        return False


def timed(run: Callable[[], Any], n: int) -> Callable[[], float]:
    """A sample: ``run()`` timed, over ``n`` (its steps or calls) [s]."""

    def sample() -> float:
        t0 = time.perf_counter()
        run()
        return (time.perf_counter() - t0) / n

    return sample


def loop_trip(b: Bench, rs: Setup, loop: str, controller: Any = None) -> Callable[[], float]:
    """One trip of ``simulate`` on ``loop``: seconds per step (set-up, log, metrics in)."""
    ctrl = controller or SlidingModeCompensatedController(rs.nominal)
    plant, settings, kw = Plant(rs.true), b.settings, loop_option(loop)
    return timed(
        lambda: simulate(plant, ctrl, rs.reference, settings, q0=rs.q0, **kw), settings.n_steps
    )


def floor_trip(b: Bench, rs: Setup) -> Callable[[], float]:
    """The C++ floor: per step rnea (nominal) + aba (true) + semi-implicit Euler, nothing else."""
    nat = native()
    nominal, true = nat.native_model(rs.nominal.model), nat.native_model(rs.true.model)
    K, v0, h = b.config.trip_steps, np.zeros(rs.nominal.nv), b.config.step
    loop = nat._native.floor_loop
    return timed(lambda: loop(nominal, true, h, K, rs.q0, v0, rs.a), K)


# ====================================================================== interleaved probes
@scenario()
def pinocchio(b: Bench) -> list[Probe]:
    """pinocchio.rnea and pinocchio.aba from Python, per call."""

    def calls(fn: Any, args: tuple[Any, ...], n: int) -> Callable[[], None]:
        def run() -> None:
            for _ in repeat(None, n):
                fn(*args)

        return run

    out = []
    for rs in map(b.robot, b.config.robots):
        model, n = rs.nominal.model, b.config.calls
        data, tau = model.createData(), np.array(rs.nominal.gravity(rs.q))
        for what, fn, last in (("rnea", pin.rnea, rs.a), ("aba", pin.aba, tau)):
            out.append(
                Probe(f"{rs.name}/{what}", timed(calls(fn, (model, data, rs.q, rs.v, last), n), n))
            )
    return out


@scenario()
def floor(b: Bench) -> list[Probe]:
    """The C++ floor (smcvel_pin._native.floor_loop), per step, on trips."""
    return [
        Probe(f"{rs.name}/cxx_floor", floor_trip(b, rs)) for rs in map(b.robot, b.config.robots)
    ]


@scenario()
def loops(b: Bench) -> list[Probe]:
    """The closed-loop step of simulate() per loop (python, native, hybrid), on trips."""
    ws = ("python", "native", "hybrid") if usable("native") else ("python",)
    return [
        Probe(f"{rs.name}/{w}", loop_trip(b, rs, w))
        for rs in map(b.robot, b.config.robots)
        for w in ws
    ]


@scenario()
def largest(b: Bench) -> list[Probe]:
    """The C++ floor and the native step on the largest example-robot-data arm."""
    rs = b.robot(largest_arm())
    b.largest = rs.name  # the harness keeps one probe of a name (floor and loops may have it)
    return [
        Probe(f"{rs.name}/cxx_floor", floor_trip(b, rs)),
        Probe(f"{rs.name}/native", loop_trip(b, rs, "native")),
    ]


@scenario()
def batch(b: Bench) -> list[Probe]:
    """simulate_batch of 64 SMC runs on 2 threads on the paper arm, per run-step."""
    simulate_batch = getattr(smcvel_pin, "simulate_batch", None)
    if simulate_batch is None:
        raise Unavailable("batch: not in this build")
    rs, s = b.robot("dd3dof"), b.settings
    plants = [
        Plant(rs.nominal.perturbed(INERTIA_SCALE * (1 + 1e-3 * r), payload=PAYLOAD))
        for r in range(BATCH_RUNS)
    ]
    ctrls = [SlidingModeCompensatedController(rs.nominal) for _ in plants]
    runs = [(p, c, rs.reference, s, None, rs.q0) for p, c in zip(plants, ctrls)]  # Run fields

    def run() -> Any:
        return simulate_batch(runs, loop="native", threads=BATCH_THREADS)

    return [Probe("dd3dof/batch", timed(run, BATCH_RUNS * s.n_steps))]


@scenario()
def user_law(b: Bench) -> list[Probe]:
    """A user's compiled PD + gravity law on the native loop, beside the built-in ID law."""
    from smcvel_pin.control.compiled import jit_unavailable_reason
    from smcvel_pin.sim import native

    reason = native.unavailable_reason() or jit_unavailable_reason()  # native loop, numba
    if reason is not None:
        raise Unavailable(f"user law: {reason}")
    from .compiled_law import factory as make  # the compiled PD + gravity law (issue 27)

    rs = b.robot("dd3dof")
    ident = smcvel_pin.InverseDynamicsVelocityController(rs.nominal)
    return [
        Probe("dd3dof/user_law", loop_trip(b, rs, "native", make(rs.nominal))),
        Probe("dd3dof/user_law_hybrid", loop_trip(b, rs, "hybrid", make(rs.nominal))),
        Probe("dd3dof/native_id", loop_trip(b, rs, "native", ident)),
    ]


@scenario(once=True, quick=False)
def user_law_study(b: Bench) -> dict[str, Any]:
    """64 plants (payload grid, 0.2 s trips, serial) with the compiled PD + gravity law and
    with the built-in ID law, alternately 3 times: wall times and their median ratio."""
    import tempfile

    from smcvel_pin.control.compiled import jit_unavailable_reason
    from smcvel_pin.sim import native
    from smcvel_pin.studies import StudySettings

    reason = native.unavailable_reason() or jit_unavailable_reason()
    if reason is not None:
        raise Unavailable(f"user law study: {reason}")

    def wall(options: dict[str, Any], plants: int = 64, trip: float = 0.2) -> float:
        grid = {"payload": {"start": 0.0, "stop": 6.0, "num": plants}}
        study = Study(controllers={"c": options}, grid=grid, settings=StudySettings(duration=trip))
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            run_study(study, Path(out) / "s", executor="serial", csv=False)
            return time.perf_counter() - t0

    mine, builtin = {"type": "benchmarks.compiled_law:factory"}, {"type": "id"}
    wall(mine, 2, 0.002), wall(builtin, 2, 0.002)  # imports and numba's compile, once
    pairs = [(wall(mine), wall(builtin)) for _ in range(3)]
    med = statistics.median
    return {
        "compiled_s": med(c for c, _ in pairs),
        "builtin_s": med(x for _, x in pairs),
        "ratio": med(c / x for c, x in pairs),
    }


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
    for loop in filter(usable, c.paper_loops):
        walls = [timed(paper_run(loop, c.paper_duration), 1)() for _ in range(c.paper_repeats)]
        out[loop] = {
            "wall_s": statistics.median(walls),
            "walls_s": walls,
            "duration_s": c.paper_duration,
        }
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
    out, root = {}, str(Path(__file__).resolve().parent.parent)
    for loop in filter(usable, b.config.paper_loops):
        code = "import json, sys; from benchmarks.scenarios import memory_probe as m; "
        code += "print(json.dumps(m(sys.argv[1], float(sys.argv[2]))))"
        argv = [sys.executable, "-c", code, loop, repr(b.config.paper_duration)]
        proc = subprocess.run(argv, cwd=root, capture_output=True, text=True, check=True)
        out[loop] = json.loads(proc.stdout.splitlines()[-1])
    return out


@scenario(once=True, quick=False)
def interleave(b: Bench) -> dict[str, Any]:
    """Why the rounds interleave: native / floor measured sequentially vs interleaved."""
    rs, k, med = b.robot("dd3dof"), 10, statistics.median
    a, f = loop_trip(b, rs, "native"), floor_trip(b, rs)
    seq, inter = [], []
    for _ in range(b.config.check_repeats):
        seq.append(med([a() for _ in range(k)]) / med([f() for _ in range(k)]))  # A, then B
        inter.append(med([a() / f() for _ in range(k)]))
    spread = {
        k: (max(x) - min(x)) / med(x) for k, x in (("sequential", seq), ("interleaved", inter))
    }
    return {"trips": k, "sequential": seq, "interleaved": inter, "spread": spread}


@scenario(once=True, default=False)
def montecarlo(b: Bench) -> dict[str, Any]:
    """The Monte Carlo study end to end: wall time, run-step per busy worker, peak RSS."""
    from benchmarks.montecarlo import measure

    return measure(b, floor_trip)


@scenario(once=True, default=False)
def profile(b: Bench) -> dict[str, Any]:
    """The paper trip (0.5 s, Python loop) under pyinstrument: shares of time, not timings."""
    from pyinstrument import Profiler

    from benchmarks.report import write_atomic

    paper_run("python", 0.01)()  # imports, first calls
    run = paper_run("python", 0.5)
    with Profiler(interval=1e-4) as prof:
        run()
    print(prof.output_text(unicode=True, color=False))
    # pyinstrument's page fetches its fonts from the web when opened: keep it offline
    page = re.sub(r"https?://fonts\.googleapis\.com/[^\"']*", "data:text/css,", prof.output_html())
    return {"html": str(write_atomic("results/profile.html", page.encode()))}
