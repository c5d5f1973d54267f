"""Rigid-body models: a Pinocchio model with its data, for the paper's arm or any arm.

The manipulator dynamics of eq. (1) of the paper,

    M(q) q̈ + C(q, q̇) q̇ + g(q) = τ,

come from Pinocchio: M from CRBA, C from ``computeCoriolisMatrix`` (the Christoffel
form, which satisfies eqs. 2 and 3: Ṁ − 2C is skew and Ṁ = C + Cᵀ), g from
``computeGeneralizedGravity``, τ from RNEA and q̈ from ABA. Rotor inertias
(``model.armature``) enter all of them.

A *true plant* is a perturbed copy of the nominal model: link masses and rotational
inertias scaled ("50 % variation" is a factor 1.5), a point-mass payload at the tool
frame, and rotor inertias on the joints. The nominal model is never touched.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .. import _validation as val
from ..exceptions import InvalidInputError, ModelNotFoundError, UnknownNameError
from .checks import check_arm
from .perturbation import Perturbation
from .urdf import parse_urdf as _parse_urdf


@dataclass(frozen=True)
class _UrdfSource:
    """Where a model was loaded from, so that its visual geometry can be loaded later."""

    path: str
    package_dirs: tuple[str, ...]
    locked_joints: tuple[str, ...]


@val.known_keywords
class RobotModel:
    """A Pinocchio model and its data, with the dynamics quantities of eq. (1).

    Only fixed-base arms whose joints all have one degree of freedom (revolute or
    prismatic, so nq = nv) are accepted. Arrays given to the methods are checked: a wrong
    length or a non-finite value raises an error that names the argument. A RobotModel
    pickles (its visual geometry is reloaded from the URDF on the other side).

    Attributes:
        model: the ``pinocchio.Model``.
        data: its ``pinocchio.Data`` (each RobotModel owns one; not thread-safe).
        name: a short name ("dd3dof", "ur5"...).
        tool_frame: the frame a payload is attached to.
        perturbation: how this model was derived from its nominal one, or None.
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        visual_model: pin.GeometryModel | None = None,
        name: str | None = None,
        tool_frame: str | None = None,
        perturbation: Perturbation | None = None,
        source: _UrdfSource | None = None,
    ) -> None:
        check_arm(model)
        self.model = model
        self.data = model.createData()
        self._visual = visual_model
        self._source = source
        self.name = name or model.name or "robot"
        self.perturbation = perturbation
        if tool_frame is None:
            tool_frame = model.frames[len(model.frames) - 1].name
        if not isinstance(tool_frame, str) or not model.existFrame(tool_frame):
            names = sorted({f.name for f in model.frames})
            raise UnknownNameError(
                f"tool frame {tool_frame!r} is not in model {self.name!r}; "
                f"frames: {', '.join(names)}"
            )
        self.tool_frame = tool_frame
        self.tool_frame_id = _frame_id(model, tool_frame)

    # ------------------------------------------------------------------ loading
    @classmethod
    def _from_urdf(
        cls,
        path: str | Path,
        *,
        tool_frame: str | None = None,
        package_dirs: Sequence[str | Path] | None = None,
        locked_joints: Sequence[str] = (),
        name: str | None = None,
    ) -> RobotModel:
        """Load a fixed-base arm from a URDF file (what :func:`~smcvel_pin.model.load_robot`
        does for a path: the one public way to load a robot).

        Args:
            path: the URDF file.
            tool_frame: frame of the tool (payload attachment); default: the last frame.
            package_dirs: folders that ``package://`` mesh paths are resolved against;
                default: the URDF's own folder and its parents.
            locked_joints: joints to hold at zero and remove (e.g. gripper fingers).
            name: a short name for tables and plots; default: the URDF robot name.
        """
        path = Path(path)
        if path.is_dir():
            inside = sorted(p.name for p in path.glob("*.urdf"))[:4]
            hint = f" (it holds {', '.join(inside)})" if inside else " (it holds no .urdf)"
            raise ModelNotFoundError(
                f"URDF file {str(path)!r} is a folder, not a URDF file: give the .urdf "
                f"file's path{hint}"
            )
        if not path.is_file():
            raise ModelNotFoundError(f"URDF file {str(path)!r} does not exist")
        if package_dirs is None:
            package_dirs = [path.resolve().parent, *path.resolve().parents]
        dirs = tuple(str(Path(p).resolve()) for p in package_dirs)  # a log replays anywhere
        source = _UrdfSource(str(path.resolve()), dirs, tuple(locked_joints))
        model = _reduced(_parse_urdf(source.path, source.locked_joints), source)[0]
        return cls(model, name=name or model.name, tool_frame=tool_frame, source=source)

    @property
    def visual_model(self) -> pin.GeometryModel | None:
        """The visual ``GeometryModel`` for viewers (loaded from the URDF on first use), or
        None when there is none (meshes missing: the dynamics still work)."""
        if self._visual is None and self._source is not None and not getattr(self, "_no_mesh", 0):
            self._visual = _load_visual(self._source)
            self._no_mesh = self._visual is None  # warned once, not tried again
        return self._visual

    @property
    def package_dirs(self) -> tuple[str, ...]:
        return () if self._source is None else self._source.package_dirs

    @property
    def urdf_path(self) -> str | None:
        """The absolute path of the URDF this model was loaded from (None: built in code)."""
        return None if self._source is None else self._source.path

    @property
    def is_paper_arm(self) -> bool:
        """True when loaded from the paper arm's URDF (``data/urdf/dd3dof.urdf``), whatever its
        name: it then gets the paper's references."""
        from ..data import shipped_urdf

        return self.urdf_path == str(shipped_urdf("dd3dof.urdf").resolve())

    def source(self) -> dict[str, Any] | None:
        """How to load this arm again (JSON): its URDF, package folders, locked joints,
        tool frame and name; None for a model built in code. A log keeps it, so that a
        replay draws the arm that was simulated (:meth:`from_source`)."""
        if self._source is None:
            return None
        return {
            "urdf": self._source.path,
            "package_dirs": list(self._source.package_dirs),
            "locked_joints": list(self._source.locked_joints),
            "tool_frame": self.tool_frame,
            "name": self.name,
        }

    @classmethod
    @val.known_keywords
    def from_source(cls, source: dict[str, Any]) -> RobotModel:
        """The arm of :meth:`source` (the nominal one: perturbations are not kept)."""
        try:
            return cls._from_urdf(
                source["urdf"],
                tool_frame=source["tool_frame"],
                package_dirs=source["package_dirs"],
                locked_joints=source["locked_joints"],
                name=source["name"],
            )
        except (KeyError, TypeError) as exc:
            raise InvalidInputError(
                f"a robot source needs urdf, package_dirs, locked_joints, tool_frame and "
                f"name, got {source!r}"
            ) from exc

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        del state["data"]
        if self._source is not None:
            state["_visual"] = None  # meshes are large: reloaded from the URDF when needed
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.data = self.model.createData()

    # ------------------------------------------------------------------ description
    @property
    def nq(self) -> int:
        """Number of configuration variables."""
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        """Number of velocity variables (= nq here)."""
        return int(self.model.nv)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the moving joints, in the order of q."""
        return tuple(self.model.names[1:])

    @property
    def link_masses(self) -> np.ndarray:
        """Mass carried by each joint's body in [kg] (fixed children merged in)."""
        return np.array([self.model.inertias[j].mass for j in range(1, self.model.njoints)])

    @property
    def static_friction(self) -> np.ndarray:
        """Static (break-away) friction f_s per joint in [N·m] (copy): as set by
        :meth:`perturbed`, else the Coulomb friction ``model.friction`` (the URDF's
        ``<dynamics friction>``). The plant's Karnopp law uses it (:mod:`smcvel_pin.sim.plant`)."""
        p = self.perturbation
        if p is not None and p.static is not None:
            return np.array(p.static, dtype=float)
        return np.array(self.model.friction, dtype=float)

    @property
    def armature(self) -> np.ndarray:
        """Rotor inertia on each joint in [kg·m²] (copy)."""
        return np.array(self.model.armature, dtype=float)

    def neutral(self) -> np.ndarray:
        """The neutral configuration (zeros for revolute and prismatic joints)."""
        return np.array(pin.neutral(self.model))

    def summary(self) -> str:
        """A few lines describing the model."""

        def row(values: Any) -> str:
            return ", ".join(f"{x:.4g}" for x in values)

        kinds = [j.shortname().removeprefix("JointModel") for j in self.model.joints[1:]]
        lines = [
            f"{self.name}: nq = {self.nq}, nv = {self.nv}, tool frame {self.tool_frame!r}",
            "joints: " + ", ".join(f"{n} ({k})" for n, k in zip(self.joint_names, kinds)),
            f"URDF joint friction: viscous [N m s/rad] {row(self.model.damping)}; Coulomb "
            f"[N m] {row(self.model.friction)}",
            f"link masses [kg]: {row(self.link_masses)}",
            f"armature [kg m^2]: {row(self.armature)}",
        ]
        if self.perturbation is not None:
            p = self.perturbation
            lines.append(
                "perturbed: inertia scale "
                + ", ".join(f"{s:.4g}" for s in p.inertia_scale)
                + f"; payload {p.payload:.4g} kg"
            )
        return "\n".join(lines)

    def __repr__(self) -> str:
        extra = "" if self.perturbation is None else ", perturbed"
        return (
            f"RobotModel(name={self.name!r}, nq={self.nq}, tool_frame={self.tool_frame!r}{extra})"
        )

    # ------------------------------------------------------------------ dynamics
    def _q(self, q: Any) -> np.ndarray:
        n = self.model.nq  # a good q passes one cheap test (a loop's calls), no message built
        return q if val.fast_vector(q, n) else val.vector(q, n, "q", f"the model has nq = {n}")

    def _v(self, v: Any, name: str = "v") -> np.ndarray:
        n = self.model.nv
        return v if val.fast_vector(v, n) else val.vector(v, n, name, f"the model has nv = {n}")

    def mass_matrix(self, q: Any) -> np.ndarray:
        """M(q) of eq. (1) in [kg·m²], full and symmetric (CRBA)."""
        M = np.array(pin.crba(self.model, self.data, self._q(q)))
        return np.triu(M) + np.triu(M, 1).T

    def coriolis_matrix(self, q: Any, v: Any) -> np.ndarray:
        """C(q, q̇) of eq. (1), Christoffel form: Ṁ = C + Cᵀ (eq. 3)."""
        return np.array(pin.computeCoriolisMatrix(self.model, self.data, self._q(q), self._v(v)))

    def gravity(self, q: Any) -> np.ndarray:
        """Generalized gravity g(q) in [N·m]."""
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, self._q(q)))

    def nonlinear_effects(self, q: Any, v: Any) -> np.ndarray:
        """C(q, q̇) q̇ + g(q) in [N·m]."""
        return np.array(pin.nonLinearEffects(self.model, self.data, self._q(q), self._v(v)))

    def inverse_dynamics(self, q: Any, v: Any, a: Any) -> np.ndarray:
        """τ = M(q) a + C(q, q̇) q̇ + g(q) in [N·m], by RNEA."""
        return np.array(pin.rnea(self.model, self.data, self._q(q), self._v(v), self._v(a, "a")))

    def forward_dynamics(self, q: Any, v: Any, tau: Any) -> np.ndarray:
        """q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)) in [rad/s²], by ABA."""
        return np.array(pin.aba(self.model, self.data, self._q(q), self._v(v), self._v(tau, "tau")))

    def kinetic_energy(self, q: Any, v: Any) -> float:
        """½ q̇ᵀ M(q) q̇ in [J], rotor inertia included."""
        v = self._v(v)
        return 0.5 * float(v @ self.mass_matrix(q) @ v)

    def potential_energy(self, q: Any) -> float:
        """Gravitational potential energy in [J] (zero at the base height)."""
        return float(pin.computePotentialEnergy(self.model, self.data, self._q(q)))

    def tool_position(self, q: Any) -> np.ndarray:
        """Position of the tool frame in the world in [m]."""
        q = self._q(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array(self.data.oMf[self.tool_frame_id].translation)

    # ------------------------------------------------------------------ true plants
    @val.known_keywords
    def perturbed(
        self,
        inertia_scale: float | Sequence[float] = 1.0,
        payload: float = 0.0,
        armature: float | Sequence[float] | None = None,
        *,
        payload_offset: Sequence[float] = (0.0, 0.0, 0.0),
        viscous: float | Sequence[float] | None = None,
        coulomb: float | Sequence[float] | None = None,
        static: float | Sequence[float] | None = None,
    ) -> RobotModel:
        """A perturbed copy, for use as the true plant; this model is left untouched.

        Args:
            inertia_scale: factor on each link's mass and rotational inertia, one value
                or one per link (1.5 is the paper's "50 % variation"); must be > 0.
            payload: point mass in [kg] at the tool frame (3 kg in the paper); >= 0.
            armature: rotor inertia per joint in [kg·m²] (one value or one per joint),
                replacing the model's; None keeps it.
            payload_offset: the payload's position in the tool frame [m].
            viscous: joint viscous friction [N·m·s/rad] (one value or one per joint),
                replacing the model's ``damping``; None keeps it.
            coulomb: joint Coulomb friction [N·m], replacing the model's ``friction``.
            static: joint static friction f_s [N·m] (>= the Coulomb friction, checked by
                the plant); None keeps the earlier one, or the Coulomb friction.

        The plant (:class:`~smcvel_pin.sim.plant.Plant`) applies the friction; the
        rigid-body quantities (RNEA, ABA, M, C, g) do not include it.
        """
        n, nb = self.nv, self.model.njoints - 1
        scales = val.per_joint(inertia_scale, nb, "inertia_scale", minimum=0.0, strict=True)
        mass = val.scalar(payload, "payload", minimum=0.0, unit="kg")
        offset = tuple(
            val.vector(payload_offset, 3, "payload_offset", "it is a 3-D position").tolist()
        )
        arm, visc, coul, stat = (
            None if x is None else val.per_joint(x, n, name, minimum=0.0, unit=unit)
            for x, name, unit in (
                (armature, "armature", "kg m^2"),
                (viscous, "viscous", "N m s/rad"),
                (coulomb, "coulomb", "N m"),
                (static, "static", "N m"),
            )
        )
        model = pin.Model(self.model)
        for j, k in enumerate(scales, start=1):
            inertia = model.inertias[j]
            model.inertias[j] = pin.Inertia(
                k * inertia.mass, np.array(inertia.lever), k * np.array(inertia.inertia)
            )
        if mass > 0.0:
            frame = model.frames[self.tool_frame_id]
            where = frame.placement.act(np.array(offset))
            point = pin.Inertia(mass, where, np.zeros((3, 3)))
            model.inertias[frame.parentJoint] = model.inertias[frame.parentJoint] + point
        for values, field in ((arm, "armature"), (visc, "damping"), (coul, "friction")):
            if values is not None:
                setattr(model, field, np.array(values, dtype=float))
        p = Perturbation(scales, mass, arm, offset, visc, coul, stat)
        base = self.perturbation
        if base is not None:  # compose with an earlier perturbation
            p = Perturbation(
                tuple(a * b for a, b in zip(base.inertia_scale, scales, strict=True)),
                base.payload + mass,
                arm if arm is not None else base.armature,
                offset if mass > 0.0 else base.payload_offset,
                visc if visc is not None else base.viscous,
                coul if coul is not None else base.coulomb,
                stat if stat is not None else base.static,
            )
        return RobotModel(
            model,
            visual_model=self._visual,
            name=self.name,
            tool_frame=self.tool_frame,
            perturbation=p,
            source=self._source,
        )

    @val.known_keywords
    def randomly_perturbed(
        self,
        spread: float,
        *,
        seed: int | np.random.Generator | None = None,
        payload: float = 0.0,
        armature: float | Sequence[float] | None = None,
    ) -> RobotModel:
        """A perturbed copy with one inertia factor per link drawn uniformly in [1-p, 1+p].

        Args:
            spread: p in [0, 1).
            seed: an int or a ``numpy.random.Generator``, for reproducible Monte Carlo runs.
            payload, armature: as in :meth:`perturbed`.

        The factors drawn are in ``result.perturbation.inertia_scale``.
        """
        p = val.scalar(spread, "spread", minimum=0.0)
        if not p < 1.0:
            raise InvalidInputError(f"spread = {p} is not allowed: it must be < 1 (factors > 0)")
        rng = (
            seed if isinstance(seed, np.random.Generator) else np.random.default_rng(val.seed(seed))
        )
        factors = rng.uniform(1.0 - p, 1.0 + p, size=self.model.njoints - 1)
        return self.perturbed(factors.tolist(), payload=payload, armature=armature)


def _reduced(
    model: pin.Model, source: _UrdfSource, visual: pin.GeometryModel | None = None
) -> tuple[pin.Model, pin.GeometryModel | None]:
    """The model (and its visual geometry) with the source's locked joints removed."""
    if not source.locked_joints:
        return model, visual
    missing = [j for j in source.locked_joints if not model.existJointName(j)]
    if missing:
        known = ", ".join(model.names[1:])
        raise UnknownNameError(f"locked joints {missing} not in the model; joints: {known}")
    ids = [model.getJointId(j) for j in source.locked_joints]
    if visual is None:
        return pin.buildReducedModel(model, ids, pin.neutral(model)), None
    reduced, geometry = pin.buildReducedModel(model, visual, ids, pin.neutral(model))
    return reduced, geometry


def _load_visual(source: _UrdfSource) -> pin.GeometryModel | None:
    full = _parse_urdf(source.path, source.locked_joints)
    try:
        visual = pin.buildGeomFromUrdf(
            full, source.path, pin.GeometryType.VISUAL, package_dirs=list(source.package_dirs)
        )
    except (RuntimeError, ValueError) as exc:  # the dynamics still work
        val.warn_user(f"the visual meshes of {source.path} could not be loaded ({exc})")
        return None
    return _reduced(full, source, visual)[1]


def _frame_id(model: pin.Model, name: str) -> int:
    """Id of the frame called ``name``; a link (body) frame wins over a joint's of that name."""
    ids = [k for k, f in enumerate(model.frames) if f.name == name]
    preferred = [pin.FrameType.OP_FRAME, pin.FrameType.BODY, pin.FrameType.FIXED_JOINT]
    ids.sort(
        key=lambda k: (
            preferred.index(model.frames[k].type) if model.frames[k].type in preferred else 9
        )
    )
    return ids[0]


__all__ = ["Perturbation", "RobotModel"]
