"""The paper's Case 1 as a plain NumPy loop: the yardstick `armrl bench` measures armrl against.

What a user would write from the paper alone: the closed-form model of its 2-DOF arm (eq. (28),
rho = (5, 1, 1, 1.2 g, g)), classical RK4 at 1 ms with the torque held, RISE (25)-(26), the basis
(30), the on-trajectory critic law (21)-(23) with covariance resetting and the actor law (24)
(without the printed 1/2) with ``ka1 = 0`` (with the paper's 0.01 and the on-trajectory term
this explicit-Euler loop overflows from a random start), the probe of the scenario; no
extrapolation, no compiled code, no Pinocchio. It learns the anti-stabilizing solution of the
HJB, as the paper's on-trajectory laws do from its random start: it is a yardstick of speed.

    python benchmarks/numpy_baseline.py [seconds]     # simulated seconds (default 150)
"""

from __future__ import annotations

import sys
import time

import numpy as np

G0 = 9.81  # [m/s^2]
RHO = (5.0, 1.0, 1.0, 1.2 * G0, G0)
LAMBDA1 = np.array([[15.6, 10.6], [10.6, 10.4]])  # [1/s]
KS, LAMBDA2, GAMMA1 = np.array([140.0, 20.0]), np.array([60.0, 35.0]), np.array([5.0, 5.0])
Q = np.array([[40, 2, -4, 4], [2, 40, 4, -6], [-4, 4, 4, 0], [4, -6, 0, 4]], float)
R_INV = np.linalg.inv(0.25 * np.eye(2))
KC, NU, KA1, KA2, PHI1 = 800.0, 1.0, 0.0, 1.0, 0.01
GAMMA0 = np.diag([100.0, 300.0, 300.0, 1.0, 1.0, 1.0, 1.0, 1.0])
PROBE_W = np.array([0.7, 1.9, 3.1, 5.3, 8.9])  # [rad/s]


def model(q, dq):
    """``M``, ``C``, ``G`` of eq. (28)."""
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    p1, p2, p3, p4, p5 = RHO
    M = np.array([[p1 + 2 * p2 * c2, p3 + p2 * c2], [p3 + p2 * c2, p3]])
    C = p2 * s2 * np.array([[-dq[1], -dq[0] - dq[1]], [dq[0], 0.0]])
    G = np.array([p4 * np.cos(q[0]) + p5 * np.cos(q[0] + q[1]), p5 * np.cos(q[0] + q[1])])
    return M, C, G


def accel(q, dq, tau, t):
    """``q̈`` of the plant under ``tau`` and the disturbance ``d = 50 [sin t, cos t]``."""
    M, C, G = model(q, dq)
    d = np.array([50 * np.sin(t), 50 * np.cos(t)])
    return np.linalg.solve(M, tau - C @ dq - G - d)


def reference(t):
    """``3 sin t``, ``3 cos t`` and its derivatives."""
    return (
        np.array([3 * np.sin(t), 3 * np.cos(t)]),
        np.array([3 * np.cos(t), -3 * np.sin(t)]),
        np.array([-3 * np.sin(t), -3 * np.cos(t)]),
    )


def basis_terms(e, s, q, dq, de, ds):
    """``∂ψ/∂s`` (8, 2) and ``dψ/dt`` (8,) of the basis (30)."""
    c, dc = np.cos(q[1]), -np.sin(q[1]) * dq[1]
    g = np.array(
        [[0, 0], [0, 0], [0, 0], [2 * s[0], 0], [2 * s[0] * c, 0], [s[1], s[0]],
         [s[1] * c, s[0] * c], [0, 2 * s[1]]]
    )  # fmt: skip
    cross = ds[0] * s[1] + s[0] * ds[1]
    rate = np.array(
        [2 * e[0] * de[0], de[0] * e[1] + e[0] * de[1], 2 * e[1] * de[1], 2 * s[0] * ds[0],
         2 * s[0] * ds[0] * c + s[0] ** 2 * dc, cross, cross * c + s[0] * s[1] * dc,
         2 * s[1] * ds[1]]
    )  # fmt: skip
    return g, rate


def run(duration: float = 150.0, seed: int = 0) -> dict:
    """Simulate ``duration`` [s]; return the wall time [s], the steps and the final weights."""
    rng = np.random.default_rng(seed)
    dt = 1e-3  # [s]
    q, dq = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
    Wc, Wa = rng.uniform(-1, 1, 8), rng.uniform(-1, 1, 8)
    gamma = GAMMA0.copy()
    phases = rng.uniform(0, 2 * np.pi, (2, PROBE_W.size))
    s0, rho = None, np.zeros(2)
    steps = int(round(duration / dt))
    start = time.perf_counter()
    for k in range(steps):
        t = k * dt
        q_ref, dq_ref, _ = reference(t)
        e = q_ref - q
        s = dq_ref - dq + LAMBDA1 @ e
        if s0 is None:
            s0 = s.copy()
        eps_hat = (KS + 1) * (s - s0) + rho  # RISE
        rho = rho + dt * ((KS + 1) * LAMBDA2 * s + GAMMA1 * np.sign(s))
        M, C, _ = model(q, dq)
        M_inv = np.linalg.inv(M)
        g, rate = basis_terms(e, s, q, dq, s - LAMBDA1 @ e, -M_inv @ C @ s)
        D = g @ M_inv
        G = D @ R_INV @ D.T
        u_actor = -R_INV @ D.T @ Wa
        sigma = rate - G @ Wa
        x = np.concatenate([e, s])
        delta = Wc @ sigma + 0.5 * x @ Q @ x + 0.5 * Wa @ G @ Wa
        norm = 1 + NU * sigma @ gamma @ sigma
        Wc = Wc - dt * KC * gamma @ sigma * delta / norm
        gamma = gamma - dt * KC * gamma @ np.outer(sigma, sigma) @ gamma / norm
        if np.linalg.eigvalsh(gamma)[0] <= PHI1:  # covariance resetting
            gamma = GAMMA0.copy()
        Wa = Wa - dt * (KA1 / np.sqrt(1 + sigma @ sigma) * G @ (Wa - Wc) * delta + KA2 * (Wa - Wc))
        probe = np.sin(PROBE_W * t + phases).sum(axis=1) if t < 100.0 else np.zeros(2)
        tau = eps_hat - (u_actor + probe)
        a1 = accel(q, dq, tau, t)
        q2, v2 = q + 0.5 * dt * dq, dq + 0.5 * dt * a1
        a2 = accel(q2, v2, tau, t + 0.5 * dt)
        q3, v3 = q + 0.5 * dt * v2, dq + 0.5 * dt * a2
        a3 = accel(q3, v3, tau, t + 0.5 * dt)
        q4, v4 = q + dt * v3, dq + dt * a3
        a4 = accel(q4, v4, tau, t + dt)
        q = q + dt / 6 * (dq + 2 * (v2 + v3) + v4)
        dq = dq + dt / 6 * (a1 + 2 * (a2 + a3) + a4)
    wall = time.perf_counter() - start
    return {"wall_s": wall, "steps": steps, "critic_weights": Wc, "actor_weights": Wa}


if __name__ == "__main__":
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 150.0
    out = run(seconds)
    print(
        f"{seconds:g} s simulated in {out['wall_s']:.2f} s wall "
        f"({out['wall_s'] / out['steps'] * 1e6:.0f} µs per 1 ms step, "
        f"{seconds / out['wall_s']:.1f}x real time); critic weights "
        + " ".join(f"{w:.3f}" for w in out["critic_weights"])
    )
