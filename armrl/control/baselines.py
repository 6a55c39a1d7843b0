"""Two controllers to compare armrl's with: RISE's proportional term alone, and computed torque.

Both follow a reference they are given and feed back the sliding variable
``s = ė + λ1 e`` with RISE's proportional gain ``Ks + I`` (or the designed schedule of it):

- :class:`PD`: ``τ = (Ks + I) s``;
- :class:`ComputedTorque`: ``τ = M̂ (q̈_ref + λ1 ė) + Ĉ (q̇_ref + λ1 e) + Ĝ + (Ks + I) s``, the
  controller's nominal model (no friction, no disturbance) with the same feedback.

``armrl compare`` runs them beside the paper's controller on one scenario.
"""

from __future__ import annotations

import numpy as np

from armrl.control.gains import GainDesign
from armrl.control.reference import anchor_at_start
from armrl.robot.model import Robot


class PD:
    """``τ = (Ks + I) s``: RISE's proportional term alone, on the measured state.

    Args:
        model: the controller's model of the robot (the schedule's ``M̂(q)``, the feedforward's).
        reference: the reference it follows (a blended start is anchored at the first sample).
        lambda1: ``λ1`` ``(n, n)`` [1/s].
        ks: RISE's ``Ks`` ``(n,)`` (or a number), where the gains are constant.
        design: the designed gains; where they are scheduled (``c M(q) / T``), the same schedule,
            from ``model``.
    """

    def __init__(self, model: Robot, reference, lambda1: np.ndarray, ks,
                 design: GainDesign | None = None):  # fmt: skip
        self.model = model
        self.reference = reference
        self.lambda1 = lambda1
        self._schedule = design if design is not None and design.schedule is not None else None
        self._gain = ks + 1.0

    def feedback(self, q: np.ndarray, s: np.ndarray) -> np.ndarray:
        """``(Ks + I) s`` ``(n,)`` [N m] at ``q``."""
        if self._schedule is None:
            return self._gain * s
        return self._schedule.k(self.model.mass_matrix(q)) @ s

    def sliding(self, t: float, q: np.ndarray, dq: np.ndarray):
        """``(q_ref, q̇_ref, q̈_ref, e, ė)`` at ``t`` [s]."""
        anchor_at_start(self.reference, t, q, dq)
        q_ref, dq_ref, ddq_ref = self.reference(t)
        return q_ref, dq_ref, ddq_ref, q_ref - q, dq_ref - dq

    def step(self, t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Torque ``(n,)`` [N m]."""
        *_, e, de = self.sliding(t, q, dq)
        return self.feedback(q, de + self.lambda1 @ e)


class ComputedTorque(PD):
    """The controller's nominal model fed forward, plus the feedback of :class:`PD`."""

    def step(self, t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Torque ``(n,)`` [N m]."""
        _, dq_ref, ddq_ref, e, de = self.sliding(t, q, dq)
        lam, model = self.lambda1, self.model
        f_hat = (
            model.mass_matrix(q) @ (ddq_ref + lam @ de)
            + model.coriolis_matrix(q, dq) @ (dq_ref + lam @ e)
            + model.gravity(q)
        )
        return f_hat + self.feedback(q, de + lam @ e)
