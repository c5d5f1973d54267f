"""Tests of smcvel_pin.viz.html: the scene pinocchio's MeshcatVisualizer draws, recorded into
a self-contained offline HTML replay.

The ``browser`` tests open the files in headless Chromium (see browser.py), keep screenshots
in test-artifacts/ and check that the arm, its ghost and its trail are drawn: pixels where
they stand change when they are hidden.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import browser
import numpy as np
import pinocchio as pin
import pytest
from viz_support import sine_motion

from smcvel_pin.exceptions import DimensionError, InvalidInputError, UnknownNameError
from smcvel_pin.model.robot import RobotModel
from smcvel_pin.sim.log import SimulationLog
from smcvel_pin.viz import html
from smcvel_pin.viz.html import (
    GHOST_OPACITY,
    PATHS,
    export_html,
    export_log_html,
    read_html_commands,
)
from smcvel_pin.viz.trajectory import check_trajectory, log_trajectory, resample

OFFLINE = re.compile(r"<script[^>]*\bsrc=|<link\b|<img\b|<iframe\b", re.I)


def objects(cmds):
    return {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}


def tracks(cmds):
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    return {a["path"]: a["clip"] for a in anim["animations"]}, anim["options"]


def visuals(part, robot, moving_only=False):
    geoms = robot.visual_model.geometryObjects
    return {f"{PATHS[part]}/visuals/{g.name}" for g in geoms if g.parentJoint or not moving_only}


# ---------------------------------------------------------------------------- inputs
def test_resample_gives_frames_at_fps(motion):
    t, q, q_ref = motion  # 4 s at 1 kHz
    ft, fq, fr = resample(t, q, 30.0, q_ref)
    assert len(ft) == 121 and fq.shape == (121, 3) and fr.shape == fq.shape
    assert np.allclose(np.diff(ft), 1 / 30)
    assert np.allclose(fq[30], [np.interp(1.0, t, q[:, j]) for j in range(3)])
    ragged = np.linspace(0.0, 1.05, 106)
    ft, _, _ = resample(ragged, np.zeros((106, 2)), 10.0)
    assert len(ft) == 12 and ft[-1] == pytest.approx(1.05) and ft[-2] == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("args", "error", "message"),
    [
        (([0, 1, 2], np.zeros((3, 2))), DimensionError, "q has 2 columns, the model has nq = 3"),
        (([0, 1, 2], np.zeros((2, 3))), DimensionError, "q has 2 rows but t has 3 samples"),
        (([0, 2, 1], np.zeros((3, 3))), InvalidInputError, "t[2] = 1.0 s is not greater than"),
        (([], np.zeros((0, 3))), DimensionError, "t is empty"),
        (([[0, 1]], np.zeros((2, 3))), DimensionError, "t must be a 1-D vector"),
        (([0, np.nan], np.zeros((2, 3))), InvalidInputError, "t[1] = nan is not finite"),
        (([0, 1], [[0, 0, 0], [0, np.inf, 0]]), InvalidInputError, "q[1, 1] = inf is not finite"),
        (([0, 1], np.zeros((2, 3)), np.zeros((2, 4))), DimensionError, "q_ref has 4 columns"),
        (([0, 1], np.zeros((2, 3, 1))), DimensionError, "q must be a 2-D array"),
        (([0, 1], "abc"), InvalidInputError, "q must be an array"),
    ],
)
def test_export_html_rejects_bad_input(arm, tmp_path, args, error, message):
    out = tmp_path / "bad.html"
    with pytest.raises(error, match=re.escape(message)):
        export_html(arm, *args, path=out)
    assert list(tmp_path.iterdir()) == []


def test_export_html_rejects_bad_options(arm, motion, tmp_path):
    t, q, _ = motion
    with pytest.raises(InvalidInputError, match=r"fps = 0\.0 frames/s is not allowed: it must"):
        export_html(arm, t, q, path=tmp_path / "x.html", fps=0)
    with pytest.raises(InvalidInputError, match="is a folder"):
        export_html(arm, t, q, path=tmp_path)
    with pytest.raises(InvalidInputError, match="is a folder"):  # before the robot is loaded
        export_log_html(SimpleNamespace(t=t, q=q, robot_name="r2d2"), tmp_path)
    with pytest.raises(InvalidInputError, match="robot must be a RobotModel, got str"):
        export_html("dd3dof", t, q, path=tmp_path / "x.html")
    assert list(tmp_path.iterdir()) == []


def test_log_trajectory_resolves_the_robot(arm, motion):
    t, q, q_ref = motion
    robot, _, q2, r2 = log_trajectory(SimpleNamespace(t=t, q=q, q_ref=q_ref, robot_name=""))
    assert robot.name == "dd3dof" and np.array_equal(q2, q) and np.array_equal(r2, q_ref)
    assert log_trajectory(SimpleNamespace(t=t, q=q), robot=arm)[3] is None
    with pytest.raises(DimensionError, match=r"the log's q has 3 columns, robot 'ur5' has nq = 6"):
        log_trajectory(SimpleNamespace(t=t, q=q, robot_name="dd3dof"), robot="ur5")
    with pytest.raises(UnknownNameError, match=r"unknown robot 'r2d2'; known: dd3dof"):
        log_trajectory(SimpleNamespace(t=t, q=q, robot_name="r2d2"))
    with pytest.raises(InvalidInputError, match="has no t"):
        log_trajectory(SimpleNamespace(q=q))
    with pytest.raises(InvalidInputError, match="strictly increasing"):
        check_trajectory(arm, [0.0, 1.0, 1.0], np.zeros((3, 3)))


# ---------------------------------------------------------------------------- contents
def test_export_html_paper_arm(arm, motion, tmp_path):
    t, q, q_ref = motion
    path = export_html(arm, t, q, q_ref, tmp_path / "out" / "paper.html")
    assert path == tmp_path / "out" / "paper.html" and path.is_file()
    text = path.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and "MeshCat.Viewer" in text
    assert path.stat().st_size < 1.5e6  # the viewer script (0.85 MB) and a small animation
    assert not OFFLINE.search(text)
    cmds = read_html_commands(path)
    objs = objects(cmds)
    robot, ghost = visuals("robot", arm), visuals("ghost", arm, moving_only=True)
    assert len(robot) == 8 and len(ghost) == 7  # the base is fixed to the world: no ghost
    assert robot | ghost | {PATHS["trail"]} <= set(objs)
    for p in robot:  # pinocchio's own materials, from the URDF colours
        assert not objs[p]["materials"][0]["transparent"]
    for p in ghost:
        material = objs[p]["materials"][0]
        assert material["transparent"] and material["opacity"] == pytest.approx(GHOST_OPACITY)
        assert material["depthWrite"] is False and material["polygonOffset"] is True
    clips, options = tracks(cmds)
    assert options == {"play": True, "repetitions": float("inf")}
    assert robot | ghost <= set(clips)
    clip = clips[f"{PATHS['robot']}/visuals/tool_0"]
    assert clip["fps"] == 30.0
    (positions,) = [k["keys"] for k in clip["tracks"] if k["name"] == ".position"]
    assert len(positions) == 121 and positions[-1]["time"] == pytest.approx(120.0)
    for k in (0, 60, 120):  # the tool sphere follows the tool frame
        qk = [np.interp(k / 30.0, t, q[:, j]) for j in range(3)]
        assert positions[k]["value"] == pytest.approx(arm.tool_position(qk).tolist(), abs=1e-9)
    (trail,) = clips[f"{PATHS['trail']}/<object>"]["tracks"]  # one more point a frame
    assert trail["name"] == ".geometry[drawRange].count"
    assert [k["value"] for k in trail["keys"][:3]] == [1, 2, 3]
    data = objs[PATHS["trail"]]["geometries"][0]["data"]["attributes"]["position"]["array"]
    points = np.frombuffer(data.data, dtype=np.float32).reshape(-1, 3)
    assert points.shape == (121, 3)
    assert points[-1] == pytest.approx(arm.tool_position(q[-1]), abs=1e-6)


def test_export_html_frames_the_camera_on_the_motion(arm, motion, tmp_path):
    t, q, q_ref = motion
    cmds = read_html_commands(export_html(arm, t, q, q_ref, tmp_path / "a.html"))
    (shift,) = [c["matrix"] for c in cmds if c["path"] == PATHS["root"]]
    (camera,) = [c["value"] for c in cmds if c["path"] == "/Cameras/default/rotated/<object>"]
    centre = -np.array(shift[12:15])  # what the camera looks at, in the world
    tools = np.array([arm.tool_position(x) for x in q[::100]])
    assert np.all(np.abs(centre - (tools.min(0) + tools.max(0)) / 2) < 0.1)
    assert 0.25 < np.linalg.norm(camera) < 1.0  # [m]: the arm reaches 0.3 m


def test_export_html_is_reproducible_and_options_work(arm, motion, tmp_path):
    t, q, q_ref = motion
    a = export_html(arm, t, q, q_ref, tmp_path / "a.html", fps=10)
    b = export_html(arm, t, q, q_ref, tmp_path / "b.html", fps=10)
    assert a.read_bytes() == b.read_bytes()
    plain = export_html(arm, t, q, None, tmp_path / "c.html", ghost=True, trail=False)
    paths = set(objects(read_html_commands(plain)))
    assert not any(p.startswith(PATHS["ghost"]) or "trail" in p for p in paths)
    once = read_html_commands(export_html(arm, t, q, q_ref, tmp_path / "e.html", loop=False))
    assert tracks(once)[1]["repetitions"] == 1
    static = export_html(arm, [0.0], [[0.1, 0.2, 0.3]], None, tmp_path / "d.html")
    assert not [c for c in read_html_commands(static) if c["type"] == "set_animation"]
    with pytest.raises(InvalidInputError, match="not a replay written by smcvel-pin"):
        read_html_commands(Path(__file__))


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_export_html_embeds_example_robot_meshes(name, request, tmp_path):
    robot = request.getfixturevalue(name)
    t, q, q_ref = sine_motion(robot, duration=1.0, rate=200.0)
    path = export_html(robot, t, q, q_ref, tmp_path / f"{name}.html")
    text = path.read_text(encoding="utf-8")
    assert not OFFLINE.search(text)
    assert not re.search(r"(https?|file|package)://[^\s\"'<>]*\.(dae|stl|obj|png|jpe?g|js)\b", text)
    cmds = read_html_commands(path)
    objs = objects(cmds)
    for geom in robot.visual_model.geometryObjects:
        mesh = Path(geom.meshPath).read_text(encoding="utf-8", errors="replace")
        arm = objs[f"{PATHS['robot']}/visuals/{geom.name}"]["object"]  # pinocchio's Collada
        assert arm["type"] == "_meshfile_object" and arm["format"] == "dae"
        assert arm["data"] == mesh  # the mesh itself, not a reference to a file
        assert all(v.startswith("data:") for v in arm["resources"].values())
        if geom.parentJoint != 0:  # the ghost's: a geometry, which takes a colour
            ghost = objs[f"{PATHS['ghost']}/visuals/{geom.name}"]
            assert ghost["geometries"][0]["type"] == "_meshfile_geometry"
            assert ghost["geometries"][0]["data"] == mesh
            assert ghost["materials"][0]["opacity"] == pytest.approx(GHOST_OPACITY)

    def strings(x):
        if isinstance(x, dict):
            for k, v in x.items():
                if k != "data":  # mesh file contents (XML namespaces are not fetched)
                    yield from strings(v)
        elif isinstance(x, list):
            for v in x:
                yield from strings(v)
        elif isinstance(x, str):
            yield x

    assert [s for s in strings(cmds) if re.match(r"^(https?|file|package|ftp)://", s)] == []
    # each mesh file is stored once, though the arm and its ghost both use it
    total = sum(Path(g.meshPath).stat().st_size for g in robot.visual_model.geometryObjects)
    assert path.stat().st_size < 0.6 * total + 1.5e6


def test_export_html_of_a_robot_without_visual_geometry(tmp_path):
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "rotor_joint")
    model.appendBodyToJoint(joint, pin.Inertia.Random(), pin.SE3.Identity())
    model.addBodyFrame("rotor_body", joint, pin.SE3.Identity(), 0)
    rotor = RobotModel(model, name="rotor")
    with pytest.warns(UserWarning, match="robot 'rotor' has no visual geometry to draw"):
        path = export_html(rotor, [0.0, 1.0], [[0.0], [1.0]], [[0.0], [1.5]], tmp_path / "r.html")
    assert PATHS["trail"] in objects(read_html_commands(path))


def test_export_html_writes_whole_or_not_at_all(arm, motion, tmp_path, monkeypatch):
    t, q, q_ref = motion
    path = tmp_path / "replay.html"
    path.write_text("previous replay")
    calls, pack = [], html.umsgpack.packb

    def failing(cmd):
        calls.append(cmd)
        if len(calls) == 5:
            raise OSError("disk full")
        return pack(cmd)

    monkeypatch.setattr(html.umsgpack, "packb", failing)
    with pytest.raises(OSError, match="disk full"):
        export_html(arm, t, q, q_ref, path)
    assert path.read_text() == "previous replay"
    assert [p.name for p in tmp_path.iterdir()] == ["replay.html"]  # no temporary file left

    monkeypatch.undo()
    export_html(arm, t, q, q_ref, path)
    assert path.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")


def test_export_log_html_from_a_saved_log(arm, tmp_path):
    t, q, q_ref = sine_motion(arm, duration=1.0, rate=100.0)
    zeros = np.zeros_like(q)
    log = SimulationLog(t, q, zeros, q_ref, *[zeros] * 6, robot_name="dd3dof")
    saved = SimulationLog.load(log.save(tmp_path / "run.npz"))
    path = export_log_html(saved, tmp_path / "run.html", fps=10, trail=False)
    paths = set(objects(read_html_commands(path)))
    assert any(p.startswith(PATHS["ghost"]) for p in paths) and PATHS["trail"] not in paths
    with pytest.raises(DimensionError, match="robot 'ur5' has nq = 6"):
        export_log_html(saved, tmp_path / "ur5.html", robot="ur5")


def test_importing_viz_loads_neither_pyplot_nor_meshcat():
    code = (
        "import sys, smcvel_pin.viz as viz\n"
        "heavy = ('matplotlib.pyplot', 'meshcat', 'IPython')\n"
        "assert not [m for m in heavy if m in sys.modules], sys.modules.keys()\n"
        "assert callable(viz.export_html) and callable(viz.paper_figures)\n"
        "assert 'matplotlib.pyplot' not in sys.modules and 'meshcat' in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


# ---------------------------------------------------------------------------- browser
def load_replay(driver, path: Path, at: float) -> None:
    """Open an exported replay, wait until it is loaded, pause it at time ``at`` [s]."""
    driver.get(path.resolve().as_uri())
    state = browser.wait_for(
        driver, "return window.smcvelReady ? 'ready' : window.smcvelError", timeout=60
    )
    assert state == "ready", f"the replay did not load: {state}"
    driver.execute_script("viewer.animator.pause(); viewer.animator.seek(arguments[0]);", at)
    browser.settle(driver)


def assert_drawn(before, after, box, what, minimum=300, fraction=0.04):
    x0, y0, x1, y1 = box
    area = max(1, (x1 - x0) * (y1 - y0))
    changed = browser.changed_pixels(before, after, box)
    assert changed >= max(minimum, fraction * area), (
        f"{what}: only {changed} of {area} pixels where it stands change when it is hidden"
    )


@pytest.mark.browser
def test_browser_draws_exported_replay(chromium, arm, motion, tmp_path):
    t, q, q_ref = motion
    path = export_html(arm, t, q, q_ref, tmp_path / "paper.html")
    load_replay(chromium, path, at=1.0)
    full = browser.screenshot(chromium, "export-dd3dof-full")
    box = browser.screen_box(chromium, PATHS["robot"], full.shape)
    ghost_box = browser.screen_box(chromium, PATHS["ghost"], full.shape)
    assert box[2] - box[0] > 0.25 * full.shape[1], f"the arm is too small in the view: {box}"

    browser.set_visible(chromium, PATHS["robot"], False)
    browser.settle(chromium)
    no_robot = browser.screenshot(chromium, "export-dd3dof-no-robot")
    browser.settle(chromium)
    again = browser.screenshot(chromium, "export-dd3dof-no-robot-again")
    assert browser.changed_pixels(no_robot, again) <= 5  # the comparison itself is noise-free
    assert_drawn(full, no_robot, box, "the arm")

    browser.set_visible(chromium, PATHS["ghost"], False)
    browser.settle(chromium)
    no_ghost = browser.screenshot(chromium, "export-dd3dof-no-ghost")
    assert_drawn(no_robot, no_ghost, ghost_box, "the ghost", minimum=150, fraction=0.02)

    browser.set_visible(chromium, PATHS["trail"], False)
    browser.settle(chromium)
    empty = browser.screenshot(chromium, "export-dd3dof-empty")
    assert browser.changed_pixels(no_ghost, empty) >= 40, "no trail was drawn"

    browser.set_visible(chromium, PATHS["robot"], True)  # the animation moves the arm
    chromium.execute_script("viewer.animator.seek(2.25);")
    browser.settle(chromium)
    later = browser.screenshot(chromium, "export-dd3dof-later")
    box_later = browser.screen_box(chromium, PATHS["robot"], later.shape)
    union = (*np.minimum(box[:2], box_later[:2]), *np.maximum(box[2:], box_later[2:]))
    assert browser.changed_pixels(no_ghost, later, union) > 300


@pytest.mark.browser
@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_browser_draws_example_robot_meshes(chromium, name, request, tmp_path):
    robot = request.getfixturevalue(name)
    t, q, q_ref = sine_motion(robot, duration=1.0, rate=100.0)
    path = export_html(robot, t, q, q_ref, tmp_path / f"{name}.html")
    load_replay(chromium, path, at=0.5)
    full = browser.screenshot(chromium, f"export-{name}-full")
    box = browser.screen_box(chromium, PATHS["robot"], full.shape)
    ghost_box = browser.screen_box(chromium, PATHS["ghost"], full.shape)
    assert box[2] - box[0] > 0.2 * full.shape[1], f"the {name} is too small in the view: {box}"
    browser.set_visible(chromium, PATHS["robot"], False)
    browser.settle(chromium)
    no_robot = browser.screenshot(chromium, f"export-{name}-no-robot")
    browser.set_visible(chromium, PATHS["ghost"], False)
    browser.settle(chromium)
    empty = browser.screenshot(chromium, f"export-{name}-empty")
    assert_drawn(full, no_robot, box, f"the {name} meshes")
    assert_drawn(no_robot, empty, ghost_box, f"the {name} ghost", minimum=150, fraction=0.02)
