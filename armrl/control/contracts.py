"""A controller's and a reference's contract checked, in one line, before a run or a loop uses it.

Any object with ``step(t, q, dq) -> tau`` is a controller (:class:`armrl.core.contracts.Controller`)
and any callable ``reference(t) -> (q_ref, q̇_ref, q̈_ref)`` a reference
(:class:`armrl.core.contracts.Reference`). :func:`check_controller` and :func:`check_reference`
say in one line what an object lacks, as Gymnasium's ``check_env`` does for an environment.

Besides ``step``, the simulator's loop and the summary read a few parts of armrl's own
controllers: :func:`check_controller` states them once, as a :class:`ControllerParts`, with None
where a controller has none. An attribute counts only where it is what armrl's controllers hold
under that name (a :class:`~armrl.control.watchdog.Watchdog` as ``watchdog``, a reference of
:mod:`armrl.control.reference` as ``reference``, ...): a user's ``self.reference = np.zeros(3)``
or ``self.watchdog = True`` is the user's own; the run is then scored against the scenario's
reference and has no watchdog.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass
from numbers import Integral, Real

from armrl.control.adp_rise import AdpRiseController
from armrl.control.feedforward import ModelFeedforward
from armrl.control.friction import IdentifyingFeedforward
from armrl.control.joint_limits import LimitBrake
from armrl.control.motion import JointSpline
from armrl.control.reference import Blend, CustomReference, Sinusoid, Step
from armrl.control.rise import Rise
from armrl.control.watchdog import Watchdog
from armrl.core.errors import ArmrlError

#: The reference kinds a controller's ``reference`` is read as (the loop scores against it).
REFERENCE_KINDS = (Sinusoid, Step, CustomReference, JointSpline, Blend)


@dataclass(frozen=True)
class ControllerParts:
    """What the loop and the summary read of a controller besides ``step``; None where none.

    Attributes:
        step: the controller's ``step(t, q, dq) -> tau``.
        name: the controller's class name (the summary's ``controller``).
        period: [s] the period it states, or None.
        reference: the reference it follows, where it is one of :data:`REFERENCE_KINDS`.
        rise: its :class:`~armrl.control.rise.Rise` (the gain condition is checked for it).
        watchdog: its :class:`~armrl.control.watchdog.Watchdog` (it answers for the torque).
        limit_brake: its :class:`~armrl.control.joint_limits.LimitBrake`.
        feedforward: its :class:`~armrl.control.feedforward.ModelFeedforward`.
        identifier: its feedforward where that identifies the friction
            (:class:`~armrl.control.friction.IdentifyingFeedforward`: what it found is reported).
        learning: armrl's learning controller itself (an
            :class:`~armrl.control.adp_rise.AdpRiseController`): its ``learner``, ``basis``,
            ``last`` step record, ``reference_state`` ``(3, n)`` and ``nonfinite()``.
        clipped_steps: the count of steps whose torque it clipped, read after the run.
    """

    step: Callable
    name: str
    period: float | None
    reference: object | None
    rise: Rise | None
    watchdog: Watchdog | None
    limit_brake: LimitBrake | None
    feedforward: ModelFeedforward | None
    identifier: IdentifyingFeedforward | None
    learning: AdpRiseController | None
    clipped_steps: Callable[[], int]

    @property
    def learner(self):
        """The learning controller's actor–critic, or None."""
        return None if self.learning is None else self.learning.learner


def _of_kind(obj, name: str, kind):
    """``obj.name`` where it is a ``kind``, else None."""
    value = getattr(obj, name, None)
    return value if isinstance(value, kind) else None


def _clip_count(obj) -> Callable[[], int]:
    """Read ``obj.clipped_steps`` where it keeps an integer count, else 0."""

    def count() -> int:
        value = getattr(obj, "clipped_steps", 0)
        return int(value) if isinstance(value, Integral) and not isinstance(value, bool) else 0

    return count


def _check_step(obj) -> Callable:
    """``obj.step``, refused in one line where it is missing or cannot take ``(t, q, dq)``."""
    step = getattr(obj, "step", None)
    kind = type(obj).__name__
    if not callable(step):
        raise ArmrlError(
            f"controller: a {kind} has no method step(t, q, dq) -> tau; pass an object that has one"
        )
    try:
        signature = inspect.signature(step)
    except (TypeError, ValueError):  # a builtin without a signature: taken as it is
        return step
    try:
        signature.bind(0.0, None, None)
    except TypeError:
        raise ArmrlError(
            f"controller: {kind}.step{signature} cannot be called as step(t, q, dq); give it the "
            "three arguments t [s], q (n,) and dq (n,)"
        ) from None
    return step


def _check_period(obj, period: float | None) -> float | None:
    """The period [s] ``obj`` states (None: none), refused where it is not ``period``."""
    own = getattr(obj, "period", None)
    if own is None:
        return None
    ok = isinstance(own, Real) and not isinstance(own, bool) and math.isfinite(own) and own > 0
    if not ok:
        raise ArmrlError(
            f"controller: its period is {own!r}, not a positive number of seconds; set it to "
            "the controller's sample period [s] or leave it out"
        )
    if period is not None and not math.isclose(own, period, rel_tol=1e-9):
        raise ArmrlError(
            f"controller: its period is {own!r} s but the scenario samples it every {period:g} s "
            "(simulation.controller_rate); make them agree"
        )
    return float(own)


def check_controller(controller, period: float | None = None) -> ControllerParts:
    """Check that ``controller`` can be driven, and state the parts the loop reads of it.

    A controller needs ``step(t, q, dq) -> tau`` (``(n,)`` arrays [rad], [rad/s], [N m]); a
    ``period`` it states must be a positive number of seconds, and ``period`` [s] where given
    (the scenario's controller period).

    Returns:
        The :class:`ControllerParts` the loop and the summary read.

    Raises:
        ArmrlError: one line naming what the object lacks and how to fix it.
    """
    step = _check_step(controller)
    own = _check_period(controller, period)
    learning = controller if isinstance(controller, AdpRiseController) else None
    feedforward = _of_kind(controller, "feedforward", ModelFeedforward)
    return ControllerParts(
        step=step,
        name=type(controller).__name__,
        period=own,
        reference=_of_kind(controller, "reference", REFERENCE_KINDS),
        rise=_of_kind(controller, "rise", Rise),
        watchdog=_of_kind(controller, "watchdog", Watchdog),
        limit_brake=_of_kind(controller, "limit_brake", LimitBrake),
        feedforward=feedforward,
        identifier=feedforward if isinstance(feedforward, IdentifyingFeedforward) else None,
        learning=learning,
        clipped_steps=_clip_count(controller),
    )


def read_along(reference) -> bool:
    """Whether the learning reads ``q̈_ref`` along ``reference``'s motion (it has no exosystem).

    armrl's motions made before the run (waypoints, files, Cartesian paths) say so with
    ``exosystem = None``; a reference that states no ``exosystem`` is read from its state.
    """
    return getattr(reference, "exosystem", True) is None


def ik_residual(reference) -> dict | None:
    """The inverse kinematics' own residual of a Cartesian reference (its ``ik_residual``)."""
    residual = getattr(reference, "ik_residual", None)
    return None if residual is None else dict(residual)
