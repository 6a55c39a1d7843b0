"""Tracking figures of a run, per joint and over stated windows, and the checks of ``[expect]``.

Every window bound here can fail: ``settle_time_s`` says *when* tracking settled inside each
joint's settle band, and the per-joint maxima say how close it tracked over windows that do not
depend on it: after the probe stops, over the last half of the run, and late in the run (from
``[expect] late_start``). The scenario's ``[expect]`` states the band and the late window's start
(:func:`settle_band`, :func:`late_start`); each joint's band defaults to its units' (0.05 rad,
0.01 m: :mod:`armrl.robot.units`).
"""

from __future__ import annotations

import numpy as np

from armrl.results.summary import Check
from armrl.robot.units import JointUnits

LATE_START = 5.0  # [s] the late window's start where ``[expect] late_start`` states none

#: Per-joint windows: key in ``summary["tracking"]`` → what the window is.
WINDOWS = {
    "max_abs_error_after_probe_rad": "t ≥ probe.until (None while the probe lasts the whole run)",
    "max_abs_error_last_half_rad": "the last half of the run",
    "max_abs_error_late_rad": "t ≥ late_start_s (None for runs no longer than it)",
}

#: Keys ``[expect]`` may bound: the scalars, then the per-joint windows (a number bounds every
#: joint, a list one bound per joint).
SCALARS = ("settle_time_s", "rms_error_rad", "max_abs_error_rad")

#: Keys of ``[expect]`` that say how the figures are measured, not bounds on them.
MEASURES = ("settle_band", "late_start")


def late_start(expect: dict | None) -> float:
    """The late window's start [s]: ``[expect] late_start``, else :data:`LATE_START`."""
    return float((expect or {}).get("late_start", LATE_START))


def settle_band(expect: dict | None, units: list[JointUnits]) -> np.ndarray:
    """Each joint's settle band ``(n,)`` in its unit: ``[expect] settle_band``, else its units'."""
    stated = (expect or {}).get("settle_band")
    band = [u.settle_band for u in units] if stated is None else stated
    return np.broadcast_to(np.asarray(band, float), (len(units),)).copy()


def _window_max(t: np.ndarray, abs_e: np.ndarray, start: float | None) -> list[float] | None:
    """Per-joint max of ``abs_e`` ``(K, n)`` over ``t ≥ start``; None for an empty window."""
    if start is None:
        return None
    mask = t >= start - 1e-12
    if not mask.any():
        return None
    return [float(v) for v in abs_e[mask].max(axis=0)]


def tracking_metrics(
    t: np.ndarray,
    e: np.ndarray,
    duration: float,
    probe_until: float | None,
    band: np.ndarray,
    late: float = LATE_START,
) -> dict:
    """Tracking figures from the per-step errors ``e`` ``(K, n)`` at times ``t`` ``(K,)`` [s].

    ``settle_time_s`` is the first time after which every ``|e_j| ≤ band_j`` for the rest of the
    run (0 if it always was; None if it never settles); ``band`` ``(n,)`` is each joint's settle
    band in its own unit (:func:`settle_band`); ``rms_error_rad`` is over ``t ≥ settle_time_s``;
    ``max_abs_error_rad`` over the whole run. The windows of :data:`WINDOWS` give one maximum per
    joint, the late one over ``t ≥ late`` [s] (``late_start_s``, stated with the figures).
    ``duration`` [s] is what was asked for: a run that stopped early has no "last half" beyond
    what it computed, so the window is that of the requested run.
    """
    empty = {key: None for key in (*SCALARS, *WINDOWS)}
    if e.shape[0] == 0:
        return {**empty, "late_start_s": late}
    abs_e = np.abs(e)
    emax = abs_e.max(axis=1)
    band = np.asarray(band, float)
    inside = np.all(abs_e <= band, axis=1)  # NaN counts as outside
    above = np.nonzero(~inside)[0]
    settle = rms = None
    if not (above.size and above[-1] == emax.size - 1):
        start = 0 if above.size == 0 else above[-1] + 1
        settle = float(t[start])
        rms = float(np.sqrt((e[start:] ** 2).mean()))
    return {
        "settle_time_s": settle,
        "rms_error_rad": rms,
        "max_abs_error_rad": float(emax.max()),
        "max_abs_error_after_probe_rad": _window_max(t, abs_e, probe_until),
        "max_abs_error_last_half_rad": _window_max(t, abs_e, 0.5 * duration),
        "max_abs_error_late_rad": _window_max(t, abs_e, late if duration > late else None),
        "late_start_s": late,
    }


def worst(value) -> float | None:
    """The largest entry of a per-joint figure (the figure itself for a scalar)."""
    if value is None:
        return None
    return float(max(value)) if isinstance(value, list) else float(value)


def check_expectations(expect: dict, status: str, tracking) -> dict | None:
    """Compare a run with the bounds its scenario states (``[expect]``).

    A per-joint window holds when every joint's maximum is within its bound; a figure that does
    not exist for the run (a window it never reached) does not hold.

    Args:
        expect: the scenario's ``[expect]``.
        status: the run's status.
        tracking: its :class:`armrl.results.summary.Tracking`.

    Returns ``{"holds": bool, "checks": {key: Check}}``, or None without bounds (the keys of
    :data:`MEASURES` are none).
    """
    bounds = {key: bound for key, bound in (expect or {}).items() if key not in MEASURES}
    if not bounds:
        return None
    checks = {}
    for key, bound in bounds.items():
        if key == "status":
            value, ok = status, status == bound
        else:
            value = getattr(tracking, key)
            ok = value is not None and bool(np.all(np.asarray(value) <= np.asarray(bound)))
        checks[key] = Check(bound=bound, value=value, holds=ok)
    return {"holds": all(c.holds for c in checks.values()), "checks": checks}
