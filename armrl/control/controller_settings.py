"""The controller's settings a user may change between steps.

Each is written into the compiled step's arrays (the controller's ``step_state``), from the next
step on.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from armrl.control.step_kernel import Joint, PerState, Scalar
from armrl.core.errors import ArmrlError


class ControllerSettings:
    """``learn``, ``actor``, ``trust_region``, ``deploy_tolerance``, ``torque_limit``, ``Q``.

    Read from, and written into, the buffers the compiled step reads, from the next step on.
    """

    @property
    def learn(self) -> bool:
        """Whether the weights are updated; set False, they are frozen from the next step.

        The watchdog's freeze sets it False.
        """
        return bool(self.step_state.scalars[Scalar.LEARN] != 0.0)

    @learn.setter
    def learn(self, on: bool) -> None:
        self.step_state.scalars[Scalar.LEARN] = float(_flag("learn", on))

    @property
    def actor(self) -> bool:
        """Whether the actor's input is applied (False: RISE alone from the next step).

        Where a deployment test is set, the input is applied only once the weights pass it. The
        watchdog's freeze sets it False.
        """
        return bool(self.step_state.scalars[Scalar.ACTOR] != 0.0)

    @actor.setter
    def actor(self, on: bool) -> None:
        self.step_state.scalars[Scalar.ACTOR] = float(_flag("actor", on))
        self._note_untested_actor()

    @property
    def trust_region(self) -> tuple[float, float] | None:
        """Half-widths ``(e [rad], s [rad/s])`` where the measured state enters the learning laws.

        None: everywhere.
        """
        half = (
            float(self.step_state.scalars[Scalar.HALF_E]),
            float(self.step_state.scalars[Scalar.HALF_S]),
        )
        return None if half == (np.inf, np.inf) else half

    @trust_region.setter
    def trust_region(self, half: tuple[float, float] | None) -> None:
        a = np.full(2, np.inf) if half is None else _numbers(half)
        if a is None or a.shape != (2,) or not np.all(a > 0.0):
            raise ArmrlError(
                "controller.trust_region: must be None or two half-widths (e [rad], s [rad/s]) "
                f"above 0, got {half!r}"
            )
        self.step_state.scalars[Scalar.HALF_E], self.step_state.scalars[Scalar.HALF_S] = a

    @property
    def deploy_tolerance(self) -> float | None:
        """The relative Bellman error the weights must be within for the actor's input to apply.

        None: no test, the input applied from the start (or from when ``actor`` is set True).
        """
        tol = float(self.step_state.scalars[Scalar.DEPLOY_TOLERANCE])
        return None if tol == np.inf else tol

    @deploy_tolerance.setter
    def deploy_tolerance(self, tolerance: float | None) -> None:
        if tolerance is not None and not _positive(tolerance):
            raise ArmrlError(
                f"controller.deploy_tolerance: must be None or a number above 0, got {tolerance!r}"
            )
        self.step_state.scalars[Scalar.DEPLOY_TOLERANCE] = (
            np.inf if tolerance is None else tolerance
        )
        self._note_untested_actor()

    @property
    def torque_limit(self) -> np.ndarray | None:
        """The controller's own torque limit ``(n,)`` [N m], or None.

        The torque is clipped to the lower of it and the watchdog's limit, RISE's integral held
        on the joints that saturate.
        """
        own = self._own_limit
        return None if np.all(own == np.inf) else own.copy()

    @torque_limit.setter
    def torque_limit(self, limit) -> None:
        n = self.robot.nv
        own = np.full(n, np.inf) if limit is None else _numbers(limit)
        if own is None or own.shape != (n,) or not np.all(own > 0.0):
            raise ArmrlError(
                f"controller.torque_limit: must be None or {n} limits [N m] above 0, one per "
                f"joint, got {limit!r}"
            )
        self._own_limit = own
        limit = self.step_state.joint[Joint.LIMIT]
        limit[:] = own
        if self._watchdog is not None:
            np.minimum(own, self._watchdog.limit, out=limit)

    @property
    def Q(self) -> np.ndarray:
        """The cost weight ``(2n, 2n)`` (read only: set a new one to change it)."""
        view = self.step_state.Q.view()
        view.flags.writeable = False
        return view

    @Q.setter
    def Q(self, Q: np.ndarray) -> None:
        """Write ``Q`` into the step's, and the running cost of the extrapolation states."""
        weight = self.step_state.Q
        weight[:] = cost_weight(Q, self.robot.nv)
        terms = self.extrapolation
        if terms is not None:
            r = np.array([0.5 * x @ weight @ x for x in terms.x])
            self.step_state.per_state[PerState.R_COST, 1:] = r
            self.extrapolation = dataclasses.replace(terms, r=r)

    def _note_untested_actor(self) -> None:
        """Where the actor's input is on, without a test, and never applied: note its start."""
        sc = self.step_state.scalars
        if (
            sc[Scalar.ACTOR] != 0.0
            and sc[Scalar.DEPLOY_TOLERANCE] == np.inf
            and np.isnan(sc[Scalar.DEPLOYED_AT])
        ):
            self._actor_starting = self._in_python = True


def _flag(name: str, value) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise ArmrlError(f"controller.{name}: must be True or False, got {value!r}")
    return bool(value)


def _numbers(value) -> np.ndarray | None:
    """``value`` as a new float array, or None where it is not numbers (strings, objects)."""
    if isinstance(value, str | bytes):
        return None
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError):
        return None


def _positive(value) -> bool:
    """Whether ``value`` is a real number above 0 (infinity included)."""
    return isinstance(value, int | float | np.integer | np.floating) and value > 0.0


def cost_weight(Q, n: int) -> np.ndarray:
    """``Q`` as a new float array, refused unless ``(2n, 2n)``, finite, symmetric, ``≥ 0``."""
    a = _numbers(Q)
    m = 2 * n
    if a is None or a.shape != (m, m) or not np.all(np.isfinite(a)):
        got = getattr(Q, "shape", None) or repr(Q)
        raise ArmrlError(f"controller.Q: must be a finite ({m}, {m}) matrix, got {got}")
    if not np.allclose(a, a.T, rtol=1e-12, atol=0.0):
        raise ArmrlError("controller.Q: must be symmetric")
    low = np.linalg.eigvalsh(a)[0]
    if low < -1e-12 * max(np.abs(a).max(), 1e-300):
        raise ArmrlError(
            f"controller.Q: must be positive semidefinite (its smallest eigenvalue is {low:.3g})"
        )
    return a
