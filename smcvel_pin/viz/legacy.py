"""Browser visualization in meshcat: a live view, real-time replay and offline HTML replays.

Three things are drawn, in the same way live and in exported files:

* the arm, from the URDF visual geometry (primitives and .dae/.stl/.obj meshes, e.g. the
  UR5's and the Panda's from example-robot-data), at the actual joint angles q;
* a translucent *ghost* of the arm at the reference angles ψ_d (``q_ref``), when given;
* a *trail* of the tool-frame positions (the actual one, and the reference one with the
  ghost), from ``pinocchio.framesForwardKinematics`` and ``data.oMf[robot.tool_frame_id]``.

:class:`ArmViewer` starts its own meshcat server (``meshcat.servers.zmqserver``) as a
subprocess whose web server and ZeroMQ socket are bound to 127.0.0.1 only, on ports chosen
by the operating system. meshcat's own ``meshcat-server`` listens on every interface, which
is why it is not used. The server is stopped by :meth:`ArmViewer.close`, on ``with`` exit,
at interpreter exit, and by itself when its parent process disappears (even after SIGKILL).
The live viewer needs a POSIX system (process groups, ``select`` on pipes).

:func:`export_html` needs no server: it writes one self-contained HTML file (meshcat's
viewer script inlined, meshes and an Animation resampled at ``fps`` embedded, compressed)
that replays the trajectory offline in any recent browser.

Units: times in [s], joint angles in [rad] (or [m] for prismatic joints), positions in [m].
"""

from __future__ import annotations

import argparse
import base64
import gzip
import hashlib
import importlib.util
import math
import mimetypes
import os
import re
import select
import signal
import struct
import subprocess
import sys
import tempfile
import time
import uuid
import warnings
import weakref
import webbrowser
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
import pinocchio as pin

from . import _validation as val
from ._io import atomic_open
from .exceptions import DimensionError, InvalidInputError, SmcvelError, UnknownNameError
from .robot import RobotModel, example_robot_names

__all__ = [
    "GHOST_COLOR",
    "GHOST_OPACITY",
    "ArmViewer",
    "add_viz_arguments",
    "export_html",
    "read_html_commands",
    "resample",
    "robot_from_name",
    "run_viz",
    "scene_paths",
    "trajectory_from_log",
]

#: Root of everything this module draws, in meshcat's scene tree.
ROOT = "/meshcat/smcvel"
#: Colour (RGB in [0, 1]) and opacity of the reference ghost.
GHOST_COLOR = (0.3, 0.95, 0.5)
GHOST_OPACITY = 0.3
#: Colours of the actual and the reference tool trail (0xRRGGBB).
TRAIL_COLOR = 0xFF5500
REFERENCE_TRAIL_COLOR = 0x33DD77
#: Vertical field of view of meshcat's default camera in [deg].
CAMERA_FOV = 75.0
#: Direction from the camera target to the camera, world frame (x forward, z up).
CAMERA_DIRECTION = (0.45, -1.0, 0.4)
#: Largest number of points kept in a live trail.
MAX_TRAIL_POINTS = 5000
#: Seconds to wait for the meshcat server to start and to answer a command.
SERVER_TIMEOUT = 30.0

_FLOAT32_EXT = 0x17  # meshcat's msgpack extension code for a Float32Array
_UINT8_EXT = 0x12  # ... and for a Uint8Array


def scene_paths() -> dict[str, str]:
    """meshcat paths of the parts drawn: "root", "robot", "ghost", "trail", "reference_trail".

    Hide one with ``viewer.set_visible(part, False)`` or, in a page, with
    ``viewer.scene_tree.find(path.split("/").filter(Boolean)).object.visible = false``.
    """
    return {
        "root": ROOT,
        "robot": f"{ROOT}/robot",
        "ghost": f"{ROOT}/ghost",
        "trail": f"{ROOT}/trail",
        "reference_trail": f"{ROOT}/reference_trail",
    }


# ---------------------------------------------------------------------------- inputs
def _as_times(t: Any) -> np.ndarray:
    """t as a finite, strictly increasing float64 vector of at least one sample, in [s]."""
    try:
        arr = np.asarray(t, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"t must be a vector of times in s, got {t!r}") from exc
    if arr.ndim != 1:
        raise DimensionError(f"t must be a 1-D vector of times, got an array of shape {arr.shape}")
    if arr.size == 0:
        raise DimensionError("t is empty: a trajectory needs at least one sample")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise InvalidInputError(f"t[{bad[0]}] = {arr[bad[0]]} is not finite")
    steps = np.flatnonzero(np.diff(arr) <= 0.0)
    if steps.size:
        k = int(steps[0]) + 1
        raise InvalidInputError(
            f"t must be strictly increasing: t[{k}] = {float(arr[k])} s is not greater than "
            f"t[{k - 1}] = {float(arr[k - 1])} s"
        )
    return np.ascontiguousarray(arr)


def _as_samples(q: Any, name: str, samples: int, nq: int | None) -> np.ndarray:
    """q as a finite (samples, nq) float64 array (nq None: any number of columns)."""
    try:
        arr = np.asarray(q, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be an array of joint positions, got {q!r}") from exc
    if arr.ndim == 1 and samples == 1 and nq is not None and arr.size == nq:
        arr = arr.reshape(1, nq)
    if arr.ndim != 2:
        raise DimensionError(
            f"{name} must be a 2-D array (one row per sample of t), got an array of shape "
            f"{arr.shape}"
        )
    if arr.shape[0] != samples:
        raise DimensionError(f"{name} has {arr.shape[0]} rows but t has {samples} samples")
    if nq is not None and arr.shape[1] != nq:
        raise DimensionError(f"{name} has {arr.shape[1]} columns, the model has nq = {nq}")
    if nq is None and arr.shape[1] == 0:
        raise DimensionError(f"{name} has no columns")
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        i, j = (int(v) for v in bad[0])
        raise InvalidInputError(f"{name}[{i}, {j}] = {arr[i, j]} is not finite")
    return np.ascontiguousarray(arr)


def _check_trajectory(
    robot: RobotModel, t: Any, q: Any, q_ref: Any = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Checked (t, q, q_ref) for ``robot``; raises an error naming the bad value."""
    if not isinstance(robot, RobotModel):
        raise InvalidInputError(f"robot must be a RobotModel, got {type(robot).__name__}")
    times = _as_times(t)
    qs = _as_samples(q, "q", times.size, robot.nq)
    refs = None if q_ref is None else _as_samples(q_ref, "q_ref", times.size, robot.nq)
    return times, qs, refs


def _positive(value: Any, name: str, unit: str = "") -> float:
    return val.scalar(value, name, minimum=0.0, strict=True, unit=unit)


def trajectory_from_log(log: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(t, q, q_ref) of a simulation log.

    Args:
        log: any object with attributes ``t`` (K,) in [s], ``q`` (K, n) and optionally
            ``q_ref`` (K, n) (missing or None: no reference), e.g. a ``SimulationLog``; a
            mapping with those keys (a dict, an ``np.load`` of a .npz file) works too.

    Returns:
        float64 copies: t strictly increasing, q and q_ref finite, of matching shapes.
    """

    def get(name: str) -> Any:
        if hasattr(log, name):
            return getattr(log, name)
        if isinstance(log, Mapping) or hasattr(log, "files"):
            try:
                return log[name]
            except KeyError:
                return None
        return None

    t, q, q_ref = get("t"), get("q"), get("q_ref")
    if t is None or q is None:
        missing = " and ".join(n for n, v in (("t", t), ("q", q)) if v is None)
        raise InvalidInputError(
            f"log {type(log).__name__} has no {missing}: a log needs attributes t (K,) and "
            "q (K, n), and optionally q_ref (K, n)"
        )
    times = _as_times(t)
    qs = _as_samples(q, "q", times.size, None)
    refs = None if q_ref is None else _as_samples(q_ref, "q_ref", times.size, qs.shape[1])
    return times.copy(), qs.copy(), None if refs is None else refs.copy()


def resample(
    t: np.ndarray, q: np.ndarray, fps: float, q_ref: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Linear resampling of a trajectory at ``fps`` frames per second.

    Frames are at t[0] + k / fps, plus t[-1] when the duration is not a whole number of
    frame periods: a 4 s log gives 121 frames at 30 fps, whatever its own sample rate.
    Arrays are expected checked (see :func:`trajectory_from_log`).
    """
    fps = _positive(fps, "fps", "frames/s")
    t = np.asarray(t, dtype=np.float64)
    if t.size == 1:
        return t.copy(), np.array(q, dtype=np.float64), None if q_ref is None else np.array(q_ref)
    duration = float(t[-1] - t[0])
    count = math.floor(duration * fps + 1e-9) + 1
    frames = t[0] + np.arange(count) / fps
    if frames[-1] < t[-1] - 1e-9 * max(1.0, abs(t[-1])):
        frames = np.append(frames, t[-1])
    frames[-1] = min(frames[-1], t[-1])

    def interp(x: np.ndarray) -> np.ndarray:
        return np.column_stack([np.interp(frames, t, x[:, j]) for j in range(x.shape[1])])

    return frames, interp(np.asarray(q)), None if q_ref is None else interp(np.asarray(q_ref))


# ---------------------------------------------------------------------------- three.js JSON
def _uid(*parts: object) -> str:
    """A deterministic UUID (the same scene gives byte-identical files)."""
    return str(uuid.uuid5(uuid.NAMESPACE_URL, "smcvel-pin/" + "/".join(str(p) for p in parts)))


def _colour(rgb: Iterable[float]) -> int:
    r, g, b = (min(max(float(c), 0.0), 1.0) for c in list(rgb)[:3])
    return (round(r * 255) << 16) | (round(g * 255) << 8) | round(b * 255)


def _column_major(matrix: np.ndarray) -> list[float]:
    """A 4x4 matrix as three.js wants it (Matrix4.fromArray is column-major)."""
    return [float(v) for v in np.asarray(matrix, dtype=np.float64).T.ravel()]


def _material(uid: str, colour: int, opacity: float = 1.0, kind: str = "MeshPhongMaterial") -> dict:
    transparent = opacity < 1.0
    material = {
        "uuid": uid,
        "type": kind,
        "color": int(colour),
        "side": 2,  # THREE.DoubleSide
        "transparent": transparent,
        "opacity": float(opacity),
        "depthWrite": not transparent,
    }
    if transparent:  # pushed back in depth: where it coincides with the arm, the arm wins
        material.update(polygonOffset=True, polygonOffsetFactor=2.0, polygonOffsetUnits=2.0)
    return material


def _object(uid: str, geometries: list[dict], materials: list[dict], obj: dict) -> dict:
    return {
        "metadata": {"version": 4.5, "type": "Object"},
        "geometries": geometries,
        "materials": materials,
        "object": {"uuid": uid, **obj},
    }


def _rotation_y_to_z() -> np.ndarray:
    """three.js cylinders and cones have their axis along y; coal's are along z."""
    m = np.eye(4)
    m[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]
    return m


def _scale(scale: Iterable[float]) -> np.ndarray:
    return np.diag([*(float(s) for s in scale), 1.0])


def _translation(p: Iterable[float]) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = list(p)
    return m


@dataclass
class _Shape:
    """One visual geometry converted for meshcat."""

    geometries: list[dict]  # three.js geometry JSON, the first one is the main shape
    intrinsic: np.ndarray  # 4x4 from the three.js shape to the pinocchio geometry frame
    children: list[tuple[dict, np.ndarray]] | None = None  # extra (geometry, pose): capsules
    mesh_file: Path | None = None  # a mesh file (.dae/.stl/.obj), drawn from its data
    half: np.ndarray | None = None  # box (centre, half sizes) in the geometry frame, [m]
    centre: np.ndarray | None = None

    def corners(self) -> np.ndarray:
        """The 8 corners (8, 3) of the shape's box in its geometry frame in [m]."""
        c = np.zeros(3) if self.centre is None else self.centre
        h = np.zeros(3) if self.half is None else self.half
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        return c + signs * h


def _read_text(path: Path) -> str:
    return path.read_bytes().decode("utf-8", errors="replace")


def _mesh_payload(path: Path) -> tuple[str, Any]:
    """(format, data) of a mesh file for meshcat: text for dae/obj, bytes for stl."""
    suffix = path.suffix.lower()
    if suffix == ".stl":
        import umsgpack

        return "stl", umsgpack.Ext(_UINT8_EXT, path.read_bytes())
    return suffix[1:], _read_text(path)


def _dae_resources(path: Path) -> dict[str, str]:
    """Texture images of a Collada file as data: URIs, so nothing is fetched later."""
    ns = "{http://www.collada.org/2005/11/COLLADASchema}"
    try:
        images = ET.parse(path).find(f"{ns}library_images")
    except ET.ParseError:
        return {}
    resources: dict[str, str] = {}
    if images is None:
        return resources
    for element in images.iter():
        name = (element.text or "").strip()
        if not element.tag.endswith("init_from") or not name:
            continue
        file = Path(name) if Path(name).is_absolute() else path.parent / name
        if not file.is_file():
            warnings.warn(f"texture {name!r} of {path} not found", stacklevel=3)
            continue
        mime = mimetypes.guess_type(file.name)[0] or "image/png"
        resources[name] = f"data:{mime};base64," + base64.b64encode(file.read_bytes()).decode()
    return resources


def _shape(geom: pin.GeometryObject) -> _Shape | None:
    """Convert a pinocchio visual geometry (coal primitive or mesh file), or None."""
    scale = np.asarray(geom.meshScale, dtype=np.float64).reshape(3)
    mesh_path = Path(geom.meshPath) if geom.meshPath else None
    if mesh_path is not None and mesh_path.suffix.lower() in (".dae", ".stl", ".obj"):
        if not mesh_path.is_file():
            warnings.warn(f"mesh {mesh_path} of {geom.name!r} not found: not drawn", stacklevel=3)
            return None
        centre = half = None
        vertices = getattr(geom.geometry, "vertices", None)  # coal's copy of the mesh
        if callable(vertices):
            try:
                v = np.asarray(vertices(), dtype=np.float64).reshape(-1, 3) * scale
                if v.size:
                    lo, hi = v.min(axis=0), v.max(axis=0)
                    centre, half = (lo + hi) / 2.0, (hi - lo) / 2.0
            except (RuntimeError, ValueError, TypeError):
                pass
        return _Shape([], _scale(scale), mesh_file=mesh_path, half=half, centre=centre)
    shape = geom.geometry
    kind = type(shape).__name__
    uid = _uid("geometry", geom.name)
    if kind == "Box":
        size = 2.0 * np.asarray(shape.halfSide, dtype=np.float64)
        g = {
            "uuid": uid,
            "type": "BoxGeometry",
            "width": size[0],
            "height": size[1],
            "depth": size[2],
        }
        return _Shape([_floats(g)], _scale(scale), half=size * scale / 2.0)
    if kind == "Sphere":
        g = {
            "uuid": uid,
            "type": "SphereGeometry",
            "radius": float(shape.radius),
            "widthSegments": 32,
            "heightSegments": 16,
        }
        return _Shape([g], _scale(scale), half=float(shape.radius) * scale)
    if kind == "Ellipsoid":
        g = {
            "uuid": uid,
            "type": "SphereGeometry",
            "radius": 1.0,
            "widthSegments": 32,
            "heightSegments": 16,
        }
        radii = np.asarray(shape.radii, dtype=np.float64) * scale
        return _Shape([g], _scale(radii), half=radii)
    if kind in ("Cylinder", "Cone", "Capsule"):
        r, h = float(shape.radius), 2.0 * float(shape.halfLength)
        top = 0.0 if kind == "Cone" else r
        g = {
            "uuid": uid,
            "type": "CylinderGeometry",
            "radiusTop": top,
            "radiusBottom": r,
            "height": h,
            "radialSegments": 48,
            "openEnded": False,
        }
        intrinsic = _scale(scale) @ _rotation_y_to_z()
        half = np.array([r, r, h / 2 + (r if kind == "Capsule" else 0.0)]) * scale
        children = None
        if kind == "Capsule":  # a cylinder with a sphere at each end
            cap = {
                "uuid": _uid("geometry", geom.name, "cap"),
                "type": "SphereGeometry",
                "radius": r,
                "widthSegments": 32,
                "heightSegments": 16,
            }
            children = [
                (cap, _translation((0.0, h / 2, 0.0))),
                (cap, _translation((0.0, -h / 2, 0.0))),
            ]
        return _Shape([g], intrinsic, children=children, half=half)
    warnings.warn(
        f"visual geometry {geom.name!r} ({kind}) is not supported by the meshcat view: not drawn",
        stacklevel=3,
    )
    return None


def _floats(d: dict) -> dict:
    return {k: float(v) if isinstance(v, (np.floating, np.integer)) else v for k, v in d.items()}


def _node_name(name: str) -> str:
    return re.sub(r"[/\s]+", "_", name) or "geometry"


# ---------------------------------------------------------------------------- scene
class _Scene:
    """The meshcat commands (plain dicts) that draw one robot, its ghost and its trails."""

    def __init__(self, robot: RobotModel, *, ghost: bool, trail: bool) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.visual = robot.visual_model
        self.visual_data = pin.GeometryData(self.visual) if self.visual is not None else None
        self.ghost = bool(ghost)
        self.trail = bool(trail)
        self.paths = scene_paths()
        self.parts: list[tuple[int, str, _Shape]] = []  # (geometry id, node name, shape)
        self.moving: list[bool] = []  # attached to a joint (not to the world): has a ghost
        names: set[str] = set()
        if self.visual is not None:
            for gid, geom in enumerate(self.visual.geometryObjects):
                shape = _shape(geom)
                if shape is None:
                    continue
                name = _node_name(geom.name)
                while name in names:
                    name += "_"
                names.add(name)
                self.parts.append((gid, name, shape))
                self.moving.append(int(geom.parentJoint) != 0)
        if not self.parts:
            warnings.warn(
                f"robot {robot.name!r} has no visual geometry the viewer can draw: only the "
                "tool trail is shown",
                stacklevel=3,
            )

    # .................................................................. loading
    def _part_object(self, gid: int, name: str, shape: _Shape, ghost: bool) -> dict:
        geom = self.visual.geometryObjects[gid]  # type: ignore[union-attr]
        tag = "ghost" if ghost else "robot"
        uid = _uid(tag, "object", name)
        if ghost:
            mat = _material(_uid(tag, "material", name), _colour(GHOST_COLOR), GHOST_OPACITY)
        else:
            rgba = np.asarray(geom.meshColor, dtype=np.float64)
            mat = _material(_uid(tag, "material", name), _colour(rgba[:3]), float(rgba[3]))
        matrix = _column_major(shape.intrinsic)
        if shape.mesh_file is not None:
            fmt, data = _mesh_payload(shape.mesh_file)
            if fmt == "dae" and not ghost:
                # the mesh's own materials and textures (meshcat ignores ours for those)
                return _object(
                    uid,
                    [],
                    [],
                    {
                        "type": "_meshfile_object",
                        "format": "dae",
                        "data": data,
                        "resources": _dae_resources(shape.mesh_file),
                        "matrix": matrix,
                    },
                )
            gu = _uid(tag, "geometry", name)
            g = {"uuid": gu, "type": "_meshfile_geometry", "format": fmt, "data": data}
            return _object(
                uid,
                [g],
                [mat],
                {
                    "type": "Mesh",
                    "geometry": gu,
                    "material": mat["uuid"],
                    "matrix": matrix,
                },
            )
        geometries = [dict(g) for g in shape.geometries]
        obj: dict[str, Any] = {
            "type": "Mesh",
            "geometry": geometries[0]["uuid"],
            "material": mat["uuid"],
            "matrix": matrix,
        }
        if shape.children:
            cap = dict(shape.children[0][0])
            geometries.append(cap)
            kids = [
                {
                    "uuid": _uid(tag, "cap", name, k),
                    "type": "Mesh",
                    "geometry": cap["uuid"],
                    "material": mat["uuid"],
                    "matrix": _column_major(pose),
                }
                for k, (_, pose) in enumerate(shape.children)
            ]
            obj["children"] = kids
        return _object(uid, geometries, [mat], obj)

    def load_commands(self, with_ghost: bool) -> Iterator[dict]:
        """set_object commands for the arm (and its ghost)."""
        for gid, name, shape in self.parts:
            yield {
                "type": "set_object",
                "path": f"{self.paths['robot']}/{name}",
                "object": self._part_object(gid, name, shape, ghost=False),
            }
        if with_ghost:  # the parts fixed to the world would hide under the arm's own
            for (gid, name, shape), moving in zip(self.parts, self.moving, strict=True):
                if moving:
                    yield {
                        "type": "set_object",
                        "path": f"{self.paths['ghost']}/{name}",
                        "object": self._part_object(gid, name, shape, ghost=True),
                    }

    @staticmethod
    def line_command(path: str, points: np.ndarray, colour: int, tag: str) -> dict:
        """set_object of a polyline through ``points`` (N, 3) in [m]."""
        import umsgpack

        pts = np.ascontiguousarray(points, dtype=np.float32).reshape(-1, 3)
        gu, mu = _uid(tag, "line-geometry"), _uid(tag, "line-material")
        geometry = {
            "uuid": gu,
            "type": "BufferGeometry",
            "data": {
                "attributes": {
                    "position": {
                        "itemSize": 3,
                        "type": "Float32Array",
                        "array": umsgpack.Ext(_FLOAT32_EXT, pts.tobytes()),
                        "normalized": False,
                    }
                }
            },
        }
        material = _material(mu, colour, kind="LineBasicMaterial")
        material["linewidth"] = 2.0
        obj = {"type": "Line", "geometry": gu, "material": mu, "frustumCulled": False}
        if tag == "trail":  # drawn last: on top of the reference trail where they coincide
            obj["renderOrder"] = 1
        return {
            "type": "set_object",
            "path": path,
            "object": _object(_uid(tag, "line"), [geometry], [material], obj),
        }

    # .................................................................. kinematics
    def poses(self, q: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
        """Placements (4x4, world) of the drawn geometries and the tool position at q."""
        pin.framesForwardKinematics(self.model, self.data, q)
        tool = np.array(self.data.oMf[self.robot.tool_frame_id].translation)
        if self.visual is None or not self.parts:
            return [], tool
        pin.updateGeometryPlacements(self.model, self.data, self.visual, self.visual_data)
        oMg = self.visual_data.oMg  # type: ignore[union-attr]
        return [np.array(oMg[gid].homogeneous) for gid, _, _ in self.parts], tool

    def tool_path(self, qs: np.ndarray) -> np.ndarray:
        """Tool-frame positions (K, 3) in [m] along a trajectory."""
        return np.array([self.poses(q)[1] for q in qs]).reshape(-1, 3)

    def pose_commands(self, q: np.ndarray, part: str) -> tuple[list[dict], np.ndarray]:
        """set_transform commands placing the arm (part "robot") or the ghost at q."""
        poses, tool = self.poses(q)
        base = self.paths[part]
        cmds = [
            {"type": "set_transform", "path": f"{base}/{name}", "matrix": _column_major(T)}
            for (_, name, _), moving, T in zip(self.parts, self.moving, poses, strict=True)
            if moving or part == "robot"
        ]
        return cmds, tool

    # .................................................................. framing
    def reach(self) -> float:
        """Rough reach of the arm in [m]: the joint offsets and the tool offset added up."""
        placements = list(self.model.jointPlacements)[1:]
        total = sum(float(np.linalg.norm(p.translation)) for p in placements)
        frame = self.model.frames[self.robot.tool_frame_id]
        total += float(np.linalg.norm(frame.placement.translation))
        return max(total, 0.05)

    def bounds(self, trajectories: Iterable[np.ndarray]) -> tuple[np.ndarray, float]:
        """Centre and radius in [m] of a sphere holding the arm along the trajectories.

        The bounding boxes of the drawn shapes are placed at (up to 200 samples of) each
        trajectory; the sphere is the one around the box holding them all.
        """
        corners = [shape.corners() for _, _, shape in self.parts]
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for qs in trajectories:
            step = max(1, len(qs) // 200)
            for q in qs[::step]:
                poses, tool = self.poses(q)
                pts = [tool[None, :]]
                pts += [c @ T[:3, :3].T + T[:3, 3] for c, T in zip(corners, poses, strict=True)]
                stacked = np.vstack(pts)
                lo = np.minimum(lo, stacked.min(axis=0))
                hi = np.maximum(hi, stacked.max(axis=0))
        if not np.all(np.isfinite(lo)):
            return np.zeros(3), self.reach()
        centre = (lo + hi) / 2.0
        radius = max(float(np.linalg.norm(hi - lo)) / 2.0, 0.05)
        return centre, radius

    def framing_commands(self, centre: np.ndarray, radius: float) -> list[dict]:
        """Aim meshcat's camera at ``centre`` so that a sphere of ``radius`` fills the view.

        meshcat 0.3's orbit camera always looks at the world origin, so the drawn scene
        (and the grid) is shifted by -centre instead; the camera sits along
        :data:`CAMERA_DIRECTION`, and the grid's cells are scaled to the arm's size.
        """
        centre = np.asarray(centre, dtype=np.float64)
        direction = np.asarray(CAMERA_DIRECTION, dtype=np.float64)
        direction /= np.linalg.norm(direction)
        distance = 1.05 * radius / math.tan(math.radians(CAMERA_FOV / 2.0))
        v = distance * direction
        shift = _translation(-centre)
        grid_scale = float(np.clip(radius / 2.5, 0.02, 1.0))
        grid = shift @ _scale((grid_scale,) * 3)
        return [
            {"type": "set_transform", "path": self.paths["root"], "matrix": _column_major(shift)},
            {"type": "set_transform", "path": "/Grid", "matrix": _column_major(grid)},
            {"type": "set_property", "path": "/Axes", "property": "visible", "value": False},
            # the camera's parent frame is y-up: world (x, y, z) is (x, z, -y) there
            {
                "type": "set_property",
                "path": "/Cameras/default/rotated/<object>",
                "property": "position",
                "value": [float(v[0]), float(v[2]), float(-v[1])],
            },
        ]

    @staticmethod
    def visible(path: str, visible: bool) -> dict:
        return {"type": "set_property", "path": path, "property": "visible", "value": visible}


# ---------------------------------------------------------------------------- HTML export
_HTML_HEAD = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; font-family: sans-serif; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#smcvel-caption {{ position: absolute; left: 8px; top: 6px; color: #fff; font-size: 13px;
  text-shadow: 0 0 3px #000; pointer-events: none; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="smcvel-caption">{caption}</div>
<script>
"""
_HTML_VIEWER = """
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
</script>
<script id="smcvel-data" type="application/json">
"""
_HTML_TAIL = """
</script>
<script>
// Offline replay written by smcvel-pin: every meshcat command is embedded (gzip, base64);
// large mesh files are stored once in "blobs" and referenced from the commands.
(async function () {
  async function inflate(text) {
    const raw = Uint8Array.from(atob(text), (c) => c.charCodeAt(0));
    const stream = new Blob([raw]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Uint8Array(await new Response(stream).arrayBuffer());
  }
  const payload = JSON.parse(document.getElementById("smcvel-data").textContent);
  const blobs = [];
  for (const blob of payload.blobs) {
    const raw = await inflate(blob.data);
    blobs.push(blob.kind === "text" ? new TextDecoder().decode(raw) : raw);
  }
  const resolve = (x) => (x && typeof x === "object" && x.smcvel_blob !== undefined)
    ? blobs[x.smcvel_blob] : x;
  const handle = viewer.handle_command.bind(viewer);
  viewer.handle_command = function (cmd) {
    if (cmd.type === "set_object") {
      const o = cmd.object;
      if (o.object && o.object.data !== undefined) o.object.data = resolve(o.object.data);
      for (const g of o.geometries || []) {
        if (g.data !== undefined) g.data = resolve(g.data);
      }
    }
    handle(cmd);
  };
  const stream = await inflate(payload.commands);
  const view = new DataView(stream.buffer);
  for (let i = 0; i < stream.length;) {
    const n = view.getUint32(i);
    i += 4;
    viewer.handle_command_bytearray(stream.slice(i, i + n));
    i += n;
  }
  window.smcvelReady = true;
})().catch(function (err) {
  console.error(err);
  window.smcvelError = String(err);
  document.getElementById("smcvel-caption").textContent =
    "This replay could not be loaded (" + err + "); it needs a recent browser.";
});
</script>
</body>
</html>
"""


def _viewer_script() -> str:
    """meshcat's viewer bundle (three.js and all), read from the installed package.

    The package is located, not imported (importing it pulls in IPython).
    """
    spec = importlib.util.find_spec("meshcat")
    if spec is None or not spec.submodule_search_locations:
        raise SmcvelError("meshcat is not installed: 'pip install meshcat'")
    path = Path(next(iter(spec.submodule_search_locations))) / "viewer" / "dist" / "main.min.js"
    if not path.is_file():
        raise SmcvelError(f"meshcat's viewer script {path} is missing: reinstall meshcat")
    text = path.read_text(encoding="utf-8")
    if re.search(r"</script", text, re.IGNORECASE):  # cannot be inlined as is
        text = re.sub(r"</(script)", r"<\\/\1", text, flags=re.IGNORECASE)
    return text


def _b64gzip(data: bytes) -> str:
    return base64.b64encode(gzip.compress(data, compresslevel=6, mtime=0)).decode("ascii")


def _encode_command(cmd: dict) -> bytes:
    """One command as meshcat's msgpack bytes."""
    import umsgpack

    return umsgpack.packb(cmd)


class _BlobTable:
    """Large mesh payloads stored once (the ghost and repeated meshes share them)."""

    MIN_SIZE = 4096

    def __init__(self) -> None:
        self.index: dict[str, int] = {}
        self.blobs: list[dict[str, str]] = []

    def take(self, data: Any) -> Any:
        import umsgpack

        if isinstance(data, str) and len(data) >= self.MIN_SIZE:
            raw, kind = data.encode("utf-8"), "text"
        elif isinstance(data, umsgpack.Ext) and len(data.data) >= self.MIN_SIZE:
            raw, kind = bytes(data.data), "bytes"
        else:
            return data
        key = kind + hashlib.sha256(raw).hexdigest()
        if key not in self.index:
            self.index[key] = len(self.blobs)
            self.blobs.append({"kind": kind, "data": _b64gzip(raw)})
        return {"smcvel_blob": self.index[key]}

    def strip(self, cmd: dict) -> dict:
        if cmd.get("type") != "set_object":
            return cmd
        obj = cmd["object"]
        if "data" in obj.get("object", {}):
            obj["object"]["data"] = self.take(obj["object"]["data"])
        for g in obj.get("geometries", []):
            if "data" in g:
                g["data"] = self.take(g["data"])
        return cmd


def _animation_command(
    keys: np.ndarray,
    fps: float,
    nodes: dict[str, list[np.ndarray]],
    lines: dict[str, int],
    loop: bool,
) -> dict:
    """meshcat set_animation: a transform track per node, a growing draw range per line.

    ``keys`` are the key times in frames of the clip's ``fps``: (t_k - t_0) * fps.
    """
    animations = []
    times = [float(k) for k in keys]
    for path, poses in nodes.items():
        positions, quaternions = [], []
        for k, T in zip(times, poses, strict=True):
            quat = pin.Quaternion(np.ascontiguousarray(T[:3, :3])).coeffs()  # x, y, z, w
            positions.append({"time": k, "value": [float(v) for v in T[:3, 3]]})
            quaternions.append({"time": k, "value": [float(v) for v in quat]})
        animations.append(
            {
                "path": path,
                "clip": {
                    "fps": float(fps),
                    "name": "default",
                    "tracks": [
                        {"name": ".position", "type": "vector3", "keys": positions},
                        {"name": ".quaternion", "type": "quaternion", "keys": quaternions},
                    ],
                },
            }
        )
    for path, count in lines.items():  # show the first k + 1 points at frame k
        steps = [{"time": k, "value": float(min(i + 1, count))} for i, k in enumerate(times)]
        animations.append(
            {
                "path": f"{path}/<object>",
                "clip": {
                    "fps": float(fps),
                    "name": "default",
                    "tracks": [
                        {"name": ".geometry[drawRange].count", "type": "number", "keys": steps}
                    ],
                },
            }
        )
    return {
        "type": "set_animation",
        "path": "",
        "animations": animations,
        "options": {"play": True, "repetitions": math.inf if loop else 1},
    }


def _export_commands(
    robot: RobotModel,
    t: np.ndarray,
    q: np.ndarray,
    q_ref: np.ndarray | None,
    fps: float,
    ghost: bool,
    trail: bool,
    loop: bool,
) -> tuple[list[dict], int]:
    scene = _Scene(robot, ghost=ghost, trail=trail)
    frames_t, qs, refs = resample(t, q, fps, q_ref)
    show_ghost = ghost and refs is not None
    cmds: list[dict] = []
    centre, radius = scene.bounds([qs] if refs is None else [qs, refs])
    cmds += scene.framing_commands(centre, radius)
    cmds += scene.load_commands(with_ghost=show_ghost)
    paths = scene.paths
    nodes: dict[str, list[np.ndarray]] = {}
    tool = np.zeros((len(qs), 3))
    for k, qk in enumerate(qs):
        poses, tool[k] = scene.poses(qk)
        for (_, name, _), T in zip(scene.parts, poses, strict=True):
            nodes.setdefault(f"{paths['robot']}/{name}", []).append(T)
    ref_tool = None
    if refs is not None:
        ref_tool = np.zeros((len(refs), 3))
        for k, rk in enumerate(refs):
            poses, ref_tool[k] = scene.poses(rk)
            if show_ghost:
                for (_, name, _), moving, T in zip(scene.parts, scene.moving, poses, strict=True):
                    if moving:
                        nodes.setdefault(f"{paths['ghost']}/{name}", []).append(T)
    for path, poses in nodes.items():  # the first frame, also shown before playing
        cmds.append({"type": "set_transform", "path": path, "matrix": _column_major(poses[0])})
    lines: dict[str, int] = {}
    if trail and len(qs) > 1:
        cmds.append(scene.line_command(paths["trail"], tool, TRAIL_COLOR, "trail"))
        lines[paths["trail"]] = len(qs)
        if ref_tool is not None:
            cmds.append(
                scene.line_command(
                    paths["reference_trail"], ref_tool, REFERENCE_TRAIL_COLOR, "reference_trail"
                )
            )
            lines[paths["reference_trail"]] = len(qs)
    if len(qs) > 1:
        keys = (frames_t - frames_t[0]) * fps  # in frames: exact even for a ragged last one
        cmds.append(_animation_command(keys, fps, nodes, lines, loop))
    return cmds, len(qs)


def _atomic_write(path: Path, chunks: Iterable[str]) -> None:
    """Write text to ``path`` whole or not at all (see :mod:`smcvel_pin._io`)."""
    with atomic_open(path, "w") as f:
        for chunk in chunks:
            f.write(chunk)


def _html_escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def export_html(
    robot: RobotModel,
    t: Any,
    q: Any,
    q_ref: Any = None,
    path: str | os.PathLike[str] = "smcvel-replay.html",
    *,
    fps: float = 30.0,
    ghost: bool = True,
    trail: bool = True,
    loop: bool = True,
    title: str | None = None,
) -> Path:
    """Write a self-contained HTML file that replays a trajectory in a browser, offline.

    Args:
        robot: the arm; its URDF visual geometry is embedded (meshes included).
        t: sample times (K,) in [s], strictly increasing.
        q: joint positions (K, nq) of the actual arm.
        q_ref: reference positions ψ_d (K, nq), drawn as a translucent ghost, or None.
        path: the file to write (folders are created); written atomically.
        fps: frames per second of the embedded meshcat Animation (the log is resampled).
        ghost: draw the reference ghost (when q_ref is given).
        trail: draw the tool-tip trails (actual, and reference with q_ref).
        loop: replay in a loop (else once).
        title: page title; default from the robot name and the duration.

    Returns:
        The path written. The page needs no server and fetches nothing: meshcat's viewer
        script, the meshes and the animation are inside (gzip + base64; decoding uses the
        browser's DecompressionStream, available in all current browsers).
    """
    times, qs, refs = _check_trajectory(robot, t, q, q_ref)
    fps = _positive(fps, "fps", "frames/s")
    out = Path(os.fspath(path))
    if out.exists() and out.is_dir():
        raise InvalidInputError(f"path {str(out)!r} is a folder, not a file name")
    duration = float(times[-1] - times[0])
    if title is None:
        title = f"smcvel-pin replay: {robot.name}, {duration:.3g} s"
    caption = f"{_html_escape(robot.name)}, {duration:.3g} s"
    if refs is not None and ghost:
        caption += " &mdash; solid: actual arm, translucent: reference"

    def chunks() -> Iterator[str]:
        cmds, _ = _export_commands(robot, times, qs, refs, fps, ghost, trail, loop)
        blobs = _BlobTable()
        stream = bytearray()
        for cmd in cmds:
            data = _encode_command(blobs.strip(cmd))
            stream += struct.pack(">I", len(data)) + data
        yield _HTML_HEAD.format(title=_html_escape(title), caption=caption)
        yield _viewer_script()
        yield _HTML_VIEWER
        yield '{"blobs": ['
        for k, blob in enumerate(blobs.blobs):
            yield ("," if k else "") + f'{{"kind": "{blob["kind"]}", "data": "{blob["data"]}"}}'
        yield '], "commands": "' + _b64gzip(bytes(stream)) + '"}'
        yield _HTML_TAIL

    _atomic_write(out, chunks())
    return out


def read_html_commands(path: str | os.PathLike[str]) -> list[dict]:
    """The meshcat commands embedded in a file written by :func:`export_html`, decoded
    (mesh blobs put back in place), e.g. to check what a replay contains."""
    import umsgpack

    text = Path(path).read_text(encoding="utf-8")
    match = re.search(
        r'<script id="smcvel-data" type="application/json">\s*(\{.*?\})\s*</script>', text, re.S
    )
    if match is None:
        raise InvalidInputError(f"{path} is not a replay written by smcvel-pin (no data block)")
    import json

    payload = json.loads(match.group(1))
    blobs: list[Any] = []
    for blob in payload["blobs"]:
        raw = gzip.decompress(base64.b64decode(blob["data"]))
        blobs.append(
            raw.decode("utf-8") if blob["kind"] == "text" else umsgpack.Ext(_UINT8_EXT, raw)
        )

    def resolve(x: Any) -> Any:
        return blobs[x["smcvel_blob"]] if isinstance(x, dict) and "smcvel_blob" in x else x

    stream = gzip.decompress(base64.b64decode(payload["commands"]))
    cmds, i = [], 0
    while i < len(stream):
        (n,) = struct.unpack(">I", stream[i : i + 4])
        cmd = umsgpack.unpackb(stream[i + 4 : i + 4 + n])
        i += 4 + n
        if cmd.get("type") == "set_object":
            obj = cmd["object"]
            if "data" in obj.get("object", {}):
                obj["object"]["data"] = resolve(obj["object"]["data"])
            for g in obj.get("geometries", []):
                if "data" in g:
                    g["data"] = resolve(g["data"])
        cmds.append(cmd)
    return cmds


# ---------------------------------------------------------------------------- server
# Run in the server subprocess (python -c): meshcat's ZMQ-websocket bridge, with the web
# server bound to 127.0.0.1 (meshcat's own binds every interface) and both ports chosen by
# the OS. It exits when its parent process is gone, so it can never outlive the program.
_SERVER_CODE = r"""
import os, sys
import tornado.httpserver, tornado.ioloop, tornado.netutil, zmq
from meshcat.servers.zmqserver import ZMQWebSocketBridge

parent = int(sys.argv[1])

class LoopbackBridge(ZMQWebSocketBridge):
    def make_app(self):
        app = super().make_app()
        def listen(port, **kwargs):
            sockets = tornado.netutil.bind_sockets(port, address="127.0.0.1")
            server = tornado.httpserver.HTTPServer(app, **kwargs)
            server.add_sockets(sockets)
            self.bound_port = sockets[0].getsockname()[1]
            return server
        app.listen = listen
        return app

    def setup_zmq(self, url):
        socket, stream, _ = super().setup_zmq(url)
        return socket, stream, socket.getsockopt_string(zmq.LAST_ENDPOINT)

    def handle_zmq(self, frames):
        if frames[0] == b"smcvel_clients":  # answered at once, unlike meshcat's "wait"
            self.zmq_socket.send(str(len(self.websocket_pool)).encode())
        else:
            super().handle_zmq(frames)

bridge = LoopbackBridge(zmq_url="tcp://127.0.0.1:*", host="127.0.0.1", port=0)
bridge.fileserver_port = bridge.bound_port
bridge.web_url = "http://127.0.0.1:%d/static/" % bridge.bound_port
print("zmq_url=" + bridge.zmq_url)
print("web_url=" + bridge.web_url)
sys.stdout.flush()
sys.stdout = sys.stderr

def watch_parent():
    if os.getppid() != parent:
        os._exit(0)

tornado.ioloop.PeriodicCallback(watch_parent, 250).start()
bridge.run()
"""


@dataclass
class _Server:
    proc: subprocess.Popen[bytes]
    zmq_url: str
    web_url: str
    log: IO[bytes]


def _start_server(timeout: float = SERVER_TIMEOUT) -> _Server:
    """Start the loopback-only meshcat server subprocess and read its URLs."""
    log = tempfile.TemporaryFile()
    env = dict(os.environ)
    env["PYTHONUNBUFFERED"] = "1"
    proc = subprocess.Popen(
        [sys.executable, "-c", _SERVER_CODE, str(os.getpid())],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=log,
        env=env,
        start_new_session=True,  # Ctrl-C goes to us; we stop it (and its group) in order
    )
    assert proc.stdout is not None
    fd = proc.stdout.fileno()
    out = b""
    deadline = time.monotonic() + timeout
    try:
        while not (b"zmq_url=" in out and re.search(rb"web_url=\S+\n", out)):
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise SmcvelError(f"the meshcat server did not start within {timeout:g} s")
            ready, _, _ = select.select([fd], [], [], remaining)
            if ready:
                chunk = os.read(fd, 4096)
                if not chunk:
                    proc.wait(timeout=5)
                    log.seek(0)
                    err = log.read().decode("utf-8", "replace").strip()
                    raise SmcvelError(
                        f"the meshcat server exited with code {proc.returncode}: {err[-2000:]}"
                    )
                out += chunk
    except BaseException:
        _stop_server(proc, log)
        raise
    text = out.decode("utf-8", "replace")
    zmq_url = re.search(r"zmq_url=(\S+)", text).group(1)  # type: ignore[union-attr]
    web_url = re.search(r"web_url=(\S+)", text).group(1)  # type: ignore[union-attr]
    return _Server(proc, zmq_url, web_url, log)


def _stop_server(proc: subprocess.Popen[bytes], log: IO[bytes] | None = None) -> None:
    """Terminate the server process group (SIGTERM, then SIGKILL) and reap it."""
    try:
        if proc.poll() is None:  # not reaped yet: the pid (and group id) is still ours
            for sig, wait in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
                try:
                    os.killpg(proc.pid, sig)
                except (ProcessLookupError, PermissionError):
                    proc.send_signal(sig)
                try:
                    proc.wait(timeout=wait)
                    break
                except subprocess.TimeoutExpired:
                    continue
    except ProcessLookupError:
        pass
    finally:
        for f in (proc.stdout, log):
            try:
                if f is not None:
                    f.close()
            except OSError:
                pass


class _Connection:
    """A ZeroMQ REQ connection to a meshcat server, with time-outs."""

    def __init__(self, zmq_url: str, timeout: float = SERVER_TIMEOUT) -> None:
        import zmq

        self.zmq = zmq
        self.url = zmq_url
        self.timeout_ms = int(timeout * 1000)
        self.context = zmq.Context()
        self.socket: Any = None
        self.connect()

    def connect(self) -> None:
        if self.socket is not None:
            self.socket.close(linger=0)
        self.socket = self.context.socket(self.zmq.REQ)
        self.socket.setsockopt(self.zmq.LINGER, 0)
        self.socket.setsockopt(self.zmq.RCVTIMEO, self.timeout_ms)
        self.socket.setsockopt(self.zmq.SNDTIMEO, self.timeout_ms)
        self.socket.connect(self.url)

    def request(self, frames: list[bytes], timeout: float | None = None) -> bytes:
        """Send a request and wait for the reply (timeout None: the default time-out)."""
        try:
            self.socket.send_multipart(frames)
            if timeout is not None:
                deadline = time.monotonic() + timeout
                while not self.socket.poll(
                    int(1000 * min(1.0, max(0.0, deadline - time.monotonic())))
                ):
                    if time.monotonic() >= deadline:
                        self.connect()  # a REQ socket cannot send again before a reply
                        raise TimeoutError
            return bytes(self.socket.recv())
        except self.zmq.Again as exc:
            raise SmcvelError(
                f"the meshcat server at {self.url} did not answer within "
                f"{self.timeout_ms / 1000:g} s"
            ) from exc

    def send(self, cmd: dict) -> None:
        reply = self.request([cmd["type"].encode(), cmd["path"].encode(), _encode_command(cmd)])
        if reply != b"ok":
            raise SmcvelError(f"the meshcat server refused {cmd['type']}: {reply!r}")

    def close(self) -> None:
        if self.socket is not None:
            self.socket.close(linger=0)
            self.socket = None
        self.context.term()


def _finalize(connection: _Connection, server: _Server | None, owner: int) -> None:
    if os.getpid() != owner:  # a forked child exiting: the viewer is its parent's
        return
    try:
        connection.close()
    finally:
        if server is not None:
            _stop_server(server.proc, server.log)


# ---------------------------------------------------------------------------- live viewer
class ArmViewer:
    """A live meshcat view of an arm, its reference ghost and its tool trail.

    Use it as a context manager (or call :meth:`close`): the meshcat server it started is
    stopped on exit, at interpreter exit at the latest, and it stops by itself if this
    process is killed. Open :attr:`url` in a browser to see the scene.

    Args:
        robot: the arm (its URDF visual geometry is drawn).
        ghost: also load a translucent copy of the arm for the reference ψ_d.
        trail: draw the tool-frame trail.
        zmq_url: connect to a running meshcat server at this ZeroMQ address (it is left
            running by :meth:`close`) instead of starting one on 127.0.0.1.
    """

    def __init__(
        self,
        robot: RobotModel,
        *,
        ghost: bool = True,
        trail: bool = True,
        zmq_url: str | None = None,
    ) -> None:
        if not isinstance(robot, RobotModel):
            raise InvalidInputError(f"robot must be a RobotModel, got {type(robot).__name__}")
        self.robot = robot
        self._scene = _Scene(robot, ghost=ghost, trail=trail)
        self._server: _Server | None = None
        self._closed = False
        if zmq_url is not None and (
            not isinstance(zmq_url, str) or not re.match(r"^(tcp|ipc)://", zmq_url)
        ):
            raise InvalidInputError(
                f"zmq_url = {zmq_url!r} is not allowed: it must look like tcp://127.0.0.1:6000"
            )
        if zmq_url is None:
            self._server = _start_server()
        connection: _Connection | None = None
        try:
            if self._server is not None:
                connection = _Connection(self._server.zmq_url)
                self.url: str = self._server.web_url
            else:
                connection = _Connection(str(zmq_url))
                self.url = connection.request([b"url"]).decode("utf-8")
                connection.connect()  # as meshcat does: a fresh socket after asking the URL
        except BaseException:
            if connection is not None:
                connection.close()
            if self._server is not None:
                _stop_server(self._server.proc, self._server.log)
            raise
        self._connection = connection
        self._finalizer = weakref.finalize(self, _finalize, connection, self._server, os.getpid())
        self._trail: list[np.ndarray] = []
        self._ref_trail: list[np.ndarray] = []
        self._ghost_shown: bool | None = None
        try:
            self._send(_Scene.visible(self._scene.paths["root"], True))
            self._send_all(self._scene.framing_commands(np.zeros(3), self._scene.reach()))
            self._send_all(self._scene.load_commands(with_ghost=self._scene.ghost))
            self.display(robot.neutral())
            self.clear_trail()
        except BaseException:
            self.close()
            raise

    # .................................................................. plumbing
    @property
    def server_pid(self) -> int | None:
        """Process id of the meshcat server this viewer started (None: not ours / closed)."""
        if self._server is None or self._closed:
            return None
        return self._server.proc.pid

    @property
    def zmq_url(self) -> str:
        """ZeroMQ address of the meshcat server."""
        return self._connection.url

    @property
    def closed(self) -> bool:
        return self._closed

    def _send(self, cmd: dict) -> None:
        if self._closed:
            raise SmcvelError("this ArmViewer is closed")
        self._connection.send(cmd)

    def _send_all(self, cmds: Iterable[dict]) -> None:
        for cmd in cmds:
            self._send(cmd)

    def open(self) -> bool:
        """Open :attr:`url` in the default web browser; False when none could be started."""
        return bool(webbrowser.open(self.url, new=2))

    def browsers(self) -> int | None:
        """Number of browser pages connected to the server (None: unknown, not our server)."""
        if self._closed:
            raise SmcvelError("this ArmViewer is closed")
        if self._server is None:
            return None
        return int(self._connection.request([b"smcvel_clients"]).decode())

    def wait_for_browser(self, timeout: float | None = None) -> bool:
        """Block until a browser shows the page (timeout in [s], None: forever).

        Returns False on time-out.
        """
        if self._closed:
            raise SmcvelError("this ArmViewer is closed")
        deadline = None if timeout is None else time.monotonic() + float(timeout)
        if self._server is not None:
            while not self.browsers():
                if deadline is not None and time.monotonic() >= deadline:
                    return False
                time.sleep(0.05)
            return True
        # someone else's server: meshcat's "wait", answered once a browser is connected
        try:
            self._connection.request([b"wait"], timeout=math.inf if timeout is None else timeout)
            return True
        except TimeoutError:
            warnings.warn(
                "no browser connected in time; the meshcat server answers again once one is",
                stacklevel=2,
            )
            return False
        finally:
            # that server answers "wait" outside its ZeroMQ event handler, after which it
            # misses the next request on the connection: use a fresh one, as meshcat does
            self._connection.connect()

    # .................................................................. drawing
    def set_visible(self, part: str, visible: bool) -> None:
        """Show or hide a part: "robot", "ghost", "trail" or "reference_trail"."""
        paths = self._scene.paths
        names = [k for k in paths if k != "root"]
        val.choice(part, "part", names)
        self._send(_Scene.visible(paths[part], bool(visible)))

    def frame(self, q: Any, q_ref: Any = None) -> None:
        """Aim the camera so that the arm along q (K, nq) (and q_ref) fills the view."""
        arr = np.asarray(q, dtype=np.float64)
        qs = _as_samples(np.atleast_2d(arr), "q", np.atleast_2d(arr).shape[0], self.robot.nq)
        trajectories = [qs]
        if q_ref is not None:
            trajectories.append(_as_samples(q_ref, "q_ref", qs.shape[0], self.robot.nq))
        self._send_all(self._scene.framing_commands(*self._scene.bounds(trajectories)))

    def clear_trail(self) -> None:
        """Forget the trail drawn so far."""
        self._trail.clear()
        self._ref_trail.clear()
        if self._scene.trail:
            empty = np.zeros((0, 3))
            paths = self._scene.paths
            self._send(_Scene.line_command(paths["trail"], empty, TRAIL_COLOR, "trail"))
            self._send(
                _Scene.line_command(
                    paths["reference_trail"], empty, REFERENCE_TRAIL_COLOR, "reference_trail"
                )
            )

    def display(self, q: Any, q_ref: Any = None) -> None:
        """Show the arm at q (nq,) and, with a ghost, the reference at q_ref (nq,).

        The tool position is appended to the trail (see :meth:`clear_trail`).
        """
        q = self.robot._q(q)
        ref = (
            None
            if q_ref is None
            else val.vector(q_ref, self.robot.nq, "q_ref", f"the model has nq = {self.robot.nq}")
        )
        cmds, tool = self._scene.pose_commands(q, "robot")
        self._send_all(cmds)
        ref_tool = None
        if self._scene.ghost:
            if ref is not None:
                ghost_cmds, ref_tool = self._scene.pose_commands(ref, "ghost")
                self._send_all(ghost_cmds)
            shown = ref is not None
            if shown != self._ghost_shown:
                self._send(_Scene.visible(self._scene.paths["ghost"], shown))
                self._ghost_shown = shown
        elif ref is not None:
            ref_tool = self._scene.poses(ref)[1]
        if self._scene.trail:
            self._extend_trail(tool, ref_tool)

    def _extend_trail(self, tool: np.ndarray, ref_tool: np.ndarray | None) -> None:
        paths = self._scene.paths
        self._trail.append(tool)
        del self._trail[:-MAX_TRAIL_POINTS]
        if len(self._trail) >= 2:
            self._send(
                _Scene.line_command(paths["trail"], np.array(self._trail), TRAIL_COLOR, "trail")
            )
        if ref_tool is not None:
            self._ref_trail.append(ref_tool)
            del self._ref_trail[:-MAX_TRAIL_POINTS]
            if len(self._ref_trail) >= 2:
                self._send(
                    _Scene.line_command(
                        paths["reference_trail"],
                        np.array(self._ref_trail),
                        REFERENCE_TRAIL_COLOR,
                        "reference_trail",
                    )
                )

    def replay(
        self,
        t: Any,
        q: Any,
        q_ref: Any = None,
        *,
        speed: float = 1.0,
        fps: float = 30.0,
        frame: bool = True,
    ) -> int:
        """Play a trajectory back in real time (scaled by ``speed``), with the tool trail.

        The log is resampled so that ``fps`` frames are drawn per second of wall-clock time;
        frames are paced by sleeping and dropped when drawing falls behind, so the replay
        lasts (t[-1] - t[0]) / speed seconds. With ``frame`` the camera is first aimed at
        the whole motion.

        Returns:
            The number of frames drawn.
        """
        times, qs, refs = _check_trajectory(self.robot, t, q, q_ref)
        speed = _positive(speed, "speed")
        fps = _positive(fps, "fps", "frames/s")
        frames_t, fq, fref = resample(times, qs, fps / speed, refs)
        if frame:
            self._send_all(
                self._scene.framing_commands(
                    *self._scene.bounds([fq] if fref is None else [fq, fref])
                )
            )
        self.clear_trail()
        start = time.monotonic()
        drawn = 0
        last = len(frames_t) - 1
        for k, tk in enumerate(frames_t):
            due = start + (tk - frames_t[0]) / speed
            now = time.monotonic()
            next_due = start + (frames_t[k + 1] - frames_t[0]) / speed if k < last else math.inf
            if k < last and now >= next_due:
                # behind schedule: skip the pose, keep the trail point
                self._trail.append(self._scene.poses(fq[k])[1])
                if fref is not None:
                    self._ref_trail.append(self._scene.poses(fref[k])[1])
                continue
            if due > now:
                time.sleep(due - now)
            self.display(fq[k], None if fref is None else fref[k])
            drawn += 1
        end = start + (frames_t[-1] - frames_t[0]) / speed
        if end > time.monotonic():
            time.sleep(end - time.monotonic())
        return drawn

    # .................................................................. lifetime
    def close(self) -> None:
        """Disconnect and stop the meshcat server this viewer started; idempotent."""
        self._closed = True
        self._finalizer()

    def __enter__(self) -> ArmViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._closed else self.url
        return f"ArmViewer(robot={self.robot.name!r}, {state})"


# ---------------------------------------------------------------------------- CLI
def robot_from_name(name: str) -> RobotModel:
    """ "dd3dof" (the paper arm), an example-robot-data arm ("ur5", "panda"...) or a .urdf."""
    if not isinstance(name, str):
        raise InvalidInputError(f"robot name must be a string, got {name!r}")
    if name == "dd3dof":
        return RobotModel.paper_arm()
    if name.lower().endswith(".urdf"):
        return RobotModel.from_urdf(name)
    if name not in example_robot_names():
        known = ", ".join(["dd3dof", *example_robot_names()])
        raise UnknownNameError(f"unknown robot {name!r}; known: {known} (or a .urdf file)")
    return RobotModel.example_robot(name)


def _positive_arg(text: str) -> float:
    try:
        x = float(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from exc
    if not (math.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: it must be > 0")
    return x


def add_viz_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``smcvel-pin viz``."""
    parser.add_argument(
        "log", metavar="LOG", type=Path, help="simulation log (.npz) written by smcvel-pin"
    )
    parser.add_argument(
        "--robot",
        metavar="NAME",
        default=None,
        help="arm to draw: dd3dof, "
        + ", ".join(example_robot_names())
        + " or a .urdf file (default: the log's robot, else dd3dof)",
    )
    parser.add_argument(
        "--html",
        metavar="FILE",
        type=Path,
        default=None,
        help="write a self-contained HTML replay to FILE and exit (no server)",
    )
    parser.add_argument(
        "--speed",
        type=_positive_arg,
        default=1.0,
        help="replay speed factor (default 1: real time)",
    )
    parser.add_argument(
        "--fps",
        type=_positive_arg,
        default=30.0,
        help="frames per second drawn or exported (default 30)",
    )
    parser.add_argument(
        "--no-ghost",
        dest="ghost",
        action="store_false",
        help="do not draw the reference arm (translucent ghost)",
    )
    parser.add_argument(
        "--no-trail", dest="trail", action="store_false", help="do not draw the tool-tip trails"
    )
    parser.add_argument(
        "--open",
        action="store_true",
        help="open the viewer (or the exported file) in the web browser",
    )
    parser.add_argument(
        "--wait",
        action="store_true",
        help="live: wait until a browser shows the page before replaying",
    )
    parser.add_argument(
        "--hold",
        action="store_true",
        help="live: keep the viewer running after the replay, until Ctrl-C",
    )
    parser.add_argument(
        "--zmq-url", default=None, help="live: use a running meshcat server at this ZeroMQ address"
    )


def run_viz(args: argparse.Namespace) -> int:
    """``smcvel-pin viz``: export a log to HTML (``--html``), or replay it live in meshcat."""
    try:
        from .simulation import SimulationLog

        log = SimulationLog.load(args.log)
        name = args.robot or getattr(log, "robot_name", None) or "dd3dof"
        robot = robot_from_name(str(name))
        t, q, q_ref = trajectory_from_log(log)
        if q.shape[1] != robot.nq:
            raise DimensionError(
                f"the log's q has {q.shape[1]} columns, robot {robot.name!r} has nq = "
                f"{robot.nq}; choose the arm with --robot"
            )
        if args.html is not None:
            path = export_html(
                robot, t, q, q_ref, args.html, fps=args.fps, ghost=args.ghost, trail=args.trail
            )
            size = path.stat().st_size / 1e6
            print(f"wrote {path} ({size:.1f} MB): {robot.name}, {t[-1] - t[0]:.3g} s")
            if args.open:
                webbrowser.open(path.resolve().as_uri(), new=2)
            return 0
        with ArmViewer(robot, ghost=args.ghost, trail=args.trail, zmq_url=args.zmq_url) as viewer:
            print(f"meshcat viewer: {viewer.url}", flush=True)
            opened = viewer.open() if args.open else False
            if args.wait or opened:
                print("waiting for a browser to show the page...", flush=True)
                viewer.wait_for_browser(None if args.wait else 30.0)
            duration = (t[-1] - t[0]) / args.speed
            print(f"replaying {robot.name}: {duration:.3g} s", flush=True)
            viewer.replay(t, q, q_ref, speed=args.speed, fps=args.fps)
            if args.hold:
                print("replay done; press Ctrl-C to stop the viewer", flush=True)
                while True:
                    time.sleep(3600)
        return 0
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except SmcvelError as exc:
        print(f"smcvel-pin viz: error: {exc}", file=sys.stderr)
        return 2
