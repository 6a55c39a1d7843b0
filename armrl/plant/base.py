"""What both plants share: the true robot, its friction, the disturbance, the step and the truth.

A plant (:class:`armrl.core.contracts.Plant`) holds a copy of the robot with the true masses
(which a payload fault changes), its friction (the URDF's as ``[uncertainty]`` changes it,
:mod:`armrl.plant.friction`) and the disturbance ``d(t)``. Its integration step ``h`` [s] is the
simulation step, split where the joints' damping is too stiff for it. The truth that scores the
run, ``f + d`` of the sliding dynamics, is computed with Pinocchio on the plant's model whatever
the engine. :class:`~armrl.plant.pinocchio_plant.PinocchioPlant` and
:class:`~armrl.plant.mujoco_plant.MujocoPlant` add their own ``advance``.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import scipy.linalg

from armrl.core.errors import ArmrlError
from armrl.plant import integrators as rk
from armrl.plant.friction import plant_friction
from armrl.robot.model import joint_ranges

# RK4 and semi-implicit Euler are stable for a decay rate a with h a below 2.78 and 2; the
# plant's step keeps h a below this.
STABLE_DECAY_STEP = 1.5
# Beyond this many integration steps per simulation step a run crawls (each is ~30 µs): the
# plant refuses the model and says which joint's damping asks for it.
MAX_SPLITS = 1000


class PlantBase:
    """The true robot, its friction and the disturbance; the step ``h`` and ``f + d``.

    Args:
        robot: the scenario's robot (:class:`~armrl.robot.model.Robot`); the plant works on a
            copy.
        uncertainty: the ``[uncertainty]`` spec the plant's friction is changed by.
        disturbance: ``d(t)`` ``(n,)`` [N m] (:class:`armrl.core.contracts.Disturbance`).
        dt: [s] the simulation step.
    """

    engine = ""

    def __init__(self, robot, uncertainty, disturbance, dt: float):
        self.robot = robot.copy()  # the true model, which a payload fault changes
        self.friction = plant_friction(self.robot, uncertainty)
        self.viscous, self.coulomb = self.friction.viscous, self.friction.coulomb
        self._has_viscous = bool(np.any(self.viscous))
        self._has_coulomb = bool(np.any(self.friction.static))
        self.disturbance = disturbance
        self._model, self._data = self.robot.model, self.robot.data
        n = self.robot.nv
        splits = self.splits(dt)
        if splits > MAX_SPLITS:
            raise ArmrlError(self._too_stiff(dt, splits))
        self.h = dt / splits  # [s] the integration step
        self._zero = np.zeros(n)
        self._applied = np.zeros(n)  # [N m] the dry friction of the last step (what it applied)
        self.balanced_inertia = None  # what balancing the links' inertias changed (MuJoCo's)

    def add_payload(self, mass: float, frame: str) -> None:
        """Add a point-like ``mass`` [kg] at ``frame``'s origin, to the body that carries it."""
        model = self.robot.model
        joint, lever = self.payload_site(frame)
        model.inertias[joint] = model.inertias[joint] + point_mass(mass, lever)

    def payload_site(self, frame: str) -> tuple[int, np.ndarray]:
        """``(joint, lever)``: the Pinocchio joint whose body carries ``frame``, and where.

        ``lever`` ``(3,)`` [m]: the frame's origin in that joint's frame (its placement).
        """
        placed = self.robot.model.frames[self.robot.kinematics.frame_id(frame)]
        return int(placed.parentJoint), placed.placement.translation.copy()

    def damping_rate(self, samples: int = 16) -> float:
        """The fastest decay the viscous friction alone gives [1/s]: ``max λ(M⁻¹ diag(c))``.

        Over ``samples`` configurations drawn in the joint ranges (unbounded joints: ±π).
        """
        if not np.any(self.viscous):
            return 0.0
        robot = self.robot
        lo, hi = joint_ranges(robot)
        configs = np.random.default_rng(0).uniform(lo, hi, size=(samples, robot.nv))
        return max(
            float(scipy.linalg.eigh(np.diag(self.viscous), robot.mass_matrix(q))[0][-1])
            for q in configs
        )

    def _too_stiff(self, dt: float, splits: int) -> str:
        """One line naming the joint whose damping needs ``splits`` steps per ``dt`` [s]."""
        robot = self.robot
        q = 0.5 * np.add(*joint_ranges(robot))
        m = 1.0 / np.diag(robot.mass_matrix_inverse(q))  # (n,) what each joint moves alone
        j = int(np.argmax(self.viscous / m))
        u = robot.units[j]
        return (
            f"plant: joint '{robot.joint_names[j]}' has damping {self.viscous[j]:.3g} {u.damping} "
            f"on {m[j]:.3g} {u.inertia}, a decay the plant would need {splits} integration "
            f"steps per {dt:g} s step to follow (at most {MAX_SPLITS}); give the joint "
            "armature (its rotor's inertia through the gear) or less damping"
        )

    def splits(self, dt: float) -> int:
        """How many steps the plant divides ``dt`` [s] into, for its damping to stay stable."""
        return max(1, math.ceil(dt * self.damping_rate() / STABLE_DECAY_STEP))

    def substeps(self, duration: float) -> tuple[int, float]:
        """``(count, h)``: the equal steps of at most :attr:`h` [s] that make up ``duration`` [s].

        A whole multiple of :attr:`h` is taken in steps of :attr:`h`; another duration (a
        sample moved by clock jitter) in ``ceil(duration / h)`` equal steps.
        """
        ratio = duration / self.h
        count = round(ratio)
        if count >= 1 and abs(ratio - count) <= 1e-9 * count:
            return count, self.h
        count = max(1, math.ceil(ratio))
        return count, duration / count

    def disturbance_now(self, t: float) -> np.ndarray:
        """``d(t)`` ``(n,)`` [N m] as the plant applied it."""
        return self.disturbance(t)

    def f_plus_d(self, t, q, dq, q_ref, dq_ref, ddq_ref, lambda1) -> np.ndarray:
        """The true ``f + d`` of the sliding dynamics (6), ``(n,)`` [N m]."""
        model, data = self._model, self._data
        M = pin.crba(model, data, q)
        C = pin.computeCoriolisMatrix(model, data, q, dq)
        g = pin.computeGeneralizedGravity(model, data, q)
        d = self.disturbance_now(t)
        f = rk.sliding_terms(M, C, g, self.viscous, self._zero, q, dq, q_ref, dq_ref, ddq_ref,
                             lambda1)  # fmt: skip
        return f + self._applied + d

    def _friction_report(self, model: str, steps, unsolved) -> dict:
        """The plant's friction per joint, its ``model`` and its solver's counts (or None)."""
        return {
            **self.friction.report(),
            "model": model,
            "armature_kg_m2": np.asarray(self._model.armature, float).tolist(),
            "solver_steps": steps,
            "solver_unconverged_steps": unsolved,
        }


def point_mass(mass: float, at: np.ndarray) -> pin.Inertia:
    """A point-like ``mass`` [kg] at ``at`` ``(3,)`` [m] (a tiny inertia keeps it invertible)."""
    return pin.Inertia(mass, np.asarray(at, float), 1e-6 * mass * np.eye(3))
