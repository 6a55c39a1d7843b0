"""Compiled arithmetic of the plant's Runge–Kutta step (the accelerations come from Pinocchio).

Between the four calls of the forward dynamics a classical RK4 step does a dozen small vector
operations; done one by one in NumPy their call overhead would cost more than the dynamics. They
work in place in one array with named rows, one compiled call per stage.
"""

from __future__ import annotations

import numba
import numpy as np

# Rows of the plant's RK4 work array ``(RK4_ROWS, n)``; the last two hold a scalar in column 0.
Q0, V0, QS, VS, V2, V3, V4, A1, A2, A3 = range(10)
TAU0, TAU_MID, TAU1, TAU_NET, VISCOUS, STEP, STAGE = range(10, 17)
RK4_ROWS = 17


@numba.njit(cache=True)
def rk4_start(work, q, dq, tau, grid, j):
    """Begin a classical RK4 step from ``(q, q̇)`` with ``tau`` held; False if ``grid`` is short.

    ``grid[j : j + 3]`` is the disturbance at ``t``, ``t + h/2`` and ``t + h``; the first
    stage's point and net torque ``τ - d - b q̇`` (``b``: ``work[VISCOUS]``) are left in
    ``work[QS]``, ``work[VS]``, ``work[TAU_NET]``. The step ``h`` [s] is ``work[STEP, 0]``.
    """
    if j < 0 or j + 2 >= grid.shape[0]:
        return False
    work[Q0] = q
    work[V0] = dq
    work[QS] = q
    work[VS] = dq
    work[TAU0] = tau - grid[j]
    work[TAU_MID] = tau - grid[j + 1]
    work[TAU1] = tau - grid[j + 2]
    work[TAU_NET] = work[TAU0] - work[VISCOUS] * dq
    work[STAGE, 0] = 0.0
    return True


@numba.njit(cache=True)
def rk4_next(work, a):
    """Take the acceleration ``a`` of the current stage (0–3); set up the next one, or finish.

    After stage 3 the new ``(q, q̇)`` are in ``work[Q0]``, ``work[V0]``.
    """
    h = work[STEP, 0]
    stage = int(work[STAGE, 0])
    work[STAGE, 0] = stage + 1
    q, dq = work[Q0], work[V0]
    if stage == 3:
        w = h / 6.0
        v2, v3, v4 = work[V2], work[V3], work[V4]
        a1, a2, a3 = work[A1], work[A2], work[A3]
        for i in range(q.size):
            q[i] = q[i] + w * (dq[i] + 2.0 * (v2[i] + v3[i]) + v4[i])
            dq[i] = dq[i] + w * (a1[i] + 2.0 * (a2[i] + a3[i]) + a[i])
        return
    work[A1 + stage] = a
    c = h if stage == 2 else 0.5 * h
    kq = dq if stage == 0 else work[V2 + stage - 1]  # the velocity of the stage just taken
    work[QS] = q + c * kq
    work[VS] = dq + c * a
    work[V2 + stage] = work[VS]
    tau = work[TAU1] if stage == 2 else work[TAU_MID]
    work[TAU_NET] = tau - work[VISCOUS] * work[VS]


@numba.njit(cache=True)
def sliding_terms(M, C, g, viscous, coulomb, q, dq, q_ref, dq_ref, ddq_ref, lam):
    """``f`` of the sliding dynamics (6), ``(n,)`` [N m].

    ``M (q̈_ref + λ1 ė) + C (q̇_ref + λ1 e) + G + F(q̇)``, from the plant's ``M``, ``C``, ``G``.
    """
    n = q.size
    e = q_ref - q
    de = dq_ref - dq
    f = g + viscous * dq + coulomb * np.sign(dq)
    a = ddq_ref.copy()  # q̈_ref + λ1 ė
    w = dq_ref.copy()  # q̇_ref + λ1 e
    for i in range(n):
        for j in range(n):
            a[i] += lam[i, j] * de[j]
            w[i] += lam[i, j] * e[j]
    for i in range(n):
        for j in range(n):
            f[i] += M[i, j] * a[j] + C[i, j] * w[j]
    return f


@numba.njit(cache=True)
def _direct(M, v, hb, hf, w):
    """Solve :func:`friction_solve`'s problem exactly, from the sliding set and signs of ``w``.

    The joints held (``w_j = 0``) fixed, the others sliding their way: one linear solve. A
    sliding joint the solve turns round is held instead, a held joint whose push exceeds its
    friction slides (the worst first), and the solve repeats (at most ``2 n + 2`` times). True
    (and ``w`` replaced by the solution) where every condition of the optimum holds: the
    sliding joints keep their signs, the held ones need at most their friction.
    """
    n = v.size
    mv = M @ v
    sign = np.sign(w)
    for _ in range(2 * n + 2):
        count = 0
        for j in range(n):
            if sign[j] != 0.0:
                count += 1
        idx = np.empty(count, np.int64)
        k = 0
        for j in range(n):
            if sign[j] != 0.0:
                idx[k] = j
                k += 1
        new = np.zeros(n)
        if count:
            a = np.empty((count, count))
            b = np.empty(count)
            for r in range(count):
                i = idx[r]
                b[r] = mv[i] - hf[i] * sign[i]
                for c in range(count):
                    a[r, c] = M[i, idx[c]]
                a[r, r] += hb[i]
            x = np.linalg.solve(a, b)
            turned = False
            for r in range(count):
                if x[r] * sign[idx[r]] <= 0.0:
                    sign[idx[r]] = 0.0  # it would turn round: held
                    turned = True
                new[idx[r]] = x[r]
            if turned:
                continue
        push = mv - M @ new  # what the held joints' friction must take
        worst, over = -1, 0.0
        for j in range(n):
            excess = abs(push[j]) - hf[j] - 1e-12 * (abs(mv[j]) + hf[j])
            if sign[j] == 0.0 and excess > over:
                worst, over = j, excess
        if worst < 0:
            w[:] = new
            return True
        sign[worst] = np.sign(push[worst])  # pushed past its friction: it slides
    return False


@numba.njit(cache=True)
def friction_solve(M, v, hb, hf, w, impulse, sweeps=200, tol=1e-13):
    """The velocity after joint friction acts over one step: damping implicit, Coulomb a constraint.

    ``w = argmin_w ½ (w - v)ᵀ M (w - v) + Σ_j (½ hb_j w_j² + hf_j |w_j|)``, that is
    ``M (w - v) = -h (B w + F_c σ)`` with ``σ_j = sign(w_j)`` while joint ``j`` slides and
    ``σ_j ∈ [-1, 1]`` while it sticks (``w_j = 0``): friction stops a joint whose push is below
    it, instead of flipping sign every step, and stiff damping stays stable for any step.
    Coordinate descent finds which joints slide, and which way; a linear solve on that set then
    gives the exact optimum, checked against every condition of it.

    Args:
        M: ``(n, n)`` mass matrix, symmetric positive definite.
        v: ``(n,)`` velocity before the friction acts.
        hb: ``h b`` ``(n,)``: step times viscous friction [N m s²/rad].
        hf: ``h f_c`` ``(n,)``: step times Coulomb friction [N m s].
        w: ``(n,)`` out: the velocity after it.
        impulse: ``(n,)`` out: the Coulomb friction's impulse over the step, ``h F_c σ`` [N m s].
        sweeps: most sweeps of the coordinate descent.
        tol: the change in a sweep, relative to ``1 + max |w|``, below which it tries the
            solve (also tried every 8 sweeps).

    Returns:
        Whether ``w`` is the optimum (False: the sweeps ran out; ``w`` is their last iterate).
    """
    n = v.size
    w[:] = v
    done = False
    for sweep in range(sweeps):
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
        if change <= tol * (1.0 + np.max(np.abs(w))) or sweep % 8 == 7:
            if _direct(M, v, hb, hf, w):
                done = True
                break
    impulse[:] = M @ (v - w) - hb * w
    return done


@numba.njit(cache=True)
def friction_step(M, v, hb, hf, sweeps=200, tol=1e-13):
    """The velocity after :func:`friction_solve`'s step, ``(n,)`` (its report dropped)."""
    w = np.empty_like(v)
    impulse = np.empty_like(v)
    friction_solve(M, v, hb, hf, w, impulse, sweeps, tol)
    return w
