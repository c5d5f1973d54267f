"""The native closed loop: :func:`~smcvel_pin.sim.loop.simulate` in C++ on Pinocchio.

``simulate(..., backend="auto" | "native" | "python")`` picks the loop. The native one
(the compiled extension ``smcvel_pin._native``, sources in ``cpp/``) runs the hot loop of
each chunk of steps in C++: sensors, controller (its law and one RNEA on the nominal
model), drive, motor (the exact current update), ABA on the true plant and the
integrator (semi-implicit Euler or RK4), with the controller period, the log rows at the
log rate and the per-step records. The rest stays in Python and is *the same code* as the
Python path: the validation before the run, the reference tabulated at every step of a
chunk (eq. 58 needs every step), the sensors' noise samples, the checks on the records
(``_first_bad``: non-finite values, the speed limit), the metrics and the log. So a native
run ends with the same typed error, time, joint and partial log as a Python run, its log
has the same columns and memory, and Ctrl-C stops it between two chunks.

What runs natively (:func:`supports` says why not otherwise): the plant
(:class:`~smcvel_pin.sim.plant.Plant`: every drive, voltage limit, joint friction and
integrator), every :class:`~smcvel_pin.sim.sensing.Sensing`, any reference (Python
tabulates it), and the built-in controllers by exact type: inverse dynamics (also the
oracle, on the true model), SMC (both laws, every φ, β on the error or the velocity),
PI + gravity, boundary-layer SMC, super-twisting, time-delay estimation and the constant
command; and a user's law compiled by numba (:mod:`smcvel_pin.control.compiled`,
``cpp/compiled_law.hpp``). A subclass or a user's own controller runs on the Python
path, which stays the readable reference, or with ``backend="hybrid"``
(:mod:`smcvel_pin.sim.hybrid`) inside the C++ loop: its Python ``step`` is called from
C++ every control period (``cpp/python_controller.hpp``) through the Python loop's own
:meth:`~smcvel_pin.sim.loop._Run.command`. Each C++ law mirrors its Python ``step()``
operation for operation, with the constants the Python controller precomputed in
``reset()`` (handed over by :mod:`smcvel_pin.sim.native_specs`); with no FMA contraction
and Pinocchio's rnea/aba bit-identical to Python's, a native run gives the Python path's
numbers bit for bit (``tests/native``).

The extension is built by ``pip install`` (scikit-build-core, nanobind, header-only
Pinocchio). Without a C++ compiler the install still succeeds: :func:`available` is then
False, :func:`unavailable_reason` says why, and ``backend="auto"`` runs the Python loop.
``SMCVEL_NATIVE=0`` in the environment turns the native loop off at run time.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
from typing import Any

import numpy as np

from ..control import (
    Controller,
)
from ..control.compiled import CompiledLaw
from ..exceptions import NativeUnavailableError
from .checks import _Crash
from .loop import BACKENDS, _Run
from .native_specs import (
    JOINT_TYPE_CODES,
    NATIVE_CONTROLLERS,
    SWITCHING_CODES,
    controller_spec,
    model_arrays,
    plant_spec,
)
from .plant import Plant
from .records import _LogPart
from .references import Reference
from .sensing import Sensing, noise_samples
from .settings import SimulationSettings

#: The log columns a native chunk fills before the signals (cpp/closed_loop.hpp).
_LOG_NAMES = ("q", "v", "current", "command", "voltage", "torque")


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
    :class:`~smcvel_pin.control.compiled.CompiledLaw` that numba compiles here. With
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
                "backend='hybrid' on the native plant)"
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


# ---------------------------------------------------------------------------- the run
class NativeRun(_Run):
    """A :func:`simulate` run whose chunks of steps run in C++ (see the module docstring).

    Everything but the hot loop is the Python path's (:class:`~smcvel_pin.sim.loop._Run`):
    the reference table and noise samples of a chunk, the checks, the metrics and the log.
    The state (plant, controller, sensors, Pinocchio's data) lives in C++ between chunks.
    """

    backend = "native"

    def __init__(
        self,
        plant: Plant,
        controller: Controller,
        reference: Reference,
        settings: SimulationSettings,
        q_init: np.ndarray,
        chunk: int,
        sensing: Sensing,
    ) -> None:
        self.pending: tuple[np.ndarray, np.ndarray] | None = None  # a chunk's log rows
        super().__init__(plant, controller, reference, settings, q_init, chunk, sensing)
        if _native is None:
            raise NativeUnavailableError(f"the native loop is off: {_REASON}")
        truth = native_model(plant.robot.model)
        nominal, spec = self.controller_args(truth)
        sensor = self.sensor
        self.native = _native.Run(
            truth,
            nominal,
            **plant_spec(plant),
            control_every=settings.control_every,
            log_every=settings.log_every,
            **spec,
            sensed=sensor is not None,
            resolution=sensing.encoder_resolution,
            difference=sensing.velocity == "difference",
            period=0.0 if sensor is None else sensor.period,
            delay=sensing.delay,
        )
        self.columns = int(self.native.log_columns)
        self._rec = np.empty(4 * self.chunk * self.n)
        self._us = np.empty(self.chunk * self.n)
        self._no_noise = np.zeros((0, 2 * self.n))

    def controller_args(self, truth: Any) -> tuple[Any, dict[str, Any]]:
        """The nominal native model (None: the controller has none) and the controller's
        arguments of ``_native.Run``; sets ``signal_names``."""
        controller = self.controller
        if isinstance(controller, CompiledLaw):
            self.signal_names, spec = controller.native_form()
        else:
            self.signal_names = NATIVE_CONTROLLERS[type(controller)][1]
            spec = controller_spec(controller)
        robot = spec.pop("robot")
        if robot is None:
            return None, spec
        if robot.model is self.plant.robot.model:  # the oracle: the same model, its own data
            return truth, spec
        return native_model(robot.model), spec

    def chunk_steps(self, k0: int, k1: int) -> None:
        """Steps k0 .. k1-1 in C++, then the Python path's checks and metrics (``fold``).

        The chunk's head is :meth:`_Run.chunk_steps`' (the reference at every step, one
        row per control instant, the noise samples, the reference at the log instants),
        with arrays where the Python loop wants lists.
        """
        n, N, D = self.n, self.settings.control_every, self.settings.log_every
        B = k1 - k0
        tab = self.reference_table(k0, k1)
        self.psi_last = tab[-1, 2]
        first_ctrl = -(-k0 // N) * N
        ctrl_idx = np.arange(first_ctrl - k0, B, N)
        # one row per control instant (N = 1: every row but the last, a view)
        ref_rows = tab[:B] if N == 1 else tab[ctrl_idx]
        ref_rows = np.ascontiguousarray(ref_rows.reshape(-1, 3 * n))
        noise = self._no_noise
        if self.sensing.noisy:
            noise = noise_samples(self.sensing, self.rng, len(ctrl_idx), n)
        first_log = -(-k0 // D) * D
        self.row_ref.append(tab[np.arange(first_log - k0, B, D)])
        rows = len(range(first_log, k1, D))
        # q, q̇ after each step, V, ī over it; the command of each control step. The
        # buffers are reused chunk after chunk: what is kept of them is copied
        rec = self._rec[: 4 * B * n].reshape(4, B, n)
        us = self._us[: len(ctrl_idx) * n].reshape(-1, n)
        # t = inf marks the rows a chunk stopped by a controller's error did not reach
        log_t, log = np.full(rows, np.inf), np.empty((rows, self.columns, n))
        try:
            self.native.chunk(k0, k1, ref_rows, noise, rec, us, log_t, log)
        except _Crash as crash:  # a Python controller's error (hybrid), at failed_step
            self.pending = (log_t, log) if rows else None
            k = int(self.native.failed_step)
            m = k - k0  # the steps before it were recorded
            self.keep(m, tab, rec[1, :m], rec[2, :m], rec[3, :m], us, ctrl_idx)
            self.stop(crash.kind, k, crash.message, crash.__cause__)
        if rows:
            self.pending = (log_t, log)
        qs, vs, Vs, cs = rec
        self.fold(k0, tab, vs, Vs, cs, qs, us, ctrl_idx)

    def final_row(self) -> None:
        """The log row at t = T, when T is a log instant (as :meth:`_Run.final_row`)."""
        s = self.settings
        K, N, D = s.n_steps, s.control_every, s.log_every
        if K % D:
            return
        tab = self.reference_table(K, K)
        control = K % N == 0
        noise = np.zeros(0)
        if control and self.sensing.noisy:
            noise = noise_samples(self.sensing, self.rng, 1, self.n)[0]
        log_t, log = np.empty(1), np.empty((1, self.columns, self.n))
        try:
            self.native.final_row(
                K, control, np.ascontiguousarray(tab[0].reshape(-1)), noise, log_t, log
            )
        except _Crash as crash:  # a Python controller's error (hybrid)
            self.stop(crash.kind, K, crash.message, crash.__cause__)
        self.pending = (log_t, log)
        self.row_ref.append(tab)

    def compact(self) -> None:
        """The chunk's log rows as a log part (as the Python path's rows become one)."""
        if self.pending is not None:
            t, log = self.pending
            self.pending = None
            fields = {name: log[:, k] for k, name in enumerate(_LOG_NAMES)}
            self.parts.append(_LogPart(t, fields, self.log_signals(t, log)))

    def log_signals(self, t: np.ndarray, log: np.ndarray) -> dict[str, np.ndarray]:
        """The signals of a chunk's log rows (at times t), from the log's own columns."""
        signals = {name: log[:, len(_LOG_NAMES) + k] for k, name in enumerate(self.signal_names)}
        # as _log_signals: a signal that is NaN in every row of the chunk is left out
        return {k: a for k, a in signals.items() if not np.all(np.isnan(a))}

    def drop_rows(self, cutoff: float) -> None:
        """Keep only the chunk's log rows before ``cutoff`` [s] (a failure's instant)."""
        if self.pending is not None:
            t, log = self.pending
            keep = t < cutoff
            self.pending = (t[keep], log[keep]) if keep.any() else None

    def close(self) -> None:
        """Leave the plant (and the controller's last signals) as the Python loop would."""
        state = self.native.state()
        plant = self.plant
        plant._set_state(state["q"].tolist(), state["v"].tolist())
        for name in ("i", "voltage", "mean_current", "torque"):  # lists updated in place
            getattr(plant, name)[:] = state[name].tolist()
        self.u = state["command"].tolist()
        if self.signal_names and not np.all(np.isnan(state["signals"])):
            sig = state["signals"]
            self.controller._signals = {  # type: ignore[attr-defined]
                name: sig[k].tolist() for k, name in enumerate(self.signal_names)
            }


__all__ = [
    "BACKENDS",
    "JOINT_TYPE_CODES",
    "NATIVE_CONTROLLERS",
    "NativeRun",
    "SWITCHING_CODES",
    "available",
    "build_info",
    "controller_spec",
    "describe",
    "model_arrays",
    "native_model",
    "plant_spec",
    "supports",
    "unavailable_reason",
]
