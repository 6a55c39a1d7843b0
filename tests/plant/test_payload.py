"""A payload fault's mass goes at the named frame's origin, in both engines."""

import numpy as np
import pytest
from conftest import SCENARIOS

import armrl
from armrl.plant.mujoco_plant import MujocoPlant
from armrl.scenario.files import parse_file


def _plant(engine: str):
    table = parse_file(SCENARIOS / "track.toml", {"duration": 0.1})  # the UR5
    table = {**table, "simulation": {**table.get("simulation", {}), "engine": engine}}
    scenario = armrl.scenario_from_dict(table)
    return armrl.make_plant(scenario, armrl.scenario_disturbance(scenario))


def _mass_properties(plant, frame: str) -> np.ndarray:
    """The carrying body's mass [kg] and centre of mass ``(3,)`` [m] after 2 kg at ``frame``."""
    plant.add_payload(2.0, frame)
    joint = plant.robot.kinematics.body(frame)
    if isinstance(plant, MujocoPlant):  # MuJoCo's own body, as it will step it
        m, index = plant._m, plant.robot.joint_names.index(plant.robot.model.names[joint])
        b = m.jnt_bodyid[plant._joints[index]]
        return np.array([m.body_mass[b], *m.body_ipos[b]])
    inertia = plant.robot.model.inertias[joint]
    return np.array([inertia.mass, *inertia.lever])


@pytest.mark.parametrize("engine", ["pinocchio", "mujoco"])
def test_two_frames_on_one_body_carry_the_payload_at_their_own_origins(engine):
    robot = _plant(engine).robot
    frames = ("tool0", "wrist_3_link")
    assert robot.kinematics.body(frames[0]) == robot.kinematics.body(frames[1])  # one body
    tool, wrist = (_mass_properties(_plant(engine), f) for f in frames)
    assert tool[0] == pytest.approx(wrist[0])  # the same mass
    assert np.abs(tool[1:] - wrist[1:]).max() > 1e-3  # [m] but not at the same place
    model = robot.model
    placed = model.frames[model.getFrameId("tool0")]
    assert np.linalg.norm(placed.placement.translation) > 1e-3  # tool0 is off its joint's origin


def test_the_engines_put_the_payload_at_the_same_place():
    for frame in ("tool0", "wrist_3_link"):
        pin_side = _mass_properties(_plant("pinocchio"), frame)
        np.testing.assert_allclose(_mass_properties(_plant("mujoco"), frame), pin_side, atol=1e-12)


def test_the_payload_links_choices_are_the_frames_a_joint_moves():
    table = parse_file(SCENARIOS / "track.toml", {"duration": 0.1})
    with pytest.raises(armrl.ScenarioError, match="faults.payload_link: must be one of") as no:
        armrl.scenario_from_dict({**table, "faults": {"payload_mass": 1.0, "payload_link": "x"}})
    options = str(no.value).split("must be one of ")[1].split(";")[0].split(", ")
    robot = armrl.load_robot("ur5")
    assert "tool0" in options and "wrist_3_link" in options
    assert all(robot.kinematics.body(f) != 0 for f in options)
    assert set(options) < set(robot.frames)  # the base's frames are left out
