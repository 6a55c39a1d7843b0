"""The checks of the controller's compiled step: the measurement, the learning, the torque.

The step (:func:`armrl.control.step_kernel.control_step`) calls them where a
:class:`~armrl.control.watchdog.Watchdog` is attached, and returns one of the codes below;
the watchdog acts in Python only on the rare steps that need it. Their state is in the rows of
``guard`` ``(GUARD_ROWS, n)``: the joint-limit brake's
(:class:`~armrl.control.joint_limits.LimitBrake`), the effort limits, the last torque sent, the
last finite reading of each joint, and RISE's state at the start of the step.
"""

from __future__ import annotations

import numba
import numpy as np

from armrl.control.rise import RHO, RHO_BEFORE, STATE_ROWS
from armrl.core.kernel_cache import drop_stale

# What a step found: sound, or its torque clipped (both: the torque was sent); else what the
# watchdog must repair. SNAPSHOT is added to SOUND or SATURATED where the watchdog's copy of the
# weights is due.
SOUND, SATURATED, BAD_MEASUREMENT, WEIGHTS_NOT_FINITE, WEIGHTS_TOO_LARGE = range(5)
ACTOR_PAST_EFFORT, TORQUE_NOT_FINITE = 5, 6
SNAPSHOT = 8
# Rows of ``guard``: the brake's five (low edge, high edge, band width, constant gain, count),
# then the effort limits [N m], the last torque sent [N m], each joint's last finite reading
# (NaN: none yet) and RISE's state ``(STATE_ROWS, n)`` at the start of the step.
BRAKE_ROWS = 5
EFFORT, LAST_TAU, Q_GOOD, RISE_SAVED = 5, 6, 7, 8
GUARD_ROWS = RISE_SAVED + STATE_ROWS


@numba.njit(cache=True)
def measurement(q, dq, guard, rise_state):
    """Whether ``q`` and ``q̇`` are finite; each finite ``q_j`` is kept in ``guard[Q_GOOD]``.

    If both are, RISE's state is copied into ``guard[RISE_SAVED:]``.
    """
    ok = True
    for j in range(q.size):
        if np.isfinite(q[j]):
            guard[Q_GOOD, j] = q[j]
        else:
            ok = False
        if not np.isfinite(dq[j]):
            ok = False
    if ok:
        for r in range(rise_state.shape[0]):
            for j in range(q.size):
                guard[RISE_SAVED + r, j] = rise_state[r, j]
    return ok


@numba.njit(cache=True)
def learning_code(wc, wa, u, effort, weight_limit2):
    """``SOUND``, or what is wrong with the weights or the actor's input ``u`` ``(n,)``.

    The weights ``(Ŵc, Ŵa)`` must be finite with ``|Ŵc|² + |Ŵa|² ≤ weight_limit2``; the actor
    must ask no joint for more than its ``effort``.
    """
    norm2 = 0.0
    for v in wc:
        norm2 += v * v
    for v in wa:
        norm2 += v * v
    if not norm2 <= weight_limit2:  # NaN fails this test too
        for i in range(wc.size):
            if not (np.isfinite(wc[i]) and np.isfinite(wa[i])):
                return WEIGHTS_NOT_FINITE
        return WEIGHTS_TOO_LARGE
    for j in range(u.size):
        if abs(u[j]) > effort[j]:
            return ACTOR_PAST_EFFORT
    return SOUND


@numba.njit(cache=True)
def settle(tau, limit, rise_state, guard, check):
    """Clip ``tau`` ``(n,)`` to ``limit`` in place; RISE's integral holds on the clipped joints.

    With ``check``, a torque that is not finite is left as it is (``TORQUE_NOT_FINITE``). The
    torque to send is copied into ``guard[LAST_TAU]``. Returns ``SOUND`` or ``SATURATED``.
    """
    n = tau.size
    if check:
        for j in range(n):
            if not np.isfinite(tau[j]):
                return TORQUE_NOT_FINITE
    code = SOUND
    for j in range(n):
        if tau[j] > limit[j] or tau[j] < -limit[j]:
            tau[j] = min(max(tau[j], -limit[j]), limit[j])
            rise_state[RHO, j] = rise_state[RHO_BEFORE, j]  # anti-windup
            code = SATURATED
    for j in range(n):
        guard[LAST_TAU, j] = tau[j]
    return code


drop_stale(__name__)  # the cache flushed where a file compiled into a kernel here changed
