"""Model feedforward: the torque the controller's model says the reference needs.

``f̂ = M(q_ref) q̈_ref + C(q_ref, q̇_ref) q̇_ref + G(q_ref) + F(q̇_ref)``, one Pinocchio RNEA call
plus the URDF's friction, all at the reference. With ``τ = f̂ + ε̂ - u``, RISE estimates only what
the model misses. It is evaluated at the reference, not at the measured state: the measured
velocity never feeds back through the model (a friction term ``f_c sign(q̇)`` of the measured
velocity chatters, and at 1 kHz on a stiffly damped joint drove the loop unstable).
"""

from __future__ import annotations

import numba
import numpy as np
import pinocchio as pin

from armrl.robot.model import Robot


class ModelFeedforward:
    """``f̂`` of the controller's model along the reference, ``(n,)`` [N m]."""

    def __init__(self, robot: Robot):
        self.robot = robot
        self._data = robot.model.createData()
        self._friction = bool(np.any(robot.damping) or np.any(robot.friction_coulomb))

    def __call__(self, q_ref: np.ndarray, dq_ref: np.ndarray, ddq_ref: np.ndarray) -> np.ndarray:
        """The torque the reference needs by the model, ``(n,)`` [N m]."""
        rb = self.robot
        tau = self._rigid(q_ref, dq_ref, ddq_ref)
        if self._friction:
            _add_friction(tau, rb.damping, rb.friction_coulomb, dq_ref)
        return tau

    def _rigid(self, q_ref: np.ndarray, dq_ref: np.ndarray, ddq_ref: np.ndarray) -> np.ndarray:
        """``M q̈_ref + C q̇_ref + G`` at the reference, ``(n,)`` [N m]."""
        return pin.rnea(self.robot.model, self._data, q_ref, dq_ref, ddq_ref)


@numba.njit(cache=True)
def _add_friction(tau, damping, coulomb, dq):
    """``tau += damping ⊙ q̇ + coulomb ⊙ sign(q̇)`` in place."""
    for j in range(tau.size):
        tau[j] += damping[j] * dq[j] + coulomb[j] * np.sign(dq[j])
