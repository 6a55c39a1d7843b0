"""The compiled inner loop of the actor–critic update (one call per controller step).

At ``K`` states with Bellman terms ``Φ`` ``(K, N)``, ``G`` ``(K, N, N)``, ``r`` ``(K,)`` it forms
``σ_k = Φ_k - G_k Ŵa`` and ``δ_k = Ŵcᵀ σ_k + r_k + ½ Ŵaᵀ G_k Ŵa``, then takes the step described
in :mod:`armrl.controllers.actor_critic`. Compiled with Numba (cached on disk after the first run):
a 1 kHz loop leaves no room for the Python overhead of a few dozen small NumPy calls.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def _forward(L, v):  # noqa: N803
    """Solve ``L x = v`` for lower-triangular ``L``."""
    n = v.size
    x = np.empty(n)
    for i in range(n):
        acc = v[i]
        for j in range(i):
            acc -= L[i, j] * x[j]
        x[i] = acc / L[i, i]
    return x


@numba.njit(cache=True)
def _backward_t(L, v):  # noqa: N803
    """Solve ``Lᵀ x = v`` for lower-triangular ``L``."""
    n = v.size
    x = np.empty(n)
    for i in range(n - 1, -1, -1):
        acc = v[i]
        for j in range(i + 1, n):
            acc -= L[j, i] * x[j]
        x[i] = acc / L[i, i]
    return x


@numba.njit(cache=True)
def _matvec(A, v):  # noqa: N803
    """``A v`` for any memory layout of ``A`` (``np.dot`` wants contiguous arrays)."""
    out = np.zeros(A.shape[0])
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            out[i] += A[i, j] * v[j]
    return out


@numba.njit(cache=True)
def _matmul(A, B):  # noqa: N803
    """``A B`` for any memory layout of ``A`` and ``B``."""
    out = np.zeros((A.shape[0], B.shape[1]))
    for i in range(A.shape[0]):
        for k in range(A.shape[1]):
            a = A[i, k]
            for j in range(B.shape[1]):
                out[i, j] += a * B[k, j]
    return out


@numba.njit(cache=True)
def _cholesky(A, L):  # noqa: N803
    """Lower Cholesky factor of ``A`` into ``L``; False if ``A`` is not positive definite."""
    n = A.shape[0]
    for j in range(n):
        acc = A[j, j]
        for k in range(j):
            acc -= L[j, k] * L[j, k]
        if acc <= 0.0:
            return False
        L[j, j] = np.sqrt(acc)
        for i in range(j + 1, n):
            acc = A[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / L[j, j]
        for i in range(j):
            L[i, j] = 0.0
    return True


@numba.njit(cache=True)
def bellman_errors(phi, G, r, Wc, Wa, rows):  # noqa: N803
    """``(σ (K, N), δ (K,), r + ½ Ŵaᵀ G Ŵa (K,))`` at the current weights.

    For the ``K`` states ``rows`` of the arrays.
    """
    K, N = rows.size, phi.shape[1]  # noqa: N806
    sigma = np.empty((K, N))
    delta = np.empty(K)
    rest = np.empty(K)
    for kk in range(K):
        k = rows[kk]
        quad = 0.0
        lin = 0.0
        for i in range(N):
            gw = 0.0
            for j in range(N):
                gw += G[k, i, j] * Wa[j]
            sigma[kk, i] = phi[k, i] - gw
            quad += gw * Wa[i]
            lin += sigma[kk, i] * Wc[i]
        rest[kk] = r[k] + 0.5 * quad
        delta[kk] = lin + rest[kk]
    return sigma, delta, rest


@numba.njit(cache=True)
def learn_step(
    phi,
    G,
    r,
    w,
    w_actor,
    Wc,
    Wa,
    gamma_inv,
    chol,
    gamma0_inv,  # noqa: N803
    dt,
    kc,
    nu,
    ka1,
    ka2,
    reset_bound,
    d,
    rows,
    pa,
    pb,
    margin,
    keep,
):
    """One step of the critic and actor laws; updates ``Wc``, ``Wa``, ``gamma_inv`` and ``chol``.

    The laws run in the coordinates ``w = W / d`` of the basis ``d ⊙ ψ`` (``d = 1``: the
    basis as given); ``Γ`` is that of ``w``. ``chol`` is the lower Cholesky factor of
    ``gamma_inv`` (``Γ⁻¹``). Only the states ``rows`` ``(K,)`` of the arrays take part.
    With ``margin > 0`` the actor's weights are then projected onto the half-spaces
    ``pa_k · Ŵa ≥ margin · pb_k`` of those states: there ``sᵀ û = -pa_k · Ŵa``, so the policy
    removes at least ``margin`` times the energy ``sᵀ R⁻¹ s`` that ``u* = -R⁻¹ s`` would.
    A covariance reset sets ``Γ⁻¹ ← keep Γ⁻¹ + Γ(0)⁻¹`` (``keep = 0``: the paper's ``Γ ← Γ(0)``).
    Returns ``(δ, reset, worst)``: the Bellman error at the state ``rows[0]`` before the step,
    whether ``Γ`` was reset, and the largest Bellman error relative to the running cost among the
    other rows. Where ``Γ⁻¹`` is no longer finite (a diverging run) it is set to NaN and ``δ`` is
    NaN: nothing here raises, the caller sees the NaN and stops the run.
    """
    K, N = rows.size, phi.shape[1]  # noqa: N806
    sigma, delta, rest = bellman_errors(phi, G, r, Wc, Wa, rows)
    for k in range(K):  # σ·W = (d ⊙ σ)·w
        for i in range(N):
            sigma[k, i] *= d[i]
    wc = Wc / d
    wa = Wa / d
    S = np.zeros((N, N))  # noqa: N806
    b = np.zeros(N)
    z = np.empty(N)
    for k in range(K):
        if w[rows[k]] == 0.0:
            continue
        zz = 0.0  # |L⁻¹ σ_k|² = σ_kᵀ Γ σ_k
        for i in range(N):
            acc = sigma[k, i]
            for j in range(i):
                acc -= chol[i, j] * z[j]
            z[i] = acc / chol[i, i]
            zz += z[i] * z[i]
        c = dt * kc * w[rows[k]] / (1.0 + nu * zz)
        for i in range(N):
            ci = c * sigma[k, i]
            b[i] += ci * rest[k]
            for j in range(i + 1):
                S[i, j] += ci * sigma[k, j]
    for i in range(N):
        for j in range(i):
            S[j, i] = S[i, j]
    frob = 0.0
    for i in range(N):
        for j in range(N):
            gamma_inv[i, j] += S[i, j]
            frob += gamma_inv[i, j] * gamma_inv[i, j]
    # ‖Γ⁻¹‖_F bounds λmax(Γ⁻¹) from above; λmax itself is computed only near the bound.
    if not np.isfinite(frob):  # diverged: return NaN for the caller to notice; raise nothing
        gamma_inv[:, :] = np.nan
        return np.nan, False, np.inf
    reset = (
        frob >= reset_bound * reset_bound and np.linalg.eigvalsh(gamma_inv)[N - 1] >= reset_bound
    )
    if reset:
        gamma_inv[:, :] = keep * gamma_inv + gamma0_inv
    if not _cholesky(gamma_inv, chol):
        reset = True
        gamma_inv[:, :] = gamma0_inv
        _cholesky(gamma_inv, chol)
    v = b.copy()
    for i in range(N):
        for j in range(N):
            v[i] += S[i, j] * wc[j]
    step = _backward_t(chol, _forward(chol, v))
    for i in range(N):
        wc[i] -= step[i]
    # Actor: d(Ŵa - Ŵc)/dt = -(ka2 I + ka1 Σ_k c_k G_k)(Ŵa - Ŵc), with the symmetric matrix
    # frozen over the step and integrated exactly (growth where c_k δ_k < 0 is kept, not damped).
    diff = (wa - wc) * np.exp(-ka2 * dt)
    if ka1 > 0.0:
        A = np.zeros((N, N))  # noqa: N806  (dt ka1 Σ_k c_k G_k)
        for k in range(K):
            if w_actor[rows[k]] == 0.0:
                continue
            ss = 0.0
            for i in range(N):
                ss += sigma[k, i] * sigma[k, i]
            scale = ka1 * dt * w_actor[rows[k]] * delta[k] / np.sqrt(1.0 + ss)
            g = G[rows[k]]
            for i in range(N):
                for j in range(N):
                    A[i, j] += scale * d[i] * g[i, j] * d[j]
        size = np.sum(A * A)
        if not np.isfinite(size):  # diverged: the weights become NaN and the caller stops
            diff[:] = np.nan
        elif size < 1e-4:  # exp(-A) by its series, to O(|A|³) < 2e-7
            y = _matvec(A, diff)
            diff = diff - y + 0.5 * _matvec(A, y)
        else:
            lam, V = np.linalg.eigh(A)  # noqa: N806
            diff = _matvec(V, np.exp(-lam) * _matvec(V.T, diff))
    wa = wc + diff
    if margin > 0.0:
        for _ in range(3):  # Kaczmarz sweeps over the violated half-spaces
            for k in range(K):
                row = rows[k]
                val = 0.0
                nn = 0.0
                for i in range(N):
                    ad = pa[row, i] * d[i]
                    val += ad * wa[i]
                    nn += ad * ad
                gap = margin * pb[row] - val
                if gap > 0.0 and nn > 0.0:
                    for i in range(N):
                        wa[i] += gap / nn * pa[row, i] * d[i]
    for i in range(N):
        Wc[i] = d[i] * wc[i]
        Wa[i] = d[i] * wa[i]
    worst = 0.0  # the largest |δ_k| / (r_k + ½ Ŵaᵀ G_k Ŵa) among the extrapolation rows
    for k in range(1, K):
        worst = max(worst, abs(delta[k]) / max(rest[k], 1e-300))
    return delta[0], reset, worst


@numba.njit(cache=True)
def measured_row(g, phi_drift, M_inv, R_inv, e, s, Q, Wa, phi, G, r, w, w_inside, half, pa, pb):  # noqa: N803
    """Write the Bellman terms of the measured state into row 0; return the actor's input.

    With ``g = ∂ψ/∂s`` ``(N, n)``: ``D = g M⁻¹``, ``G_0 = D R⁻¹ Dᵀ``, ``Φ_0 = phi_drift``,
    ``r_0 = ½ xᵀ Q x`` with ``x = [e, s]``, and ``û = -R⁻¹ Dᵀ Ŵa`` ``(n,)``. The state's weight
    ``w[0]`` is ``w_inside`` while ``|e_i| ≤ half[0]`` and ``|s_i| ≤ half[1]``, else 0. The
    projection terms of the row are ``pa_0 = D R⁻¹ s`` and ``pb_0 = sᵀ R⁻¹ s``.
    """
    N, n = g.shape  # noqa: N806
    inside = True
    for a in range(n):
        if abs(e[a]) > half[0] or abs(s[a]) > half[1]:
            inside = False
    w[0] = w_inside if inside else 0.0
    x = np.concatenate((e, s))
    D = _matmul(g, M_inv)  # noqa: N806
    DR = _matmul(D, R_inv)  # noqa: N806
    for i in range(N):
        phi[0, i] = phi_drift[i]
        for j in range(N):
            acc = 0.0
            for a in range(n):
                acc += DR[i, a] * D[j, a]
            G[0, i, j] = acc
    m = x.size
    acc = 0.0
    for i in range(m):
        for j in range(m):
            acc += x[i] * Q[i, j] * x[j]
    r[0] = 0.5 * acc
    for i in range(N):
        acc = 0.0
        for a in range(n):
            acc += DR[i, a] * s[a]
        pa[0, i] = acc
    pb[0] = np.dot(s, _matvec(R_inv, s))
    u = np.zeros(n)
    for a in range(n):
        for i in range(N):
            u[a] -= DR[i, a] * Wa[i]
    return u
