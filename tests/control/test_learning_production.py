"""The compiled step's learning, as built from a scenario, against a NumPy transcription.

A controller from :func:`armrl.build_controller` (the default mode: extrapolation states taken
in windows, the measured state inside the trust region only, the basis scaled to unit RMS, the
actor's weights projected, covariance resets that keep a share of ``Γ⁻¹``) is stepped along a
measured trajectory; each step's weights, ``Γ⁻¹``, Bellman error, resets and worst relative
error are compared with the laws of :mod:`armrl.control.actor_critic` written out in NumPy,
from the same weights before the step.
"""

import tomllib

import numpy as np
import pytest
from conftest import SCENARIOS
from scipy.linalg import expm

import armrl
from armrl.control.basis import Point
from armrl.control.bellman import bellman_terms

STEPS = 150


def _scenario():
    tables = tomllib.loads((SCENARIOS / "ground_truth.toml").read_text(encoding="utf-8"))
    tables.update(robot="paper_arm", duration=1.0)
    tables["learning"].update(
        extrapolation_points=30,
        extrapolation_batch=7,  # 30 states, 7 a step: 30 windows, each state in turn
        ka1=0.05,  # the actor's gradient term on
        phi1=0.001,  # resets within the steps compared
        projection_margin=0.8,  # past the warm start's 0.5: the projection acts
        reset_keep=0.3,
    )
    return armrl.scenario_from_dict(tables, "ground_truth.toml (test)", SCENARIOS)


def _laws(W, gamma_inv, terms, rows, w, w_actor, d, law, dt):
    """One step of the critic and actor laws, dense NumPy, in the coordinates ``W / d``.

    ``terms``: ``(phi, F, r, pa, pb)`` of every state (row 0 the measured one); ``rows`` the
    states of this step. Returns the new ``(Wc, Wa)``, ``Γ⁻¹``, ``δ`` of ``rows[0]``, whether
    ``Γ`` was reset, the worst relative error of the other rows and whether the projection moved
    ``Ŵa``.
    """
    phi, F, r, pa, pb = (a[rows] for a in terms)
    w, w_actor = w[rows], w_actor[rows]
    Wc, Wa = W
    G = np.einsum("kNi,kMi->kNM", F, F)
    sigma = phi - G @ Wa
    rest = r + 0.5 * np.einsum("N,kNM,M->k", Wa, G, Wa)
    delta = sigma @ Wc + rest
    sd = sigma * d  # σ of the scaled basis d ⊙ ψ
    rho = 1.0 + law.nu * np.einsum("kN,NM,kM->k", sd, np.linalg.inv(gamma_inv), sd)
    c = dt * law.kc * w / rho
    S = (sd.T * c) @ sd
    grown = gamma_inv + S
    reset = np.linalg.eigvalsh(grown)[-1] >= 1.0 / law.phi1
    if reset:
        grown = law.reset_keep * grown + np.linalg.inv(law.gamma0)
    wc, wa = Wc / d, Wa / d
    wc_new = wc - np.linalg.solve(grown, S @ wc + (sd.T * c) @ rest)
    coef = w_actor * delta / np.sqrt(1.0 + (sd**2).sum(1))
    A = law.ka2 * np.eye(d.size) + law.ka1 * np.einsum("k,i,kij,j->ij", coef, d, G, d)
    wa_new = wc_new + expm(-dt * A) @ (wa - wc_new)
    projected = False
    for _ in range(3):  # onto the half-spaces (d ⊙ pa_k) · wa ≥ μ pb_k, one after the other
        for a, b in zip(pa * d, pb, strict=True):
            gap = law.projection_margin * b - a @ wa_new
            if gap > 0.0 and a @ a > 0.0:
                wa_new = wa_new + gap / (a @ a) * a
                projected = True
    worst = np.max(np.abs(delta[1:]) / rest[1:]) if len(rows) > 1 else 0.0
    return np.array([d * wc_new, d * wa_new]), grown, delta[0], reset, worst, projected


def _measured_terms(controller, reference, t, q, dq):
    """Bellman terms of the measured state, from the basis in Python."""
    q_ref, dq_ref, ddq_ref = reference(t)
    robot, lam = controller.robot, controller.lambda1
    e = q_ref - q
    s = dq_ref - dq + lam @ e
    M, C = robot.mass_matrix(q), robot.coriolis_matrix(q, dq)
    p = Point(e, s, q_ref, dq_ref, ddq_ref, q, dq, M, C)
    return bellman_terms(controller.basis, [p], lam, controller.Q, controller.R_inv), e, s


def test_the_compiled_learning_follows_the_laws_through_build_controller():
    scenario = _scenario()
    controller = armrl.build_controller(scenario)
    reference = armrl.scenario_reference(scenario)
    ext, lc, law = controller.extrapolation, controller.learner, controller.learner.gains
    k, b = ext.r.size, controller.batch_size
    assert (k, b) == (30, 7)
    d = lc.scale  # the basis to unit RMS over the sampled states (the extrapolation states)
    np.testing.assert_allclose(d, 1.0 / np.sqrt(np.mean(ext.values**2, axis=0)), rtol=1e-12)
    assert not np.allclose(d, 1.0)
    half_e, half_s = controller.trust_region
    w_ext = law.extrapolation_weight / b
    q0, dq0 = armrl.initial_state(scenario)
    T = scenario.period
    seen = {"reset": 0, "kept": 0, "projected": 0, "outside": 0, "inside": 0}
    for step in range(STEPS):
        t = step * T
        q_ref = reference(t)[0]
        wobble = 0.3 if 40 <= step < 60 else 0.01  # [rad]: out of the trust region a while
        q = q_ref + wobble * np.sin(7.0 * t + np.arange(q0.size))
        dq = reference(t)[1] + 0.05 * np.cos(5.0 * t)
        terms0, e, s = _measured_terms(controller, reference, t, q, dq)
        inside = bool(np.all(np.abs(e) <= half_e) and np.all(np.abs(s) <= half_s))
        seen["inside" if inside else "outside"] += 1
        terms = tuple(
            np.concatenate([getattr(terms0, key), getattr(ext, key)])
            for key in ("phi", "F", "r", "pa", "pb")
        )
        m = step % (k // np.gcd(k, b))
        rows = np.array([0] + [1 + (m * b + j) % k for j in range(b)])
        w = np.r_[1.0 if inside else 0.0, np.full(k, w_ext)]
        w_actor = np.r_[0.0, np.full(k, w_ext)]
        before = (lc.weights[:2].copy(), lc.gamma_inv.copy(), lc.resets)
        want = _laws(*before[:2], terms, rows, w, w_actor, d, law, T)
        controller.step(t, q, dq)
        np.testing.assert_allclose(lc.Wc, want[0][0], rtol=1e-9, atol=1e-12, err_msg=f"{step}")
        np.testing.assert_allclose(lc.Wa, want[0][1], rtol=1e-7, atol=1e-9, err_msg=f"{step}")
        np.testing.assert_allclose(lc.gamma_inv, want[1], rtol=1e-10, atol=1e-12)
        assert controller.last.delta == pytest.approx(want[2], rel=1e-9, abs=1e-12)
        assert lc.resets - before[2] == int(want[3])
        assert lc.worst_relative_error == pytest.approx(want[4], rel=1e-9)
        seen["reset" if want[3] else "kept"] += 1
        seen["projected"] += int(want[5])
    # every part of the laws took part: resets, the projection, both sides of the trust region
    assert all(count > 0 for count in seen.values()), seen
