"""Inverse kinematics of a frame's path at knots (pink), and the joint motion's derivatives there.

At each knot the joint position is solved by pink (task-space inverse kinematics on Pinocchio,
the joint limits as constraints of its quadratic programs), warm-started from the knot before
(its position carried on by its velocity and acceleration), until the frame is within
:data:`POSITION_TOLERANCE` and :data:`ORIENTATION_TOLERANCE` of the target. Its velocity and
acceleration then follow the path analytically: ``q̇ = J⁺ ẋ + c N (q₀ - q)`` and ``q̈`` its exact
time derivative, with ``J̇`` Pinocchio's (``getFrameJacobianTimeVariation``). ``N = I - J⁺ J``
projects on the joint motions that leave the frame where it is: where the arm has no more joints
than the task has rows it is zero; on a redundant arm (seven joints, or six with a free
orientation) the minimum-norm ``J⁺ ẋ`` alone would let the posture drift lap after lap of a
closed path, and the second term pulls it back toward ``q₀``, where the IK starts, at a rate
``c = κ ‖ẋ‖`` [1/s] (:data:`POSTURE_GAIN` κ [1/m] times the task's speed, linear rows in m/s and
angular in rad/s): by ``e⁻¹`` for every ``1/κ`` the frame travels, and not at all at rest. The
warm start carries the knots along the same motion, so the quintic pieces through ``(q, q̇, q̈)``
follow it.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pink
import pinocchio as pin
import qpsolvers
from pink.limits import ConfigurationLimit
from pink.tasks import FrameTask

#: The IK stops at a knot once the frame is this close to its target in position [m] ...
POSITION_TOLERANCE = 1e-10
#: ... and in orientation [rad].
ORIENTATION_TOLERANCE = 1e-9
#: Quadratic programs solved at most for the first knot (from the start) and for each other.
MAX_STEPS_FIRST, MAX_STEPS = 300, 30
#: The QP solver pink's steps use: DAQP (declared with qpsolvers), else any installed.
SOLVER = "daqp" if "daqp" in qpsolvers.available_solvers else qpsolvers.available_solvers[0]
#: A smallest singular value of the task Jacobian (linear rows in m/rad, angular in rad/rad)
#: below this is a singularity on the path: the joint velocities there grow without bound.
SIGMA_MIN = 1e-3
#: Pink's Levenberg-Marquardt damping: steps toward a far target stay short, and vanish (as the
#: squared error) near it.
LM_DAMPING = 1.0
#: κ [1/m]: the null-space pull toward the start, per metre the frame travels.
POSTURE_GAIN = 10.0
#: How far past a limit [rad or m] a joint of the unconstrained solution is, to be named.
AT_LIMIT = 1e-6


@dataclass(frozen=True)
class Targets:
    """A frame's path at knots: position, and orientation where it is held.

    Attributes:
        times: ``(K,)`` [s].
        p, v, a: ``(K, 3)`` position [m], velocity [m/s], acceleration [m/s²].
        rotation: ``(K, 3, 3)``, or None for a position-only task.
        w, dw: ``(K, 3)`` angular velocity [rad/s] and acceleration [rad/s²], base axes
            (unused where ``rotation`` is None).
    """

    times: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    rotation: np.ndarray | None
    w: np.ndarray
    dw: np.ndarray


class IkFailure(Exception):
    """The path cannot be followed at knot ``index``; ``problem`` says what limits it."""

    def __init__(self, index: int, problem: str):
        super().__init__(problem)
        self.index = index
        self.problem = problem


def pose_errors(rotation, p, target_rotation, target_p) -> tuple[float, float]:
    """Position [m] and orientation [rad] error of a pose against its target."""
    angle = (
        0.0
        if target_rotation is None
        else float(np.linalg.norm(pin.log3(target_rotation.T @ rotation)))
    )
    return float(np.linalg.norm(p - target_p)), angle


def solve_knots(
    model: pin.Model, frame: str, targets: Targets, q0: np.ndarray, names: tuple[str, ...]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint position, velocity and acceleration ``(K, n)`` at each knot of ``targets``.

    Args:
        model: the robot's Pinocchio model.
        frame: the frame that follows the path.
        targets: the path at its knots.
        q0: ``(n,)`` where the IK starts (the run's initial configuration).
        names: the joints' names, for messages.

    Raises:
        IkFailure: a knot out of reach (or held by a joint limit), or near a singularity.
    """
    data = model.createData()
    fid = model.getFrameId(frame)
    rows = slice(0, 3) if targets.rotation is None else slice(0, 6)
    task = FrameTask(frame, position_cost=1.0, orientation_cost=0.0 if rows.stop == 3 else 1.0,
                     lm_damping=LM_DAMPING)  # fmt: skip
    limits = [ConfigurationLimit(model, config_limit_gain=1.0)]
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    posture = np.clip(q0, lower, upper)  # (n,)
    configuration = pink.Configuration(model, data, posture.copy())
    count, n = len(targets.times), model.nv
    q, dq, ddq = np.zeros((count, n)), np.zeros((count, n)), np.zeros((count, n))
    for k in range(count):
        held = np.eye(3) if targets.rotation is None else targets.rotation[k]
        task.set_target(pin.SE3(held, targets.p[k]))
        if k:
            h = targets.times[k] - targets.times[k - 1]  # [s]
            guess = q[k - 1] + h * dq[k - 1] + 0.5 * h * h * ddq[k - 1]
            configuration.update(np.clip(guess, lower, upper))
        _converge(configuration, task, limits, targets, k, fid, names, model)
        q[k] = configuration.q
        dq[k], ddq[k] = _rates(model, data, fid, q[k], posture, targets, k, rows)
    return q, dq, ddq


def _converge(configuration, task, limits, targets, k, fid, names, model) -> None:
    """Pink's steps at knot ``k`` until the frame is on its target; else :class:`IkFailure`.

    Where it stops short within the joint limits, the same steps without them tell a target
    out of reach from one that a joint limit keeps the frame from.
    """
    start = configuration.q.copy()
    if _steps(configuration, task, limits, targets, k, fid):
        return
    dp, dr = _errors(configuration, targets, k, fid)
    off = f"the frame stays {dp * 1e3:.3g} mm and {np.degrees(dr):.3g} deg from it"
    configuration.update(start)
    logging.disable(logging.WARNING)  # pink warns of each step past a limit: here, the point
    try:
        reached = _steps(configuration, task, [], targets, k, fid)
    finally:
        logging.disable(logging.NOTSET)
    if reached:
        q, lo, hi = configuration.q, model.lowerPositionLimit, model.upperPositionLimit
        past = np.flatnonzero((q < lo - AT_LIMIT) | (q > hi + AT_LIMIT))
        if past.size:
            j = int(past[0])
            raise IkFailure(k, f"needs joint '{names[j]}' past its limits [{lo[j]:.4g}, "
                               f"{hi[j]:.4g}] (within them {off})")  # fmt: skip
    raise IkFailure(k, f"is out of the arm's reach: {off}")


def _errors(configuration, targets, k, fid) -> tuple[float, float]:
    pose = configuration.data.oMf[fid]
    held = None if targets.rotation is None else targets.rotation[k]
    return pose_errors(pose.rotation, pose.translation, held, targets.p[k])


def _steps(configuration, task, limits, targets, k, fid) -> bool:
    """Whether pink's steps bring the frame within the tolerances of knot ``k``'s target."""
    for _ in range(MAX_STEPS_FIRST if k == 0 else MAX_STEPS):
        dp, dr = _errors(configuration, targets, k, fid)
        if dp <= POSITION_TOLERANCE and dr <= ORIENTATION_TOLERANCE:
            return True
        step = pink.solve_ik(
            configuration, [task], 1.0, solver=SOLVER, limits=limits, safety_break=False
        )
        configuration.integrate_inplace(step, 1.0)
    return False


def _rates(model, data, fid, q, posture, targets, k, rows) -> tuple[np.ndarray, np.ndarray]:
    """``q̇`` and ``q̈ = dq̇/dt`` at knot ``k``, each ``(n,)``; refuses a singularity.

    ``q̇ = J⁺ ẋ + c N e``, with ``e = posture - q``, ``N = I - J⁺ J`` and ``c = κ ‖ẋ‖`` [1/s]
    (:data:`POSTURE_GAIN`); its derivative, with ``G = (J Jᵀ)⁻¹`` and ``J⁺ = Jᵀ G``, is
    ``q̈ = J⁺ (ẍ - J̇ q̇) + N (J̇ᵀ (G ẋ - c J⁺ᵀ e) + (ċ - c²) e)``.
    """
    jac = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[rows]
    sigma = np.linalg.svd(jac, compute_uv=False)[-1]
    if sigma < SIGMA_MIN:
        raise IkFailure(k, f"is at a singularity: the Jacobian's smallest singular value "
                           f"{sigma:.2g} is below {SIGMA_MIN:g}")  # fmt: skip
    xd = np.concatenate([targets.v[k], targets.w[k]])[rows]
    xdd = np.concatenate([targets.a[k], targets.dw[k]])[rows]
    gram = np.linalg.inv(jac @ jac.T)  # G (m, m)
    pinv = jac.T @ gram  # J⁺ (n, m)
    null = np.eye(model.nv) - pinv @ jac  # N (n, n)
    speed = float(np.linalg.norm(xd))  # ‖ẋ‖ [m/s and rad/s]
    c = POSTURE_GAIN * speed  # [1/s]
    dc = POSTURE_GAIN * float(xd @ xdd) / speed if speed > 0.0 else 0.0  # ċ [1/s²]
    e = posture - q
    dq = pinv @ xd + c * (null @ e)
    pin.computeJointJacobiansTimeVariation(model, data, q, dq)
    jdot = pin.getFrameJacobianTimeVariation(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[rows]
    ddq = pinv @ (xdd - jdot @ dq) + null @ (
        jdot.T @ (gram @ xd - c * (pinv.T @ e)) + (dc - c * c) * e
    )
    return dq, ddq
