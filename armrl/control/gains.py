"""RISE gains designed from the robot: ``λ1``, ``Ks``, ``Λ2``, ``Γ1`` per joint.

What the controller knows decides them:

- **The sampled loop.** Between samples the sliding variable obeys ``M ṡ = -B s - K s_k`` (``B``
  the URDF's damping, ``K = Ks + I`` held over the period ``T``). Its one-step map,
  ``Φ - Γ K`` with ``Φ = e^{-M⁻¹B T}`` and ``Γ = ∫₀ᵀ e^{-M⁻¹B σ} dσ M⁻¹``, must contract at every
  configuration of the workspace (what the reference sweeps and where the robot starts). By
  default the gain is scheduled with the configuration, ``K = c M(q) / T``: every direction of
  joint space then gets the same sampled-loop bandwidth, which a diagonal ``K`` cannot give an
  arm whose inertia varies by decades over its workspace or whose joints nearly align (the
  Panda's joints 1 and 3: a light counter-rotating mode limits a diagonal gain, and the heavy
  co-rotating one is then barely held). The design finds the ``c*`` at which the map first stops
  contracting at any sampled configuration and uses ``c = c* / margin``: a gain margin of
  ``margin``. With constant gains (``schedule = False``) ``K`` is diagonal, from each joint's
  bound ``b_j coth(b_j T / 2 m_j)`` at its lightest configuration (``2 m_j / T`` without
  damping), scaled the same way.
- **The slow poles.** The sliding loop's fast pole ``ω_j`` (``c / T`` scheduled, plus what the
  damping adds; at most ``1 / 2T``): ``λ2_j = ω_j / 10`` keeps the integral a decade below it and
  ``λ1_j = min(ω_j / 2, lambda1_max)`` the error filter below it.
- **The gain condition (27).** ``γ1_j = 1.5 max(ζ1_j + ζ2_j / λ2_j, ζ̇_j + ζ̈_j / λ2_j)``, where
  ``ζ1``, ``ζ2`` bound what RISE must estimate, ``ε``, and its rate (the stated disturbance
  bounds, plus the share of the model's ``f̂`` along the reference that the model may miss: all
  of it without feedforward, ``model_error`` of it with, plus the URDF's Coulomb friction), and
  ``ζ̇``, ``ζ̈`` bound the first and second derivatives of the disturbance. The paper leaves
  ζ1, ζ2 open; read with the disturbance's rates, (27) says the sign term outpaces the rate of
  the disturbance, which in the sampled loop is what holds the error under a fast-changing one.
  The model's share enters through ``ζ2`` only: its rates follow the reference's jerk and snap,
  which a jerk-limited move steps and pulses, and a sign gain sized to them (a hundred times
  the one a smooth motion gets) makes the sampled loop's relay, ``ρ`` stepping ``±Γ1 T`` each
  sample, ring at 125–170 Hz long after the move has ended.
- **The reference's own time scale.** The reference is read where it shows every value it takes:
  over one common period of a sinusoid's joints, :data:`~armrl.control.reference.PER_PERIOD`
  samples a period; once for a step; every controller period over the run for any other
  (:func:`~armrl.control.reference.sample_times`). So the gains do not depend on the run's length.
- **The effort limits.** The torque the reference needs (``f̂``, model error and disturbance
  included) must fit each joint's effort limit; where it does not, no gains can help and the
  design says so.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import scipy.linalg

from armrl.control.effort_check import ADVICE, check_effort
from armrl.control.reference import sample_times
from armrl.control.reference_torque import model_torque, read_along, workspace
from armrl.robot.model import Robot

GAMMA1_MARGIN = 1.5  # γ1 over the right-hand side of (27)
POLE_RATIO = 10.0  # fast sliding pole over λ2
LAMBDA1_RATIO = 2.0  # fast sliding pole over λ1


@dataclass(frozen=True)
class JointGains:
    """The design of one joint (what the summary reports), in the joint's units.

    As below for a revolute joint; N, kg and N s/m for N m, kg m² and N m s/rad if prismatic.

    Attributes:
        joint: the URDF joint name.
        inertia_min, inertia_max: ``1/(M⁻¹)_jj`` and ``M_jj`` over the sampled configurations
            [kg m²].
        damping: the URDF's viscous friction [N m s/rad].
        loop_limit: ``b coth(b T / 2 m_min)``, what the joint alone could take [N m s/rad].
        k: ``Ks + 1`` [N m s/rad]: the diagonal of ``c M / T`` at the lightest configuration
            where scheduled (it grows with the joint's inertia), else the constant gain.
        fast_pole: the sliding loop's slowest fast pole over the workspace [1/s].
        lambda1, lambda2: [1/s].
        zeta1, zeta2: the bounds (27) is met for [N m], [N m/s].
        rate, rate2: the bounds on the disturbance's rate and on that rate's own [N m/s],
            [N m/s²].
        gamma1: ``Γ1`` [N m/s]; ``gamma1_required``: the larger of ``ζ1 + ζ2/λ2`` and
            ``rate + rate2/λ2``.
        torque_needed: what the reference needs at most, model error and disturbance included
            [N m]; ``effort``: the URDF's limit (inf where none is stated).
    """

    joint: str
    inertia_min: float
    inertia_max: float
    damping: float
    loop_limit: float
    k: float
    fast_pole: float
    lambda1: float
    lambda2: float
    zeta1: float
    zeta2: float
    rate: float
    rate2: float
    gamma1: float
    gamma1_required: float
    torque_needed: float
    effort: float


@dataclass(frozen=True)
class GainDesign:
    """Designed gains and why: ``joints`` per joint, ``gain_margin`` of the coupled sampled loop.

    Attributes:
        lambda1: ``(n, n)`` diagonal [1/s].
        ks, lambda2, gamma1: ``(n,)``.
        gain_margin: the factor by which ``K`` could grow before the sampled loop stops
            contracting at some sampled configuration.
        schedule: the factor ``c`` of scheduled gains ``Ks + I = c M(q) / T``, or None.
        damping: the URDF damping the limits use ``(n,)``.
        period: the controller period designed for [s].
        joints: per-joint :class:`JointGains`.
    """

    lambda1: np.ndarray
    ks: np.ndarray
    lambda2: np.ndarray
    gamma1: np.ndarray
    gain_margin: float
    period: float
    joints: tuple[JointGains, ...]
    schedule: float | None = None
    damping: np.ndarray | None = None
    velocity_cutoff: tuple[float, ...] | None = None  # [Hz] per joint, where chosen with them
    inertia_abs_max: np.ndarray | None = None  # (n, n) max |M_ij| over the workspace [kg m²]
    units: tuple | None = None  # per joint: armrl.robot.units.JointUnits (kg and N for a lift)

    def k(self, M: np.ndarray) -> np.ndarray:
        """``Ks + I`` at a configuration with mass matrix ``M`` ``(n, n)`` [N m s/rad].

        Scheduled: ``c M / T``, ``(n, n)``; else the constant diagonal ``(n,)``.
        """
        if self.schedule is None:
            return self.ks + 1.0
        return (self.schedule / self.period) * M

    def to_dict(self) -> dict:
        """JSON-ready description for the summary."""
        return {
            "gain_margin": self.gain_margin,
            "period_s": self.period,
            "scheduled": self.schedule is not None,
            "velocity_cutoff_hz": None
            if self.velocity_cutoff is None
            else list(self.velocity_cutoff),
            "joints": [
                {**asdict(j), "units": None if self.units is None else _units(self.units[i])}
                for i, j in enumerate(self.joints)
            ],
        }


def _units(u) -> dict:
    """The units of one joint's design figures (N m and kg m², or N and kg for a lift)."""
    return {"torque": u.effort, "rate": f"{u.effort}/s", "inertia": u.inertia,
            "damping": u.damping}  # fmt: skip


def _step_map(M: np.ndarray, B: np.ndarray, T: float):
    """``(Φ, Γ)`` of ``M ṡ = -B s - u`` with ``u`` held over ``T``: ``s⁺ = Φ s - Γ u``."""
    n = M.shape[0]
    M_inv = np.linalg.inv(M)
    big = np.zeros((2 * n, 2 * n))
    big[:n, :n] = -M_inv @ B
    big[:n, n:] = M_inv
    e = scipy.linalg.expm(big * T)
    return e[:n, :n], e[:n, n:]


def loop_radius(M: np.ndarray, B: np.ndarray, T: float, K: np.ndarray) -> float:
    """Spectral radius of the sampled sliding loop's one-step map ``Φ - Γ K``; below 1 it contracts.

    For mass matrix ``M``, damping ``B`` and gain ``K``, each ``(n, n)``, and period ``T`` [s].
    """
    return _radius(*_step_map(M, B, T), K)


def _radius(phi: np.ndarray, gam: np.ndarray, K: np.ndarray, estimator=None) -> float:
    """The one-step map's spectral radius.

    With ``estimator``, each joint's ``(A, B, C, D)`` (a SISO filter on that joint's ``s``, all
    of one order ``p``), that of ``s`` and the filters' states together.
    """
    if estimator is None:
        return float(np.max(np.abs(np.linalg.eigvals(phi - gam @ K))))
    n, p = phi.shape[0], estimator[0][0].shape[0]
    gk = gam @ K
    big = np.zeros((n * (p + 1), n * (p + 1)))
    big[:n, :n] = phi - gk * np.array([D[0, 0] for *_, D in estimator])  # s⁺ = Φ s - Γ K ŝ
    for j, (A, B, C, _) in enumerate(estimator):
        w = slice(n + j * p, n + (j + 1) * p)  # joint j's filter state
        big[:n, w] = -np.outer(gk[:, j], C[0])  # ŝ_j = C w_j + D s_j
        big[w, j] = B[:, 0]  # w_j⁺ = A w_j + B s_j
        big[w, w] = A
    return float(np.max(np.abs(np.linalg.eigvals(big))))


def _same_length(b: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``b`` and ``a`` (powers of ``z⁻¹``) padded to one length, as ``tf2ss`` reads them in z."""
    size = max(len(b), len(a))
    return np.pad(b, (0, size - len(b))), np.pad(a, (0, size - len(a)))


def loop_limits(inertia: np.ndarray, damping: np.ndarray, T: float) -> np.ndarray:
    """``b coth(b T / 2 m)`` (``2 m / T`` where ``b = 0``): the gain a joint alone could take.

    ``inertia`` ``(..., n)`` [kg m²], ``damping`` ``(n,)`` [N m s/rad], ``T`` [s].
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(damping > 0, damping / np.tanh(damping * T / (2.0 * inertia)),
                        2.0 * inertia / T)  # fmt: skip


@dataclass(frozen=True)
class GainOptions:
    """What :func:`design_gains` designs for, beside the robot, the period and the reference.

    Attributes:
        zeta1: stated bound on the disturbance per joint ``(n,)`` [N m].
        zeta2: stated bound on its rate per joint ``(n,)`` [N m/s].
        rates: bounds on the disturbance's first and second derivatives per joint, ``(n,)``
            each [N m/s], [N m/s²], for the rate form of (27); None: ``(zeta2, 0)``.
        feedforward: ``"none"`` (RISE estimates all of ``f + d``) or ``"model"`` (the model's
            ``f̂`` is fed forward; RISE estimates what it misses).
        model_error: the share of ``f̂`` the model may miss with feedforward (0.2: 20 %).
        margin: gain margin of the sampled loop.
        lambda1: a stated ``λ1`` ``(n, n)`` to keep (e.g. the one a cost was defined with);
            None designs a diagonal one.
        lambda1_max: largest designed ``λ1`` [1/s].
        start_range: ``(low, high)`` ``(n,)`` of the initial positions, added to the
            workspace the inertia is sampled over.
        schedule: ``Ks + I = c M(q) / T`` at the measured configuration
            (:meth:`GainDesign.k`); False: constant diagonal gains, set by the lightest
            configuration.
        horizon: the run's length [s]: a reference without a time scale of its own is read
            over ``[0, horizon]`` (:func:`armrl.control.reference.sample_times`).
        samples: configurations drawn in the joint ranges.
        seed: of that draw.
        velocity: ``(b, a)`` in powers of ``z⁻¹``, the transfer from the true velocity to the
            one the controller receives (:func:`armrl.plant.sensors.velocity_transfer`: a
            difference, a low-pass), or a list of one per joint; the loop must contract with
            it. None: measured.
    """

    zeta1: np.ndarray
    zeta2: np.ndarray
    rates: tuple[np.ndarray, np.ndarray] | None = None
    feedforward: str = "none"
    model_error: float = 0.2
    margin: float = 4.0
    lambda1: np.ndarray | None = None
    lambda1_max: float = 20.0
    start_range: tuple[np.ndarray, np.ndarray] | None = None
    schedule: bool = True
    horizon: float = 10.0
    samples: int = 64
    seed: int = 0
    velocity: tuple[np.ndarray, np.ndarray] | list | None = None


@dataclass(frozen=True)
class _Workspace:
    """The inertia the design sees over the sampled configurations (each ``(n,)`` but ``masses``).

    ``inertia`` is ``1/(M⁻¹)_jj`` per configuration ``(K, n)``; ``m_min`` its lowest, ``m_max``
    the largest ``M_jj`` [kg m²]; ``masses`` the ``K`` mass matrices.
    """

    masses: list
    inertia: np.ndarray
    m_min: np.ndarray
    m_max: np.ndarray


def design_gains(robot: Robot, period: float, reference, options: GainOptions) -> GainDesign:
    """Design RISE gains for ``robot`` sampled every ``period`` [s] (see the module's notes).

    Args:
        robot: the controller's model.
        period: controller period [s].
        reference: the nominal reference (``reference(t) -> (q, q̇, q̈)``).
        options: the bounds and choices of the design.

    Raises:
        ArmrlError: a joint's effort limit is below what the reference needs.
    """
    T, opt = period, options
    times = sample_times(reference, opt.horizon, T)  # by the reference's time scale, not the run's
    along = read_along(reference, times)  # (q, q̇, q̈), each (K, n): read once
    ws = _workspace(robot, along[0], opt)
    b = robot.damping
    scale = _critical_factor(ws, b, T, opt) / opt.margin
    limit = loop_limits(ws.m_min, b, T)
    k, fast = _fast_pole(ws, b, T, scale, limit, opt.schedule)
    lambda2 = fast / POLE_RATIO
    if opt.lambda1 is None:
        lambda1 = np.diag(np.minimum(fast / LAMBDA1_RATIO, opt.lambda1_max))
    else:
        lambda1 = np.array(opt.lambda1, float)
    torques = model_torque(robot, reference, times, along, 1.0 / lambda2)
    columns = {  # per-joint figures of JointGains, (n,) each
        "inertia_min": ws.m_min,
        "inertia_max": ws.m_max,
        "damping": b,
        "loop_limit": limit,
        "k": k,
        "fast_pole": fast,
        "lambda1": np.diag(lambda1),
        "lambda2": lambda2,
        **_sign_gain(robot, reference, torques, lambda2, opt),
    }
    joints = tuple(
        JointGains(joint=name, **{key: float(v[j]) for key, v in columns.items()})
        for j, name in enumerate(robot.joint_names)
    )
    return GainDesign(
        lambda1=lambda1,
        ks=k - 1.0,
        lambda2=lambda2,
        gamma1=columns["gamma1"],
        gain_margin=float(opt.margin),
        period=T,
        joints=joints,
        schedule=scale if opt.schedule else None,
        damping=b.copy(),
        inertia_abs_max=np.max(np.abs(ws.masses), axis=0),
        units=robot.units,
    )


def _fast_pole(ws: _Workspace, b, T: float, scale: float, limit, schedule: bool):
    """``(Ks + 1, ω)`` ``(n,)`` each: the gain and the sliding loop's slowest fast pole [1/s].

    The gain is the diagonal of ``c M / T`` at the lightest configuration where scheduled, else
    ``c`` times each joint's ``limit``; the pole is at most what a loop sampled every ``T``
    resolves, ``1 / 2T``.
    """
    if schedule:
        k = scale * ws.m_min / T
        fast = scale / T + np.min(b / ws.inertia, axis=0)
    else:
        k = scale * limit
        fast = (k + b) / ws.m_max
    return k, np.minimum(fast, 1.0 / (2.0 * T))


def _workspace(robot: Robot, q_along: np.ndarray, opt: GainOptions) -> _Workspace:
    """The mass matrices at ``opt.samples`` configurations drawn over the workspace."""
    lo, hi = workspace(q_along, robot, opt.start_range)
    configs = np.random.default_rng(opt.seed).uniform(lo, hi, size=(opt.samples, robot.nv))
    masses = [robot.mass_matrix(q) for q in configs]
    inertia = np.array([1.0 / np.diag(np.linalg.inv(M)) for M in masses])  # (K, n)
    m_max = np.max([np.diag(M) for M in masses], axis=0)
    return _Workspace(masses, inertia, inertia.min(axis=0), m_max)


def _critical_factor(ws: _Workspace, b: np.ndarray, T: float, opt: GainOptions) -> float:
    """``c*``: the factor of the gain at which the sampled loop first stops contracting.

    Scheduled, the gain is ``c M(q) / T``: the same sampled-loop bandwidth in every direction of
    joint space; constant, ``c`` times what each joint alone could take at its lightest
    configuration. Found by doubling, then 30 bisections.
    """
    B = np.diag(b)
    maps = [_step_map(M, B, T) for M in ws.masses]
    const = np.diag(loop_limits(ws.m_min, b, T))
    gains = [M / T for M in ws.masses] if opt.schedule else [const] * len(ws.masses)
    estimator = _estimator(opt.velocity, b.size)

    def contracts(c):
        return all(
            _radius(phi, gam, c * K, estimator) < 1.0
            for (phi, gam), K in zip(maps, gains, strict=True)
        )

    lo_c, hi_c = 0.0, 1.0
    while contracts(hi_c) and hi_c < 64:
        lo_c, hi_c = hi_c, 2.0 * hi_c
    for _ in range(30):  # bisection for the critical factor c*
        mid = 0.5 * (lo_c + hi_c)
        lo_c, hi_c = (mid, hi_c) if contracts(mid) else (lo_c, mid)
    return lo_c


def _estimator(velocity, n: int):
    """Each joint's velocity filter ``(A, B, C, D)``, or None where the velocity is measured."""
    if velocity is None:
        return None
    import scipy.signal  # 0.8 s to import: only where the velocity is estimated

    per_joint = velocity if isinstance(velocity, list) else [velocity] * n  # one, or one per joint
    return [scipy.signal.tf2ss(*_same_length(*tf)) for tf in per_joint]


def _sign_gain(robot: Robot, reference, torques, lambda2: np.ndarray, opt: GainOptions) -> dict:
    """``Γ1`` by (27) and the bounds it is met for, the effort checked; per-joint columns.

    ``torques`` is :func:`~armrl.control.reference_torque.model_torque`'s ``(f̂, df̂, coulomb,
    gravity)`` along the reference.
    """
    f_hat, df_hat, coulomb, gravity = torques
    n = robot.nv
    share = 1.0 if opt.feedforward == "none" else opt.model_error
    z1 = np.asarray(opt.zeta1, float) + share * f_hat + robot.friction_coulomb
    z2 = np.asarray(opt.zeta2, float) + share * df_hat
    rates = (np.asarray(opt.zeta2, float), np.zeros(n)) if opt.rates is None else opt.rates
    rate, rate2 = map(np.asarray, rates)  # what the sign term must outpace: d's rate, its own
    required = np.maximum(z1 + z2 / lambda2, rate + rate2 / lambda2)
    gamma1 = np.maximum(GAMMA1_MARGIN * required, 1e-9)
    needed = (1.0 + opt.model_error) * (f_hat + coulomb) + np.asarray(opt.zeta1, float)
    static = (1.0 + opt.model_error) * (gravity + coulomb)  # holding the arm up, by the model
    own = getattr(reference, "slower", None)
    advice = f"lower the disturbance or {own}" if isinstance(own, str) else ADVICE
    check_effort(robot, needed, (gravity, static), opt.model_error, 'gains = "auto"', advice)
    return {
        "zeta1": z1,
        "zeta2": z2,
        "rate": rate,
        "rate2": rate2,
        "gamma1": gamma1,
        "gamma1_required": required,
        "torque_needed": needed,
        "effort": robot.effort,
    }
