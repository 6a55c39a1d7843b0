"""The path of a frame in Cartesian space, turned into a joint motion by inverse kinematics.

``[reference] kind = "cartesian"`` gives the path of a frame (``[reference] frame``, the tool
frame by default) in the base frame: a circle, a line or polyline, or poses read from a CSV
(:mod:`armrl.control.motion.task_paths`). Before the run the joint motion is solved at knots
(:mod:`armrl.control.motion.inverse_kinematics`) from the run's initial configuration, and the
quintic pieces through them (:class:`~armrl.control.motion.spline.JointSpline`) are checked by
forward kinematics at every controller period: the frame within :data:`RESIDUAL_POSITION` of the
path (the knots are halved until it is), the joints within their position and velocity limits.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from armrl.control.motion.inverse_kinematics import IkFailure, Targets, solve_knots
from armrl.control.motion.pose_file import PoseFileError, read_pose_file
from armrl.control.motion.spline import JointSpline
from armrl.control.motion.task_paths import Circle, Polyline, PoseSamples
from armrl.control.reference import REFERENCES
from armrl.core.schema import Number, PerJoint, Section, key, parse
from armrl.robot.model import joint_ranges

#: The most the quintic pieces may put the frame off its path, position [m] ...
RESIDUAL_POSITION = 1e-6
#: ... and orientation [rad], at any controller period.
RESIDUAL_ORIENTATION = 1e-5
#: Times the knots' spacing is halved, at most, to bring the residual within those.
MAX_HALVINGS = 6
#: A point in the base frame ``[x, y, z]`` [m].
Point = Annotated[list[Number], Field(min_length=3, max_length=3)]

#: Each shape's keys (``"all"``: every shape's), and those it requires.
SHAPE_KEYS = {
    "circle": ("center", "radius", "normal", "period", "phase"),
    "line": ("points", "speed", "acceleration", "jerk"),
    "polyline": ("points", "speed", "acceleration", "jerk"),
    "poses": ("path",),
}
SHAPE_KEYS["all"] = tuple(dict.fromkeys(k for keys in SHAPE_KEYS.values() for k in keys))
REQUIRED = {"circle": ("center", "radius", "period"), "line": ("points", "speed"),
            "polyline": ("points", "speed"), "poses": ("path",)}  # fmt: skip


@REFERENCES.register
@dataclass(frozen=True, eq=False)
class Cartesian(JointSpline):
    """A joint motion that moves ``frame`` along ``target``, a path in the base frame.

    Attributes:
        target: the analytic path (:class:`Circle`, :class:`Polyline`, :class:`PoseSamples`).
        frame: the frame that follows it.
        held: the orientation ``(3, 3)`` held along a path that states none, or None where the
            orientation is free or the path states it.
        ik_residual: ``{"position_mm": ..., "orientation_deg": ...}``: the most the joint motion
            puts the frame off the path at any controller period, by forward kinematics
            (``orientation_deg`` None for a position-only path).
    """

    target: Circle | Polyline | PoseSamples | None = None
    frame: str = ""
    held: np.ndarray | None = None
    free: bool = False
    ik_residual: dict = field(default_factory=dict)

    kind = "cartesian"
    slower = "slow the path (a lower speed, or a longer period)"
    reads_context = True
    starts_on_reference = True

    class Params(Section):
        """The keys of ``[reference] kind = "cartesian"``: the path's shape and its keys."""

        shape: Literal["circle", "line", "polyline", "poses"] = key(
            doc="the frame's path in the base frame; its joint motion is solved by inverse "
            "kinematics (pink) before the run and checked by forward kinematics at every "
            "controller period"
        )
        orientation: Literal["start", "free"] = key(
            "start",
            doc='`"start"`: the frame keeps its orientation at the start (or the poses '
            'file\'s, where it gives one); `"free"`: position only',
        )
        start: PerJoint | None = key(
            None,
            doc="where the inverse kinematics starts, where `[initial]` fixes no `q`; refused "
            "with `[initial] q`; by default `[initial] q`, else the middle of each joint's range",
            unit="rad",
        )
        center: Point | None = key(
            None,
            doc="circle (required): `p(t) = center + radius (cos(2πt/period + phase) u + "
            "sin(2πt/period + phase) v)`",
            unit="m",
        )
        radius: Number | None = key(None, doc="circle (required): its radius", unit="m", gt=0)
        normal: Point = key(
            [0.0, 0.0, 1.0],
            doc="circle: the normal to its plane (any length but 0); `u` is the base x axis "
            "projected on the plane (y where x is normal to it), `v = normal × u`",
            unit="1",
        )
        period: Number | None = key(
            None, doc="circle (required): the time of one turn", unit="s", gt=0
        )
        phase: Number = key(0.0, doc="circle: the angle at `t = 0`", unit="rad")
        points: list[Point] | None = key(
            None,
            doc="line (required): two points; polyline (required): two or more, the frame at "
            "rest at each",
            unit="m",
        )
        speed: Number | None = key(
            None,
            doc="line, polyline (required): the most speed along the line, each straight piece "
            "timed from rest to rest by Ruckig",
            unit="m/s",
            gt=0,
        )
        acceleration: Number = key(
            1.0, doc="line, polyline: the most acceleration along the line", unit="m/s²", gt=0
        )
        jerk: Number = key(
            10.0, doc="line, polyline: the most jerk along the line", unit="m/s³", gt=0
        )
        path: str | None = key(
            None,
            doc="poses (required): a CSV with a header `t, x, y, z` [s, m] and optionally `qx, "
            "qy, qz, qw`, any order, relative to the scenario's folder; a quintic spline "
            "through the positions, at rest at the first and last",
        )

    @classmethod
    def read(cls, rd, where: str, table: dict, robot, context) -> dict:
        """The knots of the joint motion along the path :class:`Params` states."""
        params = parse(cls.Params, table, rd.source, where)
        free = params.orientation == "free"
        q0 = _start(rd, where, params.start, robot, context)
        target = _read_path(rd, where, params, context)
        held = None
        if not free and target.turn(np.zeros(1)) is None:
            held = robot.frame_pose(q0, context.frame)[1]
        end = context.duration if isinstance(target, Circle) else target.duration
        spacing = target.knot_spacing()
        for _ in range(MAX_HALVINGS + 1):
            spline = _solve(rd, where, robot, context.frame, target, held, free, q0, end, spacing)
            times = spline.sample_times(max(end, spline.times[-1]), context.period)
            worst = _residual(robot, context.frame, spline, target, held, free, times)
            if worst[0] <= RESIDUAL_POSITION and worst[1] <= RESIDUAL_ORIENTATION:
                break
            spacing /= 2.0
        else:
            rd.fail(where, f"the joint motion stays {worst[0] * 1e3:.3g} mm off the path with "
                           f"knots {spacing * 2e3:.3g} ms apart; slow the path")  # fmt: skip
        _check_limits(rd, where, robot, spline, target, times)
        residual = {"position_mm": worst[0] * 1e3,
                    "orientation_deg": None if free else float(np.degrees(worst[1]))}  # fmt: skip
        return dict(times=spline.times, q=spline.q, dq=spline.dq, ddq=spline.ddq, target=target,
                    frame=context.frame, held=held, free=free, ik_residual=residual)  # fmt: skip

    def path(self, t: float) -> np.ndarray:
        """The frame's position on the path at ``t`` [s], ``(3,)`` [m]."""
        return self.target.at(np.array([t]))[0][0]

    def poses(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The path's positions ``(T, 3)`` [m] and orientations ``(T, 3, 3)`` at ``t`` ``(T,)``.

        The orientations are None where they are free.
        """
        t = np.atleast_1d(np.asarray(t, float))
        return self.target.at(t)[0], _rotations(self.target, self.held, self.free, t)


def _start(rd, where, start, robot, context) -> np.ndarray:
    """Where the IK starts: the run's initial ``q``, else ``start``, else mid-range, ``(n,)``."""
    if start is not None:
        if context.start is not None:
            rd.fail(f"{where}.start", "the run starts at [initial] q; give one of them")
        q0 = rd.vector(f"{where}.start", start, robot.nv)
        lo, hi = robot.lower, robot.upper
        out = np.flatnonzero((q0 < lo) | (q0 > hi))
        if out.size:
            j = int(out[0])
            rd.fail(f"{where}.start", f"joint '{robot.joints[j].name}' at {q0[j]:.4g} is "
                                      f"outside its limits [{lo[j]:.4g}, {hi[j]:.4g}]")  # fmt: skip
        return q0
    if context.start is not None:
        return np.asarray(context.start, float)
    lo, hi = joint_ranges(robot)
    return 0.5 * (lo + hi)


def _read_path(rd, where, params, context):
    """The analytic path of ``params.shape`` from its keys; another shape's keys are refused."""
    shape = params.shape
    given = [k for k in SHAPE_KEYS["all"] if k in params.model_fields_set]
    for name in given:
        if name not in SHAPE_KEYS[shape]:
            rd.fail(f"{where}.{name}", f"is not a key of a {shape}; its keys are "
                                       f"{', '.join(SHAPE_KEYS[shape])}")  # fmt: skip
    for name in REQUIRED[shape]:
        if getattr(params, name) is None:
            rd.fail(f"{where}.{name}", f"is required for a {shape}")
    return {"circle": _circle, "line": _polyline, "polyline": _polyline, "poses": _poses}[shape](
        rd, where, params, context
    )


def _circle(rd, where, params, context) -> Circle:
    """The circle of the keys; its normal not zero."""
    normal = np.array(params.normal, dtype=float)
    if np.linalg.norm(normal) < 1e-9:
        rd.fail(f"{where}.normal", f"must not be zero, got {normal.tolist()}")
    return Circle(center=np.array(params.center, dtype=float), radius=params.radius,
                  normal=normal / np.linalg.norm(normal), period=params.period,
                  phase=params.phase)  # fmt: skip


def _polyline(rd, where, params, context) -> Polyline:
    """The line or polyline of the keys, timed at the controller's period."""
    points = np.array(params.points, dtype=float).reshape(-1, 3)
    _check_points(rd, f"{where}.points", points, params.shape)
    return Polyline(points=points, speed=params.speed, acceleration=params.acceleration,
                    jerk=params.jerk, period=context.period)  # fmt: skip


def _poses(rd, where, params, context) -> PoseSamples:
    """The poses of the file ``path`` (relative to the scenario's folder)."""
    file = Path(params.path).expanduser()
    if not file.is_absolute() and context.folder is not None:
        file = context.folder / file
    try:
        return PoseSamples(*read_pose_file(file))
    except PoseFileError as exc:
        rd.fail(f"{where}.path", str(exc))


def _check_points(rd, key, points, shape) -> None:
    """Two points [m] for a line, two or more for a polyline, none twice in a row."""
    if len(points) < 2 or (shape == "line" and len(points) != 2):
        rd.fail(key, f"a {shape} needs {'two' if shape == 'line' else 'two or more'} points "
                     f"[x, y, z], got {len(points)}")  # fmt: skip
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    if np.any(steps < 1e-9):
        i = int(np.flatnonzero(steps < 1e-9)[0]) + 1
        rd.fail(key, f"point {i} repeats the point before it; remove it")


def _rotations(target, held, free, t) -> np.ndarray | None:
    if free:
        return None
    turn = target.turn(t)
    return np.broadcast_to(held, (len(t), 3, 3)) if turn is None else turn[0]


def _targets(target, held, free, times) -> Targets:
    p, v, a = target.at(times)
    turn = None if free else target.turn(times)
    zero = np.zeros_like(p)
    if turn is None:
        rotation = None if free else np.broadcast_to(held, (len(times), 3, 3))
        return Targets(times, p, v, a, rotation, zero, zero)
    return Targets(times, p, v, a, *turn)


def _solve(rd, where, robot, frame, target, held, free, q0, end, spacing) -> JointSpline:
    """The joint motion through knots ``spacing`` [s] apart; an IK failure is refused."""
    times = target.knot_times(end, spacing)
    targets = _targets(target, held, free, times)
    names = tuple(j.name for j in robot.joints)
    try:
        q, dq, ddq = solve_knots(robot.kinematics.model, frame, targets, q0, names)
    except IkFailure as exc:
        point = ", ".join(f"{x:.4f}" for x in targets.p[exc.index])
        rd.fail(where, f"at t = {times[exc.index]:.3f} s the point [{point}] m {exc.problem}")
    return JointSpline(times, q, dq, ddq)


def _sample(spline: JointSpline, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The spline's ``q`` and ``q̇`` at ``times`` ``(T,)``, each ``(T, n)``."""
    out = np.empty((len(times), 3, spline.q.shape[1]))
    for k, t in enumerate(times):
        spline.into(t, out[k])
    return out[:, 0], out[:, 1]


def _residual(robot, frame, spline, target, held, free, times) -> tuple[float, float]:
    """The most the frame is off the path at ``times``: position [m], orientation [rad]."""
    p, rot = robot.kinematics.poses(_sample(spline, times)[0], frame)
    dp = float(np.linalg.norm(p - target.at(times)[0], axis=1).max())
    want = _rotations(target, held, free, times)
    if want is None:
        return dp, 0.0
    rel = np.einsum("kji,kjl->kil", want, rot)  # Rᵀ_path R_frame (T, 3, 3)
    skew = 0.5 * np.stack([rel[:, 2, 1] - rel[:, 1, 2], rel[:, 0, 2] - rel[:, 2, 0],
                           rel[:, 1, 0] - rel[:, 0, 1]], axis=1)  # fmt: skip
    cos = 0.5 * (np.trace(rel, axis1=1, axis2=2) - 1.0)
    return dp, float(np.arctan2(np.linalg.norm(skew, axis=1), cos).max())


def _check_limits(rd, where, robot, spline, target, times) -> None:
    """Refuse the first time the joint motion leaves a joint's position or velocity limits."""
    q, dq = _sample(spline, times)
    lo, hi, vmax = robot.lower, robot.upper, robot.velocity_limit
    checks = (
        (q < lo) | (q > hi),
        np.abs(dq) > vmax,
    )
    for kind, bad in zip(("position", "velocity"), checks, strict=True):
        if bad.any():
            k, j = np.argwhere(bad)[0]
            point = ", ".join(f"{x:.4f}" for x in target.at(times[k : k + 1])[0][0])
            name, unit = robot.joints[j].name, robot.units[j].velocity
            if kind == "position":
                need = f"needs joint '{name}' at {q[k, j]:.4g}, past its limits " \
                       f"[{lo[j]:.4g}, {hi[j]:.4g}]"  # fmt: skip
            else:
                need = f"needs joint '{name}' at {abs(dq[k, j]):.4g} {unit}, past its " \
                       f"velocity limit {vmax[j]:.4g} {unit}; slow the path"  # fmt: skip
            rd.fail(where, f"at t = {times[k]:.3f} s the point [{point}] m {need}")
