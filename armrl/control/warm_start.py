"""An admissible initial policy for the actor, fitted in whatever basis the scenario uses.

The HJB of the nominal error system has more than one solution in a quadratic basis: ``W*``, which
stabilises, and ``W′`` (the s-dependent weights negated), which does not. Policy-iteration-like
learning (the actor following a fast critic) stays on the branch of an admissible initial policy
(Vamvoudakis & Lewis 2010; Bhasin et al. 2013). For this system ``u0 = -k0 s`` with ``k0 > 0`` is
admissible for any robot: ``d/dt(½ sᵀ M s) = -k0 |s|²`` since ``Ṁ - 2C`` is skew.
"""

from __future__ import annotations

import numpy as np

from armrl.control.bellman import BellmanTerms


def admissible_weights(
    terms: BellmanTerms,
    R: np.ndarray,
    W0: np.ndarray,
    gain: float | np.ndarray,
    scale: np.ndarray | None = None,
) -> tuple[np.ndarray, float]:
    """Weights closest to ``W0`` whose policy is ``û = -gain ⊙ s`` at the states of ``terms``.

    Solves ``min |W - W0|`` subject to ``Dᵀ W = gain R s`` at every state in the least-squares
    sense (with ``scale`` ``d``, the distance is that of ``W / d``). Weights that do not enter
    the policy (those of functions of ``e`` alone) keep their values from ``W0``.

    Returns:
        ``(W, residual)``: the weights ``(N,)`` and the relative residual of the fit (0 where the
        basis can represent ``u0`` exactly).
    """
    n = terms.D.shape[2]
    s = terms.x[:, n:]
    A = np.concatenate([Dk.T for Dk in terms.D])
    y = np.concatenate([R @ (gain * sk) for sk in s])
    d = np.ones(W0.size) if scale is None else scale
    correction, *_ = np.linalg.lstsq(A * d, y - A @ W0, rcond=None)
    W = W0 + d * correction
    residual = float(np.linalg.norm(A @ W - y) / max(np.linalg.norm(y), 1e-300))
    return W, residual
