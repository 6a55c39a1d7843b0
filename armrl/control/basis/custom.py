"""A user's basis, given as callables of the augmented state."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from armrl.control.basis.base import Point


class CustomBasis:
    """``ψ = psi(X)`` with ``X = [e, s, q_ref, q̇_ref]`` ``(4n,)``, from a user's callable.

    Args:
        psi: ``X -> (N,)``.
        n: number of joints.
        jacobian: ``X -> (N, 4n)``, ``∂ψ/∂X``. Where None, central finite differences with step
            ``fd_step`` are used.
        names: labels of the N functions.
        fd_step: finite-difference step, in the units of X.
    """

    def __init__(
        self,
        psi: Callable[[np.ndarray], np.ndarray],
        n: int,
        jacobian: Callable[[np.ndarray], np.ndarray] | None = None,
        names: tuple[str, ...] | None = None,
        fd_step: float = 1e-6,
    ):
        self.n = n
        self._psi = psi
        self._jacobian = jacobian
        self._h = fd_step
        probe = np.asarray(psi(np.zeros(4 * n)), float)
        if probe.ndim != 1:
            raise ValueError(f"psi(X) must return a 1-D array, got shape {probe.shape}")
        self.size = probe.size
        self.names = names or tuple(f"psi{k + 1}" for k in range(self.size))

    def jacobian(self, X: np.ndarray) -> np.ndarray:
        """``∂ψ/∂X``, ``(N, 4n)``."""
        if self._jacobian is not None:
            return np.asarray(self._jacobian(X), float)
        cols = []
        for k in range(X.size):
            dx = np.zeros_like(X)
            dx[k] = self._h
            cols.append(
                (np.asarray(self._psi(X + dx)) - np.asarray(self._psi(X - dx))) / (2 * self._h)
            )
        return np.stack(cols, axis=1)

    def values(self, p: Point) -> np.ndarray:
        """``ψ(X)``, ``(N,)``."""
        return np.asarray(self._psi(p.X), float)

    def grad_s(self, p: Point) -> np.ndarray:
        """``∂ψ/∂s``, ``(N, n)``."""
        return self.jacobian(p.X)[:, self.n : 2 * self.n]

    def rate(self, p: Point, de: np.ndarray, ds: np.ndarray) -> np.ndarray:
        """``∇ψ Ẋ`` with ``Ẋ = [ė, ṡ, q̇_ref, q̈_ref]``, ``(N,)``."""
        return self.jacobian(p.X) @ np.concatenate([de, ds, p.dq_ref, p.ddq_ref])
