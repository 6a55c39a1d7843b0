"""A finished run judged: its status, and the reasons for it.

Its velocities against their limits, what the reference's check let run, the end of the run
for an oscillation, its learning and its ``[expect]`` (:mod:`armrl.results.status`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armrl.control.contracts import ControllerParts
from armrl.control.velocity_check import ReferenceSpeed
from armrl.results.oscillation import oscillation_report
from armrl.results.result import RunLog
from armrl.results.status import (
    ROUNDING,
    clip_reason,
    decide,
    effort_reason,
    expect_reason,
    learning_reason,
    oscillation_reason,
    speed_reason,
)
from armrl.results.summary import Expectations, Learning
from armrl.results.tracking import check_expectations
from armrl.sim.record import RunRecord


@dataclass(frozen=True)
class Verdict:
    """What :func:`judge` found: the status, its reasons, and the figures behind them."""

    status: str
    reasons: list[str]
    expectations: Expectations | None
    velocity: dict
    oscillation: dict | None


def _floats(values) -> list[float]:
    return [float(v) for v in np.asarray(values, float)]


def velocity_report(robot, log: RunLog, reference: ReferenceSpeed | None, action: str) -> dict:
    """Each joint's velocity limit, the plant's peak ``|q̇|`` and the reference's.

    In the joint's unit [rad/s or m/s], the plant's at every controller step; the joints over
    their limit by name.
    """
    limit = robot.velocity_limit
    peak, at = log.peak_speed
    names = robot.joint_names
    return {
        "limit": _floats(limit),  # inf (written null): none stated
        "peak": _floats(peak),
        "peak_time_s": _floats(at),
        "peak_over_limit": _floats(peak / limit),
        "over_limit": [names[j] for j in np.nonzero(peak > limit * (1.0 + ROUNDING))[0]],
        "reference_peak": None if reference is None else _floats(reference.peak),
        "reference_peak_time_s": None if reference is None else _floats(reference.peak_time),
        "reference_over_limit": [] if reference is None else [names[j] for j in reference.over],
        "reference_check": action,
        "units": [u.velocity for u in robot.units],
    }


def judge(scenario, parts: ControllerParts, log: RunLog, run: RunRecord,
          learned: Learning | None, tracking) -> Verdict:  # fmt: skip
    """The run's status and its reasons (none for a run that diverged: its message says why).

    ``[expect]``'s ``status`` is checked against the status the other findings give; where a
    bound does not hold, that is one more reason.

    Args:
        scenario: the scenario run.
        parts: its controller's parts (:func:`armrl.check_controller`).
        log: the run's logs, finished.
        run: what the loop knows.
        learned: the learning part of the summary, None for a controller that does not learn.
        tracking: the tracking figures.
    """
    robot = scenario.model
    names, units = list(robot.joint_names), [u.velocity for u in robot.units]
    period = run.period
    velocity = velocity_report(robot, log, run.reference_speed, scenario.controller.velocity_limits)
    finished = run.finished
    oscillation = None
    if finished:
        velocity_error = log.s - log.e @ np.asarray(scenario.controller.lambda1).T  # ė
        oscillation = oscillation_report(velocity_error, log.tau, period, robot.effort_scale(),
                                         names)  # fmt: skip
    reasons = [run.message] if run.status == "degraded" else []  # the watchdog's
    reasons.append(clip_reason(run.clipped_steps, run.saturated_steps, period))
    reasons.append(effort_reason(log.tau, robot.effort, names, [u.effort for u in robot.units]))
    reasons.append(speed_reason(velocity, names, units))
    checked = run.reference_check
    if checked is not None:  # what ran though the check found it (position, velocity, effort)
        reasons.extend(checked.warnings())
    reasons.append(oscillation_reason(oscillation, names, units))
    learning = parts.learning
    if learned is not None and learning is not None and learning.learn:
        reasons.append(learning_reason(learned, bool(learning.actor)))
    reasons = [r for r in reasons if r] if finished else []  # a diverged run's message says
    status = decide(run.status, reasons)
    checks = check_expectations(scenario.expect, status, tracking)
    expectations = None if checks is None else Expectations(**checks)
    unmet = expect_reason(expectations)
    if unmet:
        reasons.append(unmet)
        status = decide(status, reasons)
    return Verdict(status, reasons, expectations, velocity, oscillation)
