"""Faults injected between the plant and the controller, and in the plant itself.

Sensor noise on the measured ``q`` and ``q̇`` (Gaussian, seeded), a delay of whole controller
samples on the torque, saturation at the URDF's effort limits, a payload added to a link (the
tool frame's by default) at a given time, and a NaN injected once: into one joint's position
reading, or into one of the controller's critic weights (a corrupted memory). The controller
sees only the corrupted measurements; it is not told.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from armrl.core.schema import Section, defaults_of, key, number
from armrl.core.seeds import Stream, rng

_NonNegative = number(ge=0)


class FaultKeys(Section):
    """The keys of ``[faults]``: what goes wrong in a run."""

    sensor_noise_q: _NonNegative = key(
        0.0, unit="rad", doc="standard deviation of Gaussian noise on measured `q`"
    )
    sensor_noise_dq: _NonNegative = key(0.0, unit="rad/s", doc="standard deviation on measured `q̇`")
    torque_saturation: bool = key(False, doc="clip the applied torque at the URDF's effort limits")
    payload_mass: _NonNegative = key(
        0.0, unit="kg", doc="mass added at `payload_link`'s origin, unknown to the controller"
    )
    payload_time: _NonNegative = key(0.0, unit="s", doc="when the payload is added")
    payload_link: str | None = key(
        None,
        doc="the frame at whose origin the payload goes: a link moved by a joint, or a fixed "
        "child of one such as `tool0` (default: the robot's tool frame)",
    )
    actuator_delay_steps: int = key(
        0, ge=0, le=1000, doc="controller samples between computing a torque and applying it"
    )
    nan_measurement_time: _NonNegative | None = key(
        None, unit="s", doc="one joint's position reads NaN for one sample (the joint drawn)"
    )
    nan_weight_time: _NonNegative | None = key(
        None, unit="s", doc="one critic weight (drawn) becomes NaN"
    )


@dataclass(frozen=True)
@defaults_of(FaultKeys)
class FaultSpec:
    """What goes wrong in a run (its defaults are :class:`FaultKeys`').

    Attributes:
        sensor_noise_q: standard deviation of the noise on each measured ``q_j`` [rad or m].
        sensor_noise_dq: standard deviation on each measured ``q̇_j`` [rad/s or m/s].
        torque_saturation: clip the applied torque to the URDF's effort limits.
        payload_mass: mass added at ``payload_link``'s origin, to its body [kg].
        payload_time: when the payload is added [s].
        payload_link: the frame whose body carries the payload (a link, or a fixed child of one
            such as ``tool0``); None: the robot's tool frame
            (:attr:`armrl.robot.kinematics.Kinematics.tool_frame`).
        actuator_delay_steps: controller samples between computing a torque and applying it.
        nan_measurement_time: [s] the first sample at or after it reads NaN for one joint's
            position (the joint drawn from the run's seed); None: never.
        nan_weight_time: [s] at the first sample at or after it, one of the controller's critic
            weights (drawn) becomes NaN; None: never.
    """

    sensor_noise_q: float
    sensor_noise_dq: float
    torque_saturation: bool
    payload_mass: float
    payload_time: float
    payload_link: str | None
    actuator_delay_steps: int
    nan_measurement_time: float | None
    nan_weight_time: float | None

    @property
    def any(self) -> bool:
        """Whether any fault is configured."""
        return bool(
            self.sensor_noise_q
            or self.sensor_noise_dq
            or self.torque_saturation
            or self.payload_mass
            or self.actuator_delay_steps
            or self.nan_measurement_time is not None
            or self.nan_weight_time is not None
        )


class Faults:
    """The faults of one run, applied step by step by the simulator."""

    def __init__(self, spec: FaultSpec, plant, seed: int, period: float):
        self.spec = spec
        self.plant = plant
        self.period = period  # [s]
        n = plant.robot.nv
        self._rng = rng(seed, Stream.SENSOR_NOISE)
        self._queue = deque([np.zeros(n)] * spec.actuator_delay_steps)
        self._limit = plant.robot.effort
        self._payload_due = spec.payload_mass > 0
        self._payload_link = spec.payload_link or plant.robot.kinematics.tool_frame
        self.saturated_steps = 0
        draw = rng(seed, Stream.FAULT_INJECTION)
        self._nan_joint = int(draw.integers(n))
        self._nan_weight = int(draw.integers(1 << 30))  # taken modulo the basis size
        self._nan_q_due = spec.nan_measurement_time is not None
        self._nan_w_due = spec.nan_weight_time is not None
        self.injected: list[dict] = []  # what was injected, and when

    def measure(self, t: float, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What the sensors report at ``t`` [s] for the true ``(q, q̇)``."""
        s = self.spec
        if self._nan_q_due and t >= s.nan_measurement_time - 1e-9:
            self._nan_q_due = False
            q = q.copy()
            q[self._nan_joint] = np.nan
            self.injected.append(
                {"time_s": t, "what": f"NaN in joint {self._nan_joint + 1}'s position"}
            )
        if s.sensor_noise_q:
            q = q + self._rng.normal(0.0, s.sensor_noise_q, q.shape)
        if s.sensor_noise_dq:
            dq = dq + self._rng.normal(0.0, s.sensor_noise_dq, dq.shape)
        return q, dq

    def corrupt(self, t: float, controller) -> None:
        """At ``nan_weight_time``, set one critic weight of ``controller`` to NaN (once)."""
        if not (self._nan_w_due and t >= self.spec.nan_weight_time - 1e-9):
            return
        self._nan_w_due = False
        weights = getattr(getattr(controller, "learner", None), "Wc", None)
        if not (isinstance(weights, np.ndarray) and weights.dtype.kind == "f" and weights.size):
            return  # no critic weights to corrupt (a controller's other attributes are its own)
        j = self._nan_weight % weights.size
        weights.flat[j] = np.nan
        self.injected.append({"time_s": t, "what": f"NaN in critic weight {j}"})

    def actuate(self, t: float, tau: np.ndarray) -> np.ndarray:
        """The torque the actuators apply at ``t`` [s] when the controller asks for ``tau``."""
        if self._payload_due and t >= self.spec.payload_time:
            self.plant.add_payload(self.spec.payload_mass, self._payload_link)
            self._payload_due = False
        if self.spec.actuator_delay_steps:
            self._queue.append(tau)
            tau = self._queue.popleft()
        if self.spec.torque_saturation:
            clipped = np.clip(tau, -self._limit, self._limit)
            self.saturated_steps += bool(np.any(clipped != tau))
            tau = clipped
        return tau

    def report(self, controller_clipped_steps: int = 0) -> dict:
        """The faults and how long the torque saturated [s], for the summary.

        ``saturation_time_s`` counts the steps the actuators clipped the torque, and those in
        which the controller clipped it itself (anti-windup).
        """
        return {
            **{k: getattr(self.spec, k) for k in FaultSpec.__dataclass_fields__},
            "payload_link": self._payload_link,
            "saturation_time_s": (self.saturated_steps + controller_clipped_steps) * self.period,
            "injected": self.injected,
        }
