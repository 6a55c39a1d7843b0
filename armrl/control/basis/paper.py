"""The paper's basis (30) for a 2-DOF arm whose inertia depends on ``cos q2``."""

from __future__ import annotations

import numba
import numpy as np

from armrl.control.basis.base import PAPER, Point
from armrl.core.schema import Section, parse


class PaperBasis:
    """``ψ = [e1², e1 e2, e2², s1², s1² cos q2, s1 s2, s1 s2 cos q2, s2²]`` (paper eq. (30)).

    With ``q2 = q_ref2 - e2`` the joint angle, so ``d(cos q2)/dt = -sin q2 · q̇2``.
    """

    kind = "paper"
    size = 8
    compiled = (PAPER, np.zeros((2, 0), dtype=np.int64), False)  # paper_terms, in the step
    names = ("e1^2", "e1 e2", "e2^2", "s1^2", "s1^2 cos q2", "s1 s2", "s1 s2 cos q2", "s2^2")

    class Params(Section):
        """No keys of its own."""

    @classmethod
    def read(cls, rd, where: str, table: dict, robot) -> dict:
        """No keys; the robot must have two joints."""
        parse(cls.Params, table, rd.source, where)
        if robot.nv != 2:
            rd.fail(where, f"'paper' is the 2-DOF basis (30); this robot has {robot.nv} joints")
        return {}

    @classmethod
    def build(cls, params: dict, robot) -> PaperBasis:
        """The basis (it does not depend on the robot)."""
        return cls()

    def values(self, p: Point) -> np.ndarray:
        """``ψ(X)``, ``(8,)``."""
        e1, e2 = p.e
        s1, s2 = p.s
        c = np.cos(p.q[1])
        return np.array(
            [e1 * e1, e1 * e2, e2 * e2, s1 * s1, s1 * s1 * c, s1 * s2, s1 * s2 * c, s2 * s2]
        )

    def grad_s(self, p: Point) -> np.ndarray:
        """``∂ψ/∂s``, ``(8, 2)``."""
        s1, s2 = p.s.tolist()
        c = np.cos(p.q[1])
        return np.array(
            [
                [0.0, 0.0],
                [0.0, 0.0],
                [0.0, 0.0],
                [2 * s1, 0.0],
                [2 * s1 * c, 0.0],
                [s2, s1],
                [s2 * c, s1 * c],
                [0.0, 2 * s2],
            ]
        )

    def rate(self, p: Point, de: np.ndarray, ds: np.ndarray) -> np.ndarray:
        """``dψ/dt`` along ``(ė, ṡ, q̇)``, ``(8,)``."""
        e1, e2 = p.e.tolist()
        s1, s2 = p.s.tolist()
        de1, de2 = de.tolist()
        ds1, ds2 = ds.tolist()
        q2 = float(p.q[1])
        c, dc = np.cos(q2), -np.sin(q2) * float(p.dq[1])
        cross = ds1 * s2 + s1 * ds2
        return np.array(
            [
                2 * e1 * de1,
                de1 * e2 + e1 * de2,
                2 * e2 * de2,
                2 * s1 * ds1,
                2 * s1 * ds1 * c + s1 * s1 * dc,
                cross,
                cross * c + s1 * s2 * dc,
                2 * s2 * ds2,
            ]
        )


@numba.njit(cache=True)
def paper_terms(e, s, q, dq, de, ds, g, rate):
    """:meth:`PaperBasis.grad_s` into ``g`` ``(8, 2)`` and :meth:`PaperBasis.rate` into ``rate``."""
    e1, e2, s1, s2 = e[0], e[1], s[0], s[1]
    de1, de2, ds1, ds2 = de[0], de[1], ds[0], ds[1]
    c = np.cos(q[1])
    dc = -np.sin(q[1]) * dq[1]
    g[:, :] = 0.0
    g[3, 0] = 2 * s1
    g[4, 0] = 2 * s1 * c
    g[5, 0], g[5, 1] = s2, s1
    g[6, 0], g[6, 1] = s2 * c, s1 * c
    g[7, 1] = 2 * s2
    cross = ds1 * s2 + s1 * ds2
    rate[0] = 2 * e1 * de1
    rate[1] = de1 * e2 + e1 * de2
    rate[2] = 2 * e2 * de2
    rate[3] = 2 * s1 * ds1
    rate[4] = 2 * s1 * ds1 * c + s1 * s1 * dc
    rate[5] = cross
    rate[6] = cross * c + s1 * s2 * dc
    rate[7] = 2 * s2 * ds2
