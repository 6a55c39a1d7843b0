"""What an :class:`~armrl.control.adp_rise.AdpRiseController` is built from: one frozen record.

The parts with a state of their own (the reference, RISE, the learner, the brake, the watchdog)
are handed to the controller beside it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from armrl.control.basis.base import Basis
from armrl.control.bellman import BellmanTerms
from armrl.control.probe import Probe
from armrl.robot.model import Robot


@dataclass(frozen=True)
class ControllerConfig:
    """The controller's model, gains, cost, basis and rate, and its settings' starting values.

    Attributes:
        robot: the controller's model (may differ from the plant's).
        lambda1: ``λ1`` ``(n, n)``, symmetric positive definite [1/s].
        Q, R: cost weights ``(2n, 2n)`` and ``(n, n)``.
        basis: the critic/actor basis.
        period: control period [s] (RISE and the learning laws are integrated with it).
        batch: extrapolation states per step (``[learning] extrapolation_batch``).
        probe: exploration signal, or None.
        extrapolation: Bellman terms at fixed extrapolation states, or None (on-trajectory only).
            Each step uses ``batch`` of them, taken in turn, so that over several steps a pool
            larger than the basis identifies every weight at the cost of ``batch`` per step.
            With them, the actor's gradient term (the ``ka1`` term of (24)) uses the
            extrapolation states only: at the measured state, far from the reference, that term
            grows like ``|x|²`` and, where ``δ < 0``, drives ``Ŵa`` away from ``Ŵc``.
        feedforward: ``f̂(q_ref, q̇_ref, q̈_ref) -> (n,)`` [N m] added to the torque
            (:class:`~armrl.control.feedforward.ModelFeedforward`), or None (the paper's
            ``τ = ε̂ - u``).
        gain_schedule: ``c`` [1/s] of RISE's scheduled gain ``Ks + I = c M(q)`` at each step
            (:class:`armrl.control.gains.GainDesign`: ``schedule / period``), or None for constant
            gains.
        learn: update the weights (False freezes them).
        actor: apply the actor's input (False gives RISE alone).
        trust_region: half-widths ``(e [rad], s [rad/s])``; where given, the measured state
            enters the learning laws only while every ``|e_i|`` and ``|s_i|`` lies within them.
            Far outside (the initial transient, with ``|s|`` in the tens), its Bellman error is
            dominated by terms of fourth order in ``x`` and can steer the weights to the
            anti-stabilizing solution of the HJB.
        torque_limit: ``(n,)`` [N m]; where given, the torque is clipped to it and RISE's
            integral holds on the joints that saturate (anti-windup).
        deploy_tolerance: where given, the actor's input is applied only while the weights
            solve the HJB at every extrapolation state (over the last full turn of batches) to
            within this Bellman error relative to the running cost; until then RISE acts alone.

    ``learn`` … ``deploy_tolerance`` are where the controller's settings start: its attributes of
    the same names change them between steps.
    """

    robot: Robot
    lambda1: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    basis: Basis
    period: float
    batch: int
    probe: Probe | None = None
    extrapolation: BellmanTerms | None = None
    feedforward: object = None
    gain_schedule: float | None = None
    learn: bool = True
    actor: bool = True
    trust_region: tuple[float, float] | None = None
    torque_limit: np.ndarray | None = None
    deploy_tolerance: float | None = None

    @cached_property
    def R_inv(self) -> np.ndarray:
        """``R⁻¹`` ``(n, n)``."""
        return np.linalg.inv(self.R)

    @property
    def extrapolation_count(self) -> int:
        """How many fixed extrapolation states there are (0: none)."""
        return 0 if self.extrapolation is None else self.extrapolation.r.size

    @property
    def batch_size(self) -> int:
        """How many extrapolation states each step uses (at least 1; 1 without them)."""
        return max(1, min(self.batch, self.extrapolation_count))
