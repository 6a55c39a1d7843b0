"""The simulator: one loop of a controller sampled with a zero-order hold on the plant.

Every command runs its simulations through :func:`simulate` (``run``, ``compare``, ``bench``,
``sweep``, the live viewer). The controller is anything with ``step(t, q, dq) -> tau``; the
faults of the scenario sit between it and the plant; the tracking figures and the cost are
scored on the plant's true state. A run that diverges stops and says what went non-finite (or too
fast) and when: the result up to then is kept, never an exception.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable

import numpy as np

from armrl.control.adp_rise import AdpRiseController
from armrl.control.reference import Blend, reference_into
from armrl.control.reference_check import ReferenceCheck, check_reference
from armrl.control.rise import gain_condition
from armrl.core.errors import ArmrlError
from armrl.core.memory import check_run
from armrl.plant.engines import make_plant
from armrl.plant.faults import Faults
from armrl.plant.sensors import Sensors, missed, sample_times
from armrl.results.result import Result, RunLog
from armrl.scenario import Scenario, controller_robot
from armrl.sim.build import (
    build_controller,
    initial_state,
    scenario_disturbance,
    scenario_reference,
)
from armrl.sim.parts import clipped_steps, part
from armrl.sim.summarize import summarize


def rise_bounds(scenario: Scenario, disturbance) -> tuple:
    """``(ζ1, ζ2)`` for the gain condition: the scenario's, or those of its disturbance.

    Each a number or one per joint ``(n,)`` (the disturbance's ``joint_bounds`` where it has
    them), None where unknown.
    """
    ctrl = scenario.controller
    z1, z2 = disturbance.bounds() if hasattr(disturbance, "bounds") else (None, None)
    per_joint = disturbance.joint_bounds() if hasattr(disturbance, "joint_bounds") else None
    if per_joint is not None and per_joint[0] is not None and per_joint[1] is not None:
        z1, z2 = per_joint
    return (
        ctrl.zeta1 if ctrl.zeta1 is not None else z1,
        ctrl.zeta2 if ctrl.zeta2 is not None else z2,
    )


def check_controller(controller, period: float) -> None:
    """Refuse, in one line, an object the loop cannot drive.

    A controller needs ``step(t, q, dq) -> tau``; where it states a ``period`` [s], it must be the
    scenario's controller period.
    """
    if not callable(getattr(controller, "step", None)):
        raise ArmrlError(
            f"controller: a {type(controller).__name__} has no method step(t, q, dq) -> tau; "
            "pass an object that has one"
        )
    own = getattr(controller, "period", None)
    if own is not None and not (
        isinstance(own, int | float) and math.isclose(own, period, rel_tol=1e-9)
    ):
        raise ArmrlError(
            f"controller: its period is {own!r} s but the scenario samples it every {period:g} s "
            "(simulation.controller_rate); make them agree"
        )


def simulate(
    scenario: Scenario,
    *,
    controller=None,
    progress: bool | None = None,
    on_sample: Callable[[float, np.ndarray, np.ndarray], None] | None = None,
    effective_cost: bool = False,
    time_steps: bool = False,
) -> Result:
    """Run a scenario and return its :class:`~armrl.results.result.Result`.

    Args:
        scenario: the validated scenario.
        controller: anything with ``step(t, q, dq) -> tau`` (``(n,)`` arrays [rad], [rad/s],
            [N m]) to use instead of :func:`armrl.build_controller`'s. Where it has a
            ``period`` [s] it must match the scenario's. An :class:`AdpRiseController` also
            reports its learning (weights, branch, Bellman error); any other gets the tracking,
            torque and cost figures.
        progress: show a progress bar; None shows one on a terminal for runs over 10 s simulated.
        on_sample: called as ``on_sample(t, q, q_ref)`` at every log sample (a live viewer).
        effective_cost: also score ``J`` with ``u_eff = f + d - τ`` (``cost_u_eff``), the input
            the nominal error system receives; it costs the plant's ``f + d`` at every step.
        time_steps: measure each ``controller.step`` [µs] (``result.step_time_us``).

    A non-finite state, torque, weight or gain matrix, or a joint-velocity norm above
    ``simulation.max_speed``, stops the run with ``status = "diverged"``; what was computed until
    then is kept.
    """
    wall0 = time.perf_counter()
    sim = scenario.simulation
    period = scenario.period
    controller = controller if controller is not None else build_controller(scenario)
    check_controller(controller, period)
    n = scenario.n
    check_run(scenario, effective=effective_cost, time_steps=time_steps)  # before any allocation
    checked = check_reference_at_start(scenario, controller)  # refused here: nothing has run
    steps = scenario.steps
    disturbance = scenario_disturbance(scenario)
    plant = make_plant(scenario, disturbance)
    learner = controller.learner if isinstance(controller, AdpRiseController) else None
    N = 0 if learner is None else controller.basis.size
    limits = (plant.robot.lower, plant.robot.upper)
    log = RunLog(steps, round(sim.controller_rate / sim.log_rate), n, N, period, effective_cost,
                 limits)  # fmt: skip
    faults = Faults(scenario.faults, plant, scenario.seed, period) if scenario.faults.any else None
    clock = SampleClock(scenario, period, steps)
    show = progress if progress is not None else (sys.stderr.isatty() and scenario.duration > 10)
    bar = None
    if show:
        from tqdm import tqdm

        bar = tqdm(total=steps, unit="step", desc=scenario.name, mininterval=0.5, leave=False)
    times = np.zeros(steps) if time_steps else None
    loop0 = time.perf_counter()
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging state is caught in the loop
        done, status, message = _loop(
            scenario, controller, plant, log, steps, clock, faults, bar, on_sample, times
        )
    loop_time = time.perf_counter() - loop0
    if bar is not None:
        bar.close()
    log.finish(done)
    clipped = clipped_steps(controller)
    rise = part(controller, "rise")
    zeta1, zeta2 = rise_bounds(scenario, disturbance)
    condition = None
    if rise is not None:
        condition = (
            gain_condition(rise.gains, zeta1, zeta2, plant.robot.joint_names)
            if zeta1 is not None and zeta2 is not None
            else {"holds": None, "note": "no bounds stated for a custom disturbance"}
        )
    watchdog = part(controller, "watchdog")
    if status == "ok" and watchdog is not None and watchdog.degraded:
        status, message = "degraded", watchdog.message()
    run = {
        "status": status,
        "message": message,
        "period": period,
        "plant_dt": plant.h,
        "rise_gain_condition": condition,
        "faults": faults.report(clipped) if faults is not None else None,
        "sensors": clock.report(done) if scenario.sensors.any else None,
        "watchdog": watchdog.report() if watchdog is not None else None,
        "joint_limits": _limit_report(controller, log),
        "clipped_steps": clipped,
        "saturated_steps": faults.saturated_steps if faults is not None else 0,
        "reference_speed": checked.velocity,
        "reference_check": checked,
        "effort": plant.robot.effort,
        "engine": plant.engine,
        "engine_version": plant.version(),
        "balanced_inertia": getattr(plant, "balanced_inertia", None),
        "plant_friction": plant.friction_report() if hasattr(plant, "friction_report") else None,
    }
    summary = summarize(scenario, controller, log, run, wall0)
    step_time = None if times is None else times[:done]
    return Result(summary, log.arrays(), step_time_us=step_time, loop_time_s=loop_time)


def check_reference_at_start(scenario: Scenario, controller) -> ReferenceCheck:
    """The reference's position, velocity and torque against each joint's limits, before the run.

    The reference the run follows (the controller's, else the scenario's), a blend started at
    the run's initial state, read over the run against the controller's model
    (:func:`armrl.control.reference_check.check_reference`).

    Raises:
        ArmrlError: a joint's reference leaves its position limits, exceeds its velocity limit
            or needs more than its effort limit, and ``controller.position_limits``,
            ``velocity_limits`` or ``effort_limits`` is ``"refuse"``.
    """
    reference = getattr(controller, "reference", None)
    if reference is None or not (hasattr(reference, "into") or callable(reference)):
        reference = scenario_reference(scenario)
    if isinstance(reference, Blend) and not reference.anchored:  # as the controller will
        reference = Blend(reference.nominal, reference.duration)
        reference.anchor(0.0, *initial_state(scenario))
    horizon = scenario.steps * scenario.period
    ctrl = scenario.controller
    actions = {"position": ctrl.position_limits, "velocity": ctrl.velocity_limits,
               "effort": ctrl.effort_limits}  # fmt: skip
    return check_reference(controller_robot(scenario), reference, horizon, scenario.period,
                           actions, f"{scenario.source}: reference", ctrl.joint_limits)  # fmt: skip


class SampleClock:
    """The controller's samples: when they are taken, which are missed, and the sensors read.

    Without ``[sensors]`` the samples are ``k T`` and the controller gets the plant's state.
    """

    def __init__(self, scenario: Scenario, period: float, steps: int):
        spec = scenario.sensors
        self.period = period  # [s]
        self.times = sample_times(period, steps, spec.jitter, scenario.seed)  # (steps + 1,) [s]
        self.missed = (
            missed(steps, spec.missed_samples, scenario.seed) if spec.missed_samples else None
        )
        self.jittered = bool(spec.jitter)
        kinds = tuple(j.kind for j in scenario.model.joints)
        self.sensors = Sensors(spec, kinds, period) if spec.reads_differently else None
        self.spec = spec

    def interval(self, k: int) -> float:
        """[s] from sample ``k`` to the next."""
        return float(self.times[k + 1] - self.times[k]) if self.jittered else self.period

    def report(self, done: int) -> dict:
        """What was applied: the sensors' settings, the missed samples, the intervals [s]."""
        gaps = np.diff(self.times[: done + 1])
        return {
            **self.spec.applied(),
            "missed_sample_count": int(self.missed[:done].sum()) if self.missed is not None else 0,
            "interval_min_s": float(gaps.min()) if gaps.size else None,
            "interval_max_s": float(gaps.max()) if gaps.size else None,
        }


def _loop(  # noqa: C901, PLR0912, PLR0915
    scenario, controller, plant, log, steps, clock, faults, bar, on_sample, times
) -> tuple[int, str, str]:
    """Step controller and plant ``steps`` times; return ``(steps done, status, message)``."""
    sim = scenario.simulation
    period = clock.period
    lam = scenario.controller.lambda1
    # tracking is scored against the reference the controller follows (a blended start is
    # anchored by the controller); a controller without one is scored against the scenario's
    reference = part(controller, "reference")
    if reference is None:
        reference = scenario_reference(scenario)
    max_speed_sq = sim.max_speed**2
    learning = isinstance(controller, AdpRiseController)
    learner = controller.learner if learning else None
    effective = log.u_eff is not None
    guarded = part(controller, "watchdog") is not None  # it answers for the torque
    wall = time.perf_counter_ns
    q, dq = initial_state(scenario)
    ref = np.zeros((3, scenario.n))  # (q_ref, q̇_ref, q̈_ref) at the current step
    held = np.zeros((3, scenario.n))  # the reference at a missed sample
    instants, skipped, sensors = clock.times, clock.missed, clock.sensors
    tau = np.zeros(scenario.n)
    for k in range(steps):
        t = float(instants[k]) if clock.jittered else k * period
        if skipped is not None and skipped[k]:  # missed: the driver holds the last torque
            reference_into(reference, t, held)
            ref = held
        else:
            q_meas, dq_meas = q, dq
            if faults is not None:
                faults.corrupt(t, controller)
                q_meas, dq_meas = faults.measure(t, q, dq)
            if sensors is not None:
                q_meas, dq_meas = sensors.measure(t, q_meas, dq_meas)
            start = wall()
            tau = controller.step(t, q_meas, dq_meas)
            if times is not None:
                times[k] = (wall() - start) * 1e-3
            if type(tau) is not np.ndarray or tau.dtype != float:
                tau = np.asarray(tau, dtype=float)
            if tau.shape != q.shape:
                raise ArmrlError(
                    f"controller: step(t, q, dq) returned shape {tau.shape}, expected {q.shape}"
                )
            if faults is not None:
                tau = faults.actuate(t, tau)
            if learning:  # the reference the controller just evaluated at t
                ref = controller.reference_state
            else:
                reference_into(reference, t, ref)
        rec = controller.last if learning else None
        power = log.fast(k, q, dq, ref, lam, tau, None if rec is None else rec.u)
        fd = None
        if effective or k % log.log_every == 0:
            fd = plant.f_plus_d(t, q, dq, *ref, lam)
        if effective:
            log.u_eff[k] = fd - tau
        if k % log.log_every == 0:
            log.record(t, q, dq, ref[0], k, fd, rec, learner)
            if on_sample is not None:
                on_sample(t, q, ref[0].copy())
        health = power + (rec.delta if rec is not None and not guarded else 0.0)
        if not math.isfinite(health):
            return k + 1, "diverged", _diverged(t, "", controller, learning)
        q, dq = plant.advance(t, q, dq, tau, clock.interval(k))
        if not dq.dot(dq) <= max_speed_sq:  # NaN fails this test too
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
                reason = "the plant's state is not finite"
            else:
                reason = (
                    f"joint-velocity norm {math.sqrt(dq @ dq):.3g} exceeds "
                    f"simulation.max_speed = {sim.max_speed:g}"
                )
            return k + 1, "diverged", _diverged(t + clock.interval(k), reason, controller, learning)
        if bar is not None and k % 1000 == 999:
            bar.update(1000)
    return steps, "ok", ""


def _limit_report(controller, log) -> dict | None:
    """What the joint-limit safety did, for the summary.

    The joints whose reference was held inside the limits, the steps each joint was braked, and
    how far past a limit the plant's true state went, per joint [rad or m] (at every controller
    step, :attr:`RunLog.past_limit`).
    """
    brake = part(controller, "limit_brake")
    past = log.past_limit
    return {
        "guarded": brake is not None,
        "margin": None if brake is None else brake.margin,
        "reference_held_inside": [] if brake is None else brake.reference_held,
        "slowed_steps": None if brake is None else brake.slowed_steps,
        "max_past_limit": [float(v) for v in past],
    }


def _diverged(t: float, reason: str, controller, learning: bool) -> str:
    """The message of a run stopped at ``t`` [s]: why, and what in the controller is not finite."""
    inside = controller.nonfinite() if learning else None
    if not reason and not inside:
        inside = "the torque is not finite"
    parts = [p for p in (reason, inside and f"in the controller {inside}") if p]
    return f"diverged at t = {t:.3f} s: " + "; ".join(parts)
