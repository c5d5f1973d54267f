"""The scenario registry: the robots under test and what one timed call of each scenario is.

A scenario is one small function ``build(robot, config)`` registered with
:func:`scenario`; it returns what to time:

- :class:`Timed` (kind ``"call"``): ``run(n)`` makes n calls; the harness times batches of
  them in interleaved rounds. The floors ``rnea`` and ``aba`` are of this kind.
- :class:`Trip` (kind ``"trip"``): ``run()`` simulates one whole closed-loop trip and times
  it; trips are spread over the rounds.
- :class:`Once` (kind ``"once"``): ``run(floors, log)`` runs after the rounds and returns
  its own figures (the paper trip: 4 s, timed between floor blocks, its memory measured
  in a fresh process).

A scenario that cannot run here raises :class:`Unavailable` from ``build``; the run goes
on without it and the report says why (the native ones when the extension is not built).

The native loop (:mod:`smcvel_pin.sim.native`) has three scenarios: ``cxx_floor``, the C++
floor (rnea on the nominal model + aba on the true plant + Euler in the extension, nothing
else, a trip of the same steps), ``closed_loop_native`` (simulate(loop="native")) and
``paper_trip_native``; ``closed_loop`` and ``paper_trip`` are the Python loop's, and
``closed_loop_hybrid`` the hybrid loop's (the controller's Python step in the C++ loop),
``closed_loop_batch`` :data:`BATCH_RUNS` native runs in one ``simulate_batch`` call on
:data:`BATCH_THREADS` threads (the time per run-step).
"""

from __future__ import annotations

import dataclasses
import gc
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import repeat
from typing import Any

import numpy as np
import pinocchio as pin

from smcvel_pin import (
    CallableReference,
    Controller,
    Drive,
    FloatController,
    InverseDynamicsVelocityController,
    ModelBasedController,
    PaperReference,
    Plant,
    Reference,
    ReferenceSample,
    RobotModel,
    SimulationDivergedError,
    SimulationSettings,
    SlidingModeCompensatedController,
    load_robot,
    simulate,
    simulate_batch,
)
from smcvel_pin.sim import Run

from .config import PLANT_INERTIA_SCALE, PLANT_PAYLOAD, BenchConfig, BenchError
from .memory import memory_in_subprocess
from .naive import NAIVE_TOLERANCE, check_naive, naive_twin

#: Names of the paper's arm.
PAPER_ARM_NAMES = ("dd3dof", "paper")
#: Steps per chunk of simulate() in the trip scenarios (its progress callback ticks per chunk).
CHUNK = 4096


# ====================================================================== robots
def sinusoid_reference(nv: int, amplitude: float = 0.3) -> CallableReference:
    """Small joint-velocity sinusoids for any arm: q̇_dj = A sin(ω_j t) [rad/s], A in [rad/s],
    ω from 1 to 3 rad/s, with analytic q̈_d and ψ_d (so the reference costs little)."""
    amp = np.full(nv, float(amplitude))
    w = np.linspace(1.0, 3.0, nv)

    def vel(t: np.ndarray) -> np.ndarray:
        return amp * np.sin(w * t[:, None])

    def acc(t: np.ndarray) -> np.ndarray:
        return amp * w * np.cos(w * t[:, None])

    def integral(t: np.ndarray) -> np.ndarray:
        return amp / w * (1.0 - np.cos(w * t[:, None]))

    return CallableReference(vel, nv, acceleration=acc, integral=integral, vectorized=True)


@dataclass
class RobotSetup:
    """One robot under test: nominal and true models, a reference, a representative state.

    ``q`` [rad], ``v`` [rad/s] (a state near the reference at t = 0.5 s) and ``vd``, ``ad``,
    ``psid`` (the reference there) feed the single-call scenarios; trips start at ``q0``.
    ``load_time`` is the model's load time [s].
    """

    name: str
    nominal: RobotModel
    true: RobotModel
    reference: Reference
    q0: np.ndarray
    q: np.ndarray
    v: np.ndarray
    vd: np.ndarray
    ad: np.ndarray
    psid: np.ndarray
    load_time: float = 0.0

    @property
    def nv(self) -> int:
        return self.nominal.nv

    @property
    def ref(self) -> np.ndarray:
        """The flat reference row [q̇_d, q̈_d, ψ_d] (3 nv values) a FloatController takes."""
        return np.concatenate([self.vd, self.ad, self.psid])


def load_setup(name: str, seed: int = 0) -> RobotSetup:
    """Robot ``name`` with its true plant (inertia × 1.5, 3 kg payload) and states; the paper
    arm follows the paper's reference, the others :func:`sinusoid_reference`."""
    t0 = time.perf_counter()
    nominal = load_robot(name)
    load_time = time.perf_counter() - t0
    reference: Reference
    if name in PAPER_ARM_NAMES:
        name, reference = "dd3dof", PaperReference()
    else:
        reference = sinusoid_reference(nominal.nv)
    true = nominal.perturbed(inertia_scale=PLANT_INERTIA_SCALE, payload=PLANT_PAYLOAD)
    n = nominal.nv
    rng = np.random.default_rng(seed)
    q0 = np.zeros(n)
    s = reference.sample(0.5)
    q = q0 + s.integral + rng.uniform(-0.05, 0.05, n)
    v = s.velocity + rng.uniform(-0.05, 0.05, n)
    vd, ad, psid = (np.array(x) for x in s)
    return RobotSetup(name, nominal, true, reference, q0, q, v, vd, ad, psid, load_time)


# ====================================================================== what is timed
class Unavailable(Exception):
    """Raised by a scenario's ``build`` when it cannot run here (the reason is reported)."""


def _noop() -> None:
    return None


@dataclass
class Timed:
    """A "call" scenario: ``run(n)`` makes n calls; ``reset()`` (untimed, before every
    round) keeps the state bounded; ``info`` goes into the report."""

    run: Callable[[int], None]
    reset: Callable[[], None] = _noop
    info: dict[str, Any] = field(default_factory=dict)


@dataclass
class TripSample:
    """One closed-loop trip: steps, wall time [ns], per-step time of each chunk [ns] (the
    first includes the set-up) and the tail after the last chunk [ns] (final row, log)."""

    steps: int
    wall_ns: int
    chunk_ns: list[float]
    tail_ns: int = 0
    completed: bool = True


@dataclass
class Trip:
    """A "trip" scenario: ``run()`` simulates one trip and times it; ``warm()`` is a short
    untimed trip before the rounds."""

    run: Callable[[], TripSample]
    warm: Callable[[], Any] = _noop
    info: dict[str, Any] = field(default_factory=dict)


#: ``floors()`` of a :class:`Once`: the rnea and aba floors measured now [ns per call].
FloorProbe = Callable[[], tuple[float, float]]


@dataclass
class Once:
    """A "once" scenario: ``run(floors, log)`` after the rounds; returns its figures, with
    ``runs``: a list of {"steps", "wall_s", "rnea_ns", "aba_ns", ...} per timed run."""

    run: Callable[[FloorProbe, Callable[[str], None]], dict[str, Any]]
    info: dict[str, Any] = field(default_factory=dict)


Item = Timed | Trip | Once


@dataclass(frozen=True)
class ScenarioSpec:
    """A registered scenario.

    Attributes:
        name: registry key (``--scenarios``).
        label: row label of the table.
        kind: "call", "trip" or "once".
        floor: what ``--compare`` divides it by: "rnea", "aba" or "rnea+aba".
        build: ``build(robot, config)`` -> :class:`Timed`, :class:`Trip` or :class:`Once`.
        default: run when ``--scenarios`` is not given.
        robots: the robots it applies to (None: all); others are skipped silently.
    """

    name: str
    label: str
    kind: str
    floor: str
    build: Callable[[RobotSetup, BenchConfig], Item]
    default: bool = True
    robots: tuple[str, ...] | None = None


#: The registry, in table order: name -> spec.
SCENARIOS: dict[str, ScenarioSpec] = {}
#: The floors, always run: every other figure is also given as a ratio to them.
FLOORS = ("rnea", "aba")
KINDS = ("call", "trip", "once")


def scenario(
    name: str,
    label: str,
    kind: str = "call",
    floor: str = "rnea",
    *,
    default: bool = True,
    robots: tuple[str, ...] | None = None,
) -> Callable[[Callable[[RobotSetup, BenchConfig], Any]], Callable[[RobotSetup, BenchConfig], Any]]:
    """Register ``build`` under ``name`` (a decorator); see :class:`ScenarioSpec`."""
    if kind not in KINDS or floor not in ("rnea", "aba", "rnea+aba"):
        raise ValueError(f"scenario {name!r}: kind {kind!r} or floor {floor!r} is not allowed")

    def register(
        build: Callable[[RobotSetup, BenchConfig], Any],
    ) -> Callable[[RobotSetup, BenchConfig], Any]:
        SCENARIOS[name] = ScenarioSpec(name, label, kind, floor, build, default, robots)
        return build

    return register


def default_scenarios() -> tuple[str, ...]:
    return tuple(k for k, s in SCENARIOS.items() if s.default)


def resolve(cfg: BenchConfig) -> list[str]:
    """The scenario names a config runs, floors first, in registry order."""
    asked = cfg.scenarios or default_scenarios()
    for name in (*asked, *cfg.exclude):
        if name not in SCENARIOS:
            raise BenchError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}")
    chosen = set(asked) - set(cfg.exclude)
    return [*FLOORS, *(k for k in SCENARIOS if k in chosen and k not in FLOORS)]


# ====================================================================== floors
@scenario("rnea", "rnea (floor)", floor="rnea")
def floor_rnea(rs: RobotSetup, cfg: BenchConfig) -> Timed:
    """One bare ``pinocchio.rnea(model, data, q, v, a)`` from Python."""
    model = rs.nominal.model
    data = model.createData()
    q, v, a = rs.q.copy(), rs.v.copy(), rs.ad.copy()
    rnea = pin.rnea

    def run(n: int) -> None:
        for _ in repeat(None, n):
            rnea(model, data, q, v, a)

    return Timed(run)


@scenario("aba", "aba (floor)", floor="aba")
def floor_aba(rs: RobotSetup, cfg: BenchConfig) -> Timed:
    """One bare ``pinocchio.aba(model, data, q, v, tau)`` from Python."""
    model = rs.nominal.model
    data = model.createData()
    q, v = rs.q.copy(), rs.v.copy()
    tau = np.array(rs.nominal.gravity(q))
    aba = pin.aba

    def run(n: int) -> None:
        for _ in repeat(None, n):
            aba(model, data, q, v, tau)

    return Timed(run)


# ====================================================================== controllers
def controller_step(ctrl: FloatController, rs: RobotSetup, cfg: BenchConfig) -> Timed:
    """``ctrl.step(t, q, v, qa, va, ref)``: what simulate() calls every control period."""
    qa, va = rs.q.copy(), rs.v.copy()
    q, v = qa.tolist(), va.tolist()
    ref = rs.ref.tolist()
    step, t = ctrl.step, 0.5

    def run(n: int) -> None:
        for _ in repeat(None, n):
            step(t, q, v, qa, va, ref)

    def reset() -> None:
        ctrl.reset(0.0, rs.q0, va, cfg.step)

    reset()
    return Timed(run, reset)


def controller_compute(ctrl: Controller, rs: RobotSetup, cfg: BenchConfig) -> Timed:
    """``ctrl.compute(t, q, v, ReferenceSample)``: the public numpy API (checks its input)."""
    qa, va = rs.q.copy(), rs.v.copy()
    ref = ReferenceSample(rs.vd.copy(), rs.ad.copy(), rs.psid.copy())
    compute, t = ctrl.compute, 0.5

    def run(n: int) -> None:
        for _ in repeat(None, n):
            compute(t, qa, va, ref)

    def reset() -> None:
        ctrl.reset(0.0, rs.q0, va, cfg.step)

    reset()
    return Timed(run, reset)


def naive_step(ctrl: ModelBasedController, rs: RobotSetup, cfg: BenchConfig) -> Timed:
    """The step of ``ctrl``'s naive twin (:mod:`benchmarks.naive`), after checking once,
    untimed, that it gives the library's τ to :data:`~benchmarks.naive.NAIVE_TOLERANCE`."""
    rel = check_naive(ctrl, rs.q0, rs.q, rs.v, rs.ref, cfg.step)
    if not rel <= NAIVE_TOLERANCE:
        raise BenchError(
            f"the naive {type(ctrl).__name__} of {rs.name} differs from the library's by "
            f"{rel:.3g} (relative), more than {NAIVE_TOLERANCE:g}: the comparison is not fair"
        )
    timed = controller_step(naive_twin(ctrl), rs, cfg)
    timed.info["max_rel_diff_vs_library"] = rel
    return timed


@scenario("id_step", "ID controller step")
def id_step(rs: RobotSetup, cfg: BenchConfig) -> Timed:
    return controller_step(InverseDynamicsVelocityController(rs.nominal), rs, cfg)


@scenario("smc_step", "SMC controller step")
def smc_step(rs: RobotSetup, cfg: BenchConfig) -> Timed:
    return controller_step(SlidingModeCompensatedController(rs.nominal), rs, cfg)


@scenario("id_compute", "ID compute() (numpy API)")
def id_compute(rs: RobotSetup, cfg: BenchConfig) -> Timed:
    return controller_compute(InverseDynamicsVelocityController(rs.nominal), rs, cfg)


@scenario("smc_compute", "SMC compute() (numpy API)")
def smc_compute(rs: RobotSetup, cfg: BenchConfig) -> Timed:
    return controller_compute(SlidingModeCompensatedController(rs.nominal), rs, cfg)


@scenario("id_naive", "ID naive (M, C, g + numpy)")
def id_naive(rs: RobotSetup, cfg: BenchConfig) -> Timed:
    return naive_step(InverseDynamicsVelocityController(rs.nominal), rs, cfg)


@scenario("smc_naive", "SMC naive (M, C, g + numpy)")
def smc_naive(rs: RobotSetup, cfg: BenchConfig) -> Timed:
    return naive_step(SlidingModeCompensatedController(rs.nominal), rs, cfg)


# ====================================================================== plant
def plant_step(plant: Plant, rs: RobotSetup, cfg: BenchConfig, integrator: str) -> Timed:
    """``plant.step(u)`` with a constant command near gravity compensation [N·m]."""
    plant.configure(cfg.step, integrator)
    u = rs.nominal.gravity(rs.q0).tolist()

    def run(n: int) -> None:
        step = plant.step
        for _ in repeat(None, n):
            step(u)

    def reset() -> None:
        plant.reset(rs.q0, np.zeros(rs.nv))

    reset()
    return Timed(run, reset)


@scenario("plant", "plant step (drive+motor+ABA)", floor="aba")
def plant(rs: RobotSetup, cfg: BenchConfig) -> Timed:
    return plant_step(Plant(rs.true), rs, cfg, "euler")


@scenario("plant_ideal", "plant step (ideal drive, ABA)", floor="aba", default=False)
def plant_ideal(rs: RobotSetup, cfg: BenchConfig) -> Timed:
    return plant_step(Plant(rs.true, drive=Drive("ideal")), rs, cfg, "euler")


@scenario("plant_rk4", "plant step (motor, RK4: 4 ABA)", floor="aba", default=False)
def plant_rk4(rs: RobotSetup, cfg: BenchConfig) -> Timed:
    return plant_step(Plant(rs.true), rs, cfg, "rk4")


# ====================================================================== closed loop
@scenario("inner_step", "closed-loop inner step (bare)", floor="rnea+aba")
def inner_step(rs: RobotSetup, cfg: BenchConfig) -> Timed:
    """Reference row + SMC step + plant step, as simulate()'s inner loop, without records."""
    ctrl = SlidingModeCompensatedController(rs.nominal)
    plant = Plant(rs.true)
    h = cfg.step
    plant.configure(h, "euler")
    rows = max(cfg.warmup, cfg.batch * (cfg.block + 1)) + 1
    tab = rs.reference.table(np.arange(rows) * h)
    ref_rows = tab.reshape(len(tab), -1).tolist()  # flat [q̇_d, q̈_d, ψ_d] rows, as simulate()
    st = {"k": 0}

    def reset() -> None:
        plant.reset(rs.q0, np.zeros(rs.nv))
        ctrl.reset(0.0, rs.q0, np.zeros(rs.nv), h)
        st["k"] = 0

    def run(n: int) -> None:
        k0 = st["k"]
        if k0 + n > rows:  # out of tabulated rows: start the trip again
            reset()
            k0 = 0
        step, control = plant._advance, ctrl.step  # as simulate(): the command is its own
        q, v, qa, va = plant.q, plant.v, plant.qa, plant.va  # updated in place by step()
        for k in range(k0, k0 + n):
            step(control(k * h, q, v, qa, va, ref_rows[k]))
        st["k"] = k0 + n

    reset()
    return Timed(run, reset)


def closed_loop_trip(
    rs: RobotSetup, cfg: BenchConfig, controller: Controller | None = None, **options: Any
) -> Trip:
    """simulate() of a closed loop (default: SMC, the true plant) over one trip of
    ``cfg.trip_duration`` [s]; ``options`` go to simulate() (a backend, say)."""
    ctrl = controller if controller is not None else SlidingModeCompensatedController(rs.nominal)
    plant = Plant(rs.true)
    settings = SimulationSettings(duration=cfg.trip_duration, step=cfg.step)
    K = settings.n_steps

    def run() -> TripSample:
        stamps: list[int] = []
        pc = time.perf_counter_ns

        def progress(_fraction: float) -> None:
            stamps.append(pc())

        completed = True
        t0 = pc()
        try:
            res = simulate(
                plant,
                ctrl,
                rs.reference,
                settings,
                q0=rs.q0,
                progress=progress,
                chunk=CHUNK,
                **options,
            )
            steps = res.metrics.steps
        except SimulationDivergedError as exc:
            completed = False
            steps = exc.result.metrics.steps if exc.result is not None else 0
        t1 = pc()
        chunk_ns, prev = [], t0
        for i, s in enumerate(stamps):
            size = min(CHUNK, K - i * CHUNK)
            if size > 0:
                chunk_ns.append((s - prev) / size)
            prev = s
        return TripSample(int(steps), t1 - t0, chunk_ns, t1 - prev, completed)

    def warm() -> None:
        short = SimulationSettings(duration=min(K, 1000) * cfg.step, step=cfg.step)
        simulate(plant, ctrl, rs.reference, short, q0=rs.q0, **options)

    return Trip(run, warm, {"trip_duration_s": cfg.trip_duration, "trip_steps": K, **options})


@scenario("closed_loop", "closed-loop step (simulate)", kind="trip", floor="rnea+aba")
def closed_loop(rs: RobotSetup, cfg: BenchConfig) -> Trip:
    return closed_loop_trip(rs, cfg, loop="python")


def _native() -> Any:
    from smcvel_pin.sim import native

    if not native.available():
        raise Unavailable(f"the native loop is off: {native.unavailable_reason()}")
    return native


@scenario("cxx_floor", "C++ floor loop (rnea+aba+Euler)", kind="trip", floor="rnea+aba")
def cxx_floor(rs: RobotSetup, cfg: BenchConfig) -> Trip:
    """The native loop's floor, in the extension: per step τ = rnea(nominal, q, q̇, a),
    q̈ = aba(true, q, q̇, τ), semi-implicit Euler, nothing else; a trip of the same steps."""
    native = _native()
    nominal, true = native.native_model(rs.nominal.model), native.native_model(rs.true.model)
    K = SimulationSettings(duration=cfg.trip_duration, step=cfg.step).n_steps
    a, v0 = rs.ad.copy(), np.zeros(rs.nv)
    floor_loop = native._native.floor_loop

    def run() -> TripSample:
        t0 = time.perf_counter_ns()
        floor_loop(nominal, true, cfg.step, K, rs.q0, v0, a)
        return TripSample(K, time.perf_counter_ns() - t0, [])

    def warm() -> None:
        floor_loop(nominal, true, cfg.step, min(K, 1000), rs.q0, v0, a)

    return Trip(run, warm, {"trip_duration_s": cfg.trip_duration, "trip_steps": K})


@scenario("closed_loop_native", "closed-loop step (native)", kind="trip", floor="rnea+aba")
def closed_loop_native(rs: RobotSetup, cfg: BenchConfig) -> Trip:
    _native()
    return closed_loop_trip(rs, cfg, loop="native")


#: Runs of the batch scenario (a study's task) and the threads that step them.
BATCH_RUNS = 64
BATCH_THREADS = 2


@scenario("closed_loop_batch", "closed-loop step (batch)", kind="trip", floor="rnea+aba")
def closed_loop_batch(rs: RobotSetup, cfg: BenchConfig) -> Trip:
    """simulate_batch of BATCH_RUNS SMC runs on true plants that differ slightly (a study's
    task) on BATCH_THREADS threads, trips of half ``cfg.trip_duration`` (a run's start and
    log cost a few ms: shorter trips would measure them): the wall
    time per run-step."""
    _native()
    runs = BATCH_RUNS
    plants = [
        Plant(rs.nominal.perturbed(PLANT_INERTIA_SCALE * (1 + 1e-3 * r), payload=PLANT_PAYLOAD))
        for r in range(runs)
    ]
    ctrls = [SlidingModeCompensatedController(rs.nominal) for _ in range(runs)]
    duration = max(1, round(cfg.trip_duration / cfg.step / 2)) * cfg.step
    settings = SimulationSettings(duration=duration, step=cfg.step, log_rate=1 / duration)

    def trip(s: SimulationSettings) -> TripSample:
        t0 = time.perf_counter_ns()
        batch = [Run(p, c, rs.reference, s, q0=rs.q0) for p, c in zip(plants, ctrls, strict=True)]
        out = simulate_batch(batch, threads=BATCH_THREADS, chunk=CHUNK)
        t1 = time.perf_counter_ns()
        steps = sum(getattr(x, "result", x).metrics.steps for x in out)
        stopped = any(isinstance(x, SimulationDivergedError) for x in out)
        return TripSample(int(steps), t1 - t0, [], completed=not stopped)

    def warm() -> None:
        short = min(100, settings.n_steps) * cfg.step
        trip(dataclasses.replace(settings, duration=short, log_rate=1 / short))

    info = {"trip_duration_s": duration, "trip_steps": settings.n_steps, "runs": runs}
    info["threads"] = BATCH_THREADS
    return Trip(lambda: trip(settings), warm, info)


@scenario("closed_loop_hybrid", "closed-loop step (hybrid)", kind="trip", floor="rnea+aba")
def closed_loop_hybrid(rs: RobotSetup, cfg: BenchConfig) -> Trip:
    """The SMC's Python step called from the native loop: what a user's own controller
    costs on the native plant (simulate(loop="hybrid"))."""
    _native()
    return closed_loop_trip(rs, cfg, loop="hybrid")


# ====================================================================== the paper trip
class GcWatch:
    """Counts the garbage collections per generation and the time spent in them [ns]."""

    def __init__(self) -> None:
        self.count = [0, 0, 0]
        self.ns = [0, 0, 0]
        self._t0 = 0

    def __call__(self, phase: str, info: dict[str, Any]) -> None:
        if phase == "start":
            self._t0 = time.perf_counter_ns()
        else:
            g = int(info.get("generation", 0))
            self.count[g] += 1
            self.ns[g] += time.perf_counter_ns() - self._t0

    def __enter__(self) -> GcWatch:
        gc.callbacks.append(self)
        return self

    def __exit__(self, *exc: object) -> None:
        gc.callbacks.remove(self)

    def as_dict(self) -> dict[str, Any]:
        return {"collections": list(self.count), "total_ms": sum(self.ns) / 1e6}


@scenario(
    "paper_trip", "paper trip (simulate, whole)", kind="once", floor="rnea+aba", robots=("dd3dof",)
)
def paper_trip(rs: RobotSetup, cfg: BenchConfig) -> Once:
    """The paper trip (SMC, perturbed plant, ``cfg.paper_trip_duration`` [s], default 4 s),
    ``cfg.paper_trip_repeats`` times, each between two floor measurements, its garbage
    collections counted; then once more in a fresh process for its peak memory."""
    return paper_trip_once(rs, cfg, "python")


@scenario(
    "paper_trip_native",
    "paper trip (native, whole)",
    kind="once",
    floor="rnea+aba",
    robots=("dd3dof",),
)
def paper_trip_native(rs: RobotSetup, cfg: BenchConfig) -> Once:
    """The paper trip as :func:`paper_trip`, on the native loop."""
    _native()
    return paper_trip_once(rs, cfg, "native")


def paper_trip_once(rs: RobotSetup, cfg: BenchConfig, backend: str) -> Once:
    """The paper trip of :func:`paper_trip` on ``backend`` ("python" or "native")."""
    ctrl = SlidingModeCompensatedController(rs.nominal)
    plant = Plant(rs.true)
    settings = SimulationSettings(duration=cfg.paper_trip_duration, step=cfg.step)

    def run(floors: FloorProbe, log: Callable[[str], None]) -> dict[str, Any]:
        runs: list[dict[str, Any]] = []
        for i in range(cfg.paper_trip_repeats):
            log(
                f"paper trip ({backend}) {i + 1}/{cfg.paper_trip_repeats}: "
                f"{settings.duration:g} s at h = {settings.step:g} s..."
            )
            r0, a0 = floors()
            gc.collect()
            completed, l2 = True, float("nan")
            with GcWatch() as watch:
                t0 = time.perf_counter()
                try:
                    res = simulate(plant, ctrl, rs.reference, settings, q0=rs.q0, loop=backend)
                    steps, l2 = res.metrics.steps, res.metrics.L2
                except SimulationDivergedError as exc:
                    completed = False
                    steps = exc.result.metrics.steps if exc.result is not None else 0
                wall = time.perf_counter() - t0
            r1, a1 = floors()
            runs.append(
                {
                    "steps": int(steps),
                    "wall_s": wall,
                    "rnea_ns": 0.5 * (r0 + r1),
                    "aba_ns": 0.5 * (a0 + a1),
                    "gc": watch.as_dict(),
                    "completed": completed,
                    "L2": l2,
                }
            )
        log("paper trip memory: one more run in a fresh process...")
        return {
            "duration_s": settings.duration,
            "step_s": settings.step,
            "runs": runs,
            "memory": memory_in_subprocess(settings.step, settings.duration, backend=backend),
            "backend": backend,
        }

    return Once(run)


__all__ = [
    "CHUNK",
    "FLOORS",
    "SCENARIOS",
    "Once",
    "RobotSetup",
    "ScenarioSpec",
    "Timed",
    "Trip",
    "TripSample",
    "Unavailable",
    "closed_loop_trip",
    "paper_trip_once",
    "controller_compute",
    "controller_step",
    "default_scenarios",
    "load_setup",
    "naive_step",
    "plant_step",
    "resolve",
    "scenario",
    "sinusoid_reference",
]
