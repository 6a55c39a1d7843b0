"""The inertia-weighted basis, in which ``V* = eᵀ P e + ½ sᵀ M(q) s`` is exact for any robot."""

from __future__ import annotations

import numpy as np

from armrl.control.basis.base import PAIRS, Point
from armrl.core.kinds import NoParameters
from armrl.robot.model import joint_ranges


class InertiaBasis(NoParameters):
    """``ψ = [e_i e_j (i ≤ j), s_i s_j M_ij(q) ((i, j) in pairs)]``.

    With all pairs ``N = n (n + 1)``. Exact weights for ``V* = eᵀ P e + ½ sᵀ M s`` are ``P_ii``
    and ``2 P_ij`` on the e-block, ``½`` on the diagonal and ``1`` off it on the s-block
    (:meth:`exact_weights`). The time derivative of ``s_i s_j M_ij`` needs only ``Ṁ = C + Cᵀ``.

    Args:
        n: number of joints.
        pairs: the ``(i, j)``, ``i ≤ j`` (0-based), of the s-terms; default all. Pairs whose
            ``M_ij`` is zero at every configuration (:meth:`for_robot` finds them) give a
            function that is identically zero, whose weight nothing can identify.
    """

    kind = "inertia"

    @classmethod
    def build(cls, params: dict, robot) -> InertiaBasis:
        """:meth:`for_robot`."""
        return cls.for_robot(robot)

    def __init__(self, n: int, pairs: list[tuple[int, int]] | None = None):
        self.n = n
        self._ei, self._ej = np.triu_indices(n)
        if pairs is None:
            self._si, self._sj = self._ei.copy(), self._ej.copy()
        else:
            self._si = np.array([i for i, _ in pairs], dtype=int)
            self._sj = np.array([j for _, j in pairs], dtype=int)
        self._me, self._ms = self._ei.size, self._si.size
        self.size = self._me + self._ms
        pairs = [np.concatenate([self._ei, n + self._si]), np.concatenate([self._ej, n + self._sj])]
        # pair_terms with the s-s pairs weighted by M_ij, in the controller's step
        self.compiled = (PAIRS, np.array(pairs, dtype=np.int64), True)
        self.names = tuple(
            f"e{i + 1} e{j + 1}" for i, j in zip(self._ei, self._ej, strict=True)
        ) + tuple(
            f"s{i + 1} s{j + 1} M{i + 1}{j + 1}" for i, j in zip(self._si, self._sj, strict=True)
        )

    @classmethod
    def for_robot(cls, robot, samples: int = 32, seed: int = 0) -> InertiaBasis:
        """The basis without the s-terms whose ``M_ij`` vanishes at ``samples`` configurations."""
        rng = np.random.default_rng(seed)
        lo, hi = joint_ranges(robot)  # a prismatic joint's own [m]; a revolute one within a turn
        turn = np.array([not u.prismatic for u in robot.units])
        lo = np.where(turn, np.clip(robot.lower, -np.pi, np.pi), lo)
        hi = np.where(turn, np.clip(robot.upper, -np.pi, np.pi), hi)
        peak = np.zeros((robot.nv, robot.nv))
        for _ in range(samples):
            peak = np.maximum(peak, np.abs(robot.mass_matrix(rng.uniform(lo, hi))))
        i, j = np.triu_indices(robot.nv)
        keep = peak[i, j] > 1e-12 * peak.max()
        return cls(robot.nv, list(zip(i[keep].tolist(), j[keep].tolist(), strict=True)))

    def exact_weights(self, P: np.ndarray) -> np.ndarray:
        """Weights of ``eᵀ P e + ½ sᵀ M s`` in this basis, ``(N,)``."""
        we = np.where(self._ei != self._ej, 2.0, 1.0) * P[self._ei, self._ej]
        ws = np.where(self._si != self._sj, 1.0, 0.5)
        return np.concatenate([we, ws])

    def values(self, p: Point) -> np.ndarray:
        """``ψ(X)``, ``(N,)``."""
        si, sj = self._si, self._sj
        return np.concatenate([p.e[self._ei] * p.e[self._ej], p.s[si] * p.s[sj] * p.M[si, sj]])

    def grad_s(self, p: Point) -> np.ndarray:
        """``∂ψ/∂s``, ``(N, n)``."""
        si, sj = self._si, self._sj
        g = np.zeros((self.size, self.n))
        rows = self._me + np.arange(self._ms)
        mij = p.M[si, sj]
        g[rows, si] += p.s[sj] * mij
        g[rows, sj] += p.s[si] * mij
        return g

    def rate(self, p: Point, de: np.ndarray, ds: np.ndarray) -> np.ndarray:
        """``dψ/dt`` along ``(ė, ṡ, q̇)``, ``(N,)``."""
        ei, ej, si, sj = self._ei, self._ej, self._si, self._sj
        e_part = de[ei] * p.e[ej] + p.e[ei] * de[ej]
        M_dot = p.M_dot
        s_part = (ds[si] * p.s[sj] + p.s[si] * ds[sj]) * p.M[si, sj] + p.s[si] * p.s[sj] * M_dot[
            si, sj
        ]
        return np.concatenate([e_part, s_part])
