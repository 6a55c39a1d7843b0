"""Paths of a frame in the base frame, as functions of time: a circle, a polyline, sampled poses.

Each gives, at times ``t`` ``(T,)`` [s], the frame's position ``p`` ``(T, 3)`` [m], velocity
``ṗ`` [m/s] and acceleration ``p̈`` [m/s²] (:meth:`at`), and, where the path states one, its
orientation ``R`` ``(T, 3, 3)`` with its angular velocity ``ω`` [rad/s] and acceleration ``ω̇``
[rad/s²] in the base frame's axes (:meth:`turn`; None where the path states none). They are the
analytic paths the inverse kinematics follows and the task-space error is judged against.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import make_interp_spline
from scipy.spatial.transform import Rotation, RotationSpline

from armrl.control.motion.spline import JointSpline
from armrl.control.motion.timing import rest_to_rest


def circle_axes(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The circle's in-plane axes ``(u, v)``, each ``(3,)``, for a unit ``normal`` ``(3,)``.

    ``u`` is the unit projection of the base x axis on the plane (of the y axis where x is
    normal to it), ``v = normal × u``.
    """
    for axis in np.eye(3)[:2]:
        u = axis - (axis @ normal) * normal
        if np.linalg.norm(u) > 1e-9:
            u = u / np.linalg.norm(u)
            return u, np.cross(normal, u)
    raise AssertionError("a unit normal is normal to at most one of x and y")


@dataclass(frozen=True)
class Circle:
    """``p(t) = center + radius (cos(2πt/period + phase) u + sin(2πt/period + phase) v)``.

    Attributes:
        center: ``(3,)`` [m].
        radius: [m], > 0.
        normal: ``(3,)``, unit.
        period: [s], > 0.
        phase: [rad].
    """

    center: np.ndarray
    radius: float
    normal: np.ndarray
    period: float
    phase: float = 0.0

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position [m], velocity [m/s], acceleration [m/s²] at ``t`` ``(T,)``, each ``(T, 3)``."""
        u, v = circle_axes(self.normal)
        w = 2.0 * np.pi / self.period  # [rad/s]
        arg = w * np.atleast_1d(np.asarray(t, float))[:, None] + self.phase
        c, s = np.cos(arg), np.sin(arg)
        p = self.center + self.radius * (c * u + s * v)
        dp = self.radius * w * (-s * u + c * v)
        return p, dp, -(w**2) * (p - self.center)

    def turn(self, t):
        """A circle states no orientation."""
        return None

    def knot_spacing(self) -> float:
        """Knot spacing [s] the inverse kinematics starts from: 1/100 of the period."""
        return self.period / 100.0

    def knot_times(self, end: float, spacing: float) -> np.ndarray:
        """Knots ``(K,)`` [s] every ``spacing`` [s] from 0 to at least ``end`` [s]."""
        count = max(int(np.ceil(max(end, self.period) / spacing - 1e-9)), 2)
        return np.arange(count + 1) * spacing


@dataclass(frozen=True)
class Polyline:
    """Straight lines through ``points``, at rest at each, timed along their length (Ruckig).

    The distance travelled ``s(t)`` [m] is a time-optimal jerk-limited rest-to-rest motion
    within ``speed``, ``acceleration`` and ``jerk`` from each point to the next
    (:func:`armrl.control.motion.timing.rest_to_rest` of the points' distances along the
    line); past the last point it stays there.

    Attributes:
        points: ``(P, 3)`` [m], ``P >= 2``, no two in a row equal.
        speed: [m/s]; acceleration: [m/s²]; jerk: [m/s³]; each > 0.
        period: the controller's period [s], the spacing of the timing's samples.
    """

    points: np.ndarray
    speed: float
    acceleration: float
    jerk: float
    period: float

    def __post_init__(self):
        lengths = np.linalg.norm(np.diff(self.points, axis=0), axis=1)  # (P-1,) [m]
        along = np.concatenate([[0.0], np.cumsum(lengths)])  # (P,) [m]
        times, s, ds, dds = rest_to_rest(
            along[:, None], self.speed, self.acceleration, self.jerk, 0.0, self.period
        )
        object.__setattr__(self, "along", along)
        object.__setattr__(self, "timing", JointSpline(times, s, ds, dds))

    @property
    def duration(self) -> float:
        """The time [s] from the first point to rest at the last."""
        return float(self.timing.times[-1])

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position [m], velocity [m/s], acceleration [m/s²] at ``t`` ``(T,)``, each ``(T, 3)``."""
        t = np.atleast_1d(np.asarray(t, float))
        s, ds, dds = (np.array(x) for x in zip(*(self.timing(tk) for tk in t), strict=True))
        s, ds, dds = s[:, 0], ds[:, :1], dds[:, :1]
        seg = np.clip(np.searchsorted(self.along, s, side="right") - 1, 0, len(self.along) - 2)
        direction = np.diff(self.points, axis=0)
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        d = direction[seg]  # (T, 3)
        p = self.points[seg] + (s - self.along[seg])[:, None] * d
        return p, ds * d, dds * d

    def turn(self, t):
        """A polyline states no orientation."""
        return None

    def knot_spacing(self) -> float:
        """Knot spacing [s] the inverse kinematics starts from: 50 ms."""
        return 0.05

    def knot_times(self, end: float, spacing: float) -> np.ndarray:
        """Knots ``(K,)`` [s]: every ``spacing`` [s] and every switching time of the timing.

        Between two switching times ``s(t)`` is a cubic (a constant jerk); a knot at each keeps
        the quintic pieces through the joints' knots smooth where the jerk jumps.
        """
        jerk = self.timing.coefficients[:, 3, 0]  # (K-1,) a piece's cubic coefficient
        jumps = np.abs(np.diff(jerk)) > 1e-4 * max(np.abs(jerk).max(), 1e-300)
        switching = self.timing.times[1:-1][jumps]
        grid = np.arange(0.0, self.duration, spacing)
        near = np.abs(grid[:, None] - switching[None, :]).min(axis=1, initial=np.inf)
        grid = grid[near > 0.01 * spacing]
        return np.unique(np.concatenate([grid, switching, [self.duration]]))


@dataclass(frozen=True)
class PoseSamples:
    """A path through sampled poses: a quintic spline through positions, at rest at both ends.

    Orientations, where given, are interpolated by :class:`scipy.spatial.transform.RotationSpline`
    (continuous angular velocity and acceleration).

    Attributes:
        times: ``(K,)`` [s], strictly increasing, ``times[0] >= 0``.
        positions: ``(K, 3)`` [m].
        quaternions: ``(K, 4)`` ``(qx, qy, qz, qw)`` (normalised here), or None.
    """

    times: np.ndarray
    positions: np.ndarray
    quaternions: np.ndarray | None = None

    def __post_init__(self):
        rest = [(1, np.zeros(3)), (2, np.zeros(3))]
        fit = make_interp_spline(self.times, self.positions, k=5, bc_type=(rest, rest))
        object.__setattr__(self, "fit", fit)
        rotations = None
        if self.quaternions is not None:
            rotations = RotationSpline(self.times, Rotation.from_quat(self.quaternions))
        object.__setattr__(self, "rotations", rotations)

    @property
    def duration(self) -> float:
        """The time [s] of the last pose."""
        return float(self.times[-1])

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position [m], velocity [m/s] and acceleration [m/s²] at ``t`` ``(T,)``, each ``(T, 3)``.

        Before the first pose and after the last, the pose at rest.
        """
        t = np.clip(np.atleast_1d(np.asarray(t, float)), self.times[0], self.times[-1])
        return self.fit(t), self.fit(t, 1), self.fit(t, 2)

    def turn(self, t: np.ndarray):
        """``(R (T, 3, 3), ω (T, 3) [rad/s], ω̇ (T, 3) [rad/s²])`` in base axes, or None."""
        if self.rotations is None:
            return None
        t = np.clip(np.atleast_1d(np.asarray(t, float)), self.times[0], self.times[-1])
        rot = self.rotations(t).as_matrix()
        body_w, body_dw = self.rotations(t, 1), self.rotations(t, 2)  # in the moving frame
        return rot, np.einsum("kij,kj->ki", rot, body_w), np.einsum("kij,kj->ki", rot, body_dw)

    def knot_spacing(self) -> float:
        """Knot spacing [s] the inverse kinematics starts from: the file's, at most 50 ms."""
        return float(min(np.diff(self.times).min(), 0.05))

    def knot_times(self, end: float, spacing: float) -> np.ndarray:
        """Knots ``(K,)`` [s]: every pose's time and every ``spacing`` [s] between."""
        grid = np.arange(self.times[0], self.times[-1], spacing)
        return np.unique(np.concatenate([self.times, grid]))
