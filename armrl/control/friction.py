"""Friction identified online: the model feedforward with Coulomb and viscous friction it learns.

The URDF's ``<dynamics friction damping>`` is a starting guess; a real joint's friction is
another (temperature, load, wear, a placeholder URDF). With ``feedforward = "identify"`` the
model's feedforward ``f̂`` carries, per joint, ``f̂_F = c_j tanh(q̇_ref/v_s) + b_j q̇_ref``: the
friction at the reference (desired compensation: the measured velocity never feeds back through
the torque) with a smooth sign, and parameters ``(c_j, b_j)`` identified while the arm tracks.

The data are the torque the controller applied beyond the rigid-body feedforward: what friction
and the rest (model error, disturbance, ``M ṡ``) took. Per joint it is regressed on
``(tanh(q̇/v_s), q̇, 1)`` at the *measured* velocity, by recursive least squares with slow
exponential forgetting; the constant absorbs a slowly varying rest (gravity error, a
disturbance's mean) and is not fed forward. The estimates are projected onto ``[0, bound]``.
A sample is used only where the joint moves (a joint at rest takes any friction up to its
level, and the Stribeck regime lies below a few hundredths of a rad/s) and after the initial
transient. Two choices were measured against the alternatives: the regressor at the reference
velocity, or RISE's estimate as the data, left the last wrist's Coulomb friction 20-30 % low
(the torque lags the jump at each reversal); high-passing the data to reject the disturbance
split that jump wherever the joint sticks through a reversal.

The identifier runs once per control step in one compiled call, on the buffers of the previous
step (:meth:`IdentifyingFeedforward.bind`); what it found is reported in the summary.
"""

from __future__ import annotations

import numba
import numpy as np

from armrl.control.feedforward import ModelFeedforward
from armrl.control.step_kernel import Joint
from armrl.core.kernel_cache import drop_stale
from armrl.robot.model import Robot

PARAMETERS = 3  # per joint: Coulomb [N m], viscous [N m s/rad], and a constant [N m]
# Rows of the identifier's state ``(STATE_ROWS, n)``: the last reference velocity [rad/s].
V_REF = 0
STATE_ROWS = 1
# Entries of ``settings``: v_s [rad/s], the largest trace of a covariance forgetting may reach,
# the slowest speed a sample is used at [rad/s], the time [s] run so far (counted here), the
# time before which no sample is used [s], whether a previous step's data exist, and the largest
# velocity error a sample may have, relative to the reference velocity.
SMOOTHING, CAP, SLOWEST, CLOCK, START, STARTED, SLIP = range(7)
SETTINGS = 7
SPREAD = 0.05  # the prior's spread of each joint's Coulomb friction [fraction of effort]
NOISE = 0.01  # the data's noise per sample [fraction of effort]


class IdentifyingFeedforward(ModelFeedforward):
    """``f̂`` of the controller's model with friction identified online, ``(n,)`` [N m].

    Args:
        robot: the controller's model (its URDF friction is the starting guess).
        start: the time [s] from the first step before which no sample is used: the initial
            transient (the reference's blend from the measured start), where the torque is
            mostly ``M ṡ``, not friction.
        bound_fraction: the projection's bound on each joint's Coulomb friction, as a fraction
            of its effort limit (its largest gravity torque where it states none; on its viscous
            friction, per rad/s); never below twice the URDF's figures.
        smoothing: ``v_s`` of the smooth sign ``tanh(q̇ / v_s)`` [rad/s].
        memory: time constant of the forgetting [s].
        slowest: the slowest speed a sample is used at [rad/s]: below it a joint sticks or
            is in its Stribeck regime.
        slip: the largest ``|q̇ - q̇_ref| / |q̇_ref|`` a sample may have: a joint that does not
            move with its reference (breaking away, slipping, catching up) has a torque that is
            mostly ``M ṡ``, not friction.
    """

    def __init__(
        self,
        robot: Robot,
        start: float = 3.0,
        bound_fraction: float = 0.25,
        smoothing: float = 0.01,
        memory: float = 60.0,
        slowest: float = 0.03,
        slip: float = 0.2,
    ):
        super().__init__(robot)
        n = robot.nv
        self.smoothing = smoothing  # [rad/s]
        self.memory = memory  # [s]
        self.theta = np.zeros((PARAMETERS, n))  # rows: Coulomb, viscous, constant
        self.theta[0], self.theta[1] = robot.friction_coulomb, robot.damping
        self.model_friction = self.theta[:2].copy()  # the URDF's, ``(2, n)``
        self.bounds = np.zeros((2, PARAMETERS, n))  # low, high
        high = self.bounds[1]
        effort = robot.effort_scale()  # where no limit is stated, the joint's gravity load
        high[0] = np.maximum(bound_fraction * effort, 2.0 * robot.friction_coulomb)
        high[1] = np.maximum(bound_fraction * effort, 2.0 * robot.damping)
        self.bounds[0, 2], high[2] = -np.inf, np.inf  # the constant is not friction
        # covariances per squared sample noise (NOISE of effort): the prior's spreads are
        # SPREAD of effort for Coulomb and viscous (per rad/s), ten times that for the
        # constant: until a joint reverses, its Coulomb friction and the constant are one
        # (``tanh = ±1``), and the level then goes to the constant
        self.cov = np.zeros((n, PARAMETERS, PARAMETERS))
        self.cov[:] = np.diag([1.0, 1.0, 100.0]) * (SPREAD / NOISE) ** 2
        self.state = np.zeros((STATE_ROWS, n))
        self.settings = np.zeros(SETTINGS)
        self.settings[SMOOTHING], self.settings[START] = smoothing, start
        self.settings[CAP] = np.trace(self.cov[0])
        self.settings[SLOWEST] = slowest  # [rad/s]
        self.settings[SLIP] = slip
        self._joint, self._period, self._lambda1 = None, np.zeros(1), np.zeros((n, n))

    def bind(self, joint: np.ndarray, period: np.ndarray, lambda1: np.ndarray) -> None:
        """Read a controller's buffers: its step's rows ``joint``, its period ``(1,)``, ``λ1``.

        Unbound (as built), the friction stays the URDF's.
        """
        self._joint, self._period, self._lambda1 = joint, period, lambda1

    def __call__(self, q_ref: np.ndarray, dq_ref: np.ndarray, ddq_ref: np.ndarray) -> np.ndarray:
        """The torque the reference needs by the model and the identified friction, ``(n,)``."""
        tau = self._rigid(q_ref, dq_ref, ddq_ref)
        if self._joint is None:
            friction_into(tau, dq_ref, self.theta, self.smoothing)
            return tau
        identify_into(
            tau, dq_ref, self._joint, self._lambda1, self.theta, self.cov, self.state,
            self.bounds, self.settings, self._period[0], self.memory,
        )  # fmt: skip
        return tau

    def report(self) -> dict:
        """The identified friction per joint (for the summary)."""
        return {
            "coulomb_Nm": [float(v) for v in self.theta[0]],
            "viscous_Nms_per_rad": [float(v) for v in self.theta[1]],
            "model_coulomb_Nm": [float(v) for v in self.model_friction[0]],
            "model_viscous_Nms_per_rad": [float(v) for v in self.model_friction[1]],
            "bound_coulomb_Nm": [float(v) for v in self.bounds[1, 0]],
            "smoothing_rad_per_s": self.smoothing,
            "memory_s": self.memory,
            "identified_s": float(max(self.settings[CLOCK] - self.settings[START], 0.0)),
        }


@numba.njit(cache=True)
def friction_into(tau, dq_ref, theta, smoothing):
    """``tau += c tanh(q̇_ref / v_s) + b q̇_ref`` in place."""
    for j in range(tau.size):
        tau[j] += theta[0, j] * np.tanh(dq_ref[j] / smoothing) + theta[1, j] * dq_ref[j]


# A compiled kernel (Numba), exempt from the complexity rule as the kernel modules are: one flat
# loop over the joints and the recursive least squares' loops, which Numba compiles into one
# function. Its exemption is its own (this noqa), not the file's: the class above is Python.
@numba.njit(cache=True)
def identify_into(tau, dq_ref, joint, lambda1, theta, cov, state, bounds, settings, period, memory):  # noqa: C901
    """One step of the identification, then :func:`friction_into`.

    The sample is the previous step's: the torque it applied beyond the rigid-body
    feedforward, ``z = τ - f̂ + Y(q̇_ref) θ`` (what friction and the rest took), against the
    regressor ``(tanh(q̇/v_s), q̇, 1)`` at the velocity measured then, ``q̇ = q̇_ref - s + λ1 e``.
    A joint slower than ``settings[SLOWEST]`` (at rest, its friction anything up to its level)
    or off its reference velocity by more than ``settings[SLIP]`` of it gives no sample; neither
    does any before ``settings[START]``.

    Args:
        tau: the rigid-body feedforward ``(n,)`` [N m], completed here.
        dq_ref: this step's reference velocity ``(n,)`` [rad/s].
        joint: the controller step's rows (:mod:`armrl.control.step_kernel`), the previous
            step's ``E``, ``S``, ``FEEDFORWARD``, ``TAU``.
        lambda1: ``λ1`` ``(n, n)``.
        theta: the parameters ``(3, n)``: Coulomb [N m], viscous [N m s/rad], a constant [N m].
        cov: their covariances ``(n, 3, 3)`` (per squared sample noise).
        state: ``(STATE_ROWS, n)``, the previous reference velocity.
        bounds: the projection's lower and upper bounds ``(2, 3, n)``.
        settings: ``(SETTINGS,)``, see the module's names.
        period: the step [s].
        memory: the forgetting's time constant [s].
    """
    m, n = theta.shape
    smoothing = settings[SMOOTHING]
    forget = 1.0 - period / memory
    use = settings[STARTED] != 0.0 and settings[CLOCK] >= settings[START]
    e, s = joint[Joint.E], joint[Joint.S]
    y = np.zeros(m)
    py = np.zeros(m)
    for j in range(n if use else 0):
        v_ref = state[V_REF, j]
        v = v_ref - s[j]
        for b in range(n):
            v += lambda1[j, b] * e[b]
        if abs(v) < settings[SLOWEST] or abs(v - v_ref) > settings[SLIP] * abs(v_ref):
            continue  # at rest, or not moving with the reference: sticking, slipping, catching up
        y[0], y[1], y[2] = np.tanh(v / smoothing), v, 1.0
        r = joint[Joint.TAU, j] - joint[Joint.FEEDFORWARD, j]  # z - Y(q̇) θ
        r += theta[0, j] * (np.tanh(v_ref / smoothing) - y[0]) + theta[1, j] * (v_ref - v)
        r -= theta[2, j]
        p = cov[j]
        den = forget
        for a in range(m):
            acc = 0.0
            for b in range(m):
                acc += p[a, b] * y[b]
            py[a] = acc
            den += y[a] * acc
        for a in range(m):
            value = theta[a, j] + py[a] / den * r
            theta[a, j] = min(max(value, bounds[0, a, j]), bounds[1, a, j])
        trace = 0.0
        for a in range(m):
            for b in range(m):
                p[a, b] -= py[a] * py[b] / den
            trace += p[a, a]
        if trace < settings[CAP] * forget:  # forget only while the data keep it small
            for a in range(m):
                for b in range(m):
                    p[a, b] /= forget
    if settings[STARTED] != 0.0:
        settings[CLOCK] += period
    settings[STARTED] = 1.0
    state[V_REF] = dq_ref
    friction_into(tau, dq_ref, theta, smoothing)


drop_stale(__name__)  # the cache flushed where a file compiled into a kernel here changed
