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
from armrl.control.basis.base import EXTERNAL, Point, check_basis
from armrl.control.controller_config import ControllerConfig
from armrl.control.controller_settings import ControllerSettings
from armrl.control.reference import Blend, Reference, Sinusoid, anchor_at_start, reference_into
from armrl.control.rise import Rise
from armrl.control.step_kernel import Joint, Mat, Scalar
from armrl.control.step_state import new_state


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
        config: what it is built from (model, gains, cost, basis, rate, the settings' start).
        reference: the reference and its exosystem.
        rise: the RISE estimator.
        learner: actor–critic weights and update.
        limit_brake: the :class:`~armrl.control.joint_limits.LimitBrake` that slows a joint near its
            limits, or None.
        watchdog: the :class:`~armrl.control.watchdog.Watchdog` that keeps the torque
            finite and within the effort limits (None: no checks).
        setup: what built it (:class:`armrl.sim.build.Setup`: drawn and starting weights, the warm
            start), reported in the summary; None for a controller built by hand.

    The compiled step's arrays are :attr:`step_state`. ``learn``, ``actor``, ``trust_region``,
    ``deploy_tolerance``, ``torque_limit`` and ``Q`` are also attributes: set between steps, they
    hold from the next step on (they are written into the step's arrays). The brake and the
    watchdog act on the controller through its methods (:meth:`freeze_learning`,
    :meth:`restore_learning`, :meth:`rise_alone`, :meth:`restore_rise`, ...), never on its arrays.
    """

    def __init__(self, config: ControllerConfig, *, reference: Reference, rise: Rise,
                 learner: ActorCritic, limit_brake=None, watchdog=None, setup=None):  # fmt: skip
        check_basis(config.basis)
        self.config, self.setup = config, setup
        self.reference, self.rise, self.learner = reference, rise, learner
        self.extrapolation = config.extrapolation  # setting ``Q`` replaces its running costs
        self._model, self._data = config.robot.model, config.robot.model.createData()
        self._blend = isinstance(reference, Blend)
        nominal = reference.nominal if self._blend else reference
        self._external = getattr(config.basis, "compiled", (EXTERNAL,))[0] == EXTERNAL
        # A sinusoid is evaluated inside the compiled step, unless the model's feedforward or a
        # basis evaluated in Python needs the reference before it.
        self._compiled_reference = (
            isinstance(nominal, Sinusoid) and config.feedforward is None and not self._external
        )
        st = new_state(config, rise, learner, nominal if self._compiled_reference else None)
        self.step_state = st
        self._arrays = tuple(st)  # the same arrays: ``*`` on a plain tuple copies nothing
        self._reference_rows = st.joint[: Joint.FEEDFORWARD]  # Q_REF, DQ_REF, DDQ_REF
        self._reference_views = tuple(self._reference_rows)
        self._tau = st.joint[Joint.TAU]
        self._feedforward_row = st.joint[Joint.FEEDFORWARD]  # a view, written each step
        self._feedforward = config.feedforward  # read each step: no property on that path
        self._record = StepRecord(st.joint, st.scalars)
        self.last: StepRecord | None = None
        if hasattr(config.feedforward, "bind"):  # friction identified from the last step's torque
            period = st.scalars[Scalar.PERIOD : Scalar.PERIOD + 1]
            config.feedforward.bind(st.joint, period, st.mats[Mat.LAMBDA1])
        self.limit_brake = limit_brake
        if limit_brake is not None:
            self._attach_brake(limit_brake)
        self._start_settings(config, watchdog)

    def _start_settings(self, config: ControllerConfig, watchdog) -> None:
        """The settings' starting values, the torque limit and the watchdog written in."""
        self._watchdog = None
        self._actor_starting = False  # the actor's input applied from the next step, untested
        self._in_python = True
        self.torque_limit = config.torque_limit
        self.watchdog = watchdog
        self.trust_region, self.deploy_tolerance = config.trust_region, config.deploy_tolerance
        self.learn, self.actor = config.learn, config.actor
        # [s] when the actor's input was first applied (NaN: not yet, or never)
        applied = config.deploy_tolerance is None and config.actor
        self.step_state.scalars[Scalar.DEPLOYED_AT] = 0.0 if applied else np.nan
        self._actor_starting = False  # the setters above built it; nothing was switched on
        self._in_python = self._python_work()

    def _attach_brake(self, brake) -> None:
        """The brake's rows written into the step's, its count read from there."""
        rows = self.step_state.guard[: guard_rows.BRAKE_ROWS]
        rows[:] = brake.rows
        sc = self.step_state.scalars
        sc[Scalar.BRAKE_ON], sc[Scalar.BRAKE_SCHEDULE] = 1.0, brake.schedule
        counts = rows[guard_rows.BRAKE_ROWS - 1].view()  # the last of its rows: the count
        counts.flags.writeable = False
        brake.attach(counts)

    robot = property(lambda self: self.config.robot, doc="The controller's model.")
    lambda1 = property(lambda self: self.config.lambda1, doc="``λ1`` ``(n, n)`` [1/s].")
    R = property(lambda self: self.config.R, doc="The input's cost weight ``(n, n)``.")
    R_inv = property(lambda self: self.config.R_inv, doc="``R⁻¹`` ``(n, n)``.")
    basis = property(lambda self: self.config.basis, doc="The critic/actor basis.")
    period = property(lambda self: self.config.period, doc="The control period [s].")
    probe = property(lambda self: self.config.probe, doc="The exploration signal, or None.")
    feedforward = property(
        lambda self: self.config.feedforward, doc="``f̂(q_ref, q̇_ref, q̈_ref)``, or None."
    )
    gain_schedule = property(
        lambda self: self.config.gain_schedule, doc="``c`` [1/s] of RISE's scheduled gain, or None."
    )

    @property
    def watchdog(self):
        """The :class:`~armrl.control.watchdog.Watchdog` whose checks the step runs, or None."""
        return self._watchdog

    @watchdog.setter
    def watchdog(self, watchdog) -> None:
        """Attach ``watchdog`` (its checks on in the compiled step), or with None detach it.

        The torque limit becomes the lower of the controller's own and the watchdog's: one
        clip, RISE's integral held on the clipped joints and the step counted, whatever path the
        torque took.
        """
        self._watchdog = watchdog
        joint, sc = self.step_state.joint, self.step_state.scalars
        joint[Joint.LIMIT] = self._own_limit  # the watchdog's limit goes with it
        if watchdog is None:
            sc[Scalar.WATCH] = sc[Scalar.CHECK_LEARNING] = 0.0
            return
        np.minimum(joint[Joint.LIMIT], watchdog.limit, out=joint[Joint.LIMIT])
        self.step_state.guard[guard_rows.EFFORT] = watchdog.effort
        sc[Scalar.WATCH], sc[Scalar.CHECK_LEARNING] = 1.0, 1.0
        sc[Scalar.WEIGHT_LIMIT2] = watchdog.weight_limit**2
        sc[Scalar.NEXT_COPY] = watchdog.snapshot
        watchdog.attach(self)

    @property
    def reference_state(self) -> np.ndarray:
        """``(q_ref, q̇_ref, q̈_ref)`` of the last step, ``(3, n)`` (a view)."""
        return self._reference_rows

    @property
    def batch_size(self) -> int:
        """How many extrapolation states each step uses (0 without extrapolation)."""
        return self.step_state.windows.shape[1] - 1

    @property
    def clipped_steps(self) -> int:
        """Steps whose torque the limit clipped."""
        return int(self.step_state.scalars[Scalar.CLIPPED])

    @property
    def deployed_at(self) -> float | None:
        """[s] when the actor's input was first applied, or None (not yet, or never)."""
        t = float(self.step_state.scalars[Scalar.DEPLOYED_AT])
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
        self.step_state.turn[:] = np.inf

    def reset(self) -> None:
        """Restart RISE (its ``s(0)`` and integral) and the clock; the learned weights are kept."""
        self.rise.reset()
        self.step_state.scalars[Scalar.T_LAST] = np.nan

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
        code = sk.control_step(t, q, dq, M, C, *self._arrays)  # StepState's, in its order
        if code > guard_rows.SATURATED:  # only with a watchdog: it acts
            if code == guard_rows.BAD_MEASUREMENT:
                return self.watchdog.held_torque(t)
            self.last = self._record
            self.watchdog.act(code, t, q, dq, M)
        self.last = self._record
        return self._tau.copy()

    # What the watchdog does to the controller, through these alone.

    @property
    def steps_taken(self) -> int:
        """Steps that used their sample (a held measurement's sample is not one)."""
        return int(self.step_state.scalars[Scalar.STEPS])

    def last_reading(self) -> np.ndarray:
        """Each joint's last finite position ``(n,)`` (NaN where none yet): a copy."""
        return self.step_state.guard[guard_rows.Q_GOOD].copy()

    def last_torque(self) -> np.ndarray:
        """The last torque sent ``(n,)`` [N m]: a copy."""
        return self.step_state.guard[guard_rows.LAST_TAU].copy()

    def hold_torque(self, tau: np.ndarray) -> bool:
        """Make ``tau`` ``(n,)`` [N m], clipped to the torque limit, the last torque sent.

        Returns whether the clip changed it.
        """
        limit = self.step_state.joint[Joint.LIMIT]
        last = self.step_state.guard[guard_rows.LAST_TAU]
        last[:] = np.clip(tau, -limit, limit)
        return bool(np.any(last != tau))

    def count_clipped(self) -> None:
        """Count one more step whose torque the limit clipped (:attr:`clipped_steps`)."""
        self.step_state.scalars[Scalar.CLIPPED] += 1

    def next_snapshot(self, t: float) -> None:
        """Tell the step when the watchdog's next copy of the weights is due, ``t`` [s]."""
        self.step_state.scalars[Scalar.NEXT_COPY] = t

    def restore_learning(self, weights: np.ndarray) -> None:
        """``(Ŵc, Ŵa) ← weights`` ``(2, N)``, ``Γ ← Γ(0)``; the deployment test starts again."""
        self.learner.weights[:2] = weights
        self.learner.reset_covariance()
        self.close_deployment()

    def freeze_learning(self) -> None:
        """Learning off and the actor's input off from now on, and no more checks of them."""
        self.learn = self.actor = False
        self.step_state.scalars[Scalar.CHECK_LEARNING] = 0.0

    def rise_alone(self, t: float, q: np.ndarray, dq: np.ndarray, M: np.ndarray) -> int:
        """This step's torque from RISE alone (``f̂ + ε̂``), braked and clipped; its code.

        The actor's input and the Bellman error are cleared; the code is
        :func:`~armrl.control.step_kernel.settle_torque`'s, without ``SNAPSHOT``.
        """
        st = self.step_state
        joint, scalars = st.joint, st.scalars
        joint[Joint.TAU] = joint[Joint.EPS_HAT]
        joint[Joint.U_ACTOR] = 0.0
        joint[Joint.U] = 0.0
        scalars[Scalar.DELTA] = np.nan
        code = sk.settle_torque(t, q, dq, M, joint, st.rise_state, scalars)
        return code % guard_rows.SNAPSHOT

    def restore_rise(self) -> None:
        """RISE's state of the sample before, and this step's torque the last one sent."""
        st = self.step_state
        np.copyto(st.rise_state, st.guard[guard_rows.RISE_SAVED :])
        st.joint[Joint.TAU] = st.guard[guard_rows.LAST_TAU]

    # What a step needs from Python.

    def _before_step(self, t, q, dq, M, C) -> None:
        """What the step needs from Python: a blend anchored, a reference, ``f̂``, a basis."""
        finite = _finite(q, dq)
        if self._actor_starting:  # set on without a test: applied from this step
            self._actor_starting = False
            self.step_state.scalars[Scalar.DEPLOYED_AT] = t
            self._in_python = self._python_work()
        if self._blend and not self.reference.anchored and finite:
            self._anchor(t, q, dq)
            self._in_python = self._python_work()
        if not self._compiled_reference:
            reference_into(self.reference, t, self._reference_rows)
        if self._feedforward is not None:
            self._feedforward_row[:] = self._feedforward(*self._reference_views)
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
            joint, scalars = self.step_state.joint, self.step_state.scalars
            joint[Joint.BLEND_Q], joint[Joint.BLEND_V] = reference.dq0, reference.dv0
            scalars[Scalar.BLEND_START] = reference.t0
            scalars[Scalar.BLEND_DURATION] = reference.duration

    def _basis_in_python(self, q, dq, M, C) -> None:
        """``∂ψ/∂s`` and ``dψ/dt`` at the measured state of a basis the step cannot compile."""
        q_ref, dq_ref, ddq_ref = self._reference_views
        e = q_ref - q
        lam_e = self.lambda1 @ e
        s = dq_ref - dq + lam_e
        p = Point(e, s, q_ref.copy(), dq_ref.copy(), ddq_ref.copy(), q, dq, M, C)
        self.step_state.g[:] = self.basis.grad_s(p)
        self.step_state.rate[:] = self.basis.rate(p, s - lam_e, -np.linalg.solve(M, C @ s))


def _finite(q: np.ndarray, dq: np.ndarray) -> bool:
    return bool(np.isfinite(q).all() and np.isfinite(dq).all())
