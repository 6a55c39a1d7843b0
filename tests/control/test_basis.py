"""Every basis: ∂ψ/∂s and dψ/dt along the flow against finite differences of ψ."""

import numpy as np
import pytest

import armrl
from armrl.control.basis import CustomBasis, InertiaBasis, PaperBasis, QuadraticBasis, make_point


def _lambda1(n, rng):
    A = rng.uniform(-1, 1, (n, n))
    return A @ A.T + n * np.eye(n)


def _check(basis, robot, rng, trials=5):
    n = robot.nv
    lam = _lambda1(n, rng)
    for _ in range(trials):
        X = rng.uniform(-1, 1, 4 * n)
        ddq_ref = rng.uniform(-1, 1, n)
        p = make_point(robot, X, ddq_ref, lam)
        psi = basis.values(p)
        assert psi.shape == (basis.size,)
        # ∂ψ/∂s: move s only (q̇ changes with s, ψ does not depend on q̇)
        h = 1e-6
        g = basis.grad_s(p)
        assert g.shape == (basis.size, n)
        for a in range(n):
            dX = np.zeros(4 * n)
            dX[n + a] = h
            fd = (
                basis.values(make_point(robot, X + dX, ddq_ref, lam))
                - basis.values(make_point(robot, X - dX, ddq_ref, lam))
            ) / (2 * h)
            np.testing.assert_allclose(g[:, a], fd, atol=1e-6, rtol=1e-6)
        # dψ/dt along Ẋ = [ė, ṡ, q̇_ref, q̈_ref] with ė = s - λ1 e
        de = p.s - lam @ p.e
        ds = rng.uniform(-1, 1, n)
        Xdot = np.concatenate([de, ds, p.dq_ref, ddq_ref])
        fd = (
            basis.values(make_point(robot, X + h * Xdot, ddq_ref, lam))
            - basis.values(make_point(robot, X - h * Xdot, ddq_ref, lam))
        ) / (2 * h)
        np.testing.assert_allclose(basis.rate(p, de, ds), fd, atol=1e-6, rtol=1e-6)


def test_paper_basis(rng):
    _check(PaperBasis(), armrl.load_robot("paper_arm"), rng)


@pytest.mark.parametrize("name", ["paper_arm", "ur5"])
def test_quadratic_basis(name, rng):
    robot = armrl.load_robot(name)
    basis = QuadraticBasis(robot.nv)
    assert basis.size == robot.nv * (2 * robot.nv + 1)
    _check(basis, robot, rng)


@pytest.mark.parametrize("name", ["paper_arm", "ur5", "panda"])
def test_inertia_basis(name, rng):
    robot = armrl.load_robot(name, lock=["*finger*"])
    basis = InertiaBasis(robot.nv)
    assert basis.size == robot.nv * (robot.nv + 1)
    _check(basis, robot, rng, trials=3)


def test_custom_basis_with_and_without_jacobian(rng):
    robot = armrl.load_robot("paper_arm")

    def psi(X):
        e, s, q_ref = X[:2], X[2:4], X[4:6]
        return np.array(
            [e[0] ** 2, s[0] * s[1] * np.cos(q_ref[1] - e[1]), s[1] ** 2 * np.sin(X[7])]
        )

    _check(CustomBasis(psi, n=2), robot, rng)


def test_inertia_exact_weights_reproduce_the_value(rng):
    robot = armrl.load_robot("ur5")
    basis = InertiaBasis(6)
    A = rng.uniform(-1, 1, (6, 6))
    P = A @ A.T + np.eye(6)
    W = basis.exact_weights(P)
    p = make_point(robot, rng.uniform(-1, 1, 24), np.zeros(6), np.eye(6))
    expected = p.e @ P @ p.e + 0.5 * p.s @ p.M @ p.s
    assert basis.values(p) @ W == pytest.approx(expected, rel=1e-12)


def test_paper_basis_exact_weights_are_eq_29(rng):
    """Weights (31) in basis (30) give eᵀ P e + ½ sᵀ M s on the paper arm (eq. (29))."""
    robot = armrl.load_robot("paper_arm")
    W = np.array([2, -4, 3, 2.5, 1, 1, 1, 0.5])
    P = np.array([[2.0, -2.0], [-2.0, 3.0]])
    for _ in range(10):
        p = make_point(robot, rng.uniform(-2, 2, 8), np.zeros(2), np.eye(2))
        assert PaperBasis().values(p) @ W == pytest.approx(p.e @ P @ p.e + 0.5 * p.s @ p.M @ p.s)
