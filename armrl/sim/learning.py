"""The learning's figures of a finished run: the learned weights against the model and the plant.

:func:`learning_summary` judges the final weights on the controller's own model
(``ṡ = −M̂⁻¹ Ĉ s + M̂⁻¹ u``), at check states drawn near the reference (not used in learning):
the branch, the Bellman errors, the exact weights where they are known. They say whether the
learning solved the model's HJB, whatever the plant is. :func:`plant_check` brings the plant in,
two ways:

- at the check states, the Bellman error of the learned weights on the plant's error system
  (``ṡ = −M⁻¹ C s + M⁻¹ û`` with the plant's ``M``, ``C``: what the error system is where RISE
  cancels ``f + d``), with the actor's policy ``û``; with ``W*`` too where it is known;
- along the run, with the plant's measured trajectory and the input its error system received
  (``u_eff = f + d − τ``, RISE's residual included): the Bellman error over each log interval,
  ``(V̂(t+Δt) − V̂(t)) / Δt + r̄``, and the cost-to-go measured over 1 s from sampled times
  (``∫ r dt + V̂`` at the end) against ``V̂`` at those times.

Both use the final critic weights, the plant's checks at the log rate over the last half of the run.
"""

from __future__ import annotations

import numpy as np

from armrl.control.actor_critic import assess_branch
from armrl.control.adp_rise import AdpRiseController
from armrl.control.basis.base import make_point
from armrl.control.ground_truth import ground_truth_P, weights_in_basis
from armrl.core.seeds import Stream, rng
from armrl.results.summary import Learning, PlantCheck, WeightStart
from armrl.scenario import scenario_robot
from armrl.sim.build import point_terms, sample_points

HORIZON = 1.0  # [s] of the measured cost-to-go
SAMPLED_TIMES = 10  # times the cost-to-go is measured from


def _floats(a) -> list | None:
    return None if a is None else [float(v) for v in np.asarray(a)]


def check_points(scenario, controller: AdpRiseController) -> list:
    """The states the learned weights are checked at (not used in learning)."""
    return sample_points(
        scenario,
        controller.robot,
        controller.reference,
        scenario.learning.check_points,
        rng(scenario.seed, Stream.CHECK),
    )


def exact_weights(scenario, controller: AdpRiseController, points: list) -> np.ndarray | None:
    """The exact weights: the scenario's, or, for the ground-truth cost, ``V*`` in the basis.

    Where ``(Q, R)`` is the cost of :func:`armrl.control.ground_truth.exact_cost` (``V* = eᵀPe +
    ½ sᵀM̂s`` optimal), any basis whose span holds ``V*`` gets its weights of ``V*``
    (:func:`armrl.control.ground_truth.weights_in_basis`), e.g. the inertia basis written as terms.
    """
    if scenario.learning.exact_weights is not None:
        return scenario.learning.exact_weights
    P = ground_truth_P(scenario.Q, scenario.R, scenario.controller.lambda1)
    return None if P is None else weights_in_basis(controller.basis, points, P)


def _model_figures(scenario, terms, Wc, Wa, exact) -> dict:
    """The Bellman and weight figures of finite ``(Wc, Wa)`` on the model at the check states.

    None each where a Bellman term overflows (huge gains): reported as not finite.
    """
    _, delta = terms.errors(Wc, Wa)
    if not (np.all(np.isfinite(delta)) and np.all(np.isfinite(terms.phi))):
        return {}
    # the smallest Bellman error any weights of this basis reach at the check states
    fitted = terms.best_fit(0.5 * (Wc + Wa) if exact is None else exact)
    _, delta_best = terms.errors(fitted, fitted)
    running = terms.running(fitted)
    # d/dt ½ sᵀMs = sᵀû on the nominal system: > 0 where the actor's policy injects energy
    u = terms.policy(Wa, np.linalg.inv(scenario.R))
    out = {
        "max_abs_bellman_error_at_check_states": float(np.max(np.abs(delta))),
        "least_squares_bellman_error_at_check_states": float(np.max(np.abs(delta_best))),
        "approximation": bool(np.max(np.abs(delta_best) / np.maximum(running, 1e-12)) > 1e-6),
        "policy_injects_energy_fraction": float(
            np.mean(np.einsum("ki,ki->k", terms.x[:, scenario.n :], u) > 0.0)
        ),
    }
    if exact is not None:
        _, delta_exact = terms.errors(exact, exact)
        s_dependent = np.abs(terms.D).sum(axis=(0, 2)) > 0  # weights that enter the policy
        mirrored = np.where(s_dependent, -exact, exact)
        out["exact_weights_relative_bellman_error_at_check_states"] = float(
            np.max(np.abs(delta_exact) / np.maximum(terms.running(exact), 1e-12))
        )
        out["max_weight_error"] = float(max(np.abs(Wc - exact).max(), np.abs(Wa - exact).max()))
        out["max_weight_error_to_mirrored_solution"] = float(
            max(np.abs(Wc - mirrored).max(), np.abs(Wa - mirrored).max())
        )
    return out


def _weight_start(setup) -> WeightStart | None:
    """How the weights started (drawn, then adjusted by the warm start), or None."""
    if setup is None:
        return None
    return WeightStart(
        critic_drawn=_floats(setup.initial_critic_weights),
        actor_drawn=_floats(setup.initial_actor_weights),
        critic_start=_floats(setup.start_critic_weights),
        actor_start=_floats(setup.start_actor_weights),
        adjustment=setup.warm_start,
    )


def learning_summary(scenario, controller: AdpRiseController, points: list) -> Learning:
    """The learning part of the summary, from a learning controller's final weights.

    Args:
        scenario: the scenario run.
        controller: its learning controller.
        points: the check states (:func:`check_points`).
    """
    learner = controller.learner
    Wc, Wa = learner.Wc, learner.Wa
    exact = exact_weights(scenario, controller, points)
    terms = point_terms(scenario, controller.robot, controller.basis, points)
    finite = bool(np.all(np.isfinite(Wc)) and np.all(np.isfinite(Wa)))
    figures = _model_figures(scenario, terms, Wc, Wa, exact) if finite else {}
    setup = controller.setup
    return Learning(
        critic_weights=_floats(Wc),
        actor_weights=_floats(Wa),
        exact_weights=_floats(exact),
        max_weight_error=figures.get("max_weight_error"),
        max_weight_error_to_mirrored_solution=figures.get("max_weight_error_to_mirrored_solution"),
        exact_weights_relative_bellman_error_at_check_states=figures.get(
            "exact_weights_relative_bellman_error_at_check_states"
        ),
        branch=assess_branch(terms, Wc, Wa) if finite else "unknown",
        max_abs_bellman_error_at_check_states=figures.get("max_abs_bellman_error_at_check_states"),
        least_squares_bellman_error_at_check_states=figures.get(
            "least_squares_bellman_error_at_check_states"
        ),
        approximation=figures.get("approximation"),
        policy_injects_energy_fraction=figures.get("policy_injects_energy_fraction"),
        basis=list(controller.basis.names),
        initial_weights=_weight_start(setup),
        extrapolation_points=None if setup is None else setup.extrapolation_points,
        actor_deployed_at_s=controller.deployed_at,
        covariance_resets=learner.resets,
    )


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
