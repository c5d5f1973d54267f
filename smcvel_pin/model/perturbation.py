"""How a true plant differs from the nominal model it was copied from
(:meth:`~smcvel_pin.model.robot.RobotModel.perturbed`)."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from .. import _validation as val


@val.known_keywords
@dataclass(frozen=True)
class Perturbation:
    """How a true plant differs from the nominal model it was copied from.

    Attributes:
        inertia_scale: factor on mass and rotational inertia, one per link (moving body).
        payload: point mass at the tool frame in [kg].
        armature: rotor inertia per joint in [kg·m²], or None when left as it was.
        payload_offset: where the payload sits in the tool frame [m].
        viscous, coulomb: the joint friction set on the copy [N·m·s/rad], [N·m], or None
            when left as it was (the URDF's ``<dynamics damping friction>``).
        static: the joint static friction f_s set on the copy [N·m], or None: the Coulomb
            friction (no stiction beyond it).
    """

    inertia_scale: tuple[float, ...]
    payload: float = 0.0
    armature: tuple[float, ...] | None = None
    payload_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    viscous: tuple[float, ...] | None = None
    coulomb: tuple[float, ...] | None = None
    static: tuple[float, ...] | None = None

    def as_dict(self) -> dict[str, Any]:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


__all__ = ["Perturbation"]
