"""What the loop knows of a finished run, handed to the summary: :class:`RunRecord`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armrl.control.reference_check import ReferenceCheck
from armrl.control.velocity_check import ReferenceSpeed


@dataclass(frozen=True)
class RunRecord:
    """What the loop knows of a run besides its logs (:func:`armrl.sim.summarize.summarize`'s).

    Attributes:
        status: ``"ok"``, ``"degraded"`` (the watchdog acted) or ``"diverged"``.
        message: why a run diverged or degraded (empty for ``"ok"``).
        period: [s] the controller's period.
        plant_dt: [s] the plant's integration step.
        rise_gain_condition: the RISE gain condition checked (a dict), or None (no RISE).
        faults: what the faults applied (report dict), or None (no ``[faults]``).
        sensors: what the sensors and clock applied, or None (no ``[sensors]``).
        watchdog: what the watchdog did, or None (no watchdog).
        joint_limits: what the joint-limit safety did.
        clipped_steps: steps whose torque the controller clipped.
        saturated_steps: steps the actuators' limits clipped (a fault).
        reference_check: the reference checked before the run, or None.
        effort: ``(n,)`` [N m or N] the plant's effort limits.
        engine, engine_version: the plant's engine and its version.
        balanced_inertia: what balancing MuJoCo's link inertias changed, or None.
        plant_friction: the plant's friction report.
    """

    status: str
    message: str
    period: float
    plant_dt: float
    rise_gain_condition: dict | None
    faults: dict | None
    sensors: dict | None
    watchdog: dict | None
    joint_limits: dict | None
    clipped_steps: int
    saturated_steps: int
    reference_check: ReferenceCheck | None
    effort: np.ndarray
    engine: str
    engine_version: str
    balanced_inertia: dict | None
    plant_friction: dict | None

    @property
    def reference_speed(self) -> ReferenceSpeed | None:
        """The reference's speeds checked before the run (part of :attr:`reference_check`)."""
        return None if self.reference_check is None else self.reference_check.velocity

    @property
    def finished(self) -> bool:
        """The run went its whole length (``"ok"`` or ``"degraded"``), not ``"diverged"``."""
        return self.status in ("ok", "degraded")
