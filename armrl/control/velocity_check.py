"""Whether a reference stays within each joint's velocity limit, checked before a run.

The reference is sampled by its own time scale, not by a count over the run: a sinusoid over one
period of its slowest joint at :data:`SAMPLES_PER_SCALE` samples per period of its fastest, a
blend over its duration at as many, a step once (it does not move), a kind that states its own
time scale (``sample_times``: a spline's knots and controller samples over its motion) by it, and a
reference whose time scale is not known (a user's trajectory) at every controller sample, which is
all the controller will see of it. A joint whose ``|q̇_ref|`` exceeds its limit is named with the
time and both figures, in its unit; :mod:`armrl.control.reference_check` refuses or warns.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armrl.control.joint_limits import WithinLimits
from armrl.control.reference import Blend, Sinusoid, Step, reference_into

#: Samples per time scale of a reference: a period of its fastest sinusoid, a blend's duration.
#: At 64 a sinusoid's sampled peak velocity is within 0.12 % of its true one (cos(π/64)).
SAMPLES_PER_SCALE = 64

#: How far past its limit [fraction of the limit] a reference counts as within it: rounding (a
#: trajectory generator's cruise at the limit reads 1e-12 above it), not motion.
ROUNDING = 1e-9

#: What a reference beyond a joint's limit gets (``[controller] velocity_limits``, and
#: :mod:`armrl.control.reference_check`'s ``position_limits`` and ``effort_limits``).
ACTIONS = ("refuse", "warn")


def sample_times(reference, horizon: float, period: float, start: float = 0.0) -> np.ndarray:
    """Times [s] in ``[start, horizon]`` at which ``reference`` shows its fastest motion, sorted.

    Args:
        reference: a reference (:mod:`armrl.control.reference`), a :class:`Blend` anchored
            (its blend sampled from its start) or not, or any callable of time.
        horizon: the run's length [s].
        period: the controller's period [s]: the spacing for a reference of unknown time scale.
        start: the first time [s].
    """
    horizon = max(float(horizon), start)
    if isinstance(reference, Blend):
        if not reference.anchored:
            return sample_times(reference.nominal, horizon, period, start)
        t0, duration = reference.t0, reference.duration
        step = duration / SAMPLES_PER_SCALE
        window = np.arange(t0, t0 + duration + 0.5 * step, step)
        after = sample_times(reference.nominal, horizon, period, max(start, t0 + duration))
        times = np.concatenate([window[(window >= start) & (window <= horizon)], after])
        return np.unique(times)
    if isinstance(reference, WithinLimits):  # held inside: the nominal's motion, or none
        return sample_times(reference.nominal, horizon, period, start)
    if isinstance(reference, Step):
        return np.array([start])
    if isinstance(reference, Sinusoid):
        omega = np.abs(np.asarray(reference.frequency, float))
        moving = omega[(omega > 0) & (np.asarray(reference.amplitude) != 0)]
        if moving.size == 0:
            return np.array([start])
        step = 2.0 * np.pi / moving.max() / SAMPLES_PER_SCALE
        end = min(horizon, start + 2.0 * np.pi / moving.min())  # each joint repeats in its period
        return np.arange(start, end + 0.5 * step, step)
    own = getattr(reference, "sample_times", None)
    if own is not None:  # a kind that knows its time scale (a spline: its knots, over its motion)
        times = np.asarray(own(horizon, period), float)
        return np.unique(np.concatenate([[start], times[(times >= start) & (times <= horizon)]]))
    return np.arange(start, horizon + 0.5 * period, period)


@dataclass(frozen=True)
class ReferenceSpeed:
    """The fastest the reference moves each joint, and where that passes the joint's limit.

    Attributes:
        peak: max ``|q̇_ref|`` per joint over the sampled times ``(n,)`` [rad/s or m/s].
        peak_time: when each joint's peak is reached ``(n,)`` [s].
        limit: each joint's velocity limit ``(n,)`` [rad/s or m/s] (``inf``: none stated).
        over: the indices of the joints whose peak exceeds their limit.
        text: the joints over their limit with both figures and the time, one line ("" where
            none is).
    """

    peak: np.ndarray
    peak_time: np.ndarray
    limit: np.ndarray
    over: tuple[int, ...]
    text: str


def reference_speed(robot, reference, horizon: float, period: float) -> ReferenceSpeed:
    """Sample ``reference`` (:func:`sample_times`) against ``robot.velocity_limit``.

    Args:
        robot: the robot (:class:`armrl.robot.model.Robot`) whose limits count.
        reference: the reference the run follows; a :class:`Blend` anchored where the run
            starts.
        horizon: the run's length [s].
        period: the controller's period [s].
    """
    out = np.zeros((3, robot.nv))
    times = sample_times(reference, horizon, period)
    times = times[times <= horizon]
    dq = np.empty((times.size, robot.nv))
    for i, t in enumerate(times):
        reference_into(reference, float(t), out)
        dq[i] = out[1]
    return speed_along(robot, times, dq)


def speed_along(robot, times: np.ndarray, dq: np.ndarray) -> ReferenceSpeed:
    """The :class:`ReferenceSpeed` of ``q̇_ref`` ``dq`` ``(K, n)`` read at ``times`` ``(K,)`` [s]."""
    n = robot.nv
    peak, at = np.zeros(n), np.zeros(n)
    for t, row in zip(times, dq, strict=True):
        speed = np.abs(row)
        faster = ~(speed <= peak)  # a NaN counts: it is no velocity a joint can follow
        peak[faster], at[faster] = speed[faster], t
    limit = robot.velocity_limit
    over = tuple(int(j) for j in np.nonzero(~(peak <= limit * (1.0 + ROUNDING)))[0])
    parts = []
    for j in over:
        unit = robot.units[j].velocity
        parts.append(
            f"joint '{robot.joint_names[j]}' needs {peak[j]:.4g} {unit} at t = {at[j]:.3g} s, "
            f"above its velocity limit {limit[j]:.4g} {unit}"
        )
    return ReferenceSpeed(peak, at, limit, over, "; ".join(parts))
