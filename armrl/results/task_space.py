"""Tracking in task space: how far a frame of the plant is from the reference's, in mm and deg.

The poses come as arrays (the forward kinematics is the caller's): positions ``(T, 3)`` [m] and
rotations ``(T, 3, 3)`` in the base frame, of the plant (at the logged ``q``) and of the
reference (at the logged ``q_ref``). The windows are the joints' (:data:`~armrl.results.tracking.
WINDOWS`): after the probe, the last half of the run, and the late window (``t ≥ late``).
"""

from __future__ import annotations

import numpy as np

from armrl.results.summary import TaskSpace, TaskWindow
from armrl.results.tracking import LATE_START


def position_error_mm(p: np.ndarray, p_ref: np.ndarray) -> np.ndarray:
    """``‖p − p_ref‖`` ``(T,)`` [mm] of positions ``(T, 3)`` [m]."""
    return 1e3 * np.linalg.norm(np.asarray(p) - np.asarray(p_ref), axis=-1)


def orientation_error_deg(rot: np.ndarray, rot_ref: np.ndarray) -> np.ndarray:
    """The angle of ``R_refᵀ R`` ``(T,)`` [deg] of rotations ``(T, 3, 3)``: ``‖log₃(R_refᵀ R)‖``.

    From ``atan2(sin θ, cos θ)``, ``sin θ`` the norm of the skew part and ``cos θ`` from the
    trace, which keeps its precision near 0 and near 180°.
    """
    err = np.einsum("kji,kjl->kil", np.asarray(rot_ref), np.asarray(rot))  # R_refᵀ R
    skew = np.stack(
        [err[:, 2, 1] - err[:, 1, 2], err[:, 0, 2] - err[:, 2, 0], err[:, 1, 0] - err[:, 0, 1]],
        axis=-1,
    )
    sin = 0.5 * np.linalg.norm(skew, axis=-1)
    cos = 0.5 * (np.trace(err, axis1=1, axis2=2) - 1.0)
    return np.degrees(np.arctan2(sin, cos))


def _window(t: np.ndarray, pos: np.ndarray, ang: np.ndarray, start: float | None):
    """The :class:`TaskWindow` over ``t ≥ start`` [s]; None for no start or an empty window."""
    if start is None:
        return None
    mask = t >= start - 1e-12  # as the joints' windows
    if not mask.any():
        return None
    p, a = pos[mask], ang[mask]
    return TaskWindow(
        start_s=float(start),
        max_position_error_mm=float(p.max()),
        rms_position_error_mm=float(np.sqrt(np.mean(p**2))),
        max_orientation_error_deg=float(a.max()),
        rms_orientation_error_deg=float(np.sqrt(np.mean(a**2))),
    )


def task_space(
    frame: str,
    t: np.ndarray,
    plant: tuple[np.ndarray, np.ndarray],
    reference: tuple[np.ndarray, np.ndarray],
    duration: float,
    probe_until: float | None,
    reference_residual: dict | None = None,
    late: float = LATE_START,
) -> TaskSpace:
    """The :class:`TaskSpace` figures of ``frame`` over a run.

    Args:
        frame: the frame's name.
        t: ``(T,)`` [s], the logged times.
        plant: the plant's frame along the run: positions ``(T, 3)`` [m], rotations
            ``(T, 3, 3)``.
        reference: the reference's, as ``plant``.
        duration: the requested run [s] (its last half is the window's, as for the joints).
        probe_until: [s] where the probe stops, None where it lasts the whole run.
        reference_residual: the reference's own inverse kinematics residual, copied.
        late: [s] the late window's start (the joints' ``late_start_s``).
    """
    t = np.asarray(t, float)
    if t.size == 0:
        return TaskSpace(frame=frame, reference_residual=reference_residual)
    pos = position_error_mm(plant[0], reference[0])
    ang = orientation_error_deg(plant[1], reference[1])
    return TaskSpace(
        frame=frame,
        max_position_error_mm=float(pos.max()),
        max_orientation_error_deg=float(ang.max()),
        after_probe=_window(t, pos, ang, probe_until),
        last_half=_window(t, pos, ang, 0.5 * duration),
        late=_window(t, pos, ang, late if duration > late else None),
        reference_residual=reference_residual,
    )


def late_window(ts: TaskSpace) -> tuple[TaskWindow | None, str]:
    """The window a run is judged by, and how to say it: the late one, else the last half."""
    if ts.late is not None:
        return ts.late, f"after {ts.late.start_s:g} s"
    return ts.last_half, "over the last half"
