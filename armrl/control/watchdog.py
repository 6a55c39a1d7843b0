"""The controller's watchdog: a finite torque within the effort limits, whatever goes wrong inside.

In every step of :class:`~armrl.control.adp_rise.AdpRiseController` the watchdog checks
(within the step's compiled call, :mod:`armrl.control.safety_kernel`; it acts in Python only
where something is wrong):

- **the measurement**: a non-finite ``q`` or ``q̇`` never enters the controller's state; the last
  torque sent is held, and the next finite sample carries on. A measurement that stays
  non-finite for ``hold`` seconds (a dead sensor) gets the model's gravity torque at the last
  good configuration instead, for as long as it lasts: each joint's last finite reading, and
  for a joint never read finite the reference's position at the first sample;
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
- **the effort limits**: the torque, the joint-limit brake included, is clipped to ``limit``
  (the URDF's effort limits, unless the scenario turns the clip off: the paper's cases, whose arm
  has none) whatever path produced it, RISE's integral held on the clipped joints; every clip is
  counted in the controller's ``clipped_steps``.

Each intervention is an event (``time_s``, ``reason``, ``action``); a run with any event ends
with ``status = "degraded"``.
"""

from __future__ import annotations

import numpy as np

from armrl.control import safety_kernel as safety
from armrl.control.reference import Blend, reference_into


class Watchdog:
    """The checks of one controller; ``events`` says what it did, and when.

    Args:
        limit: where the torque is clipped ``(n,)`` [N m or N] (``inf``: nowhere).
        effort: the URDF's effort limits ``(n,)`` [N m or N] (``inf``: none stated), which the
            actor's input must stay within; None: ``limit``.
        weight_limit: largest norm of ``(Ŵc, Ŵa)`` taken as sound (a scenario's
            ``[controller] watchdog_weight_limit``).
        max_resets: resets of the learning after which it is frozen.
        snapshot: [s] between the copies of sound weights.
        hold: [s] a non-finite measurement is held before gravity compensation takes over.
    """

    def __init__(self, limit: np.ndarray, weight_limit: float, max_resets: int = 3,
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
        self._held_since: float | None = None  # [s] since when the measurement is held
        self._held_at_step = -1.0  # the controller's step count when the hold began
        self._on_gravity = False  # the held torque is the model's gravity torque
        self._gravity_clipped = False  # and the effort limits clipped it

    def attach(self, controller) -> None:
        """Watch ``controller`` (its setter ``controller.watchdog`` calls this); keep its weights.

        The controller writes the checks' settings (``limit``, ``effort``, ``weight_limit``,
        ``snapshot``) into its step; the watchdog acts on it only through its methods.
        """
        self._controller = controller
        self._start = controller.learner.weights[:2].copy()
        self._copies = [(0.0, self._start.copy()), (0.0, self._start.copy())]  # older, newer

    @property
    def clipped_steps(self) -> int:
        """Steps whose torque was clipped (the controller's count: one clip, every path)."""
        return self._controller.clipped_steps

    def held_torque(self, t: float) -> np.ndarray:
        """The torque ``(n,)`` [N m] for a sample whose measurement is not finite.

        The last torque sent, or after ``hold`` seconds the model's gravity torque at
        :meth:`pose`; one event for each hold.
        """
        ctrl = self._controller
        self.held_samples += 1
        steps = ctrl.steps_taken  # it moves only with a step that used its sample
        if self._held_since is None or steps != self._held_at_step:
            self._held_since, self._held_at_step, self._on_gravity = t, steps, False
            self._event(t, "the measurement is not finite", "held the last torque")
            return ctrl.last_torque()
        event = self.events[-1]
        event["samples"] = event.get("samples", 1) + 1
        if t - self._held_since >= self.hold and not self._on_gravity:
            self._on_gravity = True
            unread = not np.all(np.isfinite(ctrl.last_reading()))
            event["action"] += (f"; after {self.hold:g} s, the model's gravity torque at each "
                                "joint's last finite reading"
                                + (" (the reference's start for joints never read)" if unread
                                   else ""))  # fmt: skip
            self._gravity_clipped = ctrl.hold_torque(ctrl.robot.gravity(self.pose()))
        if self._on_gravity and self._gravity_clipped:  # every clip counts
            ctrl.count_clipped()
        return ctrl.last_torque()

    def pose(self) -> np.ndarray:
        """The configuration of the gravity hold ``(n,)``: each joint's last finite reading.

        A joint that has never read finite has been so since the first sample, and so has the
        hold: it takes the reference's position at that sample (where a run starts the arm).
        """
        q = self._controller.last_reading()
        unread = ~np.isfinite(q)
        if unread.any():
            reference = self._controller.reference
            nominal = reference.nominal if isinstance(reference, Blend) else reference
            start = np.zeros((3, q.size))
            reference_into(nominal, self._held_since, start)
            q[unread] = start[0, unread]
        return q

    def act(self, code: int, t: float, q: np.ndarray, dq: np.ndarray, M: np.ndarray) -> None:
        """Act on what the step found (a code of ``safety_kernel``) through the controller."""
        ctrl = self._controller
        if code >= safety.SNAPSHOT:  # a sound step: the older copy moves up
            older = self._copies[0]
            np.copyto(older[1], ctrl.learner.weights[:2])
            self._copies = [self._copies[1], (float(t), older[1])]
            ctrl.next_snapshot(t + self.snapshot)
            return
        if code != safety.TORQUE_NOT_FINITE:
            self._reset_learning(t, self._reason(code, ctrl.last.u_actor))
            code = ctrl.rise_alone(t, q, dq, M)
        if code == safety.TORQUE_NOT_FINITE:
            ctrl.restore_rise()
            self._event(t, "the torque is not finite", "RISE restored to the sample before; "
                        "held the last torque")  # fmt: skip

    def _reason(self, code: int, u: np.ndarray) -> str:
        """What is wrong with the learning, in words, for the actor's input ``u`` ``(n,)``."""
        if code == safety.ACTOR_PAST_EFFORT:  # in the joint's own unit: N m, or N for a lift
            j = int(np.argmax(np.abs(u) / self.effort))
            robot = self._controller.robot
            unit = robot.units[j].effort
            return (f"the actor asks {abs(u[j]):.4g} {unit} of joint '{robot.joint_names[j]}', "
                    f"past its effort limit {self.effort[j]:.4g} {unit}")  # fmt: skip
        if code == safety.WEIGHTS_NOT_FINITE:
            return "the learned weights are not finite"
        return f"the learned weights' norm exceeds {self.weight_limit:g}"

    def _reset_learning(self, t: float, reason: str) -> None:
        ctrl = self._controller
        first = self.learning_resets == 0
        when, kept = self._copies[0] if first else (0.0, self._start)
        ctrl.restore_learning(kept)
        self.learning_resets += 1
        restored = f"their copy of t = {when:.3f} s" if first else "the starting weights"
        if self.learning_resets >= self.max_resets:
            ctrl.freeze_learning()
            self.frozen_at = t
            action = (f"learning reset {self.learning_resets} times: frozen at the starting "
                      "weights, RISE alone from now on")  # fmt: skip
        else:
            action = f"weights restored to {restored}, Gamma to Gamma(0)" + (
                "; RISE alone until they pass the deployment test again"
                if ctrl.deploy_tolerance is not None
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
