"""A live Meshcat viewer: streams a simulation as it runs, or replays a saved run.

The Meshcat server (:mod:`armrl.viz.server`) runs in its own process group and listens on
127.0.0.1 only; :meth:`LiveViewer.close` ends the group.
"""

from __future__ import annotations

import contextlib
import io
import os
import signal
import subprocess
import sys
import time

import meshcat
import numpy as np

from armrl.core.errors import ArmrlError
from armrl.robot.model import Robot
from armrl.viz.playback import FPS, Frames, build_scene, resample, visual_model


class LiveViewer:
    """The robot and its reference ghost in a live viewer at :attr:`url`."""

    def __init__(self, robot: Robot, fps: float = FPS):
        geometry = visual_model(robot)
        self._server, zmq_url = _start_server()
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL itself
                self.vis = meshcat.Visualizer(zmq_url=zmq_url)
            self.url = self.vis.url()
            n = robot.nv
            empty = Frames(np.zeros(0), np.zeros((0, n)), np.zeros((0, n)))
            self._actual, self._ghost = build_scene(self.vis, robot, geometry, empty)
        except BaseException:
            self.close()
            raise
        self._period = 1.0 / fps  # [s] of simulated time between frames shown
        self._last = -np.inf

    def show(self, t: float, q: np.ndarray, q_ref: np.ndarray) -> None:
        """Display the state at simulated time ``t`` [s] (skipped within one frame period)."""
        if t - self._last < self._period:
            return
        self._last = t
        self._actual.display(q)
        self._ghost.display(q_ref)

    def replay(self, t: np.ndarray, q: np.ndarray, q_ref: np.ndarray, speed: float = 1.0) -> None:
        """Play logged series ``(T,)``, ``(T, n)`` in real time divided by ``speed``."""
        frames = resample(t, q, q_ref, 1.0 / self._period)
        start = time.perf_counter()
        for k in range(frames.t.size):
            wait = (frames.t[k] - frames.t[0]) / speed - (time.perf_counter() - start)
            if wait > 0:
                time.sleep(wait)
            self._actual.display(frames.q[k])
            self._ghost.display(frames.q_ref[k])

    def close(self) -> None:
        """Stop the Meshcat server: its process group gets SIGTERM, then SIGKILL after 5 s."""
        proc = self._server
        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


def _start_server() -> tuple[subprocess.Popen, str]:
    """Start :mod:`armrl.viz.server` in a new process group; return it and its ZeroMQ URL."""
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "armrl.viz.server"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        start_new_session=True,
    )
    lines = {}
    for line in proc.stdout:
        key, _, value = line.strip().partition("=")
        lines[key] = value
        if "web_url" in lines:
            proc.stdout.close()
            return proc, lines["zmq_url"]
    proc.wait()
    raise ArmrlError(f"the live viewer's Meshcat server exited with code {proc.returncode}")
