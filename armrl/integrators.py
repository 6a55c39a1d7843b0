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


@numba.njit(cache=True)
def friction_step(M, v, hb, hf, sweeps=200, tol=1e-13):  # noqa: N803
    """The velocity after joint friction acts over one step: damping implicit, Coulomb a constraint.

    ``v⁺ = argmin_w ½ (w - v)ᵀ M (w - v) + Σ_j (½ hb_j w_j² + hf_j |w_j|)``, that is
    ``M (v⁺ - v) = -h (B v⁺ + F_c σ)`` with ``σ_j = sign(v⁺_j)`` while joint ``j`` slides and
    ``σ_j ∈ [-1, 1]`` while it sticks (``v⁺_j = 0``): friction stops a joint whose push is below
    it, instead of flipping sign every step, and stiff damping stays stable for any step.

    Args:
        M: ``(n, n)`` mass matrix, symmetric positive definite.
        v: ``(n,)`` velocity after the step without friction.
        hb: ``h b`` ``(n,)``: step times viscous friction [N m s²/rad].
        hf: ``h f_c`` ``(n,)``: step times Coulomb friction [N m s].
        sweeps: most sweeps of the coordinate descent (exact per joint; the problem is
            strongly convex).
        tol: the change in a sweep, relative to ``1 + max |w|``, at which it stops.
    """
    n = v.size
    w = v.copy()
    for _ in range(sweeps):
        change = 0.0
        for j in range(n):
            acc = 0.0
            for k in range(n):
                if k != j:
                    acc += M[j, k] * (w[k] - v[k])
            c = M[j, j] * v[j] - acc
            new = 0.0
            if c > hf[j]:
                new = (c - hf[j]) / (M[j, j] + hb[j])
            elif c < -hf[j]:
                new = (c + hf[j]) / (M[j, j] + hb[j])
            change = max(change, abs(new - w[j]))
            w[j] = new
        if change <= tol * (1.0 + np.max(np.abs(w))):
            break
    return w
