"""Quadratic monomials of ``x = [e, s]`` for any number of joints."""

from __future__ import annotations

import numpy as np

from armrl.control.basis.base import PAIRS, Point
from armrl.core.kinds import NoParameters


class QuadraticBasis(NoParameters):
    """``ψ = [x_a x_b for a ≤ b]`` with ``x = [e, s]``: ``N = 2n (2n + 1) / 2`` functions.

    It does not depend on the configuration, so it can represent ``½ sᵀ M s`` only where ``M`` is
    constant; elsewhere its best weights are an approximation.
    """

    kind = "quadratic"

    @classmethod
    def build(cls, params: dict, robot) -> QuadraticBasis:
        """The basis on the robot's joints."""
        return cls(robot.nv)

    def __init__(self, n: int):
        self.n = n
        self._a, self._b = np.triu_indices(2 * n)
        self.size = self._a.size
        # pair_terms, in the controller's step
        self.compiled = (PAIRS, np.array([self._a, self._b], dtype=np.int64), False)
        labels = [f"e{i + 1}" for i in range(n)] + [f"s{i + 1}" for i in range(n)]
        self.names = tuple(
            f"{labels[a]}^2" if a == b else f"{labels[a]} {labels[b]}"
            for a, b in zip(self._a, self._b, strict=True)
        )

    def values(self, p: Point) -> np.ndarray:
        """``ψ(X)``, ``(N,)``."""
        x = np.concatenate([p.e, p.s])
        return x[self._a] * x[self._b]

    def _jacobian_x(self, p: Point) -> np.ndarray:
        x = np.concatenate([p.e, p.s])
        jac = np.zeros((self.size, 2 * self.n))
        rows = np.arange(self.size)
        jac[rows, self._a] += x[self._b]
        jac[rows, self._b] += x[self._a]
        return jac

    def grad_s(self, p: Point) -> np.ndarray:
        """``∂ψ/∂s``, ``(N, n)``."""
        return self._jacobian_x(p)[:, self.n :]

    def rate(self, p: Point, de: np.ndarray, ds: np.ndarray) -> np.ndarray:
        """``dψ/dt`` along ``(ė, ṡ)``, ``(N,)``."""
        return self._jacobian_x(p) @ np.concatenate([de, ds])
