"""The parts of a resolved scenario: one frozen dataclass per section of the file.

Every value here is checked and resolved against the robot (fractions of joint ranges, per-inertia
gains, ``P → Q``, ``gains = "auto"``). The reference and disturbance specs live with their kinds
(:class:`armrl.control.reference.ReferenceSpec`, :class:`armrl.plant.disturbance.DisturbanceSpec`).
The defaults of the keys are their models' (:mod:`armrl.scenario.models`), where the resolved
value has another form (``"random"``: None) that form.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from armrl.core.schema import defaults_of
from armrl.scenario.models import Controller, Initial, Learning, Probe, Simulation, Uncertainty


@dataclass(frozen=True)
@defaults_of(Simulation)
class SimulationSpec:
    """Time steps.

    Attributes:
        dt: plant integration step [s].
        controller_rate: controller sampling rate [Hz]; its period is a multiple of ``dt``.
        integrator: ``"rk4"`` or ``"euler"`` (semi-implicit) for the plant.
        log_rate: rate of the logged time series [Hz]; its period is a multiple of the
            controller's.
        max_speed: a joint-velocity norm above this [rad/s or m/s] counts as divergence.
        engine: the plant's physics engine, ``"pinocchio"`` or ``"mujoco"``
            (:mod:`armrl.plant.engines`).
        joint_limits: MuJoCo's plant enforces the URDF's joint limits (off by default, as in
            the Pinocchio plant, which has none).
        balance_inertia: MuJoCo balances a link whose principal moments break the triangle
            inequality (its compiler's ``balanceinertia``; :mod:`armrl.plant.mujoco_inertia`).
        mujoco_friction: how MuJoCo's plant takes the dry friction: ``"stiff"``, its friction
            loss made as stiff as MuJoCo allows (close to the Pinocchio plant's set-valued
            friction), or ``"default"``, MuJoCo's own friction loss with its default solver
            settings (what a MuJoCo user has). The Pinocchio plant does not read it.
    """

    dt: float
    controller_rate: float
    integrator: str
    log_rate: float
    max_speed: float
    engine: str
    joint_limits: bool
    balance_inertia: bool
    mujoco_friction: str


@dataclass(frozen=True)
@defaults_of(Initial, q=None, dq=None)
class InitialSpec:
    """Initial joint state: explicit ``(n,)`` vectors, or ``None`` for uniform random draws.

    Attributes:
        q, dq: ``(n,)`` or None.
        on_reference: start on the reference (``q = "reference"``): ``q(0) = q_ref(0)``,
            ``q̇(0) = q̇_ref(0)``.
        q_range: ``(low, high)`` of random ``q(0)`` [rad or m], numbers or ``(n,)`` each (a
            scenario's ``q_range_fraction`` gives them as fractions of each joint's range).
        dq_range: ``(low, high)`` of random ``q̇(0)`` [rad/s or m/s].
    """

    q: np.ndarray | None
    dq: np.ndarray | None
    q_range: tuple[float, float]
    dq_range: tuple[float, float]
    on_reference: bool = False  # not a key: q = "reference"


@dataclass(frozen=True)
@defaults_of(Controller)
class ControllerSpec:
    """Sliding variable and RISE gains.

    Attributes:
        lambda1: ``λ1`` ``(n, n)``, symmetric positive definite [1/s].
        lambda2: ``Λ2`` diagonal ``(n,)`` [1/s].
        ks: ``Ks`` diagonal ``(n,)``. A scenario may give ``rise_bandwidth`` ``ω`` [rad/s]
            instead: then ``(Ks + I)_j = ω m_j`` with ``m_j = 1 / (M⁻¹)_jj`` at the reference's
            centre, which keeps the sliding dynamics near ``ω`` on light and heavy joints alike
            (and may give ``-1 < ks_j < 0`` on light joints).
        gamma1: ``Γ1`` diagonal ``(n,)`` [N m]; or ``gamma1_per_inertia`` ``g``: ``Γ1_j = g m_j``.
        zeta1, zeta2: bounds for the gain condition (27) [N m], [N m/s]; None derives them from
            the disturbance.
        anti_windup: clip the torque at the model's effort limits and hold RISE's integral on
            the joints that saturate (the default; the paper's cases turn it off: the paper's
            arm has no torque limits).
        watchdog: check every step (:mod:`armrl.control.watchdog`): a non-finite
            measurement, learning gone wrong, a non-finite torque; on by default.
        watchdog_weight_limit: the norm of the learned weights beyond which the watchdog resets
            the learning (at most 1e150, its square a finite float).
        joint_limits: keep the reference inside the URDF's limits and brake a joint near one
            (:mod:`armrl.control.joint_limits`); on by default.
        joint_limit_margin: the guard band inside each limit, a fraction of the joint's range.
        velocity_limits: what a reference beyond a joint's velocity limit gets before the run
            (:mod:`armrl.control.velocity_check`): ``"refuse"`` (the default) or ``"warn"``
            (it runs, said in the summary's ``status_reasons``).
        position_limits, effort_limits: the same for a reference outside a joint's position
            limits, and for one that needs more torque than a joint's effort limit
            (:mod:`armrl.control.reference_check`).
        feedforward: ``"none"`` (the paper's ``τ = ε̂ - u``), ``"model"`` (``τ = f̂ + ε̂ - u``
            with the model's ``f̂`` at the reference) or ``"identify"`` (the same, its friction
            identified online: :mod:`armrl.control.friction`).
        design: the :class:`armrl.control.gains.GainDesign` where ``gains = "auto"``, else None.
    """

    lambda1: np.ndarray
    lambda2: np.ndarray
    ks: np.ndarray
    gamma1: np.ndarray
    zeta1: float | None
    zeta2: float | None
    anti_windup: bool
    watchdog: bool
    watchdog_weight_limit: float
    joint_limits: bool
    joint_limit_margin: float
    velocity_limits: str
    position_limits: str
    effort_limits: str
    feedforward: str
    design: Any = None  # not a key: what gains = "auto" designed


@dataclass(frozen=True)
@defaults_of(Learning, initial_weights=None, basis=...)
class LearningSpec:
    """Basis and actor–critic options.

    Attributes:
        basis: a :class:`armrl.control.basis.BasisSpec` (a kind of
            :data:`armrl.control.basis.BASES`), or a basis object.
        kc, nu, ka1, ka2: gains of the laws (21)–(24).
        gamma0: ``Γ(0)`` ``(N, N)``, symmetric positive definite.
        phi1: covariance resetting threshold on ``λmin(Γ)``.
        initial_weights: ``(N,)``, or None for uniform draws in ``initial_weight_range``.
        initial_weight_range: ``(low, high)``.
        exact_weights: the known optimal weights ``(N,)``, or None.
        extrapolation_points: number of fixed extrapolation states (default mode); ``"auto"``
            in a file: ``max(30, 4 N)``.
        extrapolation_batch: how many of them each step uses, in turn.
        extrapolation_range: half-widths ``(e [rad], s [rad/s])`` of the sampled errors.
        extrapolation_balance: ``"inertia"``: each joint's ``s`` half-width is the stated one
            times ``sqrt(m_max / m_j)`` (``m_j`` the mean ``M_jj`` over the sampled reference
            states), so every joint's ``½ M_jj s_j²`` spans the same energy and every weight
            shows in the Bellman error; the check states are drawn the same way, the measured
            state's trust region is not spread. ``"none"``: the stated half-width on every
            joint.
        extrapolation_weight: total weight of the extrapolation states in the critic law.
        warm_start_gain: ``k0`` of the admissible initial policy ``u0 = -k0 s`` (default mode)
            [N m s/rad], a number or one per joint ``(n,)``; a scenario may give
            ``warm_start_bandwidth`` ``ω0`` [1/s] instead, for ``k0_j = ω0 m_j``.
        check_points: number of states the learned branch is checked at.
        projection_margin: ``μ``: project the actor's weights so that its policy removes at least
            ``μ sᵀ R⁻¹ s`` of energy at the states used (default mode); 0: no projection.
        deploy_tolerance: apply the actor's input only once the weights solve the HJB at the
            extrapolation states to within this relative Bellman error (default mode).
        normalize: run the laws for the basis scaled to unit RMS over the sampled states
            (``Γ(0)`` and ``φ1`` then refer to the scaled basis; initial weights do not).
        reset_keep: ``κ`` in ``[0, 1)``: a covariance reset sets ``Γ⁻¹ ← κ Γ⁻¹ + Γ(0)⁻¹``;
            0 is the paper's ``Γ ← Γ(0)``.
    """

    basis: Any
    kc: float
    nu: float
    ka1: float
    ka2: float
    gamma0: np.ndarray
    phi1: float
    initial_weights: np.ndarray | None
    initial_weight_range: tuple[float, float]
    exact_weights: np.ndarray | None
    extrapolation_points: int
    extrapolation_batch: int
    extrapolation_range: tuple[float, float]
    extrapolation_balance: str
    extrapolation_weight: float
    warm_start_gain: float | np.ndarray
    check_points: int
    normalize: bool
    deploy_tolerance: float | None
    projection_margin: float
    reset_keep: float


@dataclass(frozen=True)
@defaults_of(Probe)
class ProbeSpec:
    """Exploration: ``amplitude`` [N m] per sinusoid, ``frequencies`` [rad/s], ``until`` [s]."""

    amplitude: float
    frequencies: tuple[float, ...]
    until: float


@dataclass(frozen=True)
@defaults_of(Uncertainty)
class UncertaintySpec:
    """How the controller's model and the plant differ.

    Attributes:
        mass_scale, inertia_scale: factors on the controller's link masses and inertias.
        viscous_friction: plant damping the controller does not know, ``(n,)`` [N m s/rad].
        coulomb_friction: plant Coulomb friction the controller does not know, ``(n,)`` [N m].
        viscous_friction_scale, coulomb_friction_scale: factors on the URDF's damping and
            Coulomb friction in the plant (0: the plant has none, 2: twice the URDF's).
        unstated_viscous_friction, unstated_coulomb_friction: the plant's damping
            [N m s/rad] and Coulomb friction [N m] on the joints whose URDF states none,
            ``(n,)`` (entries of joints that state one are not used).
        static_friction_ratio: the plant's static (breakaway) friction over its Coulomb
            friction, >= 1 (1: none above Coulomb).
        stribeck_velocity: [rad/s] the speed over which the friction falls from static to
            Coulomb, ``f_c + (f_s - f_c) exp(-(q̇ / v_s)²)``.
    """

    mass_scale: float
    inertia_scale: float
    viscous_friction: np.ndarray | None
    coulomb_friction: np.ndarray | None
    viscous_friction_scale: float
    coulomb_friction_scale: float
    unstated_viscous_friction: np.ndarray | None
    unstated_coulomb_friction: np.ndarray | None
    static_friction_ratio: float
    stribeck_velocity: float
