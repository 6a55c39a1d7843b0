"""The simulator: one loop of a controller sampled with a zero-order hold on the plant.

Every command runs its simulations through :func:`simulate` (``run``, ``compare``, ``bench``,
``sweep``, the live viewer). The controller is anything with ``step(t, q, dq) -> tau``
(:class:`armrl.core.contracts.Controller`; what else the loop reads of it is its
:class:`~armrl.control.contracts.ControllerParts`); the faults of the scenario sit between it
and the plant (:class:`armrl.core.contracts.Plant`); the tracking figures and the cost are scored
on the plant's true state. A run that diverges stops and says what went non-finite (or too fast)
and when: the result up to then is kept, never an exception.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from contextlib import nullcontext

import numpy as np

from armrl.control import reference_check
from armrl.control.contracts import ControllerParts, check_controller
from armrl.control.reference import Blend, reference_into
from armrl.control.rise import gain_condition
from armrl.core.contracts import disturbance_bounds
from armrl.core.errors import ArmrlError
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
from armrl.sim.record import RunRecord
from armrl.sim.sizes import check_memory
from armrl.sim.summarize import summarize


def rise_bounds(scenario: Scenario, disturbance) -> tuple:
    """``(ζ1, ζ2)`` for the gain condition: the scenario's, or those of its disturbance.

    Each a number or one per joint ``(n,)`` (the disturbance's ``joint_bounds`` where it has
    them), None where unknown.
    """
    ctrl = scenario.controller
    z1, z2 = disturbance_bounds(disturbance)
    return (
        ctrl.zeta1 if ctrl.zeta1 is not None else z1,
        ctrl.zeta2 if ctrl.zeta2 is not None else z2,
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
            [N m]) to use instead of :func:`armrl.build_controller`'s, checked by
            :func:`armrl.check_controller`. Where it has a ``period`` [s] it must match the
            scenario's. An :class:`~armrl.control.adp_rise.AdpRiseController` also reports its
            learning (weights, branch, Bellman error); any other gets the tracking, torque and
            cost figures.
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
    controller = controller if controller is not None else build_controller(scenario)
    parts = check_controller(controller, scenario.period)
    check_memory(scenario, effective=effective_cost, time_steps=time_steps)  # before allocating
    checked = check_reference_at_start(scenario, parts)  # refused here: nothing has run
    disturbance = scenario_disturbance(scenario)
    plant = make_plant(scenario, disturbance)
    log = _run_log(scenario, parts, plant, effective_cost)
    faults = (
        Faults(scenario.faults, plant, scenario.seed, scenario.period)
        if scenario.faults.any
        else None
    )
    clock = SampleClock(scenario, scenario.period, scenario.steps)
    times = np.zeros(scenario.steps) if time_steps else None  # [µs] each step taken, in order
    loop0 = time.perf_counter()
    with _progress_bar(scenario, progress) as bar, np.errstate(over="ignore", invalid="ignore"):
        # a diverging state is caught in the loop
        done, status, message = _loop(scenario, parts, plant, log, clock,
                                      _Sampler(controller, parts, faults, clock, times),
                                      _on_log(log, on_sample, bar))  # fmt: skip
    loop_time = time.perf_counter() - loop0
    log.finish(done)
    record = _record(scenario, parts, plant, log, faults=faults, clock=clock, checked=checked,
                     disturbance=disturbance, ended=(done, status, message))  # fmt: skip
    summary = summarize(scenario, parts, log, record, wall0)
    step_time = None if times is None else _step_times(times, clock, done)
    return Result(summary, log.arrays(), step_time_us=step_time, loop_time_s=loop_time)


def _run_log(scenario: Scenario, parts: ControllerParts, plant, effective: bool) -> RunLog:
    """The run's logs, sized for its steps, joints and (for a learning controller) weights."""
    sim = scenario.simulation
    weights = 0 if parts.learning is None else parts.learning.basis.size
    limits = (plant.robot.lower, plant.robot.upper)
    return RunLog(scenario.steps, round(sim.controller_rate / sim.log_rate), scenario.n, weights,
                  scenario.period, effective, limits)  # fmt: skip


def _progress_bar(scenario: Scenario, progress: bool | None):
    """A tqdm bar over the run's steps (closed at the end), or a context of None."""
    show = progress if progress is not None else (sys.stderr.isatty() and scenario.duration > 10)
    if not show:
        return nullcontext(None)
    from tqdm import tqdm

    return tqdm(total=scenario.steps, unit="step", desc=scenario.name, mininterval=0.5,
                leave=False)  # fmt: skip


def _step_times(times: np.ndarray, clock: SampleClock, done: int) -> np.ndarray:
    """Each step's ``controller.step`` time [µs], ``(done,)``: 0 at a missed sample.

    ``times`` holds the samples taken, in order.
    """
    if clock.missed is None:
        return times[:done]
    out = np.zeros(done)
    taken = ~clock.missed[:done]
    out[taken] = times[: int(taken.sum())]
    return out


def _record(scenario: Scenario, parts: ControllerParts, plant, log: RunLog, *, faults,
            clock: SampleClock, checked, disturbance, ended: tuple) -> RunRecord:  # fmt: skip
    """What the loop knows of the finished run, for its summary.

    Args:
        scenario: the scenario run.
        parts: its controller's parts.
        plant: its plant.
        log: its logs, finished.
        faults: its :class:`~armrl.plant.faults.Faults`, or None.
        clock: its samples.
        checked: the reference checked before the run.
        disturbance: the plant's ``d(t)`` (its bounds for the gain condition).
        ended: what the loop returned, ``(steps done, status, message)``.
    """
    done, status, message = ended
    clipped = parts.clipped_steps()
    condition = None
    if parts.rise is not None:
        zeta1, zeta2 = rise_bounds(scenario, disturbance)
        condition = (
            gain_condition(parts.rise.gains, zeta1, zeta2, plant.robot.joint_names)
            if zeta1 is not None and zeta2 is not None
            else {"holds": None, "note": "no bounds stated for a custom disturbance"}
        )
    watchdog = parts.watchdog
    if status == "ok" and watchdog is not None and watchdog.degraded:
        status, message = "degraded", watchdog.message()
    return RunRecord(
        status=status,
        message=message,
        period=scenario.period,
        plant_dt=plant.h,
        rise_gain_condition=condition,
        faults=faults.report(clipped) if faults is not None else None,
        sensors=clock.report(done) if scenario.sensors.any else None,
        watchdog=watchdog.report() if watchdog is not None else None,
        joint_limits=_limit_report(parts, log),
        clipped_steps=clipped,
        saturated_steps=faults.saturated_steps if faults is not None else 0,
        reference_check=checked,
        effort=plant.robot.effort,
        engine=plant.engine,
        engine_version=plant.version(),
        balanced_inertia=plant.balanced_inertia,
        plant_friction=plant.friction_report(),
    )


def check_reference_at_start(scenario: Scenario, parts: ControllerParts):
    """The reference's position, velocity and torque against each joint's limits, before the run.

    The reference the run follows (the controller's, else the scenario's), a blend started at
    the run's initial state, read over the run against the controller's model
    (:func:`armrl.control.reference_check.check_reference`): a
    :class:`~armrl.control.reference_check.ReferenceCheck`.

    Raises:
        ArmrlError: a joint's reference leaves its position limits, exceeds its velocity limit
            or needs more than its effort limit, and ``controller.position_limits``,
            ``velocity_limits`` or ``effort_limits`` is ``"refuse"``.
    """
    reference = parts.reference if parts.reference is not None else scenario_reference(scenario)
    if isinstance(reference, Blend) and not reference.anchored:  # as the controller will
        reference = Blend(reference.nominal, reference.duration)
        reference.anchor(0.0, *initial_state(scenario))
    horizon = scenario.steps * scenario.period
    ctrl = scenario.controller
    actions = {"position": ctrl.position_limits, "velocity": ctrl.velocity_limits,
               "effort": ctrl.effort_limits}  # fmt: skip
    return reference_check.check_reference(controller_robot(scenario), reference, horizon,
                                           scenario.period, actions,
                                           f"{scenario.source}: reference",
                                           ctrl.joint_limits)  # fmt: skip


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


class _Sampler:
    """The controller's sample: what it measures, its step, what the actuators apply.

    :attr:`take` is ``controller.step`` itself where nothing lies between the plant and the
    controller (no faults, no sensors, no timing), else a function ``(t, q, q̇) -> τ`` that
    measures through the faults and sensors, times the step and actuates through the faults.
    """

    def __init__(self, controller, parts: ControllerParts, faults, clock, times):
        self._controller, self._step, self._faults = controller, parts.step, faults
        self._sensors, self._times = clock.sensors, times  # (steps,) [µs] or None
        self.name = type(controller).__name__  # what a refusal of its torque names
        self.taken = 0  # samples taken (timed in ``times[:taken]``)
        plain = faults is None and clock.sensors is None and times is None
        self.take = parts.step if plain else self._take

    def _take(self, t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        faults, sensors = self._faults, self._sensors
        if faults is not None:
            faults.corrupt(t, self._controller)
            q, dq = faults.measure(t, q, dq)
        if sensors is not None:
            q, dq = sensors.measure(t, q, dq)
        step, times = self._step, self._times
        if times is None:
            tau = step(t, q, dq)
        else:
            wall = time.perf_counter_ns
            start = wall()
            tau = step(t, q, dq)
            times[self.taken] = (wall() - start) * 1e-3  # [µs]
            self.taken += 1
        if faults is None:
            return tau
        return faults.actuate(t, _torque(tau, q.shape, self.name))


def _on_log(log: RunLog, on_sample, bar) -> Callable:
    """What the loop calls at a log sample: :meth:`RunLog.record`, with the viewer and the bar.

    ``log.record`` itself where there is neither an ``on_sample`` nor a progress bar.
    """
    if on_sample is None and bar is None:
        return log.record
    every = log.log_every

    def record(t, q, dq, q_ref, k, fd, rec, learner) -> None:
        log.record(t, q, dq, q_ref, k, fd, rec, learner)
        if on_sample is not None:
            on_sample(t, q, q_ref.copy())
        if bar is not None:
            bar.update(every)

    return record


def _torque(tau, shape: tuple, name: str) -> np.ndarray:
    """``tau`` as a float array of ``shape``, or the one line saying what ``name``'s step returned.

    Only a step that did not return a float ndarray of ``shape`` comes here (the loop checks).
    """
    if type(tau) is not np.ndarray or tau.dtype != float:
        try:
            tau = np.asarray(tau, dtype=float)
        except (TypeError, ValueError):
            raise ArmrlError(
                f"controller {name}: step(t, q, dq) returned {type(tau).__name__} {tau!r:.80}, "
                f"not numbers; return the torque as a float array of shape {shape} [N m]"
            ) from None
    if tau.shape != shape:
        raise ArmrlError(
            f"controller {name}: step(t, q, dq) returned shape {tau.shape}, expected {shape}"
        )
    return tau


def _loop(scenario, parts: ControllerParts, plant, log: RunLog, clock, sampler: _Sampler,
          on_log: Callable) -> tuple[int, str, str]:  # fmt: skip
    """Step controller and plant over the run; return ``(steps done, status, message)``.

    Tracking is scored against the reference the controller follows (a blended start is
    anchored by the controller); a controller without one is scored against the scenario's.
    What the steps read is bound before the first, but for what changes each step (the plant's
    ``advance``, the learning controller's ``last`` and ``reference_state``).
    """
    period, lam = clock.period, scenario.controller.lambda1
    learning, learner = parts.learning, parts.learner
    reference = parts.reference if parts.reference is not None else scenario_reference(scenario)
    max_speed_sq = scenario.simulation.max_speed**2
    watched = learning is not None and parts.watchdog is None  # a watchdog answers for the torque
    u_eff, log_every, fast, f_plus_d = log.u_eff, log.log_every, log.fast, plant.f_plus_d
    take, interval = sampler.take, clock.interval
    q, dq = initial_state(scenario)
    ref, held = np.zeros((3, scenario.n)), np.zeros((3, scenario.n))  # (q_ref, q̇_ref, q̈_ref)
    instants, skipped, jittered = clock.times, clock.missed, clock.jittered
    tau = np.zeros(scenario.n)
    for k in range(scenario.steps):
        t = float(instants[k]) if jittered else k * period
        if skipped is not None and skipped[k]:  # missed: the driver holds the last torque
            reference_into(reference, t, held)
            ref = held
        else:
            tau = take(t, q, dq)
            if type(tau) is not np.ndarray or tau.dtype != float or tau.shape != q.shape:
                tau = _torque(tau, q.shape, sampler.name)
            if learning is not None:  # the reference the controller just evaluated at t
                ref = learning.reference_state
            else:
                reference_into(reference, t, ref)
        rec = learning.last if learning is not None else None
        power = fast(k, q, dq, ref, lam, tau, None if rec is None else rec.u)
        logged = k % log_every == 0
        fd = f_plus_d(t, q, dq, *ref, lam) if u_eff is not None or logged else None
        if u_eff is not None:
            u_eff[k] = fd - tau
        if logged:
            on_log(t, q, dq, ref[0], k, fd, rec, learner)
        if not math.isfinite(power + rec.delta if watched and rec is not None else power):
            return k + 1, "diverged", _diverged(t, "", learning)
        q, dq = plant.advance(t, q, dq, tau, interval(k))
        if not dq.dot(dq) <= max_speed_sq:  # NaN fails this test too
            reason = _too_fast(q, dq, scenario.simulation.max_speed)
            return k + 1, "diverged", _diverged(t + interval(k), reason, learning)
    return scenario.steps, "ok", ""


def _too_fast(q: np.ndarray, dq: np.ndarray, max_speed: float) -> str:
    """Why a run stopped on its speed check: a state not finite, or too fast [rad/s]."""
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
        return "the plant's state is not finite"
    return (
        f"joint-velocity norm {math.sqrt(dq @ dq):.3g} exceeds simulation.max_speed = {max_speed:g}"
    )


def _limit_report(parts: ControllerParts, log: RunLog) -> dict:
    """What the joint-limit safety did, for the summary.

    The joints whose reference was held inside the limits, the steps each joint was braked, and
    how far past a limit the plant's true state went, per joint [rad or m] (at every controller
    step, :attr:`RunLog.past_limit`).
    """
    brake = parts.limit_brake
    past = log.past_limit
    return {
        "guarded": brake is not None,
        "margin": None if brake is None else brake.margin,
        "reference_held_inside": [] if brake is None else brake.reference_held,
        "slowed_steps": None if brake is None else brake.slowed_steps,
        "max_past_limit": [float(v) for v in past],
    }


def _diverged(t: float, reason: str, learning) -> str:
    """The message of a run stopped at ``t`` [s]: why, and what in the controller is not finite."""
    inside = learning.nonfinite() if learning is not None else None
    if not reason and not inside:
        inside = "the torque is not finite"
    parts = [p for p in (reason, inside and f"in the controller {inside}") if p]
    return f"diverged at t = {t:.3f} s: " + "; ".join(parts)
