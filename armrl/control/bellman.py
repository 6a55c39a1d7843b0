"""The Bellman (HJB) error of the nominal error system, split into what stays fixed per state.

At a state ``X`` with the controller's model, the nominal system (11) is ``Ẋ = A(X) + B(X) u`` with
``ė = -λ1 e + s``, ``ṡ = M⁻¹(-C s + u)``. For a basis ``ψ``, write
``Φ = ∇ψ A`` ``(N,)``, ``D = ∂ψ/∂s M⁻¹`` ``(N, n)``, ``G = D R⁻¹ Dᵀ`` ``(N, N)`` and
``r = ½ xᵀ Q x``. Then the actor's policy and the Bellman error (20) are

    û = -R⁻¹ Dᵀ Ŵa,   σ = Φ + D û = Φ - G Ŵa,   δ = Ŵcᵀ σ + r + ½ Ŵaᵀ G Ŵa.

``Φ``, ``G``, ``r`` depend on the state only, so for a fixed set of extrapolation states they are
computed once (:class:`BellmanTerms`), and every step costs a few tensor contractions. ``G`` has
rank ``n``: it is kept as its factor ``F = D Rf`` ``(N, n)``, ``G = F Fᵀ`` with ``R⁻¹ = Rf Rfᵀ``,
which for a basis of ``N ≫ n`` functions is ``n / N`` of the memory and of the work.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armrl.control.basis.base import Basis, Point


@dataclass(frozen=True)
class BellmanTerms:
    """Per-state terms of the Bellman error for ``K`` states.

    Attributes:
        phi: ``Φ = ∇ψ A``, ``(K, N)``.
        D: ``∂ψ/∂s M⁻¹``, ``(K, N, n)``.
        F: ``D Rf``, ``(K, N, n)``: ``G = D R⁻¹ Dᵀ = F Fᵀ``.
        r: ``½ xᵀ Q x``, ``(K,)``.
        x: ``[e, s]`` of each state, ``(K, 2n)``.
        values: ``ψ`` at each state, ``(K, N)``.
        pa: ``D R⁻¹ s`` at each state, ``(K, N)``: ``sᵀ û = -pa · Ŵa``.
        pb: ``sᵀ R⁻¹ s`` at each state, ``(K,)``.
    """

    phi: np.ndarray
    D: np.ndarray
    F: np.ndarray
    r: np.ndarray
    x: np.ndarray
    values: np.ndarray
    pa: np.ndarray | None = None
    pb: np.ndarray | None = None

    @property
    def G(self) -> np.ndarray:
        """``G = F Fᵀ`` ``(K, N, N)``, dense (for inspection; the laws use ``F``)."""
        return np.einsum("kNi,kMi->kNM", self.F, self.F)

    def policy(self, Wa: np.ndarray, R_inv: np.ndarray) -> np.ndarray:
        """``û = -R⁻¹ Dᵀ Ŵa`` at each state, ``(K, n)``."""
        return -np.einsum("ij,kNj,N->ki", R_inv, self.D, Wa)

    def best_fit(self, start: np.ndarray) -> np.ndarray:
        """The weights ``W = Wc = Wa`` that minimise ``Σ δ²`` over these states, ``(N,)``.

        ``δ(W) = Φ W - ½ Wᵀ G W + r`` is quadratic in ``W``; a trust-region least-squares search
        (SciPy) from ``start`` finds the nearest minimum. Where the exact value function lies in
        the basis, it is that function's weights and ``δ = 0``.
        """
        from scipy.optimize import least_squares

        def residual(w):
            return self.errors(w, w)[1]

        def jacobian(w):
            return self.phi - self._g_times(w)

        fit = least_squares(residual, start, jac=jacobian, xtol=1e-15, ftol=1e-15, gtol=1e-15)
        return fit.x

    def running(self, Wa: np.ndarray) -> np.ndarray:
        """The running cost ``r + ½ ûᵀ R û`` of the actor's policy at each state, ``(K,)``."""
        FWa = np.einsum("kNi,N->ki", self.F, Wa)
        return self.r + 0.5 * np.einsum("ki,ki->k", FWa, FWa)

    def errors(self, Wc: np.ndarray, Wa: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(σ (K, N), δ (K,))`` for critic weights ``Wc`` and actor weights ``Wa``."""
        FWa = np.einsum("kNi,N->ki", self.F, Wa)
        sigma = self.phi - np.einsum("kNi,ki->kN", self.F, FWa)
        delta = sigma @ Wc + self.r + 0.5 * np.einsum("ki,ki->k", FWa, FWa)
        return sigma, delta

    def _g_times(self, W: np.ndarray) -> np.ndarray:
        """``G_k W`` at each state, ``(K, N)``."""
        return np.einsum("kNi,ki->kN", self.F, np.einsum("kNi,N->ki", self.F, W))


def bellman_terms(
    basis: Basis,
    points: list[Point],
    lambda1: np.ndarray,
    Q: np.ndarray,
    R_inv: np.ndarray,
) -> BellmanTerms:
    """Compute :class:`BellmanTerms` at ``points`` with the nominal dynamics of the controller."""
    phi, D, r, x, values = [], [], [], [], []
    for p in points:
        M_inv = np.linalg.inv(p.M)
        de = -lambda1 @ p.e + p.s
        ds0 = -M_inv @ (p.C @ p.s)
        phi.append(basis.rate(p, de, ds0))
        D.append(basis.grad_s(p) @ M_inv)
        xi = np.concatenate([p.e, p.s])
        r.append(0.5 * xi @ Q @ xi)
        x.append(xi)
        values.append(basis.values(p))
    D = np.array(D)
    F = D @ np.linalg.cholesky(R_inv)
    s = np.array([p.s for p in points])
    pa = np.einsum("kNi,ij,kj->kN", D, R_inv, s)
    pb = np.einsum("ki,ij,kj->k", s, R_inv, s)
    return BellmanTerms(
        phi=np.array(phi),
        D=D,
        F=F,
        r=np.array(r),
        x=np.array(x),
        values=np.array(values),
        pa=pa,
        pb=pb,
    )
