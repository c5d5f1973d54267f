"""Tests of smcvel_pin.viz.meshcat: the loopback-only meshcat server, the live ArmViewer and
replay_log (what ``smcvel-pin viz`` runs).

Every server started here is checked to be gone at the end. The ``browser`` test opens the
live page in headless Chromium (see browser.py) and checks that the arm and its ghost are
drawn: pixels where they stand change when they are hidden.
"""

from __future__ import annotations

import re
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
from types import SimpleNamespace

import browser
import numpy as np
import pytest
from viz_support import (
    accepts,
    alive,
    kill_if_alive,
    listening_sockets,
    port_of,
    sine_motion,
    wait_gone,
)

from smcvel_pin import cli
from smcvel_pin.exceptions import DimensionError, InvalidInputError, SmcvelError
from smcvel_pin.sim.log import SimulationLog
from smcvel_pin.viz import meshcat as live
from smcvel_pin.viz.meshcat import PATHS, ArmViewer, ServerTimeoutError, replay_log

URL = re.compile(r"http://127\.0\.0\.1:\d+/static/")


def test_viewer_server_binds_loopback_only_and_stops_on_close(arm):
    viewer = ArmViewer(arm)
    pid = viewer.server_pid
    try:
        assert URL.fullmatch(viewer.url) and viewer.zmq_url.startswith("tcp://127.0.0.1:")
        assert repr(viewer) == f"ArmViewer(robot='dd3dof', {viewer.url})"
        http_port, zmq_port = port_of(viewer.url), port_of(viewer.zmq_url)
        with urllib.request.urlopen(viewer.url, timeout=5) as page:
            assert b"MeshCat.Viewer" in page.read()
        if Path(f"/proc/{pid}/fd").is_dir():
            sockets = listening_sockets(pid)
            assert {port for _, port in sockets} >= {http_port, zmq_port}
            assert {ip for ip, _ in sockets} == {"127.0.0.1"}, sockets
        assert viewer.browsers() == 0 and not viewer.wait_for_browser(timeout=0.2)
        assert alive(pid)
    finally:
        viewer.close()
    assert viewer.closed and viewer.server_pid is None and "closed" in repr(viewer)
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
        with pytest.raises(InvalidInputError, match="unknown part 'arm'; known: ghost, robot"):
            viewer.set_visible("arm", False)
        viewer.display([0.1, 0.2, 0.3], [0.2, 0.3, 0.4])
        viewer.set_visible("trail", False)
        viewer.frame([[0.1, 0.2, 0.3], [0.3, 0.2, 0.1]], [[0.0, 0.0, 0.0], [0.1, 0.1, 0.1]])
        viewer.clear_trail()
        t, q, q_ref = sine_motion(arm, duration=0.6, rate=500.0)
        with pytest.raises(InvalidInputError, match=r"speed = 0\.0 is not allowed"):
            viewer.replay(t, q, q_ref, speed=0)
        with pytest.raises(DimensionError, match="q has 2 columns"):
            viewer.replay(t, q[:, :2])
        start = time.monotonic()
        assert viewer.replay(t, q, q_ref) == 19  # 0.6 s at 30 frames/s
        assert 0.6 <= time.monotonic() - start < 1.5
        start = time.monotonic()
        assert viewer.replay(t, q, speed=3.0) == 7  # 0.2 s of wall-clock time
        assert 0.2 <= time.monotonic() - start < 0.9
    assert wait_gone(pid, 1.0)


def test_viewer_connects_to_a_running_server(arm):
    with ArmViewer(arm, ghost=False) as owner:
        with ArmViewer(arm, zmq_url=owner.zmq_url) as client:
            assert client.url == owner.url and client.server_pid is None
            client.display([0.3, 0.2, 0.1], [0.0, 0.0, 0.0])
            assert client.browsers() == 0 and not client.wait_for_browser(timeout=0.2)
        assert alive(owner.server_pid)  # not ours to stop
        owner.display(arm.neutral())  # the server still answers
    with pytest.raises(InvalidInputError, match="zmq_url"):
        ArmViewer(arm, zmq_url="127.0.0.1:6000")
    with pytest.raises(InvalidInputError, match="robot must be a RobotModel"):
        ArmViewer("dd3dof")


def test_viewer_times_out_on_a_silent_server(arm, monkeypatch):
    with socket.socket() as s:  # a free port: nothing answers there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.setattr(live._Window, "timeout", 0.3)
    start = time.monotonic()
    with pytest.raises(ServerTimeoutError, match=f"tcp://127.0.0.1:{port} did not answer"):
        ArmViewer(arm, zmq_url=f"tcp://127.0.0.1:{port}")
    assert time.monotonic() - start < 5.0
    assert issubclass(ServerTimeoutError, SmcvelError) and issubclass(
        ServerTimeoutError, TimeoutError
    )


@pytest.mark.parametrize("how", ["exit", "kill"])
def test_server_does_not_outlive_the_program(how):
    code = (
        "import sys, time\n"
        "from smcvel_pin.model.robots import load_robot\n"
        "from smcvel_pin.viz.meshcat import ArmViewer\n"
        "viewer = ArmViewer(load_robot('dd3dof'))\n"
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


# ---------------------------------------------------------------------------- replay_log
def test_replay_log_says_the_url_first_and_stops_the_server(arm):
    t, q, q_ref = sine_motion(arm, duration=1.0, rate=200.0)
    said = []
    log = SimpleNamespace(t=t, q=q, q_ref=q_ref, robot_name="dd3dof")
    start = time.monotonic()
    assert replay_log(log, speed=4.0, hold=False, say=said.append) == 9  # 0.25 s at 30 fps
    assert time.monotonic() - start < 5.0
    assert URL.fullmatch(said[0].split()[-1]), said
    assert not accepts(port_of(said[0])), "the meshcat server is still running"
    with pytest.raises(DimensionError, match="the log's q has 3 columns, robot 'ur5' has nq = 6"):
        replay_log(log, robot="ur5", say=said.append)
    with pytest.raises(InvalidInputError, match=r"fps = -1\.0 frames/s is not allowed"):
        replay_log(log, fps=-1)


def test_replay_log_holds_until_ctrl_c(arm, tmp_path):
    t, q, q_ref = sine_motion(arm, duration=0.5, rate=200.0)
    zeros = np.zeros_like(q)
    log = SimulationLog(t, q, zeros, q_ref, *[zeros] * 6, robot_name="dd3dof")
    path = log.save(tmp_path / "run.npz")
    code = "import sys; from smcvel_pin.cli import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.Popen(
        [sys.executable, "-c", code, "viz", str(path), "--speed", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        first = proc.stdout.readline()
        assert URL.search(first), f"the URL is not said first: {first!r}"
        lines = [proc.stdout.readline() for _ in range(2)]
        assert "until Ctrl-C" in lines[-1], lines
        time.sleep(0.5)
        assert proc.poll() is None, "the viewer did not hold"
        port = port_of(URL.search(first).group(0))
        assert accepts(port)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0, proc.stderr.read()
        assert not accepts(port), "the meshcat server outlived the CLI"
    finally:
        proc.kill()
        proc.wait()
        proc.stdout.close()
        proc.stderr.close()


def test_cli_viz_once_and_html(arm, tmp_path, capsys):
    t, q, q_ref = sine_motion(arm, duration=0.5, rate=200.0)
    zeros = np.zeros_like(q)
    log = SimulationLog(t, q, zeros, q_ref, *[zeros] * 6, robot_name="dd3dof")
    path = str(log.save(tmp_path / "run.npz"))
    assert cli.main(["viz", path, "--once", "--speed", "4"]) == 0
    out = capsys.readouterr().out
    assert URL.search(out.splitlines()[0]) and not accepts(port_of(out.splitlines()[0]))
    html = tmp_path / "run.html"
    assert cli.main(["viz", path, "--html", str(html), "--no-trail"]) == 0
    assert "wrote" in capsys.readouterr().out and html.is_file()
    assert cli.main(["viz", path, "--robot", "ur5", "--html", str(html)]) == 2
    assert "q has 3 columns, robot 'ur5' has nq = 6" in capsys.readouterr().err
    pages = {}
    for flags in ([], ["--once"]):  # --once: a page that plays once
        pages[len(flags)] = page = tmp_path / f"page{len(flags)}.html"
        assert cli.main(["viz", path, "--html", str(page), *flags]) == 0
    assert pages[0].read_bytes() != pages[1].read_bytes()
    assert cli.main(["viz", path, "--html", str(html), "--speed", "2", "--wait"]) == 2
    err = capsys.readouterr().err
    assert "--speed, --wait: for the live viewer, not --html" in err


# ---------------------------------------------------------------------------- browser
def node_position(driver, path):
    return driver.execute_script(
        "return viewer.scene_tree.find(arguments[0].split('/').filter(Boolean))"
        ".object.position.toArray();",
        path,
    )


@pytest.mark.browser
def test_browser_draws_live_viewer(chromium, arm):
    q, q_ref = np.array([0.5, -0.7, 0.4]), np.array([0.8, -0.4, 0.6])
    tool_node = f"{PATHS['robot']}/visuals/tool_0"
    viewer = ArmViewer(arm)
    pid = viewer.server_pid
    try:
        viewer.frame([q, q_ref])
        chromium.get(viewer.url)
        assert viewer.wait_for_browser(timeout=20), "the page did not connect to the server"
        assert viewer.browsers() == 1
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
            tool_node,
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
        changed = browser.changed_pixels(full, empty, box)
        assert changed >= 300, f"the live arm: only {changed} pixels change when it is hidden"
        changed = browser.changed_pixels(full, empty, ghost_box)
        assert changed >= 150, f"the live ghost: only {changed} pixels change when hidden"

        # a replay is an animation played by the page; it ends at the last sample
        viewer.set_visible("robot", True)
        viewer.set_visible("ghost", True)
        t, qs, refs = sine_motion(arm, duration=1.0, rate=200.0)
        viewer.replay(t, qs, refs, speed=2.0)
        browser.wait_for(
            chromium, "return viewer.animator.actions.length > 0 && !viewer.animator.playing", 20
        )
        browser.settle(chromium)
        assert node_position(chromium, tool_node) == pytest.approx(
            arm.tool_position(qs[-1]).tolist(), abs=1e-5
        )
        browser.screenshot(chromium, "live-dd3dof-replayed")
    finally:
        viewer.close()
    assert wait_gone(pid, 1.0) and not accepts(port_of(viewer.url))
