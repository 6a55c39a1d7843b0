"""The controller's step as one compiled call: sliding variable, RISE, basis, actor, learning.

:class:`~armrl.control.adp_rise.AdpRiseController` keeps its state in a few arrays with
named rows (the indices below) and hands them to :func:`control_step` with the measured state,
the reference and Pinocchio's ``M``, ``C``. Everything else a step does happens here, in one
crossing from Python: at 1 kHz the overhead of a few dozen small NumPy calls would cost more than
the arithmetic.
"""

from __future__ import annotations

from enum import IntEnum

import numba
import numpy as np

from armrl.control.basis.base import PAIRS, PAPER
from armrl.control.basis.pairs import pair_terms
from armrl.control.basis.paper import paper_terms
from armrl.control.joint_limits import brake
from armrl.control.learning_kernel import FAST, bellman_errors, factor_norms, learn_step
from armrl.control.reference import blend_into, sinusoid_into
from armrl.control.rise import rise_step
from armrl.control.safety_kernel import (
    BAD_MEASUREMENT,
    BRAKE_ROWS,
    EFFORT,
    GUARD_ROWS,
    SATURATED,
    SNAPSHOT,
    SOUND,
    learning_code,
    measurement,
    settle,
)
from armrl.core.kernel_cache import drop_stale


class Joint(IntEnum):
    """Rows of the per-joint array ``joint`` ``(JOINT_ROWS, n)``: inputs, then a step's outputs.

    ``E`` … ``TAU`` are read by ``controller.last``; ``AMPLITUDE`` … ``BLEND_V`` are a sinusoidal
    reference's and its blended start; from ``GUARD`` on, the brake's and the watchdog's rows
    (:mod:`~armrl.control.safety_kernel` names them). Numba reads a member as the constant it is:
    the compiled step is the same as with bare ints.
    """

    Q_REF, DQ_REF, DDQ_REF, FEEDFORWARD, LIMIT = 0, 1, 2, 3, 4
    E, S, EPS_HAT, U_ACTOR, U, TAU = 5, 6, 7, 8, 9, 10
    AMPLITUDE, FREQUENCY, PHASE, OFFSET, BLEND_Q, BLEND_V = 11, 12, 13, 14, 15, 16
    GUARD = 17


JOINT_ROWS = Joint.GUARD + GUARD_ROWS


class Mat(IntEnum):
    """Rows of ``mats`` ``(2, n, n)``: ``λ1`` and a factor ``Rf`` of ``R⁻¹ = Rf Rfᵀ``."""

    LAMBDA1, R_FACTOR = 0, 1


class Scalar(IntEnum):
    """Entries of ``scalars`` ``(SCALARS,)``: settings, then what the steps so far did.

    The clock: ``T_LAST`` the last sample's time [s] (NaN: none yet), ``NOMINAL`` the nominal
    period [s] (``PERIOD`` is the step the laws advance by); the watchdog's settings (on, checking
    the learning, the squared weight limit, when its next copy of the weights is due [s]); the
    brake's (on, ``c``).
    """

    PERIOD, HALF_E, HALF_S, DEPLOY_TOLERANCE, ACTOR, LEARN, SCHEDULE = range(7)
    PROBE_AMPLITUDE, PROBE_UNTIL, BASIS, WEIGHTED = range(7, 11)
    SINUSOID, BLEND_START, BLEND_DURATION = range(11, 14)
    DELTA, CLIPPED, DEPLOYED_AT, STEPS = range(14, 18)
    T_LAST, NOMINAL, WATCH, CHECK_LEARNING, WEIGHT_LIMIT2, NEXT_COPY = range(18, 24)
    BRAKE_ON, BRAKE_SCHEDULE = 24, 25


SCALARS = len(Scalar)


class PerState(IntEnum):
    """Rows of the per-state array ``per_state`` ``(5, K)``."""

    R_COST, W_CRITIC, W_ACTOR, PB, NORM = 0, 1, 2, 3, 4


@numba.njit(cache=True)
def _inverse(M):
    """``M⁻¹`` of the mass matrix ``(n, n)`` by Gauss–Jordan elimination with partial pivoting.

    Written out: for the few joints of an arm LAPACK's call costs more than the arithmetic.
    """
    n = M.shape[0]
    a = M.copy()
    inv = np.eye(n)
    for c in range(n):
        p = c
        for i in range(c + 1, n):
            if abs(a[i, c]) > abs(a[p, c]):
                p = i
        if p != c:
            for j in range(n):
                a[c, j], a[p, j] = a[p, j], a[c, j]
                inv[c, j], inv[p, j] = inv[p, j], inv[c, j]
        pivot = 1.0 / a[c, c]
        for j in range(n):
            a[c, j] *= pivot
            inv[c, j] *= pivot
        for i in range(n):
            if i != c:
                f = a[i, c]
                if f != 0.0:
                    for j in range(n):
                        a[i, j] -= f * a[c, j]
                        inv[i, j] -= f * inv[c, j]
    return inv


@numba.njit(cache=True, fastmath=FAST)
def _measured_row(g, rate, M_inv, mats, Q, e, s, Wa, phi, Ft, pa, per_state, inside):
    """Write the Bellman terms of the measured state into row 0; return the actor's input.

    With ``g = ∂ψ/∂s`` ``(N, n)``: ``D = g M⁻¹``, ``F_0 = D Rf`` (``G_0 = F_0 F_0ᵀ``; stored
    transposed in ``Ft[0]``), ``Φ_0 = rate``, ``r_0 = ½ xᵀ Q x`` with ``x = [e, s]`` and
    ``û = -R⁻¹ Dᵀ Ŵa = -Rf F_0ᵀ Ŵa``. The state's weight is 1 while it lies inside the trust
    region (``inside``), else 0. The projection terms are ``pa_0 = D R⁻¹ s``, ``pb_0 = sᵀ R⁻¹ s``.
    """
    N, n = g.shape
    rf = mats[Mat.R_FACTOR]
    D = np.zeros((N, n))
    for i in range(N):
        for b in range(n):
            gib = g[i, b]
            for a in range(n):
                D[i, a] += gib * M_inv[b, a]
    f0 = Ft[0]
    phi[0, :] = rate
    for a in range(n):
        for i in range(N):
            acc = 0.0
            for b in range(n):
                acc += D[i, b] * rf[b, a]
            f0[a, i] = acc
    m = 2 * n
    acc = 0.0
    for i in range(m):
        xi = e[i] if i < n else s[i - n]
        for j in range(m):
            xj = e[j] if j < n else s[j - n]
            acc += xi * Q[i, j] * xj
    per_state[PerState.R_COST, 0] = 0.5 * acc
    per_state[PerState.W_CRITIC, 0] = 1.0 if inside else 0.0
    rs = np.zeros(n)  # Rfᵀ s
    for a in range(n):
        for b in range(n):
            rs[a] += rf[b, a] * s[b]
    per_state[PerState.PB, 0] = np.dot(rs, rs)
    fw = np.zeros(n)  # F_0ᵀ Ŵa
    pa[0, :] = 0.0
    for a in range(n):
        for i in range(N):
            fw[a] += f0[a, i] * Wa[i]
            pa[0, i] += f0[a, i] * rs[a]
    u = np.zeros(n)
    for b in range(n):
        for a in range(n):
            u[b] -= rf[b, a] * fw[a]
    return u


@numba.njit(cache=True)
def control_step(  # noqa: D417
    t, q, dq, M, C, joint, mats, Q, probe, scalars, coeffs, state,
    g, rate, pairs, phi, Ft, pa, per_state, windows, turn, weights, gammas, gains, stats,
):  # fmt: skip
    """One controller step at time ``t`` [s]; the torque is left in ``joint[Joint.TAU]``.

    The laws advance by the time since the last sample where it lies within ``(0, 10 T]``,
    else by the period ``T``. The torque is ``ε̂ - u``, the joint-limit brake added, clipped to
    ``joint[Joint.LIMIT]`` with RISE's integral held on the clipped joints. With the watchdog on
    (``scalars[Scalar.WATCH]``), a non-finite measurement ends the step before anything changes,
    and learning gone wrong or a non-finite torque before the torque is settled.

    Returns:
        a code of :mod:`armrl.control.safety_kernel`: ``SOUND`` or ``SATURATED`` (plus
        ``SNAPSHOT`` where the watchdog's copy of the weights is due) where the torque is to
        be sent, else what the watchdog must repair.

    Args:
        t: time [s].
        q, dq: measured joint state ``(n,)``.
        M, C: the controller model's mass and Coriolis matrices at ``(q, q̇)``, ``(n, n)``.
        joint: per-joint rows (:class:`Joint`), ``(JOINT_ROWS, n)``; the reference rows are
            computed here for a sinusoid (``scalars[Scalar.SINUSOID]``, its parameters in the
            rows ``Joint.AMPLITUDE`` …, a blend in ``Joint.BLEND_Q``, ``Joint.BLEND_V``) and
            filled by the caller otherwise, as is ``Joint.FEEDFORWARD`` where used.
        mats: ``(2, n, n)``: ``λ1``, ``Rf``.
        Q: cost weight ``(2n, 2n)``.
        probe: ``(1 + n, m)``: the probe's frequencies [rad/s], then each joint's phases [rad].
        scalars: settings and counters (:class:`Scalar`).
        coeffs, state: RISE's gains and state, ``(3, n)`` each.
        g, rate: ``∂ψ/∂s`` ``(N, n)`` and ``dψ/dt`` ``(N,)`` at the measured state: computed
            here for a compiled basis (``scalars[Scalar.BASIS]``), given by the caller otherwise.
        pairs: ``(2, N)`` indices into ``x = [e, s]`` of a pair basis.
        phi, Ft, pa, per_state: the Bellman terms (``Ft`` the factors of ``G`` transposed,
            ``(K, n, N)``) of row 0 (the measured state, written here) and of the
            extrapolation states (rows 1..).
        windows: ``(W, B)`` the rows each step uses, in turn.
        turn: ``(W,)`` the worst relative Bellman error of each window when last used.
        weights, gammas, gains, stats: the learner's (:class:`ActorCritic`; resets and the
            last worst error are counted in ``stats``).
    """
    n = q.size
    watch = scalars[Scalar.WATCH] != 0.0
    guard = joint[Joint.GUARD :]
    if watch and not measurement(q, dq, guard, state):
        return BAD_MEASUREMENT
    dt = nominal = scalars[Scalar.NOMINAL]
    elapsed = t - scalars[Scalar.T_LAST]  # NaN before the first sample
    if 0.0 < elapsed <= 10.0 * nominal and abs(elapsed - nominal) > 1e-9 * nominal:
        dt = elapsed
    scalars[Scalar.PERIOD] = dt
    scalars[Scalar.T_LAST] = t
    if scalars[Scalar.SINUSOID] != 0.0:  # the reference is computed here (else: by the caller)
        ref = joint[Joint.Q_REF : Joint.DDQ_REF + 1]
        sinusoid_into(
            t,
            joint[Joint.AMPLITUDE],
            joint[Joint.FREQUENCY],
            joint[Joint.PHASE],
            joint[Joint.OFFSET],
            ref,
        )
        t0, span = scalars[Scalar.BLEND_START], scalars[Scalar.BLEND_DURATION]
        if not np.isnan(t0) and t - t0 < span:
            blend_into(t, t0, span, joint[Joint.BLEND_Q], joint[Joint.BLEND_V], ref)
    q_ref, dq_ref = joint[Joint.Q_REF], joint[Joint.DQ_REF]
    e, s, eps_hat = joint[Joint.E], joint[Joint.S], joint[Joint.EPS_HAT]
    u_actor, u, tau = joint[Joint.U_ACTOR], joint[Joint.U], joint[Joint.TAU]
    lam = mats[Mat.LAMBDA1]
    lam_e = np.zeros(n)
    for i in range(n):
        e[i] = q_ref[i] - q[i]
    for i in range(n):
        for j in range(n):
            lam_e[i] += lam[i, j] * e[j]
        s[i] = dq_ref[i] - dq[i] + lam_e[i]
    M_inv = _inverse(M)
    rise_step(s, coeffs, state, scalars[Scalar.PERIOD], scalars[Scalar.SCHEDULE], M, eps_hat)

    de = s - lam_e  # ė along the nominal system, and ṡ without input: -M⁻¹ C s
    cs = np.zeros(n)
    for i in range(n):
        for j in range(n):
            cs[i] += C[i, j] * s[j]
    ds = np.zeros(n)
    for i in range(n):
        for j in range(n):
            ds[i] -= M_inv[i, j] * cs[j]
    kind = scalars[Scalar.BASIS]
    if kind == PAPER:
        paper_terms(e, s, q, dq, de, ds, g, rate)
    elif kind == PAIRS:
        pair_terms(e, s, de, ds, M, C, pairs, scalars[Scalar.WEIGHTED] != 0.0, g, rate)
    # EXTERNAL: g and rate were filled by the caller
    inside = True
    for i in range(n):
        if abs(e[i]) > scalars[Scalar.HALF_E] or abs(s[i]) > scalars[Scalar.HALF_S]:
            inside = False
    Wc, Wa = weights[0], weights[1]
    u_actor[:] = _measured_row(g, rate, M_inv, mats, Q, e, s, Wa, phi, Ft, pa, per_state, inside)
    if gains[2] > 0.0:  # ka1: the actor's gradient term, whose matrix these norms bound
        factor_norms(Ft[:1], weights[2], per_state[PerState.NORM, :1])
    if per_state.shape[1] == 1:  # no extrapolation: the actor's term uses the measured state
        per_state[PerState.W_ACTOR, 0] = per_state[PerState.W_CRITIC, 0]
    if scalars[Scalar.ACTOR] == 0.0:
        u_actor[:] = 0.0

    window = int(scalars[Scalar.STEPS]) % windows.shape[0]
    rows = windows[window]
    scalars[Scalar.STEPS] += 1.0
    r, pb = per_state[PerState.R_COST], per_state[PerState.PB]
    if scalars[Scalar.LEARN] != 0.0:
        delta0, reset, worst = learn_step(
            phi, Ft, r, per_state[PerState.W_CRITIC], per_state[PerState.W_ACTOR], rows, pa, pb,
            per_state[PerState.NORM], weights, gammas, gains, scalars[Scalar.PERIOD],
        )  # fmt: skip
        stats[0] += 1.0 if reset else 0.0
    else:  # frozen weights: the same errors, without the step
        _, delta, rest = bellman_errors(phi, Ft, r, Wc, Wa, rows)
        delta0 = delta[0]
        worst = 0.0
        for k in range(1, rows.size):
            worst = max(worst, abs(delta[k]) / max(rest[k], 1e-300))
    scalars[Scalar.DELTA] = delta0
    stats[1] = worst
    turn[window] = worst
    if scalars[Scalar.DEPLOY_TOLERANCE] < np.inf and scalars[Scalar.ACTOR] != 0.0:
        if np.max(turn) > scalars[Scalar.DEPLOY_TOLERANCE]:
            u_actor[:] = 0.0
        elif np.isnan(scalars[Scalar.DEPLOYED_AT]):
            scalars[Scalar.DEPLOYED_AT] = t

    u[:] = u_actor
    amplitude = scalars[Scalar.PROBE_AMPLITUDE]
    if t < scalars[Scalar.PROBE_UNTIL] and probe.shape[1] > 0 and amplitude != 0.0:
        for j in range(n):
            acc = 0.0
            for k in range(probe.shape[1]):
                acc += np.sin(probe[0, k] * t + probe[1 + j, k]) * amplitude
            u[j] += acc
    for j in range(n):  # with feedforward the estimate of f + d is f̂ + ε̂ (else the row is 0)
        eps_hat[j] += joint[Joint.FEEDFORWARD, j]
        tau[j] = eps_hat[j] - u[j]
    if watch and scalars[Scalar.CHECK_LEARNING] != 0.0:
        code = learning_code(
            weights[0], weights[1], u_actor, guard[EFFORT], scalars[Scalar.WEIGHT_LIMIT2]
        )
        if code != SOUND:
            return code
    return settle_torque(t, q, dq, M, joint, state, scalars)


@numba.njit(cache=True)
def settle_torque(t, q, dq, M, joint, state, scalars):
    """The brake added to ``joint[Joint.TAU]``, then the clip (:func:`control_step`); its code."""
    tau, guard = joint[Joint.TAU], joint[Joint.GUARD :]
    if scalars[Scalar.BRAKE_ON] != 0.0:
        brake(q, dq, M, tau, guard[:BRAKE_ROWS], scalars[Scalar.BRAKE_SCHEDULE])
    watch = scalars[Scalar.WATCH] != 0.0
    code = settle(tau, joint[Joint.LIMIT], state, guard, watch)
    if code == SATURATED:
        scalars[Scalar.CLIPPED] += 1.0
    if watch and code <= SATURATED and t >= scalars[Scalar.NEXT_COPY]:
        code += SNAPSHOT
    return code


drop_stale(__name__)  # the cache flushed where a file compiled into a kernel here changed
