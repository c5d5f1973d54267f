"""Per-call compute-time benchmarks of the controllers, the plant and the closed loop.

What is timed, per robot (``--robots``; default the paper arm, UR5 and Panda):

- the *floors*: one bare ``pinocchio.rnea`` and one bare ``pinocchio.aba`` call on the
  robot's model, from Python, with preallocated float64 arrays;
- the ID and SMC controller steps as the simulator calls them (``ctrl._step_function()``:
  straight-line code for up to a dozen joints, see :mod:`smcvel_pin._unroll`), and
  their public numpy wrappers (``ctrl.compute``);
- a *naive* baseline of the same control laws, written the textbook way: form M (CRBA,
  symmetrized), C (``computeCoriolisMatrix``) and g, and multiply in numpy. The setup
  checks once (untimed) that it gives the kernel's τ to 1e-9 relative;
- the plant step (torque drive + DC motor + ABA, semi-implicit Euler);
- the bare inner closed-loop step: reference row look-up + SMC kernel + plant step;
- the whole closed-loop step: wall time of :func:`~smcvel_pin.simulation.simulate` over a
  trip, divided by its steps (set-up, reference tabulation, metrics and log included).

Method, made for a noisy shared machine: every scenario is warmed up, then the run goes
in *rounds*; in each round every scenario of every robot is measured in turn (the order
rotates from round to round) over ``block`` batches of ``batch`` calls, each batch timed
with ``time.perf_counter_ns`` (one untimed batch first, to re-warm caches). A slow spell
of the machine thus hits all scenarios alike. The per-call figures (median, p95, p99) are
computed from the batch means; the ratios to the floors are computed per round (the
scenario's median over the round divided by the floor's) and their median is reported.
The closed-loop trips are spread over the rounds; their figures are each trip's wall
time per step (ratios against the floors of the same round), with the per-chunk times
(``simulate``'s progress callback) and the tail after the last chunk as extra detail.
Garbage collection stays on (it is part of the real cost).

Used by ``smcvel-pin bench`` (:func:`add_bench_arguments`, :func:`run_bench`) and by
``benchmarks/step_time.py`` (:func:`main`). New scenarios go into :data:`SCENARIOS`.
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone
from itertools import repeat
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ._io import write_json
from .actuators import Drive
from .controllers import InverseDynamicsVelocityController, SlidingModeCompensatedController
from .controllers.base import gain_vector
from .controllers.switching import _eq56_scalar
from .exceptions import SimulationDivergedError, SmcvelError, UnknownNameError
from .plant import Plant
from .references import CallableReference, PaperReference, Reference, ReferenceSample
from .robot import RobotModel, example_robot_names
from .simulation import LOG_FIELDS, SimulationSettings, simulate

#: Format tag of the JSON report.
REPORT_FORMAT = "smcvel-pin bench 1"
#: Robots benchmarked by default.
DEFAULT_ROBOTS = ("dd3dof", "ur5", "panda")
#: Names accepted for the paper's arm.
PAPER_ARM_NAMES = ("dd3dof", "paper")
#: The paper trip: duration [s] and step [s].
PAPER_TRIP_DURATION = 4.0
#: The targets of the issue (ratios measured in one run).
SMC_TARGET = 4.0  # SMC controller step / rnea
LOOP_TARGET = 4.0  # closed-loop step / (rnea + aba)
#: Calls per scenario below which a report says it is no measurement (the issue's 1e5).
MEASUREMENT_CALLS = 100_000
#: Relative tolerance of the naive baseline against the kernel (fairness check).
NAIVE_TOLERANCE = 1e-9
#: Perturbation of the true plant (the paper's: 50 % inertia variation, 3 kg payload).
PLANT_INERTIA_SCALE = 1.5
PLANT_PAYLOAD = 3.0


# ====================================================================== configuration
@dataclass(frozen=True)
class BenchConfig:
    """Settings of one benchmark run.

    Attributes:
        robots: robot names ("dd3dof" or an example-robot-data name).
        scenarios: scenario names (see :data:`SCENARIOS`); the floors are always added.
        calls: minimum calls timed per scenario (and steps per closed-loop trip set).
        batch: calls per timed batch.
        block: batches per scenario per round.
        warmup: untimed calls per scenario before the rounds.
        step: integration step h [s].
        trip_duration: simulated time of one closed-loop trip [s].
        trip_repeats: trips per robot; None: enough for ``calls`` steps (at least 10).
        paper_trip: also run the full 4 s paper trip (paper arm only).
        paper_trip_repeats: how many times.
        seed: seed of the random states.
    """

    robots: tuple[str, ...] = DEFAULT_ROBOTS
    scenarios: tuple[str, ...] = ()
    calls: int = 100_000
    batch: int = 16
    block: int = 25
    warmup: int = 2000
    step: float = 1e-5
    trip_duration: float = 0.2
    trip_repeats: int | None = None
    paper_trip: bool = True
    paper_trip_repeats: int = 3
    seed: int = 20240501

    @property
    def rounds(self) -> int:
        return max(1, math.ceil(self.calls / (self.batch * self.block)))

    @property
    def trip_steps(self) -> int:
        return round(self.trip_duration / self.step)

    @property
    def repeats(self) -> int:
        if self.trip_repeats is not None:
            return self.trip_repeats
        return max(10, math.ceil(self.calls / max(1, self.trip_steps)))


#: --quick: a tiny configuration (seconds), for tests and smoke runs.
QUICK = {
    "robots": ("dd3dof",),
    "calls": 96,
    "batch": 4,
    "block": 3,
    "warmup": 20,
    "trip_duration": 0.002,
    "trip_repeats": 2,
    "paper_trip": False,
}


# ====================================================================== robots
def sinusoid_reference(nv: int, amplitude: float = 0.3) -> CallableReference:
    """Small joint-velocity sinusoids for any arm: q̇_dj = A sin(ω_j t), ω from 1 to 3 rad/s,
    with analytic q̈_d and ψ_d (so the reference costs little)."""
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

    ``q``, ``v`` (a state) and ``vd``, ``ad``, ``psid`` (a reference sample) feed the
    scenarios that time single calls; ``q0`` is where trips start.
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


def load_robot(name: str, seed: int = 0) -> RobotSetup:
    """The models and states of robot ``name`` ("dd3dof"/"paper" or an example robot)."""
    t0 = time.perf_counter()
    if name in PAPER_ARM_NAMES:
        nominal = RobotModel.paper_arm()
        reference: Reference = PaperReference()
        name = "dd3dof"
    elif name in example_robot_names():
        nominal = RobotModel.example_robot(name)
        reference = sinusoid_reference(nominal.nv)
    else:
        known = ", ".join((*PAPER_ARM_NAMES, *example_robot_names()))
        raise UnknownNameError(f"unknown robot {name!r}; known: {known}")
    load_time = time.perf_counter() - t0
    true = nominal.perturbed(inertia_scale=PLANT_INERTIA_SCALE, payload=PLANT_PAYLOAD)
    n = nominal.nv
    rng = np.random.default_rng(seed)
    q0 = np.zeros(n)
    sample = reference.sample(0.5)
    q = q0 + sample.integral + rng.uniform(-0.05, 0.05, n)
    v = sample.velocity + rng.uniform(-0.05, 0.05, n)
    return RobotSetup(
        name,
        nominal,
        true,
        reference,
        q0,
        q,
        v,
        np.array(sample.velocity),
        np.array(sample.acceleration),
        np.array(sample.integral),
        load_time,
    )


# ====================================================================== naive baseline
class NaiveController:
    """The ID or SMC control law of a built-in controller, written by forming M, C and g.

    Same law, gains and integrator as ``ctrl`` (an
    :class:`InverseDynamicsVelocityController` or a
    :class:`SlidingModeCompensatedController`); τ = M a + C q̇ + g with M from CRBA
    (symmetrized), C from ``computeCoriolisMatrix``, g from ``computeGeneralizedGravity``,
    vector algebra in numpy. Only a baseline: it is what the kernel's single RNEA saves.
    """

    def __init__(self, ctrl: InverseDynamicsVelocityController | SlidingModeCompensatedController):
        robot = ctrl.robot
        n = ctrl.nv
        self.nv = n
        self.model = robot.model
        self.data = robot.model.createData()
        self.kv = np.array(gain_vector(ctrl.gains.kv, n, "kv"))
        self.ki = np.array(gain_vector(ctrl.gains.ki, n, "ki"))
        self.smc = isinstance(ctrl, SlidingModeCompensatedController)
        if isinstance(ctrl, SlidingModeCompensatedController):
            g = ctrl.smc
            self.c = np.array(gain_vector(g.c, n, "c"))
            self.alpha = np.array(gain_vector(g.alpha, n, "alpha"))
            self.beta = np.array(gain_vector(g.beta, n, "beta"))
            self.gamma = np.array(gain_vector(g.gamma, n, "gamma"))
            self.delta = np.array(gain_vector(g.delta, n, "delta"))
            self.ks1 = self.ki.copy() if ctrl.law == "paper" else np.zeros(n)
            self.on_error = ctrl.beta_on == "error"
            self.phi = None if ctrl.switching.scalar is _eq56_scalar else ctrl.switching.array
        self.q0 = np.zeros(n)
        self.zeta = np.zeros(n)
        self.xi_prev = np.zeros(n)
        self.hh = 0.0

    def reset(self, t0: float, q0: Any, v0: Any, period: float) -> None:
        self.q0 = np.array(q0, dtype=np.float64)
        self.zeta = np.zeros(self.nv)
        self.xi_prev = np.zeros(self.nv)
        self.hh = 0.5 * float(period)

    def step(
        self, q: np.ndarray, v: np.ndarray, vd: np.ndarray, ad: np.ndarray, psid: np.ndarray
    ) -> np.ndarray:
        """τ for the measured (q, q̇) and the reference sample (q̇_d, q̈_d, ψ_d), arrays."""
        e = vd - v
        xi = psid - (q - self.q0)
        a = ad + self.kv * e + self.ki * xi
        if self.smc:
            zeta = self.zeta + self.hh * (xi + self.xi_prev)
            self.zeta = zeta
            self.xi_prev = xi
            s = e + self.c * xi
            s1 = xi + self.c * zeta
            phi = s / (np.abs(s) + self.delta) if self.phi is None else self.phi(s, self.delta)
            on = e if self.on_error else v
            gain = self.alpha + self.beta * np.abs(on) + self.gamma * np.abs(xi)
            a = a + gain * phi - self.ks1 * s1
        M = pin.crba(self.model, self.data, q)
        M = np.triu(M) + np.triu(M, 1).T
        C = pin.computeCoriolisMatrix(self.model, self.data, q, v)
        g = pin.computeGeneralizedGravity(self.model, self.data, q)
        tau: np.ndarray = M @ a + C @ v + g
        return tau


def check_naive(
    ctrl: InverseDynamicsVelocityController | SlidingModeCompensatedController,
    setup: RobotSetup,
    h: float,
    steps: int = 8,
    seed: int = 1,
) -> float:
    """Largest relative difference ‖τ_naive − τ_kernel‖∞ / ‖τ_kernel‖∞ over a few steps
    from the same reset, on varied states (``ctrl`` is reset, then stepped)."""
    kernel_ctrl = ctrl
    naive = NaiveController(kernel_ctrl)
    kernel_ctrl.reset(0.0, setup.q0, setup.v, h)
    naive.reset(0.0, setup.q0, setup.v, h)
    rng = np.random.default_rng(seed)
    worst = 0.0
    n = setup.nv
    for k in range(steps):
        q = setup.q + rng.uniform(-0.2, 0.2, n)
        v = setup.v + rng.uniform(-0.2, 0.2, n)
        vd = setup.vd + rng.uniform(-0.01, 0.01, n)
        ad, psid = setup.ad.copy(), setup.psid + rng.uniform(-0.01, 0.01, n)
        tk = np.array(
            kernel_ctrl._step_function()(
                k * h, q.tolist(), v.tolist(), q, v, vd.tolist() + ad.tolist() + psid.tolist()
            )
        )
        tn = naive.step(q, v, vd, ad, psid)
        worst = max(worst, float(np.max(np.abs(tn - tk)) / max(np.max(np.abs(tk)), 1e-300)))
    return worst


# ====================================================================== scenarios
def _noop() -> None:
    return None


@dataclass
class Timed:
    """A scenario ready to time: ``run(n)`` makes n calls; ``reset()`` (untimed, at the
    start of every round) keeps the state bounded."""

    run: Callable[[int], None]
    reset: Callable[[], None] = _noop
    info: dict[str, Any] = field(default_factory=dict)


@dataclass
class TripSample:
    """One closed-loop trip: steps, wall time [ns], per-step time of each chunk [ns]
    (the first includes the set-up), and the tail after the last chunk [ns] (final row
    and log building)."""

    steps: int
    wall_ns: int
    chunk_ns: list[float]
    tail_ns: int = 0
    completed: bool = True


@dataclass
class Trip:
    """A closed-loop trip scenario: ``run()`` simulates one trip and times it."""

    run: Callable[[], TripSample]
    warm: Callable[[], Any] = _noop
    info: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class ScenarioSpec:
    """A registered scenario.

    Attributes:
        label: row label of the table.
        kind: "floor", "call" (timed per call in batches) or "trip" (simulate()).
        floor: the floor it is compared to in --compare: "rnea", "aba" or "rnea+aba".
        setup: builds the :class:`Timed` (or :class:`Trip`) for a robot and a config.
        default: run when no --scenarios is given.
    """

    label: str
    kind: str
    floor: str
    setup: Callable[[RobotSetup, BenchConfig], Timed | Trip]
    default: bool = True


def _floor_rnea(rs: RobotSetup, cfg: BenchConfig) -> Timed:
    model = rs.nominal.model
    data = model.createData()
    q, v, a = rs.q.copy(), rs.v.copy(), rs.ad.copy()
    rnea = pin.rnea

    def run(n: int) -> None:
        for _ in repeat(None, n):
            rnea(model, data, q, v, a)

    return Timed(run)


def _floor_aba(rs: RobotSetup, cfg: BenchConfig) -> Timed:
    model = rs.nominal.model
    data = model.createData()
    q, v = rs.q.copy(), rs.v.copy()
    tau = np.array(rs.nominal.gravity(q))
    aba = pin.aba

    def run(n: int) -> None:
        for _ in repeat(None, n):
            aba(model, data, q, v, tau)

    return Timed(run)


def _controller(kind: str, rs: RobotSetup) -> Any:
    cls = InverseDynamicsVelocityController if kind == "id" else SlidingModeCompensatedController
    return cls(rs.nominal)


def _kernel_scenario(kind: str) -> Callable[[RobotSetup, BenchConfig], Timed]:
    def setup(rs: RobotSetup, cfg: BenchConfig) -> Timed:
        ctrl = _controller(kind, rs)
        h = cfg.step
        qa, va = rs.q.copy(), rs.v.copy()
        q, v = qa.tolist(), va.tolist()
        ref = rs.vd.tolist() + rs.ad.tolist() + rs.psid.tolist()
        t = 0.5
        st: dict[str, Any] = {}

        def run(n: int) -> None:
            kernel = st["kernel"]
            for _ in repeat(None, n):
                kernel(t, q, v, qa, va, ref)

        def reset() -> None:
            ctrl.reset(0.0, rs.q0, va, h)
            st["kernel"] = ctrl._step_function()  # what simulate() calls (made by reset)

        reset()
        return Timed(run, reset)

    return setup


def _compute_scenario(kind: str) -> Callable[[RobotSetup, BenchConfig], Timed]:
    def setup(rs: RobotSetup, cfg: BenchConfig) -> Timed:
        ctrl = _controller(kind, rs)
        h = cfg.step
        qa, va = rs.q.copy(), rs.v.copy()
        ref = ReferenceSample(rs.vd.copy(), rs.ad.copy(), rs.psid.copy())
        compute = ctrl.compute
        t = 0.5

        def run(n: int) -> None:
            for _ in repeat(None, n):
                compute(t, qa, va, ref)

        def reset() -> None:
            ctrl.reset(0.0, rs.q0, va, h)

        reset()
        return Timed(run, reset)

    return setup


def _naive_scenario(kind: str) -> Callable[[RobotSetup, BenchConfig], Timed]:
    def setup(rs: RobotSetup, cfg: BenchConfig) -> Timed:
        ctrl = _controller(kind, rs)
        h = cfg.step
        rel = check_naive(ctrl, rs, h)
        if not rel <= NAIVE_TOLERANCE:
            raise SmcvelError(
                f"naive {kind.upper()} baseline of {rs.name} differs from the kernel by "
                f"{rel:.3g} (relative), more than {NAIVE_TOLERANCE:g}: the comparison would "
                "not be fair"
            )
        naive = NaiveController(ctrl)
        qa, va = rs.q.copy(), rs.v.copy()
        vd, ad, psid = rs.vd.copy(), rs.ad.copy(), rs.psid.copy()
        step = naive.step

        def run(n: int) -> None:
            for _ in repeat(None, n):
                step(qa, va, vd, ad, psid)

        def reset() -> None:
            naive.reset(0.0, rs.q0, va, h)

        reset()
        return Timed(run, reset, {"max_rel_diff_vs_kernel": rel})

    return setup


def _plant_scenario(
    integrator: str, drive: str | None
) -> Callable[[RobotSetup, BenchConfig], Timed]:
    def setup(rs: RobotSetup, cfg: BenchConfig) -> Timed:
        plant = Plant(rs.true) if drive is None else Plant(rs.true, drive=Drive(drive))
        plant.configure(cfg.step, integrator)
        step = plant.step
        # a constant command near gravity compensation: the state barely moves in a round
        u = rs.nominal.gravity(rs.q0).tolist()

        def run(n: int) -> None:
            for _ in repeat(None, n):
                step(u)

        def reset() -> None:
            plant.reset(rs.q0, np.zeros(rs.nv))

        reset()
        return Timed(run, reset)

    return setup


def _inner_step(rs: RobotSetup, cfg: BenchConfig) -> Timed:
    """Reference rows + SMC kernel + plant step, as in simulate()'s inner loop (no records)."""
    ctrl = SlidingModeCompensatedController(rs.nominal)
    plant = Plant(rs.true)
    h = cfg.step
    plant.configure(h, "euler")
    rows = max(cfg.warmup, cfg.batch * (cfg.block + 1)) + 1
    tab = rs.reference.table(np.arange(rows) * h)
    ref_rows = tab.reshape(len(tab), -1).tolist()  # flat [q̇_d, q̈_d, ψ_d] rows, as simulate()
    step = plant.step
    st: dict[str, Any] = {}

    def reset() -> None:
        plant.reset(rs.q0, np.zeros(rs.nv))
        ctrl.reset(0.0, rs.q0, np.zeros(rs.nv), h)
        st["k"] = 0
        st["kernel"] = ctrl._step_function()

    def run(n: int) -> None:
        k0 = st["k"]
        if k0 + n > rows:  # out of tabulated rows: start the trip again
            reset()
            k0 = 0
        kernel = st["kernel"]
        q, v, qa, va = plant.q, plant.v, plant.qa, plant.va  # updated in place by step()
        for k in range(k0, k0 + n):
            u = kernel(k * h, q, v, qa, va, ref_rows[k])
            step(u)
        st["k"] = k0 + n

    reset()
    return Timed(run, reset)


def _closed_loop(rs: RobotSetup, cfg: BenchConfig) -> Trip:
    """simulate() of the SMC loop over a trip; wall time per step, and per chunk."""
    ctrl = SlidingModeCompensatedController(rs.nominal)
    plant = Plant(rs.true)
    settings = SimulationSettings(duration=cfg.trip_duration, step=cfg.step)
    chunk = 4096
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
                plant, ctrl, rs.reference, settings, q0=rs.q0, progress=progress, chunk=chunk
            )
            steps = res.metrics.steps
        except SimulationDivergedError as exc:
            completed = False
            steps = exc.result.metrics.steps if exc.result is not None else 0
        t1 = pc()
        chunk_ns: list[float] = []
        prev = t0
        for i, s in enumerate(stamps):
            size = min(chunk, K - i * chunk)
            if size > 0:
                chunk_ns.append((s - prev) / size)
            prev = s
        return TripSample(int(steps), t1 - t0, chunk_ns, t1 - prev, completed)

    def warm() -> None:
        steps = max(1, min(K, 1000))
        simulate(
            plant,
            ctrl,
            rs.reference,
            SimulationSettings(duration=steps * cfg.step, step=cfg.step),
            q0=rs.q0,
        )

    return Trip(run, warm, {"trip_duration": cfg.trip_duration, "trip_steps": K})


#: Scenario registry: name -> spec. Add entries here to benchmark more things.
SCENARIOS: dict[str, ScenarioSpec] = {
    "rnea": ScenarioSpec("rnea (floor)", "floor", "rnea", _floor_rnea),
    "aba": ScenarioSpec("aba (floor)", "floor", "aba", _floor_aba),
    "id_kernel": ScenarioSpec("ID controller step", "call", "rnea", _kernel_scenario("id")),
    "smc_kernel": ScenarioSpec("SMC controller step", "call", "rnea", _kernel_scenario("smc")),
    "id_compute": ScenarioSpec("ID compute() (numpy API)", "call", "rnea", _compute_scenario("id")),
    "smc_compute": ScenarioSpec(
        "SMC compute() (numpy API)", "call", "rnea", _compute_scenario("smc")
    ),
    "id_naive": ScenarioSpec("ID naive (M, C, g + numpy)", "call", "rnea", _naive_scenario("id")),
    "smc_naive": ScenarioSpec(
        "SMC naive (M, C, g + numpy)", "call", "rnea", _naive_scenario("smc")
    ),
    "plant": ScenarioSpec(
        "plant step (drive+motor+ABA)", "call", "aba", _plant_scenario("euler", None)
    ),
    "plant_ideal": ScenarioSpec(
        "plant step (ideal drive, ABA)",
        "call",
        "aba",
        _plant_scenario("euler", "ideal"),
        default=False,
    ),
    "plant_rk4": ScenarioSpec(
        "plant step (motor, RK4: 4 ABA)",
        "call",
        "aba",
        _plant_scenario("rk4", None),
        default=False,
    ),
    "inner_step": ScenarioSpec("closed-loop inner step (bare)", "call", "rnea+aba", _inner_step),
    "closed_loop": ScenarioSpec("closed-loop step (simulate)", "trip", "rnea+aba", _closed_loop),
}
FLOORS = ("rnea", "aba")


def default_scenarios() -> tuple[str, ...]:
    return tuple(k for k, s in SCENARIOS.items() if s.default)


# ====================================================================== machine
def machine_info() -> dict[str, Any]:
    """Platform, CPU model, cores, versions and the environment that affects timing."""
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                if line.lower().startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = os.cpu_count() or 0
    try:
        load = [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        load = None
    env = {
        k: os.environ[k]
        for k in ("OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
        if k in os.environ
    }
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu": cpu or "unknown",
        "cores": os.cpu_count(),
        "usable_cores": usable,
        "python": platform.python_version(),
        "implementation": platform.python_implementation(),
        "numpy": np.__version__,
        "pinocchio": str(pin.__version__),
        "env": env,
        "load_average": load,
    }


# ====================================================================== measuring
@dataclass
class _Entry:
    robot: str
    name: str
    spec: ScenarioSpec
    item: Timed | Trip
    samples: list[float] = field(default_factory=list)  # per-call ns (batch means)
    round_median: dict[int, float] = field(default_factory=dict)  # round -> per-call ns
    trips: list[TripSample] = field(default_factory=list)


def _log(quiet: bool, msg: str) -> None:
    if not quiet:
        print(msg, file=sys.stderr, flush=True)


def _timer_overhead(batch: int, batches: int = 2000) -> float:
    """Per-call ns of an empty batch loop plus the timer (included in every figure)."""
    pc = time.perf_counter_ns

    def run(n: int) -> None:
        for _ in repeat(None, n):
            pass

    out = []
    for _ in range(batches):
        t0 = pc()
        run(batch)
        out.append((pc() - t0) / batch)
    return float(np.median(out))


def _trip_schedule(rounds: int, repeats: int) -> dict[int, int]:
    """round -> number of trips run in it, spread evenly."""
    sched: dict[int, int] = {}
    for i in range(repeats):
        r = min(rounds - 1, (i * rounds) // repeats + rounds // (2 * repeats))
        sched[r] = sched.get(r, 0) + 1
    return sched


def _measure(entries: list[_Entry], cfg: BenchConfig, quiet: bool) -> None:
    pc = time.perf_counter_ns
    b, block = cfg.batch, cfg.block
    _log(quiet, f"warming up {len(entries)} scenarios...")
    for e in entries:
        if isinstance(e.item, Trip):
            e.item.warm()
        else:
            e.item.reset()
            e.item.run(cfg.warmup)
    gc.collect()
    rounds = cfg.rounds
    sched = _trip_schedule(rounds, cfg.repeats)
    every = max(1, rounds // 10)
    t_start = time.perf_counter()
    for r in range(rounds):
        if r % every == 0:
            _log(quiet, f"round {r + 1}/{rounds} ({time.perf_counter() - t_start:.0f} s)")
        shift = r % len(entries)
        for e in entries[shift:] + entries[:shift]:
            item = e.item
            if isinstance(item, Trip):
                for _ in range(sched.get(r, 0)):
                    trip = item.run()
                    e.trips.append(trip)
                    if trip.steps:
                        e.round_median[r] = trip.wall_ns / trip.steps
                        e.samples.append(trip.wall_ns / trip.steps)
                continue
            item.reset()
            run = item.run
            run(b)  # re-warm after the other scenarios
            block_ns = []
            for _ in range(block):
                t0 = pc()
                run(b)
                t1 = pc()
                block_ns.append((t1 - t0) / b)
            e.samples.extend(block_ns)
            e.round_median[r] = float(np.median(block_ns))


def _stats(samples: Sequence[float]) -> dict[str, float | None]:
    if not len(samples):
        return {"median_us": None, "p95_us": None, "p99_us": None, "mean_us": None, "min_us": None}
    a = np.asarray(samples) / 1000.0
    p50, p95, p99 = np.percentile(a, [50, 95, 99])
    return {
        "median_us": float(p50),
        "p95_us": float(p95),
        "p99_us": float(p99),
        "mean_us": float(a.mean()),
        "min_us": float(a.min()),
    }


def _round_ratio(num: dict[int, float], dens: Sequence[dict[int, float]]) -> float | None:
    """Median over rounds of num / sum(dens), on the rounds where all were measured."""
    vals = []
    for r, x in num.items():
        if all(r in d for d in dens):
            vals.append(x / sum(d[r] for d in dens))
    return float(np.median(vals)) if vals else None


def _sig(x: float, digits: int = 5) -> float:
    return float(f"{x:.{digits}g}")


class _GcWatch:
    """Counts garbage collections per generation and the time spent in them."""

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

    def __enter__(self) -> _GcWatch:
        gc.callbacks.append(self)
        return self

    def __exit__(self, *exc: object) -> None:
        gc.callbacks.remove(self)

    def as_dict(self) -> dict[str, Any]:
        return {
            "collections": list(self.count),
            "ms": [x / 1e6 for x in self.ns],
            "total_ms": sum(self.ns) / 1e6,
        }


def _floor_now(item: Timed, cfg: BenchConfig) -> float:
    """Median per-call ns of one block of a floor, measured now."""
    pc = time.perf_counter_ns
    item.run(cfg.batch)
    out = []
    for _ in range(cfg.block):
        t0 = pc()
        item.run(cfg.batch)
        out.append((pc() - t0) / cfg.batch)
    return float(np.median(out))


def _paper_trip(
    rs: RobotSetup, cfg: BenchConfig, rnea: Timed, aba: Timed, quiet: bool
) -> dict[str, Any]:
    """The full 4 s paper trip, ``paper_trip_repeats`` times, each between floor blocks;
    garbage collections during each trip are counted and timed."""
    ctrl = SlidingModeCompensatedController(rs.nominal)
    plant = Plant(rs.true)
    settings = SimulationSettings(duration=PAPER_TRIP_DURATION, step=cfg.step)
    trips: list[dict[str, Any]] = []
    for i in range(cfg.paper_trip_repeats):
        _log(
            quiet,
            f"paper trip {i + 1}/{cfg.paper_trip_repeats}: {PAPER_TRIP_DURATION:g} s "
            f"at h = {cfg.step:g} s...",
        )
        fr, fa = _floor_now(rnea, cfg), _floor_now(aba, cfg)
        gc.collect()
        completed = True
        with _GcWatch() as watch:
            t0 = time.perf_counter()
            try:
                res = simulate(plant, ctrl, rs.reference, settings, q0=rs.q0)
                steps, l2 = res.metrics.steps, res.metrics.L2
            except SimulationDivergedError as exc:
                completed, l2 = False, float("nan")
                steps = exc.result.metrics.steps if exc.result is not None else 0
            wall = time.perf_counter() - t0
        fr, fa = 0.5 * (fr + _floor_now(rnea, cfg)), 0.5 * (fa + _floor_now(aba, cfg))
        per_step = wall / steps * 1e9 if steps else float("nan")
        trips.append(
            {
                "wall_s": wall,
                "steps": int(steps),
                "per_step_us": per_step / 1000.0,
                "rnea_us": fr / 1000.0,
                "aba_us": fa / 1000.0,
                "ratio_rnea_aba": per_step / (fr + fa),
                "gc": watch.as_dict(),
                "completed": completed,
                "L2": l2,
            }
        )
    walls = [t["wall_s"] for t in trips]
    wall = float(np.median(walls))
    done = all(t["completed"] for t in trips)
    _log(quiet, "paper trip memory: one more run in a fresh process...")
    return {
        "memory": _memory_in_subprocess(cfg.step, PAPER_TRIP_DURATION),
        "duration_s": PAPER_TRIP_DURATION,
        "step_s": cfg.step,
        "repeats": len(trips),
        "trips": trips,
        "wall_s": wall,
        "min_wall_s": float(min(walls)),
        "per_step_us": float(np.median([t["per_step_us"] for t in trips])),
        "ratio_rnea_aba": float(np.median([t["ratio_rnea_aba"] for t in trips])),
        "gc_ms": float(np.median([t["gc"]["total_ms"] for t in trips])),
        "real_time_factor": PAPER_TRIP_DURATION / wall,
        "faster_than_real_time": bool(done and wall < PAPER_TRIP_DURATION),
        "completed": done,
    }


def run_benchmark(cfg: BenchConfig, *, quiet: bool = True) -> dict[str, Any]:
    """Run the benchmark and return the report (JSON-friendly)."""
    names = list(cfg.scenarios) if cfg.scenarios else list(default_scenarios())
    unknown = [s for s in names if s not in SCENARIOS]
    if unknown:
        raise UnknownNameError(f"unknown scenarios {unknown}; known: {', '.join(SCENARIOS)}")
    names = [*FLOORS, *(s for s in names if s not in FLOORS)]
    if cfg.calls < 1 or cfg.batch < 1 or cfg.block < 1 or cfg.warmup < 0:
        raise SmcvelError("calls, batch and block must be >= 1 and warmup >= 0")
    if cfg.repeats < 1:
        raise SmcvelError("trip repeats must be >= 1")
    machine = machine_info()
    started = datetime.now(timezone.utc).isoformat(timespec="seconds")
    t_run = time.perf_counter()
    setups: list[RobotSetup] = []
    seen = set()
    for k, rname in enumerate(cfg.robots):
        _log(quiet, f"loading {rname}...")
        rs = load_robot(rname, seed=cfg.seed + k)
        if rs.name in seen:
            continue
        seen.add(rs.name)
        setups.append(rs)
    entries: list[_Entry] = []
    # interleave robots inside each round: scenario-major, robot-minor
    items: dict[tuple[str, str], Timed | Trip] = {}
    for rs in setups:
        for s in names:
            items[(rs.name, s)] = SCENARIOS[s].setup(rs, cfg)
    for s in names:
        for rs in setups:
            entries.append(_Entry(rs.name, s, SCENARIOS[s], items[(rs.name, s)]))
    overhead = _timer_overhead(cfg.batch)
    _measure(entries, cfg, quiet)
    overhead_end = _timer_overhead(cfg.batch)
    paper = None
    if cfg.paper_trip and cfg.paper_trip_repeats > 0 and "dd3dof" in {rs.name for rs in setups}:
        rs = next(rs for rs in setups if rs.name == "dd3dof")
        rnea_item, aba_item = items[("dd3dof", "rnea")], items[("dd3dof", "aba")]
        assert isinstance(rnea_item, Timed) and isinstance(aba_item, Timed)
        paper = _paper_trip(rs, cfg, rnea_item, aba_item, quiet=quiet)

    by_key = {(e.robot, e.name): e for e in entries}
    results = []
    for e in entries:
        floors = {f: by_key[(e.robot, f)].round_median for f in FLOORS}
        row: dict[str, Any] = {
            "robot": e.robot,
            "nv": next(rs.nv for rs in setups if rs.name == e.robot),
            "scenario": e.name,
            "label": e.spec.label,
            "kind": e.spec.kind,
            "floor": e.spec.floor,
            "samples": len(e.samples),
            "calls": len(e.samples) * cfg.batch
            if e.spec.kind != "trip"
            else sum(t.steps for t in e.trips),
            **_stats(e.samples),
            "ratio": {
                "rnea": _round_ratio(e.round_median, [floors["rnea"]]),
                "aba": _round_ratio(e.round_median, [floors["aba"]]),
                "rnea+aba": _round_ratio(e.round_median, [floors["rnea"], floors["aba"]]),
            },
            "round_median_us": [_sig(e.round_median[r] / 1000.0) for r in sorted(e.round_median)],
            **{k: v for k, v in e.item.info.items()},
        }
        if e.trips:
            per_trip = [t.wall_ns / t.steps / 1000.0 for t in e.trips if t.steps]
            chunks = _stats([x for t in e.trips for x in t.chunk_ns])
            row["trips"] = len(e.trips)
            row["trip_wall_per_step_us"] = [_sig(x) for x in per_trip]
            row["chunk"] = {"size": 4096, "count": sum(len(t.chunk_ns) for t in e.trips), **chunks}
            row["tail_ms"] = float(np.median([t.tail_ns for t in e.trips])) / 1e6
            row["all_trips_completed"] = all(t.completed for t in e.trips)
        results.append(row)

    savings = []
    for rs in setups:
        for kind in ("id", "smc"):
            kk, nk = (rs.name, f"{kind}_kernel"), (rs.name, f"{kind}_naive")
            if kk in by_key and nk in by_key:
                savings.append(
                    {
                        "robot": rs.name,
                        "law": kind.upper(),
                        "naive_over_kernel": _round_ratio(
                            by_key[nk].round_median, [by_key[kk].round_median]
                        ),
                    }
                )

    report = {
        "format": REPORT_FORMAT,
        "created": started,
        "elapsed_s": time.perf_counter() - t_run,
        "machine": machine,
        "load_average_end": machine_info()["load_average"],
        "config": {
            **asdict(cfg),
            "rounds": cfg.rounds,
            "trip_repeats": cfg.repeats,
            "scenarios": names,
        },
        "timer_overhead_us": {"start": overhead / 1000.0, "end": overhead_end / 1000.0},
        "robots": {
            rs.name: {
                "nv": rs.nv,
                "load_time_s": rs.load_time,
                "plant": {"inertia_scale": PLANT_INERTIA_SCALE, "payload_kg": PLANT_PAYLOAD},
                "reference": rs.reference.describe(),
            }
            for rs in setups
        },
        "results": results,
        "savings": savings,
        "paper_trip": paper,
    }
    report["targets"] = evaluate_targets(report)
    return report


def _find(report: dict[str, Any], robot: str, scenario: str) -> dict[str, Any] | None:
    for r in report.get("results", []):
        if r["robot"] == robot and r["scenario"] == scenario:
            return dict(r)
    return None


def evaluate_targets(report: dict[str, Any]) -> list[dict[str, Any]]:
    """Where this run lands against the issue's targets (measured facts, not asserts)."""
    out: list[dict[str, Any]] = []
    h_us = report["config"]["step"] * 1e6
    for robot in report["robots"]:
        smc = _find(report, robot, "smc_kernel")
        loop = _find(report, robot, "closed_loop")
        inner = _find(report, robot, "inner_step")

        def add(
            name: str,
            text: str,
            value: float | None,
            limit: float,
            unit: str,
            strict: bool = False,
            robot: str = robot,
        ) -> None:
            met = None if value is None else bool(value < limit if strict else value <= limit)
            out.append(
                {
                    "robot": robot,
                    "target": name,
                    "description": text,
                    "value": value,
                    "limit": limit,
                    "unit": unit,
                    "met": met,
                }
            )

        add(
            "smc_step_over_rnea",
            "SMC controller step / rnea",
            smc["ratio"]["rnea"] if smc else None,
            SMC_TARGET,
            "x",
        )
        add(
            "closed_loop_over_rnea_aba",
            "closed-loop step (simulate) / (rnea + aba)",
            loop["ratio"]["rnea+aba"] if loop else None,
            LOOP_TARGET,
            "x",
        )
        add(
            "inner_step_over_rnea_aba",
            "bare inner step / (rnea + aba) (for reference)",
            inner["ratio"]["rnea+aba"] if inner else None,
            LOOP_TARGET,
            "x",
        )
        trip_step = loop["median_us"] if loop else None
        dur = report["config"]["trip_duration"]
        add(
            "real_time",
            f"closed-loop step ({dur:g} s trips) < h = {h_us:g} us (real time)",
            trip_step,
            h_us,
            "us",
            strict=True,
        )
    paper = report.get("paper_trip")
    if paper:
        out.append(
            {
                "robot": "dd3dof",
                "target": "paper_trip_over_rnea_aba",
                "description": f"{PAPER_TRIP_DURATION:g} s paper trip step / (rnea + aba)",
                "value": paper["ratio_rnea_aba"],
                "limit": LOOP_TARGET,
                "unit": "x",
                "met": bool(paper["ratio_rnea_aba"] <= LOOP_TARGET),
            }
        )
        out.append(
            {
                "robot": "dd3dof",
                "target": "paper_trip_real_time",
                "description": f"{PAPER_TRIP_DURATION:g} s paper trip faster than real "
                f"time: median wall of {paper['repeats']} runs",
                "value": paper["wall_s"],
                "limit": PAPER_TRIP_DURATION,
                "unit": "s",
                "met": paper["faster_than_real_time"],
            }
        )
    return out


def _peak_rss_bytes() -> float:
    """This process's peak resident set size: VmHWM of /proc/self/status (Linux), else
    ru_maxrss (which on Linux would include the parent's peak: it survives fork and exec)."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) * 1024.0  # kB
    except OSError:
        pass
    import resource

    scale = 1.0 if sys.platform == "darwin" else 1024.0  # ru_maxrss: bytes on macOS, else KiB
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale


def memory_probe(step: float = 1e-5, duration: float = PAPER_TRIP_DURATION) -> dict[str, Any]:
    """Peak resident memory of one paper trip (SMC), in this process: the peak RSS before
    the trip (after set-up and a short warm-up trip) and after it.

    Meant to run in a fresh process (:func:`_memory_in_subprocess`), where nothing before
    has set a higher peak. Also returns the size of the log's arrays and its rows.
    """
    from .experiments import PaperExperiment

    exp = PaperExperiment(step=step, duration=duration)
    nominal = exp.nominal()
    plant, ctrl = exp.plant(nominal), exp.controller("smc", nominal)
    simulate(plant, ctrl, PaperReference(), exp.replace(duration=100 * step).settings())
    gc.collect()
    before = _peak_rss_bytes()
    res = simulate(plant, ctrl, PaperReference(), exp.settings())
    after = _peak_rss_bytes()
    log = res.log
    arrays = [log.t, *(getattr(log, f) for f in LOG_FIELDS), *log.signals.values()]
    mb = 1.0 / 2**20
    return {
        "rss_before_mb": before * mb,
        "peak_rss_mb": after * mb,
        "peak_growth_mb": (after - before) * mb,
        "log_mb": sum(a.nbytes for a in arrays) * mb,
        "log_rows": len(log),
        "steps": res.metrics.steps,
    }


def _memory_in_subprocess(step: float, duration: float) -> dict[str, Any]:
    """:func:`memory_probe` in a fresh interpreter; an ``error`` entry if that fails."""
    code = (
        "import json, sys; from smcvel_pin.benchmarks import memory_probe; "
        "print(json.dumps(memory_probe(float(sys.argv[1]), float(sys.argv[2]))))"
    )
    try:
        proc = subprocess.run(
            [sys.executable, "-c", code, repr(step), repr(duration)],
            capture_output=True,
            text=True,
            timeout=600,
            check=False,
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return {"error": f"the memory probe did not run: {exc}"}
    if proc.returncode != 0:
        tail = proc.stderr.strip().splitlines()[-1:] or ["no message"]
        return {"error": f"the memory probe failed (exit {proc.returncode}): {tail[0]}"}
    out: dict[str, Any] = json.loads(proc.stdout.strip().splitlines()[-1])
    return out


# ====================================================================== output
def _f(x: float | None, fmt: str = ".2f") -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def format_report(report: dict[str, Any]) -> str:
    """The readable table: machine header, per-call figures and ratios, targets."""
    m, c = report["machine"], report["config"]
    env = " ".join(f"{k}={v}" for k, v in m.get("env", {}).items())
    lines = [
        "smcvel-pin bench: per-call compute time [us], ratios to the floors of the same round",
        f"machine: {m['cpu']}, {m['cores']} cores ({m['usable_cores']} usable), {m['platform']}",
        f"         Python {m['python']}, numpy {m['numpy']}, pinocchio {m['pinocchio']}"
        + (f", {env}" if env else ""),
        f"         load average {m.get('load_average')} at start, "
        f"{report.get('load_average_end')} at end",
        f"run:     {report['created']}, {report['elapsed_s']:.0f} s; per scenario {c['rounds']} "
        f"rounds x {c['block']} batches x {c['batch']} calls (>= {c['calls']}),",
        f"         warm-up {c['warmup']} calls; timer+loop overhead "
        f"{report['timer_overhead_us']['start'] * 1000:.0f} ns/call (included in all figures)",
        f"         closed loop: simulate() of the SMC loop, {c['trip_repeats']} trips of "
        f"{c['trip_duration']:g} s at h = {c['step']:g} s (figures: wall time / steps per trip)",
        "",
    ]
    if c["calls"] < MEASUREMENT_CALLS:
        lines[-1:-1] = [
            f"NOTE: {c['calls']} calls per scenario (fewer than {MEASUREMENT_CALLS}, e.g. "
            "--quick): a smoke test of the instrument, not a measurement; short trips are "
            "dominated by their set-up."
        ]
    head = (
        f"{'robot':<7} {'nv':>2}  {'scenario':<31} {'median':>7} {'p95':>7} {'p99':>7}"
        f"  {'x rnea':>6} {'x aba':>6} {'x(r+a)':>6}"
    )
    lines += [head, "-" * len(head)]
    last = None
    for r in sorted(report["results"], key=lambda r: list(report["robots"]).index(r["robot"])):
        if last is not None and r["robot"] != last:
            lines.append("")
        last = r["robot"]
        ra = r["ratio"]
        lines.append(
            f"{r['robot']:<7} {r['nv']:>2}  {r['label']:<31} {_f(r['median_us']):>7} "
            f"{_f(r['p95_us']):>7} {_f(r['p99_us']):>7}  {_f(ra['rnea']):>6} {_f(ra['aba']):>6} "
            f"{_f(ra['rnea+aba']):>6}"
        )
    if report.get("savings"):
        lines += ["", "naive baseline / kernel (same law; median of per-round ratios):"]
        lines += [
            f"  {s['robot']:<7} {s['law']:<3} {_f(s['naive_over_kernel'])}x"
            for s in report["savings"]
        ]
    loops = [r for r in report["results"] if r.get("trips")]
    if loops:
        lines += [
            "",
            "closed-loop trips (simulate), wall time per step [us] of whole trips and "
            "of 4096-step chunks;",
            "tail = after the last chunk (final row, log):",
        ]
        for r in loops:
            ch = r["chunk"]
            lines.append(
                f"  {r['robot']:<7} trips: median {_f(r['median_us'])} (min {_f(r['min_us'])}, "
                f"{r['trips']} trips); chunks: median {_f(ch['median_us'])}, p95 "
                f"{_f(ch['p95_us'])}, p99 {_f(ch['p99_us'])} ({ch['count']}); tail "
                f"{_f(r['tail_ms'])} ms" + ("" if r["all_trips_completed"] else "; a trip DIVERGED")
            )
    p = report.get("paper_trip")
    if p:
        walls = ", ".join(f"{t['wall_s']:.2f}" for t in p["trips"])
        lines += [
            "",
            f"paper trip (dd3dof, SMC, {p['duration_s']:g} s at h = {p['step_s']:g} s, "
            f"{p['trips'][0]['steps']} steps), {p['repeats']} runs: wall median "
            f"{p['wall_s']:.2f} s ({walls}),",
            f"  {_f(p['per_step_us'])} us/step = {_f(p['ratio_rnea_aba'])} x (rnea + aba) "
            f"measured around each run; real-time factor {_f(p['real_time_factor'])}; "
            f"garbage collection {_f(p['gc_ms'], '.0f')} ms per run"
            + ("" if p["completed"] else "; a run DIVERGED"),
        ]
        mem = p.get("memory") or {}
        if "error" in mem:
            lines.append(f"  memory: {mem['error']}")
        elif mem:
            lines.append(
                f"  memory (one more run, fresh process): peak RSS "
                f"{_f(mem['rss_before_mb'], '.1f')} -> {_f(mem['peak_rss_mb'], '.1f')} MB, "
                f"+{_f(mem['peak_growth_mb'], '.1f')} MB "
                f"over the trip; its log {_f(mem['log_mb'], '.1f')} MB ({mem['log_rows']} rows)"
            )
    lines += ["", "targets (this run):"]
    for t in report["targets"]:
        mark = {True: "met    ", False: "NOT met", None: "n/a    "}[t["met"]]
        op = "<" if t["unit"] in ("us", "s") else "<="
        unit = "" if t["unit"] == "x" else " " + t["unit"]
        lines.append(
            f"  [{mark}] {t['robot']:<7} {t['description']}: "
            f"{_f(t['value'])} {op} {t['limit']:g}{unit}"
        )
    return "\n".join(lines)


def format_comparison(new: dict[str, Any], old: dict[str, Any], old_name: str = "old") -> str:
    """new/old ratios of the median per-call time and of the ratio to the primary floor."""
    lines = [
        f"comparison with {old_name} (created {old.get('created', '?')}, "
        f"cpu {old.get('machine', {}).get('cpu', '?')}): new/old",
    ]
    head = (
        f"{'robot':<7} {'scenario':<31} {'old us':>8} {'new us':>8} {'new/old':>7}"
        f"  {'floor':>8} {'x floor new/old':>15}"
    )
    lines += [head, "-" * len(head)]
    found = 0
    for r in new["results"]:
        o = _find(old, r["robot"], r["scenario"])
        if o is None:
            continue
        found += 1
        fl = r["floor"]
        rn, ro = r["ratio"].get(fl), o.get("ratio", {}).get(fl)
        t_ratio = r["median_us"] / o["median_us"] if r["median_us"] and o.get("median_us") else None
        f_ratio = rn / ro if rn and ro else None
        lines.append(
            f"{r['robot']:<7} {r['label']:<31} {_f(o.get('median_us')):>8} "
            f"{_f(r['median_us']):>8} {_f(t_ratio):>7}  {fl:>8} {_f(f_ratio):>15}"
        )
    if not found:
        lines.append("(no scenario in common)")
    return "\n".join(lines)


# ====================================================================== command line
def add_bench_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the options of ``smcvel-pin bench`` (destinations are prefixed ``bench_``)."""
    d = BenchConfig()
    parser.add_argument(
        "--robots",
        dest="bench_robots",
        nargs="+",
        metavar="NAME",
        default=None,
        help=f"robots, space- or comma-separated (default: {','.join(DEFAULT_ROBOTS)}; "
        f"known: {', '.join((*PAPER_ARM_NAMES, *example_robot_names()))})",
    )
    parser.add_argument(
        "--scenarios",
        dest="bench_scenarios",
        nargs="+",
        metavar="NAME",
        default=None,
        help="scenarios (default: all default ones; the rnea and aba floors are always run); "
        "see --list",
    )
    parser.add_argument(
        "--calls",
        dest="bench_calls",
        metavar="N",
        type=int,
        default=None,
        help=f"calls timed per scenario, at least (default {d.calls})",
    )
    parser.add_argument(
        "--batch",
        dest="bench_batch",
        metavar="N",
        type=int,
        default=None,
        help=f"calls per timed batch (default {d.batch})",
    )
    parser.add_argument(
        "--block",
        dest="bench_block",
        metavar="N",
        type=int,
        default=None,
        help=f"batches per scenario per round (default {d.block})",
    )
    parser.add_argument(
        "--warmup",
        dest="bench_warmup",
        metavar="N",
        type=int,
        default=None,
        help=f"untimed warm-up calls per scenario (default {d.warmup})",
    )
    parser.add_argument(
        "--step",
        dest="bench_step",
        metavar="H",
        type=float,
        default=None,
        help=f"integration step h [s] (default {d.step:g})",
    )
    parser.add_argument(
        "--trip-duration",
        dest="bench_trip_duration",
        metavar="T",
        type=float,
        default=None,
        help=f"simulated time of one closed-loop trip [s] (default {d.trip_duration:g})",
    )
    parser.add_argument(
        "--trip-repeats",
        dest="bench_trip_repeats",
        metavar="N",
        type=int,
        default=None,
        help="closed-loop trips per robot (default: enough for --calls steps, at least 10)",
    )
    parser.add_argument(
        "--paper-trip",
        dest="bench_paper_trip",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="also time the full 4 s paper trip (default: on, off with --quick)",
    )
    parser.add_argument(
        "--paper-trip-repeats",
        dest="bench_paper_trip_repeats",
        metavar="N",
        type=int,
        default=None,
        help=f"runs of the paper trip (default {d.paper_trip_repeats})",
    )
    parser.add_argument(
        "--seed",
        dest="bench_seed",
        metavar="N",
        type=int,
        default=None,
        help="seed of the random states",
    )
    parser.add_argument(
        "--json",
        dest="bench_json",
        metavar="FILE",
        default=None,
        help="write the report as JSON (atomically)",
    )
    parser.add_argument(
        "--compare",
        dest="bench_compare",
        metavar="OLD.json",
        default=None,
        help="print new/old ratios against an earlier --json report",
    )
    parser.add_argument(
        "--quick",
        dest="bench_quick",
        action="store_true",
        help="tiny configuration (paper arm, a few hundred calls): a smoke test, not a measurement",
    )
    parser.add_argument(
        "--quiet", dest="bench_quiet", action="store_true", help="no progress messages on stderr"
    )
    parser.add_argument(
        "--list", dest="bench_list", action="store_true", help="list the scenarios and exit"
    )
    return parser


def _split(values: Sequence[str] | None) -> tuple[str, ...] | None:
    if values is None:
        return None
    return tuple(x for v in values for x in v.split(",") if x)


def config_from_args(args: argparse.Namespace) -> BenchConfig:
    """The :class:`BenchConfig` of parsed options (--quick first, explicit options win)."""
    base: dict[str, Any] = dict(QUICK) if getattr(args, "bench_quick", False) else {}
    opts = {
        "robots": _split(getattr(args, "bench_robots", None)),
        "scenarios": _split(getattr(args, "bench_scenarios", None)),
        "calls": getattr(args, "bench_calls", None),
        "batch": getattr(args, "bench_batch", None),
        "block": getattr(args, "bench_block", None),
        "warmup": getattr(args, "bench_warmup", None),
        "step": getattr(args, "bench_step", None),
        "trip_duration": getattr(args, "bench_trip_duration", None),
        "trip_repeats": getattr(args, "bench_trip_repeats", None),
        "paper_trip": getattr(args, "bench_paper_trip", None),
        "paper_trip_repeats": getattr(args, "bench_paper_trip_repeats", None),
        "seed": getattr(args, "bench_seed", None),
    }
    base.update({k: v for k, v in opts.items() if v is not None})
    return BenchConfig(**base)


def run_bench(args: argparse.Namespace) -> int:
    """Run ``smcvel-pin bench`` with parsed options; print the table; 0 on success.

    Exit status 2 for bad options or an unreadable --compare file (the targets do not
    change the status: they are reported, not asserted).
    """
    if getattr(args, "bench_list", False):
        for name, s in SCENARIOS.items():
            flag = "" if s.default else "  (not run by default)"
            print(f"{name:<12} {s.kind:<6} vs {s.floor:<9} {s.label}{flag}")
        return 0
    try:
        cfg = config_from_args(args)
    except (TypeError, ValueError) as exc:
        print(f"smcvel-pin bench: {exc}", file=sys.stderr)
        return 2
    old = None
    compare = getattr(args, "bench_compare", None)
    if compare:
        try:
            with open(compare, encoding="utf-8") as f:
                old = json.load(f)
            if old.get("format") != REPORT_FORMAT:
                raise ValueError(f"not a {REPORT_FORMAT!r} report")
        except (OSError, ValueError) as exc:
            print(f"smcvel-pin bench: --compare {compare}: {exc}", file=sys.stderr)
            return 2
    try:
        report = run_benchmark(cfg, quiet=getattr(args, "bench_quiet", False))
    except SmcvelError as exc:
        print(f"smcvel-pin bench: {exc}", file=sys.stderr)
        return 2
    print(format_report(report))
    if old is not None:
        print()
        print(format_comparison(report, old, str(compare)))
    out = getattr(args, "bench_json", None)
    if out:
        path = write_json(out, report)
        print(f"\nJSON report: {Path(path)}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``benchmarks/step_time.py``."""
    parser = argparse.ArgumentParser(
        prog="step_time.py",
        description="Per-step compute time of the ID and SMC controllers, the plant and the "
        "closed loop, as ratios to bare rnea/aba calls measured in the same run.",
    )
    add_bench_arguments(parser)
    return run_bench(parser.parse_args(argv))


__all__ = [
    "DEFAULT_ROBOTS",
    "QUICK",
    "SCENARIOS",
    "BenchConfig",
    "NaiveController",
    "ScenarioSpec",
    "Timed",
    "Trip",
    "add_bench_arguments",
    "check_naive",
    "evaluate_targets",
    "format_comparison",
    "format_report",
    "load_robot",
    "machine_info",
    "main",
    "run_bench",
    "run_benchmark",
]
