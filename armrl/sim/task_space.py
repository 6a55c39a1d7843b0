"""A run's tracking in task space: the reference's frame on the plant and on the reference.

The forward kinematics of the logged ``q`` and ``q_ref`` (:meth:`Kinematics.poses
<armrl.robot.kinematics.Kinematics.poses>`, a few µs a sample) gives the frame's poses; the
results layer turns them into millimetres and degrees (:func:`armrl.results.task_space.task_space`).
"""

from __future__ import annotations

from armrl.control.contracts import ik_residual
from armrl.control.reference import make_reference
from armrl.results.result import RunLog
from armrl.results.summary import TaskSpace
from armrl.results.task_space import task_space


def task_frame(scenario) -> str:
    """The frame a run is judged at in task space: ``[reference] frame``, else the tool frame."""
    return scenario.reference.frame or scenario.model.tool_frame


def reference_residual(scenario) -> dict | None:
    """The reference's own inverse kinematics residual (its ``ik_residual``), where it has one."""
    return ik_residual(make_reference(scenario.reference, blend=False))


def task_space_summary(scenario, log: RunLog, probe_until: float | None, late: float) -> TaskSpace:
    """The task-space figures of a finished run; the frame's positions are kept in ``log``.

    Args:
        scenario: the scenario run.
        log: its logs, finished (:meth:`RunLog.finish`); :meth:`RunLog.frame_paths` is filled.
        probe_until: [s] where the probe stops, None where it lasts the whole run.
        late: [s] the late window's start (``[expect] late_start``).
    """
    frame = task_frame(scenario)
    arrays = log.arrays()
    kinematics = scenario.model.kinematics
    plant = kinematics.poses(arrays["q"], frame)
    reference = kinematics.poses(arrays["q_ref"], frame)
    log.frame_paths(plant[0], reference[0])
    return task_space(
        frame,
        arrays["t"],
        plant,
        reference,
        scenario.duration,
        probe_until,
        reference_residual(scenario),
        late,
    )
