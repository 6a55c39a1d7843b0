"""A joint motion given at knots: quintic Hermite pieces through ``(q, q̇, q̈)`` at each knot.

Every sampled kind of reference (waypoints, a recorded file, a Cartesian path through inverse
kinematics) ends as one: its knots carry position, velocity and acceleration, and between two
knots the reference is the quintic that matches both, so ``q``, ``q̇`` and ``q̈`` are continuous.
A quintic or cubic spline sampled at its own knots is reproduced exactly (each of its pieces is
such a quintic), and so is a jerk-limited (piecewise cubic) motion between its switching times.
The pieces' coefficients are computed once; the controller's step reads the reference through a
compiled evaluator (:func:`spline_into`), so a sampled reference costs the step about what a
sinusoid does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

#: What a spline does past its last knot: hold the last point at rest, or start again.
AFTER_END = ("hold", "loop")


def hermite_coefficients(
    t: np.ndarray, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray
) -> np.ndarray:
    """The power-basis coefficients ``(K-1, 6, n)`` of each piece, in ``τ = t - t_k`` [s].

    Args:
        t: knot times ``(K,)`` [s], strictly increasing.
        q: position at the knots ``(K, n)``.
        dq: velocity at the knots ``(K, n)``.
        ddq: acceleration at the knots ``(K, n)``.
    """
    h = np.diff(t)[:, None]  # (K-1, 1) [s]
    p0, p1, v0, v1, a0, a1 = q[:-1], q[1:], dq[:-1], dq[1:], ddq[:-1], ddq[1:]
    dp = p1 - p0
    c = np.empty((len(h), 6, q.shape[1]))
    c[:, 0], c[:, 1], c[:, 2] = p0, v0, 0.5 * a0
    c[:, 3] = (20 * dp - (8 * v1 + 12 * v0) * h - (3 * a0 - a1) * h**2) / (2 * h**3)
    c[:, 4] = (-30 * dp + (14 * v1 + 16 * v0) * h + (3 * a0 - 2 * a1) * h**2) / (2 * h**4)
    c[:, 5] = (12 * dp - 6 * (v1 + v0) * h - (a0 - a1) * h**2) / (2 * h**5)
    return c


@dataclass(frozen=True, eq=False)
class JointSpline:
    """``q_ref(t)`` through knots, with ``q̇_ref`` and ``q̈_ref`` continuous; ``n`` joints.

    Before the first knot it is the first point; past the last it holds the last point at rest
    (``after = "hold"``) or starts again from the first knot (``"loop"``: the caller makes the
    last knot equal to the first). It has no exosystem: the learning reads ``q̈_ref`` along the
    motion at the times it samples.

    Attributes:
        times: knot times ``(K,)`` [s], strictly increasing, ``K >= 2``.
        q, dq, ddq: the motion at the knots ``(K, n)`` [rad, rad/s, rad/s²] (or m for a
            prismatic joint).
        after: ``"hold"`` or ``"loop"``.
    """

    times: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    after: str = "hold"

    kind = "spline"
    exosystem = None

    def __post_init__(self):
        arrays = [np.ascontiguousarray(a, float) for a in (self.times, self.q, self.dq, self.ddq)]
        for name, value in zip(("times", "q", "dq", "ddq"), arrays, strict=True):
            object.__setattr__(self, name, value)
        if self.times.ndim != 1 or self.times.size < 2 or np.any(np.diff(self.times) <= 0):
            raise ValueError("a spline needs two or more knot times, strictly increasing")
        shape = (self.times.size, self.q.shape[-1] if self.q.ndim == 2 else -1)
        if any(a.shape != shape for a in (self.q, self.dq, self.ddq)):
            raise ValueError(f"q, dq and ddq must each be {shape} (one row per knot)")
        if self.after not in AFTER_END:
            raise ValueError(f"after must be one of {AFTER_END}, got {self.after!r}")
        coeffs = hermite_coefficients(self.times, self.q, self.dq, self.ddq)
        object.__setattr__(self, "coefficients", np.ascontiguousarray(coeffs))

    @classmethod
    def read(cls, rd, where: str, table: dict, robot) -> dict:
        """A spline is built from Python (its arrays), not read from a scenario table."""
        rd.fail(where, "a spline reference is built from arrays in Python, not a scenario table")

    @property
    def duration(self) -> float:
        """The time [s] from the first knot to the last."""
        return float(self.times[-1] - self.times[0])

    def centre(self) -> np.ndarray:
        """The middle of the range each joint moves over, ``(n,)``."""
        return 0.5 * (self.q.min(axis=0) + self.q.max(axis=0))

    def sample_times(self, horizon: float, period: float) -> np.ndarray:
        """Every controller ``period`` [s] and every knot, over the motion.

        Over the run's ``horizon`` [s] where it is shorter; a loop repeats and a hold does not
        move, so the motion's own span shows every value.
        """
        end = min(max(horizon, 0.0), self.times[-1])
        grid = np.arange(0.0, end + 0.5 * period, period)
        knots = self.times[(self.times >= 0.0) & (self.times <= end)]
        return np.unique(np.concatenate([grid, knots, [end]]))

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return ``(q_ref, q̇_ref, q̈_ref)`` at time ``t`` [s], each ``(n,)``."""
        out = np.empty((3, self.q.shape[1]))
        self.into(t, out)
        return out[0], out[1], out[2]

    def into(self, t: float, out: np.ndarray) -> None:
        """Write ``(q_ref, q̇_ref, q̈_ref)`` at ``t`` [s] into the rows of ``out`` ``(3, n)``."""
        spline_into(float(t), self.times, self.coefficients, self.q[-1], self.after == "loop", out)

    def accel(self, q_ref: np.ndarray, dq_ref: np.ndarray) -> np.ndarray:
        """A spline has no exosystem (``q̈_ref`` is read along the motion instead)."""
        raise ValueError(f"a {self.kind} reference has no exosystem")


@numba.njit(cache=True)
def spline_into(t, times, coefficients, last, loop, out):
    """:meth:`JointSpline.into`, compiled: locate the piece, then Horner on its quintic."""
    t0, t_end = times[0], times[-1]
    if loop and t > t_end:
        t = t0 + (t - t0) % (t_end - t0)
    if t >= t_end and not loop:
        for j in range(last.size):
            out[0, j] = last[j]
            out[1, j] = 0.0
            out[2, j] = 0.0
        return
    t = max(t, t0)
    k = min(max(np.searchsorted(times, t, side="right") - 1, 0), times.size - 2)
    tau = t - times[k]
    c = coefficients[k]
    for j in range(c.shape[1]):
        c0, c1, c2, c3, c4, c5 = c[0, j], c[1, j], c[2, j], c[3, j], c[4, j], c[5, j]
        out[0, j] = c0 + tau * (c1 + tau * (c2 + tau * (c3 + tau * (c4 + tau * c5))))
        out[1, j] = c1 + tau * (2.0 * c2 + tau * (3.0 * c3 + tau * (4.0 * c4 + tau * 5.0 * c5)))
        out[2, j] = 2.0 * c2 + tau * (6.0 * c3 + tau * (12.0 * c4 + tau * 20.0 * c5))
