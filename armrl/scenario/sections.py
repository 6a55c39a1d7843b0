"""Readers of the scenario's plain sections, resolved against the robot.

Simulation, initial state, uncertainty, probe, sensors, faults and expectations: each table is
parsed by its model (:mod:`armrl.scenario.models`) and its values resolved against the robot.
"""

from __future__ import annotations

import re

import numpy as np

from armrl.core.errors import ArmrlError
from armrl.core.schema import parse
from armrl.plant.engines import check_engine
from armrl.plant.faults import FaultKeys, FaultSpec
from armrl.plant.sensors import SensorKeys, SensorSpec, widest_cutoff
from armrl.results.tracking import WINDOWS
from armrl.robot.model import Robot, joint_ranges
from armrl.scenario.models import Expect, Initial, Probe, Simulation, Uncertainty
from armrl.scenario.reader import Reader
from armrl.scenario.specs import InitialSpec, ProbeSpec, SimulationSpec, UncertaintySpec


def read_simulation(rd: Reader, value) -> SimulationSpec:
    """The ``[simulation]`` table; the periods must divide each other."""
    spec = SimulationSpec(**dict(parse(Simulation, value, rd.source, "simulation")))
    if spec.joint_limits and spec.engine != "mujoco":
        rd.fail("simulation.joint_limits", 'needs engine = "mujoco" (the Pinocchio plant has none)')
    if spec.balance_inertia and spec.engine != "mujoco":
        rd.fail("simulation.balance_inertia", 'needs engine = "mujoco" (Pinocchio needs none)')
    try:
        check_engine(spec.engine)
    except ArmrlError as exc:
        rd.fail("simulation.engine", str(exc).removeprefix("engine mujoco: "))
    steps = 1.0 / (spec.controller_rate * spec.dt)
    if abs(steps - round(steps)) > 1e-9 * steps or round(steps) < 1:
        rd.fail(
            "simulation.controller_rate",
            f"its period 1/{spec.controller_rate:g} s must be a whole multiple of "
            f"dt = {spec.dt:g} s",
        )
    per_log = spec.controller_rate / spec.log_rate
    if abs(per_log - round(per_log)) > 1e-9 * per_log or round(per_log) < 1:
        rd.fail(
            "simulation.log_rate",
            f"must divide controller_rate = {spec.controller_rate:g} Hz, got {spec.log_rate:g} Hz",
        )
    return spec


def _start(rd: Reader, key: str, value, n: int):
    """A stated ``(n,)`` start, or None for ``"random"``."""
    return None if isinstance(value, str) else rd.vector(f"initial.{key}", value, n)


def read_initial(rd: Reader, value, robot: Robot) -> InitialSpec:
    """The ``[initial]`` table: vectors, ``"random"`` in ranges, or ``q = "reference"``."""
    got = parse(Initial, value, rd.source, "initial")
    q_range = rd.interval("initial.q_range", got.q_range)  # checked where the start is not drawn
    if got.q_range_fraction is not None:  # of each joint's range: (low (n,), high (n,))
        f0, f1 = rd.interval("initial.q_range_fraction", got.q_range_fraction)
        if f0 < 0 or f1 > 1:
            rd.fail("initial.q_range_fraction", f"must lie in [0, 1], got {[f0, f1]}")
        lo, hi = joint_ranges(robot)
        q_range = (lo + f0 * (hi - lo), lo + f1 * (hi - lo))
    dq_range = rd.interval("initial.dq_range", got.dq_range)
    if got.q == "reference":
        if got.dq != "reference" and "dq" in got.model_fields_set:
            rd.fail("initial.dq", 'is set by q = "reference"; remove it (or say "reference")')
        return InitialSpec(q=None, dq=None, q_range=q_range, dq_range=dq_range,
                           on_reference=True)  # fmt: skip
    if got.dq == "reference":
        rd.fail("initial.dq", 'can be "reference" only with q = "reference"')
    n = robot.nv
    return InitialSpec(q=_start(rd, "q", got.q, n), dq=_start(rd, "dq", got.dq, n),
                       q_range=q_range, dq_range=dq_range)  # fmt: skip


def read_faults(rd: Reader, value, robot: Robot) -> FaultSpec:
    """The ``[faults]`` table; ``payload_link`` one of the robot's frames that a joint moves."""
    got = dict(parse(FaultKeys, value, rd.source, "faults"))
    frame = got["payload_link"]
    if frame is not None:
        moved = [f for f in robot.frames if robot.kinematics.body(f) != 0]
        if frame in robot.frames and frame not in moved:
            rd.fail("faults.payload_link", f"{frame!r} is fixed to the base; name a link a joint "
                    f"moves, e.g. {robot.tool_frame!r}")  # fmt: skip
        rd.choice("faults.payload_link", frame, moved)
    return FaultSpec(**got)


def read_sensors(rd: Reader, value, controller_rate: float) -> SensorSpec:
    """The ``[sensors]`` table (``controller_rate`` [Hz] bounds the filter's cut-off)."""
    got = dict(parse(SensorKeys, value, rd.source, "sensors"))
    if got["velocity_cutoff"] == "auto":
        got["velocity_cutoff"] = None
    spec = SensorSpec(**got)
    cutoff = spec.velocity_cutoff
    if spec.velocity == "filtered" and cutoff is not None and cutoff >= 0.5 * controller_rate:
        rd.fail(
            "sensors.velocity_cutoff",
            f"must be below half the controller rate ({0.5 * controller_rate:g} Hz), "
            f'got {spec.velocity_cutoff:g} Hz; lower it ("auto" chooses one at or below '
            f"{widest_cutoff(controller_rate):g} Hz) or raise simulation.controller_rate",
        )
    return spec


def read_expect(rd: Reader, value, robot: Robot, duration: float | None = None) -> dict:
    """Bounds on the run's figures, and how they are measured (``settle_band``, ``late_start``).

    A bound is a number, or for a per-joint window one bound per joint. ``settle_band`` is one
    band per joint, each in its unit, or a number for every joint (refused for a robot with joints
    of both kinds, rad and m); it is kept ``(n,)``. A ``late_start`` given is below the run's
    ``duration`` [s] where that is known (at or past it the late window holds no sample).
    """
    n = robot.nv
    for key in value if isinstance(value, dict) else ():  # a window's start in the name, as
        old = re.fullmatch(r"max_abs_error_after_(\d+(?:\.\d+)?)s_rad", str(key))  # files had it
        if old:
            rd.fail(f"expect.{key}", f"is now max_abs_error_late_rad, with late_start = "
                    f"{old[1]} [s] (the window's start, 5 by default)")  # fmt: skip
    got = parse(Expect, value, rd.source, "expect").given()
    for key in WINDOWS:
        if isinstance(got.get(key), list):
            got[key] = rd.vector(f"expect.{key}", got[key], n, nonnegative=True).tolist()
    if got.get("settle_band") is not None:
        kinds = {u.position for u in robot.units}
        band = got["settle_band"]
        if not isinstance(band, list) and len(kinds) > 1:
            rd.fail("expect.settle_band", f"give one band per joint, each in its unit "
                    f"({', '.join(sorted(kinds))}); got the number {band!r}")  # fmt: skip
        got["settle_band"] = rd.vector("expect.settle_band", band, n, positive=True).tolist()
    late = got.get("late_start")
    if late is not None and duration is not None and late >= duration:
        rd.fail("expect.late_start", f"the late window would be empty; give late_start below "
                f"duration ({duration:g} s), got {late:g} s")  # fmt: skip
    return {k: got[k] for k in Expect.model_fields if k in got}


def read_probe(rd: Reader, value) -> ProbeSpec:
    """The ``[probe]`` table."""
    got = dict(parse(Probe, value, rd.source, "probe"))
    frequencies = got["frequencies"]
    got["frequencies"] = tuple(float(f) for f in np.atleast_1d(frequencies))
    return ProbeSpec(**got)


def read_uncertainty(rd: Reader, value, robot: Robot) -> UncertaintySpec:
    """The ``[uncertainty]`` table (frictions also as ``*_effort_fraction``)."""
    got = dict(parse(Uncertainty, value, rd.source, "uncertainty"))
    for name in [k for k in got if k.endswith("_friction")]:
        fraction = got.pop(f"{name}_effort_fraction")
        where = f"uncertainty.{name}"
        if fraction is not None:
            frac = rd.vector(where + "_effort_fraction", fraction, robot.nv)
            got[name] = rd.product(where + "_effort_fraction", frac, robot.effort_scale(),
                                   "the joints' efforts")  # fmt: skip
        elif got[name] is not None:
            got[name] = rd.vector(where, got[name], robot.nv, nonnegative=True)
    return UncertaintySpec(**got)
