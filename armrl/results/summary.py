"""The summary of a run, typed: what ran, what it reached, how well it tracked and learned.

:class:`Summary` and its parts are frozen dataclasses; :meth:`Summary.to_dict` gives the layout
of ``summary.json`` (a contract: docs/reference/summary.md lists its keys) and
:meth:`Summary.from_dict` reads it back. In the file the learning figures sit at the top level,
``null`` for a controller that does not learn; in Python they are ``summary.learning`` (None for
such a controller).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from armrl.results.writing import json_bytes


def _fields(cls) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


def _build(cls, data: dict | None):
    """``cls`` from the keys of ``data`` that are its fields (None stays None)."""
    if data is None:
        return None
    return cls(**{k: data[k] for k in _fields(cls) if k in data})


@dataclass(frozen=True)
class Tracking:
    """Tracking on the plant's true state (see :func:`armrl.results.tracking.tracking_metrics`).

    Scalars [s] or [rad]; the windows are one maximum per joint ``(n,)``, each in its joint's
    unit (``units``: ``"rad"``, or ``"m"`` for a prismatic joint; the ``_rad`` of the key names
    is the revolute joints'), None where the run has no such window. ``late_start_s`` [s]: where
    the late window starts (``[expect] late_start``). ``settle_band`` ``(n,)``: each joint's band
    [rad or m] that ``settle_time_s`` is measured against (``[expect] settle_band``).
    """

    settle_time_s: float | None = None
    rms_error_rad: float | None = None
    max_abs_error_rad: float | None = None
    max_abs_error_after_probe_rad: list[float] | None = None
    max_abs_error_last_half_rad: list[float] | None = None
    max_abs_error_late_rad: list[float] | None = None
    late_start_s: float | None = None
    settle_band: list[float] | None = None
    units: list[str] | None = None


@dataclass(frozen=True)
class TaskWindow:
    """The task-space error over one window ``t ≥ start_s`` of the run.

    Position error: the distance of the plant's frame from the reference's [mm]; orientation
    error: the angle of ``R_refᵀ R`` [deg]; maxima and RMS over the logged samples.
    """

    start_s: float
    max_position_error_mm: float
    rms_position_error_mm: float
    max_orientation_error_deg: float
    rms_orientation_error_deg: float


@dataclass(frozen=True)
class TaskSpace:
    """Tracking of one frame in the base frame (see :mod:`armrl.results.task_space`).

    The plant's frame is the forward kinematics of the logged ``q``, the reference's that of the
    logged ``q_ref``. The whole run's maxima, then the windows of
    :data:`armrl.results.tracking.WINDOWS` (None where the run has no such window).
    ``reference_residual``: the reference's own inverse kinematics residual
    (``position_mm``, ``orientation_deg``) where the reference states one.
    """

    frame: str
    max_position_error_mm: float | None = None
    max_orientation_error_deg: float | None = None
    after_probe: TaskWindow | None = None
    last_half: TaskWindow | None = None
    late: TaskWindow | None = None
    reference_residual: dict | None = None

    @classmethod
    def from_dict(cls, data: dict | None) -> TaskSpace | None:
        """The inverse of :func:`dataclasses.asdict` (None stays None)."""
        if data is None:
            return None
        values = {k: data.get(k) for k in _fields(cls)}
        for key in ("after_probe", "last_half", "late"):
            values[key] = _build(TaskWindow, values[key])
        return cls(**values)


@dataclass(frozen=True)
class WeightStart:
    """The initial weights as drawn and as learning started from them, ``(N,)`` each."""

    critic_drawn: list[float]
    actor_drawn: list[float]
    critic_start: list[float]
    actor_start: list[float]
    adjustment: dict | None = None


@dataclass(frozen=True)
class Learning:
    """What a learning controller reached: weights ``(N,)``, branch, Bellman error.

    ``least_squares_bellman_error_at_check_states`` is the smallest max ``|δ|`` found for any
    weights of the basis at the check states (:meth:`BellmanTerms.best_fit`); ``approximation``
    says that even those weights leave ``|δ|`` above 1e-6 of the running cost somewhere: the
    exact value function is not in the basis.
    ``exact_weights_relative_bellman_error_at_check_states`` is max ``|δ|`` of ``W*`` over the
    running cost there: near zero where ``W*`` is the model's own HJB solution (it is not where
    the model differs from the one the stated ``W*`` was written for).
    """

    critic_weights: list[float]
    actor_weights: list[float]
    exact_weights: list[float] | None
    max_weight_error: float | None
    max_weight_error_to_mirrored_solution: float | None
    exact_weights_relative_bellman_error_at_check_states: float | None
    branch: str
    max_abs_bellman_error_at_check_states: float | None
    least_squares_bellman_error_at_check_states: float | None
    approximation: bool | None
    policy_injects_energy_fraction: float | None
    basis: list[str]
    initial_weights: WeightStart | None
    extrapolation_points: int | None
    actor_deployed_at_s: float | None
    covariance_resets: int

    @classmethod
    def from_dict(cls, data: dict) -> Learning | None:
        """From the top-level keys of ``summary.json`` (None where the run did not learn)."""
        if data.get("branch") is None:
            return None
        values = {k: data.get(k) for k in _fields(cls)}
        values["initial_weights"] = _build(WeightStart, values["initial_weights"])
        return cls(**values)


@dataclass(frozen=True)
class PlantCheck:
    """The learned value function checked on the plant (:func:`armrl.sim.learning.plant_check`).

    The summary's other Bellman errors and its weight error use the controller's model; these
    use the plant: at the check states on the plant's error system (``M``, ``C`` of the plant,
    the actor's policy), and along the last half of the run with the plant's measured
    trajectory and the input its error system received (``f + d − τ``). ``cost_to_go_*`` are
    ``V̂`` at sampled times and the cost measured over the next 1 s plus ``V̂`` there.
    """

    max_abs_bellman_error_at_check_states: float
    max_relative_bellman_error_at_check_states: float  # max |δ| / (½ xᵀQx + ½ ûᵀRû)
    exact_weights_max_abs_bellman_error_at_check_states: float | None = None
    max_abs_bellman_error_along_run: float | None = None
    mean_running_cost_along_run: float | None = None
    mean_state_cost_along_run: float | None = None  # its ½ xᵀQx part
    cost_to_go_times_s: list[float] | None = None
    cost_to_go_predicted: list[float] | None = None
    cost_to_go_measured: list[float] | None = None


@dataclass(frozen=True)
class GainCondition:
    """RISE's sufficient condition (27), ``γ1j > ζ1j + ζ2j / λ2j``, per joint.

    Each joint's bounds are its own (``zeta1_per_joint``, ``zeta2_per_joint``: the
    disturbance's for that joint, or the scenario's ``zeta1``, ``zeta2`` for every joint), as
    in the gain design. ``holds``
    is None (with a ``note``) where the disturbance states no bounds. ``units``: each joint's
    effort unit (``"N m"``, or ``"N"`` for a prismatic joint; rates per second).
    """

    holds: bool | None
    zeta1: float | None = None  # the largest of zeta1_per_joint [N m or N]
    zeta2: float | None = None  # the largest of zeta2_per_joint [N m/s or N/s]
    gamma1: list[float] | None = None  # (n,) [N m or N]
    required: list[float] | None = None  # (n,) [N m or N]
    note: str | None = None
    zeta1_per_joint: list[float] | None = None  # (n,) [N m or N]
    zeta2_per_joint: list[float] | None = None  # (n,) [N m/s or N/s]
    failing: list[str] | None = None  # the joints where it fails, by name
    units: list[str] | None = None  # (n,) each joint's effort unit


@dataclass(frozen=True)
class FaultReport:
    """The faults of the run, and how long the torque saturated [s]."""

    sensor_noise_q: float
    sensor_noise_dq: float
    torque_saturation: bool
    payload_mass: float
    payload_time: float
    actuator_delay_steps: int
    saturation_time_s: float
    nan_measurement_time: float | None = None
    nan_weight_time: float | None = None
    injected: list[dict] | None = None
    payload_link: str | None = None  # the frame whose body the payload goes on


@dataclass(frozen=True)
class Check:
    """One bound of ``[expect]``: the bound, the run's value, and whether it holds."""

    bound: Any
    value: Any
    holds: bool


@dataclass(frozen=True)
class Expectations:
    """The bounds of ``[expect]`` checked; ``holds`` when all of them do."""

    holds: bool
    checks: dict[str, Check]

    def to_dict(self) -> dict:
        """``{"holds": bool, key: {"bound", "value", "holds"}}``."""
        return {"holds": self.holds, **{k: dataclasses.asdict(c) for k, c in self.checks.items()}}

    @classmethod
    def from_dict(cls, data: dict | None) -> Expectations | None:
        """The inverse of :meth:`to_dict`."""
        if data is None:
            return None
        checks = {k: Check(**v) for k, v in data.items() if k != "holds"}
        return cls(holds=data["holds"], checks=checks)


@dataclass(frozen=True)
class Summary:
    """One run's summary.

    Units are in the names (``_s``, ``_Nm``, ``_rad``); per-joint lists are ``(n,)``, each
    entry in its joint's unit: ``joint_units`` gives them (``"m"``, ``"N"`` for a prismatic
    joint where the names say rad and N m).
    """

    scenario: str
    scenario_file: str
    scenario_hash: str
    versions: dict
    robot: str
    lock: list[str]
    package_dirs: list[str] | None  # the folders given for its package:// files, absolute
    joint_names: list[str] | None
    joint_units: dict | None  # {"position", "velocity", "effort", "damping"}: (n,) unit names
    robot_notes: list[str] | None  # what was assumed of the URDF (effort="0": not stated)
    seed: int
    mode: str
    controller: str
    engine: str
    balanced_inertia: dict | None  # links MuJoCo balanced, and the change in M(q) it made
    duration_s: float
    requested_duration_s: float
    dt_s: float
    plant_dt_s: float
    controller_period_s: float
    status: str
    message: str
    status_reasons: list[str]  # why the status is degraded, one finding each ([] for ok)
    learning: Learning | None
    plant_check: PlantCheck | None  # the learned V̂ on the plant (the learning keys: the model)
    rise_gain_condition: GainCondition | None
    tracking: Tracking
    task_space: TaskSpace | None  # the reference's frame, plant against reference, mm and deg
    peak_torque_Nm: list[float] | None
    effort_Nm: list[float]
    effort_source: list[str]
    peak_torque_over_effort: list[float] | None
    clipped_steps: int
    velocity: dict | None  # each joint's velocity limit, the plant's and the reference's peak
    reference_check: dict | None  # the reference's position, velocity, torque against limits
    oscillation: dict | None  # high-frequency velocity error and torque at the run's end
    gain_design: dict | None
    feedforward: str
    reference_blend_s: float
    cost_u: float | None
    cost_u_eff: float | None
    faults: FaultReport | None
    sensors: dict | None  # what [sensors] applied: encoders, velocity, clock, missed samples
    watchdog: dict | None  # its events (time_s, reason, action), resets, held samples
    joint_limits: dict | None  # the reference kept inside them, joints slowed, excursions
    plant_friction: dict | None  # the plant's friction per joint, its model, its solver
    friction_identified: dict | None  # what feedforward = "identify" found, against the plant's
    expectations: Expectations | None
    wall_time_s: float

    @property
    def success(self) -> bool:
        """True when the run finished without diverging (``"ok"``, or ``"degraded"``)."""
        return self.status in ("ok", "degraded")

    def to_dict(self) -> dict:
        """The ``summary.json`` layout: the learning keys at the top level, in order."""
        out = {}
        for name in _fields(Summary):
            value = getattr(self, name)
            if name == "learning":
                learned = dataclasses.asdict(value) if value is not None else {}
                out.update({k: learned.get(k) for k in LEARNING_KEYS})
            elif isinstance(value, Expectations):
                out[name] = value.to_dict()
            elif dataclasses.is_dataclass(value):
                out[name] = dataclasses.asdict(value)
            else:
                out[name] = value
        return out

    @classmethod
    def from_dict(cls, data: dict) -> Summary:
        """A summary from the ``summary.json`` layout."""
        values = {k: data.get(k) for k in _fields(cls)}
        values["learning"] = Learning.from_dict(data)
        values["plant_check"] = _build(PlantCheck, values["plant_check"])
        values["rise_gain_condition"] = _build(GainCondition, values["rise_gain_condition"])
        values["tracking"] = _build(Tracking, _named_window(values["tracking"] or {}))
        values["task_space"] = TaskSpace.from_dict(values["task_space"])
        values["faults"] = _build(FaultReport, values["faults"])
        values["expectations"] = Expectations.from_dict(values["expectations"])
        values["status_reasons"] = values["status_reasons"] or []
        return cls(**values)

    def to_json(self) -> bytes:
        """Strict JSON text (non-finite numbers as null)."""
        return json_bytes(self.to_dict())

    @classmethod
    def load(cls, path: str | Path) -> Summary:
        """Read a ``summary.json``."""
        return cls.from_dict(json.loads(Path(path).read_text(encoding="utf-8")))


def _named_window(tracking: dict) -> dict:
    """``tracking`` of a file naming the late window by its start (5 s): as the late window."""
    old = tracking.get("max_abs_error_after_5s_rad")
    if old is None or "max_abs_error_late_rad" in tracking:
        return tracking
    return {**tracking, "max_abs_error_late_rad": old, "late_start_s": 5.0}  # [s] from the name


#: The learning figures, at the top level of ``summary.json``.
LEARNING_KEYS = _fields(Learning)


def summary_keys() -> tuple[str, ...]:
    """The top-level keys of ``summary.json``, in order."""
    keys = []
    for name in _fields(Summary):
        keys.extend(LEARNING_KEYS if name == "learning" else (name,))
    return tuple(keys)
