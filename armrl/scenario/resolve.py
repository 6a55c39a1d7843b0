"""The second step of reading a scenario: its tables resolved against the robot.

:func:`resolve` turns the tables of :func:`armrl.scenario.files.parse_file` into a
:class:`Scenario`: every value checked and sized for the robot, fractions of joint ranges and of
effort limits turned into numbers, per-inertia gains and ``R_bandwidth`` into matrices, ``P`` into
``Q``, ``gains = "auto"`` into designed gains. The objects a seed drives (initial state, weights,
random disturbance, extrapolation states) are built later, from the scenario and its ``seed``
(:mod:`armrl.core.seeds`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armrl.control.basis import BasisSpec
from armrl.control.reference import REFERENCES, MotionContext, ReferenceSpec, read_reference
from armrl.plant.disturbance import DisturbanceSpec, read_disturbance
from armrl.plant.faults import FaultSpec
from armrl.plant.sensors import DEFAULT_CUTOFF, SensorSpec, coarse_encoders, widest_cutoff
from armrl.robot.model import Robot
from armrl.scenario.control import read_controller, read_cost, read_learning, scaled, start_range
from armrl.scenario.files import parse_dict
from armrl.scenario.reader import Reader
from armrl.scenario.sections import (
    read_expect,
    read_faults,
    read_initial,
    read_probe,
    read_sensors,
    read_simulation,
    read_uncertainty,
)
from armrl.scenario.specs import (
    ControllerSpec,
    InitialSpec,
    LearningSpec,
    ProbeSpec,
    SimulationSpec,
    UncertaintySpec,
)


@dataclass(frozen=True)
class Scenario:
    """A resolved scenario. ``n`` is the robot's number of joints.

    Attributes:
        name, source: the scenario's name, and the file (or ``"<dict>"``) it came from.
        robot: the robot's name, or the absolute path of its URDF.
        lock: the patterns of the joints locked.
        table: the scenario's tables as parsed (``extends`` merged, overrides applied): what
            :func:`armrl.scenario.write_scenario` writes and resolving again reproduces.
        model: the robot, loaded once (the plant works on a copy of it).
    """

    name: str
    source: str
    robot: str
    duration: float  # [s]
    seed: int
    mode: str
    simulation: SimulationSpec
    initial: InitialSpec
    reference: ReferenceSpec
    disturbance: DisturbanceSpec
    Q: np.ndarray | None  # (2n, 2n); None: no [cost]
    R: np.ndarray | None  # (n, n)
    controller: ControllerSpec
    learning: LearningSpec | None  # None: no [learning], for a controller that does not learn
    probe: ProbeSpec
    uncertainty: UncertaintySpec
    n: int = 0
    lock: tuple[str, ...] = ()
    faults: FaultSpec = field(default_factory=FaultSpec)
    sensors: SensorSpec = field(default_factory=SensorSpec)
    expect: dict = field(default_factory=dict)
    table: dict = field(default_factory=dict, repr=False, compare=False)
    model: Robot | None = field(default=None, repr=False, compare=False)

    @property
    def period(self) -> float:
        """The controller's sampling period [s] as :func:`armrl.simulate` samples it.

        A whole number of plant steps: ``round(1 / (controller_rate dt)) dt``; the samples are at
        ``t = k period`` for ``k`` in ``range(steps)``.
        """
        sim = self.simulation
        return round(1.0 / (sim.controller_rate * sim.dt)) * sim.dt

    @property
    def steps(self) -> int:
        """The number of controller samples of a run (``duration / period``, rounded down)."""
        return int(np.floor(self.duration / self.period + 1e-9))

    def with_overrides(self, **overrides) -> Scenario:
        """A copy with values replaced (``seed``, ``duration``, ``mode``, ``name``, ``engine``).

        A new duration or engine is resolved again from :attr:`table` (the gain design depends
        on the duration), as ``load_scenario(path, duration=...)`` would; the others change
        nothing else. To change a section, change the table and resolve it
        (``scenario_from_dict({**sc.table, ...})``): the table is what is resolved again and
        written beside the results.
        """
        if "robot" in overrides:
            Reader(self.source).fail("robot", "load the scenario again to change its robot")
        table = parse_dict(self.table, self.source, overrides=overrides)
        if table["duration"] != self.duration or "engine" in overrides:
            return resolve(table, self.source, self.model)
        replace = {k: table[k] for k in ("seed", "mode", "name")}
        return dataclasses.replace(self, **replace, table=table)

    def to_dict(self) -> dict:
        """The resolved values as plain data (arrays as lists, objects by name)."""
        skip = ("table", "model")
        return _plain({f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                       if f.name not in skip})  # fmt: skip


def _plain(value):
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        value = {f.name: getattr(value, f.name) for f in dataclasses.fields(value)}
    if hasattr(value, "to_dict") and not isinstance(value, dict):
        value = value.to_dict()
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if callable(value) or not isinstance(value, str | int | float | bool | type(None)):
        return getattr(value, "__name__", type(value).__name__)
    return value


def _motion_context(got: dict, source: str, initial, simulation) -> MotionContext:
    """What a kind that builds its motion before the run reads besides its table."""
    stated = got["controller"].get("velocity_limits")  # checked by the controller's reader
    return MotionContext(
        folder=None if source.startswith("<") else Path(source).resolve().parent,
        start=None if initial.on_reference else initial.q,
        period=1.0 / simulation.controller_rate,
        duration=float(got["duration"]),
        velocity_limits=stated if isinstance(stated, str) else "refuse",
    )


def _starts_on_reference(initial: InitialSpec, reference: ReferenceSpec, table: dict):
    """A motion starts where it begins unless ``[initial]`` says where the robot is."""
    if getattr(REFERENCES[reference.kind], "starts_on_reference", False) and (
        "q" not in table.get("initial", {})
    ):
        return dataclasses.replace(initial, on_reference=True)
    return initial


def _read_sensors(rd: Reader, table: dict, simulation: SimulationSpec, robot: Robot):
    """``[sensors]``, its encoders fine enough for the robot's joints (every joint named)."""
    sensors = read_sensors(rd, table.get("sensors", {}), simulation.controller_rate)
    coarse = coarse_encoders(sensors, robot)
    if coarse:
        keys = " and ".join(dict.fromkeys(f"sensors.{key}" for key, _ in coarse))
        rd.fail(keys, "the encoders are too coarse: " + "; ".join(p for _, p in coarse))
    return sensors


def _chosen_cutoff(sensors: SensorSpec, ctrl: ControllerSpec, rate: float) -> SensorSpec:
    """``velocity_cutoff = "auto"``: the design's cut-offs, else the default one (at ``rate``)."""
    if not sensors.auto_cutoff:
        return sensors
    chosen = ctrl.design.velocity_cutoff if ctrl.design is not None else None
    fallback = min(DEFAULT_CUTOFF, widest_cutoff(rate))  # [Hz]
    return dataclasses.replace(sensors, velocity_cutoff=chosen or fallback)


def _learning(rd: Reader, table: dict, robot: Robot, ctrl: ControllerSpec, reference):
    """``(Q, R, learning)``: the cost, and the learning with the ground truth's weights.

    Without ``[learning]`` the learning is None (a scenario for a controller that does not
    learn), and without ``[cost]`` too, ``Q`` and ``R``.
    """
    if "cost" not in table:
        if "learning" in table:
            rd.fail("cost", "is required with [learning] (the cost the learning minimises)")
        return None, None, None
    Q, R, exact = read_cost(rd, table["cost"], robot, ctrl, reference)
    if "learning" not in table:
        return Q, R, None
    learning = read_learning(rd, table["learning"], robot, reference)
    named = isinstance(learning.basis, BasisSpec) and learning.basis.kind == "inertia"
    if learning.exact_weights is None and exact is not None and named:
        learning = dataclasses.replace(learning, exact_weights=exact)
    return Q, R, learning


def resolve(table: dict, source: str, robot: Robot) -> Scenario:
    """Resolve a scenario's parsed ``table`` against ``robot`` (loaded with its locked joints).

    Raises:
        ScenarioError: any missing, unknown or invalid key of a section.
    """
    rd = Reader(source)
    simulation = read_simulation(rd, table.get("simulation", {}))
    initial = read_initial(rd, table.get("initial", {}), robot)
    duration = float(table["duration"])
    context = _motion_context(table, source, initial, simulation)
    reference = read_reference(rd, "reference", table["reference"], robot, context)
    initial = _starts_on_reference(initial, reference, table)
    disturbance = read_disturbance(rd, "disturbance", table.get("disturbance", {}), robot)
    uncertainty = read_uncertainty(rd, table.get("uncertainty", {}), robot)
    rate = simulation.controller_rate  # [Hz]
    if duration < 1.0 / rate:  # [s]: not one step
        rd.fail("duration", f"must be at least one controller period, 1/{rate:g} s; "
                f"got {duration:g} s")  # fmt: skip
    sensors = _read_sensors(rd, table, simulation, robot)
    auto = {  # what gains = "auto" designs from: the controller's model, not the plant
        "model": scaled(robot, uncertainty),
        "disturbance": disturbance,
        "period": 1.0 / rate,
        "horizon": duration,
        "start_range": start_range(initial),
        "sensors": sensors,
        "kinds": tuple(j.kind for j in robot.joints),
    }
    ctrl = read_controller(rd, table["controller"], robot, reference, auto)
    Q, R, learning = _learning(rd, table, robot, ctrl, reference)
    return Scenario(
        name=table["name"], source=source, robot=table["robot"], lock=tuple(table["lock"]),
        duration=duration, seed=table["seed"], mode=table["mode"], simulation=simulation,
        initial=initial, reference=reference, disturbance=disturbance, Q=Q, R=R,
        controller=ctrl, learning=learning, probe=read_probe(rd, table.get("probe", {})),
        uncertainty=uncertainty, n=robot.nv, faults=read_faults(rd, table.get("faults", {}), robot),
        sensors=_chosen_cutoff(sensors, ctrl, rate),
        expect=read_expect(rd, table.get("expect", {}), robot, duration), table=table, model=robot,
    )  # fmt: skip
