"""The task-space figure of a run: the frame's paths in three projections, its error over time.

Drawn from ``result.frame_pos`` and ``frame_pos_ref`` ``(T, 3)`` [m] and the summary's
``task_space`` block; :mod:`armrl.results.plots` lists it as ``task_space``.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from armrl.results.result import Result
from armrl.results.task_space import late_window, position_error_mm

#: The projections drawn: ``(horizontal, vertical)`` axes of the base frame.
PROJECTIONS = ((0, 1), (0, 2), (1, 2))
_AXES = "xyz"


def has_task_space(result: Result) -> bool:
    """True where the run has a task-space block and a frame position at some sample."""
    return result.summary.task_space is not None and bool(np.isfinite(result.frame_pos).any())


def _log_limits(err: np.ndarray) -> tuple[float, float]:
    """A log range [mm] that holds ``err`` ``(T,)`` from its smallest 0.1 %."""
    finite = err[np.isfinite(err) & (err > 0)]
    if not finite.size:
        return 1e-9, 1.0
    return max(float(np.quantile(finite, 0.001)), 1e-12) / 2, float(finite.max()) * 2


def task_space(result: Result) -> Figure:
    """The frame's traced path against the reference's (xy, xz, yz) and its error [mm] in time."""
    s = result.summary
    ts = s.task_space
    t, p, p_ref = result.t, result.frame_pos, result.frame_pos_ref
    fig = plt.figure(figsize=(13, 8), layout="constrained")
    grid = fig.add_gridspec(2, 3, height_ratios=[1.4, 1])
    for k, (i, j) in enumerate(PROJECTIONS):
        ax = fig.add_subplot(grid[0, k])
        ax.plot(p[:, i], p[:, j], color="C3", lw=1.6, label="plant")
        ax.plot(p_ref[:, i], p_ref[:, j], "--", color="k", lw=1, label="reference")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"{_AXES[i]} [m]")
        ax.set_ylabel(f"{_AXES[j]} [m]")
        ax.set_title(f"{_AXES[i]}{_AXES[j]}", fontsize=9)
        if k == 0:
            ax.legend(loc="upper right", fontsize=7)
    ax = fig.add_subplot(grid[1, :])
    err = position_error_mm(p, p_ref)
    ax.semilogy(t, np.maximum(err, np.finfo(float).tiny), color="C3", lw=0.8)
    late = f"after {ts.late.start_s:g} s" if ts.late is not None else ""
    windows = ((ts.last_half, "--", "last half"), (ts.late, ":", late))
    for window, style, label in windows:
        if window is not None and t.size:
            ax.hlines(window.max_position_error_mm, window.start_s, t[-1], colors="k",
                      linestyles=style, lw=1.3, label=f"max {label}")  # fmt: skip
    ax.set_ylim(*_log_limits(err))
    ax.set_xlabel("time [s]")
    ax.set_ylabel("position error [mm]")
    ax.legend(loc="upper right", fontsize=7)
    window, when = late_window(ts)
    note = (
        f"max {window.max_position_error_mm:.3g} mm, rms {window.rms_position_error_mm:.3g} mm, "
        f"max {window.max_orientation_error_deg:.3g} deg {when}"
        if window is not None
        else "no window after the start-up"
    )
    ax.set_title(f"distance of the plant's {ts.frame} from the reference's ({note})", fontsize=9)
    fig.suptitle(f"{s.scenario}: {ts.frame} in the base frame (reference dashed)")
    return fig
