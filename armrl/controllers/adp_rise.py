"""The paper's controller: sliding variable, RISE, and an online actor–critic.

``controller.step(t, q, dq) -> tau`` is all a torque loop needs; the controller sees the measured
joint state and its own reference, never the plant's true model or disturbance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armrl.basis.base import Basis, Point, check_basis
from armrl.controllers.actor_critic import ActorCritic
from armrl.controllers.bellman import BellmanTerms
from armrl.controllers.learning_kernel import bellman_errors, measured_row
from armrl.controllers.probe import Probe
from armrl.controllers.rise import Rise
from armrl.reference import Reference, anchor_at_start
from armrl.robot import Robot


@dataclass(slots=True)
class StepRecord:
    """What the last call of :meth:`AdpRiseController.step` computed (for logging).

    Attributes:
        e, s: tracking error [rad] and sliding variable [rad/s], ``(n,)``.
        q_ref: reference ``(n,)``.
        eps_hat: the estimate of ``f + d`` [N m], ``(n,)``: RISE's ``ε̂``, plus the model's
            ``f̂`` where there is feedforward.
        u_actor: actor's input ``û`` [N m], ``(n,)``.
        u: input of the nominal system, ``û`` plus the probe [N m], ``(n,)``.
        tau: torque ``ε̂ - u`` [N m], ``(n,)``.
        delta: Bellman error at the measured state.
    """

    e: np.ndarray
    s: np.ndarray
    q_ref: np.ndarray
    eps_hat: np.ndarray
    u_actor: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    delta: float


class AdpRiseController:
    """``τ = ε̂ - u`` with ``ε̂`` from RISE and ``u = û + probe`` from the actor (paper eq. (7)).

    Args:
        robot: the controller's model (may differ from the plant's).
        reference: the reference and its exosystem.
        lambda1: ``λ1`` ``(n, n)``, symmetric positive definite [1/s].
        rise: the RISE estimator.
        Q, R: cost weights ``(2n, 2n)`` and ``(n, n)``.
        basis: the critic/actor basis.
        learner: actor–critic weights and update.
        period: control period [s] (RISE and the learning laws are integrated with it).
        probe: exploration signal, or None.
        extrapolation: Bellman terms at fixed extrapolation states, or None (on-trajectory only).
            Each step uses ``batch`` of them, taken in turn, so that over several steps a pool
            larger than the basis identifies every weight at the cost of ``batch`` per step.
            With them, the actor's gradient term (the ``ka1`` term of (24)) uses the
            extrapolation states only: at the measured state, far from the reference, that term
            grows like ``|x|²`` and, where ``δ < 0``, drives ``Ŵa`` away from ``Ŵc``.
        learn: update the weights (False freezes them).
        actor: apply the actor's input (False gives RISE alone).
        deploy_tolerance: where given, the actor's input is applied only while the weights
            solve the HJB at every extrapolation state (over the last full turn of batches) to
            within this Bellman error relative to the running cost; until then RISE acts alone.
        feedforward: ``f̂(q_ref, q̇_ref, q̈_ref) -> (n,)`` [N m] added to the torque
            (:class:`~armrl.controllers.feedforward.ModelFeedforward`), or None (the paper's
            ``τ = ε̂ - u``).
        gain_schedule: ``M -> Ks + I`` ``(n, n)`` for RISE at each step
            (:meth:`armrl.gains.GainDesign.k`), or None for constant gains.
        setup: what built it (:class:`armrl.build.Setup`: drawn and starting weights, the warm
            start), reported in the summary; None for a controller built by hand.
        torque_limit: ``(n,)`` [N m]; where given, the torque is clipped to it and RISE's
            integral holds on the joints that saturate (anti-windup).
        trust_region: half-widths ``(e [rad], s [rad/s])``; where given, the measured state
            enters the learning laws only while every ``|e_i|`` and ``|s_i|`` lies within them.
            Far outside (the initial transient, with ``|s|`` in the tens), its Bellman error is
            dominated by terms of fourth order in ``x`` and can steer the weights to the
            anti-stabilizing solution of the HJB.
    """

    def __init__(
        self,
        robot: Robot,
        reference: Reference,
        lambda1: np.ndarray,
        rise: Rise,
        Q: np.ndarray,  # noqa: N803
        R: np.ndarray,  # noqa: N803
        basis: Basis,
        learner: ActorCritic,
        period: float,
        probe: Probe | None = None,
        extrapolation: BellmanTerms | None = None,
        learn: bool = True,
        actor: bool = True,
        trust_region: tuple[float, float] | None = None,
        batch: int = 30,
        torque_limit: np.ndarray | None = None,
        deploy_tolerance: float | None = None,
        feedforward=None,
        gain_schedule=None,
        setup=None,
    ):
        check_basis(basis)
        self.setup = setup
        self.feedforward = feedforward
        self.gain_schedule = gain_schedule
        self.robot = robot
        self.reference = reference
        self.lambda1 = lambda1
        self.rise = rise
        self.Q = Q
        self.R = R
        self.R_inv = np.linalg.inv(R)
        self.basis = basis
        self.learner = learner
        self.period = period
        self.probe = probe
        self.extrapolation = extrapolation
        self.learn = learn
        self.actor = actor
        self.trust_region = trust_region
        self.torque_limit = torque_limit
        self.clipped_steps = 0  # steps whose torque the limit clipped
        self._half = np.array(trust_region if trust_region is not None else (np.inf, np.inf))
        self.last: StepRecord | None = None
        N = basis.size  # noqa: N806
        k = 0 if extrapolation is None else extrapolation.r.size
        b = max(1, min(batch, k))
        windows = max(1, k // np.gcd(k, b)) if k else 1
        # Row 0 is the measured state; window m adds rows 1 + (m b + j) mod k, j < b.
        self._windows = np.array(
            [[0] + [1 + (m * b + j) % k for j in range(b if k else 0)] for m in range(windows)]
        )
        self._step = 0
        self.deploy_tolerance = deploy_tolerance
        self._turn = np.full(self._windows.shape[0], np.inf)  # worst error of each batch
        # [s] when the actor's input was first applied (None: not yet, or never)
        self.deployed_at: float | None = 0.0 if deploy_tolerance is None and actor else None
        # Row 0 holds the measured state, rows 1.. the fixed extrapolation states.
        self._phi = np.zeros((k + 1, N))
        self._G = np.zeros((k + 1, N, N))
        self._pa = np.zeros((k + 1, N))
        self._pb = np.zeros(k + 1)
        self._r = np.zeros(k + 1)
        self._w = np.ones(k + 1)
        self._w_actor = None
        if extrapolation is not None:
            self._pa[1:], self._pb[1:] = extrapolation.pa, extrapolation.pb
            self._phi[1:], self._G[1:], self._r[1:] = (
                extrapolation.phi,
                extrapolation.G,
                extrapolation.r,
            )
            self._w[1:] = learner.gains.extrapolation_weight / b
            self._w_actor = self._w.copy()
            self._w_actor[0] = 0.0

    @property
    def batch_size(self) -> int:
        """How many extrapolation states each step uses (0 without extrapolation)."""
        return self._windows.shape[1] - 1

    def nonfinite(self) -> str | None:
        """What in the controller is not finite (weights, ``Γ``, RISE, torque), or None.

        E.g. ``"not finite: the actor weights, the torque"``.
        """
        lc, last = self.learner, self.last
        parts = {
            "the critic weights": lc.Wc,
            "the actor weights": lc.Wa,
            "the critic's gain matrix Gamma": lc.gamma_inv,
            "RISE's estimate": None if last is None else last.eps_hat,
            "the measured state's Bellman error": None if last is None else last.delta,
            "the torque": None if last is None else last.tau,
        }
        bad = [name for name, v in parts.items() if v is not None and not np.all(np.isfinite(v))]
        return "not finite: " + ", ".join(bad) if bad else None

    def reset(self) -> None:
        """Restart RISE (its ``s(0)`` and integral); the learned weights are kept."""
        self.rise.reset()

    def step(self, t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Torque ``τ`` ``(n,)`` [N m] for the measured ``q``, ``q̇`` at time ``t`` [s]."""
        anchor_at_start(self.reference, t, q, dq)
        q_ref, dq_ref, ddq_ref = self.reference(t)
        e = q_ref - q
        lam_e = self.lambda1 @ e
        s = dq_ref - dq + lam_e

        robot = self.robot
        M = robot.mass_matrix(q)  # noqa: N806
        C = robot.coriolis_matrix(q, dq)  # noqa: N806
        M_inv = robot.mass_matrix_inverse(q)  # noqa: N806
        k1 = None if self.gain_schedule is None else self.gain_schedule(M)
        eps_hat = self.rise.estimate(s, self.period, k1)
        p = Point(e, s, q_ref, dq_ref, ddq_ref, q, dq, M, C)
        lc = self.learner
        phi_drift = self.basis.rate(p, s - lam_e, -M_inv @ (C @ s))
        u_actor = measured_row(
            self.basis.grad_s(p),
            phi_drift,
            M_inv,
            self.R_inv,
            e,
            s,
            self.Q,
            lc.Wa,
            self._phi,
            self._G,
            self._r,
            self._w,
            1.0,
            self._half,
            self._pa,
            self._pb,
        )
        if not self.actor:
            u_actor[:] = 0.0
        window = self._step % self._windows.shape[0]
        rows = self._windows[window]
        self._step += 1
        if self.learn:
            delta0 = lc.update(
                self.period,
                self._phi,
                self._G,
                self._r,
                self._w,
                self._w_actor,
                rows,
                self._pa,
                self._pb,
            )
            self._turn[window] = lc.worst_relative_error
        else:  # frozen weights: the same errors, without the step
            _, delta, rest = bellman_errors(self._phi, self._G, self._r, lc.Wc, lc.Wa, rows)
            delta0 = float(delta[0])
            self._turn[window] = np.max(
                np.abs(delta[1:]) / np.maximum(rest[1:], 1e-300), initial=0.0
            )
        if self.deploy_tolerance is not None and self.actor:
            if self._turn.max() > self.deploy_tolerance:
                u_actor[:] = 0.0
            elif self.deployed_at is None:
                self.deployed_at = t
        u = u_actor + self.probe(t) if self.probe is not None else u_actor
        if self.feedforward is not None:  # the estimate of f + d is then f̂ + ε̂
            eps_hat = eps_hat + self.feedforward(q_ref, dq_ref, ddq_ref)
        tau = eps_hat - u
        if self.torque_limit is not None:
            clipped = np.clip(tau, -self.torque_limit, self.torque_limit)
            saturated = clipped != tau
            if saturated.any():
                self.rise.hold(saturated)
                self.clipped_steps += 1
                tau = clipped
        self.last = StepRecord(e, s, q_ref, eps_hat, u_actor, u, tau, delta0)
        return tau
