"""Building a run's :class:`~armrl.results.summary.Summary` from its logs, in one place.

Every controller gets the same run, tracking (joints and task space) and cost figures; the
learning part (weights, branch, Bellman error, warm start; :mod:`armrl.sim.learning`) is filled
for armrl's learning controller only (:attr:`ControllerParts.learning
<armrl.control.contracts.ControllerParts.learning>`). The message's sentences are the results'
(:func:`armrl.results.printout.outcome_message`).
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

import numpy as np

from armrl.control.contracts import ControllerParts
from armrl.results.printout import outcome_message, versions
from armrl.results.result import RunLog
from armrl.results.summary import FaultReport, GainCondition, Learning, Summary, Tracking
from armrl.results.tracking import late_start, settle_band, tracking_metrics
from armrl.results.writing import json_ready
from armrl.sim.learning import check_points, learning_summary, plant_check
from armrl.sim.record import RunRecord
from armrl.sim.task_space import task_space_summary
from armrl.sim.verdict import judge


def scenario_hash(scenario) -> str:
    """SHA-256 of the resolved scenario.

    Every value after defaults and overrides counts, the robot by the contents of its URDF; the
    name of the scenario file, the folder it was run from and where the URDF lies do not.
    """
    resolved = {k: v for k, v in scenario.to_dict().items() if k != "source"}
    resolved["robot"] = hashlib.sha256(scenario.model.source.text.encode("utf-8")).hexdigest()
    text = json.dumps(json_ready(resolved), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def package_dirs(scenario) -> list[str]:
    """The scenario's ``package_dirs``, absolute: where a replay looks for its meshes."""
    return [str(Path(d).resolve()) for d in scenario.table.get("package_dirs", [])]


def _floats(a) -> list | None:
    return None if a is None else [float(v) for v in np.asarray(a)]


def _tracking(scenario, log: RunLog, probe_until: float | None) -> Tracking:
    """The joints' tracking figures, each joint against its settle band and in its unit."""
    units = scenario.model.units
    band, late = settle_band(scenario.expect, units), late_start(scenario.expect)
    return Tracking(
        **tracking_metrics(log.t_fast, log.e, scenario.duration, probe_until, band, late),
        settle_band=band.tolist(),
        units=[u.position for u in units],
    )


def _probe_until(scenario, learned: Learning | None) -> float | None:
    """[s] where the probe stops, None where it lasts the whole run (or there is none)."""
    probe = scenario.probe
    probe_on = probe.amplitude > 0 and bool(probe.frequencies) and learned is not None
    return probe.until if probe_on and probe.until < scenario.duration else None


def _message(parts: ControllerParts, run: RunRecord, learned, tracking, names) -> str:
    """The summary's message: the loop's (why it stopped), then what the run reached."""
    learner = parts.learner
    if run.finished:
        return outcome_message(run.status, run.message, learned, tracking, names)
    if learned is None:
        return run.message
    Wc, Wa = learner.Wc, learner.Wa
    return (
        f"{run.message}; at the stop max |Wc| = {np.max(np.abs(Wc)):.3g}, "
        f"max |Wa| = {np.max(np.abs(Wa)):.3g}"
    )


def _robot_keys(scenario) -> dict:
    """The summary's keys of the scenario and its robot."""
    robot = scenario.model
    units = robot.units
    return {
        "scenario": scenario.name,
        "scenario_file": scenario.source,
        "scenario_hash": scenario_hash(scenario),
        "robot": scenario.robot,
        "lock": list(scenario.lock),
        "package_dirs": package_dirs(scenario),
        "joint_names": list(robot.joint_names),
        "joint_units": {k: [u.as_dict()[k] for u in units] for k in units[0].as_dict()},
        "robot_notes": robot.notes(),
        "seed": scenario.seed,
        "mode": scenario.mode,
        "effort_source": [j.effort_source for j in robot.joints],
    }


def _run_keys(scenario, parts: ControllerParts, log: RunLog, run: RunRecord) -> dict:
    """The summary's keys of what ran: controller, engine, steps, torques and the loop's reports."""
    tau = np.abs(log.tau)
    peak = tau.max(axis=0) if tau.size else None
    condition, faults, units = run.rise_gain_condition, run.faults, scenario.model.units
    design = scenario.controller.design
    return {
        "versions": {**versions(), run.engine: run.engine_version},
        "controller": parts.name,
        "engine": run.engine,
        "balanced_inertia": run.balanced_inertia,
        "duration_s": float(log.steps_done * run.period),
        "requested_duration_s": scenario.duration,
        "dt_s": scenario.simulation.dt,
        "plant_dt_s": run.plant_dt,
        "controller_period_s": run.period,
        "rise_gain_condition": None
        if condition is None
        else GainCondition(**condition, units=[u.effort for u in units]),
        "peak_torque_Nm": _floats(peak),
        "effort_Nm": _floats(run.effort),
        "peak_torque_over_effort": None if peak is None else _floats(peak / run.effort),
        "clipped_steps": run.clipped_steps,
        "reference_check": None
        if run.reference_check is None
        else run.reference_check.report(scenario.model),
        "gain_design": None if design is None else design.to_dict(),
        "feedforward": scenario.controller.feedforward,
        "reference_blend_s": scenario.reference.blend,
        "cost_u": log.cost(scenario.Q, scenario.R, log.u),
        "cost_u_eff": log.cost(scenario.Q, scenario.R, log.u_eff),
        "faults": None if faults is None else FaultReport(**faults),
        "sensors": run.sensors,
        "watchdog": run.watchdog,
        "joint_limits": run.joint_limits,
        "plant_friction": run.plant_friction,
        "friction_identified": identified_friction(parts, run.plant_friction),
    }


def summarize(scenario, parts: ControllerParts, log: RunLog, run: RunRecord,
              wall0: float) -> Summary:  # fmt: skip
    """Build the :class:`Summary` of a run.

    Args:
        scenario: the scenario run.
        parts: its controller's parts (:func:`armrl.check_controller`).
        log: the run's logs, finished.
        run: what the loop knows (:class:`~armrl.sim.record.RunRecord`).
        wall0: ``time.perf_counter()`` at the start of the run.
    """
    learning = parts.learning
    points = check_points(scenario, learning) if learning is not None else []
    learned = learning_summary(scenario, learning, points) if learning is not None else None
    probe_until = _probe_until(scenario, learned)
    tracking = _tracking(scenario, log, probe_until)
    names = list(scenario.model.joint_names)
    message = _message(parts, run, learned, tracking, names)
    verdict = judge(scenario, parts, log, run, learned, tracking)
    on_plant = None
    if learned is not None:
        on_plant = plant_check(scenario, learning, log.arrays(), points, learned.exact_weights)
    return Summary(
        **_robot_keys(scenario),
        **_run_keys(scenario, parts, log, run),
        status=verdict.status,
        message=message,
        status_reasons=verdict.reasons,
        learning=learned,
        plant_check=on_plant,
        tracking=tracking,
        task_space=task_space_summary(scenario, log, probe_until, late_start(scenario.expect)),
        velocity=verdict.velocity,
        oscillation=verdict.oscillation,
        expectations=verdict.expectations,
        wall_time_s=time.perf_counter() - wall0,
    )


def identified_friction(parts: ControllerParts, plant: dict | None) -> dict | None:
    """What an identifying feedforward found, beside the plant's Coulomb friction, or None."""
    if parts.identifier is None:
        return None
    out = parts.identifier.report()
    if plant is not None:
        found, true = np.array(out["coulomb_Nm"]), np.array(plant["coulomb_Nm"])
        with np.errstate(divide="ignore", invalid="ignore"):
            error = np.where(true > 0, found / true - 1.0, np.nan)
        out["plant_coulomb_Nm"] = _floats(true)
        out["plant_viscous_Nms_per_rad"] = list(plant["viscous_Nms_per_rad"])
        out["coulomb_error_fraction"] = [None if np.isnan(v) else float(v) for v in error]
    return out
