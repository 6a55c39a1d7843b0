import numpy as np
import pytest

from armrl.control import Rise, RiseGains, gain_condition

PAPER = RiseGains(
    ks=np.array([140.0, 20.0]), lambda2=np.array([60.0, 35.0]), gamma1=np.array([5.0, 5.0])
)


def test_paper_case1_gains_violate_condition_27():
    report = gain_condition(PAPER, zeta1=50.0, zeta2=50.0)
    assert report["holds"] is False
    assert report["required"] == pytest.approx([50 + 50 / 60, 50 + 50 / 35])
    assert gain_condition(PAPER, zeta1=1.0, zeta2=10.0)["holds"] is True


def test_rise_estimate_follows_25_26():
    rise = Rise(PAPER)
    dt = 1e-3
    s_seq = [np.array([0.2, -0.1]), np.array([0.1, 0.05]), np.array([-0.3, 0.2])]
    rho = np.zeros(2)
    k1 = PAPER.ks + 1
    for s in s_seq:
        eps = rise.estimate(s, dt)
        np.testing.assert_allclose(eps, k1 * (s - s_seq[0]) + rho)
        rho = rho + dt * (k1 * PAPER.lambda2 * s + PAPER.gamma1 * np.sign(s))


def test_with_scheduled_gains_the_start_leaves_no_term_that_moves_with_q():
    # Two estimators fed the same s and mass matrix after their first samples, which differ:
    # once the start's offset has faded their estimates differ by a constant (the integral
    # removes it), not by a term (Ks + I)(q) s(0) that moves with the configuration.
    dt, c = 1e-3, 50.0  # [s], [1/s]
    a, b = Rise(PAPER), Rise(PAPER)
    M0 = np.array([[2.0, 0.3], [0.3, 1.0]])
    a.estimate(np.array([3.0, -2.0]), dt, c * M0)
    b.estimate(np.array([-1.0, 0.5]), dt, c * M0)
    gaps = []
    for k in range(12000):  # 12 s: 24 time constants of the fading
        M = M0 * (1.0 + 0.5 * np.sin(0.005 * k))
        s = np.array([0.01 * np.cos(0.01 * k), 0.02 * np.sin(0.007 * k)])
        gaps.append(a.estimate(s, dt, c * M) - b.estimate(s, dt, c * M))
    late = np.array(gaps[-2000:])  # over the last 2 s, M swings by ±50 %
    assert np.ptp(late, axis=0).max() <= 1e-6


def test_the_start_offset_fades_without_overshoot_at_a_slow_rate():
    from armrl.control.rise import FADE, S0, STATE_ROWS, rise_step

    coeffs, state = np.ones((3, 2)), np.full((STATE_ROWS, 2), np.nan)
    s, dt = np.array([0.2, -0.1]), 2.0 * FADE  # [s]: a controller slower than 1/FADE
    rise_step(s, coeffs, state, dt, 1.0, np.eye(2), np.zeros(2))
    np.testing.assert_allclose(state[S0], s * np.exp(-dt / FADE))  # decayed, not flipped sign
