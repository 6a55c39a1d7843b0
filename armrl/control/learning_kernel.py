"""The compiled inner loop of the actor–critic update (one call per controller step).

At ``K`` states with Bellman terms ``Φ`` ``(K, N)``, ``F`` ``(K, N, n)`` (``G_k = F_k F_kᵀ``, a
matrix of rank ``n`` kept as its factor: ``n / N`` of the memory and of the work) and ``r``
``(K,)`` it forms ``σ_k = Φ_k - F_k (F_kᵀ Ŵa)`` and ``δ_k = Ŵcᵀ σ_k + r_k + ½ |F_kᵀ Ŵa|²``, then
takes the step described in :mod:`armrl.control.actor_critic`. Compiled with Numba (cached
on disk after the first run): a 1 kHz loop leaves no room for the Python overhead of a few dozen
small NumPy calls. The loops are ordered so that the innermost one runs along contiguous memory
without a reduction, which the compiler vectorises; the factorisation of ``Γ⁻¹`` is LAPACK's.
"""

from __future__ import annotations

import numba
import numpy as np

#: Floating-point freedoms of the compiled loops: sums may be reordered (so that they
#: vectorise) and multiply-adds fused; NaN and infinity keep their meaning (a diverging run is
#: detected by them).
FAST = {"reassoc", "contract", "nsz", "arcp"}
#: Rows of ``Γ⁻¹``'s factor a forward substitution takes at a time (the rest is a BLAS product).
BLOCK = 16


@numba.njit(cache=True, fastmath=FAST)
def _forward(L, v):
    """Solve ``L x = v`` for lower-triangular ``L``."""
    n = v.size
    x = np.empty(n)
    for i in range(n):
        acc = v[i]
        for j in range(i):
            acc -= L[i, j] * x[j]
        x[i] = acc / L[i, i]
    return x


@numba.njit(cache=True, fastmath=FAST)
def _backward_t(L, v):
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
def _matvec(A, v):
    """``A v`` for any memory layout of ``A`` (``np.dot`` wants contiguous arrays)."""
    out = np.zeros(A.shape[0])
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            out[i] += A[i, j] * v[j]
    return out


@numba.njit(cache=True)
def _factor(gamma_inv, chol):
    """Lower Cholesky factor of ``gamma_inv`` into ``chol``; False if not positive definite."""
    for i in range(gamma_inv.shape[0]):
        if not gamma_inv[i, i] > 0.0:
            return False
    try:
        chol[:, :] = np.linalg.cholesky(gamma_inv)
    except Exception:
        return False
    return True


@numba.njit(cache=True, fastmath=FAST)
def _actor_times(Ft, rows, coef, d, v):
    """``A v`` for ``A = Σ_k coef_k (d ⊙ F_k)(d ⊙ F_k)ᵀ``, from the factors, ``(N,)``."""
    N, n = v.size, Ft.shape[1]
    out = np.zeros(N)
    for k in range(rows.size):
        if coef[k] == 0.0:
            continue
        for a in range(n):
            f = Ft[rows[k], a]
            acc = 0.0
            for i in range(N):
                acc += d[i] * f[i] * v[i]
            acc *= coef[k]
            for i in range(N):
                out[i] += acc * d[i] * f[i]
    return out


@numba.njit(cache=True)
def factor_norms(Ft, d, norms):
    """``‖d ⊙ F_k‖²_F`` of each state into ``norms`` ``(K,)``, for ``Ft`` ``(K, n, N)``."""
    for k in range(Ft.shape[0]):
        acc = 0.0
        for a in range(Ft.shape[1]):
            for i in range(Ft.shape[2]):
                acc += (d[i] * Ft[k, a, i]) ** 2
        norms[k] = acc


@numba.njit(cache=True, fastmath=FAST)
def bellman_errors(phi, Ft, r, Wc, Wa, rows, d=None):
    """``(σ (K, N), δ (K,), r + ½ Ŵaᵀ G Ŵa (K,))`` at the current weights.

    For the ``K`` states ``rows`` of the arrays; ``Ft`` ``(·, n, N)`` holds the factors
    transposed: ``G_k = Ft_kᵀ Ft_k``. With a scale ``d`` ``(N,)`` the ``σ`` returned is
    ``d ⊙ σ`` (what the learning laws take), in the same pass.
    """
    K, N, n = rows.size, phi.shape[1], Ft.shape[1]
    sigma = np.empty((K, N))
    delta = np.empty(K)
    rest = np.empty(K)
    for kk in range(K):
        k = rows[kk]
        sig = sigma[kk]
        sig[:] = phi[k]
        quad = 0.0
        for a in range(n):
            f = Ft[k, a]
            fw = 0.0  # (Ft_k Ŵa)_a
            for i in range(N):
                fw += f[i] * Wa[i]
            quad += fw * fw
            for i in range(N):
                sig[i] -= f[i] * fw
        lin = 0.0
        for i in range(N):
            lin += sig[i] * Wc[i]
        if d is not None:
            for i in range(N):
                sig[i] *= d[i]
        rest[kk] = r[k] + 0.5 * quad
        delta[kk] = lin + rest[kk]
    return sigma, delta, rest


@numba.njit(cache=True, fastmath=FAST)
def learn_step(phi, Ft, r, w, w_actor, rows, pa, pb, norms, weights, gammas, gains, dt):
    """One step of the critic and actor laws; updates the weights and ``Γ⁻¹`` in place.

    Args:
        phi: ``Φ`` of the states, ``(·, N)``.
        Ft: the factors of their ``G``, transposed, ``(·, n, N)``: ``G_k = Ft_kᵀ Ft_k``.
        r: their running costs ``(·,)``.
        w: weight of each state in the critic law ``(·,)``.
        w_actor: weight of each state in the actor's gradient term ``(·,)``.
        rows: the states ``(K,)`` that take part in this step; the first one's error is returned.
        pa: ``D R⁻¹ s`` of the states ``(·, N)`` (projection).
        pb: ``sᵀ R⁻¹ s`` of the states ``(·,)`` (projection).
        norms: ``‖d ⊙ F_k‖²_F`` of the states ``(·,)`` (:func:`factor_norms`; they bound the
            actor's matrix).
        weights: ``(3, N)``: rows ``Ŵc``, ``Ŵa`` and the scale ``d``.
        gammas: ``(3, N, N)``: ``Γ⁻¹``, its lower Cholesky factor, and ``Γ(0)⁻¹``.
        gains: ``(kc, ν, ka1, ka2, 1/φ1, margin, keep)``.
        dt: the step [s].

    The laws run in the coordinates ``w = W / d`` of the basis ``d ⊙ ψ`` (``d = 1``: the
    basis as given); ``Γ`` is that of ``w``. With ``margin > 0`` the actor's weights are then
    projected onto the half-spaces ``pa_k · Ŵa ≥ margin · pb_k`` of those states: there
    ``sᵀ û = -pa_k · Ŵa``, so the policy removes at least ``margin`` times the energy
    ``sᵀ R⁻¹ s`` that ``u* = -R⁻¹ s`` would. A covariance reset sets
    ``Γ⁻¹ ← keep Γ⁻¹ + Γ(0)⁻¹`` (``keep = 0``: the paper's ``Γ ← Γ(0)``).
    Returns ``(δ, reset, worst)``: the Bellman error at the state ``rows[0]`` before the step,
    whether ``Γ`` was reset, and the largest Bellman error relative to the running cost among the
    other rows. Where ``Γ⁻¹`` is no longer finite (a diverging run) it is set to NaN and ``δ`` is
    NaN: nothing here raises, the caller sees the NaN and stops the run.
    """
    kc, nu, ka1, ka2, reset_bound, margin, keep = (
        gains[0], gains[1], gains[2], gains[3], gains[4], gains[5], gains[6]
    )  # fmt: skip
    Wc, Wa, d = weights[0], weights[1], weights[2]
    gamma_inv, chol, gamma0_inv = gammas[0], gammas[1], gammas[2]
    K, N, n = rows.size, phi.shape[1], Ft.shape[1]
    sigma, delta, rest = bellman_errors(phi, Ft, r, Wc, Wa, rows, d)
    wc = Wc / d
    wa = Wa / d
    # Z = L⁻¹ Σᵀ (N, K), so that |Z[:, k]|² = σ_kᵀ Γ σ_k: forward substitution by blocks of
    # rows, what the earlier blocks contribute as one BLAS product; in a block the inner loop
    # runs along the K states.
    Z = np.empty((N, K))
    for i0 in range(0, N, BLOCK):
        i1 = min(i0 + BLOCK, N)
        for i in range(i0, i1):
            for k in range(K):
                Z[i, k] = sigma[k, i]
        if i0 > 0:
            Z[i0:i1] -= np.dot(np.ascontiguousarray(chol[i0:i1, :i0]), Z[:i0])
        for i in range(i0, i1):
            for j in range(i0, i):
                lij = chol[i, j]
                for k in range(K):
                    Z[i, k] -= lij * Z[j, k]
            inv = 1.0 / chol[i, i]
            for k in range(K):
                Z[i, k] *= inv
    zz = np.zeros(K)
    for i in range(N):
        for k in range(K):
            zz[k] += Z[i, k] * Z[i, k]
    # Y_k = √c_k σ_k with c_k = dt kc w_k / (1 + ν σ_kᵀ Γ σ_k): S = Yᵀ Y, b = Yᵀ (√c ⊙ rest)
    Y = np.zeros((K, N))
    y = np.zeros(K)
    for k in range(K):
        c = dt * kc * w[rows[k]] / (1.0 + nu * zz[k])
        root = np.sqrt(c)
        y[k] = root * rest[k]
        for i in range(N):
            Y[k, i] = root * sigma[k, i]
    S = np.dot(Y.T, Y)
    for i in range(N):  # exactly symmetric, whatever order BLAS summed in
        for j in range(i):
            S[j, i] = S[i, j]
    b = np.zeros(N)
    for k in range(K):
        for i in range(N):
            b[i] += Y[k, i] * y[k]
    frob = 0.0
    for i in range(N):
        for j in range(N):
            gamma_inv[i, j] += S[i, j]
            frob += gamma_inv[i, j] * gamma_inv[i, j]
    if not np.isfinite(frob):  # diverged: return NaN for the caller to notice; raise nothing
        gamma_inv[:, :] = np.nan
        return np.nan, False, np.inf
    # Reset where λmax(Γ⁻¹) reaches the bound. ‖Γ⁻¹‖_F bounds λmax from above; only near the
    # bound is it decided, by whether bound·I - Γ⁻¹ has a Cholesky factor (a third of the cost
    # of the eigenvalues).
    reset = False
    if frob >= reset_bound * reset_bound:
        margin_matrix = -gamma_inv.copy()
        for i in range(N):
            margin_matrix[i, i] += reset_bound
        reset = not _factor(margin_matrix, np.empty((N, N)))
    if reset:
        gamma_inv[:, :] = keep * gamma_inv + gamma0_inv
    if not _factor(gamma_inv, chol):
        reset = True
        gamma_inv[:, :] = gamma0_inv
        _factor(gamma_inv, chol)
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
    if ka1 > 0.0:  # A = dt ka1 Σ_k c_k (d ⊙ G_k ⊙ d), with c_k = w_k δ_k / √(1 + |σ_k|²)
        coef = np.zeros(K)
        bound = 0.0  # ‖A‖_F ≤ Σ_k |coef_k| ‖d ⊙ F_k‖²_F
        for k in range(K):
            if w_actor[rows[k]] == 0.0:
                continue
            ss = 0.0
            for i in range(N):
                ss += sigma[k, i] * sigma[k, i]
            coef[k] = ka1 * dt * w_actor[rows[k]] * delta[k] / np.sqrt(1.0 + ss)
            bound += abs(coef[k]) * norms[rows[k]]
        if not np.isfinite(bound):  # diverged: the weights become NaN and the caller stops
            diff[:] = np.nan
        elif bound < 1e-8:  # exp(-A) = I - A to within |A|² / 2 < 5e-17: below rounding
            if bound > 0.0:
                diff = diff - _actor_times(Ft, rows, coef, d, diff)
        elif bound * bound < 1e-4:  # exp(-A) by its series, to O(|A|³) < 2e-7
            y2 = _actor_times(Ft, rows, coef, d, diff)
            diff = diff - y2 + 0.5 * _actor_times(Ft, rows, coef, d, y2)
        else:
            A = np.zeros((N, N))
            dF = np.empty(N)
            for k in range(K):
                for a in range(n):
                    for i in range(N):
                        dF[i] = d[i] * Ft[rows[k], a, i]
                    for i in range(N):
                        c = coef[k] * dF[i]
                        for j in range(N):
                            A[i, j] += c * dF[j]
            if np.sum(A * A) < 1e-4:  # the bound was loose: still the series
                y2 = _matvec(A, diff)
                diff = diff - y2 + 0.5 * _matvec(A, y2)
            else:
                lam, V = np.linalg.eigh(A)
                diff = _matvec(V, np.exp(-lam) * _matvec(V.T, diff))
    wa = wc + diff
    if margin > 0.0:
        for _ in range(3):  # Kaczmarz sweeps over the violated half-spaces
            violated = False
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
                    violated = True
                    for i in range(N):
                        wa[i] += gap / nn * pa[row, i] * d[i]
            if not violated:  # the next sweep would change nothing
                break
    for i in range(N):
        Wc[i] = d[i] * wc[i]
        Wa[i] = d[i] * wa[i]
    worst = 0.0  # the largest |δ_k| / (r_k + ½ Ŵaᵀ G_k Ŵa) among the extrapolation rows
    for k in range(1, K):
        worst = max(worst, abs(delta[k]) / max(rest[k], 1e-300))
    return delta[0], reset, worst
