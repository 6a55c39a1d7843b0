"""The online actor–critic: critic law (21)–(23) with covariance resetting, actor law (24).

In continuous time, for a set of states ``k`` with weights ``w_k`` (the measured state, and in the
default mode a fixed set of extrapolation states),

    Ŵc' = -kc Γ Σ w_k σ_k δ_k / ρ_k,        ρ_k = 1 + ν σ_kᵀ Γ σ_k,
    Γ'  = -kc Γ (Σ w_k σ_k σ_kᵀ / ρ_k) Γ,   Γ⁻¹ ← κ Γ⁻¹ + Γ(0)⁻¹ when λmin(Γ) ≤ φ1,
    Ŵa' = -ka1 Σ w_k G_k (Ŵa - Ŵc) δ_k / √(1 + σ_kᵀ σ_k) - ka2 (Ŵa - Ŵc).

``κ`` is ``reset_keep``; ``κ = 0``, the default, is the paper's covariance resetting ``Γ ← Γ(0)``.
The discretisation is chosen to be stable for any step ``dt``: ``Γ⁻¹`` grows by the positive
semi-definite ``S = dt kc Σ w σ σᵀ / ρ`` (the exact form of ``d(Γ⁻¹)/dt``), the critic takes the
recursive-least-squares step ``Ŵc ← Ŵc - Γ⁺ (S Ŵc + b)`` with the new ``Γ⁺`` (a contraction towards
the least-squares weights), and the actor's law, linear in ``Ŵa - Ŵc`` with a symmetric matrix
frozen over the step, is integrated exactly (``e^{-ka2 dt}`` when ``ka1 = 0``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from armrl.control.bellman import BellmanTerms
from armrl.control.learning_kernel import factor_norms, learn_step


@dataclass(frozen=True)
class LearningGains:
    """Gains of the actor–critic laws.

    Attributes:
        kc: critic gain (dimensionless).
        nu: normalisation gain ``ν``.
        ka1: actor gradient gain.
        ka2: actor-follows-critic gain [1/s].
        gamma0: ``Γ(0)``, ``(N, N)``, symmetric positive definite.
        phi1: covariance-resetting threshold on ``λmin(Γ)``.
        extrapolation_weight: total weight of the extrapolation states against the measured one.
        projection_margin: ``μ > 0`` keeps the actor's policy dissipative at the states used:
            ``sᵀ û ≤ -μ sᵀ R⁻¹ s`` (a projection of ``Ŵa``, after Bhasin et al. 2013); 0: off.
        reset_keep: ``κ`` in ``[0, 1)``: a covariance reset sets ``Γ⁻¹ ← κ Γ⁻¹ + Γ(0)⁻¹``
            instead of the paper's ``Γ ← Γ(0)`` (``κ = 0``). With ``κ > 0`` the reset keeps
            the shape of what was learned: directions the data excite weakly keep their
            information instead of starting again from ``Γ(0)`` after every reset.
    """

    kc: float
    nu: float
    ka1: float
    ka2: float
    gamma0: np.ndarray
    phi1: float
    extrapolation_weight: float = 1.0
    projection_margin: float = 0.0
    reset_keep: float = 0.0


class ActorCritic:
    """Critic and actor weights, the gain matrix ``Γ``, and their update.

    ``Γ`` is kept as ``Γ⁻¹`` and its Cholesky factor: the laws need ``σᵀ Γ σ`` and ``Γ v`` only.
    The state is in arrays the compiled controller step shares: ``weights`` ``(3, N)``
    (``Ŵc``, ``Ŵa``, the scale ``d``; :attr:`Wc` and :attr:`Wa` are views of it), ``gammas``
    ``(3, N, N)`` (``Γ⁻¹``, its factor, ``Γ(0)⁻¹``), ``law`` (the gains of
    :func:`~armrl.control.learning_kernel.learn_step`) and ``stats`` (resets, last error).
    """

    def __init__(
        self,
        gains: LearningGains,
        Wc0: np.ndarray,
        Wa0: np.ndarray,
        scale: np.ndarray | None = None,
    ):
        """Args: gains; initial weights ``(N,)``; ``scale`` ``d`` ``(N,)``: learn ``W / d``.

        With ``scale``, the laws run for the basis ``d ⊙ ψ`` and ``Γ`` (with ``Γ(0)``, ``φ1``) is
        that of its weights ``W / d``: ``d = 1 / rms(ψ)`` puts every function on one scale.
        """
        self.gains = gains
        N = np.asarray(Wc0).size
        d = np.ones(N) if scale is None else np.asarray(scale, float)
        self.weights = np.array([np.asarray(Wc0, float), np.asarray(Wa0, float), d])
        self.gammas = np.zeros((3, N, N))
        self.gammas[2] = np.linalg.inv(gains.gamma0)
        g = gains
        self.law = np.array(
            [g.kc, g.nu, g.ka1, g.ka2, 1.0 / g.phi1, g.projection_margin, g.reset_keep]
        )
        self.stats = np.array([0.0, np.inf])  # covariance resets; the last step's worst error
        self.reset_covariance()

    @property
    def resets(self) -> int:
        """How many times ``Γ`` was reset."""
        return int(self.stats[0])

    @property
    def worst_relative_error(self) -> float:
        """The largest ``|δ| / (r + ½ ûᵀ R û)`` among the last step's extrapolation states."""
        return float(self.stats[1])

    @property
    def Wc(self) -> np.ndarray:
        """Critic weights ``(N,)`` (a view: they change as the learner steps)."""
        return self.weights[0]

    @property
    def Wa(self) -> np.ndarray:
        """Actor weights ``(N,)`` (a view)."""
        return self.weights[1]

    @property
    def scale(self) -> np.ndarray:
        """``d`` ``(N,)``: the laws learn ``W / d``."""
        return self.weights[2]

    @property
    def gamma_inv(self) -> np.ndarray:
        """``Γ⁻¹`` ``(N, N)`` (a view)."""
        return self.gammas[0]

    def reset_covariance(self) -> None:
        """``Γ ← Γ(0)``."""
        self.gammas[0] = self.gammas[2]
        self.gammas[1] = np.linalg.cholesky(self.gammas[0])

    @property
    def gamma(self) -> np.ndarray:
        """The critic's gain matrix ``Γ``, ``(N, N)``."""
        return np.linalg.inv(self.gamma_inv)

    def update(
        self,
        dt: float,
        phi: np.ndarray,
        F: np.ndarray,
        r: np.ndarray,
        weights: np.ndarray,
        actor_weights: np.ndarray | None = None,
        rows: np.ndarray | None = None,
        pa: np.ndarray | None = None,
        pb: np.ndarray | None = None,
    ) -> float:
        """Advance the weights by ``dt`` [s] from the Bellman terms of ``K`` states.

        Args:
            dt: step [s].
            phi: ``Φ`` ``(K, N)`` (:class:`~armrl.control.bellman.BellmanTerms`).
            F: ``F`` ``(K, N, n)``, the factors of ``G_k = F_k F_kᵀ``.
            r: ``r`` ``(K,)``.
            weights: ``w_k`` of the critic law, ``(K,)``.
            actor_weights: ``w_k`` of the actor's gradient term ``(K,)``; None uses ``weights``.
            rows: the states that take part in this step (indices, the first one's Bellman
                error is returned); None: all ``K``.
            pa: ``D R⁻¹ s`` ``(K, N)`` of the states, for the projection of the actor's weights
                (``gains.projection_margin > 0``).
            pb: ``sᵀ R⁻¹ s`` ``(K,)`` of the states, for the same.

        Returns:
            The Bellman error at the first state of ``rows``, before the step.
        """
        Ft = np.ascontiguousarray(np.transpose(F, (0, 2, 1)), float)
        norms = np.zeros(len(r))
        if self.gains.ka1 > 0.0:
            factor_norms(Ft, self.scale, norms)
        delta0, reset, worst = learn_step(
            np.ascontiguousarray(phi, float),
            Ft,
            np.asarray(r, float),
            np.asarray(weights, float),
            np.asarray(weights if actor_weights is None else actor_weights, float),
            np.arange(len(r)) if rows is None else rows,
            np.zeros_like(phi) if pa is None else pa,
            np.zeros(len(r)) if pb is None else pb,
            norms,
            self.weights,
            self.gammas,
            self.law,
            dt,
        )
        self.stats[0] += float(reset)
        self.stats[1] = worst
        return float(delta0)

    def gamma_eigenvalues(self) -> np.ndarray:
        """Eigenvalues of ``Γ``, ascending, ``(N,)`` (NaN once ``Γ`` is not finite)."""
        return gamma_eigenvalues(self.gamma_inv)


@numba.njit(cache=True)
def gamma_eigenvalues(gamma_inv: np.ndarray) -> np.ndarray:
    """Eigenvalues of ``Γ`` from ``Γ⁻¹`` ``(N, N)``, ascending (NaN where it is not finite)."""
    if not np.all(np.isfinite(gamma_inv)):
        return np.full(gamma_inv.shape[0], np.nan)
    return np.sort(1.0 / np.linalg.eigvalsh(gamma_inv))


def assess_branch(terms: BellmanTerms, Wc: np.ndarray, Wa: np.ndarray, tol: float = 1e-2) -> str:
    """Say which HJB solution learned weights are on, from check states not used in learning.

    If the Bellman error is small relative to the running cost at every check state, the weights
    solve the HJB there; then ``V̂`` positive at every check state makes ``V̂`` a Lyapunov function
    of its own policy (``dV̂/dt = -r - ½ ûᵀRû``), so the branch is ``"stabilizing"``; ``V̂ < 0``
    somewhere means trajectories from there cannot reach ``x = 0`` (``"anti-stabilizing"``).
    Weights that do not solve the HJB give ``"unknown"``.

    Args:
        terms: Bellman terms at the check states.
        Wc: critic weights, ``(N,)``.
        Wa: actor weights, ``(N,)``.
        tol: largest ``|δ| / (r + ½ ûᵀ R û)`` that counts as solving the HJB.
    """
    _, delta = terms.errors(Wc, Wa)
    running = terms.running(Wa)
    if not np.all(np.isfinite(delta)) or np.max(np.abs(delta) / np.maximum(running, 1e-12)) > tol:
        return "unknown"
    values = terms.values @ Wc
    return "stabilizing" if np.all(values > 0.0) else "anti-stabilizing"
