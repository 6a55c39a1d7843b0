"""Building a run's :class:`~armrl.results.summary.Summary` from its logs, in one place.

Every controller gets the same run, tracking (joints and task space) and cost figures; the
learning part (weights, branch, Bellman error, warm start) is filled for armrl's
:class:`AdpRiseController` only.
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

import numpy as np

from armrl.control.actor_critic import assess_branch
from armrl.control.adp_rise import AdpRiseController
from armrl.control.ground_truth import ground_truth_P, weights_in_basis
from armrl.core.seeds import Stream, rng
from armrl.results.printout import versions
from armrl.results.result import RunLog
from armrl.results.summary import (
    FaultReport,
    GainCondition,
    Learning,
    Summary,
    Tracking,
    WeightStart,
)
from armrl.results.tracking import late_start, settle_band, tracking_metrics
from armrl.results.writing import json_ready
from armrl.sim.build import point_terms, sample_points
from armrl.sim.parts import part
from armrl.sim.plant_check import plant_check
from armrl.sim.task_space import task_space_summary
from armrl.sim.verdict import judge


def scenario_hash(scenario) -> str:
    """SHA-256 of the resolved scenario.

    Every value after defaults and overrides counts, the robot by the contents of its URDF; the
    name of the scenario file, the folder it was run from and where the URDF lies do not.
    """
    resolved = {k: v for k, v in scenario.to_dict().items() if k != "source"}
    resolved["robot"] = hashlib.sha256(scenario.model.source.text.encode("utf-8")).hexdigest()
    text = json.dumps(json_ready(resolved), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def package_dirs(scenario) -> list[str]:
    """The scenario's ``package_dirs``, absolute: where a replay looks for its meshes."""
    return [str(Path(d).resolve()) for d in scenario.table.get("package_dirs", [])]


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
    branch = assess_branch(terms, Wc, Wa) if finite else "unknown"
    weight_error = other_error = bellman = injecting = best = approximation = truth = None
    if finite:  # Bellman terms that overflow (huge gains) are reported as not finite: None
        _, delta = terms.errors(Wc, Wa)
        finite = bool(np.all(np.isfinite(delta)) and np.all(np.isfinite(terms.phi)))
    if finite:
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
            _, delta_exact = terms.errors(exact, exact)
            truth = float(np.max(np.abs(delta_exact) / np.maximum(terms.running(exact), 1e-12)))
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
        exact_weights_relative_bellman_error_at_check_states=truth,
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
            ``clipped_steps``, ``saturated_steps`` (the actuators' clips), ``effort`` ``(n,)``
            [N m or N], ``engine`` and ``engine_version``, ``reference_speed`` (the
            :class:`~armrl.control.velocity_check.ReferenceSpeed` checked before the run, or
            None) and ``reference_check`` (the
            :class:`~armrl.control.reference_check.ReferenceCheck` it is part of, or None).
        wall0: ``time.perf_counter()`` at the start of the run.
    """
    period = run["period"]
    learns = isinstance(controller, AdpRiseController)
    points = check_points(scenario, controller) if learns else []
    learned = learning_summary(scenario, controller, points) if learns else None
    probe = scenario.probe
    probe_on = probe.amplitude > 0 and bool(probe.frequencies) and learned is not None
    robot = scenario.model
    units, names = robot.units, list(robot.joint_names)
    band, late = settle_band(scenario.expect, units), late_start(scenario.expect)
    probe_until = probe.until if probe_on and probe.until < scenario.duration else None
    tracking = Tracking(
        **tracking_metrics(log.t_fast, log.e, scenario.duration, probe_until, band, late),
        settle_band=band.tolist(),
        units=[u.position for u in units],
    )
    status, message = run["status"], run["message"]
    if status in ("ok", "degraded"):
        track = _track_text(tracking, names)
        outcome = _outcome(learned, tracking, track) if learned is not None else track
        message = outcome if status == "ok" else f"{message}. {outcome}"
    elif learned is not None:
        Wc, Wa = controller.learner.Wc, controller.learner.Wa
        message = (
            f"{message}; at the stop max |Wc| = {np.max(np.abs(Wc)):.3g}, "
            f"max |Wa| = {np.max(np.abs(Wa)):.3g}"
        )
    tau = np.abs(log.tau)
    peak = tau.max(axis=0) if tau.size else None
    effort = run["effort"]
    design = scenario.controller.design
    condition, faults = run["rise_gain_condition"], run["faults"]
    verdict = judge(scenario, controller, log, run, learned, tracking)
    checked = run.get("reference_check")
    on_plant = None
    if learned is not None:
        on_plant = plant_check(scenario, controller, log.arrays(), points, learned.exact_weights)
    return Summary(
        scenario=scenario.name,
        scenario_file=scenario.source,
        scenario_hash=scenario_hash(scenario),
        versions={**versions(), run["engine"]: run["engine_version"]},
        robot=scenario.robot,
        lock=list(scenario.lock),
        package_dirs=package_dirs(scenario),
        joint_names=names,
        joint_units={k: [u.as_dict()[k] for u in units] for k in units[0].as_dict()},
        robot_notes=robot.notes(),
        seed=scenario.seed,
        mode=scenario.mode,
        controller=type(controller).__name__,
        engine=run["engine"],
        balanced_inertia=run.get("balanced_inertia"),
        duration_s=float(log.steps_done * period),
        requested_duration_s=scenario.duration,
        dt_s=scenario.simulation.dt,
        plant_dt_s=run["plant_dt"],
        controller_period_s=period,
        status=verdict.status,
        message=message,
        status_reasons=verdict.reasons,
        learning=learned,
        plant_check=on_plant,
        rise_gain_condition=None
        if condition is None
        else GainCondition(**condition, units=[u.effort for u in units]),
        tracking=tracking,
        task_space=task_space_summary(scenario, log, probe_until, late),
        peak_torque_Nm=_floats(peak),
        effort_Nm=_floats(effort),
        effort_source=[j.effort_source for j in scenario.model.joints],
        peak_torque_over_effort=None if peak is None else _floats(peak / effort),
        clipped_steps=run["clipped_steps"],
        velocity=verdict.velocity,
        reference_check=None if checked is None else checked.report(robot),
        oscillation=verdict.oscillation,
        gain_design=None if design is None else design.to_dict(),
        feedforward=scenario.controller.feedforward,
        reference_blend_s=scenario.reference.blend,
        cost_u=None if scenario.Q is None else log.cost(scenario.Q, scenario.R, log.u),
        cost_u_eff=None if scenario.Q is None else log.cost(scenario.Q, scenario.R, log.u_eff),
        faults=None if faults is None else FaultReport(**faults),
        sensors=run.get("sensors"),
        watchdog=run.get("watchdog"),
        joint_limits=run.get("joint_limits"),
        plant_friction=run.get("plant_friction"),
        friction_identified=identified_friction(controller, run.get("plant_friction")),
        expectations=verdict.expectations,
        wall_time_s=time.perf_counter() - wall0,
    )


def identified_friction(controller, plant: dict | None) -> dict | None:
    """What an identifying feedforward found, beside the plant's Coulomb friction, or None."""
    report = getattr(part(controller, "feedforward"), "report", None)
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


def _track_text(tracking: Tracking, names: list[str]) -> str:
    """What tracking reached, each joint's error in its own unit (rad, or m for a lift)."""
    units, band = tracking.units, tracking.settle_band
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


def _outcome(learned: Learning, tracking: Tracking, track: str) -> str:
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
