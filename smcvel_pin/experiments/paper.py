"""The paper's experiment (Sec. VIII).

Set-up (the docs' page "The paper read closely"): the nominal 3-DOF arm for the controllers; the
true plant is that arm with every link's mass and rotational inertia ×1.5 ("50 % variation") and a 3
kg payload at the tool, driven through the PMDC motors (torque drive by default); Kv = 60, Ki = 900,
C = 60, α = 750, β = 1650, γ = 7.5, δ = 0.001; h = 1e-5 s, T = 4 s, start at rest at q = 0 (arm
stretched horizontally), the references of Sec. VIII-A.
The figure of merit is eq. (58).

:func:`run_paper_experiment` runs inverse dynamics alone ("id") and with sliding-mode
compensation ("smc"); :mod:`smcvel_pin.experiments.report` prints and writes the results.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import _validation as val
from ..control import (
    PAPER_SLIDING_MODE_GAINS,
    PAPER_VELOCITY_GAINS,
    Controller,
    InverseDynamicsVelocityController,
    SlidingModeCompensatedController,
    SlidingModeGains,
    VelocityGains,
)
from ..exceptions import (
    InvalidInputError,
    SimulationDivergedError,
    UnknownKeywordError,
    UnknownNameError,
)
from ..model.motor import Drive, MotorParameters, geared_actuators
from ..model.robot import RobotModel
from ..model.robots import EXAMPLE_ROBOTS, load_robot, robot_spec, tool_frame_name
from ..sim import (
    LOOP_NAMES,
    PaperReference,
    Plant,
    Reference,
    Sensing,
    SimulationResult,
    SimulationSettings,
    SinusoidReference,
    simulate,
)
from ..sim.plant import FRICTION_LAWS, STICK_VELOCITY

#: Controller names of the paper experiment, in order.
CONTROLLERS = ("id", "smc")


@val.known_keywords
@dataclass(frozen=True)
class PaperExperiment:
    """The paper experiment; the defaults are the paper's (Sec. VIII-A).

    Attributes:
        robot: the arm: "dd3dof" (the paper's, with its references) or any name or .urdf
            that :func:`~smcvel_pin.model.robots.load_robot` knows (with the default
            sinusoidal reference, :meth:`~smcvel_pin.sim.references.SinusoidReference.for_robot`).
        payload: point mass at the tool of the true plant [kg].
        inertia_scale: factor on link masses and inertias of the true plant.
        viscous, coulomb: joint friction of the true plant [N·m·s/rad], [N·m], one value
            for every joint (the paper names uncompensated friction); None (default): the
            URDF's own ``<dynamics damping friction>`` (none on the paper arm).
        motor: the motor data of the true plant; or "geared" (representative geared
            actuators sized from the URDF's limits,
            :func:`~smcvel_pin.model.motor.geared_actuators`) or "direct" (the paper's
            direct-drive motor); None (default): "geared" for the example-robot-data arms,
            "direct" for the paper arm and .urdf files.
        drive: how commands reach the motors; None (default): the torque drive, with the
            geared actuators' voltage and current limits, none for direct drive.
        gains: Kv, Ki of eq. (5).
        smc: the sliding-mode settings (C, α, β, γ, δ, φ, law).
        settings: step, duration, controller period, integrator, log rate, seed.
        sensing: encoders, noise and delay before the controllers (exact by default).
        loop: how the runs are stepped, "auto" (native when built, default), "native",
            "hybrid" or "python" (see :func:`~smcvel_pin.sim.loop.simulate`).
        tool_frame: the frame the payload is attached to (None: the robot's tool; see
            :func:`~smcvel_pin.model.robots.load_robot`).
        locked_joints: joint names held at zero and removed from the model (a gripper's
            jaw, say; see :func:`~smcvel_pin.model.robots.load_robot`).
        static: joint static friction of the true plant [N·m], every joint (>= its Coulomb
            friction); None: the Coulomb friction.
        friction: the dry-friction law, "karnopp" (stiction, default) or "coulomb"
            (:mod:`smcvel_pin.sim.plant`).
        stick_velocity: Karnopp's stick band [rad/s].
    """

    robot: str = "dd3dof"
    payload: float = 3.0
    inertia_scale: float = 1.5
    viscous: float | None = None
    coulomb: float | None = None
    # given as a MotorParameters, "geared", "direct" or None, a Drive or None; resolved to a
    # MotorParameters and a Drive by __post_init__ (what every reader sees)
    motor: MotorParameters = None  # type: ignore[assignment]
    drive: Drive = None  # type: ignore[assignment]
    gains: VelocityGains = PAPER_VELOCITY_GAINS
    smc: SlidingModeGains = PAPER_SLIDING_MODE_GAINS
    settings: SimulationSettings = field(default_factory=SimulationSettings)
    sensing: Sensing = field(default_factory=Sensing)
    loop: str = "auto"
    tool_frame: str | None = None  # after the others: their positional order stays
    locked_joints: Sequence[str] = ()
    static: float | None = None
    friction: str = "karnopp"
    stick_velocity: float = STICK_VELOCITY

    def __post_init__(self) -> None:
        object.__setattr__(self, "robot", robot_spec(self.robot))  # a .urdf: its full path
        tool_frame_name(self.tool_frame)
        val.choice(self.loop, "loop", LOOP_NAMES)
        if isinstance(self.locked_joints, str) or not all(
            isinstance(j, str) for j in self.locked_joints
        ):
            raise InvalidInputError(
                f"locked_joints must be a list of joint names, got {self.locked_joints!r}"
            )
        object.__setattr__(self, "locked_joints", tuple(self.locked_joints))
        val.scalar(self.payload, "payload", minimum=0.0, unit="kg")
        val.scalar(self.inertia_scale, "inertia_scale", minimum=0.0, strict=True)
        for name, unit in (("viscous", "N m s/rad"), ("coulomb", "N m"), ("static", "N m")):
            if getattr(self, name) is not None:
                val.scalar(getattr(self, name), name, minimum=0.0, unit=unit)
        val.choice(self.friction, "friction", FRICTION_LAWS)
        val.scalar(self.stick_velocity, "stick_velocity", minimum=0.0, strict=True, unit="rad/s")
        self._resolve_actuators()
        for name, kind in (
            ("motor", MotorParameters),
            ("drive", Drive),
            ("gains", VelocityGains),
            ("smc", SlidingModeGains),
            ("settings", SimulationSettings),
            ("sensing", Sensing),
        ):
            if not isinstance(getattr(self, name), kind):
                raise InvalidInputError(
                    f"{name} must be a {kind.__name__}, got {getattr(self, name)!r}"
                )

    def _resolve_actuators(self) -> None:
        """``motor`` and ``drive`` resolved: a MotorParameters and a Drive."""
        choice: Any = self.motor
        if choice is None:
            choice = "geared" if self.robot in EXAMPLE_ROBOTS else "direct"
        drive: Drive | None = self.drive
        if isinstance(choice, str):
            if choice == "direct":
                motor, sized = MotorParameters(), Drive()
            elif choice == "geared":
                robot = self.nominal()
                motor, sized = geared_actuators(robot.model.effortLimit, robot.model.velocityLimit)
            else:
                raise InvalidInputError(
                    f'motor = {choice!r} is not allowed: a MotorParameters, "geared" or "direct"'
                )
            object.__setattr__(self, "motor", motor)
            if drive is None:
                drive = sized
        object.__setattr__(self, "drive", drive if drive is not None else Drive())

    def replace(self, **changes: Any) -> PaperExperiment:
        """A copy with fields replaced; nested fields by dotted name ("smc.delta",
        "settings.step", "drive.voltage_limit")."""
        top: dict[str, Any] = {}
        nested: dict[str, dict[str, Any]] = {}
        for name, value in changes.items():
            head, _, rest = name.partition(".")
            if rest:
                nested.setdefault(head, {})[rest] = value
            else:
                top[name] = value
        known = [f.name for f in dataclasses.fields(self)]
        for name in [*top, *nested]:
            if name not in known:
                raise UnknownKeywordError(
                    f"unknown experiment setting {name!r}; known: {', '.join(known)}"
                )
        for head, sub in nested.items():
            inner = top.get(head, getattr(self, head))
            inner_known = [f.name for f in dataclasses.fields(inner)]
            for name in sub:
                if name not in inner_known:
                    raise UnknownKeywordError(
                        f"unknown setting {head}.{name}; known: "
                        + ", ".join(f"{head}.{k}" for k in inner_known)
                    )
            top[head] = dataclasses.replace(inner, **sub)
        return dataclasses.replace(self, **top)

    def nominal(self) -> RobotModel:
        """The nominal model the controllers believe in."""
        return load_robot(self.robot, tool_frame=self.tool_frame, locked_joints=self.locked_joints)

    def reference(self, nominal: RobotModel) -> tuple[Reference, np.ndarray]:
        """The velocity reference and the start pose q0 [rad] (at rest)."""
        if nominal.is_paper_arm:  # the paper's arm by its URDF, not by its name
            return PaperReference(), np.zeros(3)
        return SinusoidReference.for_robot(nominal)

    def plant(self, nominal: RobotModel) -> Plant:
        """The true plant: the perturbed arm behind the motors."""
        true = nominal.perturbed(
            self.inertia_scale,
            self.payload,
            viscous=self.viscous,
            coulomb=self.coulomb,
            static=self.static,
        )
        return Plant(
            true,
            self.motor,
            self.drive,
            friction=self.friction,
            stick_velocity=self.stick_velocity,
        )

    def controller(self, name: str, nominal: RobotModel) -> Controller:
        """ "id" (eqs. 4-6) or "smc" (eq. 30) on the nominal model."""
        if name == "id":
            return InverseDynamicsVelocityController(nominal, self.gains)
        if name == "smc":
            return SlidingModeCompensatedController(nominal, self.gains, self.smc)
        raise UnknownNameError(f"unknown controller {name!r}; known: {', '.join(CONTROLLERS)}")

    def as_dict(self) -> dict[str, Any]:
        return {
            "robot": self.robot,
            "tool_frame": self.tool_frame,
            "payload": self.payload,
            "inertia_scale": self.inertia_scale,
            "viscous": self.viscous,
            "coulomb": self.coulomb,
            "static": self.static,
            "friction": self.friction,
            "stick_velocity": self.stick_velocity,
            "motor": self.motor.as_dict(),
            "drive": {
                "kind": self.drive.kind,
                "voltage_limit": self.drive.voltage_limit,
                "current_limit": (
                    None
                    if (c := self.drive.current_limit) is None
                    else list(c)
                    if isinstance(c, tuple)
                    else c
                ),
            },
            "gains": self.gains.as_dict(),
            "smc": self.smc.as_dict(),
            "settings": self.settings.as_dict(),
            "sensing": self.sensing.as_dict(),
            "loop": self.loop,
            **({"locked_joints": list(self.locked_joints)} if self.locked_joints else {}),
        }


@val.known_keywords
@dataclass
class Run:
    """One controller's run: its result, and the divergence if it stopped early."""

    name: str
    result: SimulationResult
    diverged: SimulationDivergedError | None = None

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = self.result.metrics.as_dict()
        out["wall_time"] = self.result.wall_time
        out["real_time_factor"] = self.result.real_time_factor
        d = self.diverged
        out["diverged"] = (
            None
            if d is None
            else {
                "time": d.time,
                "joint": d.joint,
                "joint_name": d.joint_name,
                "quantity": d.quantity,
                "value": d.value,
                "message": str(d),
            }
        )
        out["controller"] = self.result.log.metadata.get("controller", {})
        out["loop"] = self.result.loop
        return out


@val.known_keywords
def run_controller(
    config: PaperExperiment,
    name: str,
    *,
    nominal: RobotModel | None = None,
    controller: Controller | None = None,
    progress: Callable[[float], None] | None = None,
) -> Run:
    """Run one controller of the experiment on a fresh true plant, from the start pose at
    rest; a divergence is caught and recorded. ``controller`` runs instead of the
    experiment's controller called ``name`` (the comparison's baselines)."""
    nominal = nominal if nominal is not None else config.nominal()
    reference, q0 = config.reference(nominal)
    try:
        result = simulate(
            config.plant(nominal),
            config.controller(name, nominal) if controller is None else controller,
            reference,
            config.settings,
            q0=q0,
            sensing=config.sensing,
            progress=progress,
            loop=config.loop,
        )
        return Run(name, result)
    except SimulationDivergedError as exc:
        assert exc.result is not None
        return Run(name, exc.result, exc)


@val.known_keywords
def run_paper_experiment(
    config: PaperExperiment | None = None,
    *,
    controllers: Sequence[str] = CONTROLLERS,
    progress: Callable[[str], Callable[[float], None] | None] | None = None,
) -> dict[str, Run]:
    """Run the paper experiment; ``progress(name)`` may return a per-run progress callback."""
    config = config if config is not None else PaperExperiment()
    for name in controllers:
        val.choice(name, "controller", CONTROLLERS)
    nominal = config.nominal()
    runs = {}
    for name in controllers:
        cb = progress(name) if progress is not None else None
        runs[name] = run_controller(config, name, nominal=nominal, progress=cb)
    return runs


__all__ = ["CONTROLLERS", "PaperExperiment", "Run", "run_controller", "run_paper_experiment"]
