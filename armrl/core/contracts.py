"""What each side of a run provides: the controller, the plant, the reference, the disturbance.

These are :class:`typing.Protocol` s: any object with the methods named is one (nothing to
inherit). The simulator's loop holds a controller and a plant and meets them through these
alone; what it reads of armrl's own controller besides ``step`` is stated once, in
:class:`armrl.control.contracts.ControllerParts`. Where a part is optional (a disturbance's
``bounds``, a sampled ``at``) the function here that reads it says what stands in its place.

A kind's ``read(rd, where, table, robot)`` (:mod:`armrl.core.kinds`) gets a
:class:`ScenarioReader` as ``rd``; the run's logs read a learning controller's
:class:`StepRecord` and :class:`Learner` (the results layer knows no controller).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Controller(Protocol):
    """Anything with ``step(t, q, dq) -> tau``, ``(n,)`` arrays [rad or m], [rad/s or m/s], [N m].

    It may state its ``period`` [s] (then it must be the scenario's controller period).
    """

    def step(self, t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The torque ``(n,)`` [N m] held until the next sample."""
        ...


@runtime_checkable
class Reference(Protocol):
    """A joint reference: ``reference(t) -> (q_ref, q̇_ref, q̈_ref)``, ``(n,)`` each.

    armrl's references also fill a ``(3, n)`` array in place (``into(t, out)``), which the loop
    uses where it is there (:func:`armrl.control.reference.reference_into`).
    """

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q_ref, q̇_ref, q̈_ref)`` at ``t`` [s], each ``(n,)``."""
        ...


@runtime_checkable
class Disturbance(Protocol):
    """``d(t)`` ``(n,)`` [N m], the torque taken from the plant's.

    Optional: ``bounds() -> (ζ1, ζ2)`` (``|d| ≤ ζ1``, ``|ḋ| ≤ ζ2``, None where unknown),
    ``joint_bounds() -> (ζ1, ζ2)`` per joint ``(n,)``, and ``at(times) -> (len(times), n)``
    (``d`` at many times at once); see :func:`disturbance_bounds` and :func:`disturbance_sampler`.
    """

    def __call__(self, t: float) -> np.ndarray:
        """``d(t)`` ``(n,)`` [N m]."""
        ...


@runtime_checkable
class Plant(Protocol):
    """The true robot a run steps: both engines' plants are one.

    Attributes:
        robot: the true model (:class:`~armrl.robot.model.Robot`), which a payload changes.
        h: [s] the plant's integration step.
        engine: the engine's name (``[simulation] engine``).
        balanced_inertia: what balancing the links' inertias changed, or None.
    """

    robot: object
    h: float
    engine: str
    balanced_inertia: dict | None

    def advance(self, t: float, q, dq, tau, duration: float) -> tuple[np.ndarray, np.ndarray]:
        """``(q, q̇)`` after ``duration`` [s] from ``t`` [s] with ``tau`` held."""
        ...

    def f_plus_d(self, t, q, dq, q_ref, dq_ref, ddq_ref, lambda1) -> np.ndarray:
        """The true ``f + d`` of the sliding dynamics, ``(n,)`` [N m]."""
        ...

    def add_payload(self, mass: float, frame: str) -> None:
        """Add ``mass`` [kg] at the origin of the robot's frame ``frame`` (a fault)."""
        ...

    def friction_report(self) -> dict:
        """The plant's friction per joint, for ``summary.json``."""
        ...

    def version(self) -> str:
        """The engine's version."""
        ...


@runtime_checkable
class StepRecord(Protocol):
    """What a learning controller's last step computed, as the run's logs read it.

    armrl's :class:`~armrl.control.adp_rise.StepRecord` is one: ``(n,)`` views of its buffers.

    Attributes:
        u: the nominal system's input [N m]. u_actor: the actor's input ``û`` [N m].
        eps_hat: the estimate of ``f + d`` [N m]. delta: the Bellman error at the measured state.
    """

    u: np.ndarray
    u_actor: np.ndarray
    eps_hat: np.ndarray
    delta: float


@runtime_checkable
class Learner(Protocol):
    """The actor–critic's state, as the run's logs read it: weights ``(N,)`` and ``Γ``'s spread."""

    Wc: np.ndarray
    Wa: np.ndarray

    def gamma_eigenvalues(self) -> np.ndarray:
        """The eigenvalues of the critic's gain matrix ``Γ``."""
        ...


@runtime_checkable
class ScenarioReader(Protocol):
    """What a kind's ``read`` gets as ``rd``: checked values, a refusal naming the key.

    Each method takes the key's path (``"reference.amplitude"``) for its message and refuses a
    wrong value in one line (:class:`~armrl.core.errors.ScenarioError`).
    """

    source: str

    def fail(self, key: str, problem: str):
        """Refuse ``key``: ``problem`` says what is wrong and how to fix it."""
        ...

    def keys(self, section: str, value, spec: dict) -> dict:
        """The keys of ``value`` read by ``spec`` (``{key: read(key, value)}``); others refused."""
        ...

    def number(self, key: str, value, **limits) -> float:
        """A finite number within ``limits`` (``positive``, ``low``, ``high``, ...)."""
        ...

    def integer(self, key: str, value, *, low=None, high=None) -> int:
        """A whole number within ``[low, high]``."""
        ...

    def vector(self, key: str, value, n: int, **limits) -> np.ndarray:
        """A number (every joint) or ``n`` numbers, as ``(n,)``."""
        ...


def disturbance_bounds(disturbance) -> tuple:
    """``(ζ1, ζ2)`` of a disturbance: per joint ``(n,)`` where it states them, else numbers.

    None where the disturbance states none (a ``d(t)`` without ``bounds``).
    """
    bounds = getattr(disturbance, "bounds", None)
    z1, z2 = bounds() if bounds is not None else (None, None)
    per_joint = getattr(disturbance, "joint_bounds", None)
    joint = per_joint() if per_joint is not None else None
    if joint is not None and joint[0] is not None and joint[1] is not None:
        z1, z2 = joint
    return z1, z2


def disturbance_sampler(disturbance) -> Callable[[np.ndarray], np.ndarray]:
    """``times -> d`` ``(len(times), n)``: the disturbance's ``at``, else ``d`` at each time."""
    at = getattr(disturbance, "at", None)
    if at is not None:
        return at
    return lambda times: np.array([disturbance(ti) for ti in times])
