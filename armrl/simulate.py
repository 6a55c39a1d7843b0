"""The simulator: a fixed-step plant, the controller sampled with a zero-order hold.

The plant is the scenario's robot with the true masses, the friction of its URDF plus the extra
friction of ``[uncertainty]``, and the disturbance ``d(t)``:
``q̈ = FD(q, q̇, τ - F(q̇) - d(t))`` (Pinocchio's ABA). It is integrated with classical RK4 (or
semi-implicit Euler) at ``simulation.dt``; the controller runs every ``1/controller_rate`` seconds
and its torque is held in between. Where the URDF's joint damping is too stiff for that step (the
xArm7 URDF damps a joint that moves 1.4e-4 kg m² with 2 N m s/rad: a 70 µs decay), the plant splits
each step so that the explicit integrator stays stable. Only the simulator reads the plant's
model and ``d``.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import scipy.linalg

from armrl.build import build_controller, initial_state, make_disturbance
from armrl.controllers.adp_rise import AdpRiseController
from armrl.controllers.rise import gain_condition
from armrl.faults import Faults
from armrl.integrators import rk4_combine, rk4_stage
from armrl.results import Result, RunLog, check_expectations, summarize
from armrl.scenario import Scenario, joint_ranges, scenario_robot

# RK4 and semi-implicit Euler are stable for a decay rate a with h a below 2.78 and 2; the
# plant's step keeps h a below this.
STABLE_DECAY_STEP = 1.5


class Plant:
    """The true robot, its unknown extra friction and the disturbance."""

    def __init__(self, scenario: Scenario, disturbance):
        self.robot = scenario_robot(scenario)
        u = scenario.uncertainty
        zero = np.zeros(scenario.n)
        extra_v = u.viscous_friction if u.viscous_friction is not None else zero
        extra_c = u.coulomb_friction if u.coulomb_friction is not None else zero
        self.viscous = self.robot.damping + extra_v
        self.coulomb = self.robot.friction_coulomb + extra_c
        self._has_friction = bool(np.any(self.viscous) or np.any(self.coulomb))
        self.disturbance = disturbance
        self._model, self._data = self.robot.model, self.robot.data
        self._grid, self._grid_start, self._grid_h = np.zeros((0, scenario.n)), 0, 0.0
        sim = scenario.simulation
        self.h = sim.dt / self.splits(sim.dt)  # [s] the integration step
        self._integrate = self.step_rk4 if sim.integrator == "rk4" else self.step_euler

    def _disturbance_at(self, t: float, h: float) -> np.ndarray:
        """``d`` at ``t``, ``t + h/2``, ``t + h``, ``(3, n)``, from a grid filled in chunks."""
        j = round(2.0 * t / h) - self._grid_start
        if self._grid_h != h or not 0 <= j < self._grid.shape[0] - 2:
            self._fill_grid(t, h)
            j = 0
        return self._grid[j : j + 3]

    def _fill_grid(self, t: float, h: float, count: int = 4096) -> None:
        start = round(2.0 * t / h)
        times = (start + np.arange(2 * count + 1)) * (0.5 * h)
        d = self.disturbance
        self._grid = d.at(times) if hasattr(d, "at") else np.array([d(ti) for ti in times])
        self._grid_start, self._grid_h = start, h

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

    def splits(self, dt: float) -> int:
        """How many steps the plant divides ``dt`` [s] into, for its damping to stay stable."""
        return max(1, math.ceil(dt * self.damping_rate() / STABLE_DECAY_STEP))

    def advance(self, t: float, q, dq, tau, duration: float):
        """``(q, q̇)`` after ``duration`` [s] from ``t`` [s] with ``tau`` held (zero-order hold)."""
        h = self.h
        for j in range(round(duration / h)):
            q, dq = self._integrate(t + j * h, q, dq, tau, h)
        return q, dq

    def friction(self, dq: np.ndarray) -> np.ndarray:
        """``F(q̇)`` of the plant, ``(n,)`` [N m]."""
        return self.viscous * dq + self.coulomb * np.sign(dq)

    def acceleration(self, q: np.ndarray, dq: np.ndarray, tau_net: np.ndarray) -> np.ndarray:
        """``q̈`` ``(n,)`` under ``tau_net = τ - d`` (friction is added here)."""
        if self._has_friction:
            tau_net = tau_net - self.friction(dq)
        return pin.aba(self._model, self._data, q, dq, tau_net)

    def f_plus_d(self, t, q, dq, q_ref, dq_ref, ddq_ref, lambda1) -> np.ndarray:
        """The true ``f + d`` of the sliding dynamics (6), ``(n,)`` [N m]."""
        e, de = q_ref - q, dq_ref - dq
        rb = self.robot
        f = (
            rb.mass_matrix(q) @ (ddq_ref + lambda1 @ de)
            + rb.coriolis_matrix(q, dq) @ (dq_ref + lambda1 @ e)
            + rb.gravity(q)
            + self.friction(dq)
        )
        return f + self.disturbance(t)

    def step_rk4(self, t: float, q, dq, tau, h: float):
        """One classical Runge–Kutta step of ``h`` [s] with ``tau`` held."""
        tau0, tau_mid, tau1 = tau - self._disturbance_at(t, h)
        a1 = self.acceleration(q, dq, tau0)
        q2, dq2 = rk4_stage(q, dq, dq, a1, 0.5 * h)
        a2 = self.acceleration(q2, dq2, tau_mid)
        q3, dq3 = rk4_stage(q, dq, dq2, a2, 0.5 * h)
        a3 = self.acceleration(q3, dq3, tau_mid)
        q4, dq4 = rk4_stage(q, dq, dq3, a3, h)
        a4 = self.acceleration(q4, dq4, tau1)
        return rk4_combine(q, dq, dq2, dq3, dq4, a1, a2, a3, a4, h)

    def step_euler(self, t: float, q, dq, tau, h: float):
        """One semi-implicit Euler step of ``h`` [s] with ``tau`` held."""
        dq_new = dq + h * self.acceleration(q, dq, tau - self.disturbance(t))
        return q + h * dq_new, dq_new


def rise_bounds(scenario: Scenario, disturbance) -> tuple[float | None, float | None]:
    """``(ζ1, ζ2)`` for the gain condition: the scenario's, or those of its disturbance."""
    ctrl = scenario.controller
    z1, z2 = disturbance.bounds()
    return (
        ctrl.zeta1 if ctrl.zeta1 is not None else z1,
        ctrl.zeta2 if ctrl.zeta2 is not None else z2,
    )


def simulate(
    scenario: Scenario,
    *,
    controller: AdpRiseController | None = None,
    progress: bool | None = None,
    on_sample: Callable[[float, np.ndarray, np.ndarray], None] | None = None,
) -> Result:
    """Run a scenario and return its :class:`~armrl.results.Result`.

    Args:
        scenario: the validated scenario.
        controller: a controller to use instead of :func:`armrl.build_controller`'s.
        progress: show a progress bar; None shows one on a terminal for runs over 10 s simulated.
        on_sample: called as ``on_sample(t, q, q_ref)`` at every log sample (a live viewer).

    A non-finite state, or a joint-velocity norm above ``simulation.max_speed``, stops the run
    with ``status = "diverged"``; what was computed until then is kept.
    """
    wall0 = time.perf_counter()
    controller = controller or build_controller(scenario)
    n, sim = scenario.n, scenario.simulation
    disturbance = make_disturbance(scenario.disturbance, n, scenario.duration, scenario.seed)
    plant = Plant(scenario, disturbance)
    substeps = round(1.0 / (sim.controller_rate * sim.dt))
    period = substeps * sim.dt
    steps = int(np.floor(scenario.duration / period + 1e-9))
    log = RunLog(steps, round(sim.controller_rate / sim.log_rate), n, controller.basis.size, period)
    faults = Faults(scenario.faults, plant, scenario.seed, period) if scenario.faults.any else None
    show = progress if progress is not None else (sys.stderr.isatty() and scenario.duration > 10)
    bar = None
    if show:
        from tqdm import tqdm

        bar = tqdm(total=steps, unit="step", desc=scenario.name, mininterval=0.5, leave=False)
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging state is caught in the loop
        done, status, message = _loop(
            scenario, controller, plant, log, steps, substeps, bar, on_sample, faults
        )
    if bar is not None:
        bar.close()
    log.finish(done, scenario.Q, scenario.R)
    zeta1, zeta2 = rise_bounds(scenario, disturbance)
    condition = (
        gain_condition(controller.rise.gains, zeta1, zeta2)
        if zeta1 is not None and zeta2 is not None
        else {"holds": None, "note": "no bounds stated for a custom disturbance"}
    )
    summary = summarize(scenario, controller, log, status, message, condition, period, wall0)
    clipped = getattr(controller, "clipped_steps", 0)
    summary["plant_dt_s"] = plant.h
    summary["faults"] = faults.report(clipped) if faults is not None else None
    summary["expectations"] = check_expectations(scenario.expect, summary)
    return Result(summary=summary, **log.arrays())


def _loop(
    scenario, controller, plant, log, steps, substeps, bar, on_sample, faults
) -> tuple[int, str, str]:
    """Step controller and plant ``steps`` times; return ``(steps done, status, message)``."""
    sim = scenario.simulation
    period = substeps * sim.dt
    lam = scenario.controller.lambda1
    max_speed_sq = sim.max_speed**2
    q, dq = initial_state(scenario)
    for k in range(steps):
        t = k * period
        if faults is None:
            tau = controller.step(t, q, dq)
        else:
            tau = faults.actuate(t, controller.step(t, *faults.measure(q, dq)))
        rec = controller.last
        log.fast(k, rec)
        if k % log.log_every == 0:
            q_ref, dq_ref, ddq_ref = controller.reference(t)
            fd = plant.f_plus_d(t, q, dq, q_ref, dq_ref, ddq_ref, lam)
            log.record(t, q, dq, rec, fd, controller.learner)
            if on_sample is not None:
                on_sample(t, q, rec.q_ref)
        q, dq = plant.advance(t, q, dq, tau, period)
        if not dq @ dq <= max_speed_sq:  # NaN fails this test too
            where = f"diverged at t = {t + period:.3f} s"
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
                return k + 1, "diverged", f"{where}: the state is not finite"
            speed = float(np.sqrt(dq @ dq))
            return (
                k + 1,
                "diverged",
                (
                    f"{where}: joint-velocity norm {speed:.3g} exceeds "
                    f"simulation.max_speed = {sim.max_speed:g}"
                ),
            )
        if not math.isfinite(rec.delta):
            return (
                k + 1,
                "diverged",
                f"diverged at t = {t + period:.3f} s: the weights are not finite",
            )
        if bar is not None and k % 1000 == 999:
            bar.update(1000)
    return steps, "ok", ""
