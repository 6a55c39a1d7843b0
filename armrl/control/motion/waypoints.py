"""Waypoints in joint coordinates, moved between time-optimally and jerk-limited (Ruckig).

``[reference] kind = "waypoints"``: from the run's start through each point, at rest at the start
and at each point for ``hold`` [s] (a point equal to the one before is one point), then staying at
the last point, or (``repeat``) back to the start and through the points again: a number of
passes more, or for ever, the motion then a loop that holds the start at the end of each pass
rather than before the first move. The moves are timed by
:func:`~armrl.control.motion.timing.rest_to_rest` within ``velocity_fraction`` of the URDF's
velocity limits and the acceleration and jerk limits stated, or derived from the arm
(:func:`derived_limits`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import numpy as np
from pydantic import Field

from armrl.control.motion.spline import JointSpline
from armrl.control.motion.timing import rest_to_rest
from armrl.control.reference import REFERENCES, MotionContext
from armrl.core.schema import Number, Section, checked, key, parse, per_joint
from armrl.robot.model import Robot, joint_ranges

#: The JSON forms of ``points`` (lists of numbers, one per joint) and ``points_fraction`` (a
#: point may be one number); :func:`read_points` checks them against the robot.
POINTS = {"type": "array", "items": {"type": "array", "items": {"type": "number"}}}
_SHARE = {"type": "number", "minimum": 0, "maximum": 1}
POINT_FRACTIONS = {
    "type": "array",
    "items": {"anyOf": [_SHARE, {"type": "array", "items": _SHARE}]},
}
#: The velocity limit taken for a joint whose URDF states none: π rad/s for a revolute joint (the
#: UR and xArm arms' own), 0.5 m/s for a prismatic one.
UNSTATED_VELOCITY = {"revolute": np.pi, "prismatic": 0.5}  # [rad/s], [m/s]
#: The share of a joint's effort left over its gravity load that the derived acceleration limits
#: may take to accelerate the arm (the rest is the controller's: model error, disturbances).
EFFORT_SHARE = 0.4
ACCEL_TIME = 0.1  # [s] the least time in which a joint reaches its velocity at the derived limit
JERK_TIME = 0.1  # [s] the time in which the acceleration builds up at the derived jerk limit
PATH_SAMPLES = 16  # configurations per move, start and end included, where M and G are read


@REFERENCES.register
@dataclass(frozen=True, eq=False)
class Waypoints(JointSpline):
    """A joint motion through points, at rest at each (a :class:`JointSpline`).

    Attributes (besides the knots'):
        points: the points ``(K, n)`` as stated (the start not included) [rad or m].
        velocity, acceleration, jerk: the limits the moves were timed within, ``(n,)``
            [rad/s, rad/s², rad/s³] (m for a prismatic joint).
    """

    points: np.ndarray | None = None
    velocity: np.ndarray | None = None
    acceleration: np.ndarray | None = None
    jerk: np.ndarray | None = None

    kind = "waypoints"
    slower = "slow the motion (a lower velocity_fraction, acceleration or jerk)"
    reads_context = True
    starts_on_reference = True

    class Params(Section):
        """The keys of ``[reference] kind = "waypoints"``."""

        points: checked(POINTS) = key(
            None,
            doc="the points in joint coordinates (m for a prismatic joint), each inside the "
            "joint limits; the motion goes from the run's start (`[initial] q` where it is "
            "fixed, else the first point, where the run then starts) through each, at rest at "
            "each; required, or `points_fraction`",
            unit="rad",
        )
        points_fraction: checked(POINT_FRACTIONS) = key(
            None,
            doc="the points as shares of each joint's range (`lower + f (upper − lower)`; "
            "unbounded joints: [−π, π]); a point given as one number is that share of every "
            "joint's range",
            excludes=("points",),
        )
        hold: Number = key(
            0.5,
            doc="time at rest at the start, before the first move (a loop: at the end of each "
            "pass), and at each point",
            unit="s",
            ge=0,
        )
        repeat: bool | Annotated[int, Field(ge=0)] = key(
            False,
            doc="`true`: back to the run's start and through the points again, for ever; a "
            "number: that many passes more, each from the start; `false`: stay at the last point",
        )
        velocity_fraction: Number = key(
            0.5,
            doc="share of each joint's URDF velocity limit the moves keep within (π rad/s, or "
            "0.5 m/s, where the URDF states none)",
            gt=0,
            le=1,
        )
        acceleration: per_joint(gt=0) | None = key(
            None,
            doc="acceleration limit per joint; by default each joint reaches its velocity in one "
            "time `T ≥ 0.1 s`, the least at which `Σ_k max|M_jk| a_k ≤ 0.4 (effort_j − "
            "max|τ_j|)` along the moves for every joint, `τ` the gravity, Coriolis and "
            "centrifugal torques and friction at the moves' top speed",
            unit="rad/s²",
        )
        jerk: per_joint(gt=0) | None = key(
            None,
            doc="jerk limit per joint; by default the acceleration limit over 0.1 s",
            unit="rad/s³",
        )

    @classmethod
    def read(cls, rd, where: str, table: dict, robot: Robot, context: MotionContext) -> dict:
        """The knots of the motion the table states, timed here (once, before the run).

        Keys: :class:`Params`. The motion starts at ``context.start`` where the run fixes it,
        else on the first point.
        """
        params = parse(cls.Params, table, rd.source, where)
        n = robot.nv
        if params.points is not None:
            points = read_points(rd, f"{where}.points", params.points, n)
        elif params.points_fraction is not None:
            points = read_fractions(rd, f"{where}.points_fraction", params.points_fraction, robot)
        else:
            rd.fail(where, "waypoints need points (joint coordinates) or points_fraction")
        check_limits(rd, f"{where}.points", points, robot)
        start = points[0] if context.start is None else np.asarray(context.start, float)
        velocity = params.velocity_fraction * velocity_limits(robot)
        path = np.vstack([start, points])
        acceleration, jerk = derived_limits(robot, path, velocity)
        if params.acceleration is not None:
            acceleration = rd.vector(f"{where}.acceleration", params.acceleration, n)
        if params.jerk is not None:
            jerk = rd.vector(f"{where}.jerk", params.jerk, n)
        repeat = True if params.repeat is True else int(params.repeat)
        limits = (velocity, acceleration, jerk)
        route = _route(path, repeat, limits, params.hold, context)
        try:
            times, q, dq, ddq = rest_to_rest(route, *limits, params.hold, context.period)
        except ValueError as exc:
            rd.fail(where, str(exc))
        return {
            "times": times,
            "q": q,
            "dq": dq,
            "ddq": ddq,
            "after": "loop" if repeat is True else "hold",
            "points": points,
            "velocity": velocity,
            "acceleration": np.asarray(acceleration, float),
            "jerk": np.asarray(jerk, float),
        }


def _route(path: np.ndarray, repeat, limits: tuple, hold: float, context) -> np.ndarray:
    """The points ``(K, n)`` the motion passes, in order, for ``repeat`` (False, N or True).

    ``True``: back to the start, held there, and again, for ever (the motion loops). Otherwise
    held at the start first, then each pass from the start, none that would start after the
    run ends.
    """
    if repeat is True:
        return _distinct(np.vstack([path, path[:1]]))
    passes = repeat + 1
    if context.duration > 0:
        first = _span(_distinct(path), limits, hold, context.period)  # [s]
        again = _span(_distinct(np.vstack([path[-1:], path])), limits, hold, context.period)
        passes = min(passes, 1 + int(np.ceil(max(context.duration - first, 0) / again)))
    route = _distinct(np.vstack([path] * passes))
    return np.vstack([route[:1], route])


def _distinct(rows: np.ndarray) -> np.ndarray:
    """``rows`` ``(K, n)`` without those equal to the row before: a point held once."""
    keep = np.concatenate([[True], np.any(rows[1:] != rows[:-1], axis=1)])
    return rows[keep]


def _span(path: np.ndarray, limits: tuple, hold: float, period: float) -> float:
    """The time [s] :func:`rest_to_rest` takes through ``path`` ``(K, n)``, its holds included."""
    return float(rest_to_rest(path, *limits, hold, period)[0][-1])


def read_points(rd, key: str, value, n: int, *, fill: bool = False) -> np.ndarray:
    """``value`` as ``(K, n)`` finite numbers, ``K >= 1``; one line naming a bad point.

    With ``fill``, a point given as one number is that number for every joint.
    """
    value = value.tolist() if isinstance(value, np.ndarray) else value
    if not isinstance(value, list | tuple) or not value:
        rd.fail(key, f"must be a list of one or more points, each a list of {n} numbers; "
                     f"got {value!r}")  # fmt: skip
    rows = []
    for i, row in enumerate(value):
        row = row.tolist() if isinstance(row, np.ndarray) else row
        if fill and isinstance(row, int | float) and not isinstance(row, bool):
            row = [row] * n
        numbers = isinstance(row, list | tuple) and all(
            isinstance(x, int | float) and not isinstance(x, bool) for x in row
        )
        if not numbers:
            rd.fail(f"{key}[{i}]", f"must be a list of {n} numbers (one per joint), got {row!r}")
        if len(row) != n:
            plural = "" if len(row) == 1 else "s"
            rd.fail(f"{key}[{i}]", f"gives {len(row)} number{plural}; the robot has {n} joints: "
                    "give one per joint")  # fmt: skip
        bad = [j for j, x in enumerate(row) if not np.isfinite(x)]
        if bad:
            rd.fail(f"{key}[{i}]", f"entry {bad[0]} is {row[bad[0]]}; give finite numbers")
        rows.append([float(x) for x in row])
    return np.array(rows)


def read_fractions(rd, key: str, value, robot: Robot) -> np.ndarray:
    """Points ``(K, n)`` given as shares of each joint's range (unbounded joints: ``[-π, π]``).

    A point given as one number is that share of every joint's range.
    """
    fractions = read_points(rd, key, value, robot.nv, fill=True)
    outside = np.argwhere((fractions < 0) | (fractions > 1))
    if outside.size:
        i, j = outside[0]
        rd.fail(f"{key}[{i}]", f"entry {j} is {fractions[i, j]:g}; each must be in [0, 1]")
    lo, hi = joint_ranges(robot)
    return lo + fractions * (hi - lo)


def check_limits(rd, key: str, points: np.ndarray, robot: Robot) -> None:
    """Refuse the first point ``(K, n)`` outside a joint's limits, naming point and joint."""
    lower, upper = robot.lower, robot.upper
    for i, point in enumerate(points):
        for j, (x, lo, hi) in enumerate(zip(point, lower, upper, strict=True)):
            if lo < hi and not lo <= x <= hi:  # a continuous joint has none
                unit = robot.units[j].position
                side = "below its lower" if x < lo else "above its upper"
                rd.fail(f"{key}[{i}]", f"joint '{robot.joint_names[j]}' at {x:g} {unit} is {side} "
                        f"limit ({lo:g} to {hi:g} {unit}); move the point inside")  # fmt: skip


def velocity_limits(robot: Robot) -> np.ndarray:
    """The URDF's velocity limits ``(n,)``, :data:`UNSTATED_VELOCITY` where it states none."""
    unstated = np.array([UNSTATED_VELOCITY[u.kind] for u in robot.units])
    limit = robot.velocity_limit
    return np.where(np.isfinite(limit), limit, unstated)


def derived_limits(
    robot: Robot, path: np.ndarray, velocity: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Acceleration and jerk limits ``(n,)`` from the arm, along the straight lines of ``path``.

    Each joint reaches its ``velocity`` ``(n,)`` in the same time ``T`` (acceleration
    ``velocity / T``), the least at which the arm's inertia, every joint accelerating at its
    limit with the worst signs, needs no more than :data:`EFFORT_SHARE` of the effort each joint
    has left over what the move needs at its top speed (gravity, Coriolis and centrifugal
    torques, friction): ``Σ_k |M_jk| velocity_k / T ≤ EFFORT_SHARE (effort_j - |τ_j(q, q̇, 0)|)``,
    ``τ`` the model's inverse dynamics with its friction, at :data:`PATH_SAMPLES`
    configurations of each move of ``path`` ``(K, n)`` moving along it at the fastest the
    velocity limits allow, ``|M|`` and ``|τ|`` at their largest; ``T`` at least
    :data:`ACCEL_TIME`. A joint whose URDF states no effort, or whose load takes all of it,
    bounds nothing (the gain design names it). The jerk limit is the acceleration limit over
    :data:`JERK_TIME`.
    """
    s = np.linspace(0.0, 1.0, PATH_SAMPLES)[:, None, None]
    configs = (path[:-1] + s * (path[1:] - path[:-1])).reshape(-1, path.shape[1])
    step = path[1:] - path[:-1]  # (K-1, n)
    scale = np.max(np.abs(step) / velocity, axis=1, keepdims=True)  # [s]: each move at top speed
    cruise = np.divide(step, scale, out=np.zeros_like(step), where=scale > 0)  # (K-1, n) [rad/s]
    speeds = np.broadcast_to(cruise, (PATH_SAMPLES, *cruise.shape)).reshape(-1, path.shape[1])
    inertia = np.max([np.abs(robot.mass_matrix(q)) for q in configs], axis=0)  # (n, n)
    load = np.max([np.abs(robot.inverse_dynamics(q, dq, 0 * dq) + robot.friction(dq))
                   for q, dq in zip(configs, speeds, strict=True)], axis=0)  # fmt: skip
    spare = EFFORT_SHARE * (robot.effort - load)  # [N m or N]; inf where none is stated
    bounds = np.isfinite(spare) & (spare > 0)
    needs = inertia @ velocity  # [N m s]: the torque times T at the velocity's rate
    accel_time = max(ACCEL_TIME, np.max(needs[bounds] / spare[bounds], initial=0.0))  # [s]
    acceleration = velocity / accel_time
    return acceleration, acceleration / JERK_TIME
