"""Time-optimal, jerk-limited motion from point to point, at rest at each (Ruckig).

:func:`rest_to_rest` times a list of points the way a robot's trajectory generator would: each
move starts and ends at rest, takes the least time the velocity, acceleration and jerk limits
allow, and its joints start and arrive together, moving on the straight line between the points
in joint space where Ruckig's phase synchronisation can keep them on it (else time-synchronised).
It returns samples that :class:`~armrl.control.motion.spline.JointSpline` turns into a reference
reproducing the motion: a jerk-limited move is a cubic in time between its switching times, and
the samples include every switching time of every coordinate, so the quintic Hermite piece
between two samples is that cubic and the reference stays within the limits between samples.
"""

from __future__ import annotations

import numpy as np
from ruckig import InputParameter, Result, Ruckig, RuckigError, Synchronization, Trajectory

#: Samples closer than this share of the period to a switching time are dropped [1]: two knots a
#: hair apart make a quintic piece whose coefficients amplify rounding (``~ε / h²`` in ``q̈``).
MIN_GAP = 0.01
#: The share of each limit the moves are planned to [1]: rounding in the samples and in the
#: quintic pieces through them (~1e-12 of the limit) then never takes the motion over a limit.
MARGIN = 1.0 - 1e-9


def rest_to_rest(
    points: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    jerk: np.ndarray,
    hold: float,
    period: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A motion from ``points[0]`` through each following point, at rest at each.

    The motion starts at ``points[0]`` at rest at ``t = 0`` and leaves it at once; it reaches each
    following point at rest and stays there ``hold`` [s] (the last one too), then moves on. Each
    move is Ruckig's time-optimal jerk-limited profile from rest to rest, its coordinates
    synchronised to start and arrive together (phase synchronisation: on the straight line
    between the points where it can be). A point equal to the one before adds only its hold.

    Args:
        points: ``(K, m)``, ``K >= 1`` points of ``m`` coordinates [rad, m, or any unit ``u``].
        velocity: ``(m,)`` the most ``|q̇|`` of each coordinate [u/s], > 0 and finite.
        acceleration: ``(m,)`` the most ``|q̈|`` [u/s²], > 0 and finite.
        jerk: ``(m,)`` the most ``|d³q/dt³|`` [u/s³], > 0 and finite.
        hold: time at rest at each point reached [s], ``>= 0``.
        period: the spacing of the samples [s] (the controller's period), > 0.

    Returns:
        ``(times, q, dq, ddq)``: ``times`` ``(N,)`` [s] strictly increasing from 0, ``N >= 2``:
        every multiple of ``period`` up to the end, every switching time of every coordinate's
        profile, each arrival and departure (samples within :data:`MIN_GAP` periods of a
        switching time are left out); ``q``, ``dq``, ``ddq`` ``(N, m)`` [u, u/s, u/s²], the motion
        there. At each arrival and through each hold, ``q`` is the point exactly and ``dq``,
        ``ddq`` are exactly 0. Where nothing moves and ``hold`` is 0 the motion is one period at
        rest at the point.

    Raises:
        ValueError: inputs of the wrong shape, not finite, or limits not > 0, or a move Ruckig
            cannot time (its message says which move).
    """
    points, limits = _checked(points, (velocity, acceleration, jerk), hold, period)
    k = len(points)
    pieces = [_rest(points[0], np.zeros(1))]  # (times, q, dq, ddq) of each part, in order
    t0 = 0.0  # [s] when the next move starts
    for i in range(1, k):
        if np.any(points[i] != points[i - 1]):
            planned = [MARGIN * lim for lim in limits]
            trajectory = _move(points[i - 1], points[i], *planned, where=i)
            times, q, dq, ddq = _sample(trajectory, period, t0)
            q[-1], dq[-1], ddq[-1] = points[i], 0.0, 0.0  # at rest on the point, exactly
            pieces.append((times, q, dq, ddq))
            t0 = float(times[-1])
        if hold > 0:
            pieces.append(_rest(points[i], t0 + _after(t0, hold, period)))
            t0 += hold
    if t0 == 0.0:  # nothing moves and nothing holds: a period at rest
        pieces.append(_rest(points[0], np.array([period])))
    times, q, dq, ddq = (np.concatenate(parts) for parts in zip(*pieces, strict=True))
    keep = np.concatenate([[True], np.diff(times) > 0])  # a part's first time is the last's end
    return times[keep], q[keep], dq[keep], ddq[keep]


def _checked(points, limits, hold: float, period: float) -> tuple[np.ndarray, list]:
    """``points`` ``(K, m)`` and the three ``limits`` ``(m,)`` each, checked (see rest_to_rest)."""
    points = np.atleast_2d(np.asarray(points, float))
    limits = [np.broadcast_to(np.asarray(x, float), (points.shape[1],)) for x in limits]
    if len(points) < 1 or not np.all(np.isfinite(points)):
        raise ValueError("points must be one or more rows of finite numbers")
    for name, lim in zip(("velocity", "acceleration", "jerk"), limits, strict=True):
        if not np.all(np.isfinite(lim) & (lim > 0)):
            raise ValueError(f"every {name} limit must be finite and > 0, got {lim.tolist()}")
    if not (np.isfinite(hold) and hold >= 0 and np.isfinite(period) and period > 0):
        raise ValueError(f"hold must be >= 0 and period > 0 [s], got {hold!r} and {period!r}")
    return points, limits


def _rest(point: np.ndarray, times: np.ndarray) -> tuple:
    """At rest on ``point`` ``(m,)`` at ``times`` ``(N,)`` [s]."""
    n = times.size
    return times, np.tile(point, (n, 1)), np.zeros((n, point.size)), np.zeros((n, point.size))


def _after(t0: float, span: float, period: float) -> np.ndarray:
    """Offsets ``(N,)`` [s] from ``t0`` [s] of the period's multiples in ``(t0, t0 + span]``.

    And ``span`` itself, the end; none within :data:`MIN_GAP` periods of either end.
    """
    first = np.floor(t0 / period) + 1
    grid = np.arange(first, np.floor((t0 + span) / period) + 1) * period - t0
    grid = grid[(grid > MIN_GAP * period) & (grid < span - MIN_GAP * period)]
    return np.concatenate([grid, [span]])


def _move(start, target, velocity, acceleration, jerk, where: int) -> Trajectory:
    """Ruckig's rest-to-rest trajectory from ``start`` to ``target`` ``(m,)``, phase-synced."""
    m = start.size
    inp = InputParameter(m)
    inp.current_position, inp.target_position = start.tolist(), target.tolist()
    inp.current_velocity = inp.current_acceleration = [0.0] * m
    inp.target_velocity = inp.target_acceleration = [0.0] * m
    inp.max_velocity, inp.max_acceleration = velocity.tolist(), acceleration.tolist()
    inp.max_jerk = jerk.tolist()
    inp.synchronization = Synchronization.Phase  # the straight line where it can be
    trajectory = Trajectory(m)
    try:
        result = Ruckig(m).calculate(inp, trajectory)
    except RuckigError as exc:
        raise ValueError(f"the move to point {where} cannot be timed: {exc}") from None
    if result not in (Result.Working, Result.Finished):
        raise ValueError(f"the move to point {where} cannot be timed (Ruckig: {result.name})")
    return trajectory


def switching_times(trajectory: Trajectory) -> np.ndarray:
    """Every coordinate's phase switching times in ``trajectory`` ``(S,)`` [s], from its start.

    Between two of them each coordinate's jerk is constant: its position is a cubic in time.
    """
    out = [0.0, trajectory.duration]
    for profile in trajectory.profiles[0]:  # one section: a move with no intermediate points
        brake = float(profile.brake.duration)
        out += np.cumsum(profile.brake.t).tolist() if brake > 0 else []
        out += (brake + np.cumsum(profile.t)).tolist()
    out = np.unique(np.clip(out, 0.0, trajectory.duration))
    return out


def _sample(trajectory: Trajectory, period: float, t0: float) -> tuple:
    """``trajectory`` at its switching times and the period's multiples, ``t0`` [s] its start.

    Returns ``(times (N,) [s] from t0 + 0 to t0 + duration, q, dq, ddq (N, m))``.
    """
    switching = switching_times(trajectory)
    keep = np.concatenate([[True], np.diff(switching) > MIN_GAP * period])  # merge near-equal
    switching = switching[keep]
    switching[-1] = trajectory.duration
    grid = _after(t0, trajectory.duration, period)[:-1]
    near = np.abs(grid[:, None] - switching[None, :]).min(axis=1) <= MIN_GAP * period
    local = np.union1d(switching, grid[~near])  # [s] from the move's start
    states = [trajectory.at_time(float(t)) for t in local]
    q, dq, ddq = (np.array([s[i] for s in states]) for i in range(3))
    return t0 + local, q, dq, ddq
