"""RISE: robust integral of the sign of the error, the paper's eqs. (25)–(27).

It estimates ``f + d`` of the sliding dynamics ``M ṡ = -C s - τ + f + d`` from ``s`` alone:
``ε̂ = (Ks + I)(s - s(0)) + ρ`` with ``ρ̇ = (Ks + I) Λ2 s + Γ1 sgn(s)``, all gains diagonal.

With a gain scheduled with the configuration, ``Ks + I = c M(q)``, the printed form would keep a
term ``c M(q) s(0)`` that moves with ``q`` for the whole run (a start off the reference, or a
reset while the arm moves, would leave a lasting bias the sign term chases). There the offset
``s(0)`` fades, ``σ̇ = -σ / FADE`` from ``σ(0) = s(0)``, with ``ε̂ = c M(q)(s - σ) + ρ``; what it
leaves moves into ``ρ`` (``ρ`` takes ``-c M(q) Δσ`` as ``σ`` changes by ``Δσ``), so ``ε̂`` stays
continuous and, once it has faded, nothing in the estimate depends on where the run started.
Its start is (25)'s as printed, whose transient (``ε̂(0) = 0``) it keeps. Constant gains keep
(25) as printed: there the term is a constant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

# Rows of RISE's arrays: ``coeffs`` ``(3, n)`` and ``state`` ``(3, n)``.
K1_DIAG, LAMBDA2, GAMMA1 = 0, 1, 2
S0, RHO, RHO_BEFORE = 0, 1, 2
STATE_ROWS = 3
#: [s] the time constant over which the start's offset fades with scheduled gains.
FADE = 0.5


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


def gain_condition(gains: RiseGains, zeta1, zeta2, names=None) -> dict:
    """Evaluate the sufficient condition (27), ``γ1j > ζ1j + ζ2j / λ2j``, for every joint.

    Args:
        gains: the RISE gains.
        zeta1: bound on the disturbance-and-model residual, one for every joint or one per
            joint ``(n,)`` [N m or N].
        zeta2: bound on its time derivative, likewise [N m/s or N/s].
        names: the joints' names ``(n,)``, for ``failing`` (None: ``joint 1``, ...).

    Returns:
        ``{"zeta1", "zeta2"`` (the largest over the joints), ``"zeta1_per_joint",
        "zeta2_per_joint", "gamma1", "required", "failing", "holds"}``: per-joint lists, the
        names of the joints where it fails, and a bool.
    """
    n = gains.lambda2.size
    z1 = np.broadcast_to(np.asarray(zeta1, float), (n,))
    z2 = np.broadcast_to(np.asarray(zeta2, float), (n,))
    required = z1 + z2 / gains.lambda2
    names = [f"joint {j + 1}" for j in range(n)] if names is None else list(names)
    ok = gains.gamma1 > required
    return {
        "zeta1": float(np.max(z1)),
        "zeta2": float(np.max(z2)),
        "zeta1_per_joint": z1.tolist(),
        "zeta2_per_joint": z2.tolist(),
        "gamma1": gains.gamma1.tolist(),
        "required": required.tolist(),
        "failing": [name for name, good in zip(names, ok, strict=True) if not good],
        "holds": bool(np.all(ok)),
    }


class Rise:
    """The RISE estimator, integrated at the controller's rate (explicit Euler on ``ρ``).

    Its state lives in two arrays the compiled controller step shares: ``coeffs`` ``(3, n)``
    (``Ks + 1``, ``Λ2``, ``Γ1``) and ``state`` ``(3, n)`` (``s(0)``, NaN until the first
    measurement, with scheduled gains the fading offset ``σ``; ``ρ``; ``ρ`` before the last
    step).
    """

    def __init__(self, gains: RiseGains):
        self.gains = gains
        self.coeffs = np.array([gains.ks + 1.0, gains.lambda2, gains.gamma1], dtype=float)
        self.state = np.zeros((STATE_ROWS, self.coeffs.shape[1]))
        self.reset()

    def reset(self) -> None:
        """Forget ``s(0)`` and ``ρ``: the next call starts the estimator afresh."""
        self.state[0] = np.nan
        self.state[1:] = 0.0

    @property
    def rho(self) -> np.ndarray | None:
        """The integral ``ρ`` ``(n,)`` [N m], None before the first measurement."""
        return None if np.isnan(self.state[0, 0]) else self.state[1]

    def estimate(self, s: np.ndarray, dt: float, k1: np.ndarray | None = None) -> np.ndarray:
        """Return ``ε̂`` ``(n,)`` for the current ``s``, then advance ``ρ`` by ``dt`` [s].

        ``k1`` ``(n, n)``: ``Ks + I`` for this step where the gain is scheduled, a matrix (None:
        the constant diagonal ``gains.ks + 1``).
        """
        n = s.size
        eps_hat = np.empty(n)
        if k1 is None:  # c = 0: the constant diagonal
            rise_step(s, self.coeffs, self.state, dt, 0.0, np.zeros((n, n)), eps_hat)
        else:  # Ks + I = c M with c = 1, M = k1
            rise_step(s, self.coeffs, self.state, dt, 1.0, np.asarray(k1, float), eps_hat)
        return eps_hat


@numba.njit(cache=True)
def rise_step(s, coeffs, state, dt, c, M, eps_hat):
    """RISE (paper eqs. (25)–(26)): ``ε̂`` into ``eps_hat``, then ``ρ`` advanced by ``dt`` [s].

    ``Ks + I`` is the diagonal ``coeffs[K1_DIAG]`` where ``c = 0``, else the scheduled ``c M``
    (``M`` ``(n, n)``, the mass matrix), whose start's offset fades over ``FADE`` [s] (see the
    module).
    """
    n = s.size
    s0, rho, before = state[S0], state[RHO], state[RHO_BEFORE]
    k1d, lam2, gamma1 = coeffs[K1_DIAG], coeffs[LAMBDA2], coeffs[GAMMA1]
    if c == 0.0:
        if np.isnan(s0[0]):  # the first measurement: s(0)
            s0[:] = s
            rho[:] = 0.0
        before[:] = rho
        for j in range(n):
            eps_hat[j] = k1d[j] * (s[j] - s0[j]) + rho[j]
            rho[j] = rho[j] + (dt * (k1d[j] * lam2[j]) * s[j] + dt * gamma1[j] * np.sign(s[j]))
        return
    if np.isnan(s0[0]):  # the first measurement: s(0)
        s0[:] = s
        rho[:] = 0.0
    fade = 1.0 - np.exp(-dt / FADE)  # dt / FADE for dt << FADE; at most 1 at any rate
    for j in range(n):  # the offset fades: what it leaves moves into ρ, so ε̂ is continuous
        acc = 0.0
        for i in range(n):
            acc += c * M[j, i] * (s0[i] * fade)
        rho[j] -= acc
    for i in range(n):
        s0[i] -= s0[i] * fade
    before[:] = rho
    for j in range(n):
        acc = 0.0
        push = 0.0
        for i in range(n):
            k1 = c * M[j, i]
            acc += k1 * (s[i] - s0[i])
            push += k1 * (lam2[i] * s[i])
        eps_hat[j] = acc + rho[j]
        rho[j] = rho[j] + (dt * push + dt * gamma1[j] * np.sign(s[j]))
