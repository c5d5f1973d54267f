"""The scene drawn through meshcat, and its self-contained offline HTML replay.

Pinocchio draws: ``pinocchio.visualize.MeshcatVisualizer`` loads and poses the URDF visual
model in a ``meshcat.Visualizer``; the *ghost* at the reference ψ_d (``q_ref``) is a second
one on a copy of the visual model, with its own root node and a translucent colour; the
tool *trail* is a meshcat Line; a replay is a ``meshcat.animation.Animation``. The live
viewer (:mod:`smcvel_pin.viz.meshcat`) sends this scene to a server; :func:`export_html`
records it (a stand-in for meshcat's window keeps the commands) into one HTML file with
meshcat's viewer script, the commands and the meshes embedded: it fetches nothing.

Units: times in [s], joint angles in [rad] (or [m] for prismatic joints), positions in [m].
"""

from __future__ import annotations

import base64
import gzip
import json
import math
import os
import re
import struct
import uuid
from collections.abc import Iterable
from html import escape
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import meshcat
import meshcat.animation
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import umsgpack
from pinocchio.visualize import MeshcatVisualizer
from pinocchio.visualize.meshcat_visualizer import DaeMeshGeometry

from .. import _validation as val
from .._io import atomic_open, check_output_file
from ..exceptions import InvalidInputError
from ..model.robot import RobotModel
from .trajectory import _positive, check_trajectory, log_trajectory, resample

#: meshcat paths of the parts drawn (hide one with ``ArmViewer.set_visible(part, False)``).
PATHS = {"root": "/meshcat/smcvel"}
PATHS |= {p: f"{PATHS['root']}/{p}" for p in ("robot", "ghost", "trail")}
#: Colour (RGB in [0, 1]) and opacity of the reference ghost; colour of the trail (0xRRGGBB).
GHOST_COLOR, GHOST_OPACITY, TRAIL_COLOR = (0.3, 0.95, 0.5), 0.3, 0xFF5500
#: meshcat's vertical field of view [deg]; direction from the target to the camera (world);
#: narrowest page aspect (width / height) the framing plans for.
CAMERA_FOV, CAMERA_DIRECTION, ASPECT = 75.0, (0.45, -1.0, 0.4), 4.0 / 3.0


class _MeshFile(mg.MeshGeometry):
    """A mesh file as a three.js geometry, which takes a material (meshcat 0.3.2's type)."""

    def lower(self, object_data: Any) -> dict[str, Any]:
        return {**super().lower(object_data), "type": "_meshfile_geometry"}


class _GhostVisualizer(MeshcatVisualizer):
    """Pinocchio's visualizer with Collada files loaded as geometries: a Collada *object*
    keeps the file's materials, the ghost needs its translucent colour."""

    def loadMeshFromFile(self, geometry_object: pin.GeometryObject) -> Any:
        obj = super().loadMeshFromFile(geometry_object)
        return _MeshFile(obj.dae_raw, "dae") if isinstance(obj, DaeMeshGeometry) else obj


def _polish(cmd: dict[str, Any]) -> dict[str, Any]:
    """The ghost's translucent materials write no depth and are pushed back, so that where
    the ghost coincides with the arm, the arm is seen (a lowered command, changed in place)."""
    if cmd["type"] == "set_object" and cmd["path"].startswith(PATHS["ghost"] + "/"):
        for material in cmd["object"].get("materials", []):
            material.update(depthWrite=False, polygonOffset=True)
            material.update(polygonOffsetFactor=2.0, polygonOffsetUnits=2.0)
    return cmd


class _Scene:
    """The arm, its ghost and its trail in one ``meshcat.Visualizer``."""

    def __init__(self, robot: RobotModel, vis: meshcat.Visualizer, *, ghost: bool, trail: bool):
        self.robot, self.vis, self.trail = robot, vis, bool(trail)
        self.data, visual = robot.model.createData(), robot.visual_model
        self.visual = visual = pin.GeometryModel() if visual is None else visual
        if visual.ngeoms == 0:
            val.warn_user(f"robot {robot.name!r} has no visual geometry to draw")
        self.arm = MeshcatVisualizer(robot.model, None, visual)
        self.arm.initViewer(viewer=vis)
        self.arm.loadViewerModel(rootNodeName=PATHS["robot"].removeprefix("/meshcat/"))
        self.ghost: MeshcatVisualizer | None = None
        if ghost:
            moving = visual.copy()  # parts fixed to the world would hide in the arm's
            for geom in visual.geometryObjects:
                if geom.parentJoint == 0:
                    moving.removeGeometryObject(geom.name)
            self.ghost = _GhostVisualizer(robot.model, None, moving)
            self.ghost.initViewer(viewer=vis)
            color = [*GHOST_COLOR, GHOST_OPACITY]
            self.ghost.loadViewerModel(
                rootNodeName=PATHS["ghost"].removeprefix("/meshcat/"), visual_color=color
            )
        self.boxes = []  # corners (8, 3) of each geometry's box in its frame [m]
        for geom in visual.geometryObjects:
            geom.geometry.computeLocalAABB()
            box = geom.geometry.aabb_local
            corners = [[(box.min_, box.max_)[(k >> i) & 1][i] for i in range(3)] for k in range(8)]
            self.boxes.append(np.array(corners) * np.asarray(geom.meshScale))

    def tool(self, q: np.ndarray, data: pin.Data | None = None) -> np.ndarray:
        """Tool-frame position [m] at q (``data``: one whose joints are placed at q)."""
        if data is None:
            pin.forwardKinematics(self.robot.model, data := self.data, q)
        pin.updateFramePlacement(self.robot.model, data, self.robot.tool_frame_id)
        return np.array(data.oMf[self.robot.tool_frame_id].translation)

    def pose(self, q: np.ndarray, q_ref: np.ndarray | None = None, into: Any = None) -> np.ndarray:
        """Place the arm at q and the ghost at q_ref, in the viewer or ``into`` an animation
        frame; return the tool position [m] at q."""
        for viz, x in ((self.arm, q), (self.ghost, q_ref)):
            if x is not None and viz is not None:
                viz.viewer = self.vis if into is None else into
                try:
                    viz.display(x)
                finally:
                    viz.viewer = self.vis
        return self.tool(q, self.arm.data)

    def animate(
        self, t: np.ndarray, qs: np.ndarray, refs: np.ndarray | None, fps: float, speed: float = 1.0
    ) -> tuple[meshcat.animation.Animation, np.ndarray]:
        """A meshcat Animation at ``fps`` [frames/s] of the arm along (t, qs) (the ghost along
        refs), played ``speed`` times faster than t, the trail growing by one point a sample;
        and the tool path (K, 3) [m] for the trail."""
        anim, tools = meshcat.animation.Animation(default_framerate=fps), np.zeros((len(t), 3))
        for k, key in enumerate((t - t[0]) * fps / speed):
            frame = anim.at_frame(self.vis, float(key))
            tools[k] = self.pose(qs[k], None if refs is None else refs[k], into=frame)
            if self.trail:
                trail = frame[PATHS["trail"] + "/<object>"]
                trail.set_property("geometry[drawRange].count", "number", k + 1)
        return anim, tools

    def bounds(self, trajectories: Iterable[np.ndarray]) -> np.ndarray:
        """Points (N, 3) [m] holding the arm along the trajectories: the tool and the corners
        of the geometries' boxes (coal's local AABB), at up to 200 samples of each."""
        model, data, visual = self.robot.model, self.data, self.visual
        gdata, points = visual.createData(), []
        for qs in trajectories:
            for q in qs[:: max(1, len(qs) // 200)]:
                points.append(self.tool(q)[None])
                pin.updateGeometryPlacements(model, data, visual, gdata)
                points += [
                    box @ M.rotation.T + M.translation for M, box in zip(gdata.oMg, self.boxes)
                ]
        return np.vstack(points)

    def frame(self, points: np.ndarray) -> None:
        """Aim the camera so that ``points`` (N, 3) [m] fill the view.

        The camera looks along -CAMERA_DIRECTION, at their centre as seen from there, as near
        as a page of aspect ASPECT (or wider) shows them all. meshcat 0.3's orbit camera looks
        at the world origin: the scene (and the grid, scaled to the arm) is shifted instead.
        """
        back = np.asarray(CAMERA_DIRECTION) / np.linalg.norm(CAMERA_DIRECTION)
        right = np.cross([0.0, 0.0, 1.0], back)
        right /= np.linalg.norm(right)
        axes = np.array([right, np.cross(back, right), back])  # screen x, screen y, depth
        local, tan = points @ axes.T, math.tan(math.radians(CAMERA_FOV / 2.0))
        mid = (local.min(axis=0) + local.max(axis=0)) / 2.0  # what the camera looks at
        for _ in range(4):  # fit the distance, then centre the picture (in perspective)
            rel = local - mid
            sides = np.maximum(abs(rel[:, 1]), abs(rel[:, 0]) / ASPECT)
            distance = max(float(np.max(rel[:, 2] + sides / tan)), 0.05)
            seen = rel[:, :2] / (distance - rel[:, 2:])  # tangents of the view angles
            mid[:2] += (seen.min(axis=0) + seen.max(axis=0)) / 2.0 * distance
        v = back * 1.02 * distance
        size = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
        shift, cell = np.eye(4), float(np.clip(size / 5.0, 0.02, 1.0))
        shift[:3, 3] = -mid @ axes
        self.vis[PATHS["root"]].set_transform(shift)
        self.vis["/Grid"].set_transform(shift @ np.diag([cell, cell, cell, 1.0]))
        self.vis["/Axes"].set_property("visible", False)
        camera = self.vis["/Cameras/default/rotated/<object>"]  # y-up: world (x, y, z) is
        camera.set_property("position", [float(v[0]), float(v[2]), float(-v[1])])  # (x, z, -y)

    def line(self, points: Any) -> None:
        """Draw the trail through ``points`` (N, 3) [m]."""
        xyz = mg.PointsGeometry(np.asarray(points, dtype=np.float32).reshape(-1, 3).T)
        material = mg.LineBasicMaterial(color=TRAIL_COLOR, linewidth=2.0)
        self.vis[PATHS["trail"]].set_object(mg.Line(xyz, material))

    def visible(self, part: str, visible: bool) -> None:
        self.vis[PATHS[part]].set_property("visible", bool(visible))


# ---------------------------------------------------------------------------- HTML export
_HTML = """<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>@TITLE@</title>
<style>
body { margin: 0; font-family: sans-serif; }
#meshcat-pane { width: 100vw; height: 100vh; overflow: hidden; }
#smcvel-caption { position: absolute; left: 8px; top: 6px; color: #fff; font-size: 13px;
  text-shadow: 0 0 3px #000; pointer-events: none; }
</style></head>
<body><div id="meshcat-pane"></div><div id="smcvel-caption">@CAPTION@</div>
<script>@VIEWER@</script>
<script>var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));</script>
<script id="smcvel-data" type="application/json">@DATA@</script>
<script>
// Offline replay written by smcvel-pin: meshcat's commands (msgpack, gzip, base64), the
// large mesh files stored once in "blobs" and referenced from the commands.
(async function () {
  async function inflate(text) {
    const raw = Uint8Array.from(atob(text), (c) => c.charCodeAt(0));
    const stream = new Blob([raw]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Uint8Array(await new Response(stream).arrayBuffer());
  }
  const payload = JSON.parse(document.getElementById("smcvel-data").textContent);
  const blobs = await Promise.all(payload.blobs.map(async (blob) => {
    const raw = await inflate(blob.data);
    return blob.kind === "text" ? new TextDecoder().decode(raw) : raw;
  }));
  const resolve = (x) => {
    if (x === null || typeof x !== "object" || ArrayBuffer.isView(x)) return x;
    if (x.smcvel_blob !== undefined) return blobs[x.smcvel_blob];
    for (const k of Object.keys(x)) x[k] = resolve(x[k]);
    return x;
  };
  const handle = viewer.handle_command.bind(viewer);
  viewer.handle_command = (cmd) => handle(resolve(cmd));
  const stream = await inflate(payload.commands);
  const view = new DataView(stream.buffer);
  for (let i = 0; i < stream.length; i += 4 + view.getUint32(i)) {
    viewer.handle_command_bytearray(stream.slice(i + 4, i + 4 + view.getUint32(i)));
  }
  window.smcvelReady = true;
})().catch(function (err) {
  window.smcvelError = String(err);
  document.getElementById("smcvel-caption").textContent = "This replay could not be loaded ("
    + err + "); it needs a recent browser.";
});
</script></body></html>
"""
_UINT8, _BLOB_SIZE = 0x12, 4096  # meshcat's msgpack code of a Uint8Array; blobs from [bytes]


def _walk(x: Any, leaf: Any) -> Any:
    """A copy of nested dicts and lists, with ``leaf`` applied to every dict (what it returns
    for one, unless that dict itself, replaces it) and to everything else."""
    if isinstance(x, dict):
        found = leaf(x)
        return found if found is not x else {k: _walk(v, leaf) for k, v in x.items()}
    return [_walk(v, leaf) for v in x] if isinstance(x, list) else leaf(x)


def _blob(x: Any) -> bool:
    return isinstance(x, dict) and "smcvel_blob" in x


def _b64gzip(data: bytes) -> str:
    return base64.b64encode(gzip.compress(data, compresslevel=6, mtime=0)).decode("ascii")


def _encode(commands: list[dict[str, Any]]) -> str:
    """The data block: commands as length-prefixed msgpack, mesh files each stored once,
    meshcat's time-based UUIDs numbered in order (the same replay gives the same bytes)."""
    names: dict[str, str] = {}
    blobs: list[dict[str, str]] = []
    index: dict[tuple[bool, bytes], int] = {}

    def name(x: Any) -> Any:
        if isinstance(x, dict) and "uuid" in x:
            names.setdefault(x["uuid"], str(uuid.UUID(int=len(names) + 1)))
        return x

    def stash(v: Any) -> Any:
        if isinstance(v, str) and v in names:
            return names[v]
        text = isinstance(v, str)
        raw = v.encode() if text else v.data if isinstance(v, umsgpack.Ext) else None
        if raw is None or len(raw) < _BLOB_SIZE or not (text or v.type == _UINT8):
            return v
        if (text, raw) not in index:
            index[text, raw] = len(blobs)
            blobs.append({"kind": "text" if text else "bytes", "data": _b64gzip(raw)})
        return {"smcvel_blob": index[text, raw]}

    _walk(commands, name)
    packed = [umsgpack.packb(_walk(cmd, stash)) for cmd in commands]
    stream = b"".join(struct.pack(">I", len(p)) + p for p in packed)
    return json.dumps({"blobs": blobs, "commands": _b64gzip(stream)})


def _target(path: str | os.PathLike[str]) -> Path:
    return check_output_file(path, "HTML file")


@val.known_keywords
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
    """Write one self-contained HTML file that replays a trajectory in a browser, offline.

    Args:
        robot: the arm; its URDF visual geometry is embedded (mesh files included).
        t: sample times (K,) in [s], strictly increasing.
        q, q_ref: joint positions (K, nq) of the arm and of the reference ψ_d (or None).
        path: the file to write (folders are created), atomically.
        fps: frames per second of the embedded animation [frames/s] (the log is resampled).
        ghost, trail: draw the reference ghost (with q_ref), the tool trail.
        loop: replay in a loop (else once); title: the page's, default from robot and time.

    Returns:
        The path written. The page needs no server and fetches nothing (it decodes with the
        DecompressionStream of current browsers).
    """
    times, qs, refs = check_trajectory(robot, t, q, q_ref)
    fps, out = _positive(fps, "fps", "frames/s"), _target(path)
    frames_t, qs, refs = resample(times, qs, fps, refs)
    commands: list[dict[str, Any]] = []  # what the stand-in for meshcat's window keeps
    vis = meshcat.Visualizer(window=SimpleNamespace(send=lambda c: commands.append(c.lower())))
    scene = _Scene(robot, vis, ghost=ghost and refs is not None, trail=trail)
    scene.frame(scene.bounds([qs] if refs is None else [qs, refs]))
    scene.pose(qs[0], None if refs is None else refs[0])  # shown before it plays
    if len(qs) > 1:
        anim, tools = scene.animate(frames_t, qs, refs, fps)
        if trail:
            scene.line(tools)
        vis.set_animation(anim, play=True, repetitions=math.inf if loop else 1)
    duration = float(times[-1] - times[0])
    caption = f"{robot.name}, {duration:.3g} s"
    caption += " (translucent: reference)" if scene.ghost is not None else ""
    title = f"smcvel-pin replay: {caption}" if title is None else title
    viewer = Path(meshcat.viewer_assets_path(), "dist", "main.min.js").read_text("utf-8")
    parts = {
        "TITLE": escape(str(title)),
        "CAPTION": escape(caption),
        "VIEWER": re.sub(r"</(script)", r"<\\/\1", viewer, flags=re.I),  # inlined as is
        "DATA": _encode([_polish(c) for c in commands]),
    }
    text = re.sub("@(TITLE|CAPTION|VIEWER|DATA)@", lambda m: parts[m[1]], _HTML)
    with atomic_open(out, "w", what="HTML file") as f:
        f.write(text)
    return out


@val.known_keywords
def export_log_html(
    log: Any,
    path: str | os.PathLike[str],
    *,
    robot: RobotModel | str | Path | None = None,
    fps: float = 30.0,
    ghost: bool = True,
    trail: bool = True,
    loop: bool = True,
    title: str | None = None,
) -> Path:
    """:func:`export_html` of a simulation log (``log``, ``robot``: see :func:`log_trajectory`)."""
    _target(path)  # refused before the robot is loaded
    model, t, q, q_ref = log_trajectory(log, robot)
    return export_html(
        model, t, q, q_ref, path, fps=fps, ghost=ghost, trail=trail, loop=loop, title=title
    )


@val.known_keywords
def read_html_commands(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The meshcat commands in a file written by :func:`export_html`, decoded (mesh files
    put back in place), e.g. to check what a replay contains."""
    text = Path(path).read_text(encoding="utf-8")
    found = re.search(
        r'<script id="smcvel-data" type="application/json">(.*?)</script>', text, re.S
    )
    if found is None:
        raise InvalidInputError(f"{str(path)!r} is not a replay written by smcvel-pin")
    payload = json.loads(found.group(1))
    blobs = []
    for blob in payload["blobs"]:
        raw = gzip.decompress(base64.b64decode(blob["data"]))
        blobs.append(raw.decode() if blob["kind"] == "text" else umsgpack.Ext(_UINT8, raw))
    stream, cmds, i = gzip.decompress(base64.b64decode(payload["commands"])), [], 0
    while i < len(stream):
        (n,) = struct.unpack_from(">I", stream, i)
        cmd = umsgpack.unpackb(stream[i + 4 : i + 4 + n])
        cmds.append(_walk(cmd, lambda x: blobs[x["smcvel_blob"]] if _blob(x) else x))
        i += 4 + n
    return cmds


__all__ = ["PATHS", "export_html", "export_log_html", "log_trajectory", "read_html_commands"]
