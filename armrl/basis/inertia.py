"""The inertia-weighted basis, in which ``V* = eᵀ P e + ½ sᵀ M(q) s`` is exact for any robot."""

from __future__ import annotations

import numpy as np

from armrl.basis.base import Point


class InertiaBasis:
    """``ψ = [e_i e_j (i ≤ j), s_i s_j M_ij(q) (i ≤ j)]``: ``N = n (n + 1)`` functions.

    Exact weights for ``V* = eᵀ P e + ½ sᵀ M s`` are ``P_ii`` and ``2 P_ij`` on the e-block, ``½``
    on the diagonal and ``1`` off it on the s-block (:meth:`exact_weights`). The time derivative of
    ``s_i s_j M_ij`` needs only ``Ṁ = C + Cᵀ``.
    """

    def __init__(self, n: int):
        self.n = n
        self._i, self._j = np.triu_indices(n)
        self._m = self._i.size
        self.size = 2 * self._m
        pairs = list(zip(self._i + 1, self._j + 1, strict=True))
        self.names = tuple(f"e{i} e{j}" for i, j in pairs) + tuple(
            f"s{i} s{j} M{i}{j}" for i, j in pairs
        )

    def exact_weights(self, P: np.ndarray) -> np.ndarray:  # noqa: N803
        """Weights of ``eᵀ P e + ½ sᵀ M s`` in this basis, ``(N,)``."""
        off = self._i != self._j
        we = np.where(off, 2.0, 1.0) * P[self._i, self._j]
        ws = np.where(off, 1.0, 0.5)
        return np.concatenate([we, ws])

    def values(self, p: Point) -> np.ndarray:
        """``ψ(X)``, ``(N,)``."""
        i, j = self._i, self._j
        return np.concatenate([p.e[i] * p.e[j], p.s[i] * p.s[j] * p.M[i, j]])

    def grad_s(self, p: Point) -> np.ndarray:
        """``∂ψ/∂s``, ``(N, n)``."""
        i, j = self._i, self._j
        g = np.zeros((self.size, self.n))
        rows = self._m + np.arange(self._m)
        mij = p.M[i, j]
        g[rows, i] += p.s[j] * mij
        g[rows, j] += p.s[i] * mij
        return g

    def rate(self, p: Point, de: np.ndarray, ds: np.ndarray) -> np.ndarray:
        """``dψ/dt`` along ``(ė, ṡ, q̇)``, ``(N,)``."""
        i, j = self._i, self._j
        e_part = de[i] * p.e[j] + p.e[i] * de[j]
        s_part = (ds[i] * p.s[j] + p.s[i] * ds[j]) * p.M[i, j] + p.s[i] * p.s[j] * p.M_dot[i, j]
        return np.concatenate([e_part, s_part])
