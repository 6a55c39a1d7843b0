"""What the reference a run follows asks of the arm, checked before the run.

Three checks on the reference the controller will follow (its blend from the initial state
included, held inside the joint limits where ``controller.joint_limits`` holds it), each per
joint, against the controller's model:

- **position**: ``q_ref`` against each joint's limits (the URDF's ``lower`` and ``upper``; none
  for a continuous joint, or where they are equal, which URDFs use for "not stated");
- **velocity**: ``|q̇_ref|`` against each joint's velocity limit
  (:mod:`armrl.control.velocity_check`);
- **effort**: the torque the reference needs, the model's inverse dynamics along it,
  ``τ_ref = M(q_ref) q̈_ref + C(q_ref, q̇_ref) q̇_ref + G(q_ref) + damping ⊙ q̇_ref +
  Coulomb ⊙ sign(q̇_ref)`` (Pinocchio's RNEA, the armature in ``M``; the friction the model
  knows), against each joint's effort limit. No model error and no disturbance are added: this
  is what the motion itself needs (``gains = "auto"`` designs with both, and refuses first).

Each is refused in one line naming the joint, the time, the figure and the limit, with units,
and the fix, or warned (``[controller] position_limits``, ``velocity_limits``,
``effort_limits``: ``"refuse"``, the default, or ``"warn"``: the run goes ahead, ``degraded``
with the reason). The reference is read once, at :func:`check_times`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from armrl.control.joint_limits import WithinLimits
from armrl.control.reference import Blend, Sinusoid, Step, reference_into
from armrl.control.velocity_check import (
    ACTIONS,
    ROUNDING,
    ReferenceSpeed,
    sample_times,
    speed_along,
)
from armrl.core.errors import ArmrlError

__all__ = ["ACTIONS", "ReferenceCheck", "check_reference", "check_times"]

#: The checks, in the order they are made and refused, and the key that says what each gets.
CHECKS = {"position": "position_limits", "velocity": "velocity_limits", "effort": "effort_limits"}


def check_times(reference, horizon: float, period: float) -> np.ndarray:
    """Times [s] in ``[0, horizon]`` at which the checks read ``reference``, sorted.

    The run's first and last, those of the velocity check
    (:func:`armrl.control.velocity_check.sample_times`: a blend over its duration, a sinusoid
    over one period of its slowest joint, ...) and the nominal reference's own (``sample_times``
    of its kind: a sinusoid over its joints' common period, as the gain design reads it, so that
    every configuration it passes is seen).
    """
    times = np.union1d(sample_times(reference, horizon, period), [0.0, max(horizon, 0.0)])
    own = getattr(_nominal(reference), "sample_times", None)
    if own is not None:
        extra = np.asarray(own(horizon, period), float)
        times = np.union1d(times, extra[(extra >= 0.0) & (extra <= horizon)])
    return times[times <= horizon]


@dataclass(frozen=True)
class ReferenceRange:
    """Where the reference takes each joint, ``(n,)`` each [rad or m], and when [s]."""

    lowest: np.ndarray
    lowest_time: np.ndarray
    highest: np.ndarray
    highest_time: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    over: tuple[int, ...]  # the joints that leave their limits
    text: str  # those joints, each with the figure, the time and the limit ("" where none)


@dataclass(frozen=True)
class ReferenceTorque:
    """The torque the reference needs, ``(n,)`` each [N m or N], and when [s].

    ``gravity`` is each joint's gravity load ``|G(q_ref)|`` at the time of its peak torque.
    """

    peak: np.ndarray
    peak_time: np.ndarray
    gravity: np.ndarray
    limit: np.ndarray
    over: tuple[int, ...]
    text: str


@dataclass(frozen=True)
class ReferenceCheck:
    """The three checks (see the module), what each gets, and how many times were read."""

    position: ReferenceRange
    velocity: ReferenceSpeed
    effort: ReferenceTorque
    actions: dict  # {"position", "velocity", "effort"}: "refuse" or "warn"
    samples: int

    def warnings(self) -> list[str]:
        """One status reason per check that failed and was let run (``"warn"``)."""
        said = {
            "position": "the reference leaves the joint limits",
            "velocity": "the reference needs more than the velocity limit",
            "effort": "the reference needs more than the effort limit",
        }
        return [
            f'{said[name]} (controller.{key} = "warn"): {getattr(self, name).text}'
            for name, key in CHECKS.items()
            if getattr(self, name).over
        ]

    def report(self, robot) -> dict:
        """The summary's ``reference_check``: per joint, in its unit; the joints over by name."""
        names, units = robot.joint_names, robot.units
        p, v, e = self.position, self.velocity, self.effort
        return {
            "samples": self.samples,
            "position": {
                "check": self.actions["position"],
                "lowest": _floats(p.lowest),
                "lowest_time_s": _floats(p.lowest_time),
                "highest": _floats(p.highest),
                "highest_time_s": _floats(p.highest_time),
                "lower": _floats(p.lower),  # -inf (written null): unbounded, or none stated
                "upper": _floats(p.upper),
                "over_limit": [names[j] for j in p.over],
                "units": [u.position for u in units],
            },
            "velocity": {
                "check": self.actions["velocity"],
                "peak": _floats(v.peak),
                "peak_time_s": _floats(v.peak_time),
                "limit": _floats(v.limit),
                "over_limit": [names[j] for j in v.over],
                "units": [u.velocity for u in units],
            },
            "effort": {
                "check": self.actions["effort"],
                "peak": _floats(e.peak),
                "peak_time_s": _floats(e.peak_time),
                "gravity_at_peak": _floats(e.gravity),
                "limit": _floats(e.limit),
                "peak_over_limit": _floats(e.peak / e.limit),
                "over_limit": [names[j] for j in e.over],
                "units": [u.effort for u in units],
            },
        }


def check_reference(robot, reference, horizon: float, period: float, actions: dict, where: str,
                    held: bool = False) -> ReferenceCheck:  # fmt: skip
    """Read ``reference`` at :func:`check_times` and check it; refuse where ``actions`` says.

    Args:
        robot: the controller's model (:class:`armrl.robot.model.Robot`): its limits and its
            dynamics.
        reference: the reference the run follows; a :class:`Blend` anchored where it starts.
        horizon: the run's length [s].
        period: the controller's period [s].
        actions: ``{"position", "velocity", "effort"}``, each ``"refuse"`` or ``"warn"``.
        where: what a refusal starts with (the scenario's file and key).
        held: whether ``controller.joint_limits`` holds the reference inside the limits.

    Raises:
        ArmrlError: a check that failed and is to be refused, the first in :data:`CHECKS`'s
            order, in one line.
    """
    times = check_times(reference, horizon, period)
    samples = np.empty((times.size, 3, robot.nv))  # (K, 3, n): q_ref, q̇_ref, q̈_ref
    for i, t in enumerate(times):
        reference_into(reference, float(t), samples[i])
    position = _position(robot, times, samples[:, 0])
    motion = _held_motion(reference)
    if motion is not None and not position.over:  # a user's motion is checked as given
        q = np.array([motion.nominal(float(t))[0] for t in times])  # (K, n)
        position = _position(robot, times, q, (motion.low, motion.high))
    found = ReferenceCheck(
        position=position,
        velocity=speed_along(robot, times, samples[:, 1]),
        effort=_effort(robot, times, samples),
        actions=dict(actions),
        samples=int(times.size),
    )
    for name in CHECKS:
        if getattr(found, name).over and found.actions[name] == "refuse":
            raise ArmrlError(f"{where}: {_refusal(found, name, reference, held)}")
    return found


def _position(robot, times: np.ndarray, q: np.ndarray, band=None) -> ReferenceRange:
    """The lowest and highest ``q_ref`` ``(K, n)`` per joint against its limits.

    Against the guard bands' edges ``band = (low, high)`` ``(n,)`` each where given: a motion
    given by the user, which holding it inside them would take off its path.
    """
    lower, upper = robot.lower, robot.upper
    bounded = np.isfinite(lower) & np.isfinite(upper) & (upper > lower)  # as the guard bands read
    lower, upper = np.where(bounded, lower, -np.inf), np.where(bounded, upper, np.inf)
    urdf = (lower, upper)
    if band is not None:
        lower, upper = np.maximum(lower, band[0]), np.minimum(upper, band[1])
    slack = ROUNDING * np.where(bounded, upper - lower, 1.0)  # rounding, not motion
    low_at, high_at = np.argmin(q, axis=0), np.argmax(q, axis=0)
    cols = np.arange(q.shape[1])
    lowest, highest = q[low_at, cols], q[high_at, cols]
    below = ~(lowest >= lower - slack)  # a NaN counts: it is no position a joint can take
    above = ~(highest <= upper + slack)
    over = tuple(int(j) for j in np.nonzero(below | above)[0])
    sides = (("above its upper", above, highest, high_at, upper, urdf[1]),
             ("below its lower", below, lowest, low_at, lower, urdf[0]))  # fmt: skip
    parts = []
    for j in over:
        name, unit = robot.joint_names[j], robot.units[j].position
        for side, past, value, at, limit, stated in sides:
            if not past[j]:
                continue
            where = f"{side} limit {limit[j]:.4g} {unit}"
            if band is not None:
                where = (f"inside the guard band of its {side.split()[-1]} limit {stated[j]:.4g} "
                         f"{unit}, where the controller holds the reference at {limit[j]:.4g} "
                         f"{unit}, off the motion")  # fmt: skip
            parts.append(f"joint '{name}' reaches {value[j]:.4g} {unit} at t = "
                         f"{times[at[j]]:.3g} s, {where}")  # fmt: skip
    return ReferenceRange(lowest, times[low_at], highest, times[high_at], lower, upper, over,
                          "; ".join(parts))  # fmt: skip


def _effort(robot, times: np.ndarray, samples: np.ndarray) -> ReferenceTorque:
    """The model's inverse dynamics, friction included, along ``samples`` ``(K, 3, n)``."""
    model = robot.model
    data = model.createData()  # its own: the robot's data is the controller's
    tau = np.empty(samples.shape[::2])  # (K, n) [N m or N]
    for i, (q, dq, ddq) in enumerate(samples):
        tau[i] = pin.rnea(model, data, q, dq, ddq) + robot.friction(dq)
    size = np.abs(tau)
    at = np.argmax(np.where(np.isnan(size), np.inf, size), axis=0)
    cols = np.arange(tau.shape[1])
    peak = size[at, cols]
    load = np.array([abs(pin.computeGeneralizedGravity(model, data, samples[k, 0])[j])
                     for j, k in enumerate(at)])  # fmt: skip
    limit = robot.effort
    over = tuple(int(j) for j in np.nonzero(~(peak <= limit * (1.0 + ROUNDING)))[0])
    parts = []
    for j in over:
        name, unit = robot.joint_names[j], robot.units[j].effort
        need = (
            f"carries a gravity load of {load[j]:.4g} {unit}"
            if load[j] > limit[j]
            else f"needs {peak[j]:.4g} {unit}"
        )
        parts.append(f"joint '{name}' {need} at t = {times[at[j]]:.3g} s along the reference, "
                     f"above its effort limit {limit[j]:.4g} {unit}")  # fmt: skip
    return ReferenceTorque(peak, times[at], load, limit, over, "; ".join(parts))


def _refusal(found: ReferenceCheck, name: str, reference, held: bool) -> str:
    """The line refusing check ``name``: the joints, then the fix."""
    check = getattr(found, name)
    if name == "position":  # the upper side's time where a joint leaves both
        when = np.where(check.highest > check.upper, check.highest_time, check.lowest_time)
    else:
        when = check.peak_time
    blend = isinstance(reference, Blend) and reference.anchored
    if name == "position" and blend and any(when[j] <= reference.t0 for j in check.over):
        fix = "the run starts there: start inside the joint's limits (initial.q or q_range)"
    elif blend and any(when[j] <= reference.t0 + reference.duration for j in check.over):
        fix = (f"lengthen reference.blend (now {reference.duration:g} s) or start nearer the "
               "reference")  # fmt: skip
    elif name == "position" and _held_motion(reference) is not None:
        fix = ("move the motion away from the limit, or narrow the guard band "
               "(controller.joint_limit_margin)")  # fmt: skip
    elif name == "position":
        fix = "keep the reference inside the joint's limits" + _inside(reference)
        if not held:
            fix += ", or set controller.joint_limits = true to hold it inside them"
    elif name == "effort" and all(check.gravity[j] > check.limit[j] for j in check.over):
        fix = ("move the reference where the arm can hold itself up, or check the URDF's effort "
               "limits and the masses the joint carries (the loads are the controller's model's: "
               "the URDF's masses times uncertainty.mass_scale)")  # fmt: skip
    else:
        fix = _slower(reference)
    return f'{check.text}; {fix}, or set controller.{CHECKS[name]} = "warn" to run it anyway'


def _held_motion(reference) -> WithinLimits | None:
    """The hold inside the guard bands of a motion without an exosystem, else None.

    Waypoints, a file, a path, a user's trajectory: a motion given as it is, which holding it
    inside the bands would take off its path.
    """
    while isinstance(reference, Blend):
        reference = reference.nominal
    if isinstance(reference, WithinLimits) and reference.exosystem is None:
        return reference
    return None


def _nominal(reference):
    """The reference inside a blend and a hold inside the limits."""
    while isinstance(reference, Blend | WithinLimits):
        reference = reference.nominal
    return reference


def _inside(reference) -> str:
    """Which keys move the reference, by its kind ("" where none are known)."""
    nominal = _nominal(reference)
    if isinstance(nominal, Sinusoid):
        return " (its amplitude and offset)"
    return " (its value)" if isinstance(nominal, Step) else ""


def _slower(reference) -> str:
    """How to make the reference ask less: a kind's own ``slower`` where it has one."""
    nominal = _nominal(reference)
    own = getattr(nominal, "slower", None)
    if isinstance(own, str):
        return own
    if isinstance(nominal, Sinusoid):
        return "slow the reference (a smaller amplitude or frequency)"
    if hasattr(nominal, "times") and hasattr(nominal, "coefficients"):  # a motion through knots
        return "slow the motion (its knots further apart in time)"
    return "slow the reference"


def _floats(values) -> list[float]:
    return [float(v) for v in np.asarray(values, float)]
