"""Scenarios: what to simulate, read from TOML (or a dict), and resolved against the robot.

Owns the file's tables, their checks and the resolved scenario; it reads the specs of every
stage below it (references, bases, gains, disturbances, faults, sensors, engines, tracking
windows) and designs what ``"auto"`` asks for (gains, cut-offs): that is why it sits above the
plant and the controller, and below the loop that runs what it resolved.
May import: plant, control, results, viz, robot, core.
Must not import: sim, commands.

It works in two steps.

1. **Parse** (:mod:`armrl.scenario.files`): the file's tables, ``extends`` merged, overrides
   applied, the top level checked; no robot needed.
2. **Resolve** (:mod:`armrl.scenario.resolve`): every section checked and resolved against the
   robot, which is loaded once, here, and kept in ``scenario.model``.

A bad value raises :class:`~armrl.core.errors.ScenarioError` naming the file, the key and the value.
The references, disturbances and bases a scenario names by ``kind`` are the classes of the
registries :data:`armrl.control.reference.REFERENCES`, :data:`armrl.plant.disturbance.DISTURBANCES`
and :data:`armrl.control.basis.BASES`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from armrl.control.reference import ReferenceSpec
from armrl.core.errors import ArmrlError
from armrl.plant.disturbance import DisturbanceSpec
from armrl.plant.faults import FaultSpec
from armrl.robot.model import Robot, load_robot
from armrl.scenario.control import scaled
from armrl.scenario.files import parse_dict, parse_file, scenario_toml
from armrl.scenario.models import MODES
from armrl.scenario.reader import Reader
from armrl.scenario.resolve import Scenario, resolve
from armrl.scenario.sampled import REFERENCE_FILE, writable_tables
from armrl.scenario.specs import (
    ControllerSpec,
    InitialSpec,
    LearningSpec,
    ProbeSpec,
    SimulationSpec,
    UncertaintySpec,
)

#: Name of the resolved scenario file written beside a run's ``summary.json``.
SCENARIO_FILE = "scenario.toml"


def _resolved(table: dict, source: str) -> Scenario:
    armature = table.get("armature")  # checked with the top level (parse_dict)
    try:
        robot = load_robot(
            table["robot"],
            lock=table["lock"],
            package_dirs=table.get("package_dirs", []),
            armature=armature,
        )
    except ArmrlError as exc:
        key = "armature" if "armature" in str(exc) else "robot"
        Reader(source).fail(key, str(exc))
    return resolve(table, source, robot)


def load_scenario(path: str | Path, **overrides) -> Scenario:
    """Read, check and resolve a scenario TOML file.

    Args:
        path: the file.
        **overrides: top-level values to replace (``seed``, ``duration``, ``mode``, ``name``,
            and ``robot``: a name or a URDF path, relative to the working folder).

    Raises:
        ScenarioError: missing or malformed file, unknown key, or an invalid value.
    """
    return _resolved(parse_file(path, overrides), str(path))


def scenario_from_dict(
    data: dict, source: str = "<dict>", base_dir: Path | None = None
) -> Scenario:
    """Check and resolve a scenario given as nested dicts (the TOML layout).

    Args:
        data: the scenario's tables and keys (values may be arrays, callables, basis objects).
            ``robot`` may be a loaded :class:`~armrl.robot.model.Robot`: it is used as it is (its
            joints locked as it was loaded, so ``lock`` is left out), and the tables keep its
            URDF (its file, or its text) and locked joints, so that the scenario written beside
            the results loads the same robot.
        source: what to call it in messages.
        base_dir: folder that a relative ``robot`` path is resolved against.

    Raises:
        ScenarioError: any missing, unknown or invalid key.
    """
    robot = data.get("robot") if isinstance(data, dict) else None
    if isinstance(robot, Robot):
        table = parse_dict({**data, **_robot_keys(robot, data, source)}, source, base_dir)
        return resolve(table, source, robot)
    return _resolved(parse_dict(data, source, base_dir), source)


def _robot_keys(robot: Robot, data: dict, source: str) -> dict:
    """The top-level keys that name a loaded robot: its URDF, locked joints, package folders."""
    if data.get("lock"):
        Reader(source).fail(
            "lock", "a loaded Robot is used as it was loaded; lock its joints with "
            "armrl.load_robot(..., lock=[...]) and leave lock out"
        )  # fmt: skip
    urdf = robot.source.urdf
    return {
        "robot": str(urdf) if urdf is not None and urdf.suffix == ".urdf" else robot.source.text,
        "lock": list(robot.locked),
        "package_dirs": [str(d) for d in robot.source.package_dirs],
    }


def write_scenario(scenario: Scenario, path: Path) -> None:
    """Write the scenario's tables as TOML; :func:`load_scenario` of it resolves the same run.

    A callable reference (``kind = "custom"``) is sampled at the controller's period into
    ``reference.npz`` beside ``path``, which the file's ``[reference]`` names
    (:mod:`armrl.scenario.sampled`).

    Raises:
        ScenarioError: a value a file cannot hold (a callable other than the reference's, or an
            object given in Python); nothing is written then.
    """
    path = Path(path)
    table, recording = writable_tables(scenario)
    text = scenario_toml(table)
    if recording is not None:
        np.savez(path.parent / REFERENCE_FILE, **recording)
    path.write_text(text, encoding="utf-8")


def scenario_robot(scenario: Scenario) -> Robot:
    """The scenario's robot, its locked joints locked (loaded once, when it was resolved)."""
    return scenario.model


def controller_robot(scenario: Scenario) -> Robot:
    """The controller's model: the scenario's robot with its mass and inertia scales applied."""
    return scaled(scenario_robot(scenario), scenario.uncertainty)


__all__ = [
    "MODES",
    "SCENARIO_FILE",
    "ControllerSpec",
    "DisturbanceSpec",
    "FaultSpec",
    "InitialSpec",
    "LearningSpec",
    "ProbeSpec",
    "ReferenceSpec",
    "Scenario",
    "SimulationSpec",
    "UncertaintySpec",
    "controller_robot",
    "load_scenario",
    "scenario_from_dict",
    "scenario_robot",
    "write_scenario",
]
