"""Bases of products of pairs of ``x = [e, s]``, compiled for the controller's step.

The quadratic basis (``x_a x_b`` for all ``a ≤ b``) and the inertia basis (``e_i e_j`` and
``s_i s_j M_ij``) are both of this form: ``ψ_k = x_a x_b w_k`` with ``w_k = M_ij`` for an
inertia-weighted pair of s-entries (``a = n + i``, ``b = n + j``) and 1 otherwise.
"""

from __future__ import annotations

import numba


@numba.njit(cache=True)
def pair_terms(e, s, de, ds, M, C, pairs, weighted, g, rate):
    """``∂ψ/∂s`` into ``g`` ``(N, n)`` and ``dψ/dt`` into ``rate`` ``(N,)``.

    ``pairs`` ``(2, N)``: the indices ``(a, b)`` into ``x = [e, s]`` of each function; with
    ``weighted`` the s-s pairs carry ``M_ij`` (whose rate is ``Ṁ_ij = C_ij + C_ji``).
    """
    n = e.size
    g[:, :] = 0.0
    for k in range(pairs.shape[1]):
        a, b = pairs[0, k], pairs[1, k]
        xa = e[a] if a < n else s[a - n]
        xb = e[b] if b < n else s[b - n]
        dxa = de[a] if a < n else ds[a - n]
        dxb = de[b] if b < n else ds[b - n]
        w, dw = 1.0, 0.0
        if weighted and a >= n and b >= n:
            i, j = a - n, b - n
            w, dw = M[i, j], C[i, j] + C[j, i]
        rate[k] = (dxa * xb + xa * dxb) * w + xa * xb * dw
        if a >= n:
            g[k, a - n] += xb * w
        if b >= n:
            g[k, b - n] += xa * w
