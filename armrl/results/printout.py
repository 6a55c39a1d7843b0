"""What ``armrl run`` prints about a run, and what ``armrl --version`` prints.

Every figure is printed to three significant digits (never rounded to zero), each joint's by its
name and in its unit.
"""

from __future__ import annotations

import importlib.metadata

import numpy as np

from armrl.results.summary import Summary
from armrl.results.task_space import late_window


def _g(value: float) -> str:
    return f"{value:.3g}"


def _joint_unit(s: Summary, j: int) -> str:
    units = (s.joint_units or {}).get("position")
    return units[j] if units else "rad"


def _joint_name(s: Summary, j: int) -> str:
    return s.joint_names[j] if s.joint_names else f"joint {j + 1}"


def _position_units(s: Summary) -> list[str]:
    return list(dict.fromkeys((s.joint_units or {}).get("position") or ["rad"]))


def worst_joint(s: Summary) -> str | None:
    """The joint whose max ``|e|`` over a window is furthest out of its settle band, in its unit.

    The late window where the run has one, else the last half of the run.
    """
    tr = s.tracking
    late = f"after {tr.late_start_s:g} s" if tr.late_start_s is not None else None
    for values, window in (
        (tr.max_abs_error_late_rad, late),
        (tr.max_abs_error_last_half_rad, "over the last half"),
    ):
        if values:  # the joint furthest out of its settle band (rad and m do not compare)
            band = np.asarray(tr.settle_band or [1.0] * len(values), float)
            j = int(np.argmax(np.asarray(values) / band))
            name, unit = _joint_name(s, j), _joint_unit(s, j)
            return f"max |e| {window}: {_g(values[j])} {unit} at {name} (the worst joint)"
    return None


def plant_line(s: Summary) -> str | None:
    """The plant-based check in one line (None for a run that did not learn)."""
    pc = s.plant_check
    if pc is None:
        return None
    exact = pc.exact_weights_max_abs_bellman_error_at_check_states
    ref = f"; W*: {_g(exact)}" if exact is not None else ""
    relative = _g(pc.max_relative_bellman_error_at_check_states)
    line = (
        f"  on the plant: max |delta| = {_g(pc.max_abs_bellman_error_at_check_states)} at the "
        f"check states ({relative} of the running cost{ref})"
    )
    if pc.cost_to_go_measured:
        line += (
            f"; cost-to-go over 1 s, median of {len(pc.cost_to_go_measured)} times: measured "
            f"{_g(float(np.median(pc.cost_to_go_measured)))}, V-hat "
            f"{_g(float(np.median(pc.cost_to_go_predicted)))}"
        )
    return line


def _peak(s: Summary, what: str, peak, limit, units) -> str | None:
    """``peak {what}`` at the joint nearest its limit (or past it), or the largest.

    The largest where no joint states a limit; None where there is no peak.
    """
    if not peak:
        return None
    peak = np.asarray(peak, float)
    limit = np.array([np.inf if v is None else v for v in limit or [None] * peak.size], float)
    units = units or [""] * peak.size
    if not np.any(np.isfinite(limit)):
        j = int(np.argmax(peak))
        return f"peak {what} {_g(peak[j])} {units[j]} at {_joint_name(s, j)} (no limit stated)"
    j = int(np.argmax(np.where(np.isfinite(limit), peak / limit, -np.inf)))
    return (
        f"peak {what} {_g(peak[j])} {units[j]} at {_joint_name(s, j)}, "
        f"{_g(peak[j] / limit[j])} of its limit {_g(limit[j])} {units[j]}"
    )


def task_space_line(s: Summary) -> str | None:
    """The frame's position and orientation error after the start-up, on one line.

    Over the late window where the run has it, else over the last half; the reference's own
    inverse kinematics residual where it states one. None for a run without a window.
    """
    ts = s.task_space
    window, when = late_window(ts) if ts is not None else (None, "")
    if window is None:
        return None
    line = (
        f"  {ts.frame}: max {_g(window.max_position_error_mm)} mm, rms "
        f"{_g(window.rms_position_error_mm)} mm, max {_g(window.max_orientation_error_deg)} deg "
        f"{when}"
    )
    residual = ts.reference_residual or {}
    if residual.get("position_mm") is not None:
        line += f"; the reference's IK residual {_g(residual['position_mm'])} mm"
        if residual.get("orientation_deg") is not None:
            line += f", {_g(residual['orientation_deg'])} deg"
    return line


def limits_line(s: Summary) -> str | None:
    """The peak torque and velocity against the joints' limits, on one line."""
    velocity = s.velocity or {}
    effort_units = (s.joint_units or {}).get("effort")
    parts = [
        _peak(s, "torque", s.peak_torque_Nm, s.effort_Nm, effort_units),
        _peak(s, "velocity", velocity.get("peak"), velocity.get("limit"), velocity.get("units")),
    ]
    parts = [p for p in parts if p]
    return "  " + "; ".join(parts) if parts else None


def run_lines(s: Summary) -> list[str]:  # noqa: C901
    """The lines ``armrl run`` prints for a finished run (the wall time and folder follow)."""
    lines = [f"{s.scenario} seed {s.seed} ({s.mode} mode): {s.status}: {s.message}"]
    lines += [f"  degraded: {reason}" for reason in s.status_reasons or ()]
    lines += [f"  note: {note}" for note in s.robot_notes or ()]
    learned, tr = s.learning, s.tracking
    if learned is not None:
        if learned.max_weight_error is not None:
            lines.append(
                f"  max |W - W*| = {_g(learned.max_weight_error)} to the model's HJB solution, "
                f"branch {learned.branch}"
            )
        plant = plant_line(s)
        if plant:
            lines.append(plant)
    parts = []
    if tr.settle_time_s is not None:
        parts.append(f"settle {_g(tr.settle_time_s)} s")
    units = _position_units(s)
    if tr.rms_error_rad is not None and len(units) == 1:  # one RMS over m and rad means nothing
        parts.append(f"RMS error {_g(tr.rms_error_rad)} {units[0]} after settling")
    late = worst_joint(s)
    if late:
        parts.append(late)
    if s.cost_u is not None:
        parts.append(f"cost J = {s.cost_u:.4g}")
    if parts:
        lines.append("  " + ", ".join(parts))
    task = task_space_line(s)
    if task:
        lines.append(task)
    limits = limits_line(s)
    if limits:
        lines.append(limits)
    return lines


def versions(engines: bool = False) -> dict[str, str]:
    """Versions of armrl and of the libraries that decide a run's numbers.

    Args:
        engines: also MuJoCo's (``"not installed"`` where it is not).
    """
    import numba
    import pinocchio

    out = {
        "armrl": importlib.metadata.version("armrl"),
        "pinocchio": pinocchio.__version__,
        "numpy": np.__version__,
        "numba": numba.__version__,
    }
    if engines:
        try:
            out["mujoco"] = importlib.metadata.version("mujoco")
        except importlib.metadata.PackageNotFoundError:
            out["mujoco"] = "not installed"
    return out


def version_text() -> str:
    """``armrl 0.x (Pinocchio …, NumPy …, Numba …, MuJoCo …)``."""
    v = versions(engines=True)
    return (
        f"armrl {v['armrl']} (Pinocchio {v['pinocchio']}, NumPy {v['numpy']}, "
        f"Numba {v['numba']}, MuJoCo {v['mujoco']})"
    )
