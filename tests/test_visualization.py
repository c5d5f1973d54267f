"""Tests of smcvel_pin.visualization: HTML export, the live meshcat viewer, the CLI part.

The tests marked ``browser`` open the pages in headless Chromium (see tests/browser.py),
take screenshots (kept in test-artifacts/) and check that the arm, its ghost and its trail
were drawn: pixels where they stand must change when they are hidden.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import signal
import socket
import subprocess
import sys
import time
import types
import urllib.request
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from smcvel_pin import RobotModel
from smcvel_pin import visualization as viz
from smcvel_pin.exceptions import (
    DimensionError,
    InvalidInputError,
    LogFormatError,
    SmcvelError,
    UnknownNameError,
)
from smcvel_pin.visualization import (
    ArmViewer,
    add_viz_arguments,
    export_html,
    read_html_commands,
    run_viz,
    scene_paths,
    trajectory_from_log,
)

try:  # tests/ as a package, or as a plain folder on sys.path (pytest's default)
    from . import browser
except ImportError:
    import browser  # type: ignore[no-redef]

PATHS = scene_paths()


# ---------------------------------------------------------------------------- helpers
def sine_motion(robot: RobotModel, duration: float = 4.0, rate: float = 1000.0):
    """A smooth motion (t, q, q_ref) sampled at ``rate`` Hz; the reference leads q."""
    t = np.arange(round(duration * rate) + 1) / rate
    n = robot.nq
    amp = np.linspace(0.7, 0.4, n)
    phase = np.arange(n)
    q_ref = amp * np.sin(2 * np.pi * 0.4 * t[:, None] + phase)
    q = amp * np.sin(2 * np.pi * 0.4 * (t[:, None] - 0.25) + phase)
    return t, q, q_ref


@pytest.fixture(scope="module")
def motion(arm):
    return sine_motion(arm)


def alive(pid: int) -> bool:
    """True while process ``pid`` exists and is not a zombie."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, IndexError):
        return False
    return state != "Z"


def wait_gone(pid: int, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while alive(pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    return not alive(pid)


def accepts(port: int, host: str = "127.0.0.1") -> bool:
    with contextlib.closing(socket.socket(socket.AF_INET, socket.SOCK_STREAM)) as s:
        s.settimeout(1.0)
        return s.connect_ex((host, port)) == 0


def port_of(url: str) -> int:
    return int(re.search(r":(\d+)(/|$)", url).group(1))


def listening_sockets(pid: int) -> list[tuple[str, int]]:
    """(address, port) of the TCP sockets process ``pid`` listens on, from /proc (Linux)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        with contextlib.suppress(OSError):
            target = os.readlink(fd)
            if target.startswith("socket:["):
                inodes.add(target[8:-1])
    found = []
    for table, width in (("tcp", 8), ("tcp6", 32)):
        lines = Path(f"/proc/net/{table}").read_text().splitlines()[1:]
        for line in lines:
            fields = line.split()
            local, state, inode = fields[1], fields[3], fields[9]
            if state != "0A" or inode not in inodes:  # 0A: LISTEN
                continue
            address, port = local.split(":")
            raw = bytes.fromhex(address)
            if width == 8:
                ip = socket.inet_ntop(socket.AF_INET, raw[::-1])
            else:
                words = b"".join(raw[i : i + 4][::-1] for i in range(0, 16, 4))
                ip = socket.inet_ntop(socket.AF_INET6, words)
            found.append((ip, int(port, 16)))
    return found


def kill_if_alive(pid: int | None) -> None:
    if pid is not None and alive(pid):
        os.kill(pid, signal.SIGKILL)


# ---------------------------------------------------------------------------- logs
def test_trajectory_from_log_accepts_objects_and_mappings(arm, motion, tmp_path):
    t, q, q_ref = motion
    t2, q2, r2 = trajectory_from_log(SimpleNamespace(t=t, q=q, q_ref=q_ref))
    assert np.array_equal(t2, t) and np.array_equal(q2, q) and np.array_equal(r2, q_ref)
    assert trajectory_from_log(SimpleNamespace(t=t, q=q))[2] is None
    assert trajectory_from_log(SimpleNamespace(t=t, q=q, q_ref=None))[2] is None
    assert trajectory_from_log({"t": t, "q": q})[2] is None
    np.savez(tmp_path / "log.npz", t=t, q=q, q_ref=q_ref)
    with np.load(tmp_path / "log.npz") as npz:
        assert np.array_equal(trajectory_from_log(npz)[2], q_ref)


@pytest.mark.parametrize(
    ("log", "error", "message"),
    [
        (SimpleNamespace(q=np.zeros((3, 3))), InvalidInputError, "has no t"),
        (
            SimpleNamespace(t=[0, 1, 1], q=np.zeros((3, 3))),
            InvalidInputError,
            "strictly increasing",
        ),
        (
            SimpleNamespace(t=[0, 1, 2], q=np.zeros((2, 3))),
            DimensionError,
            "q has 2 rows but t has 3",
        ),
        (SimpleNamespace(t=[[0, 1]], q=np.zeros((2, 3))), DimensionError, "1-D"),
        (
            SimpleNamespace(t=[0, 1], q=np.zeros((2, 3)), q_ref=np.zeros((2, 2))),
            DimensionError,
            "q_ref has 2 columns, the model has nq = 3",
        ),
        (SimpleNamespace(t=[0, np.nan], q=np.zeros((2, 3))), InvalidInputError, "t[1] = nan"),
    ],
)
def test_trajectory_from_log_rejects_bad_logs(log, error, message):
    with pytest.raises(error, match=re.escape(message)):
        trajectory_from_log(log)


def test_resample_gives_frames_at_fps(motion):
    t, q, q_ref = motion  # 4 s at 1 kHz
    ft, fq, fr = viz.resample(t, q, 30.0, q_ref)
    assert len(ft) == 121 and fq.shape == (121, q.shape[1]) and fr.shape == fq.shape
    assert np.allclose(np.diff(ft), 1 / 30)
    assert np.allclose(fq[30], np.array([np.interp(1.0, t, q[:, j]) for j in range(q.shape[1])]))
    ragged = np.linspace(0.0, 1.05, 106)
    ft, _, _ = viz.resample(ragged, np.zeros((106, 2)), 10.0)
    assert len(ft) == 12 and ft[-1] == pytest.approx(1.05) and ft[-2] == pytest.approx(1.0)


# ---------------------------------------------------------------------------- export
def test_export_html_paper_arm(arm, motion, tmp_path):
    t, q, q_ref = motion
    path = export_html(arm, t, q, q_ref, tmp_path / "out" / "paper.html")
    assert path == tmp_path / "out" / "paper.html" and path.is_file()
    html = path.read_text(encoding="utf-8")
    assert html.startswith("<!DOCTYPE html>") and "MeshCat.Viewer" in html
    assert path.stat().st_size < 1.5e6  # the viewer script (0.85 MB) and a small animation
    assert not re.search(r"<script[^>]*\bsrc=|<link\b|<img\b|<iframe\b", html, re.I)
    cmds = read_html_commands(path)
    objects = {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}
    robot = [p for p in objects if p.startswith(PATHS["robot"] + "/")]
    ghost = [p for p in objects if p.startswith(PATHS["ghost"] + "/")]
    assert len(robot) == len(arm.visual_model.geometryObjects) == 8
    assert len(ghost) == 7  # the base is fixed to the world: no ghost of it
    for p in ghost:
        material = objects[p]["materials"][0]
        assert material["transparent"] and material["opacity"] == pytest.approx(0.3)
    assert PATHS["trail"] in objects and PATHS["reference_trail"] in objects
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    tracks = {a["path"]: a["clip"] for a in anim["animations"]}
    assert set(robot) | set(ghost) <= set(tracks)
    clip = tracks[f"{PATHS['robot']}/tool_0"]
    assert clip["fps"] == 30.0
    keys = clip["tracks"][0]["keys"]
    assert len(keys) == 121 and keys[-1]["time"] == pytest.approx(120.0)
    # the tool sphere follows the tool frame
    for k in (0, 60, 120):
        tk = k / 30.0
        qk = [np.interp(tk, t, q[:, j]) for j in range(3)]
        assert keys[k]["value"] == pytest.approx(arm.tool_position(qk).tolist(), abs=1e-9)
    # the trail shows one more point per frame
    trail = tracks[f"{PATHS['trail']}/<object>"]["tracks"][0]
    assert trail["name"] == ".geometry[drawRange].count"
    assert [k["value"] for k in trail["keys"][:3]] == [1.0, 2.0, 3.0]
    points = np.frombuffer(
        objects[PATHS["trail"]]["geometries"][0]["data"]["attributes"]["position"]["array"].data,
        dtype=np.float32,
    ).reshape(-1, 3)
    assert points.shape == (121, 3)
    assert points[-1] == pytest.approx(arm.tool_position(q[-1]), abs=1e-6)


def test_export_html_is_reproducible_and_options_work(arm, motion, tmp_path):
    t, q, q_ref = motion
    a = export_html(arm, t, q, q_ref, tmp_path / "a.html", fps=10)
    b = export_html(arm, t, q, q_ref, tmp_path / "b.html", fps=10)
    assert a.read_bytes() == b.read_bytes()
    plain = export_html(arm, t, q, None, tmp_path / "c.html", ghost=True, trail=False)
    paths = {c["path"] for c in read_html_commands(plain) if c["type"] == "set_object"}
    assert not any(p.startswith(PATHS["ghost"]) or "trail" in p for p in paths)
    static = export_html(arm, [0.0], [[0.1, 0.2, 0.3]], None, tmp_path / "d.html")
    assert not [c for c in read_html_commands(static) if c["type"] == "set_animation"]


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_export_html_embeds_example_robot_meshes(name, request, tmp_path):
    robot = request.getfixturevalue(name)
    t, q, q_ref = sine_motion(robot, duration=1.0, rate=200.0)
    path = export_html(robot, t, q, q_ref, tmp_path / f"{name}.html")
    html = path.read_text(encoding="utf-8")
    assert not re.search(r"<script[^>]*\bsrc=|<link\b|<img\b|<iframe\b", html, re.I)
    assert not re.search(r"(https?|file|package)://[^\s\"'<>]*\.(dae|stl|obj|png|jpe?g|js)\b", html)
    cmds = read_html_commands(path)
    objects = {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}
    for geom in robot.visual_model.geometryObjects:
        text = Path(geom.meshPath).read_text(encoding="utf-8", errors="replace")
        node = re.sub(r"[/\s]+", "_", geom.name)
        mesh = objects[f"{PATHS['robot']}/{node}"]["object"]
        assert mesh["type"] == "_meshfile_object" and mesh["format"] == "dae"
        assert mesh["data"] == text  # the mesh itself, not a reference to a file
        assert all(v.startswith("data:") for v in mesh["resources"].values())
        if geom.parentJoint != 0:
            ghost = objects[f"{PATHS['ghost']}/{node}"]
            assert ghost["geometries"][0]["data"] == text
            assert ghost["materials"][0]["opacity"] == pytest.approx(0.3)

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

    urls = [s for s in strings(cmds) if re.match(r"^(https?|file|package|ftp)://", s)]
    assert urls == []
    # each mesh file is stored once, though the arm and its ghost both use it
    total = sum(Path(g.meshPath).stat().st_size for g in robot.visual_model.geometryObjects)
    assert path.stat().st_size < 0.6 * total + 1.5e6


@pytest.mark.parametrize(
    ("args", "error", "message"),
    [
        (([0, 1, 2], np.zeros((3, 2))), DimensionError, "q has 2 columns, the model has nq = 3"),
        (([0, 1, 2], np.zeros((2, 3))), DimensionError, "q has 2 rows but t has 3 samples"),
        (([0, 2, 1], np.zeros((3, 3))), InvalidInputError, "t[2] = 1.0 s is not greater than"),
        (([], np.zeros((0, 3))), DimensionError, "t is empty"),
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
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_export_html_rejects_bad_options(arm, motion, tmp_path):
    t, q, _ = motion
    with pytest.raises(
        InvalidInputError, match=r"fps = 0\.0 frames/s is not allowed: it must be > 0"
    ):
        export_html(arm, t, q, path=tmp_path / "x.html", fps=0)
    with pytest.raises(InvalidInputError, match="is a folder"):
        export_html(arm, t, q, path=tmp_path)
    with pytest.raises(InvalidInputError, match="robot must be a RobotModel"):
        export_html("dd3dof", t, q, path=tmp_path / "x.html")


def test_export_html_writes_whole_or_not_at_all(arm, motion, tmp_path, monkeypatch):
    t, q, q_ref = motion
    path = tmp_path / "replay.html"
    path.write_text("previous replay")
    calls = {"n": 0}
    encode = viz._encode_command

    def failing(cmd):
        calls["n"] += 1
        if calls["n"] == 5:
            raise OSError("disk full")
        return encode(cmd)

    monkeypatch.setattr(viz, "_encode_command", failing)
    with pytest.raises(OSError, match="disk full"):
        export_html(arm, t, q, q_ref, path)
    assert path.read_text() == "previous replay"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["replay.html"]

    def chunks():  # fails after part of the file was written
        yield "<!DOCTYPE html>" * 1000
        raise RuntimeError("interrupted")

    with pytest.raises(RuntimeError, match="interrupted"):
        viz._atomic_write(path, chunks())
    assert path.read_text() == "previous replay"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["replay.html"]
    monkeypatch.undo()
    export_html(arm, t, q, q_ref, path)
    assert path.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["replay.html"]


# ---------------------------------------------------------------------------- live viewer
def test_viewer_server_binds_loopback_only_and_stops_on_close(arm):
    viewer = ArmViewer(arm)
    pid = viewer.server_pid
    try:
        assert viewer.url.startswith("http://127.0.0.1:") and viewer.url.endswith("/static/")
        assert viewer.zmq_url.startswith("tcp://127.0.0.1:")
        http_port, zmq_port = port_of(viewer.url), port_of(viewer.zmq_url)
        with urllib.request.urlopen(viewer.url, timeout=5) as page:
            assert b"MeshCat.Viewer" in page.read()
        if Path(f"/proc/{pid}/fd").is_dir():
            sockets = listening_sockets(pid)
            assert {port for _, port in sockets} >= {http_port, zmq_port}
            assert {ip for ip, _ in sockets} == {"127.0.0.1"}, sockets
        assert viewer.server_pid == pid and alive(pid)
    finally:
        viewer.close()
    assert viewer.closed and viewer.server_pid is None
    assert wait_gone(pid, 1.0), "the meshcat server outlived close()"
    assert not accepts(http_port) and not accepts(zmq_port)
    viewer.close()  # idempotent
    with pytest.raises(SmcvelError, match="closed"):
        viewer.display(arm.neutral())


def test_viewer_display_validates_and_replays_in_real_time(arm):
    with ArmViewer(arm) as viewer:
        pid = viewer.server_pid
        with pytest.raises(DimensionError, match="q has 2 entries, the model has nq = 3"):
            viewer.display([0.0, 0.0])
        with pytest.raises(DimensionError, match="q_ref has 4 entries"):
            viewer.display([0.0, 0.0, 0.0], [0.0] * 4)
        with pytest.raises(InvalidInputError, match="unknown part 'arm'"):
            viewer.set_visible("arm", False)
        viewer.display([0.1, 0.2, 0.3], [0.2, 0.3, 0.4])
        t, q, q_ref = sine_motion(arm, duration=0.6, rate=500.0)
        with pytest.raises(InvalidInputError, match=r"speed = 0\.0 is not allowed"):
            viewer.replay(t, q, q_ref, speed=0)
        start = time.monotonic()
        frames = viewer.replay(t, q, q_ref)
        elapsed = time.monotonic() - start
        assert 0.58 <= elapsed < 1.5 and frames >= 10
        start = time.monotonic()
        viewer.replay(t, q, speed=3.0)
        assert 0.19 <= time.monotonic() - start < 0.9
    assert wait_gone(pid, 1.0)


def test_viewer_connects_to_a_running_server(arm):
    with ArmViewer(arm, ghost=False) as owner:
        with ArmViewer(arm, zmq_url=owner.zmq_url) as client:
            assert client.url == owner.url and client.server_pid is None
            client.display([0.3, 0.2, 0.1], [0.0, 0.0, 0.0])
        assert alive(owner.server_pid)  # not ours to stop
        owner.display(arm.neutral())
    with pytest.raises(InvalidInputError, match="zmq_url"):
        ArmViewer(arm, zmq_url="127.0.0.1:6000")


@pytest.mark.parametrize("how", ["exit", "kill"])
def test_server_does_not_outlive_the_program(how):
    code = (
        "import sys, time\n"
        "from smcvel_pin import RobotModel\n"
        "from smcvel_pin.visualization import ArmViewer\n"
        "viewer = ArmViewer(RobotModel.paper_arm())\n"
        "print(viewer.server_pid, flush=True)\n"
        "if sys.argv[1] == 'kill':\n"
        "    time.sleep(120)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code, how], stdout=subprocess.PIPE, text=True)
    pid = None
    try:
        pid = int(proc.stdout.readline())
        if how == "kill":
            assert alive(pid)
            proc.kill()  # SIGKILL: no atexit, no finally; the server notices by itself
        proc.wait(timeout=20)
        assert wait_gone(pid, 5.0), f"meshcat server {pid} left behind ({how})"
    finally:
        proc.kill()
        proc.wait()
        proc.stdout.close()
        kill_if_alive(pid)


# ---------------------------------------------------------------------------- CLI
@pytest.fixture
def fake_logs(monkeypatch):
    """A stand-in for smcvel_pin.simulation.SimulationLog: path -> log object."""
    logs: dict[str, SimpleNamespace] = {}

    class SimulationLog:
        @staticmethod
        def load(path):
            if str(path) not in logs:
                raise LogFormatError(f"{path} is not a simulation log")
            return logs[str(path)]

    module = types.ModuleType("smcvel_pin.simulation")
    module.SimulationLog = SimulationLog
    monkeypatch.setitem(sys.modules, "smcvel_pin.simulation", module)
    return logs


def parse_viz(argv):
    parser = argparse.ArgumentParser(prog="smcvel-pin viz")
    add_viz_arguments(parser)
    return parser.parse_args(argv)


def test_run_viz_exports_html(fake_logs, motion, tmp_path, capsys):
    t, q, q_ref = motion
    fake_logs["run.npz"] = SimpleNamespace(t=t, q=q, q_ref=q_ref, robot_name="dd3dof")
    out = tmp_path / "run.html"
    assert run_viz(parse_viz(["run.npz", "--html", str(out), "--fps", "10", "--no-trail"])) == 0
    assert "wrote" in capsys.readouterr().out
    paths = {c["path"] for c in read_html_commands(out) if c["type"] == "set_object"}
    assert not any("trail" in p for p in paths) and any(p.startswith(PATHS["ghost"]) for p in paths)
    assert run_viz(parse_viz(["run.npz", "--robot", "ur5", "--html", str(out)])) == 2
    assert "q has 3 columns, robot 'ur5' has nq = 6" in capsys.readouterr().err
    assert run_viz(parse_viz(["run.npz", "--robot", "kuka", "--html", str(out)])) == 2
    assert "unknown robot 'kuka'; known: dd3dof" in capsys.readouterr().err
    assert run_viz(parse_viz(["missing.npz", "--html", str(out)])) == 2
    assert "missing.npz is not a simulation log" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        parse_viz(["run.npz", "--speed", "0"])


def test_run_viz_replays_live_and_stops_the_server(fake_logs, arm, capsys):
    t, q, q_ref = sine_motion(arm, duration=1.0, rate=200.0)
    fake_logs["live.npz"] = SimpleNamespace(t=t, q=q, q_ref=q_ref, robot_name="dd3dof")
    start = time.monotonic()
    assert run_viz(parse_viz(["live.npz", "--speed", "4"])) == 0
    assert time.monotonic() - start < 5.0
    out = capsys.readouterr().out
    url = re.search(r"http://127\.0\.0\.1:\d+/static/", out).group(0)
    assert not accepts(port_of(url)), "the meshcat server is still running"


def test_robot_from_name():
    assert viz.robot_from_name("dd3dof").nq == 3
    with pytest.raises(UnknownNameError, match=r"unknown robot 'r2d2'; known: dd3dof, panda"):
        viz.robot_from_name("r2d2")


# ---------------------------------------------------------------------------- browser
@pytest.fixture(scope="module")
def chromium(tmp_path_factory):
    browser.require_browser()
    driver = browser.start_chromium(tmp_path_factory.mktemp("chromium-profile"))
    yield driver
    driver.quit()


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
    browser.set_visible(chromium, PATHS["reference_trail"], False)
    browser.settle(chromium)
    empty = browser.screenshot(chromium, "export-dd3dof-empty")
    assert browser.changed_pixels(no_ghost, empty) >= 40, "no trail was drawn"

    # the animation moves the arm
    browser.set_visible(chromium, PATHS["robot"], True)
    chromium.execute_script("viewer.animator.seek(2.25);")
    browser.settle(chromium)
    later = browser.screenshot(chromium, "export-dd3dof-later")
    box_later = browser.screen_box(chromium, PATHS["robot"], later.shape)
    union = (
        min(box[0], box_later[0]),
        min(box[1], box_later[1]),
        max(box[2], box_later[2]),
        max(box[3], box_later[3]),
    )
    assert browser.changed_pixels(no_ghost, later, union) > 300


@pytest.mark.browser
@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_browser_draws_example_robot_meshes(chromium, name, request, tmp_path):
    robot = request.getfixturevalue(name)
    t, q, q_ref = sine_motion(robot, duration=1.0, rate=100.0)
    path = export_html(robot, t, q, q_ref, tmp_path / f"{name}.html", trail=False)
    load_replay(chromium, path, at=0.5)
    full = browser.screenshot(chromium, f"export-{name}-full")
    box = browser.screen_box(chromium, PATHS["robot"], full.shape)
    ghost_box = browser.screen_box(chromium, PATHS["ghost"], full.shape)
    browser.set_visible(chromium, PATHS["robot"], False)
    browser.settle(chromium)
    no_robot = browser.screenshot(chromium, f"export-{name}-no-robot")
    browser.set_visible(chromium, PATHS["ghost"], False)
    browser.settle(chromium)
    empty = browser.screenshot(chromium, f"export-{name}-empty")
    assert_drawn(full, no_robot, box, f"the {name} meshes")
    assert_drawn(no_robot, empty, ghost_box, f"the {name} ghost", minimum=150, fraction=0.02)


@pytest.mark.browser
def test_browser_draws_live_viewer(chromium, arm):
    q, q_ref = np.array([0.5, -0.7, 0.4]), np.array([0.8, -0.4, 0.6])
    viewer = ArmViewer(arm)
    pid = viewer.server_pid
    try:
        viewer.frame([q, q_ref])
        chromium.get(viewer.url)
        assert viewer.wait_for_browser(timeout=20), "the page did not connect to the server"
        viewer.display(q, q_ref)  # sent live, through the websocket
        tool = arm.tool_position(q)
        browser.wait_for(
            chromium,
            """
            const n = viewer.scene_tree.find(arguments[0].split('/').filter(Boolean));
            const p = n.object.position;
            return Math.hypot(p.x - arguments[1], p.y - arguments[2], p.z - arguments[3]) < 1e-5;
            """,
            20,
            f"{PATHS['robot']}/tool_0",
            *tool.tolist(),
        )
        browser.settle(chromium)
        full = browser.screenshot(chromium, "live-dd3dof-full")
        box = browser.screen_box(chromium, PATHS["robot"], full.shape)
        ghost_box = browser.screen_box(chromium, PATHS["ghost"], full.shape)
        for part in ("robot", "ghost"):
            viewer.set_visible(part, False)
            browser.wait_for(
                chromium,
                "return viewer.scene_tree.find(arguments[0].split('/').filter(Boolean))"
                ".object.visible === false",
                20,
                PATHS[part],
            )
        browser.settle(chromium)
        empty = browser.screenshot(chromium, "live-dd3dof-empty")
        assert_drawn(full, empty, box, "the live arm")
        assert_drawn(full, empty, ghost_box, "the live ghost", minimum=150, fraction=0.02)
    finally:
        viewer.close()
    assert wait_gone(pid, 1.0) and not accepts(port_of(viewer.url))
