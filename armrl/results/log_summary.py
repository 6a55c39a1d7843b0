"""A loop armrl did not run, summarised: a robot's own log into ``summary.json`` and figures.

:func:`measure_log` (public as :func:`armrl.summarize_log`, which checks ``expect`` and the
robot first) takes what a real robot's loop logs — time, position, velocity, torque and
the reference, at the loop's rate — and the :class:`~armrl.robot.model.Robot`, and measures them
as ``armrl run`` measures its own runs: ``tracking`` (settle time, each joint's maxima over the
windows, against the settle bands of ``[expect]``), ``task_space`` (the tool frame, from the
forward kinematics of ``q`` and ``q_ref``), the torque against the effort limits, ``velocity``
against the velocity limits, ``oscillation`` (the end of the log), the ``status`` with its
reasons and, where bounds are given, ``expectations``. What a log does not hold (the learning,
the controller's gains, the plant) is null. With ``out`` it writes a folder as ``armrl run``
does: ``summary.json``, ``result.npz`` (the log) and ``figures/`` (tracking, torque, task space).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from armrl.core.errors import ArmrlError
from armrl.results.oscillation import oscillation_report
from armrl.results.result import SERIES, Result, save_result
from armrl.results.run_folder import write_folder
from armrl.results.status import (
    decide,
    effort_reason,
    expect_reason,
    oscillation_reason,
    speed_reason,
)
from armrl.results.summary import Expectations, Summary, Tracking
from armrl.results.task_space import task_space
from armrl.results.tracking import (
    check_expectations,
    late_start,
    settle_band,
    tracking_metrics,
)
from armrl.robot.model import Robot

#: The figures of :data:`armrl.results.plots.FIGURES` a log has what it takes to draw.
LOG_FIGURES = ("tracking", "torque", "task_space")


def _checked(t, series: dict, n: int) -> tuple[np.ndarray, dict, np.ndarray]:
    """``(t, series, dq_ref)``: ``t`` ``(T,)`` from 0, each series ``(T, n)`` of finite floats.

    One line on the first that is not (of a non-finite series, its first bad sample); ``dq_ref``
    (None: ``q_ref`` differentiated) apart.
    """
    t = np.asarray(t, float)
    if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ArmrlError("summarize_log: t must be (T,) finite times [s], increasing, T >= 2")
    out = {}
    for key, value in series.items():
        if value is None and key == "dq_ref":
            continue
        arr = np.asarray(value, float)
        if arr.shape != (t.size, n):
            raise ArmrlError(
                f"summarize_log: {key} must be (T, n) = ({t.size}, {n}), one column per joint "
                f"of the robot; got shape {arr.shape}"
            )
        bad = np.argwhere(~np.isfinite(arr))
        if bad.size:
            i, j = bad[0]
            raise ArmrlError(
                f"summarize_log: {key}[{i}, {j}] is {arr[i, j]} (sample {i}, t = {t[i]:g} s, "
                f"joint {j}); a log must be finite: cut it before the first bad sample"
            )
        out[key] = arr
    t = t - t[0]
    dq_ref = out.pop("dq_ref", None)
    return t, out, np.gradient(out["q_ref"], t, axis=0) if dq_ref is None else dq_ref


def _velocity(robot: Robot, t: np.ndarray, dq: np.ndarray) -> dict:
    """The log's peak ``|q̇|`` per joint, when, and against the velocity limits."""
    limit, names = robot.velocity_limit, robot.joint_names
    speed = np.abs(np.nan_to_num(dq, nan=0.0))
    peak = speed.max(axis=0)
    return {
        "limit": limit.tolist(),
        "peak": peak.tolist(),
        "peak_time_s": t[speed.argmax(axis=0)].tolist(),
        "peak_over_limit": (peak / limit).tolist(),
        "over_limit": [names[j] for j in np.nonzero(peak > limit)[0]],
        "units": [u.velocity for u in robot.units],
    }


def _task_space(robot: Robot, t, q, q_ref, duration: float, late: float, frame: str | None):
    frame = frame or robot.tool_frame
    plant, reference = robot.kinematics.poses(q, frame), robot.kinematics.poses(q_ref, frame)
    return task_space(frame, t, plant, reference, duration, None, None, late), plant, reference


def _arrays(t, log: dict, e, frames) -> dict:
    """The :data:`~armrl.results.result.SERIES` of a log: what it gave, NaN for the rest."""
    T, n = log["q"].shape
    arrays = {key: np.full((T, n), np.nan) for key in SERIES}
    arrays.update({key: np.zeros((T, 0)) for key in ("Wc", "Wa", "gamma_eig")})
    arrays.update(t=t, delta=np.full(T, np.nan), e=e, **log)
    arrays["frame_pos"], arrays["frame_pos_ref"] = frames[0][0], frames[1][0]
    return arrays


def measure_log(
    t, q, dq, tau, q_ref, robot: Robot, *, dq_ref=None, expect: dict | None = None,
    frame: str | None = None, name: str = "log", out: str | Path | None = None,
) -> Result:  # fmt: skip
    """Measure a loop's log as ``armrl run`` measures a run; with ``out``, write its folder.

    Args:
        t: the samples' times ``(T,)`` [s], increasing (the loop's rate: ``oscillation`` needs it).
        q: the measured positions ``(T, n)`` [rad or m, each joint in its unit].
        dq: the measured velocities ``(T, n)`` [rad/s or m/s].
        tau: the torque sent ``(T, n)`` [N m or N].
        q_ref: the reference ``(T, n)`` [rad or m].
        robot: the robot (:func:`armrl.load_robot`).
        dq_ref: the reference's velocity ``(T, n)``; None: ``q_ref`` differentiated.
        expect: bounds and measures as ``[expect]`` reads them (``scenario.expect``, or what
            :func:`armrl.summarize_log` checked): ``settle_band`` ``(n,)``, ``late_start``, ...
        frame: the frame tracked in task space (default: the robot's tool frame).
        name: what the summary calls the log (its ``scenario``).
        out: a folder to write, as ``armrl run --out`` writes one.

    Returns:
        A :class:`Result`: its ``summary`` and the log's series (NaN where a log has none).

    Raises:
        ArmrlError: a series of the wrong shape or not finite, times not increasing, or ``out``
            a folder armrl did not write.
    """
    expect = dict(expect or {})
    given = {"q": q, "dq": dq, "tau": tau, "q_ref": q_ref, "dq_ref": dq_ref}
    t, log, velocity_ref = _checked(t, given, robot.nv)
    period = float(np.median(np.diff(t)))
    e, duration = log["q_ref"] - log["q"], round(t.size * period, 9)  # [s], to the ns
    late = late_start(expect)
    ts, *frames = _task_space(robot, t, log["q"], log["q_ref"], duration, late, frame)
    oscillation = oscillation_report(velocity_ref - log["dq"], log["tau"], period,
                                     robot.effort_scale(), list(robot.joint_names))  # fmt: skip
    band, units = settle_band(expect, robot.units), robot.units
    figures = tracking_metrics(t, e, duration, None, band, late)
    tracking = Tracking(**figures, settle_band=band.tolist(), units=[u.position for u in units])
    velocity = _velocity(robot, t, log["dq"])
    status, reasons, expectations = _judge(robot, log["tau"], velocity, oscillation, expect,
                                           tracking)  # fmt: skip
    peak, effort = np.abs(log["tau"]).max(axis=0), robot.effort
    summary = Summary.from_dict({
        "scenario": name, "robot": robot.source.label, "joint_names": list(robot.joint_names),
        "joint_units": {k: [u.as_dict()[k] for u in units] for k in units[0].as_dict()},
        "duration_s": duration, "requested_duration_s": duration, "controller_period_s": period,
        "status": status, "message": f"a log of {t.size} samples at {1.0 / period:.6g} Hz",
        "status_reasons": reasons, "peak_torque_Nm": peak.tolist(), "effort_Nm": effort.tolist(),
        "effort_source": [j.effort_source for j in robot.joints],
        "peak_torque_over_effort": (peak / effort).tolist(), "velocity": velocity,
        "oscillation": oscillation,
    })  # fmt: skip
    summary = dataclasses.replace(summary, tracking=tracking, task_space=ts,
                                  expectations=expectations)  # fmt: skip
    result = Result(summary, _arrays(t, log, e, frames))
    if out is not None:
        write_folder(Path(out), lambda folder: _fill(result, folder), option="out")
    return result


def _judge(robot: Robot, tau, velocity: dict, oscillation, expect: dict, tracking: Tracking):
    """``(status, reasons, expectations)`` of a log, as a run's are found."""
    names, units = list(robot.joint_names), robot.units
    reasons = [
        effort_reason(tau, robot.effort, names, [u.effort for u in units]),
        speed_reason(velocity, names, [u.velocity for u in units]),
        oscillation_reason(oscillation, names, [u.velocity for u in units]),
    ]
    reasons = [r for r in reasons if r]
    status = decide("ok", reasons)
    checks = check_expectations(expect, status, tracking)
    expectations = None if checks is None else Expectations(**checks)
    unmet = expect_reason(expectations)
    if unmet:
        reasons.append(unmet)
        status = decide(status, reasons)
    return status, reasons, expectations


def _fill(result: Result, folder: Path) -> None:
    """Write ``summary.json``, ``result.npz`` and the figures a log has into ``folder``."""
    from armrl.results.plots import figure_names, save_figure

    save_result(result, folder)
    (folder / "figures").mkdir()
    for name in figure_names(result):
        if name in LOG_FIGURES:
            save_figure(name, result, folder / "figures")
