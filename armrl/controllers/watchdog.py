"""The controller's watchdog: a finite torque within the effort limits, whatever goes wrong inside.

After every step of :class:`~armrl.controllers.adp_rise.AdpRiseController` (and before it, on the
measurement) the watchdog checks:

- **the measurement**: a non-finite ``q`` or ``q̇`` never enters the controller's state; the last
  torque sent is held, and the next finite sample carries on. A measurement that stays
  non-finite for ``hold`` seconds (a dead sensor) gets the model's gravity torque at the last
  good configuration instead, for as long as it lasts;
- **the learning**: critic and actor weights that are not finite, or whose norm exceeds
  ``weight_limit``, or an actor that asks for more than a joint's effort limit (a policy no
  actuator can follow: the learning has gone wrong), are restored with ``Γ ← Γ(0)``: the first
  time to a copy kept one to two ``snapshot`` periods before (the weights are copied every
  ``snapshot`` seconds while they pass the check), after that to the controller's starting
  weights. This step's torque is RISE's alone (the feedforward and ``ε̂``), and so is every
  step until the weights pass the deployment test again (where the controller has one). After
  ``max_resets`` resets the learning is frozen at the starting weights and RISE acts alone for
  the rest of the run;
- **RISE**: a torque that is still not finite restores RISE's state of the sample before and
  holds the last torque;
- **the effort limits**: the torque is clipped to ``limit`` (the URDF's effort limits, unless
  the scenario turns the clip off: the paper's cases, whose arm has none).

Each intervention is an event (``time_s``, ``reason``, ``action``); a run with any event ends
with ``status = "degraded"``.
"""

from __future__ import annotations

import numba
import numpy as np

from armrl.controllers import step_kernel as sk

#: The default bound on the norm of the critic and actor weights together.
WEIGHT_LIMIT = 1e8


class Watchdog:
    """The checks of one controller; ``events`` says what it did, and when.

    Args:
        limit: where the torque is clipped ``(n,)`` [N m or N] (``inf``: nowhere).
        effort: the URDF's effort limits ``(n,)`` [N m or N] (``inf``: none stated), which the
            actor's input must stay within; None: ``limit``.
        weight_limit: largest norm of ``(Ŵc, Ŵa)`` taken as sound.
        max_resets: resets of the learning after which it is frozen.
        snapshot: [s] between the copies of sound weights.
        hold: [s] a non-finite measurement is held before gravity compensation takes over.
    """

    def __init__(self, limit: np.ndarray, weight_limit: float = WEIGHT_LIMIT, max_resets: int = 3,
                 snapshot: float = 1.0, effort: np.ndarray | None = None,
                 hold: float = 0.05):  # fmt: skip
        self.limit = np.asarray(limit, float)
        self.effort = self.limit if effort is None else np.asarray(effort, float)
        self.weight_limit = weight_limit
        self.max_resets = max_resets
        self.snapshot = snapshot  # [s]
        self.hold = hold  # [s]
        self.events: list[dict] = []
        self.held_samples = 0
        self.learning_resets = 0
        self.frozen_at: float | None = None  # [s]
        self.clipped_steps = 0
        self._last_tau = np.zeros(self.limit.shape)
        self._held_since: float | None = None  # [s] since when the measurement is held
        self._on_gravity = False  # the held torque is the model's gravity torque

    def attach(self, controller) -> None:
        """Keep what the checks need of ``controller`` (its buffers, its starting weights)."""
        lc = controller.learner
        self._controller = controller
        self._weights = lc.weights[:2].reshape(-1)  # a view of (Ŵc, Ŵa)
        self._start = lc.weights[:2].copy()
        self._copies = [(0.0, self._start.copy()), (0.0, self._start.copy())]  # older, newer
        self._next_copy = self.snapshot  # [s]
        self._rise_saved = controller.rise.state.copy()
        self._q_good = np.zeros(self.limit.shape)  # the last finite measurement's q

    def measurement_ok(self, t: float, q: np.ndarray, dq: np.ndarray) -> bool:
        """Whether ``(q, q̇)`` is finite; if not, the sample is held (one event for a run).

        Where it is, RISE's state is kept, to restore if the step leaves it non-finite.
        """
        if measured(q, dq, self._controller.rise.state, self._rise_saved, self._q_good):
            self._held_since, self._on_gravity = None, False
            return True
        self.held_samples += 1
        if self._held_since is None:
            self._held_since = t
            self._event(t, "the measurement is not finite", "held the last torque")
            return False
        event = self.events[-1]
        event["samples"] = event.get("samples", 1) + 1
        if t - self._held_since >= self.hold and not self._on_gravity:
            self._on_gravity = True
            event["action"] += (f"; after {self.hold:g} s, the model's gravity torque at the "
                                "last good configuration")  # fmt: skip
            gravity = self._controller.robot.gravity(self._q_good)
            self._last_tau[:] = np.clip(gravity, -self.limit, self.limit)
        return False

    def held(self) -> np.ndarray:
        """The torque to send for a sample the controller could not use ``(n,)`` [N m]."""
        return self._last_tau.copy()

    def after_step(self, t: float, joint: np.ndarray, scalars: np.ndarray) -> None:
        """Check the step just taken; fix ``joint[TAU]`` in place (see the module)."""
        tau, u = joint[sk.TAU], joint[sk.U_ACTOR]
        code, j = checked(self._weights, u, tau, self.effort, self.limit, self._last_tau,
                          self.weight_limit**2, self.frozen_at is None)  # fmt: skip
        if code == CLIPPED:
            self.clipped_steps += 1
        elif code != SOUND:
            self._repair(t, code, j, joint, scalars)
        if t >= self._next_copy and code in (SOUND, CLIPPED):  # the older copy moves up
            older = self._copies[0]
            np.copyto(older[1], self._controller.learner.weights[:2])
            self._copies = [self._copies[1], (float(t), older[1])]
            self._next_copy = t + self.snapshot

    def _repair(self, t: float, code: int, j: int, joint: np.ndarray, scalars: np.ndarray):
        """What :meth:`after_step` does when :func:`checked` finds something wrong."""
        tau, u = joint[sk.TAU], joint[sk.U_ACTOR]
        if code != TORQUE_NOT_FINITE:
            reason = {
                WEIGHTS_NOT_FINITE: "the learned weights are not finite",
                WEIGHTS_TOO_LARGE: f"the learned weights' norm exceeds {self.weight_limit:g}",
                ACTOR_PAST_EFFORT: "",
            }[code]
            if code == ACTOR_PAST_EFFORT:  # in the joint's own unit: N m, or N for a lift
                robot = self._controller.robot
                unit = robot.units[j].effort
                reason = (f"the actor asks {abs(u[j]):.4g} {unit} of joint "
                          f"'{robot.joint_names[j]}', past its effort limit "
                          f"{self.effort[j]:.4g} {unit}")  # fmt: skip
            self._reset_learning(t, scalars, reason)
            tau[:] = joint[sk.EPS_HAT]  # RISE alone: f̂ + ε̂
            joint[sk.U_ACTOR] = 0.0
            joint[sk.U] = 0.0
            scalars[sk.DELTA] = np.nan
            code, _ = checked(self._weights, u, tau, self.effort, self.limit, self._last_tau,
                              np.inf, False)  # fmt: skip
        if code == TORQUE_NOT_FINITE:
            np.copyto(self._controller.rise.state, self._rise_saved)
            tau[:] = self._last_tau
            self._event(t, "the torque is not finite", "RISE restored to the sample before; "
                        "held the last torque")  # fmt: skip
        elif code == CLIPPED:
            self.clipped_steps += 1

    def _reset_learning(self, t: float, scalars: np.ndarray, reason: str) -> None:
        ctrl = self._controller
        lc = ctrl.learner
        first = self.learning_resets == 0
        when, kept = self._copies[0] if first else (0.0, self._start)
        lc.weights[:2] = kept
        lc.reset_covariance()
        ctrl.close_deployment()
        self.learning_resets += 1
        restored = f"their copy of t = {when:.3f} s" if first else "the starting weights"
        if self.learning_resets >= self.max_resets:
            scalars[sk.LEARN] = 0.0
            scalars[sk.ACTOR] = 0.0
            self.frozen_at = t
            action = (f"learning reset {self.learning_resets} times: frozen at the starting "
                      "weights, RISE alone from now on")  # fmt: skip
        else:
            action = f"weights restored to {restored}, Gamma to Gamma(0)" + (
                "; RISE alone until they pass the deployment test again"
                if np.isfinite(scalars[sk.DEPLOY_TOLERANCE])
                else ""
            )
        self._event(t, reason, action)

    def _event(self, t: float, reason: str, action: str) -> None:
        self.events.append({"time_s": float(t), "reason": reason, "action": action})

    @property
    def degraded(self) -> bool:
        """Whether the watchdog had to act (clipping at the effort limits aside)."""
        return bool(self.events)

    def message(self) -> str:
        """One line: the first event (and how many more)."""
        if not self.events:
            return ""
        first = self.events[0]
        more = f" (+{len(self.events) - 1} more)" if len(self.events) > 1 else ""
        return f"at t = {first['time_s']:.3f} s: {first['reason']}; {first['action']}{more}"

    def report(self) -> dict:
        """For the summary."""
        return {
            "events": self.events[:50],
            "event_count": len(self.events),
            "held_samples": self.held_samples,
            "learning_resets": self.learning_resets,
            "learning_frozen_at_s": self.frozen_at,
            "clipped_steps": self.clipped_steps,
            "weight_limit": self.weight_limit,
        }


# What checked() finds.
SOUND, CLIPPED, WEIGHTS_NOT_FINITE, WEIGHTS_TOO_LARGE, ACTOR_PAST_EFFORT, TORQUE_NOT_FINITE = range(
    6
)


@numba.njit(cache=True)
def measured(q, dq, rise_state, saved, q_good):
    """Whether ``q`` and ``q̇`` are finite.

    If so, RISE's state is copied into ``saved`` and ``q`` into ``q_good``.
    """
    for v in q:
        if not np.isfinite(v):
            return False
    for v in dq:
        if not np.isfinite(v):
            return False
    saved[:] = rise_state
    q_good[:] = q
    return True


@numba.njit(cache=True)
def checked(w, u, tau, effort, limit, last, weight_limit2, learning):
    """``(code, joint)``: what is wrong with the step, or that it is sound (see the constants).

    With ``learning``, the weights ``w`` (finite, ``|w|² ≤ weight_limit2``) and the actor's
    input ``u`` (within ``effort``) come first; where they fail, nothing else is done. Then a
    finite torque is clipped to ``limit`` in place and copied into ``last``.
    """
    if learning:
        norm2 = 0.0
        for v in w:
            norm2 += v * v
        if not norm2 <= weight_limit2:  # NaN fails this test too
            for v in w:
                if not np.isfinite(v):
                    return WEIGHTS_NOT_FINITE, -1
            return WEIGHTS_TOO_LARGE, -1
        worst, joint = 1.0, -1
        for j in range(u.size):
            ratio = abs(u[j]) / effort[j]
            if ratio > worst:
                worst, joint = ratio, j
        if joint >= 0:
            return ACTOR_PAST_EFFORT, joint
    for v in tau:
        if not np.isfinite(v):
            return TORQUE_NOT_FINITE, -1
    code = SOUND
    for j in range(tau.size):
        if tau[j] > limit[j] or tau[j] < -limit[j]:
            tau[j] = min(max(tau[j], -limit[j]), limit[j])
            code = CLIPPED
    last[:] = tau
    return code, -1
