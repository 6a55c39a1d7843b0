"""A live Meshcat viewer: streams a simulation as it runs, or replays a saved run.

The Meshcat server is started as a subprocess and binds to 127.0.0.1 only.
"""

from __future__ import annotations

import contextlib
import io
import time

import meshcat
import numpy as np

from armrl.robot import Robot
from armrl.viz.playback import FPS, Frames, build_scene, resample, visual_model


class LiveViewer:
    """The robot and its reference ghost in a live viewer at :attr:`url`."""

    def __init__(self, robot: Robot, fps: float = FPS):
        geometry = visual_model(robot)
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL itself
            self.vis = meshcat.Visualizer()
        self.url = self.vis.url()
        n = robot.nv
        empty = Frames(np.zeros(0), np.zeros((0, n)), np.zeros((0, n)))
        self._actual, self._ghost = build_scene(self.vis, robot, geometry, empty)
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
        """Stop the Meshcat server (``Visualizer.close`` does not, in meshcat 0.3.2)."""
        proc = getattr(self.vis.window, "server_proc", None)
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
