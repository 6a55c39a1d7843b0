"""From a validated scenario to the objects of a run: reference, disturbance, basis, controller.

Most of what a seed drives is drawn here, each from its own stream (:mod:`armrl.core.seeds`): the
initial state, the initial weights, the extrapolation states and the states at which the learned
branch is checked.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from armrl.control.actor_critic import ActorCritic, LearningGains
from armrl.control.adp_rise import AdpRiseController
from armrl.control.basis import Point, make_basis, make_point
from armrl.control.bellman import BellmanTerms, bellman_terms
from armrl.control.contracts import read_along
from armrl.control.controller_config import ControllerConfig
from armrl.control.feedforward import ModelFeedforward
from armrl.control.friction import IdentifyingFeedforward
from armrl.control.joint_limits import LimitBrake, keep_inside
from armrl.control.motion import JointSpline
from armrl.control.probe import Probe, ProbeConfig
from armrl.control.reference import Blend, Reference, Sinusoid, Step, make_reference
from armrl.control.reference_contract import check_reference
from armrl.control.rise import Rise, RiseGains
from armrl.control.warm_start import admissible_weights
from armrl.control.watchdog import Watchdog
from armrl.core.errors import ScenarioError
from armrl.core.schema import default_of
from armrl.core.seeds import Stream, rng
from armrl.plant.disturbance import Disturbance, make_disturbance
from armrl.robot.model import Robot
from armrl.scenario import Scenario, controller_robot
from armrl.scenario.models import Learning


def initial_state(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """``(q(0), q̇(0))``, each ``(n,)``: where :func:`armrl.simulate` starts the plant.

    In [rad or m] and [rad/s or m/s]: the scenario's, or uniform draws in its ranges from the
    run's seed; on the reference at ``t = 0`` for ``q = "reference"``.
    """
    gen = rng(scenario.seed, Stream.INITIAL_STATE)
    init, n = scenario.initial, scenario.n
    if init.on_reference:
        q_ref, dq_ref, _ = make_reference(scenario.reference)(0.0)
        return np.array(q_ref, float), np.array(dq_ref, float)
    q = init.q if init.q is not None else gen.uniform(*init.q_range, size=n)
    dq = init.dq if init.dq is not None else gen.uniform(*init.dq_range, size=n)
    return np.array(q, float), np.array(dq, float)


def scenario_disturbance(scenario: Scenario) -> Disturbance:
    """The disturbance :func:`armrl.simulate` applies to the plant: ``d(t)`` ``(n,)`` [N m or N].

    Drawn, where random, from the run's seed for its ``steps · period`` [s]: a new object each
    call, equal to the last for the same scenario and seed.
    """
    duration = scenario.steps * scenario.period
    return make_disturbance(scenario.disturbance, scenario.n, duration, scenario.seed)


def scenario_reference(scenario: Scenario, robot: Robot | None = None) -> Reference:
    """The reference the scenario's controller follows, and :func:`armrl.simulate` scores against.

    ``reference(t) -> (q_ref, q̇_ref, q̈_ref)``, each ``(n,)``: the scenario's, held inside the
    URDF's limits where ``controller.joint_limits`` asks
    (:func:`armrl.control.joint_limits.keep_inside`). With ``blend > 0`` it is a
    :class:`armrl.control.reference.Blend`, which is the nominal reference until
    ``reference.anchor(t, q, dq)`` starts it at a measured state (the controller does so at its
    first step).

    Args:
        scenario: the resolved scenario.
        robot: the controller's model whose limits hold it (by default
            :func:`armrl.scenario.controller_robot`'s; its limits are the URDF's).
    """
    return _followed(scenario, robot or controller_robot(scenario))[0]


def _followed(scenario: Scenario, robot: Robot) -> tuple[Reference, list[int]]:
    """The reference the controller follows, and the joints whose reference is held inside."""
    reference = make_reference(scenario.reference)
    nominal = reference.nominal if isinstance(reference, Blend) else reference
    if not isinstance(nominal, Sinusoid | Step | JointSpline):  # a function or kind of one's own
        check_reference(nominal, scenario.n)
    ctrl = scenario.controller
    if not ctrl.joint_limits:
        return reference, []
    return keep_inside(reference, robot.lower, robot.upper, ctrl.joint_limit_margin,
                       scenario.duration)  # fmt: skip


def sample_reference_states(
    reference: Reference, duration: float, count: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reference states at ``count`` random times in ``[0, duration]`` [s].

    Returns:
        ``(q_ref, q̇_ref, q̈_ref)``, each ``(count, n)``; ``q̈_ref`` is the exosystem's, which on
        the reference's own trajectory equals its second derivative.
    """
    times = rng.uniform(0.0, max(duration, 1e-9), size=count)
    rows = [reference(float(t)) for t in times]
    return tuple(np.array([row[k] for row in rows]) for k in range(3))


def sample_points(
    scenario: Scenario, robot: Robot, reference: Reference, count: int, gen: np.random.Generator
) -> list[Point]:
    """``count`` augmented states near the reference, errors uniform in the extrapolation range.

    With ``extrapolation_balance = "inertia"`` a lighter joint's ``s`` spans a wider range, to
    the same kinetic energy ``½ M_jj s_j²`` as the heaviest joint's: on an arm whose wrist is a
    million times lighter than its shoulder the wrist's weights would otherwise move the
    Bellman error by a millionth of the others' and stay unlearnt.
    """
    n = scenario.n
    e_half, s_half = scenario.learning.extrapolation_range
    if isinstance(reference, Blend):  # the learning samples the nominal reference
        reference = reference.nominal
    q_ref, dq_ref, ddq_ref = sample_reference_states(reference, scenario.duration, count, gen)
    if read_along(reference):  # q̈_ref read along the motion, not from a state
        accel = ddq_ref
    else:
        accel = reference.accel(q_ref, dq_ref)
    s_half = np.full(n, s_half)  # [rad/s] (or [m/s]) per joint
    if scenario.learning.extrapolation_balance == "inertia":
        # (n,) [kg m²] ([kg] for a prismatic joint): what the basis terms s_j² M_jj scale with
        m = np.mean([np.diag(robot.mass_matrix(q)) for q in q_ref], axis=0)
        s_half *= np.sqrt(m.max() / m)
    e = gen.uniform(-e_half, e_half, size=(count, n))
    s = gen.uniform(-s_half, s_half, size=(count, n))
    lam = scenario.controller.lambda1
    return [
        make_point(robot, np.concatenate([e[k], s[k], q_ref[k], dq_ref[k]]), accel[k], lam)
        for k in range(count)
    ]


def point_terms(scenario: Scenario, robot: Robot, basis, points: list[Point]) -> BellmanTerms:
    """Bellman terms of ``points`` with the scenario's cost."""
    return bellman_terms(
        basis, points, scenario.controller.lambda1, scenario.Q, np.linalg.inv(scenario.R)
    )


@dataclass(frozen=True)
class Setup:
    """What building the controller decided, for the summary.

    Attributes:
        initial_critic_weights, initial_actor_weights: as drawn (or given), ``(N,)``.
        start_critic_weights, start_actor_weights: what learning started from, ``(N,)``.
        warm_start: description of the admissible warm start, or None (paper mode).
        extrapolation_points: number of fixed extrapolation states used.
    """

    initial_critic_weights: np.ndarray
    initial_actor_weights: np.ndarray
    start_critic_weights: np.ndarray
    start_actor_weights: np.ndarray
    warm_start: dict | None
    extrapolation_points: int


def build_controller(scenario: Scenario, *, actor: bool = True) -> AdpRiseController:
    """The scenario's controller, ready for ``step(t, q, dq)``; ``controller.setup`` says how.

    In ``mode = "paper"`` the learning uses the measured state only, from the drawn weights. In the
    default mode it also evaluates the Bellman error at fixed extrapolation states, uses the
    measured state only inside the stated extrapolation range (on every joint; the spread of
    ``extrapolation_balance`` widens the sampled states, not this), and starts both weight
    vectors from the weights closest to their draws whose policy is the admissible ``u0 = -k0 s``
    (:func:`armrl.control.warm_start.admissible_weights`).
    """
    if scenario.learning is None:
        raise ScenarioError(scenario.source, "learning", "is required by armrl's controller; "
                            "a scenario without it runs a controller of your own "
                            "(simulate(scenario, controller=...))")  # fmt: skip
    robot = controller_robot(scenario)
    learning, ctrl = scenario.learning, scenario.controller
    reference, held = _followed(scenario, robot)
    basis = make_basis(learning.basis, robot)
    # States sampled near the reference: the extrapolation states of the default mode, and
    # where the basis is measured for normalisation and the warm start fitted.
    count = learning.extrapolation_points or default_of(Learning, "extrapolation_points")
    points = sample_points(
        scenario, robot, reference, count, rng(scenario.seed, Stream.EXTRAPOLATION)
    )
    samples = point_terms(scenario, robot, basis, points)
    scale = _normalisation(samples) if learning.normalize else None
    start = _start_weights(scenario, samples, scale, basis.size)
    default = scenario.mode == "default"
    extrapolation = samples if default and learning.extrapolation_points else None
    config = ControllerConfig(
        robot=robot,
        lambda1=ctrl.lambda1,
        Q=scenario.Q,
        R=scenario.R,
        basis=basis,
        period=1.0 / scenario.simulation.controller_rate,
        probe=_probe(scenario),
        extrapolation=extrapolation,
        batch=learning.extrapolation_batch,
        feedforward=_feedforward(robot, ctrl.feedforward),
        gain_schedule=_schedule(ctrl),
        actor=actor,
        trust_region=learning.extrapolation_range if default else None,
        torque_limit=robot.effort if ctrl.anti_windup else None,
        deploy_tolerance=learning.deploy_tolerance if default else None,
    )
    return AdpRiseController(
        config,
        reference=reference,
        rise=Rise(RiseGains(ctrl.ks, ctrl.lambda2, ctrl.gamma1)),
        learner=ActorCritic(
            _learning_gains(scenario), start.start_critic_weights, start.start_actor_weights, scale
        ),  # fmt: skip
        limit_brake=_brake(scenario, robot, held),
        watchdog=_watchdog(scenario, robot),
        setup=dataclasses.replace(start, extrapolation_points=config.extrapolation_count),
    )


def _normalisation(samples: BellmanTerms) -> np.ndarray:
    """The scale ``d`` ``(N,)`` that puts the basis at unit RMS over the sampled states."""
    rms = np.sqrt(np.mean(samples.values**2, axis=0))
    return 1.0 / np.where(rms > 0, rms, 1.0)


def _start_weights(scenario: Scenario, samples: BellmanTerms, scale, N: int) -> Setup:
    """The drawn (or given) weights and where learning starts from (``extrapolation_points`` 0).

    In the default mode both start from the admissible warm start nearest their draws.
    """
    learning = scenario.learning
    gen = rng(scenario.seed, Stream.WEIGHTS)
    if learning.initial_weights is not None:
        wc0 = learning.initial_weights.copy()
        wa0 = learning.initial_weights.copy()
    else:
        wc0 = gen.uniform(*learning.initial_weight_range, size=N)
        wa0 = gen.uniform(*learning.initial_weight_range, size=N)
    wc, wa, warm = wc0, wa0, None
    if scenario.mode == "default":
        k0 = learning.warm_start_gain
        wc, res_c = admissible_weights(samples, scenario.R, wc0, k0, scale)
        wa, res_a = admissible_weights(samples, scenario.R, wa0, k0, scale)
        gain = f"{k0:g}" if np.ndim(k0) == 0 else "diag(" + ", ".join(f"{g:.3g}" for g in k0) + ")"
        warm = {
            "policy": f"u0 = -{gain} s",
            "what": "initial critic and actor weights replaced by the weights closest to their "
            "random draws whose policy is u0 (weights of functions of e alone are kept)",
            "fit_residual": max(res_c, res_a),
        }
    return Setup(initial_critic_weights=wc0, initial_actor_weights=wa0,
                 start_critic_weights=wc.copy(), start_actor_weights=wa.copy(), warm_start=warm,
                 extrapolation_points=0)  # fmt: skip


def _learning_gains(scenario: Scenario) -> LearningGains:
    """The actor–critic's gains from ``[learning]`` (the projection in the default mode only)."""
    learning = scenario.learning
    return LearningGains(
        kc=learning.kc,
        nu=learning.nu,
        ka1=learning.ka1,
        ka2=learning.ka2,
        gamma0=learning.gamma0,
        phi1=learning.phi1,
        extrapolation_weight=learning.extrapolation_weight,
        projection_margin=learning.projection_margin if scenario.mode == "default" else 0.0,
        reset_keep=learning.reset_keep,
    )


def _probe(scenario: Scenario) -> Probe | None:
    """The exploration signal of ``[probe]``, or None where it has no amplitude or frequency."""
    p = scenario.probe
    if not (p.amplitude > 0 and p.frequencies):
        return None
    return Probe(ProbeConfig(p.amplitude, p.frequencies, p.until), scenario.n, scenario.seed)


def _brake(scenario: Scenario, robot: Robot, held: list[int]) -> LimitBrake | None:
    """The joint-limit brake where ``controller.joint_limits`` asks for it, else None."""
    ctrl = scenario.controller
    if not ctrl.joint_limits:
        return None
    names = [robot.joint_names[j] for j in held]
    return LimitBrake(robot.lower, robot.upper, ctrl.joint_limit_margin, ctrl.ks + 1.0,
                      _schedule(ctrl), names)  # fmt: skip


def _watchdog(scenario: Scenario, robot: Robot) -> Watchdog | None:
    """The watchdog where ``controller.watchdog`` asks for it: its clip at the effort limits."""
    ctrl = scenario.controller
    if not ctrl.watchdog:
        return None
    limit = robot.effort if ctrl.anti_windup else np.full(scenario.n, np.inf)
    return Watchdog(limit, ctrl.watchdog_weight_limit, effort=robot.effort)


def _schedule(ctrl) -> float | None:
    """``c`` [1/s] of RISE's scheduled gain ``Ks + I = c M(q)``, or None for constant gains."""
    return ctrl.design.schedule / ctrl.design.period if _scheduled(ctrl) else None


def _feedforward(robot, kind: str):
    """The model's feedforward: the URDF's friction (``model``), identified, or none."""
    if kind == "identify":
        return IdentifyingFeedforward(robot)
    return ModelFeedforward(robot) if kind == "model" else None


def _scheduled(ctrl) -> bool:
    """Whether the designed RISE gain is scheduled with the configuration."""
    return ctrl.design is not None and ctrl.design.schedule is not None
