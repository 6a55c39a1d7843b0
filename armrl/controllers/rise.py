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
    """The RISE estimator, integrated at the controller's rate (explicit Euler on ``ρ``).

    Its state lives in two arrays the compiled controller step shares: ``coeffs`` ``(3, n)``
    (``Ks + 1``, ``Λ2``, ``Γ1``) and ``state`` ``(3, n)`` (``s(0)``, NaN until the first
    measurement; ``ρ``; ``ρ`` before the last step).
    """

    def __init__(self, gains: RiseGains):
        self.gains = gains
        self.coeffs = np.array([gains.ks + 1.0, gains.lambda2, gains.gamma1], dtype=float)
        self.state = np.zeros((3, self.coeffs.shape[1]))
        self.reset()

    def reset(self) -> None:
        """Forget ``s(0)`` and ``ρ``: the next call starts the estimator afresh."""
        self.state[0] = np.nan
        self.state[1:] = 0.0

    @property
    def rho(self) -> np.ndarray | None:
        """The integral ``ρ`` ``(n,)`` [N m], None before the first measurement."""
        return None if np.isnan(self.state[0, 0]) else self.state[1]

    def hold(self, joints: np.ndarray) -> None:
        """Undo the last step of ``ρ`` on ``joints`` (a mask).

        Conditional integration: the integral does not wind up while those joints saturate.
        """
        self.state[1] = np.where(joints, self.state[2], self.state[1])

    def estimate(self, s: np.ndarray, dt: float, k1: np.ndarray | None = None) -> np.ndarray:
        """Return ``ε̂`` ``(n,)`` for the current ``s``, then advance ``ρ`` by ``dt`` [s].

        ``k1`` ``(n, n)``: ``Ks + I`` for this step where the gain is scheduled, a matrix (None:
        the constant diagonal ``gains.ks + 1``).
        """
        s0, rho = self.state[0], self.state[1]
        if np.isnan(s0[0]):
            s0[:] = s
            rho[:] = 0.0
        self.state[2] = rho
        k1d, lam2, gamma1 = self.coeffs
        if k1 is None:
            eps_hat = k1d * (s - s0) + rho
            rho += dt * (k1d * lam2) * s + dt * gamma1 * np.sign(s)
        else:
            eps_hat = k1 @ (s - s0) + rho
            rho += dt * (k1 @ (lam2 * s)) + dt * gamma1 * np.sign(s)
        return eps_hat
