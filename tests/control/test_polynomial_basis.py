"""A basis written as expressions: exact derivatives, the built-in bases re-expressed, residuals."""

import numpy as np
import pytest
from conftest import SCENARIOS

import armrl
from armrl.control.basis import (
    InertiaBasis,
    PaperBasis,
    PolynomialBasis,
    QuadraticBasis,
    make_point,
    monomials,
)
from armrl.control.basis.polynomial import TermError

PAPER_TERMS = ["e1^2", "e1*e2", "e2^2", "s1^2", "s1^2*cos(q2)", "s1*s2", "s1*s2*cos(q2)", "s2^2"]


def _points(robot, rng, count=5):
    n = robot.nv
    for _ in range(count):
        X = rng.uniform(-1, 1, 4 * n)
        lam = np.diag(rng.uniform(1, 5, n))
        yield make_point(robot, X, rng.uniform(-1, 1, n), lam), rng.uniform(-1, 1, (2, n))


def _same(a, b, robot, rng):
    for p, (de, ds) in _points(robot, rng):
        np.testing.assert_allclose(a.values(p), b.values(p), rtol=0, atol=1e-12)
        np.testing.assert_allclose(a.grad_s(p), b.grad_s(p), rtol=0, atol=1e-12)
        np.testing.assert_allclose(a.rate(p, de, ds), b.rate(p, de, ds), rtol=0, atol=1e-12)


def test_the_paper_basis_written_as_terms_is_the_paper_basis(rng):
    robot = armrl.load_robot("paper_arm")
    _same(PolynomialBasis(PAPER_TERMS, 2), PaperBasis(), robot, rng)


@pytest.mark.parametrize("name", ["paper_arm", "ur5"])
def test_the_quadratic_and_inertia_bases_are_monomials(name, rng):
    robot = armrl.load_robot(name)
    n = robot.nv
    _same(PolynomialBasis.from_monomials(n, ["e", "s"], [2]), QuadraticBasis(n), robot, rng)
    inertia = PolynomialBasis(monomials(n, ["e"], [2]) + monomials(n, ["s"], [2], times="M"), n)
    _same(inertia, InertiaBasis(n), robot, rng)


def test_the_rate_is_the_time_derivative_along_the_motion(rng):
    """dψ/dt against a finite difference of ψ along a trajectory of the state and of M(q)."""
    robot = armrl.load_robot("ur5")
    n = robot.nv
    basis = PolynomialBasis(["e1*s2*M23*cos(q3)", "s1^2*exp(e2)*qr4", "sin(e5)*dqr6*s6*M11"], n)
    h = 1e-6  # [s]
    for _ in range(3):
        e, s, qr, dqr, de, ds, ddqr = rng.uniform(-1, 1, (7, n))
        lam = np.eye(n)
        de = s - lam @ e  # the definition of s

        def at(t, e=e, s=s, qr=qr, dqr=dqr, de=de, ds=ds, ddqr=ddqr, lam=lam):
            X = np.concatenate([e + t * de, s + t * ds, qr + t * dqr, dqr + t * ddqr])
            return make_point(robot, X, ddqr, lam)

        numeric = (basis.values(at(h)) - basis.values(at(-h))) / (2 * h)
        np.testing.assert_allclose(basis.rate(at(0.0), de, ds), numeric, rtol=1e-6, atol=1e-7)


def test_terms_are_checked_when_the_basis_is_made():
    with pytest.raises(TermError, match="does not vanish at e = s = 0"):
        PolynomialBasis(["e1^2", "qr1"], 2)
    with pytest.raises(TermError, match="unknown symbol 'open'"):
        PolynomialBasis(["open"], 2)


def test_a_basis_object_goes_into_a_scenario_dict():
    table = armrl.load_scenario(SCENARIOS / "paper_case1.toml").table
    learning = {**table["learning"], "basis": PolynomialBasis(PAPER_TERMS, 2)}
    sc = armrl.scenario_from_dict({**table, "learning": learning, "duration": 0.5})
    assert armrl.simulate(sc, progress=False).success


def test_case1_with_the_paper_basis_as_terms_learns_31():
    sc = armrl.load_scenario(SCENARIOS / "paper_case1_terms.toml")
    assert sc.learning.basis.kind == "polynomial" and sc.duration == 150.0
    s = armrl.simulate(sc, progress=False).summary
    assert s.status == "ok" and s.learning.branch == "stabilizing", s.message
    assert s.learning.max_weight_error <= 1e-6
    assert s.learning.approximation is False
    assert s.learning.least_squares_bellman_error_at_check_states <= 1e-9


def test_a_basis_that_cannot_hold_v_star_runs_and_says_so():
    sc = armrl.load_scenario(SCENARIOS / "paper_case1_monomials.toml")
    assert sc.learning.basis.kind == "polynomial" and sc.duration == 150.0
    assert len(sc.learning.basis.params["terms"]) == 10 + 35  # degrees 2 and 4 in 4 variables
    s = armrl.simulate(sc, progress=False).summary
    learned = s.learning
    assert s.status == "ok", s.message
    assert learned.approximation is True and "an approximation" in s.message
    best = learned.least_squares_bellman_error_at_check_states
    assert 0 < best <= learned.max_abs_bellman_error_at_check_states
