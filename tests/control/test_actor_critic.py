"""The compiled actor–critic step against a plain NumPy transcription of the same laws."""

import numpy as np
import pytest
from scipy.linalg import expm

from armrl.control import ActorCritic, LearningGains


def _problem(rng, K=7, N=5, n=2):
    phi = rng.normal(size=(K, N))
    F = rng.normal(size=(K, N, n))  # the factors of G_k = F_k F_kᵀ
    r = rng.uniform(0.1, 1.0, K)
    return phi, F, r


def _reference_step(ac, dt, phi, F, r, w, w_actor):
    """The laws of actor_critic.py written out with dense NumPy."""
    G = np.einsum("kNi,kMi->kNM", F, F)
    g = ac.gains
    Wc, Wa = ac.Wc.copy(), ac.Wa.copy()
    gamma = np.linalg.inv(ac.gamma_inv)
    sigma = phi - G @ Wa
    delta = sigma @ Wc + r + 0.5 * np.einsum("kN,kNM,M->k", np.tile(Wa, (len(r), 1)), G, Wa)
    rho = 1 + g.nu * np.einsum("kN,NM,kM->k", sigma, gamma, sigma)
    c = dt * g.kc * w / rho
    S = (sigma.T * c) @ sigma
    b = (sigma.T * c) @ (delta - sigma @ Wc)
    gamma_inv = ac.gamma_inv + S
    Wc_new = Wc - np.linalg.solve(gamma_inv, S @ Wc + b)
    A = g.ka2 * np.eye(len(Wc)) + g.ka1 * np.einsum(
        "k,kNM->NM", w_actor * delta / np.sqrt(1 + (sigma**2).sum(1)), G
    )
    Wa_new = Wc_new + expm(-dt * A) @ (Wa - Wc_new)
    return Wc_new, Wa_new, gamma_inv, delta[0]


@pytest.mark.parametrize(("ka1", "N"), [(0.0, 5), (0.01, 5), (5.0, 5), (0.01, 37)])
def test_kernel_matches_the_laws(rng, ka1, N):
    phi, F, r = _problem(rng, N=N)
    gains = LearningGains(
        kc=50.0, nu=1.0, ka1=ka1, ka2=1.0, gamma0=np.diag(rng.uniform(1, 10, N)), phi1=1e-6
    )
    ac = ActorCritic(gains, rng.uniform(-1, 1, N), rng.uniform(-1, 1, N))
    w = rng.uniform(0.5, 1.0, len(r))
    w_actor = w.copy()
    w_actor[0] = 0.0
    for _ in range(3):
        Wc, Wa, gamma_inv, delta0 = _reference_step(ac, 1e-3, phi, F, r, w, w_actor)
        got = ac.update(1e-3, phi, F, r, w, w_actor)
        np.testing.assert_allclose(ac.Wc, Wc, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(ac.Wa, Wa, rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(ac.gamma_inv, gamma_inv, rtol=1e-12)
        assert got == pytest.approx(delta0, rel=1e-12)


def test_critic_converges_to_the_value_of_a_fixed_policy(rng):
    """With the actor frozen (ka1 = ka2 = 0), Ŵc converges to the weights that make δ = 0."""
    phi, F, _ = _problem(rng, K=20, N=4)
    G = np.einsum("kNi,kMi->kNM", F, F)
    Wa = rng.uniform(-1, 1, 4)
    sigma = phi - G @ Wa
    target = rng.uniform(-2, 2, 4)  # the value of the policy Wa: δ_k(target) = 0 at every state
    r = -sigma @ target - 0.5 * np.einsum("kNM,N,M->k", G, Wa, Wa)
    gains = LearningGains(kc=800.0, nu=1.0, ka1=0.0, ka2=0.0, gamma0=100 * np.eye(4), phi1=1e-3)
    ac = ActorCritic(gains, np.zeros(4), Wa)
    errors = []
    for _ in range(3000):
        ac.update(1e-3, phi, F, r, np.full(20, 1 / 20))
        errors.append(np.abs(ac.Wc - target).max())
    assert errors[-1] < 1e-8
    assert errors[-1] < errors[100] < errors[0]
    np.testing.assert_allclose(ac.Wa, Wa)  # ka1 = ka2 = 0: the actor does not move


def test_covariance_is_reset_when_its_smallest_eigenvalue_reaches_phi1(rng):
    phi, F, r = _problem(rng, K=10, N=3)
    gains = LearningGains(kc=800.0, nu=1.0, ka1=0.0, ka2=1.0, gamma0=np.eye(3), phi1=0.5)
    ac = ActorCritic(gains, np.zeros(3), np.zeros(3))
    smallest = []
    for _ in range(200):
        ac.update(1e-3, phi, F, r, np.ones(10))
        smallest.append(ac.gamma_eigenvalues()[0])
    assert ac.resets > 0
    assert min(smallest) > 0.5 - 1e-12  # after every step λmin(Γ) > φ1


@pytest.mark.parametrize("keep", [0.0, 0.01, 0.5])
def test_a_reset_keeps_the_stated_fraction_of_the_information(rng, keep):
    """At a reset ``Γ⁻¹ ← κ (Γ⁻¹ + S) + Γ(0)⁻¹``; κ = 0 is the paper's ``Γ ← Γ(0)``."""
    phi, F, r = _problem(rng, K=10, N=3)
    gamma0 = np.diag([1.0, 2.0, 4.0])
    gains = LearningGains(
        kc=800.0, nu=1.0, ka1=0.0, ka2=1.0, gamma0=gamma0, phi1=0.1, reset_keep=keep
    )
    ac = ActorCritic(gains, np.zeros(3), np.zeros(3))
    w = np.ones(10)
    for _ in range(1000):
        grown = _reference_step(ac, 1e-3, phi, F, r, w, w)[2]  # Γ⁻¹ + S of this step
        ac.update(1e-3, phi, F, r, w)
        if ac.resets:
            break
    assert ac.resets == 1
    np.testing.assert_allclose(ac.gamma_inv, keep * grown + np.linalg.inv(gamma0), rtol=1e-9)
    assert ac.gamma_eigenvalues()[0] > 0.1  # here a reset leaves λmin(Γ) above φ1
