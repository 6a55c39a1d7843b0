"""The paper's controller: sliding variable, RISE, and an online actor–critic.

``controller.step(t, q, dq) -> tau`` is all a torque loop needs; the controller sees the measured
joint state and its own reference, never the plant's true model or disturbance.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from armrl.control import safety_kernel as guard_rows
from armrl.control import step_kernel as sk
from armrl.control.actor_critic import ActorCritic
from armrl.control.basis.base import EXTERNAL, Basis, Point, check_basis
from armrl.control.bellman import BellmanTerms
from armrl.control.controller_settings import ControllerSettings, cost_weight
from armrl.control.learning_kernel import factor_norms
from armrl.control.probe import Probe
from armrl.control.reference import Blend, Reference, Sinusoid, anchor_at_start, reference_into
from armrl.control.rise import Rise
from armrl.control.step_kernel import Joint, Mat, PerState, Scalar
from armrl.robot.model import Robot


class StepRecord:
    """What the last call of :meth:`AdpRiseController.step` computed (for logging).

    The arrays are views of the controller's buffers: they hold the last step's values until the
    next step (copy them to keep them).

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

    __slots__ = ("e", "s", "q_ref", "eps_hat", "u_actor", "u", "tau", "_scalars")

    def __init__(self, joint: np.ndarray, scalars: np.ndarray):
        self.e, self.s, self.q_ref = joint[Joint.E], joint[Joint.S], joint[Joint.Q_REF]
        self.eps_hat, self.u_actor = joint[Joint.EPS_HAT], joint[Joint.U_ACTOR]
        self.u, self.tau = joint[Joint.U], joint[Joint.TAU]
        self._scalars = scalars

    @property
    def delta(self) -> float:
        """Bellman error at the measured state."""
        return float(self._scalars[Scalar.DELTA])


class AdpRiseController(ControllerSettings):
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
            (:class:`~armrl.control.feedforward.ModelFeedforward`), or None (the paper's
            ``τ = ε̂ - u``).
        gain_schedule: ``c`` [1/s] of RISE's scheduled gain ``Ks + I = c M(q)`` at each step
            (:class:`armrl.control.gains.GainDesign`: ``schedule / period``), or None for constant
            gains.
        limit_brake: the :class:`~armrl.control.joint_limits.LimitBrake` that slows a joint near its
            limits, or None.
        watchdog: the :class:`~armrl.control.watchdog.Watchdog` that keeps the torque
            finite and within the effort limits (None: no checks).
        setup: what built it (:class:`armrl.sim.build.Setup`: drawn and starting weights, the warm
            start), reported in the summary; None for a controller built by hand.
        torque_limit: ``(n,)`` [N m]; where given, the torque is clipped to it and RISE's
            integral holds on the joints that saturate (anti-windup).
        trust_region: half-widths ``(e [rad], s [rad/s])``; where given, the measured state
            enters the learning laws only while every ``|e_i|`` and ``|s_i|`` lies within them.
            Far outside (the initial transient, with ``|s|`` in the tens), its Bellman error is
            dominated by terms of fourth order in ``x`` and can steer the weights to the
            anti-stabilizing solution of the HJB.

    ``learn``, ``actor``, ``trust_region``, ``deploy_tolerance``, ``torque_limit`` and ``Q`` are
    also attributes: set between steps, they hold from the next step on (they are written into
    the compiled step's buffers).
    """

    def __init__(  # noqa: PLR0915
        self,
        robot: Robot,
        reference: Reference,
        lambda1: np.ndarray,
        rise: Rise,
        Q: np.ndarray,
        R: np.ndarray,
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
        limit_brake=None,
        watchdog=None,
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
        self.R = R
        self.R_inv = np.linalg.inv(R)
        self.basis = basis
        self.learner = learner
        self.period = period
        self.probe = probe
        self.extrapolation = extrapolation
        self._model, self._data = robot.model, robot.model.createData()
        n, N = robot.nv, basis.size
        k = 0 if extrapolation is None else extrapolation.r.size
        b = max(1, min(batch, k))
        windows = max(1, k // np.gcd(k, b)) if k else 1
        # Row 0 is the measured state; window m adds rows 1 + (m b + j) mod k, j < b.
        self._windows = np.array(
            [[0] + [1 + (m * b + j) % k for j in range(b if k else 0)] for m in range(windows)],
            dtype=np.int64,
        )
        self._turn = np.full(windows, np.inf)  # worst error of each window when last used

        # The buffers of the compiled step (armrl.control.step_kernel names their rows).
        self._joint = np.zeros((sk.JOINT_ROWS, n))
        self._reference_rows = self._joint[: Joint.FEEDFORWARD]  # Q_REF, DQ_REF, DDQ_REF
        self._tau = self._joint[Joint.TAU]
        self._reference_views = tuple(self._reference_rows)
        self._feedforward_row = self._joint[Joint.FEEDFORWARD]  # a view, written each step
        self._mats = np.zeros((2, n, n))
        self._mats[Mat.LAMBDA1] = lambda1
        self._mats[Mat.R_FACTOR] = np.linalg.cholesky(self.R_inv)
        self._Q = cost_weight(Q, n)  # a copy: setting ``Q`` writes it in place
        freqs = np.zeros(0) if probe is None else probe.frequencies
        phases = np.zeros((n, 0)) if probe is None else probe.phases
        self._probe = np.vstack([freqs[None, :], phases])
        code, pairs, weighted = getattr(basis, "compiled", (EXTERNAL, None, False))
        self._pairs = np.zeros((2, 0), np.int64) if pairs is None else pairs
        self._external = code == EXTERNAL
        sc = np.zeros(sk.SCALARS)
        sc[Scalar.PERIOD] = period
        sc[Scalar.NOMINAL], sc[Scalar.T_LAST] = period, np.nan
        sc[Scalar.SCHEDULE] = 0.0 if gain_schedule is None else gain_schedule
        on = probe is not None and probe.config.amplitude != 0.0
        sc[Scalar.PROBE_AMPLITUDE] = probe.config.amplitude if on else 0.0
        sc[Scalar.PROBE_UNTIL] = probe.config.until if on else -np.inf
        sc[Scalar.BASIS], sc[Scalar.WEIGHTED] = code, weighted
        self._scalars = sc
        if hasattr(feedforward, "bind"):  # friction identified from the last step's torque
            feedforward.bind(
                self._joint, sc[Scalar.PERIOD : Scalar.PERIOD + 1], self._mats[Mat.LAMBDA1]
            )
        self._blend = isinstance(reference, Blend)
        nominal = reference.nominal if self._blend else reference
        # A sinusoid is evaluated inside the compiled step, unless the model's feedforward or a
        # basis evaluated in Python needs the reference before it.
        self._compiled_reference = (
            isinstance(nominal, Sinusoid) and feedforward is None and not self._external
        )
        if self._compiled_reference:
            sc[Scalar.SINUSOID] = 1.0
            sc[Scalar.BLEND_START] = np.nan
            rows = (nominal.amplitude, nominal.frequency, nominal.phase, nominal.offset)
            self._joint[Joint.AMPLITUDE : Joint.OFFSET + 1] = rows
        self._g = np.zeros((N, n))
        self._rate = np.zeros(N)
        # Row 0 holds the measured state, rows 1.. the fixed extrapolation states.
        self._phi = np.zeros((k + 1, N))
        self._Ft = np.zeros((k + 1, n, N))  # the factors of G, transposed
        self._pa = np.zeros((k + 1, N))
        self._per_state = np.zeros((5, k + 1))
        self._per_state[PerState.W_CRITIC] = 1.0
        self._per_state[PerState.W_ACTOR] = 1.0
        if extrapolation is not None:
            self._phi[1:], self._pa[1:] = extrapolation.phi, extrapolation.pa
            self._Ft[1:] = extrapolation.F.transpose(0, 2, 1)
            self._per_state[PerState.R_COST, 1:] = extrapolation.r
            self._per_state[PerState.PB, 1:] = extrapolation.pb
            self._per_state[PerState.W_CRITIC, 1:] = learner.gains.extrapolation_weight / b
            self._per_state[PerState.W_ACTOR] = self._per_state[PerState.W_CRITIC]
            self._per_state[PerState.W_ACTOR, 0] = 0.0
        factor_norms(self._Ft, learner.scale, self._per_state[PerState.NORM])  # row 0: at each step
        self.last: StepRecord | None = None
        self._record = StepRecord(self._joint, self._scalars)
        lc = self.learner
        # the brake's and the watchdog's rows (armrl.control.safety_kernel names them)
        self._guard = self._joint[Joint.GUARD :]
        self._guard[guard_rows.EFFORT] = np.inf
        self._guard[guard_rows.Q_GOOD] = np.nan
        if limit_brake is not None:
            limit_brake.attach(self._guard[: guard_rows.BRAKE_ROWS])
            sc[Scalar.BRAKE_ON], sc[Scalar.BRAKE_SCHEDULE] = 1.0, limit_brake.schedule
        # every array control_step takes after (t, q, dq, M, C), in its order
        self._buffers = (
            self._joint, self._mats, self._Q, self._probe, self._scalars, rise.coeffs,
            rise.state, self._g, self._rate, self._pairs, self._phi, self._Ft, self._pa,
            self._per_state, self._windows, self._turn, lc.weights, lc.gammas, lc.law, lc.stats,
        )  # fmt: skip
        self.limit_brake = limit_brake
        self._watchdog = None
        self._actor_starting = False  # the actor's input applied from the next step, untested
        self.torque_limit = torque_limit
        self.watchdog = watchdog
        self.trust_region, self.deploy_tolerance = trust_region, deploy_tolerance
        self.learn, self.actor = learn, actor
        # [s] when the actor's input was first applied (NaN: not yet, or never)
        sc[Scalar.DEPLOYED_AT] = 0.0 if deploy_tolerance is None and actor else np.nan
        self._actor_starting = False  # the setters above built it; nothing was switched on
        self._in_python = self._python_work()

    @property
    def watchdog(self):
        """The :class:`~armrl.control.watchdog.Watchdog` whose checks the step runs, or None."""
        return self._watchdog

    @watchdog.setter
    def watchdog(self, watchdog) -> None:
        """Attach ``watchdog`` (its checks on in the compiled step), or with None detach it."""
        self._watchdog = watchdog
        self._joint[Joint.LIMIT] = self._own_limit  # the watchdog's limit goes with it
        if watchdog is None:
            self._scalars[Scalar.WATCH] = self._scalars[Scalar.CHECK_LEARNING] = 0.0
        else:
            watchdog.attach(self, self._joint, self._scalars)  # the lower of the two limits

    @property
    def reference_state(self) -> np.ndarray:
        """``(q_ref, q̇_ref, q̈_ref)`` of the last step, ``(3, n)`` (a view)."""
        return self._reference_rows

    @property
    def batch_size(self) -> int:
        """How many extrapolation states each step uses (0 without extrapolation)."""
        return self._windows.shape[1] - 1

    @property
    def clipped_steps(self) -> int:
        """Steps whose torque the limit clipped."""
        return int(self._scalars[Scalar.CLIPPED])

    @property
    def deployed_at(self) -> float | None:
        """[s] when the actor's input was first applied, or None (not yet, or never)."""
        t = float(self._scalars[Scalar.DEPLOYED_AT])
        return None if np.isnan(t) else t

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

    def close_deployment(self) -> None:
        """Withhold the actor's input until the weights pass the deployment test again."""
        self._turn[:] = np.inf

    def reset(self) -> None:
        """Restart RISE (its ``s(0)`` and integral) and the clock; the learned weights are kept."""
        self.rise.reset()
        self._scalars[Scalar.T_LAST] = np.nan

    def step(self, t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Torque ``τ`` ``(n,)`` [N m] for the measured ``q``, ``q̇`` at time ``t`` [s].

        RISE and the learning laws advance by the time since the last sample used (a missed
        sample, or a late one, counts as such) where it lies within ``(0, 10 T]``; else by the
        period ``T``. The brake and the watchdog's checks are part of the compiled step; the
        watchdog acts in Python only on a step where something is wrong.
        """
        model, data = self._model, self._data
        M = pin.crba(model, data, q)
        C = pin.computeCoriolisMatrix(model, data, q, dq)
        if self._in_python:
            self._before_step(t, q, dq, M, C)
        code = sk.control_step(t, q, dq, M, C, *self._buffers)
        if code > guard_rows.SATURATED:  # only with a watchdog: it acts
            if code == guard_rows.BAD_MEASUREMENT:
                return self.watchdog.held_torque(t)
            self.watchdog.act(code, t, q, dq, M)
        self.last = self._record
        return self._tau.copy()

    def _before_step(self, t, q, dq, M, C) -> None:
        """What the step needs from Python: a blend anchored, a reference, ``f̂``, a basis."""
        finite = _finite(q, dq)
        if self._actor_starting:  # set on without a test: applied from this step
            self._actor_starting = False
            self._scalars[Scalar.DEPLOYED_AT] = t
            self._in_python = self._python_work()
        if self._blend and not self.reference.anchored and finite:
            self._anchor(t, q, dq)
            self._in_python = self._python_work()
        if not self._compiled_reference:
            reference_into(self.reference, t, self._reference_rows)
        if self.feedforward is not None:
            self._feedforward_row[:] = self.feedforward(*self._reference_views)
        if self._external and finite:
            self._basis_in_python(q, dq, M, C)

    def _python_work(self) -> bool:
        """Whether a step has work to do in Python before the compiled call."""
        anchor = self._blend and not self.reference.anchored
        return (
            anchor
            or not self._compiled_reference
            or self.feedforward is not None
            or self._external
            or self._actor_starting
        )

    def _anchor(self, t: float, q: np.ndarray, dq: np.ndarray) -> None:
        """Start a blended reference at the first measurement (its terms go to the step)."""
        reference = self.reference
        anchor_at_start(reference, t, q, dq)
        if self._compiled_reference:
            self._joint[Joint.BLEND_Q], self._joint[Joint.BLEND_V] = (
                reference.dq0,
                reference.dv0,
            )
            self._scalars[Scalar.BLEND_START] = reference.t0
            self._scalars[Scalar.BLEND_DURATION] = reference.duration

    def _basis_in_python(self, q, dq, M, C) -> None:
        """``∂ψ/∂s`` and ``dψ/dt`` at the measured state of a basis the step cannot compile."""
        q_ref, dq_ref, ddq_ref = self._reference_views
        e = q_ref - q
        lam_e = self.lambda1 @ e
        s = dq_ref - dq + lam_e
        p = Point(e, s, q_ref.copy(), dq_ref.copy(), ddq_ref.copy(), q, dq, M, C)
        self._g[:] = self.basis.grad_s(p)
        self._rate[:] = self.basis.rate(p, s - lam_e, -np.linalg.solve(M, C @ s))


def _finite(q: np.ndarray, dq: np.ndarray) -> bool:
    return bool(np.isfinite(q).all() and np.isfinite(dq).all())
