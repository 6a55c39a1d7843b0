"""Building a run's :class:`~armrl.summary.Summary` from its logs, in one place.

Every controller gets the same run, tracking and cost figures; the learning part (weights,
branch, Bellman error, warm start) is filled for armrl's :class:`AdpRiseController` only.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import time

import numpy as np

from armrl.build import check_terms
from armrl.controllers.actor_critic import assess_branch
from armrl.controllers.adp_rise import AdpRiseController
from armrl.results import RunLog
from armrl.summary import (
    Expectations,
    FaultReport,
    GainCondition,
    Learning,
    Summary,
    Tracking,
    WeightStart,
)
from armrl.tracking import check_expectations, tracking_metrics, worst
from armrl.writing import json_ready


def versions() -> dict:
    """Versions of armrl and of the libraries that decide a run's numbers."""
    import numba
    import pinocchio

    return {
        "armrl": importlib.metadata.version("armrl"),
        "pinocchio": pinocchio.__version__,
        "numpy": np.__version__,
        "numba": numba.__version__,
    }


def scenario_hash(scenario) -> str:
    """SHA-256 of the resolved scenario.

    Every value after defaults and overrides counts, the robot by the contents of its URDF; the
    name of the scenario file, the folder it was run from and where the URDF lies do not.
    """
    resolved = {k: v for k, v in scenario.to_dict().items() if k != "source"}
    resolved["robot"] = hashlib.sha256(scenario.model.source.text.encode("utf-8")).hexdigest()
    text = json.dumps(json_ready(resolved), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def _floats(a) -> list | None:
    return None if a is None else [float(v) for v in np.asarray(a)]


def learning_summary(scenario, controller: AdpRiseController) -> Learning:
    """The learning part of the summary, from a learning controller's final weights."""
    learner = controller.learner
    Wc, Wa = learner.Wc, learner.Wa  # noqa: N806
    exact = scenario.learning.exact_weights
    terms = check_terms(scenario, controller)
    finite = bool(np.all(np.isfinite(Wc)) and np.all(np.isfinite(Wa)))
    branch = assess_branch(terms, Wc, Wa) if finite else "unknown"
    weight_error = other_error = bellman = injecting = best = approximation = None
    if finite:
        _, delta = terms.errors(Wc, Wa)
        bellman = float(np.max(np.abs(delta)))
        # the smallest Bellman error any weights of this basis reach at the check states
        fitted = terms.best_fit(0.5 * (Wc + Wa) if exact is None else exact)
        _, delta_best = terms.errors(fitted, fitted)
        best = float(np.max(np.abs(delta_best)))
        running = terms.running(fitted)
        approximation = bool(np.max(np.abs(delta_best) / np.maximum(running, 1e-12)) > 1e-6)
        # d/dt ½ sᵀMs = sᵀû on the nominal system: > 0 where the actor's policy injects energy
        u = terms.policy(Wa, np.linalg.inv(scenario.R))
        injecting = float(np.mean(np.einsum("ki,ki->k", terms.x[:, scenario.n :], u) > 0.0))
        if exact is not None:
            s_dependent = np.abs(terms.D).sum(axis=(0, 2)) > 0  # weights that enter the policy
            weight_error = float(max(np.abs(Wc - exact).max(), np.abs(Wa - exact).max()))
            mirrored = np.where(s_dependent, -exact, exact)
            other_error = float(max(np.abs(Wc - mirrored).max(), np.abs(Wa - mirrored).max()))
    setup = controller.setup
    return Learning(
        critic_weights=_floats(Wc),
        actor_weights=_floats(Wa),
        exact_weights=_floats(exact),
        max_weight_error=weight_error,
        max_weight_error_to_mirrored_solution=other_error,
        branch=branch,
        max_abs_bellman_error_at_check_states=bellman,
        least_squares_bellman_error_at_check_states=best,
        approximation=approximation,
        policy_injects_energy_fraction=injecting,
        basis=list(controller.basis.names),
        initial_weights=None
        if setup is None
        else WeightStart(
            critic_drawn=_floats(setup.initial_critic_weights),
            actor_drawn=_floats(setup.initial_actor_weights),
            critic_start=_floats(setup.start_critic_weights),
            actor_start=_floats(setup.start_actor_weights),
            adjustment=setup.warm_start,
        ),
        extrapolation_points=None if setup is None else setup.extrapolation_points,
        actor_deployed_at_s=controller.deployed_at,
        covariance_resets=learner.resets,
    )


def summarize(scenario, controller, log: RunLog, run: dict, wall0: float) -> Summary:
    """Build the :class:`Summary` of a run.

    Args:
        scenario: the scenario run.
        controller: its controller.
        log: the run's logs, finished.
        run: what the loop knows: ``status``, ``message``, ``period`` [s], ``plant_dt`` [s],
            ``rise_gain_condition`` (a dict or None), ``faults`` (report dict or None),
            ``clipped_steps``, ``effort`` ``(n,)`` [N m], ``engine`` and ``engine_version``.
        wall0: ``time.perf_counter()`` at the start of the run.
    """
    period = run["period"]
    learned = (
        learning_summary(scenario, controller)
        if isinstance(controller, AdpRiseController)
        else None
    )
    probe = scenario.probe
    probe_on = probe.amplitude > 0 and bool(probe.frequencies) and learned is not None
    tracking = Tracking(
        **tracking_metrics(
            log.t_fast,
            log.e,
            scenario.duration,
            probe.until if probe_on and probe.until < scenario.duration else None,
        )
    )
    status, message = run["status"], run["message"]
    if status in ("ok", "degraded"):
        outcome = _outcome(learned, tracking) if learned is not None else _track_text(tracking)
        message = outcome if status == "ok" else f"{message}. {outcome}"
    elif learned is not None:
        Wc, Wa = controller.learner.Wc, controller.learner.Wa  # noqa: N806
        message = (
            f"{message}; at the stop max |Wc| = {np.max(np.abs(Wc)):.3g}, "
            f"max |Wa| = {np.max(np.abs(Wa)):.3g}"
        )
    tau = np.abs(log.tau)
    peak = tau.max(axis=0) if tau.size else None
    effort = run["effort"]
    design = scenario.controller.design
    condition, faults = run["rise_gain_condition"], run["faults"]
    checks = check_expectations(scenario.expect, status, tracking)
    return Summary(
        scenario=scenario.name,
        scenario_file=scenario.source,
        scenario_hash=scenario_hash(scenario),
        versions={**versions(), run["engine"]: run["engine_version"]},
        robot=scenario.robot,
        lock=list(scenario.lock),
        seed=scenario.seed,
        mode=scenario.mode,
        controller=type(controller).__name__,
        engine=run["engine"],
        duration_s=float(log.steps_done * period),
        requested_duration_s=scenario.duration,
        dt_s=scenario.simulation.dt,
        plant_dt_s=run["plant_dt"],
        controller_period_s=period,
        status=status,
        message=message,
        learning=learned,
        rise_gain_condition=None if condition is None else GainCondition(**condition),
        tracking=tracking,
        peak_torque_Nm=_floats(peak),
        effort_Nm=_floats(effort),
        peak_torque_over_effort=None if peak is None else _floats(peak / effort),
        clipped_steps=run["clipped_steps"],
        gain_design=None if design is None else design.to_dict(),
        feedforward=scenario.controller.feedforward,
        reference_blend_s=scenario.reference.blend,
        cost_u=log.cost(scenario.Q, scenario.R, log.u),
        cost_u_eff=log.cost(scenario.Q, scenario.R, log.u_eff),
        faults=None if faults is None else FaultReport(**faults),
        sensors=run.get("sensors"),
        watchdog=run.get("watchdog"),
        joint_limits=run.get("joint_limits"),
        plant_friction=run.get("plant_friction"),
        friction_identified=identified_friction(controller, run.get("plant_friction")),
        expectations=None if checks is None else Expectations(**checks),
        wall_time_s=time.perf_counter() - wall0,
    )


def identified_friction(controller, plant: dict | None) -> dict | None:
    """What an identifying feedforward found, beside the plant's Coulomb friction, or None."""
    report = getattr(getattr(controller, "feedforward", None), "report", None)
    if report is None:
        return None
    out = report()
    if plant is not None:
        found, true = np.array(out["coulomb_Nm"]), np.array(plant["coulomb_Nm"])
        with np.errstate(divide="ignore", invalid="ignore"):
            error = np.where(true > 0, found / true - 1.0, np.nan)
        out["plant_coulomb_Nm"] = _floats(true)
        out["plant_viscous_Nms_per_rad"] = list(plant["viscous_Nms_per_rad"])
        out["coulomb_error_fraction"] = [None if np.isnan(v) else float(v) for v in error]
    return out


def _track_text(tracking: Tracking) -> str:
    settle = tracking.settle_time_s
    if settle is None:
        return "tracking never settled below 0.05 rad"
    late = tracking.max_abs_error_last_half_rad
    tail = f", max |e| over the last half {worst(late):.3g} rad" if late is not None else ""
    return f"tracking settled at {settle:.2f} s{tail}"


def _outcome(learned: Learning, tracking: Tracking) -> str:
    branch, weight_error = learned.branch, learned.max_weight_error
    other_error = learned.max_weight_error_to_mirrored_solution
    bellman = learned.max_abs_bellman_error_at_check_states
    track = _track_text(tracking)
    if learned.approximation:  # said with every outcome: the figures are an approximation's
        best = learned.least_squares_bellman_error_at_check_states
        track = (
            f"{track}; an approximation: the basis cannot hold the value function (the best "
            f"weights in it leave max |delta| = {best:.3g} at the check states, the learned "
            f"ones {bellman:.3g})"
        )
    if branch == "stabilizing":
        tail = f"; max |W - W*| = {weight_error:.2e}" if weight_error is not None else ""
        what = "an approximate" if learned.approximation else "the"
        return f"weights on {what} stabilizing HJB solution{tail}; {track}"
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
    return (
        f"weights do not solve the HJB at the check states (max |delta| = {bellman:.3g}); "
        f"{distances}{energy}{track}"
    )
