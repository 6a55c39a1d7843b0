"""The Bellman error of known exact weights, and the two HJB solutions."""

import numpy as np
import pytest
from conftest import SCENARIOS

import armrl
from armrl.control import assess_branch, bellman_terms
from armrl.control.basis import InertiaBasis, PaperBasis, make_point
from armrl.control.learning_kernel import bellman_errors

EXACT_31 = np.array([2, -4, 3, 2.5, 1, 1, 1, 0.5])


def _points(robot, rng, lam, count, e_half=2.0, s_half=3.0):
    n = robot.nv
    pts = []
    for _ in range(count):
        X = np.concatenate(
            [
                rng.uniform(-e_half, e_half, n),
                rng.uniform(-s_half, s_half, n),
                rng.uniform(-3, 3, n),
                rng.uniform(-3, 3, n),
            ]
        )
        pts.append(make_point(robot, X, rng.uniform(-3, 3, n), lam))
    return pts


def _case1():
    sc = armrl.load_scenario(SCENARIOS / "paper_case1.toml")
    return sc, armrl.load_robot("paper_arm")


def test_weights_31_solve_the_hjb_at_random_states(rng):
    sc, robot = _case1()
    lam = sc.controller.lambda1
    terms = bellman_terms(
        PaperBasis(), _points(robot, rng, lam, 200), lam, sc.Q, np.linalg.inv(sc.R)
    )
    _, delta = terms.errors(EXACT_31, EXACT_31)
    assert np.abs(delta).max() < 1e-9
    # the same through the compiled kernel the controller uses
    rows = np.arange(terms.r.size)
    _, delta_k, _ = bellman_errors(
        terms.phi, terms.F.transpose(0, 2, 1).copy(), terms.r, EXACT_31, EXACT_31, rows
    )
    np.testing.assert_allclose(delta_k, delta, atol=1e-12)


def test_the_printed_half_in_the_policy_breaks_the_hjb(rng):
    """With u = -½ R⁻¹ Bᵀ ∇V (the paper's (14)), the weights (31) do not solve the HJB."""
    sc, robot = _case1()
    lam = sc.controller.lambda1
    terms = bellman_terms(
        PaperBasis(), _points(robot, rng, lam, 50), lam, sc.Q, np.linalg.inv(sc.R)
    )
    # û = -½ R⁻¹ Dᵀ W: σ = Φ - ½ G W and ½ ûᵀRû = ⅛ Wᵀ G W
    GW = terms.G @ EXACT_31
    delta = (terms.phi - 0.5 * GW) @ EXACT_31 + terms.r + 0.125 * GW @ EXACT_31
    assert np.abs(delta).max() > 1e-2


def test_mirrored_weights_also_solve_the_hjb_but_do_not_stabilise(rng):
    sc, robot = _case1()
    lam = sc.controller.lambda1
    terms = bellman_terms(
        PaperBasis(), _points(robot, rng, lam, 200, 0.5, 1.0), lam, sc.Q, np.linalg.inv(sc.R)
    )
    mirrored = EXACT_31 * np.array([1, 1, 1, -1, -1, -1, -1, -1])
    _, delta = terms.errors(mirrored, mirrored)
    assert np.abs(delta).max() < 1e-9
    assert assess_branch(terms, EXACT_31, EXACT_31) == "stabilizing"
    assert assess_branch(terms, mirrored, mirrored) == "anti-stabilizing"
    assert assess_branch(terms, EXACT_31 + 0.3, EXACT_31 + 0.3) == "unknown"


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_ground_truth_of_any_robot(name, rng):
    """V* = eᵀPe + ½sᵀMs solves the HJB for Q built from P, λ1, R (DESIGN §2)."""
    robot = armrl.load_robot(name, lock=["*finger*"])
    n = robot.nv
    lam = np.diag(rng.uniform(2, 5, n))
    P = np.eye(n) + 0.1 * np.ones((n, n))
    R = 0.5 * np.eye(n)
    Q = np.block([[2 * (P @ lam + lam.T @ P), -2 * P], [-2 * P, np.linalg.inv(R)]])
    assert np.linalg.eigvalsh(Q).min() > 0
    basis = InertiaBasis(n)
    W = basis.exact_weights(P)
    terms = bellman_terms(basis, _points(robot, rng, lam, 20, 0.5, 1.0), lam, Q, np.linalg.inv(R))
    _, delta = terms.errors(W, W)
    assert np.abs(delta).max() < 1e-9 * max(1.0, np.abs(terms.r).max())
    # and the optimal policy is u* = -R⁻¹ s
    np.testing.assert_allclose(terms.policy(W, np.linalg.inv(R)), -terms.x[:, n:] / 0.5, atol=1e-9)
