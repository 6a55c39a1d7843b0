"""Readers of the scenario's plain sections, resolved against the robot.

Simulation, initial state, uncertainty, probe, sensors, faults and expectations.
"""

from __future__ import annotations

import re

from armrl.core.errors import ArmrlError
from armrl.plant.engines import ENGINES, check_engine
from armrl.plant.faults import FaultSpec
from armrl.plant.sensors import FILTERS, VELOCITY_SOURCES, SensorSpec, widest_cutoff
from armrl.results.tracking import SCALARS, WINDOWS
from armrl.robot.model import Robot, joint_ranges
from armrl.scenario.reader import Reader
from armrl.scenario.specs import InitialSpec, ProbeSpec, SimulationSpec, UncertaintySpec


def read_simulation(rd: Reader, value) -> SimulationSpec:
    """The ``[simulation]`` table; the periods must divide each other."""
    got = rd.keys(
        "simulation",
        value,
        {
            "dt": lambda k, v: rd.number(k, v, positive=True),
            "controller_rate": lambda k, v: rd.number(k, v, positive=True),
            "integrator": lambda k, v: rd.choice(k, v, ("rk4", "euler")),
            "log_rate": lambda k, v: rd.number(k, v, positive=True),
            "max_speed": lambda k, v: rd.number(k, v, positive=True),
            "engine": lambda k, v: rd.choice(k, v, tuple(ENGINES)),
            "joint_limits": rd.boolean,
            "balance_inertia": rd.boolean,
            "mujoco_friction": lambda k, v: rd.choice(k, v, ("stiff", "default")),
        },
    )
    spec = SimulationSpec(**got)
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


def _random_or_vector(rd: Reader, n: int):
    def read(key, value):
        if isinstance(value, str) and value == "random":
            return None
        return rd.vector(key, value, n)

    return read


def read_initial(rd: Reader, value, robot: Robot) -> InitialSpec:
    """The ``[initial]`` table: vectors, ``"random"`` in ranges, or ``q = "reference"``."""
    n = robot.nv
    table = rd.table("initial", value)
    if "q_range_fraction" in table:  # of each joint's range: (low (n,), high (n,))
        if "q_range" in table:
            rd.fail("initial.q_range_fraction", "give q_range_fraction or q_range, not both")
        f0, f1 = rd.interval("initial.q_range_fraction", table.pop("q_range_fraction"))
        if f0 < 0 or f1 > 1:
            rd.fail("initial.q_range_fraction", f"must lie in [0, 1], got {[f0, f1]}")
        lo, hi = joint_ranges(robot)
        table["q_range"] = (lo + f0 * (hi - lo), lo + f1 * (hi - lo))
    ranges = {  # checked, and unused where the start is not drawn (a base file may give them)
        "q_range": lambda k, v: v if isinstance(v, tuple) else rd.interval(k, v),
        "dq_range": rd.interval,
    }
    if isinstance(table.get("q"), str) and table["q"] == "reference":
        table.pop("q")
        if table.pop("dq", "reference") != "reference":
            rd.fail("initial.dq", 'is set by q = "reference"; remove it (or say "reference")')
        return InitialSpec(on_reference=True, **rd.keys("initial", table, ranges))
    got = rd.keys(
        "initial",
        table,
        {"q": _random_or_vector(rd, n), "dq": _random_or_vector(rd, n), **ranges},
    )
    return InitialSpec(**got)


def read_faults(rd: Reader, value, robot: Robot) -> FaultSpec:
    """The ``[faults]`` table; ``payload_link`` one of the robot's frames that a joint moves."""
    nonneg = lambda k, v: rd.number(k, v, nonnegative=True)  # noqa: E731

    def moving(key, v):
        frame = rd.choice(key, v, robot.frames)
        if robot.kinematics.body(frame) == 0:
            rd.fail(key, f"{frame!r} is fixed to the base; name a link a joint moves, e.g. "
                    f"{robot.tool_frame!r}")  # fmt: skip
        return frame

    got = rd.keys(
        "faults",
        value,
        {
            "sensor_noise_q": nonneg,
            "sensor_noise_dq": nonneg,
            "torque_saturation": rd.boolean,
            "payload_mass": nonneg,
            "payload_time": nonneg,
            "payload_link": moving,
            "actuator_delay_steps": lambda k, v: rd.integer(k, v, low=0, high=1000),
            "nan_measurement_time": nonneg,
            "nan_weight_time": nonneg,
        },
    )
    return FaultSpec(**got)


def read_sensors(rd: Reader, value, controller_rate: float) -> SensorSpec:
    """The ``[sensors]`` table (``controller_rate`` [Hz] bounds the filter's cut-off)."""
    got = rd.keys(
        "sensors",
        value,
        {
            "encoder_counts": lambda k, v: rd.integer(k, v, low=0, high=2**40),
            "linear_resolution": lambda k, v: rd.number(k, v, nonnegative=True),
            "velocity": lambda k, v: rd.choice(k, v, VELOCITY_SOURCES),
            "velocity_filter": lambda k, v: rd.choice(k, v, FILTERS),
            "velocity_filter_order": lambda k, v: rd.integer(k, v, low=1, high=4),
            "velocity_cutoff": lambda k, v: None if v == "auto" else rd.number(k, v, positive=True),
            "jitter": lambda k, v: rd.number(k, v, nonnegative=True, high=0.49),
            "missed_samples": lambda k, v: rd.number(k, v, nonnegative=True, high=0.5),
        },
    )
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


def read_expect(rd: Reader, value, robot: Robot) -> dict:
    """Bounds on the run's figures, and how they are measured (``settle_band``, ``late_start``).

    A bound is a number, or for a per-joint window one bound per joint. ``settle_band`` is one
    band per joint, each in its unit, or a number for every joint (refused for a robot with joints
    of both kinds, rad and m); it is kept ``(n,)``.
    """
    n, table = robot.nv, rd.table("expect", value)
    for key in table:  # a window's start in the name, as files had it: say what it is now
        old = re.fullmatch(r"max_abs_error_after_(\d+(?:\.\d+)?)s_rad", str(key))
        if old:
            rd.fail(f"expect.{key}", f"is now max_abs_error_late_rad, with late_start = "
                    f"{old[1]} [s] (the window's start, 5 by default)")  # fmt: skip

    def per_joint(key, v):
        if isinstance(v, list):
            return rd.vector(key, v, n, nonnegative=True).tolist()
        return rd.number(key, v, nonnegative=True)

    def band(key, v):
        kinds = {u.position for u in robot.units}
        if not isinstance(v, list) and len(kinds) > 1:
            rd.fail(key, f"give one band per joint, each in its unit ({', '.join(sorted(kinds))})"
                    f"; got the number {v!r}")  # fmt: skip
        return rd.vector(key, v, n, positive=True).tolist()

    spec = {key: (lambda k, v: rd.number(k, v, nonnegative=True)) for key in SCALARS}
    spec.update({key: per_joint for key in WINDOWS})
    spec["status"] = lambda k, v: rd.choice(k, v, ("ok", "degraded", "diverged"))
    spec["settle_band"] = band
    spec["late_start"] = lambda k, v: rd.number(k, v, nonnegative=True)
    return rd.keys("expect", table, spec)


def read_probe(rd: Reader, value) -> ProbeSpec:
    """The ``[probe]`` table."""
    got = rd.keys(
        "probe",
        value,
        {
            "amplitude": lambda k, v: rd.number(k, v, nonnegative=True),
            "frequencies": lambda k, v: tuple(
                rd.array(k, v, (len(v) if isinstance(v, list) else 1,)).tolist()
            ),
            "until": lambda k, v: rd.number(k, v, nonnegative=True),
        },
    )
    return ProbeSpec(**got)


def read_uncertainty(rd: Reader, value, robot: Robot) -> UncertaintySpec:
    """The ``[uncertainty]`` table (frictions also as ``*_effort_fraction``)."""
    n = robot.nv
    table = rd.table("uncertainty", value)
    frictions = ("viscous_friction", "coulomb_friction")
    unstated = tuple(f"unstated_{k}" for k in frictions)
    rd.effort_fractions("uncertainty", table, frictions + unstated, robot)

    def vector(key, value):
        return rd.vector(key, value, n, nonnegative=True)

    def scale(key, value):
        return rd.number(key, value, nonnegative=True)

    got = rd.keys(
        "uncertainty",
        table,
        {
            "mass_scale": lambda k, v: rd.number(k, v, positive=True),
            "inertia_scale": lambda k, v: rd.number(k, v, positive=True),
            **{k: vector for k in frictions + unstated},
            **{f"{k}_scale": scale for k in frictions},
            "static_friction_ratio": lambda k, v: rd.number(k, v, low=1.0),
            "stribeck_velocity": lambda k, v: rd.number(k, v, positive=True),
        },
    )
    return UncertaintySpec(**got)
