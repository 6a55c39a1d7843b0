"""RISE: robust integral of the sign of the error, the paper's eqs. (25)–(27).

It estimates ``f + d`` of the sliding dynamics ``M ṡ = -C s - τ + f + d`` from ``s`` alone:
``ε̂ = (Ks + I)(s - s(0)) + ρ`` with ``ρ̇ = (Ks + I) Λ2 s + Γ1 sgn(s)``, all gains diagonal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RiseGains:
    """Diagonal RISE gains, each ``(n,)``.

    Attributes:
        ks: ``Ks`` (dimensionless).
        lambda2: ``Λ2`` [1/s].
        gamma1: ``Γ1`` [N m].
    """

    ks: np.ndarray
    lambda2: np.ndarray
    gamma1: np.ndarray


def gain_condition(gains: RiseGains, zeta1: float, zeta2: float) -> dict:
    """Evaluate the sufficient condition (27), ``γ1j > ζ1 + ζ2 / λ2j``, for every joint.

    Args:
        gains: the RISE gains.
        zeta1: bound on the disturbance-and-model residual [N m].
        zeta2: bound on its time derivative [N m/s].

    Returns:
        ``{"zeta1", "zeta2", "gamma1", "required", "holds"}``: per-joint lists and a bool.
    """
    required = zeta1 + zeta2 / gains.lambda2
    return {
        "zeta1": float(zeta1),
        "zeta2": float(zeta2),
        "gamma1": gains.gamma1.tolist(),
        "required": required.tolist(),
        "holds": bool(np.all(gains.gamma1 > required)),
    }


class Rise:
    """The RISE estimator, integrated at the controller's rate (explicit Euler on ``ρ``)."""

    def __init__(self, gains: RiseGains):
        self.gains = gains
        self._k1 = gains.ks + 1.0
        self._k1_lambda2 = self._k1 * gains.lambda2
        self._dt = self._a = self._b = None
        self.reset()

    def reset(self) -> None:
        """Forget ``s(0)`` and ``ρ``: the next call starts the estimator afresh."""
        self._s0: np.ndarray | None = None
        self.rho: np.ndarray | None = None

    def hold(self, joints: np.ndarray) -> None:
        """Undo the last step of ``ρ`` on ``joints`` (a mask).

        Conditional integration: the integral does not wind up while those joints saturate.
        """
        self.rho = np.where(joints, self._rho_before, self.rho)

    def estimate(self, s: np.ndarray, dt: float, k1: np.ndarray | None = None) -> np.ndarray:
        """Return ``ε̂`` ``(n,)`` for the current ``s``, then advance ``ρ`` by ``dt`` [s].

        ``k1`` ``(n, n)``: ``Ks + I`` for this step where the gain is scheduled, a matrix (None:
        the constant diagonal ``gains.ks + 1``).
        """
        if self._s0 is None:
            self._s0 = s.copy()
            self.rho = np.zeros_like(s)
        if dt != self._dt:  # dt-scaled gains, reused while dt stays the same
            self._dt, self._a, self._b = dt, dt * self._k1_lambda2, dt * self.gains.gamma1
        self._rho_before = self.rho
        if k1 is None:
            eps_hat = self._k1 * (s - self._s0) + self.rho
            self.rho = self.rho + (self._a * s + self._b * np.sign(s))
        else:
            eps_hat = k1 @ (s - self._s0) + self.rho
            self.rho = self.rho + (dt * (k1 @ (self.gains.lambda2 * s)) + self._b * np.sign(s))
        return eps_hat
