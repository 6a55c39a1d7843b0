"""What a run says in words: its summary's message, what ``armrl run`` prints, the versions.

The message (:func:`outcome_message`) says what tracking and the learning reached; the printout
(:func:`run_lines`) gives every figure to three significant digits (never rounded to zero), each
joint's by its name and in its unit.
"""

from __future__ import annotations

import importlib.metadata

import numpy as np

from armrl.results.summary import Learning, Summary, Tracking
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


def _learning_lines(s: Summary) -> list[str]:
    """The learned weights' distance to the model's HJB solution, and the check on the plant."""
    learned, lines = s.learning, []
    if learned is None:
        return lines
    if learned.max_weight_error is not None:
        lines.append(
            f"  max |W - W*| = {_g(learned.max_weight_error)} to the model's HJB solution, "
            f"branch {learned.branch}"
        )
    plant = plant_line(s)
    return [*lines, plant] if plant else lines


def tracking_line(s: Summary) -> str | None:
    """Settle time, RMS error, the worst joint and the cost, on one line (None: none of them)."""
    tr, parts = s.tracking, []
    if tr.settle_time_s is not None:
        parts.append(f"settle {_g(tr.settle_time_s)} s")
    units = _position_units(s)
    if tr.rms_error_rad is not None and len(units) == 1:  # one RMS over m and rad means nothing
        parts.append(f"RMS error {_g(tr.rms_error_rad)} {units[0]} after settling")
    parts.append(worst_joint(s))
    if s.cost_u is not None:
        parts.append(f"cost J = {s.cost_u:.4g}")
    parts = [p for p in parts if p]
    return "  " + ", ".join(parts) if parts else None


def run_lines(s: Summary) -> list[str]:
    """The lines ``armrl run`` prints for a finished run (the wall time and folder follow)."""
    lines = [f"{s.scenario} seed {s.seed} ({s.mode} mode): {s.status}: {s.message}"]
    lines += [f"  degraded: {reason}" for reason in s.status_reasons or ()]
    lines += [f"  note: {note}" for note in s.robot_notes or ()]
    lines += _learning_lines(s)
    figures = (tracking_line(s), task_space_line(s), limits_line(s))
    return lines + [line for line in figures if line]


def outcome_message(status: str, message: str, learned: Learning | None, tracking: Tracking,
                    names: list[str]) -> str:  # fmt: skip
    """The message of a run that went its whole length: what tracking and the learning reached.

    Args:
        status: ``"ok"`` or ``"degraded"``.
        message: the loop's message (what degraded the run), said first for a degraded run.
        learned: the learning part of the summary, None for a controller that does not learn.
        tracking: the tracking figures.
        names: the joints' names.
    """
    track = track_text(tracking, names)
    outcome = _outcome(learned, track) if learned is not None else track
    return outcome if status == "ok" else f"{message}. {outcome}"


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


def track_text(tracking: Tracking, names: list[str]) -> str:
    """What tracking reached, each joint's error in its own unit (rad, or m for a lift)."""
    units = tracking.units or ["rad"] * len(names)
    band = tracking.settle_band
    if tracking.settle_time_s is None:
        bands = ", ".join(dict.fromkeys(f"{b:g} {u}" for b, u in zip(band, units, strict=True)))
        return f"tracking never settled inside the settle band ({bands} per joint)"
    late = tracking.max_abs_error_last_half_rad
    tail = ""
    if late is not None:  # the joint furthest out of its band
        j = int(np.argmax(np.asarray(late) / np.asarray(band)))
        tail = f", max |e| over the last half {late[j]:.3g} {units[j]} (joint '{names[j]}')"
    return f"tracking settled at {tracking.settle_time_s:.3g} s{tail}"


#: Largest max ``|W − W*|``, relative to ``max(1, max |W*|)``, said to be "at" ``W*``.
AT_EXACT = 1e-6


def reached(learned: Learning) -> str:
    """What weights on the stabilizing branch reached, no more: at ``W*``, or how near.

    The branch says ``|δ|`` is within 1 % of the running cost at the check states of the
    controller's model; only a weight error within :data:`AT_EXACT` is "on the solution".
    """
    error, exact = learned.max_weight_error, learned.exact_weights
    bellman = learned.max_abs_bellman_error_at_check_states
    if learned.approximation:
        return (
            "weights on the model's stabilizing branch, as near its HJB solution as the basis "
            f"allows (max |delta| = {bellman:.3g} at the check states)"
        )
    if error is None:
        return (
            "weights on the model's stabilizing branch, solving its HJB to within 1 % of the "
            f"running cost at the check states (max |delta| = {bellman:.3g})"
        )
    if error <= AT_EXACT * max(1.0, max(abs(w) for w in exact)):
        return f"weights on the model's stabilizing HJB solution; max |W - W*| = {error:.2e}"
    return (
        "weights on the model's stabilizing branch but not at its solution W* yet: "
        f"max |W - W*| = {error:.3g} (max |delta| = {bellman:.3g} at the check states)"
    )


def _outcome(learned: Learning, track: str) -> str:
    """What the learning reached (its branch, the weights' distance), then ``track``."""
    branch, weight_error = learned.branch, learned.max_weight_error
    other_error = learned.max_weight_error_to_mirrored_solution
    bellman = learned.max_abs_bellman_error_at_check_states
    if learned.approximation:  # said with every outcome: the figures are an approximation's
        best = learned.least_squares_bellman_error_at_check_states
        track = (
            f"{track}; an approximation: the basis cannot hold the value function (the best "
            f"weights in it leave max |delta| = {best:.3g} at the check states, the learned "
            f"ones {bellman:.3g})"
        )
    if branch == "stabilizing":
        return f"{reached(learned)}; {track}"
    if branch == "anti-stabilizing":
        tail = (
            f"; max |W - W'| = {other_error:.2e} to the mirrored solution W' (s-weights negated), "
            f"max |W - W*| = {weight_error:.2e}"
            if weight_error is not None
            else ""
        )
        return (
            "weights solve the HJB on its anti-stabilizing branch: the learned policy would "
            f"destabilise the nominal system, yet {track}, because RISE cancels the actor's input"
            + tail
        )
    distances = (
        f"max |W - W*| = {weight_error:.3g}, max |W - W'| = {other_error:.3g} to the mirrored "
        "solution; "
        if weight_error is not None
        else ""
    )
    injecting = learned.policy_injects_energy_fraction
    energy = (
        f"the actor's policy injects energy into the sliding dynamics at {100 * injecting:.0f}% "
        "of them; "
        if injecting is not None
        else ""
    )
    delta = "not finite" if bellman is None else f"{bellman:.3g}"
    return (
        f"weights do not solve the HJB at the check states (max |delta| = {delta}); "
        f"{distances}{energy}{track}"
    )
