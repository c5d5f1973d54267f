"""Is a model physical? The checks a :class:`~smcvel_pin.model.robot.RobotModel` passes at
load: a fixed base, one-degree-of-freedom joints, links whose mass and inertia are
physical (mass > 0 on moving links, at most :data:`MAX_MASS`, inertia positive
semi-definite and within the triangle inequality) and a positive definite mass matrix M(q);
a URDF's ``<inertial>`` values are checked before Pinocchio parses them (it reads a mass
that fails to parse as 0), and so is its tree: one root link, no mimic joint (which
Pinocchio's parser would load as an independent, actuated joint) unless it is locked. A
moving link without ``<inertial>`` loads as massless with a
:class:`~smcvel_pin.exceptions.ModelWarning` naming it.
"""

from __future__ import annotations

import math
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin

from .. import _validation as val
from ..exceptions import ModelError, ModelWarning

#: The largest mass [kg] and inertia entry [kg·m²] of a URDF's link taken as physical: no
#: arm's link comes near (the paper's are 100 kg); beyond, M(q) loses the other links' terms
#: to round-off (1e300 kg overflows it) and its failures are blamed on the wrong link.
#: (Models built in code may use larger values on purpose, a rotor held by a huge inertia.)
MAX_MASS = 1e9
MAX_MOMENT = 1e9

#: Joints of more than one degree of freedom, by Pinocchio's short name: what to call them.
_MULTI_DOF = {
    "JointModelFreeFlyer": "a floating base (a free-flyer joint, 6 degrees of freedom)",
    "JointModelPlanar": "a planar joint (3 degrees of freedom)",
    "JointModelSpherical": "a spherical joint (3 degrees of freedom)",
    "JointModelSphericalZYX": "a spherical joint (3 degrees of freedom)",
    "JointModelTranslation": "a translation joint (3 degrees of freedom)",
}


def check_arm(model: pin.Model) -> None:
    """Refuse what the library cannot simulate: a floating base, multi-DOF joints, links
    whose mass or inertia is not physical, a mass matrix that is not positive definite."""
    name = model.name or "robot"
    for j in range(1, model.njoints):
        joint, jname = model.joints[j], model.names[j]
        kind = joint.shortname()
        if kind == "JointModelFreeFlyer" or (kind == "JointModelPlanar" and j == 1):
            raise ModelError(
                f"model {name!r} has a floating base (its joint {jname!r} has "
                f"{joint.nv} degrees of freedom); "
                "only fixed-base arms are supported: load the URDF without a root joint"
            )
        if kind in _MULTI_DOF:
            raise ModelError(
                f"joint {jname!r} of model {name!r} is {_MULTI_DOF[kind]}; only "
                "one-degree-of-freedom joints (revolute, prismatic) are supported"
            )
        if joint.nq == 2 and joint.nv == 1:
            raise ModelError(
                f"joint {jname!r} of model {name!r} is a 'continuous' (unbounded revolute) "
                "joint: nq = 2 but nv = 1 (the cosine and sine of its angle); declare it "
                "'revolute' with limits"
            )
        if joint.nq != 1 or joint.nv != 1:
            raise ModelError(
                f"joint {jname!r} of model {name!r} ({kind}) has nq = {joint.nq}, "
                f"nv = {joint.nv}; only one-degree-of-freedom joints are supported"
            )
    if model.nv == 0:
        raise ModelError(f"model {name!r} has no moving joint")
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        what = f"link {_link_name(model, j)!r} (moved by joint {model.names[j]!r})"
        _check_inertia(float(inertia.mass), np.array(inertia.inertia), what, name, strict=False)
    _check_mass_matrix(model, name)


def _link_name(model: pin.Model, j: int) -> str:
    """The name of the first link (body frame) that joint j moves, else the joint's."""
    for frame in model.frames:
        if frame.parentJoint == j and frame.type == pin.FrameType.BODY:
            return str(frame.name)
    return str(model.names[j])


def _check_inertia(
    mass: float, inertia: np.ndarray, what: str, where: str, *, strict: bool = True
) -> None:
    """A physical rigid body: mass >= 0, rotational inertia about the centre of mass
    positive semi-definite and, if ``strict`` (a URDF link), its principal moments satisfying
    the triangle inequality and no inertia without mass. (Pinocchio's ``Inertia.Random()``
    breaks the triangle inequality: models built in code are only held to the first two.)"""
    if not math.isfinite(mass) or mass < 0.0:
        raise ModelError(
            f"{where}: {what} has mass {mass:g} kg; a mass must be > 0 (or 0 for a massless "
            "link on a fixed joint)"
        )
    if strict and mass > MAX_MASS:
        raise ModelError(
            f"{where}: {what} has mass {mass:g} kg, more than any arm's link: a mass must be "
            f"at most {MAX_MASS:g} kg (a typo in its <mass value>?)"
        )
    if not np.all(np.isfinite(inertia)):
        raise ModelError(f"{where}: {what} has an inertia that is not finite")
    if strict and float(np.max(np.abs(inertia))) > MAX_MOMENT:
        raise ModelError(
            f"{where}: {what} has an inertia entry of {float(np.max(np.abs(inertia))):g} "
            f"kg m^2: it must be at most {MAX_MOMENT:g} kg m^2 (a typo in its <inertia>?)"
        )
    moments = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    tol = 1e-9 * max(1e-12, float(np.max(np.abs(moments))))
    a, b, c = moments
    if a < -tol or (strict and a + b < c - tol):
        shown = ", ".join(f"{x:.4g}" for x in moments)
        rule = (
            "not positive semi-definite (a negative moment)"
            if a < -tol
            else "breaking the triangle inequality (each moment must be at most the sum of "
            "the other two)"
        )
        raise ModelError(
            f"{where}: {what} has an inertia that is not physical: principal moments "
            f"({shown}) kg m^2, {rule}"
        )
    if strict and mass == 0.0 and c > tol:
        raise ModelError(
            f"{where}: {what} has mass 0 but a rotational inertia (principal moments up to "
            f"{c:.4g} kg m^2); give it a mass > 0"
        )


def _check_mass_matrix(model: pin.Model, name: str) -> None:
    """M(q) must be positive definite (at the neutral pose and at one more pose)."""
    data = model.createData()
    lo, hi = np.array(model.lowerPositionLimit), np.array(model.upperPositionLimit)
    other = np.clip(np.resize([0.7, -1.1, 0.4, 1.3, -0.6, 0.9, -1.4], model.nq), lo, hi)
    for q in (np.array(pin.neutral(model)), np.nan_to_num(other)):
        M = np.array(pin.crba(model, data, q))
        M = np.triu(M) + np.triu(M, 1).T
        try:
            np.linalg.cholesky(M)
            continue
        except np.linalg.LinAlgError:
            pass
        values, vectors = np.linalg.eigh(M)
        j = int(np.argmax(np.abs(vectors[:, 0]))) + 1
        raise ModelError(
            f"model {name!r}: the mass matrix M(q) is not positive definite at q = "
            f"{np.round(q, 4).tolist()} (smallest eigenvalue {values[0]:.3g}); joint "
            f"{model.names[j]!r} (link {_link_name(model, j)!r}) moves no mass or inertia "
            "about its axis: give its link a mass and an inertia"
        )


def check_urdf_inertials(path: str, locked: tuple[str, ...] | list[str] = ()) -> None:
    """The links' ``<inertial>`` as written in the URDF, before Pinocchio reads it (it reads
    a number it cannot parse as 0, with a warning on stderr): masses and inertias numbers,
    physical, and a mass > 0 on every link a moving joint carries; no floating joint; one
    root link; no mimic joint among those not ``locked``. A moving link without
    ``<inertial>`` gives a :class:`~smcvel_pin.exceptions.ModelWarning`."""
    try:
        root = ElementTree.parse(path).getroot()
    except (ElementTree.ParseError, OSError) as exc:
        raise ModelError(f"URDF file {path!r} could not be parsed: {exc}") from exc
    if root.tag != "robot":
        raise ModelError(
            f"URDF file {path!r}: its root element is <{root.tag}>, a URDF's is <robot>"
        )
    _check_tree(root, path, locked)
    moved = {}
    for joint in root.iter("joint"):
        kind, child = joint.get("type", ""), joint.find("child")
        if kind == "floating":
            raise ModelError(
                f"URDF file {path!r}: joint {joint.get('name')!r} is 'floating': a floating "
                "base is not supported, only fixed-base arms"
            )
        if kind == "planar":
            raise ModelError(
                f"URDF file {path!r}: joint {joint.get('name')!r} is 'planar' (3 degrees of "
                "freedom); only one-degree-of-freedom joints (revolute, prismatic) are supported"
            )
        if kind != "fixed" and child is not None:
            moved[child.get("link")] = joint.get("name")
    where = f"URDF file {path!r}"
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            lname = link.get("name")
            if lname in moved and moved[lname] not in locked:
                val.warn_user(
                    f"{where}: link {lname!r}, moved by joint {moved[lname]!r}, has no "
                    "<inertial>: it is taken as massless (give it one, with its mass and "
                    "inertia, if it has any)",
                    ModelWarning,
                )
            continue
        lname = link.get("name")
        mass_el, inertia_el = inertial.find("mass"), inertial.find("inertia")
        mass = _urdf_number(mass_el, "value", f"link {lname!r}: mass", where)
        if inertia_el is None:
            raise ModelError(f"{where}: link {lname!r} has an <inertial> without <inertia>")
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        ixx, ixy, ixz, iyy, iyz, izz = (
            _urdf_number(inertia_el, k, f"link {lname!r}: inertia {k}", where) for k in keys
        )
        inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        _check_inertia(mass, inertia, f"link {lname!r}", where)
        if mass == 0.0 and lname in moved:
            raise ModelError(
                f"{where}: link {lname!r} has mass 0 but joint {moved[lname]!r} moves it; "
                "give it a mass > 0 (only links on fixed joints may be massless)"
            )


def _check_tree(root: ElementTree.Element, path: str, locked: tuple[str, ...] | list[str]) -> None:
    """One root link (what urdfdom says only on stderr) and no mimic joint left free."""
    links = [link.get("name") for link in root.iter("link")]
    children = {
        c.get("link") for joint in root.iter("joint") if (c := joint.find("child")) is not None
    }
    roots = [name for name in links if name not in children]
    if len(roots) > 1:
        shown = ", ".join(map(repr, roots[:4])) + (" ..." if len(roots) > 4 else "")
        raise ModelError(
            f"URDF file {path!r} has {len(roots)} root links ({shown}): every link but the "
            "base must be the child of a joint; attach the others with a joint or remove them"
        )
    for joint in root.iter("joint"):
        mimic, name = joint.find("mimic"), joint.get("name")
        # a fixed joint with a <mimic> (talos' gripper) does not move: nothing to mimic
        if mimic is not None and name not in locked and joint.get("type") != "fixed":
            raise ModelError(
                f"URDF file {path!r}: joint {name!r} mimics joint {mimic.get('joint')!r} "
                "(<mimic>): mimic joints are not supported (they would move as independent, "
                f"actuated joints); lock it (locked_joints=[{name!r}], --locked-joints "
                f"{name}) or remove its <mimic>"
            )


def _urdf_number(element: ElementTree.Element | None, key: str, what: str, where: str) -> float:
    text = None if element is None else element.get(key)
    if text is None:
        raise ModelError(f"{where}: {what} is missing")
    try:
        x = float(text)
    except ValueError:
        x = math.nan
    if not math.isfinite(x):
        raise ModelError(f"{where}: {what} = {text!r} is not a finite number")
    return x


__all__ = ["check_arm", "check_urdf_inertials"]
