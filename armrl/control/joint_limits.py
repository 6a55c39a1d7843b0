"""Joint-limit safety: a reference kept inside the URDF's limits, and a brake near them.

Each bounded joint has a guard band of ``margin`` of its range inside each limit.

- :func:`keep_inside` samples the nominal reference over the run; where it would enter a joint's
  band, the reference is held at the band's edge (:class:`WithinLimits`: its position stops
  there, its velocity and acceleration are zero while it does).
- :class:`LimitBrake` acts in the controller's compiled step (which takes its rows), before the
  torque is clipped to the effort limits: a joint inside its band and moving towards the limit
  gets a damping torque ``-k_j q̇_j`` that grows from 0 at the band's edge to the full ``k_j`` at
  the limit, ``k_j`` the loop's proportional gain on that joint (``c M_jj`` scheduled,
  ``(Ks + I)_jj`` constant).

Both are reported in the summary (``joint_limits``), with how far the plant's true state went
past a limit.
"""

from __future__ import annotations

import numba
import numpy as np

from armrl.control.reference import Blend, reference_into


def bands(lower: np.ndarray, upper: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` ``(n,)``: the edges of the guard bands (``∓inf`` for unbounded joints)."""
    bounded = np.isfinite(lower) & np.isfinite(upper) & (upper > lower)
    width = np.where(bounded, upper - lower, 0.0)
    low = np.where(bounded, lower + margin * width, -np.inf)
    high = np.where(bounded, upper - margin * width, np.inf)
    return low, high


class WithinLimits:
    """``nominal`` held inside ``[low, high]`` per joint.

    Where the nominal position leaves the interval it stops at the bound, with zero velocity
    and acceleration. The exosystem is the nominal one: ``exosystem`` is None where the nominal
    has none (a spline's, a user's trajectory without one), so that the learning reads
    ``q̈_ref`` along the motion instead.
    """

    def __init__(self, nominal, low: np.ndarray, high: np.ndarray):
        self.nominal = nominal
        self.low, self.high = np.asarray(low, float), np.asarray(high, float)
        self.kind = getattr(nominal, "kind", "custom")
        self.exosystem = getattr(nominal, "exosystem", nominal.accel)  # (q_ref, q̇_ref) -> q̈_ref

    def centre(self) -> np.ndarray:
        """The nominal centre, inside the interval ``(n,)``."""
        return np.clip(self.nominal.centre(), self.low, self.high)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q_ref, q̇_ref, q̈_ref)`` at ``t`` [s]."""
        out = np.zeros((3, self.low.size))
        self.into(t, out)
        return out[0], out[1], out[2]

    def into(self, t: float, out: np.ndarray) -> None:
        """Write ``(q_ref, q̇_ref, q̈_ref)`` at ``t`` [s] into ``out`` ``(3, n)``."""
        reference_into(self.nominal, t, out)
        outside = (out[0] < self.low) | (out[0] > self.high)
        if outside.any():
            out[0] = np.clip(out[0], self.low, self.high)
            out[1, outside] = 0.0
            out[2, outside] = 0.0

    def accel(self, q_ref: np.ndarray, dq_ref: np.ndarray) -> np.ndarray:
        """The nominal exosystem's acceleration."""
        return self.nominal.accel(q_ref, dq_ref)


def keep_inside(reference, lower, upper, margin: float, horizon: float, count: int = 4001):
    """``(reference, joints)``: the reference held inside the bands, and the joints it left.

    The nominal reference (inside a :class:`~armrl.control.reference.Blend`, the blend's nominal
    one) is sampled at ``count`` times over ``[0, horizon]`` [s]; it is wrapped in
    :class:`WithinLimits` only where it enters a band. ``joints`` are indices.
    """
    low, high = bands(np.asarray(lower, float), np.asarray(upper, float), margin)
    nominal = reference.nominal if isinstance(reference, Blend) else reference
    out = np.zeros((3, low.size))
    q_min, q_max = np.full(low.size, np.inf), np.full(low.size, -np.inf)
    for t in np.linspace(0.0, max(horizon, 0.0), count):
        reference_into(nominal, float(t), out)
        np.minimum(q_min, out[0], out=q_min)
        np.maximum(q_max, out[0], out=q_max)
    joints = np.nonzero((q_min < low) | (q_max > high))[0]
    if joints.size == 0:
        return reference, []
    limited = WithinLimits(nominal, low, high)
    if isinstance(reference, Blend):
        return Blend(limited, reference.duration), joints.tolist()
    return limited, joints.tolist()


class LimitBrake:
    """The damping a joint near its limit gets (see the module); counts the steps per joint.

    Args:
        lower, upper: the URDF's limits ``(n,)`` (``inf`` where none).
        margin: the guard band, a fraction of each range.
        gain: ``(Ks + I)`` diagonal ``(n,)`` for constant gains; with ``schedule`` ``c`` [1/s]
            the gain is ``c M_jj`` at the measured configuration.
        reference_held: names of the joints whose reference :func:`keep_inside` held.
    """

    def __init__(self, lower, upper, margin: float, gain: np.ndarray, schedule: float | None,
                 reference_held: list[str] | None = None):  # fmt: skip
        lower, upper = np.asarray(lower, float), np.asarray(upper, float)
        low, high = bands(lower, upper, margin)
        n = low.size
        self.margin = margin
        self.reference_held = list(reference_held or [])
        self.rows = np.zeros((5, n))  # low edge, high edge, band width, constant gain, count
        self.rows[0], self.rows[1] = low, high
        bounded = np.isfinite(low)
        self.rows[2] = np.where(bounded, margin * np.where(bounded, upper - lower, 0.0), 1.0)
        self.rows[3] = gain
        self.schedule = 0.0 if schedule is None else float(schedule)
        self._counts = self.rows[4]  # :meth:`apply`'s, until a controller's step counts

    def attach(self, counts: np.ndarray) -> None:
        """Read the steps braked per joint from ``counts`` ``(n,)``: the controller's step's.

        The controller copies :attr:`rows` into its step, which brakes and counts there; the
        brake only reads the count back.
        """
        self._counts = counts

    @property
    def slowed_steps(self) -> list[int]:
        """Steps in which each joint was braked ``(n,)``."""
        return [int(v) for v in self._counts]

    def apply(self, q: np.ndarray, dq: np.ndarray, M: np.ndarray, tau: np.ndarray) -> None:
        """Add the brake to ``tau`` in place: the brake alone, counted in its own rows."""
        brake(q, dq, M, tau, self.rows, self.schedule)


@numba.njit(cache=True)
def brake(q, dq, M, tau, rows, schedule):
    """``tau_j -= depth_j k_j q̇_j`` for joints in a band moving towards the limit."""
    for j in range(q.size):
        if q[j] < rows[0, j] and dq[j] < 0.0:
            depth = min((rows[0, j] - q[j]) / rows[2, j], 1.0)
        elif q[j] > rows[1, j] and dq[j] > 0.0:
            depth = min((q[j] - rows[1, j]) / rows[2, j], 1.0)
        else:
            continue
        k = schedule * M[j, j] if schedule > 0.0 else rows[3, j]
        tau[j] -= depth * k * dq[j]
        rows[4, j] += 1.0
