"""Baselines on the same scenario: does the learning help?

Four controllers run through the same :func:`armrl.simulate` loop, on the same plant, seed,
initial state, disturbance and faults, and follow the same reference: the scenario's, held inside
the joint limits where ``controller.joint_limits`` asks
(:func:`armrl.sim.build.scenario_reference`), against which each is scored:

- ``adp_rise``: the paper's controller (RISE plus the learned actor), as in ``armrl run``;
- ``rise_only``: the same with the actor's input switched off (RISE and the probe);
- ``pd``: ``τ = (Ks + I) s``, RISE's proportional term alone
  (:class:`armrl.control.baselines.PD`);
- ``computed_torque``: ``τ = M̂ (q̈_ref + λ1 ė) + Ĉ (q̇_ref + λ1 e) + Ĝ + (Ks + I) s``, the
  controller's nominal model (no friction, no disturbance) with the same feedback
  (:class:`armrl.control.baselines.ComputedTorque`).

All four are scored with one cost, ``cost_u_eff = ∫ ½ (xᵀ Q x + u_effᵀ R u_eff) dt``, where
``u_eff = f + d - τ`` is the input the nominal error system (9) actually receives (for the
paper's controller with a perfect RISE estimate, ``u_eff = u``; ``summary.json``'s ``cost_u``
scores the commanded ``u`` instead).

Each controller's run is kept as a run of ``armrl run`` is: its ``summary.json`` and
``result.npz`` in a folder of its own (:func:`compare` with ``out``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armrl.control.baselines import PD, ComputedTorque
from armrl.results.result import save_result
from armrl.scenario import Scenario, controller_robot
from armrl.sim.build import build_controller, scenario_reference
from armrl.sim.simulate import simulate

CONTROLLERS = ("adp_rise", "rise_only", "pd", "computed_torque")


def make_controller(scenario: Scenario, kind: str):
    """The controller ``kind`` (one of :data:`CONTROLLERS`) for ``scenario``."""
    if kind in ("adp_rise", "rise_only"):
        return build_controller(scenario, actor=(kind == "adp_rise"))
    model = controller_robot(scenario)
    ctrl = scenario.controller
    baseline = {"pd": PD, "computed_torque": ComputedTorque}[kind]
    return baseline(model, scenario_reference(scenario, model), ctrl.lambda1, ctrl.ks, ctrl.design)


@dataclass
class BaselineRun:
    """One controller's run: the figures of ``compare.json`` and its error norm ``(T,)``."""

    row: dict
    t: np.ndarray
    error_norm: np.ndarray


def run_controller(scenario: Scenario, kind: str, out: Path | None = None) -> BaselineRun:
    """Simulate ``scenario`` under controller ``kind`` (one of :data:`CONTROLLERS`).

    Args:
        scenario: the resolved scenario.
        kind: the controller.
        out: where given, the run's ``summary.json`` and ``result.npz`` are written into it
            (:func:`armrl.results.result.save_result`), as ``armrl run`` writes them.
    """
    result = simulate(
        scenario, controller=make_controller(scenario, kind), progress=False, effective_cost=True
    )
    if out is not None:
        save_result(result, out)
    s, tr = result.summary, result.summary.tracking
    row = {
        "controller": kind,
        "status": s.status,
        "cost_u_eff": s.cost_u_eff,
        "rms_error_rad": tr.rms_error_rad,
        "settle_time_s": tr.settle_time_s,
        "max_abs_error_last_half_rad": tr.max_abs_error_last_half_rad,
        "max_abs_error_late_rad": tr.max_abs_error_late_rad,
        "late_start_s": tr.late_start_s,
        "peak_torque_Nm": s.peak_torque_Nm,
        # the task-space frame's position error [mm] over the last half (None: no frame)
        "frame": s.task_space.frame if s.task_space else None,
        "max_position_error_last_half_mm": _last_half_mm(s.task_space),
        "faults": s.to_dict()["faults"],
        "joint_names": s.joint_names,
        "joint_units": s.joint_units,  # {"position", "effort", ...}: (n,) each joint's unit
        "settle_band": tr.settle_band,
        "effort_Nm": s.effort_Nm,
    }
    return BaselineRun(row, result.t, np.linalg.norm(result.e, axis=1))


def _last_half_mm(task) -> float | None:
    """The task-space block's max position error over the last half [mm], or None."""
    window = getattr(task, "last_half", None)
    return None if window is None else window.max_position_error_mm


def compare(scenario: Scenario, kinds=CONTROLLERS, out: Path | None = None) -> list[BaselineRun]:
    """Run every controller of ``kinds`` on ``scenario``.

    With ``out``, each run's ``summary.json`` and ``result.npz`` are written into
    ``out/<controller>/`` as it finishes (one run's arrays are held at a time).
    """
    return [
        run_controller(scenario, kind, None if out is None else Path(out) / kind) for kind in kinds
    ]


def _worst_cell(row: dict, key: str, unit: str, scale_key: str) -> str:
    """The joint furthest out (``value / row[scale_key]``) with its unit and name, or ``–``."""
    value = row.get(key)
    if value is None:
        return "–"
    if not isinstance(value, list):
        return f"{value:.4g}"
    values = np.asarray(value, float)
    scale = np.asarray(row.get(scale_key) or np.ones(values.size), float)
    scale = np.where(np.isfinite(scale) & (scale > 0), scale, 1.0)
    j = int(np.argmax(values / scale))
    names = row.get("joint_names") or [f"joint {i + 1}" for i in range(values.size)]
    units = (row.get("joint_units") or {}).get(unit) or ["rad" if unit == "position" else "N m"]
    return f"{values[j]:.4g} {units[j % len(units)]} ({names[j]})"


def table(rows: list[dict]) -> str:
    """The rows as a plain-text table.

    Where a figure is per joint it shows the joint furthest out (the error against its settle
    band, the torque against its effort limit), with its unit (rad or m, N m or N) and name.
    """
    header = ("controller", "status", "cost J_eff", "max |e| last half", "frame |Δp| last half",
              "peak |τ|")  # fmt: skip
    cells = [
        (
            r["controller"],
            r["status"],
            format(r["cost_u_eff"], ".5g") if r["cost_u_eff"] is not None else "–",
            _worst_cell(r, "max_abs_error_last_half_rad", "position", "settle_band"),
            "–"
            if r.get("max_position_error_last_half_mm") is None
            else f"{r['max_position_error_last_half_mm']:.4g} mm",
            _worst_cell(r, "peak_torque_Nm", "effort", "effort_Nm"),
        )
        for r in rows
    ]
    widths = [max(len(c[i]) for c in [header, *cells]) for i in range(len(header))]
    lines = []
    for c in [header, *cells]:
        left = [f"{c[i]:{widths[i]}s}" for i in range(2)]
        right = [f"{c[i]:>{widths[i]}s}" for i in range(2, len(header))]
        lines.append(" ".join(left + right))
    return "\n".join(lines)


def error_figure(runs: list[BaselineRun], title: str):
    """Tracking-error norm of each controller over time, on a log scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4.5), layout="constrained")
    for i, run in enumerate(runs):
        ax.semilogy(run.t, run.error_norm + 1e-12, lw=1, color=f"C{i}", label=run.row["controller"])
    for band in sorted(set(runs[0].row.get("settle_band") or ())):  # the joints' own bands
        ax.axhline(band, color="grey", ls=":", lw=1)
    units = (runs[0].row.get("joint_units") or {}).get("position") or ["rad"]
    unit = " and ".join(dict.fromkeys(units))  # the norm's: rad, m, or both for a mixed arm
    title = f"{title}: tracking error by controller"
    ax.set(xlabel="time [s]", ylabel=f"|e| [{unit}]", title=title)
    ax.legend(fontsize=8)
    return fig
