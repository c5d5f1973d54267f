"""The native closed loop: :func:`~smcvel_pin.sim.loop.simulate` in C++ on Pinocchio.

``simulate(..., loop="auto" | "native" | "hybrid" | "python")`` picks the loop. The native one
(the compiled extension ``smcvel_pin._native``, sources in ``cpp/``) runs the hot loop of
each chunk of steps in C++: sensors, controller (its law and one RNEA on the nominal
model), drive, motor (the exact current update), ABA on the true plant and the
integrator (semi-implicit Euler or RK4), with the controller period, the log rows at the
log rate and the per-step records. The rest stays in Python and is *the same code* as the
Python path (the run's :class:`~smcvel_pin.sim.record.RunRecord`): the validation before
the run, the reference tabulated at every step of a chunk (eq. 58 needs every step), the
sensors' noise samples, the checks on the records (non-finite values, the runaway
limits), the metrics and the log. So a native
run ends with the same typed error, time, joint and partial log as a Python run, its log
has the same columns and memory, and Ctrl-C stops it between two chunks.

What runs natively (:func:`supports` says why not otherwise): the plant
(:class:`~smcvel_pin.sim.plant.Plant`: every drive, voltage limit, joint friction and
integrator), every :class:`~smcvel_pin.sim.sensing.Sensing`, any reference (Python
tabulates it), and the built-in controllers by exact type: inverse dynamics (also the
oracle, on the true model), SMC (both laws, every φ, β on the error or the velocity),
PI + gravity, boundary-layer SMC, super-twisting, time-delay estimation and the constant
command; and a user's law compiled by numba (:class:`~smcvel_pin.control.CompiledLaw`,
``cpp/compiled_law.hpp``, its spec a :class:`~smcvel_pin.control.compiled.CompiledLawSpec`).
A subclass or a user's own controller runs on the Python path, which stays the readable
reference, or with ``loop="hybrid"`` (:class:`HybridLoop`) inside the C++ loop: its Python
``step`` is called from C++ every control period (``cpp/python_controller.hpp``) through
the Python loop's own :func:`~smcvel_pin.sim.python_loop.call_controller`. Each
C++ law mirrors its Python ``step()`` operation for operation, with the constants the
Python controller computed in ``reset()``: its ``constants``, a frozen dataclass that a C++
struct of the same name mirrors field by field (:mod:`smcvel_pin.sim.native_specs`), as the
plant's :class:`~smcvel_pin.sim.plant.PlantSpec` and the sensors'
:class:`~smcvel_pin.sim.sensing.SensorSpec` are; with no FMA contraction
and Pinocchio's rnea/aba bit-identical to Python's, a native run gives the Python path's
numbers bit for bit (``tests/native``).

The extension is built by ``pip install`` (scikit-build-core, nanobind, header-only
Pinocchio). Without a C++ compiler the install still succeeds: :func:`available` is then
False, :func:`unavailable_reason` says why, and ``loop="auto"`` runs the Python loop.
``SMCVEL_NATIVE=0`` in the environment turns the native loop off at run time.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, NoReturn

import numpy as np

from ..control import Controller
from ..control.base import step_function
from ..control.compiled import CompiledLaw
from ..exceptions import NativeUnavailableError
from .checks import _Crash
from .native_specs import JOINT_TYPE_CODES, NATIVE_CONTROLLERS, model_arrays, to_native
from .plant import Plant
from .python_loop import call_controller
from .record import ROW_FIELDS, ChunkRecords, LogPart, RunRecord, signal_arrays
from .references import Reference
from .sensing import Sensing, SensorSpec, noise_samples
from .settings import SimulationSettings


def _load() -> tuple[Any, str | None]:
    if os.environ.get("SMCVEL_NATIVE", "").strip().lower() in ("0", "off", "false", "no"):
        return None, "turned off by SMCVEL_NATIVE=0 in the environment"
    name = f"{__package__.rpartition('.')[0]}._native"
    if importlib.util.find_spec(name) is None:
        return None, (
            "the extension smcvel_pin._native was not built (no C++ compiler at install "
            "time, or SMCVEL_NATIVE=OFF): install a C++ compiler and reinstall "
            "(pip install -e .) to turn it on"
        )
    try:
        return importlib.import_module(name), None
    except ImportError as exc:  # built, but it does not load here
        return None, f"the extension smcvel_pin._native does not load: {exc}"


_native, _REASON = _load()


def available() -> bool:
    """True when the native loop is built and loads (see :func:`unavailable_reason`)."""
    return _native is not None


def unavailable_reason() -> str | None:
    """Why the native loop is off, or None when it is on."""
    return _REASON


def build_info() -> dict[str, Any] | None:
    """Versions and compiler flags of the native module (None when it is off)."""
    return None if _native is None else dict(_native.build_info())


def describe() -> str:
    """One line for ``smcvel-pin info``: the native loop on (with its build) or off (why)."""
    if _native is None:
        return f"native closed loop: off ({_REASON}); simulate() runs its Python loop"
    info = build_info() or {}
    flags = " ".join(str(info.get("cxx_flags", "")).split())
    return (
        f"native closed loop: on (Pinocchio {info.get('pinocchio_version')} header-only, "
        f"Eigen {info.get('eigen_version')}, nanobind {info.get('nanobind_version')}, "
        f"g++ {str(info.get('compiler', '')).split()[0]}, {flags})"
    )


# ---------------------------------------------------------------------------- the model
def native_model(model: Any) -> Any:
    """``smcvel_pin._native.Model`` rebuilt from a ``pinocchio.Model``."""
    if _native is None:
        raise NativeUnavailableError(f"the native loop is off: {_REASON}")
    return _native.Model(**model_arrays(model))


# ---------------------------------------------------------------------------- selection
def supports(
    plant: Any,
    controller: Any,
    reference: Any = None,
    sensing: Any = None,
    settings: Any = None,
    *,
    python_controller: bool = False,
) -> str | None:
    """None when this run can go native, else the reason (naming the part) it cannot.

    Every reference (tabulated by Python), every :class:`~smcvel_pin.sim.sensing.Sensing`
    and every :class:`~smcvel_pin.sim.settings.SimulationSettings` runs natively; the plant
    must be a :class:`~smcvel_pin.sim.plant.Plant` and the controller one of the built-in
    ones (:data:`NATIVE_CONTROLLERS`), by exact type: a subclass may change the law, or a
    :class:`~smcvel_pin.control.CompiledLaw` that numba compiles here. With
    ``python_controller`` (the hybrid loop) any :class:`~smcvel_pin.control.Controller`
    does: its Python step is called from C++.
    """
    if _native is None:
        return f"the native loop is off: {_REASON}"
    if type(plant) is not Plant:
        return f"the plant is a {type(plant).__name__}: only smcvel_pin.sim.Plant runs natively"
    if python_controller:
        if not isinstance(controller, Controller):
            return f"the controller is a {type(controller).__name__}, not a Controller"
    elif isinstance(controller, CompiledLaw):  # a user's law compiled by numba
        reason = controller.native_unavailable()
        if reason is not None:
            return reason
    else:
        kind = NATIVE_CONTROLLERS.get(type(controller))
        if kind is None:
            return (
                f"the controller is a {type(controller).__name__}: it has no native form (the "
                "built-in ones are " + ", ".join(c.__name__ for c in NATIVE_CONTROLLERS) + "; a "
                "subclass or a user's controller runs on the Python path, or with "
                "loop='hybrid' on the native plant)"
            )
        replaced = [m for m in ("step", "compute", "signals") if m in vars(controller)]
        if replaced:
            return f"the controller's {replaced[0]}() was replaced on the instance"
    for what, value, kind_ in (
        ("reference", reference, Reference),
        ("sensing", sensing, Sensing),
        ("settings", settings, SimulationSettings),
    ):
        if value is not None and not isinstance(value, kind_):
            return f"the {what} is a {type(value).__name__}, not a {kind_.__name__}"
    models = [plant.robot.model]
    robot = None if python_controller else getattr(controller, "robot", None)
    if robot is not None:
        models.append(robot.model)
    for model in models:
        try:
            for i in range(1, model.njoints):
                name = model.joints[i].shortname()
                if name not in JOINT_TYPE_CODES:
                    raise NativeUnavailableError(
                        f"joint {i} ({model.names[i]!r}) of model {model.name!r} is a {name}"
                    )
        except NativeUnavailableError as exc:
            return f"{exc}: the native loop rebuilds revolute and prismatic joints only"
    return None


def native_law(controller: Any) -> tuple[tuple[str, ...], bool]:
    """The signal names of a controller's native law, in the order C++ logs them, and
    whether it evaluates its nominal model: a built-in's (:data:`NATIVE_CONTROLLERS`) or a
    compiled law's own."""
    if isinstance(controller, CompiledLaw):
        return controller.signal_names, controller.robot is not None
    return NATIVE_CONTROLLERS[type(controller)]


# ---------------------------------------------------------------------------- the loops
def _idle_cpu() -> bool:
    """Whether a CPU of this process is likely idle (the 1-minute load average is below
    the usable CPUs less one)."""
    try:
        cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
        return os.getloadavg()[0] < (cpus or 1) - 1
    except (OSError, AttributeError):
        return False


class NativeLoop:
    """A run whose chunks of steps run in C++ (``loop="native"``, see the module docstring).

    Everything but the hot loop is the run record's (:class:`~smcvel_pin.sim.record.RunRecord`):
    the reference table of a chunk, the checks, the metrics and the log; the noise samples
    are drawn here as the Python loop draws them. The state (plant, controller, sensors,
    Pinocchio's data) lives in C++ between chunks. A chunk is :meth:`begin` (the Python
    work before the C++ steps), the C++ steps (one run: :meth:`chunk_steps`; many:
    :func:`~smcvel_pin.sim.batch.simulate_batch` steps the begun chunks of many runs on
    threads), then :meth:`end`.
    """

    name = "native"
    #: tabulate the next chunk's reference while C++ steps this one (chunk_steps): None
    #: decides per run, on when a CPU is idle (the load average below the usable CPUs
    #: less one; on a busy machine the second thread only competes: measured 15 % slower)
    prefetch: bool | None = None

    def __init__(self, record: RunRecord, chunk: int) -> None:
        if _native is None:
            raise NativeUnavailableError(f"the native loop is off: {_REASON}")
        self.record, self.chunk = record, chunk
        plant, settings, sensing = record.plant, record.settings, record.sensing
        self.n = n = record.n
        self.rng = np.random.default_rng(settings.seed)
        truth = native_model(plant.robot.model)
        sensor = None
        if not sensing.ideal:
            spec = SensorSpec.of(sensing, settings.control_every * settings.step)
            sensor = to_native(spec, _native)
        self.native = _native.Run(
            truth,
            self.nominal(truth),
            plant=to_native(plant.constants, _native),
            q0=np.array(plant.q, dtype=float),
            v0=np.array(plant.v, dtype=float),
            i0=np.array(plant.i, dtype=float),
            control_every=settings.control_every,
            log_every=settings.log_every,
            sensor=sensor,
            **self.controller_args(),
        )
        self.columns = int(self.native.log_columns)
        self._rec = np.empty(4 * chunk * n)
        self._us = np.empty(chunk * n)
        self._no_noise = np.zeros((0, 2 * n))
        self.begun: tuple[Any, ...] | None = None
        #: the next chunk's (k0, k1) and its reference table, being made (chunk_steps)
        self.ahead: tuple[tuple[int, int], Future[np.ndarray | None]] | None = None
        self.pool: ThreadPoolExecutor | None = None
        self.ahead_on = self.prefetch if self.prefetch is not None else _idle_cpu()

    def nominal(self, truth: Any) -> Any:
        """The controller's nominal native model (None: it has none)."""
        controller = self.record.controller
        robot = getattr(controller, "robot", None)
        if robot is None or native_law(controller)[1] is False:
            return None
        if robot.model is self.record.plant.robot.model:  # the oracle: the same model
            return truth
        return native_model(robot.model)

    def controller_args(self) -> dict[str, Any]:
        """The controller's arguments of ``_native.Run``: its spec (its ``constants``)."""
        return {"controller": to_native(self.record.controller.constants, _native)}

    def begin(self, k0: int, k1: int, table: np.ndarray | None = None) -> tuple[Any, ...]:
        """The Python work of a chunk before its C++ steps: the reference table (``table``:
        already made, a batch's), one row per control instant, the noise samples, the
        arrays the C++ steps fill; the arguments of ``_native.Run.chunk``."""
        rec = self.record
        n, N, D = self.n, rec.settings.control_every, rec.settings.log_every
        B = k1 - k0
        tab = rec.reference_table(k0, k1, self.chunk_steps, table=table)
        first_ctrl = -(-k0 // N) * N
        ctrl_idx = np.arange(first_ctrl - k0, B, N)
        # one row per control instant (N = 1: every row but the last, a view)
        ref_rows = tab[:B] if N == 1 else tab[ctrl_idx]
        ref_rows = np.ascontiguousarray(ref_rows.reshape(-1, 3 * n))
        noise = self._no_noise
        if rec.sensing.noisy:
            noise = noise_samples(rec.sensing, self.rng, len(ctrl_idx), n)
        first_log = -(-k0 // D) * D
        rec.row_ref.append(tab[np.arange(first_log - k0, B, D)])
        rows = len(range(first_log, k1, D))
        # q, q̇ after each step, V, ī over it; the command of each control step. The
        # buffers are reused chunk after chunk: what is kept of them is copied
        rec_ = self._rec[: 4 * B * n].reshape(4, B, n)
        us = self._us[: len(ctrl_idx) * n].reshape(-1, n)
        # t = inf marks the rows a chunk stopped by a controller's error did not reach
        log_t, log = np.full(rows, np.inf), np.empty((rows, self.columns, n))
        self.begun = (k0, tab, ctrl_idx, rec_, us, log_t, log)
        return (k0, k1, ref_rows, noise, rec_, us, log_t, log)

    def end(self) -> None:
        """The chunk's records to the run record (checks, metrics, log rows)."""
        assert self.begun is not None
        k0, tab, ctrl_idx, rec_, us, log_t, log = self.begun
        self.begun = None
        self.rows_to_record(log_t, log)
        qs, vs, Vs, cs = rec_
        self.record.fold(ChunkRecords(k0, tab, qs, vs, Vs, cs, us, ctrl_idx))

    def chunk_steps(self, k0: int, k1: int) -> None:
        """Steps k0 .. k1-1 in C++, then the run record's checks and metrics. While C++
        steps (the GIL released), another thread tabulates the reference of the next chunk
        (what :meth:`begin` then takes): the largest part of the Python work of a chunk
        runs beside the C++ steps instead of between them."""
        table = None
        if self.ahead is not None and self.ahead[0] == (k0, k1):
            table = self.ahead[1].result()
        self.ahead = None
        args = self.begin(k0, k1, table=table)
        K = self.record.settings.n_steps
        if self.ahead_on and self.name == "native" and k1 - k0 == self.chunk and k1 < K:
            if self.pool is None:
                self.pool = ThreadPoolExecutor(1, thread_name_prefix="smcvel-reference")
            after = (k1, min(K, k1 + self.chunk))
            psi0 = self.begun[1][-1, 2] if self.begun is not None else None
            self.ahead = (after, self.pool.submit(self.tabulate, *after, psi0))
        try:
            self.native.chunk(*args)
        except _Crash as crash:  # a Python controller's error (hybrid), at failed_step
            self.crashed(crash)
        self.end()

    def crashed(self, crash: _Crash) -> NoReturn:
        """The chunk stopped at ``failed_step`` by a controller's typed error (a Python
        controller's, or a compiled law's error callback): the rows and steps before it
        to the run record, which raises the error."""
        assert self.begun is not None
        k0, tab, ctrl_idx, rec_, us, log_t, log = self.begun
        self.begun = None
        self.rows_to_record(log_t, log)
        k = int(self.native.failed_step)
        m = k - k0  # the steps before it were recorded
        partial = ChunkRecords(
            k0, tab, rec_[0, :m], rec_[1, :m], rec_[2, :m], rec_[3, :m], us, ctrl_idx
        )
        self.record.stop_at(partial, k, crash)

    def tabulate(self, k0: int, k1: int, psi0: np.ndarray) -> np.ndarray | None:
        """The reference's table at steps k0 .. k1 from ψ_d(t_k0) = psi0 (None when it
        fails: :meth:`begin` then makes it again, and reports where it fails)."""
        h = self.record.settings.step
        try:
            return np.asarray(self.record.reference.table(np.arange(k0, k1 + 1) * h, psi0=psi0))
        except Exception:
            return None

    def final_row(self) -> None:
        """The log row at t = T, when T is a log instant (as the Python loop's)."""
        rec = self.record
        s = rec.settings
        K, N, D = s.n_steps, s.control_every, s.log_every
        if K % D:
            return
        tab = rec.reference_table(K, K, self.chunk_steps)
        control = K % N == 0
        noise = np.zeros(0)
        if control and rec.sensing.noisy:
            noise = noise_samples(rec.sensing, self.rng, 1, self.n)[0]
        log_t, log = np.empty(1), np.empty((1, self.columns, self.n))
        try:
            self.native.final_row(
                K, control, np.ascontiguousarray(tab[0].reshape(-1)), noise, log_t, log
            )
        except _Crash as crash:  # a Python controller's error (hybrid)
            rec.stop(crash.kind, K, crash.message, crash.__cause__)
        self.rows_to_record(log_t, log)
        rec.row_ref.append(tab)

    def rows_to_record(self, t: np.ndarray, log: np.ndarray) -> None:
        """A chunk's log rows (the C++ log columns) to the run record."""
        if len(t):
            fields = {name: log[:, k] for k, name in enumerate(ROW_FIELDS)}
            self.record.pending = LogPart(t, fields, self.log_signals(t, log))

    def log_signals(self, t: np.ndarray, log: np.ndarray) -> dict[str, np.ndarray]:
        """The signals of a chunk's log rows (at times t), from the log's own columns."""
        names = native_law(self.record.controller)[0]
        return {name: log[:, len(ROW_FIELDS) + k] for k, name in enumerate(names)}

    def close(self) -> None:
        """Leave the plant (and the controller's last signals) as the Python loop would."""
        if self.pool is not None:
            self.pool.shutdown(wait=True)
            self.pool = None
        state = self.native.state()
        rec = self.record
        plant = rec.plant
        plant._set_state(state["q"].tolist(), state["v"].tolist())
        for name in ("i", "voltage", "mean_current", "torque"):  # lists updated in place
            getattr(plant, name)[:] = state[name].tolist()
        self.u = state["command"].tolist()
        names = self.signal_names()
        if names and not np.all(np.isnan(state["signals"])):
            sig = state["signals"]
            rec.controller._signals = {  # type: ignore[attr-defined]
                name: sig[k].tolist() for k, name in enumerate(names)
            }
        # the C++ run is done: dropped, with what it holds (the hybrid loop's command
        # closure; in a batch, the error a compiled law's callback raised, whose frames may
        # hold this loop): cycles through C++ the garbage collector cannot see
        self.native = None

    def signal_names(self) -> tuple[str, ...]:
        return native_law(self.record.controller)[0]


class HybridLoop(NativeLoop):
    """A run whose chunks run in C++ but for the controller: its Python ``step`` (any
    :class:`~smcvel_pin.control.Controller`, a user's own too) is called from the C++ loop
    every control period (``loop="hybrid"``, ``cpp/python_controller.hpp``).

    The call goes through :func:`~smcvel_pin.sim.python_loop.call_controller`, the Python
    loop's own: the same arguments (q, q̇ as lists, as arrays, the reference row), the same
    signals, the same typed errors at the same step. The signals stay Python objects (any
    names, any count): each logged row takes those of the last control step that recorded
    them, as in the Python loop. As with the native loop, the
    :class:`~smcvel_pin.sim.plant.Plant` object is brought up to date when the run ends: a
    controller that reads the plant itself (not its measurements) during the run belongs
    on the Python loop.
    """

    name = "hybrid"

    def nominal(self, truth: Any) -> Any:
        return None

    def controller_args(self) -> dict[str, Any]:
        #: (t, signals) of each control step that recorded them
        self.history: list[tuple[float, dict[str, Any]]] = []
        n, controller = self.n, self.record.controller
        step = step_function(controller)

        def command(
            t: float, q: Any, v: Any, qa: Any, va: Any, ref: list[float], record: bool
        ) -> list[float]:
            u, signals = call_controller(controller, step, n, t, q, v, qa, va, ref, record)
            if signals is not None:
                self.history.append((t, signals))
            return u

        # qa, va: what the controller gets as arrays (their memory written from C++)
        return {"controller": None, "command": command, "qa": np.zeros(n), "va": np.zeros(n)}

    def log_signals(self, t: np.ndarray, log: np.ndarray) -> dict[str, np.ndarray]:
        history = self.history
        # the last control step that recorded at or before each row (as the Python loop)
        last = np.searchsorted([ti for ti, _ in history], t, side="right") - 1
        dicts = [history[i][1] if i >= 0 else {} for i in last.tolist()]
        del history[:-1]  # a later row may still take the last one
        return signal_arrays(dicts, self.n)

    def signal_names(self) -> tuple[str, ...]:
        return ()


__all__ = [
    "JOINT_TYPE_CODES",
    "NATIVE_CONTROLLERS",
    "HybridLoop",
    "NativeLoop",
    "available",
    "build_info",
    "describe",
    "model_arrays",
    "native_law",
    "native_model",
    "supports",
    "to_native",
    "unavailable_reason",
]
