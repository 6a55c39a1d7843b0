"""The compiled step's state: the arrays :func:`~armrl.control.step_kernel.control_step` reads.

:func:`new_state` lays them out for a :class:`~armrl.control.controller_config.ControllerConfig`;
:class:`StepState` names them, in the order the step takes them after ``(t, q, dq, M, C)``
(``control_step(t, q, dq, M, C, *state)``). The rows inside each array are named by the IntEnums
of :mod:`armrl.control.step_kernel` and :mod:`armrl.control.safety_kernel`. RISE's and the
learner's arrays are their own (shared, not copied).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from armrl.control import safety_kernel as guard_rows
from armrl.control import step_kernel as sk
from armrl.control.actor_critic import ActorCritic
from armrl.control.basis.base import EXTERNAL
from armrl.control.controller_config import ControllerConfig
from armrl.control.controller_settings import cost_weight
from armrl.control.learning_kernel import factor_norms
from armrl.control.reference import Sinusoid
from armrl.control.rise import Rise
from armrl.control.step_kernel import Joint, Mat, PerState, Scalar


class StepState(NamedTuple):
    """The compiled step's arrays by name (``n`` joints, ``N`` basis functions).

    Attributes:
        joint: per-joint rows :class:`~armrl.control.step_kernel.Joint` ``(JOINT_ROWS, n)``.
        mats: ``λ1`` and ``Rf`` (``R⁻¹ = Rf Rfᵀ``), ``(2, n, n)``.
        Q: the cost weight ``(2n, 2n)``.
        probe: the probe's frequencies [rad/s], then each joint's phases [rad], ``(1 + n, m)``.
        scalars: settings and counters :class:`~armrl.control.step_kernel.Scalar` ``(SCALARS,)``.
        rise_coeffs, rise_state: RISE's gains and state, ``(3, n)`` each
            (:class:`~armrl.control.rise.Rise`'s arrays).
        g, rate: ``∂ψ/∂s`` ``(N, n)`` and ``dψ/dt`` ``(N,)`` at the measured state.
        pairs: ``(2, N)`` indices into ``x = [e, s]`` of a pair basis (``(2, 0)``: none).
        phi, Ft, pa: the Bellman terms of the measured state (row 0) and of the extrapolation
            states (rows 1..): ``(K, N)``, ``(K, n, N)`` (the factors of ``G``, transposed),
            ``(K, N)``.
        per_state: rows :class:`~armrl.control.step_kernel.PerState` ``(5, K)``.
        windows: ``(W, B)`` the rows each step uses, in turn.
        turn: ``(W,)`` the worst relative Bellman error of each window when last used.
        weights, gammas, law, stats: the learner's arrays
            (:class:`~armrl.control.actor_critic.ActorCritic`).
    """

    joint: np.ndarray
    mats: np.ndarray
    Q: np.ndarray
    probe: np.ndarray
    scalars: np.ndarray
    rise_coeffs: np.ndarray
    rise_state: np.ndarray
    g: np.ndarray
    rate: np.ndarray
    pairs: np.ndarray
    phi: np.ndarray
    Ft: np.ndarray
    pa: np.ndarray
    per_state: np.ndarray
    windows: np.ndarray
    turn: np.ndarray
    weights: np.ndarray
    gammas: np.ndarray
    law: np.ndarray
    stats: np.ndarray

    @property
    def guard(self) -> np.ndarray:
        """The brake's and the watchdog's rows of ``joint`` (a view, rows of ``safety_kernel``)."""
        return self.joint[Joint.GUARD :]


def new_state(
    config: ControllerConfig, rise: Rise, learner: ActorCritic, sinusoid: Sinusoid | None
) -> StepState:
    """The step's arrays for ``config``, RISE's and the learner's shared.

    ``sinusoid``: the reference the step evaluates itself, or None (the caller fills the
    reference rows each step). The settings (``learn`` … ``deploy_tolerance``), the torque limit,
    the brake and the watchdog are left off: the controller writes them.
    """
    n, N = config.robot.nv, config.basis.size
    k, b = config.extrapolation_count, config.batch_size
    code, pairs, weighted = getattr(config.basis, "compiled", (EXTERNAL, None, False))
    phi, Ft, pa, per_state = _bellman_rows(config, learner, N, n)
    mats = np.zeros((2, n, n))
    mats[Mat.LAMBDA1] = config.lambda1
    mats[Mat.R_FACTOR] = np.linalg.cholesky(config.R_inv)
    rows = window_rows(k, b)
    return StepState(
        joint=_joint_rows(n, sinusoid),
        mats=mats,
        Q=cost_weight(config.Q, n),  # a copy: setting the controller's ``Q`` writes it in place
        probe=_probe_rows(config.probe, n),
        scalars=_scalars(config, code, weighted, sinusoid is not None),
        rise_coeffs=rise.coeffs,
        rise_state=rise.state,
        g=np.zeros((N, n)),
        rate=np.zeros(N),
        pairs=np.zeros((2, 0), np.int64) if pairs is None else pairs,
        phi=phi,
        Ft=Ft,
        pa=pa,
        per_state=per_state,
        windows=rows,
        turn=np.full(rows.shape[0], np.inf),  # the worst error of each window when last used
        weights=learner.weights,
        gammas=learner.gammas,
        law=learner.law,
        stats=learner.stats,
    )


def window_rows(k: int, b: int) -> np.ndarray:
    """The rows each step uses, in turn, ``(W, 1 + b)`` (``(1, 1)`` for ``k = 0``).

    Row 0 is the measured state; window ``m`` adds the extrapolation rows ``1 + (m b + j) mod k``,
    ``j < b``, so that the ``W = k / gcd(k, b)`` windows take every one of the ``k`` in turn.
    """
    count = max(1, k // np.gcd(k, b)) if k else 1
    return np.array(
        [[0] + [1 + (m * b + j) % k for j in range(b if k else 0)] for m in range(count)],
        dtype=np.int64,
    )


def _joint_rows(n: int, sinusoid: Sinusoid | None) -> np.ndarray:
    """``(JOINT_ROWS, n)``: zeros, a sinusoid's parameters, no effort limit, no reading yet."""
    joint = np.zeros((sk.JOINT_ROWS, n))
    if sinusoid is not None:
        rows = (sinusoid.amplitude, sinusoid.frequency, sinusoid.phase, sinusoid.offset)
        joint[Joint.AMPLITUDE : Joint.OFFSET + 1] = rows
    guard = joint[Joint.GUARD :]
    guard[guard_rows.EFFORT] = np.inf
    guard[guard_rows.Q_GOOD] = np.nan
    return joint


def _probe_rows(probe, n: int) -> np.ndarray:
    """``(1 + n, m)``: the probe's frequencies [rad/s], then each joint's phases [rad]."""
    freqs = np.zeros(0) if probe is None else probe.frequencies
    phases = np.zeros((n, 0)) if probe is None else probe.phases
    return np.vstack([freqs[None, :], phases])


def _scalars(config: ControllerConfig, code: int, weighted: bool, sinusoid: bool) -> np.ndarray:
    """``(SCALARS,)``: the clock, the schedule, the probe, the basis and the reference's kind."""
    sc = np.zeros(sk.SCALARS)
    sc[Scalar.PERIOD] = config.period
    sc[Scalar.NOMINAL], sc[Scalar.T_LAST] = config.period, np.nan
    sc[Scalar.SCHEDULE] = 0.0 if config.gain_schedule is None else config.gain_schedule
    probe = config.probe
    on = probe is not None and probe.config.amplitude != 0.0
    sc[Scalar.PROBE_AMPLITUDE] = probe.config.amplitude if on else 0.0
    sc[Scalar.PROBE_UNTIL] = probe.config.until if on else -np.inf
    sc[Scalar.BASIS], sc[Scalar.WEIGHTED] = code, weighted
    if sinusoid:
        sc[Scalar.SINUSOID] = 1.0
        sc[Scalar.BLEND_START] = np.nan
    return sc


def _bellman_rows(config: ControllerConfig, learner: ActorCritic, N: int, n: int):
    """``(phi, Ft, pa, per_state)``: row 0 for the measured state, rows 1.. the fixed states."""
    terms, k = config.extrapolation, config.extrapolation_count
    phi = np.zeros((k + 1, N))
    Ft = np.zeros((k + 1, n, N))  # the factors of G, transposed
    pa = np.zeros((k + 1, N))
    per_state = np.zeros((5, k + 1))
    per_state[PerState.W_CRITIC] = 1.0
    per_state[PerState.W_ACTOR] = 1.0
    if terms is not None:
        phi[1:], pa[1:] = terms.phi, terms.pa
        Ft[1:] = terms.F.transpose(0, 2, 1)
        per_state[PerState.R_COST, 1:] = terms.r
        per_state[PerState.PB, 1:] = terms.pb
        per_state[PerState.W_CRITIC, 1:] = learner.gains.extrapolation_weight / config.batch_size
        per_state[PerState.W_ACTOR] = per_state[PerState.W_CRITIC]
        per_state[PerState.W_ACTOR, 0] = 0.0
    factor_norms(Ft, learner.scale, per_state[PerState.NORM])  # row 0: at each step
    return phi, Ft, pa, per_state
