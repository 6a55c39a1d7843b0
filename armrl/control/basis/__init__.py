"""Bases ψ(X) of the critic and the actor: written, named, or compiled into the step.

May import: robot, core, and the controller's other modules.
Must not import: plant, results, viz, scenario, sim, commands.

Bases ``ψ(X)`` for the critic ``V̂ = Ŵcᵀ ψ`` and the actor ``û = -R⁻¹ Bᵀ ∇ψᵀ Ŵa``.

A scenario names a basis by its kind (``[learning] basis = "inertia"``), or writes one
(``basis = {terms = ["e1^2", "s1*s2*M12"]}``, or ``{monomials = {of = ["e", "s"], degrees = [2]}}``:
:class:`PolynomialBasis`); the kinds are the classes
registered in :data:`BASES`, each with ``read(rd, where, table, robot) -> params`` (the checks that
need the robot) and ``build(params, robot)`` (the basis for the controller's model). A basis
object passed in a scenario dict is used as it is.
"""

from dataclasses import dataclass, field

from armrl.control.basis.base import Basis, Point, check_basis, make_point
from armrl.control.basis.custom import CustomBasis
from armrl.control.basis.inertia import InertiaBasis
from armrl.control.basis.paper import PaperBasis
from armrl.control.basis.polynomial import PolynomialBasis, monomials
from armrl.control.basis.quadratic import QuadraticBasis
from armrl.core.kinds import Registry

#: The basis kinds a scenario can name (``[learning] basis``).
BASES = Registry("basis")
for _cls in (PaperBasis, QuadraticBasis, InertiaBasis, PolynomialBasis):
    BASES.register(_cls)


@dataclass(frozen=True)
class BasisSpec:
    """A basis as a scenario names it: a kind of :data:`BASES` and its checked ``params``."""

    kind: str
    params: dict = field(default_factory=dict)


def make_basis(basis, robot):
    """The basis of a :class:`BasisSpec` for ``robot`` (a basis object is returned as it is)."""
    if isinstance(basis, BasisSpec):
        return BASES.build(basis.kind, basis.params, robot)
    return basis


__all__ = [
    "BASES",
    "Basis",
    "BasisSpec",
    "CustomBasis",
    "InertiaBasis",
    "PaperBasis",
    "Point",
    "PolynomialBasis",
    "QuadraticBasis",
    "check_basis",
    "make_basis",
    "make_point",
    "monomials",
]
