"""The Pinocchio plant: the true robot, its friction and the disturbance, at a fixed step.

The plant is the scenario's robot with the true masses, its friction (the URDF's as
``[uncertainty]`` changes it, :mod:`armrl.plant.friction`) and the disturbance ``d(t)``:
``q̈ = FD(q, q̇, τ - F(q̇) - d(t))`` (Pinocchio's ABA). It is integrated with classical RK4 (or
semi-implicit Euler) at ``simulation.dt``. A plant with dry friction takes a second-order
implicit-explicit step in its place (ARS(2,2,2), :meth:`PinocchioPlant.step_imex`): the rigid body
explicit, the damping and the dry friction implicit, the dry friction as a constraint that lets a
joint stick (as MuJoCo's ``frictionloss`` does), solved exactly; integrated as ``f_c sign(q̇)``
it would flip sign every step on a light joint, by ``h f_c / m`` in velocity (0.7 rad/s on the
xArm7's last joint at 0.1 ms). The step is stiffly accurate, so a light joint damped far faster
than the step moves as its torque and friction balance. Where the URDF's joint damping is too
stiff for the step (the xArm7 URDF damps a joint that moves 1.4e-4 kg m² with 2 N m s/rad: a
70 µs decay), the plant splits each step so that the explicit integrator stays stable.
Only the simulator reads the
plant's model and ``d``.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from armrl.core.contracts import disturbance_sampler
from armrl.plant import integrators as rk
from armrl.plant.base import PlantBase
from armrl.plant.integrators import friction_solve

# ARS(2,2,2) (Ascher, Ruuth and Spiteri 1997): the implicit part's stage and the explicit weight.
IMEX_GAMMA = 1.0 - 1.0 / math.sqrt(2.0)
IMEX_DELTA = 1.0 - 1.0 / (2.0 * IMEX_GAMMA)


def _on_grid(t: float, h: float) -> bool:
    """Whether ``t`` [s] is a whole number of half steps of ``h`` [s] (a point of the grid)."""
    half_steps = 2.0 * t / h
    return abs(half_steps - round(half_steps)) < 1e-6


class PinocchioPlant(PlantBase):
    """The true robot, its unknown extra friction and the disturbance, in Pinocchio.

    A plant of the simulator's loop (:class:`armrl.core.contracts.Plant`):
    ``advance(t, q, q̇, τ, period) -> (q, q̇)`` (the torque held), ``f_plus_d(...)`` (the truth
    the run is scored with), ``add_payload`` (a fault), ``robot`` (the true model), ``h`` [s]
    (its integration step), ``engine``.

    Args:
        robot, uncertainty, disturbance, dt: as :class:`~armrl.plant.base.PlantBase`'s.
        integrator: ``"rk4"`` or ``"euler"`` (semi-implicit).
    """

    engine = "pinocchio"

    def __init__(self, robot, uncertainty, disturbance, dt: float, integrator: str = "rk4"):
        super().__init__(robot, uncertainty, disturbance, dt)
        n = self.robot.nv
        self._sample = disturbance_sampler(disturbance)  # d at many times at once
        self._grid, self._grid_start, self._grid_h = np.zeros((0, n)), 0, 0.0
        self._work = np.zeros((rk.RK4_ROWS, n))  # RK4 in place (armrl.plant.integrators)
        if self._has_viscous and not self._has_coulomb:  # else friction_solve takes it
            self._work[rk.VISCOUS] = self.viscous
        self._work[rk.STEP, 0] = self._work_h = self.h
        self._plain_rk4 = integrator == "rk4" and not self._has_coulomb
        self._stage = self._work[rk.QS], self._work[rk.VS], self._work[rk.TAU_NET]
        self._q0, self._v0 = self._work[rk.Q0], self._work[rk.V0]
        self._integrate = self.step_rk4 if integrator == "rk4" else self.step_euler
        self._w, self._impulse = np.zeros(n), np.zeros(n)  # the friction solver's outputs
        self._imex = integrator == "rk4"  # with dry friction: step_imex in its place
        self.friction_steps = self.friction_unsolved = 0  # the solver's count, and its misses

    @classmethod
    def from_scenario(cls, scenario, disturbance) -> PinocchioPlant:
        """The plant of ``scenario`` (its robot, ``[uncertainty]`` and ``[simulation]``)."""
        sim = scenario.simulation
        return cls(scenario.model, scenario.uncertainty, disturbance, sim.dt, sim.integrator)

    @staticmethod
    def version() -> str:
        """Pinocchio's version."""
        return pin.__version__

    def _grid_row(self, t: float, h: float) -> int:
        """The row of ``d(t)`` in the disturbance grid (``d`` at ``t + k h/2``, filled in chunks).

        Rows ``j``, ``j + 1``, ``j + 2`` are ``d`` at ``t``, ``t + h/2``, ``t + h``; -1 where ``t``
        is not a point of the grid.
        """
        if self._grid_h != h or not _on_grid(t, h):
            return -1
        return round(2.0 * t / h) - self._grid_start

    def _disturbance_rows(self, t: float, h: float) -> tuple[np.ndarray, int]:
        """``(grid, j)`` with ``d`` at ``t``, ``t + h/2``, ``t + h`` in rows ``j`` to ``j + 2``.

        Steps of the plant's own ``h`` on its grid read the grid (refilled as ``t`` leaves
        it); any other step (a sample moved by clock jitter) evaluates its three times.
        """
        if h == self.h and _on_grid(t, h):
            j = self._grid_row(t, h)
            if j < 0 or j + 2 >= self._grid.shape[0]:
                self._fill_grid(t, h)  # t left the grid: the next chunk
                j = 0
            return self._grid, j
        return self._disturbance_at(np.array([t, t + 0.5 * h, t + h])), 0

    def _disturbance_at(self, times: np.ndarray) -> np.ndarray:
        """``d`` at ``times`` [s], ``(len(times), n)``."""
        return self._sample(times)

    def _fill_grid(self, t: float, h: float, count: int = 4096) -> None:
        start = round(2.0 * t / h)
        self._grid = self._disturbance_at((start + np.arange(2 * count + 1)) * (0.5 * h))
        self._grid_start, self._grid_h = start, h

    def advance(self, t: float, q, dq, tau, duration: float):
        """``(q, q̇)`` after ``duration`` [s] from ``t`` [s] with ``tau`` held (zero-order hold)."""
        if duration == self.h and self._plain_rk4:  # the usual case: one RK4 step
            return self.step_rk4(t, q, dq, tau, duration)
        count, h = self.substeps(duration)
        step = self.step_imex if self._has_coulomb and self._imex else self._integrate
        for j in range(count):
            q, dq = step(t + j * h, q, dq, tau, h)
            if self._has_coulomb and not self._imex:  # semi-implicit Euler, then the friction
                dq_new = self._friction(q, dq, h * self.viscous, h * self._level(dq))
                q, dq = q + 0.5 * h * (dq_new - dq), dq_new
        return q, dq

    def _level(self, dq: np.ndarray) -> np.ndarray:
        """The dry friction's level [N m] for a step from ``dq``: static where a joint rests."""
        if not self.friction.has_static:
            return self.coulomb
        return np.where(dq == 0.0, self.friction.static, self.friction.level(dq))

    def _friction(self, q, v, hb, hf):
        """The velocity ``(n,)`` after the friction problem of ``(M(q), v, hb, hf)``.

        :func:`~armrl.plant.integrators.friction_solve`: damping implicit, the dry friction a
        constraint that lets a joint stick. The dry friction it applied, ``impulse / h`` [N m],
        is kept for the logged ``f + d``; a step it could not solve is counted.
        """
        M = pin.crba(self._model, self._data, q)
        solved = friction_solve(M, v, hb, hf, self._w, self._impulse)
        self.friction_steps += 1
        if not solved:
            self.friction_unsolved += 1
        return self._w.copy()

    def step_imex(self, t: float, q, dq, tau, h: float):
        """One step of ``h`` [s] of a plant with dry friction, ``tau`` held: IMEX ARS(2,2,2).

        The rigid body explicit, the friction (damping and the dry friction's constraint)
        implicit in two stages, each a :meth:`_friction` problem; second order, stiffly
        accurate (its last stage is the result; a joint damped far faster than the step moves
        at the speed where its torque and friction balance, and one whose push stays below its
        friction does not move at all).
        """
        g, dl = IMEX_GAMMA, IMEX_DELTA
        gh = g * h
        model, data = self._model, self._data
        d0, d1 = self._disturbance_at(np.array([t, t + gh]))
        hb, hf = gh * self.viscous, gh * self._level(dq)
        a1 = pin.aba(model, data, q, dq, tau - d0).copy()
        q2, v_known = q + gh * dq, dq + gh * a1
        v2 = self._friction(q2, v_known, hb, hf)
        friction2 = (v2 - v_known) / gh  # its acceleration
        a2 = pin.aba(model, data, q2, v2, tau - d1)
        q3 = q + h * (dl * dq + (1.0 - dl) * v2)
        v_known = dq + h * (dl * a1 + (1.0 - dl) * a2 + (1.0 - g) * friction2)
        if self.friction.has_static:  # the Stribeck level at the latest velocity
            hf = gh * self._level(v2)
        v3 = self._friction(q3, v_known, hb, hf)
        self._applied = self._impulse / gh  # the dry friction at the step's end
        return q3, v3

    def friction_report(self) -> dict:
        """The plant's friction per joint and how its friction solver did (``summary.json``)."""
        model = "set-valued" if self._has_coulomb else "viscous"
        return self._friction_report(model, self.friction_steps, self.friction_unsolved)

    def acceleration(self, q: np.ndarray, dq: np.ndarray, tau_net: np.ndarray) -> np.ndarray:
        """``q̈`` ``(n,)`` under ``tau_net = τ - d``.

        With the viscous friction, unless the plant has dry friction: then all friction acts
        in :meth:`_friction`.
        """
        if self._has_viscous and not self._has_coulomb:
            tau_net = tau_net - self.viscous * dq
        return pin.aba(self._model, self._data, q, dq, tau_net)

    def disturbance_now(self, t: float) -> np.ndarray:
        """``d(t)`` ``(n,)`` [N m]: from the grid the integrator reads, where it has it."""
        j = self._grid_row(t, self.h)
        return self._grid[j] if 0 <= j < self._grid.shape[0] else self.disturbance(t)

    def step_rk4(self, t: float, q, dq, tau, h: float):
        """One classical Runge–Kutta step of ``h`` [s] with ``tau`` held."""
        work, model, data = self._work, self._model, self._data
        if h != self._work_h:
            work[rk.STEP, 0] = self._work_h = h
        rk.rk4_start(work, q, dq, tau, *self._disturbance_rows(t, h))
        stage_q, stage_v, stage_tau = self._stage
        aba, take = pin.aba, rk.rk4_next
        take(work, aba(model, data, stage_q, stage_v, stage_tau))
        take(work, aba(model, data, stage_q, stage_v, stage_tau))
        take(work, aba(model, data, stage_q, stage_v, stage_tau))
        take(work, aba(model, data, stage_q, stage_v, stage_tau))
        return self._q0.copy(), self._v0.copy()

    def step_euler(self, t: float, q, dq, tau, h: float):
        """One semi-implicit Euler step of ``h`` [s] with ``tau`` held."""
        dq_new = dq + h * self.acceleration(q, dq, tau - self.disturbance(t))
        return q + h * dq_new, dq_new
