"""Compiled arithmetic of the plant's Runge–Kutta step (the accelerations come from Pinocchio).

Between the four calls of the forward dynamics a classical RK4 step does a dozen small vector
operations; done one by one in NumPy their call overhead would cost more than the dynamics.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def rk4_stage(q, dq, kq, kdq, c):  # noqa: D103
    """``(q + c kq, q̇ + c kq̇)``: the point at which the next stage is evaluated."""
    return q + c * kq, dq + c * kdq


@numba.njit(cache=True)
def rk4_combine(q, dq, dq2, dq3, dq4, a1, a2, a3, a4, h):
    """The RK4 update of ``(q, q̇)`` over ``h`` [s] from its four stages."""
    w = h / 6.0
    n = q.size
    q_new = np.empty(n)
    dq_new = np.empty(n)
    for i in range(n):
        q_new[i] = q[i] + w * (dq[i] + 2.0 * (dq2[i] + dq3[i]) + dq4[i])
        dq_new[i] = dq[i] + w * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i])
    return q_new, dq_new
