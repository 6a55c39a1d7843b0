"""What a reference asks of the arm, read along it: the model's torque, its rate, the workspace."""

from __future__ import annotations

import numpy as np

from armrl.robot.model import Robot, joint_ranges


def read_along(reference, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(q_ref, q̇_ref, q̈_ref)`` at ``times`` [s], each ``(K, n)``: the reference read once."""
    rows = [reference(float(t)) for t in times]
    return tuple(np.array([row[k] for row in rows], float) for k in range(3))


def model_torque(robot: Robot, reference, times: np.ndarray, samples, lag: np.ndarray):
    """``(max |f̂|, its rate, Coulomb, max |G|)`` per joint along the reference.

    ``f̂ = M q̈_ref + C q̇_ref + G + b q̇_ref`` at zero error, from ``samples`` (the reference at
    ``times`` [s], :func:`read_along`) and the reference read for ``lag`` ``(n,)`` [s] past the
    last. Its rate is the largest change of ``f̂`` over ``lag``, RISE's integral time ``1/λ2``,
    divided by ``lag``: the model's share of ``ζ2`` in (27). For a motion slow against ``1/λ2``
    it is ``max |df̂/dt|``; a jerk-limited move, whose ``df̂/dt`` peaks for a few milliseconds at
    each change of acceleration, gets the change its integral sees, not the peak. The Coulomb
    part ``f_c sign(q̇_ref)``, a jump, is returned apart and left out of the rate.
    """
    step = times[1] - times[0] if times.size > 1 else float(np.max(lag))
    ahead = np.nan_to_num(np.max(lag) / step, posinf=times.size)  # the lag, in samples
    tail = times[-1] + np.arange(1, min(int(np.ceil(ahead)), times.size) + 1) * step
    grid = np.concatenate([times, tail])
    later = read_along(reference, tail) if tail.size else tuple(a[:0] for a in samples)
    q, dq, ddq = (np.concatenate([a, b]) for a, b in zip(samples, later, strict=True))
    f = np.empty((grid.size, robot.nv))
    g = np.empty((grid.size, robot.nv))
    for i in range(grid.size):
        g[i] = robot.gravity(q[i])
        f[i] = robot.mass_matrix(q[i]) @ ddq[i] + robot.coriolis_matrix(q[i], dq[i]) @ dq[i] + g[i]
        f[i] += robot.damping * dq[i]
    change = np.array([np.abs(np.interp(times + lag[j], grid, f[:, j]) - f[: times.size, j]).max()
                       for j in range(robot.nv)])  # fmt: skip
    seen = f[: times.size]
    return (
        np.abs(seen).max(axis=0),
        change / lag,
        robot.friction_coulomb.copy(),
        np.abs(g[: times.size]).max(axis=0),
    )


def workspace(q: np.ndarray, robot: Robot, start=None):
    """Per-joint ``(low, high)`` ``(n,)`` of the configurations the design samples.

    What the reference sweeps, ``q`` ``(K, n)`` (:func:`read_along`), and the start range,
    widened by each joint's ``workspace_margin`` in its unit (0.2 rad, 0.04 m:
    :mod:`armrl.robot.units`) and kept inside the joint ranges
    (:func:`armrl.robot.model.joint_ranges`).
    """
    lo, hi = q.min(axis=0), q.max(axis=0)
    if start is not None:
        lo, hi = np.minimum(lo, start[0]), np.maximum(hi, start[1])
    margin = np.array([u.workspace_margin for u in robot.units])
    ranges = joint_ranges(robot)
    lo = np.maximum(lo - margin, ranges[0])
    hi = np.minimum(hi + margin, ranges[1])
    return lo, hi
