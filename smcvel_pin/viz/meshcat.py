"""Live meshcat view of an arm: the robot, a translucent reference ghost, the tool trail.

The scene is drawn by Pinocchio's ``MeshcatVisualizer`` (see :mod:`smcvel_pin.viz.html`,
which records the same scene into offline files); a replay is a ``meshcat.animation``
Animation, played by the browser. What the ecosystem lacks is here: a meshcat server bound
to 127.0.0.1 only (``meshcat-server`` listens on every interface) on ports chosen by the
OS, run as a subprocess that is stopped by :meth:`ArmViewer.close`, on ``with`` exit, at
interpreter exit, and by itself when its parent dies (even by SIGKILL); POSIX only.
:func:`replay_log` is what ``smcvel-pin viz`` runs.

Units: times in [s], joint angles in [rad] (or [m] for prismatic joints), positions in [m].
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import re
import select
import signal
import subprocess
import sys
import time
import weakref
import webbrowser
from collections.abc import Callable
from pathlib import Path
from typing import Any

import meshcat
import numpy as np
import umsgpack
import zmq

from .. import _validation as val
from ..exceptions import InvalidInputError, ServerTimeoutError, SmcvelError
from ..model.robot import RobotModel
from .html import PATHS, _polish, _Scene
from .trajectory import _positive, _samples, check_trajectory, log_trajectory, resample

#: Points kept in a live trail; seconds to wait for the meshcat server.
MAX_TRAIL_POINTS, SERVER_TIMEOUT = 5000, 30.0


# ---------------------------------------------------------------------------- server
# Run by the server subprocess: meshcat's ZMQ-websocket bridge with its web server bound to
# 127.0.0.1 and both ports chosen by the OS; it exits when its parent process is gone.
_SERVER_CODE = r"""
import os, sys
import tornado.httpserver, tornado.ioloop, tornado.netutil, zmq
from meshcat.servers.zmqserver import ZMQWebSocketBridge

class LoopbackBridge(ZMQWebSocketBridge):
    def make_app(self):
        app = super().make_app()
        def listen(port, **kwargs):
            sockets = tornado.netutil.bind_sockets(port, address="127.0.0.1")
            tornado.httpserver.HTTPServer(app, **kwargs).add_sockets(sockets)
            self.bound_port = sockets[0].getsockname()[1]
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
bridge.web_url = "http://127.0.0.1:%d/static/" % bridge.bound_port
print(bridge.zmq_url, bridge.web_url, flush=True)
devnull = os.open(os.devnull, os.O_WRONLY)
os.dup2(devnull, 1), os.dup2(devnull, 2)  # the parent reads no more
parent = int(sys.argv[1])
tornado.ioloop.PeriodicCallback(lambda: os.getppid() == parent or os._exit(0), 250).start()
bridge.run()
"""


def _start_server(timeout: float = SERVER_TIMEOUT) -> tuple[subprocess.Popen, str, str]:
    """Start the loopback-only meshcat server: (process, zmq_url, web_url)."""
    proc = subprocess.Popen(
        [sys.executable, "-c", _SERVER_CODE, str(os.getpid())],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,  # Ctrl-C goes to us; we stop it (and its group) in order
    )
    assert proc.stdout is not None and proc.stderr is not None
    try:  # one line, written at once: "zmq_url web_url"
        ready = select.select([proc.stdout], [], [], timeout)[0]
        urls = proc.stdout.readline().decode().split() if ready else []
        if len(urls) != 2:
            proc.kill()
            err = proc.communicate(timeout=5)[1].decode(errors="replace").strip()[-2000:]
            raise SmcvelError(f"the meshcat server did not start (in {timeout:g} s): {err}")
    except BaseException:
        _stop_server(proc)
        raise
    proc.stdout.close()
    proc.stderr.close()
    return proc, urls[0], urls[1]


def _stop_server(proc: subprocess.Popen) -> None:
    """Terminate the server's process group (SIGTERM, then SIGKILL) and reap it."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        if proc.poll() is not None:  # reaped: its pid (and group id) may be someone else's
            break
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, sig)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=5.0)
    for pipe in (proc.stdout, proc.stderr):
        if pipe is not None:
            pipe.close()


class _Window(meshcat.visualizer.ViewerWindow):
    """meshcat's link to its server, with time-outs (meshcat's own waits forever), a check
    of every reply, and without its print of the URL."""

    zmq_socket: Any = None
    timeout = SERVER_TIMEOUT  # [s]

    def __init__(self, zmq_url: str) -> None:
        with contextlib.redirect_stdout(io.StringIO()):
            super().__init__(zmq_url, start_server=False, server_args=[])

    def connect_zmq(self) -> None:
        if self.zmq_socket is not None:
            self.zmq_socket.close(linger=0)
        self.zmq_socket = self.context.socket(zmq.REQ)
        self.zmq_socket.setsockopt(zmq.LINGER, 0)
        self.zmq_socket.connect(self.zmq_url)

    def request(self, *frames: bytes, timeout: float | None = None) -> bytes:
        """Send ``frames``, return the reply; ServerTimeoutError after ``timeout`` [s] (None:
        :attr:`timeout`, inf: never)."""
        deadline = time.monotonic() + (self.timeout if timeout is None else timeout)
        self.zmq_socket.send_multipart(frames)
        while not self.zmq_socket.poll(1000 * min(1.0, max(0.0, deadline - time.monotonic()))):
            if time.monotonic() < deadline:
                continue  # polled in slices: Ctrl-C is not seen during a poll
            self.connect_zmq()  # a REQ socket cannot send again before a reply
            raise ServerTimeoutError(f"the meshcat server at {self.zmq_url} did not answer")
        return bytes(self.zmq_socket.recv())

    def request_web_url(self) -> str:
        return self.request(b"url").decode()

    def send(self, command: Any) -> None:
        cmd = _polish(command.lower())
        reply = self.request(cmd["type"].encode(), cmd["path"].encode(), umsgpack.packb(cmd))
        if reply != b"ok":
            raise SmcvelError(f"the meshcat server refused {cmd['type']}: {reply!r}")


def _finalize(window: _Window | None, server: subprocess.Popen | None, owner: int) -> None:
    if os.getpid() != owner:  # a forked child exiting: the viewer is its parent's
        return
    try:
        if window is not None:
            window.zmq_socket.close(linger=0)
    finally:
        if server is not None:
            _stop_server(server)


# ---------------------------------------------------------------------------- live viewer
@val.known_keywords
class ArmViewer:
    """A live meshcat view of an arm, its reference ghost and its tool trail.

    Use it as a context manager (or call :meth:`close`): the meshcat server it started is
    stopped then, at interpreter exit at the latest, and by itself if this process is killed.
    Open :attr:`url` in a browser; :attr:`viewer` is the ``meshcat.Visualizer``, to draw more.

    Args:
        robot: the arm (its URDF visual geometry is drawn).
        ghost: also load a translucent copy of the arm for the reference ψ_d.
        trail: draw the tool-frame trail.
        zmq_url: use a running meshcat server at this ZeroMQ address (left running by
            :meth:`close`) instead of starting one on 127.0.0.1.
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
        if zmq_url is not None and not re.match(r"^(tcp|ipc)://", str(zmq_url)):
            raise InvalidInputError(
                f"zmq_url = {zmq_url!r} is not allowed: it must look like tcp://127.0.0.1:6000"
            )
        self.robot, self._closed, self._server, window = robot, False, None, None
        try:
            if zmq_url is None:
                self._server, zmq_url, _ = _start_server()
            window = _Window(zmq_url)
            self.viewer = meshcat.Visualizer(window=window)
            self._scene = _Scene(robot, self.viewer, ghost=ghost, trail=trail)
        except BaseException:
            _finalize(window, self._server, os.getpid())
            raise
        self._window: _Window = window
        self._ghost_shown: bool | None = None
        self._trail: list[np.ndarray] = []
        self._finalizer = weakref.finalize(self, _finalize, window, self._server, os.getpid())
        try:  # a box about the base holding the stretched-out (neutral) arm
            reach = np.linalg.norm(self._scene.bounds([robot.neutral()[None]]), axis=1).max()
            self._scene.frame(reach * np.vstack([np.eye(3), -np.eye(3)]))
            self.display(robot.neutral())
            self.clear_trail()
        except BaseException:
            self.close()
            raise

    url = property(lambda self: str(self._window.web_url), doc="Address of the page.")
    zmq_url = property(lambda self: str(self._window.zmq_url), doc="The server's address.")
    closed = property(lambda self: self._closed, doc="True once closed.")

    @property
    def server_pid(self) -> int | None:
        """Process id of the meshcat server this viewer started (None: not ours, or closed)."""
        return None if self._server is None or self._closed else self._server.pid

    def _check_open(self) -> None:
        if self._closed:
            raise SmcvelError("this ArmViewer is closed")

    def open(self) -> bool:
        """Open :attr:`url` in the default web browser; False when none could be started."""
        return bool(webbrowser.open(self.url, new=2))

    def browsers(self) -> int | None:
        """Number of pages connected to the server (None: unknown, not a smcvel-pin server)."""
        self._check_open()
        reply = self._window.request(b"smcvel_clients")
        return int(reply) if reply.isdigit() else None

    def wait_for_browser(self, timeout: float | None = None) -> bool:
        """Block until a browser shows the page (timeout [s], None: forever); False on time-out.

        A meshcat server not started by smcvel-pin is asked meshcat's "wait": after a
        time-out, it answers nothing more until a browser connects.
        """
        self._check_open()
        deadline = math.inf if timeout is None else time.monotonic() + float(timeout)
        while (count := self.browsers()) == 0:
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.05)
        if count is not None:
            return True
        try:
            self._window.request(b"wait", timeout=math.inf if timeout is None else timeout)
            return True
        except ServerTimeoutError:
            val.warn_user("no browser in time; that server answers again once one is")
            return False
        finally:  # it answers "wait" outside its event handler: use a fresh socket
            self._window.connect_zmq()

    def set_visible(self, part: str, visible: bool) -> None:
        """Show or hide a part: "robot", "ghost" or "trail"."""
        self._check_open()
        self._scene.visible(val.choice(part, "part", [p for p in PATHS if p != "root"]), visible)

    def frame(self, q: Any, q_ref: Any = None) -> None:
        """Aim the camera so that the arm along q (K, nq) (and q_ref) fills the view."""
        self._check_open()
        qs = _samples(np.atleast_2d(q), "q", np.atleast_2d(q).shape[0], self.robot.nq)
        refs = [] if q_ref is None else [_samples(q_ref, "q_ref", len(qs), self.robot.nq)]
        self._scene.frame(self._scene.bounds([qs, *refs]))

    def clear_trail(self) -> None:
        """Forget the trail drawn so far."""
        self._check_open()
        self._trail.clear()
        if self._scene.trail:
            self._scene.line(np.zeros((0, 3)))

    def _show_ghost(self, shown: bool) -> None:
        if self._scene.ghost is not None and shown != self._ghost_shown:
            self._scene.visible("ghost", shown)
            self._ghost_shown = shown

    def display(self, q: Any, q_ref: Any = None) -> None:
        """Show the arm at q (nq,) and the ghost at q_ref (nq,) (None: hide the ghost); the
        tool position is appended to the trail (see :meth:`clear_trail`)."""
        self._check_open()
        q, nq = self.robot._q(q), self.robot.nq
        ref = None if q_ref is None else val.vector(q_ref, nq, "q_ref", f"the model has nq = {nq}")
        tool = self._scene.pose(q, ref)
        self._show_ghost(ref is not None)
        if self._scene.trail:
            self._trail = [*self._trail[1 - MAX_TRAIL_POINTS :], tool]
            if len(self._trail) >= 2:
                self._scene.line(self._trail)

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

        The browser plays a meshcat Animation of ``fps`` frames per second of wall-clock time
        [frames/s]; this call returns when it is over, after (t[-1] - t[0]) / speed seconds,
        with the arm left at the last sample. With ``frame`` the camera is first aimed at
        the whole motion. Returns the number of frames of the animation.
        """
        self._check_open()
        times, qs, refs = check_trajectory(self.robot, t, q, q_ref)
        speed, fps = _positive(speed, "speed"), _positive(fps, "fps", "frames/s")
        frames_t, fq, fref = resample(times, qs, fps / speed, refs)
        if frame:
            self._scene.frame(self._scene.bounds([fq] if fref is None else [fq, fref]))
        self._show_ghost(fref is not None)
        anim, tools = self._scene.animate(frames_t, fq, fref, fps, speed)
        self._trail = list(tools[-MAX_TRAIL_POINTS:])
        if self._scene.trail:
            self._scene.line(tools)
        end = time.monotonic() + (frames_t[-1] - frames_t[0]) / speed
        self.viewer.set_animation(anim, play=True, repetitions=1)
        time.sleep(max(0.0, end - time.monotonic()))
        self._scene.pose(fq[-1], None if fref is None else fref[-1])  # for pages opened later
        return len(frames_t)

    def close(self) -> None:
        """Disconnect and stop the meshcat server this viewer started; idempotent."""
        self._closed = True
        self._finalizer()

    def __enter__(self) -> ArmViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"ArmViewer(robot={self.robot.name!r}, {'closed' if self._closed else self.url})"


@val.known_keywords
def replay_log(
    log: Any,
    *,
    robot: RobotModel | str | Path | None = None,
    speed: float = 1.0,
    fps: float = 30.0,
    ghost: bool = True,
    trail: bool = True,
    open_browser: bool = False,
    wait: bool = False,
    hold: bool = True,
    zmq_url: str | None = None,
    say: Callable[[str], Any] = print,
) -> int:
    """Replay a simulation log live in meshcat (``smcvel-pin viz``); return the frames played.

    The viewer's URL is said first. ``open_browser`` opens it; with ``wait`` (or once a
    browser was opened) the replay waits for the page. With ``hold`` the viewer is kept
    after the replay until Ctrl-C (KeyboardInterrupt), then closed and its server stopped.
    ``log``, ``robot``: see :func:`log_trajectory`; ``speed``: replay speed factor (1: real
    time); ``fps``: frames per second [frames/s]; ``ghost``, ``trail``: draw the reference
    ghost, the tool trail; ``zmq_url``: a running meshcat server to use; ``say``: where
    messages go.
    """
    speed, fps = _positive(speed, "speed"), _positive(fps, "fps", "frames/s")
    model, t, q, q_ref = log_trajectory(log, robot)
    with ArmViewer(model, ghost=ghost, trail=trail, zmq_url=zmq_url) as viewer:
        say(f"meshcat viewer: {viewer.url}")
        if wait or (open_browser and viewer.open()):
            say("waiting for a browser to show the page...")
            viewer.wait_for_browser(None if wait else 30.0)
        say(f"replaying {model.name}: {(t[-1] - t[0]) / speed:.3g} s")
        played = viewer.replay(t, q, q_ref, speed=speed, fps=fps)
        if hold:
            say(f"replay done; the viewer stays at {viewer.url} until Ctrl-C")
            with contextlib.suppress(KeyboardInterrupt):
                while True:
                    time.sleep(3600.0)
    return played


__all__ = ["PATHS", "ArmViewer", "ServerTimeoutError", "replay_log"]
