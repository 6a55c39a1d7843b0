"""Tracking figures of a run, per joint and over stated windows, and the checks of ``[expect]``.

Every window bound here can fail: ``settle_time_s`` says *when* tracking settled below
:data:`SETTLE_THRESHOLD`, and the per-joint maxima say how close it tracked over windows that do
not depend on it: after the probe stops, over the last half of the run, and after 5 s.
"""

from __future__ import annotations

import numpy as np

from armrl.results.summary import Check

SETTLE_THRESHOLD = 0.05  # [rad] |e_j| below which a revolute joint counts as settled
# (a prismatic joint's band, in m, is armrl.robot.units.SETTLE_BAND_M; Robot.units gives
# each joint's)
LATE_START = 5.0  # [s] start of the ``after_5s`` window

#: Per-joint windows: key in ``summary["tracking"]`` → what the window is.
WINDOWS = {
    "max_abs_error_after_probe_rad": "t ≥ probe.until (None while the probe lasts the whole run)",
    "max_abs_error_last_half_rad": "the last half of the run",
    "max_abs_error_after_5s_rad": "t ≥ 5 s (None for runs of 5 s or less)",
}

#: Keys ``[expect]`` may bound: the scalars, then the per-joint windows (a number bounds every
#: joint, a list one bound per joint).
SCALARS = ("settle_time_s", "rms_error_rad", "max_abs_error_rad")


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
    band: np.ndarray | None = None,
) -> dict:
    """Tracking figures from the per-step errors ``e`` ``(K, n)`` at times ``t`` ``(K,)`` [s].

    ``settle_time_s`` is the first time after which every ``|e_j| ≤ band_j`` for the rest of the
    run (0 if it always was; None if it never settles); ``band`` ``(n,)`` is each joint's settle
    band in its own unit (None: :data:`SETTLE_THRESHOLD` for every joint, 0.05 rad);
    ``rms_error_rad`` is over ``t ≥
    settle_time_s``; ``max_abs_error_rad`` over the whole run. The windows of :data:`WINDOWS`
    give one maximum per joint. ``duration`` [s] is what was asked for: a run that stopped early
    has no "last half" beyond what it computed, so the window is that of the requested run.
    """
    empty = {key: None for key in (*SCALARS, *WINDOWS)}
    if e.shape[0] == 0:
        return empty
    abs_e = np.abs(e)
    emax = abs_e.max(axis=1)
    band = np.full(e.shape[1], SETTLE_THRESHOLD) if band is None else np.asarray(band, float)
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
        "max_abs_error_after_5s_rad": _window_max(
            t, abs_e, LATE_START if duration > LATE_START else None
        ),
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
        expect: the scenario's bounds.
        status: the run's status.
        tracking: its :class:`armrl.results.summary.Tracking`.

    Returns ``{"holds": bool, "checks": {key: Check}}``, or None without bounds.
    """
    if not expect:
        return None
    checks = {}
    for key, bound in expect.items():
        if key == "status":
            value, ok = status, status == bound
        else:
            value = getattr(tracking, key)
            ok = value is not None and bool(np.all(np.asarray(value) <= np.asarray(bound)))
        checks[key] = Check(bound=bound, value=value, holds=ok)
    return {"holds": all(c.holds for c in checks.values()), "checks": checks}
