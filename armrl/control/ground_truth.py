"""A closed-form optimal value for any robot, to check learned weights against.

For the nominal error system (``ė = -λ1 e + s``, ``M ṡ = -C s + u``), ``V* = eᵀ P e + ½ sᵀ M(q) s``
solves the HJB exactly (``Ṁ - 2C`` is skew) for the cost

    Q = [[2 (P λ1 + λ1ᵀ P), -2 P],
         [-2 P,              R⁻¹]],        with u* = -R⁻¹ s,

and ``Q ≻ 0`` iff ``2 (P λ1 + λ1ᵀ P) - 4 P R P ≻ 0``. In the inertia-weighted basis the exact
weights are ``P_ii``, ``2 P_ij`` and ``½``, ``1`` (:class:`~armrl.control.basis.InertiaBasis`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armrl.control.basis import InertiaBasis
from armrl.core.errors import ArmrlError
from armrl.robot.model import Robot


@dataclass(frozen=True)
class ExactCost:
    """The cost with a known optimal value, its basis and exact weights.

    Attributes:
        Q: ``(2n, 2n)`` state weight, symmetric positive definite.
        R: ``(n, n)`` input weight.
        basis: the inertia-weighted basis (without the s-terms of entries of ``M`` that are
            zero at every configuration, for a robot).
        weights: exact weights ``(n (n + 1),)`` of ``V* = eᵀ P e + ½ sᵀ M s`` in ``basis``.
    """

    Q: np.ndarray
    R: np.ndarray
    basis: InertiaBasis
    weights: np.ndarray


def _spd(name: str, a: np.ndarray, n: int) -> np.ndarray:
    a = np.asarray(a, float)
    if a.ndim == 0:
        a = a * np.eye(n)
    elif a.ndim == 1 and a.size == n:
        a = np.diag(a)
    if a.shape != (n, n):
        raise ArmrlError(
            f"{name} must be ({n}, {n}) for this robot, got {a.shape}", subject="exact_cost"
        )
    if not np.allclose(a, a.T, atol=1e-12 * max(1.0, np.abs(a).max())):
        raise ArmrlError(f"{name} must be symmetric", subject="exact_cost")
    lam = np.linalg.eigvalsh(a).min()
    if lam <= 0:
        raise ArmrlError(
            f"{name} must be positive definite; smallest eigenvalue {lam:.4g}", subject="exact_cost"
        )
    return a


def exact_cost(robot: Robot | int, P, lambda1, R) -> ExactCost:
    """The cost for which ``V* = eᵀ P e + ½ sᵀ M s`` is optimal, with its basis and weights.

    Args:
        robot: the robot (or its number of joints ``n``).
        P: ``(n, n)`` symmetric positive definite (a scalar or a diagonal vector also do).
        lambda1: ``(n, n)`` sliding-variable gain, symmetric positive definite [1/s].
        R: ``(n, n)`` input weight, symmetric positive definite.

    Raises:
        ArmrlError: a matrix of the wrong shape or not positive definite, or a resulting ``Q``
            that is not positive definite (the message names the condition that fails).
    """
    n = robot if isinstance(robot, int) else robot.nv
    P, lam, R = _spd("P", P, n), _spd("lambda1", lambda1, n), _spd("R", R, n)
    schur = 2.0 * (P @ lam + lam.T @ P) - 4.0 * P @ R @ P
    smallest = float(np.linalg.eigvalsh(0.5 * (schur + schur.T)).min())
    if smallest <= 0:
        raise ArmrlError(
            "Q is not positive definite: 2 (P lambda1 + lambda1' P) - 4 P R P has "
            f"smallest eigenvalue {smallest:.4g}; use a smaller R or P, or a larger lambda1",
            subject="exact_cost",
        )
    Q = np.block([[2.0 * (P @ lam + lam.T @ P), -2.0 * P], [-2.0 * P, np.linalg.inv(R)]])
    Q = 0.5 * (Q + Q.T)
    basis = InertiaBasis(n) if isinstance(robot, int) else InertiaBasis.for_robot(robot)
    return ExactCost(Q=Q, R=R, basis=basis, weights=basis.exact_weights(P))


def ground_truth_P(Q, R, lambda1) -> np.ndarray | None:
    """``P`` where ``(Q, R)`` is the cost of :func:`exact_cost` for ``λ1``, else None.

    ``Q``'s off-diagonal block is ``−2 P``; the cost is the ground-truth one when its other
    blocks are ``2 (P λ1 + λ1ᵀ P)`` and ``R⁻¹`` to rounding, with ``P`` positive definite.

    Args:
        Q: ``(2n, 2n)`` state weight.
        R: ``(n, n)`` input weight.
        lambda1: ``(n, n)`` sliding-variable gain [1/s].
    """
    Q, R, lam = (np.asarray(a, float) for a in (Q, R, lambda1))
    n = lam.shape[0]
    P = -0.5 * Q[:n, n:]
    expected = np.block([[2.0 * (P @ lam + lam.T @ P), -2.0 * P], [-2.0 * P, np.linalg.inv(R)]])
    scale = max(1.0, float(np.abs(Q).max()))
    if not np.allclose(Q, expected, rtol=0.0, atol=1e-9 * scale):
        return None
    P = 0.5 * (P + P.T)
    return P if np.linalg.eigvalsh(P).min() > 0 else None


def value_at(points, P) -> np.ndarray:
    """``V* = eᵀ P e + ½ sᵀ M s`` at each of ``points`` (their model's ``M``), ``(K,)``."""
    return np.array([p.e @ P @ p.e + 0.5 * p.s @ p.M @ p.s for p in points])


#: Largest residual of ``V*`` fitted in a basis, relative to ``max |V*|``, that counts as exact.
ROUNDING = 1e-9


def weights_in_basis(basis, points, P) -> np.ndarray | None:
    """The exact weights of ``V* = eᵀ P e + ½ sᵀ M s`` in ``basis``, where it lies in its span.

    ``V*`` sampled at ``points`` is fitted by least squares onto the basis functions there; the
    weights are returned only when they are unique (the functions independent at the points)
    and the fit leaves a residual at rounding level (:data:`ROUNDING` of ``max |V*|``).

    Args:
        basis: any :class:`~armrl.control.basis.base.Basis`.
        points: states (:class:`~armrl.control.basis.base.Point`), more than ``basis.size`` of them.
        P: ``(n, n)`` the ground truth's ``P``.
    """
    if len(points) <= basis.size:
        return None
    A = np.array([basis.values(p) for p in points])
    v = value_at(points, P)
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(v))):
        return None
    w, _, rank, _ = np.linalg.lstsq(A, v, rcond=None)
    if rank < basis.size:
        return None
    residual = float(np.max(np.abs(A @ w - v)))
    return w if residual <= ROUNDING * float(np.max(np.abs(v))) else None
