"""Checks of the learned value function against the plant, not the controller's model.

The Bellman errors of :mod:`armrl.control.bellman` (and the summary's weight error) use the
controller's own model (``ṡ = −M̂⁻¹ Ĉ s + M̂⁻¹ u``): they say whether the learning solved the
model's HJB, whatever the plant is. The checks here bring the plant in, two ways:

- at the check states, the Bellman error of the learned weights on the plant's error system
  (``ṡ = −M⁻¹ C s + M⁻¹ û`` with the plant's ``M``, ``C``: what the error system is where RISE
  cancels ``f + d``), with the actor's policy ``û``; with ``W*`` too where it is known;
- along the run, with the plant's measured trajectory and the input its error system received
  (``u_eff = f + d − τ``, RISE's residual included): the Bellman error over each log interval,
  ``(V̂(t+Δt) − V̂(t)) / Δt + r̄``, and the cost-to-go measured over 1 s from sampled times
  (``∫ r dt + V̂`` at the end) against ``V̂`` at those times.

Both use the final critic weights, at the log rate, over the last half of the run.
"""

from __future__ import annotations

import numpy as np

from armrl.control.basis.base import make_point
from armrl.results.summary import PlantCheck
from armrl.scenario import scenario_robot

HORIZON = 1.0  # [s] of the measured cost-to-go
SAMPLED_TIMES = 10  # times the cost-to-go is measured from


def _on_plant(scenario, controller, points, Wc, Wa) -> tuple[float, float]:
    """Max ``|δ|`` and max ``|δ| / r`` of ``(Wc, Wa)`` on the plant's error system at ``points``."""
    plant = scenario_robot(scenario)
    basis, lam = controller.basis, scenario.controller.lambda1
    Q, R = scenario.Q, scenario.R
    R_inv = np.linalg.inv(R)
    worst = worst_rel = 0.0
    for p in points:
        u = -R_inv @ (basis.grad_s(p) @ np.linalg.inv(p.M)).T @ Wa  # the actor's policy
        M, C = plant.mass_matrix(p.q), plant.coriolis_matrix(p.q, p.dq)
        ds = np.linalg.solve(M, -C @ p.s + u)
        x = np.concatenate([p.e, p.s])
        r = 0.5 * (x @ Q @ x + u @ R @ u)
        delta = abs(float(Wc @ basis.rate(p, p.s - lam @ p.e, ds) + r))
        worst, worst_rel = max(worst, delta), max(worst_rel, delta / max(r, 1e-300))
    return float(worst), float(worst_rel)


def _along_run(scenario, controller, arrays: dict, Wc) -> dict | None:
    """The run's Bellman error and cost-to-go over its last half, from the logged samples."""
    t = arrays["t"]
    keep = t >= 0.5 * scenario.duration - 1e-12
    if keep.sum() < 3:
        return None
    t, e, s, q, dq, q_ref = (arrays[k][keep] for k in ("t", "e", "s", "q", "dq", "q_ref"))
    lam = scenario.controller.lambda1
    dq_ref = s + dq - e @ lam.T  # s = q̇_ref − q̇ + λ1 e
    u = arrays["f_plus_d"][keep] - arrays["tau"][keep]  # what the plant's error system got
    x = np.concatenate([e, s], axis=1)
    Q, R = scenario.Q, scenario.R
    state_cost = 0.5 * np.einsum("ki,ij,kj->k", x, Q, x)
    r = state_cost + 0.5 * np.einsum("ki,ij,kj->k", u, R, u)
    zero = np.zeros(scenario.n)
    values = np.array(
        [
            controller.basis.values(
                make_point(
                    controller.robot, np.concatenate([e[k], s[k], q_ref[k], dq_ref[k]]), zero, lam
                )  # fmt: skip
            )
            for k in range(t.size)
        ]
    )
    V = values @ Wc
    if not (np.all(np.isfinite(V)) and np.all(np.isfinite(r))):
        return None
    delta = np.diff(V) / np.diff(t) + 0.5 * (r[1:] + r[:-1])
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * np.diff(t))])  # ∫ r dt
    starts = t[t <= t[-1] - HORIZON + 1e-12]
    times, predicted, measured = [], [], []
    if starts.size:
        for t0 in np.linspace(starts[0], starts[-1], min(SAMPLED_TIMES, starts.size)):
            i = int(np.searchsorted(t, t0 - 1e-12))
            j = int(np.searchsorted(t, t[i] + HORIZON - 1e-12))
            times.append(float(t[i]))
            predicted.append(float(V[i]))
            measured.append(float(cum[j] - cum[i] + V[j]))
    return {
        "max_abs_bellman_error_along_run": float(np.max(np.abs(delta))),
        "mean_running_cost_along_run": float(r.mean()),
        "mean_state_cost_along_run": float(state_cost.mean()),
        "cost_to_go_times_s": times,
        "cost_to_go_predicted": predicted,
        "cost_to_go_measured": measured,
    }


def plant_check(scenario, controller, arrays: dict, points: list, exact) -> PlantCheck | None:
    """The plant-based checks of a learning controller's final weights (None if not finite).

    Args:
        scenario: the scenario run.
        controller: its :class:`~armrl.control.adp_rise.AdpRiseController`.
        arrays: the run's logged series (:data:`armrl.results.result.SERIES`), ``(T, ·)`` each.
        points: the check states of the model's check (:class:`~armrl.control.basis.base.Point`).
        exact: the exact weights of the model's HJB ``(N,)``, or None.
    """
    Wc, Wa = controller.learner.Wc, controller.learner.Wa
    if not (np.all(np.isfinite(Wc)) and np.all(np.isfinite(Wa))):
        return None
    learned, learned_rel = _on_plant(scenario, controller, points, Wc, Wa)
    exact = None if exact is None else np.asarray(exact, float)
    exact_err = None if exact is None else _on_plant(scenario, controller, points, exact, exact)
    run = _along_run(scenario, controller, arrays, Wc) or {}
    return PlantCheck(
        max_abs_bellman_error_at_check_states=learned,
        max_relative_bellman_error_at_check_states=learned_rel,
        exact_weights_max_abs_bellman_error_at_check_states=None
        if exact_err is None
        else exact_err[0],
        **run,
    )
