"""Bases ``ψ(X)`` for the critic ``V̂ = Ŵcᵀ ψ`` and the actor ``û = -R⁻¹ Bᵀ ∇ψᵀ Ŵa``."""

from armrl.basis.base import Basis, Point, make_point
from armrl.basis.custom import CustomBasis
from armrl.basis.inertia import InertiaBasis
from armrl.basis.paper import PaperBasis
from armrl.basis.quadratic import QuadraticBasis

__all__ = [
    "Basis",
    "CustomBasis",
    "InertiaBasis",
    "PaperBasis",
    "Point",
    "QuadraticBasis",
    "make_point",
]
