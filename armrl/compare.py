"""Baselines on the same scenario: does the learning help?

Four controllers run through the same :func:`armrl.simulate` loop, on the same plant, seed,
initial state, reference, disturbance and faults:

- ``adp_rise``: the paper's controller (RISE plus the learned actor), as in ``armrl run``;
- ``rise_only``: the same with the actor's input switched off (RISE and the probe);
- ``pd``: ``τ = (Ks + I) s``, RISE's proportional term alone;
- ``computed_torque``: ``τ = M̂ (q̈_ref + λ1 ė) + Ĉ (q̇_ref + λ1 e) + Ĝ + (Ks + I) s``, the
  controller's nominal model (no friction, no disturbance) with the same feedback.

All four are scored with one cost, ``cost_u_eff = ∫ ½ (xᵀ Q x + u_effᵀ R u_eff) dt``, where
``u_eff = f + d - τ`` is the input the nominal error system (9) actually receives (for the
paper's controller with a perfect RISE estimate, ``u_eff = u``; ``summary.json``'s ``cost_u``
scores the commanded ``u`` instead).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armrl.build import build_controller
from armrl.reference import anchor_at_start, make_reference
from armrl.scenario import Scenario, controller_robot
from armrl.simulate import simulate
from armrl.tracking import SETTLE_THRESHOLD, worst

CONTROLLERS = ("adp_rise", "rise_only", "pd", "computed_torque")


class PD:
    """``τ = (Ks + I) s``: RISE's proportional term alone, on the measured state.

    With designed gains that are scheduled (``c M(q) / T``), the same schedule, from the
    controller's model.
    """

    def __init__(self, scenario: Scenario):
        self.reference = make_reference(scenario.reference)
        self.lambda1 = scenario.controller.lambda1
        self.model = controller_robot(scenario)
        design = scenario.controller.design
        self._schedule = design if design is not None and design.schedule is not None else None
        self._gain = scenario.controller.ks + 1.0

    def feedback(self, q: np.ndarray, s: np.ndarray) -> np.ndarray:
        """``(Ks + I) s`` ``(n,)`` [N m] at ``q``."""
        if self._schedule is None:
            return self._gain * s
        return self._schedule.k(self.model.mass_matrix(q)) @ s

    def sliding(self, t: float, q: np.ndarray, dq: np.ndarray):
        """``(q_ref, q̇_ref, q̈_ref, e, ė)`` at ``t`` [s]."""
        anchor_at_start(self.reference, t, q, dq)
        q_ref, dq_ref, ddq_ref = self.reference(t)
        return q_ref, dq_ref, ddq_ref, q_ref - q, dq_ref - dq

    def step(self, t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Torque ``(n,)`` [N m]."""
        *_, e, de = self.sliding(t, q, dq)
        return self.feedback(q, de + self.lambda1 @ e)


class ComputedTorque(PD):
    """The controller's nominal model fed forward, plus the feedback of :class:`PD`."""

    def step(self, t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Torque ``(n,)`` [N m]."""
        _, dq_ref, ddq_ref, e, de = self.sliding(t, q, dq)
        lam, model = self.lambda1, self.model
        f_hat = (
            model.mass_matrix(q) @ (ddq_ref + lam @ de)
            + model.coriolis_matrix(q, dq) @ (dq_ref + lam @ e)
            + model.gravity(q)
        )
        return f_hat + self.feedback(q, de + lam @ e)


def make_controller(scenario: Scenario, kind: str):
    """The controller ``kind`` (one of :data:`CONTROLLERS`) for ``scenario``."""
    if kind in ("adp_rise", "rise_only"):
        return build_controller(scenario, actor=(kind == "adp_rise"))
    return {"pd": PD, "computed_torque": ComputedTorque}[kind](scenario)


@dataclass
class BaselineRun:
    """One controller's run: the figures of ``compare.json`` and its error norm ``(T,)``."""

    row: dict
    t: np.ndarray
    error_norm: np.ndarray


def run_controller(scenario: Scenario, kind: str) -> BaselineRun:
    """Simulate ``scenario`` under controller ``kind`` (one of :data:`CONTROLLERS`)."""
    result = simulate(
        scenario, controller=make_controller(scenario, kind), progress=False, effective_cost=True
    )
    s, tr = result.summary, result.summary.tracking
    row = {
        "controller": kind,
        "status": s.status,
        "cost_u_eff": s.cost_u_eff,
        "rms_error_rad": tr.rms_error_rad,
        "settle_time_s": tr.settle_time_s,
        "max_abs_error_last_half_rad": tr.max_abs_error_last_half_rad,
        "max_abs_error_after_5s_rad": tr.max_abs_error_after_5s_rad,
        "peak_torque_Nm": s.peak_torque_Nm,
        "faults": s.to_dict()["faults"],
    }
    return BaselineRun(row, result.t, np.linalg.norm(result.e, axis=1))


def compare(scenario: Scenario, kinds=CONTROLLERS) -> list[BaselineRun]:
    """Run every controller of ``kinds`` on ``scenario``."""
    return [run_controller(scenario, kind) for kind in kinds]


def table(rows: list[dict]) -> str:
    """The rows as a plain-text table (worst joint where a figure is per joint)."""

    def fmt(value, spec):
        v = worst(value)
        return format(v, spec) if v is not None else "–"

    header = ("controller", "status", "cost J_eff", "max |e| last half", "peak |τ| [N m]")
    lines = [f"{header[0]:16s} {header[1]:9s} {header[2]:>12s} {header[3]:>18s} {header[4]:>15s}"]
    for r in rows:
        lines.append(
            f"{r['controller']:16s} {r['status']:9s} {fmt(r['cost_u_eff'], '12.5g')} "
            f"{fmt(r['max_abs_error_last_half_rad'], '18.4g')} "
            f"{fmt(r['peak_torque_Nm'], '15.4g')}"
        )
    return "\n".join(lines)


def error_figure(runs: list[BaselineRun], title: str):
    """Tracking-error norm of each controller over time, on a log scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4.5), layout="constrained")
    for i, run in enumerate(runs):
        ax.semilogy(run.t, run.error_norm + 1e-12, lw=1, color=f"C{i}", label=run.row["controller"])
    ax.axhline(SETTLE_THRESHOLD, color="grey", ls=":", lw=1)
    ax.set(xlabel="time [s]", ylabel="|e| [rad]", title=f"{title}: tracking error by controller")
    ax.legend(fontsize=8)
    return fig
