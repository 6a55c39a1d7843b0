"""Baselines on the same scenario: does the learning help?

Four controllers run on the same plant, seed, initial state, reference and disturbance:

- ``adp_rise``: the paper's controller (RISE plus the learned actor), as in ``armrl run``;
- ``rise_only``: the same with the actor's input switched off (RISE and the probe);
- ``pd``: ``τ = (Ks + I) s``, RISE's proportional term alone;
- ``computed_torque``: ``τ = M̂ (q̈_ref + λ1 ė) + Ĉ (q̇_ref + λ1 e) + Ĝ + (Ks + I) s``, the
  controller's nominal model (no friction, no disturbance) with the same feedback.

All four are scored by one loop with the same cost, ``J = ∫ ½ (xᵀ Q x + u_effᵀ R u_eff) dt``,
where ``u_eff = f + d - τ`` is the input the nominal error system (9) actually receives (for the
paper's controller with a perfect RISE estimate, ``u_eff = u``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from armrl.build import build_controller, initial_state, make_disturbance, make_reference
from armrl.results import SETTLE_THRESHOLD, tracking_metrics
from armrl.scenario import Scenario, controller_robot
from armrl.simulate import Plant

CONTROLLERS = ("adp_rise", "rise_only", "pd", "computed_torque")


@dataclass
class BaselineRun:
    """One controller's run: the figures of ``compare.json`` and its error norm ``(T,)``."""

    row: dict
    t: np.ndarray
    error_norm: np.ndarray


def _feedback(
    scenario: Scenario, kind: str
) -> Callable[[float, np.ndarray, np.ndarray], np.ndarray]:
    ref = make_reference(scenario.reference)
    lam = scenario.controller.lambda1
    k1 = scenario.controller.ks + 1.0
    if kind == "pd":

        def pd(t, q, dq):
            q_ref, dq_ref, _ = ref(t)
            return k1 * (dq_ref - dq + lam @ (q_ref - q))

        return pd
    model = controller_robot(scenario)

    def computed_torque(t, q, dq):
        q_ref, dq_ref, ddq_ref = ref(t)
        e, de = q_ref - q, dq_ref - dq
        f_hat = (
            model.mass_matrix(q) @ (ddq_ref + lam @ de)
            + model.coriolis_matrix(q, dq) @ (dq_ref + lam @ e)
            + model.gravity(q)
        )
        return f_hat + k1 * (de + lam @ e)

    return computed_torque


def run_controller(scenario: Scenario, kind: str, log_every: int = 10) -> BaselineRun:
    """Simulate ``scenario`` under controller ``kind`` (one of :data:`CONTROLLERS`)."""
    if kind in ("adp_rise", "rise_only"):
        controller = build_controller(scenario, actor=(kind == "adp_rise"))
        step = controller.step
    else:
        step = _feedback(scenario, kind)
    sim = scenario.simulation
    plant = Plant(
        scenario,
        make_disturbance(scenario.disturbance, scenario.n, scenario.duration, scenario.seed),
    )
    ref = make_reference(scenario.reference)
    lam, Q, R = scenario.controller.lambda1, scenario.Q, scenario.R  # noqa: N806
    substeps = round(1.0 / (sim.controller_rate * sim.dt))
    period = substeps * sim.dt
    steps = int(np.floor(scenario.duration / period + 1e-9))
    q, dq = initial_state(scenario)
    emax = np.zeros(steps)
    esq = np.zeros(steps)
    cost, peak, status = 0.0, 0.0, "ok"
    t_log, e_log = [], []
    done = steps
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(steps):
            t = k * period
            tau = step(t, q, dq)
            q_ref, dq_ref, ddq_ref = ref(t)
            e = q_ref - q
            x = np.concatenate([e, dq_ref - dq + lam @ e])
            u_eff = plant.f_plus_d(t, q, dq, q_ref, dq_ref, ddq_ref, lam) - tau
            cost += 0.5 * period * float(x @ Q @ x + u_eff @ R @ u_eff)
            peak = max(peak, float(np.abs(tau).max()))
            emax[k], esq[k] = np.abs(e).max(), (e * e).mean()
            if k % log_every == 0:
                t_log.append(t)
                e_log.append(float(np.linalg.norm(e)))
            q, dq = plant.advance(t, q, dq, tau, period)
            if not dq @ dq <= sim.max_speed**2 or not math.isfinite(cost):
                status, done = "diverged", k + 1
                break
    errors = SimpleNamespace(t_fast=np.arange(done) * period, emax=emax[:done], esq=esq[:done])
    tracking = tracking_metrics(errors, None)
    row = {
        "controller": kind,
        "status": status,
        "cost": cost,
        "rms_error_rad": float(np.sqrt(errors.esq.mean())) if done else None,
        "settle_time_s": tracking["settle_time_s"],
        "max_abs_error_after_settle_rad": tracking["max_abs_error_after_settle_rad"],
        "max_abs_error_last_half_rad": float(errors.emax[done // 2 :].max()) if done else None,
        "peak_torque_Nm": peak,
    }
    return BaselineRun(row, np.array(t_log), np.array(e_log))


def compare(scenario: Scenario, kinds=CONTROLLERS) -> list[BaselineRun]:
    """Run every controller of ``kinds`` on ``scenario``."""
    return [run_controller(scenario, kind) for kind in kinds]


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
