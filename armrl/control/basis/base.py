"""The basis protocol and the point at which a basis is evaluated.

The critic is ``V̂(X) = Ŵcᵀ ψ(X)`` on the augmented state ``X = [e, s, q_ref, q̇_ref]`` (4n
entries). A basis gives ``ψ`` ``(N,)``, its partial derivative in ``s`` ``(N, n)`` (all the actor
needs, since ``B(X) = [0; M⁻¹; 0]``), and its time derivative along a given ``Ẋ``. Each is
evaluated at a :class:`Point`, which carries the robot quantities a basis may use: ``q``, ``q̇``,
``M(q)`` and ``Ṁ = C + Cᵀ``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass(slots=True)
class Point:
    """One augmented state with the robot quantities derived from it (controller's model).

    Attributes:
        e: tracking error ``q_ref - q``, ``(n,)``.
        s: sliding variable ``ė + λ1 e``, ``(n,)``.
        q_ref, dq_ref, ddq_ref: reference and its exosystem acceleration, ``(n,)`` each.
        q: joint position ``q_ref - e``, ``(n,)``.
        dq: joint velocity ``q̇_ref + λ1 e - s``, ``(n,)``.
        M: mass matrix at ``q``, ``(n, n)``.
        C: Coriolis matrix at ``(q, q̇)``, ``(n, n)``.
    """

    e: np.ndarray
    s: np.ndarray
    q_ref: np.ndarray
    dq_ref: np.ndarray
    ddq_ref: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    M: np.ndarray
    C: np.ndarray

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.e.shape[0]

    @property
    def X(self) -> np.ndarray:
        """The augmented state ``[e, s, q_ref, q̇_ref]``, ``(4n,)``."""
        return np.concatenate([self.e, self.s, self.q_ref, self.dq_ref])

    @property
    def M_dot(self) -> np.ndarray:
        """``Ṁ = C + Cᵀ`` along the motion, ``(n, n)``."""
        return self.C + self.C.T


def make_point(robot, X: np.ndarray, ddq_ref: np.ndarray, lambda1: np.ndarray) -> Point:
    """Build a :class:`Point` from an augmented state ``X`` ``(4n,)`` with ``robot``'s model."""
    n = X.shape[0] // 4
    e, s, q_ref, dq_ref = X[:n], X[n : 2 * n], X[2 * n : 3 * n], X[3 * n :]
    q = q_ref - e
    dq = dq_ref + lambda1 @ e - s
    return Point(
        e=e,
        s=s,
        q_ref=q_ref,
        dq_ref=dq_ref,
        ddq_ref=np.asarray(ddq_ref, float),
        q=q,
        dq=dq,
        M=robot.mass_matrix(q),
        C=robot.coriolis_matrix(q, dq),
    )


class Basis(Protocol):
    """What a critic/actor basis provides. ``N = size`` functions of the augmented state."""

    size: int
    names: tuple[str, ...]

    def values(self, p: Point) -> np.ndarray:
        """``ψ(X)``, ``(N,)``."""

    def grad_s(self, p: Point) -> np.ndarray:
        """``∂ψ/∂s``, ``(N, n)``."""

    def rate(self, p: Point, de: np.ndarray, ds: np.ndarray) -> np.ndarray:
        """``∇ψ(X) Ẋ``, ``(N,)``, along ``ė = de``, ``ṡ = ds``, ``q̇ = p.dq``, ``q̈_ref = p.ddq_ref``.

        ``de`` is always ``s - λ1 e`` (the definition of ``s``); ``ds`` is free.
        """


def check_basis(basis) -> None:
    """Refuse, in one line, an object that does not provide the :class:`Basis` protocol.

    Raises:
        ArmrlError: a missing method or attribute, or ``names`` that do not label ``size``
            functions.
    """
    from armrl.core.errors import ArmrlError

    kind = type(basis).__name__
    missing = [a for a in ("size", "names", "values", "grad_s", "rate") if not hasattr(basis, a)]
    if missing:
        raise ArmrlError(
            f"basis: a {kind} has no {', '.join(missing)}; a basis provides size, names, "
            "values(p), grad_s(p) and rate(p, de, ds) (armrl.control.basis.Basis)"
        )
    size = basis.size
    if isinstance(size, bool) or not isinstance(size, int | np.integer) or size < 1:
        raise ArmrlError(f"basis: size must be a whole number >= 1, got {size!r}")
    names = basis.names
    try:
        count = len(list(names)) if not isinstance(names, str) else -1
    except TypeError:
        count = -1
    if count != size:
        raise ArmrlError(f"basis: names must label each of the {size} functions, got {names!r}")


#: How the compiled controller step evaluates a basis (``basis.compiled``): a basis without that
#: attribute is evaluated in Python (``EXTERNAL``); the paper's basis (30) and the bases of
#: products of pairs of ``x = [e, s]`` (:mod:`armrl.control.basis.pairs`) run inside the step.
EXTERNAL, PAPER, PAIRS = 0, 1, 2
