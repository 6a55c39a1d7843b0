"""Frames, their poses and Jacobians on the robot, and the default tool frame."""

import numpy as np
import pinocchio as pin
import pytest
from conftest import SCENARIOS

import armrl
from armrl.core.errors import RobotError


@pytest.mark.parametrize(
    "name, lock, tool",
    [
        ("ur5", [], "tool0"),  # the ROS-Industrial tool frame
        ("panda", ["panda_finger_joint*"], "panda_hand_tcp"),  # *_tcp
        ("xarm7", [], "link_eef"),  # *_eef
        ("kinova", [], "j2s6s200_end_effector"),  # *end_effector
        ("z1", [], "gripperMover"),  # none conventional: the link of the deepest joint
        ("paper_arm", [], "tool"),
    ],
)
def test_the_tool_frame_is_the_conventional_one_else_the_last_link(name, lock, tool):
    assert armrl.load_robot(name, lock=lock).tool_frame == tool


def test_pose_and_jacobian_agree_with_pinocchio_and_with_each_other():
    robot = armrl.load_robot("ur5")
    q = np.random.default_rng(4).uniform(-2, 2, robot.nv)
    p, rot = robot.frame_pose(q)
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    placement = data.oMf[model.getFrameId("tool0")]
    np.testing.assert_allclose(p, placement.translation, atol=1e-15)
    np.testing.assert_allclose(rot, placement.rotation, atol=1e-15)
    jac = robot.frame_jacobian(q, "wrist_2_link")
    assert jac.shape == (6, robot.nv)
    dq, h = np.random.default_rng(5).normal(size=robot.nv), 1e-7  # [rad/s], [s]
    (p1, r1), (p0, r0) = (robot.frame_pose(q + s * h * dq, "wrist_2_link") for s in (1, -1))
    np.testing.assert_allclose((p1 - p0) / (2 * h), jac[:3] @ dq, atol=1e-7)  # linear, base axes
    omega = pin.log3(r1 @ r0.T) / (2 * h)  # the angular velocity in base axes
    np.testing.assert_allclose(omega, jac[3:] @ dq, atol=1e-6)


def test_kinematics_has_data_of_its_own():
    robot = armrl.load_robot("ur5")
    q = np.full(robot.nv, 0.3)
    m = robot.mass_matrix(q)
    robot.frame_pose(-q)
    robot.frame_jacobian(2 * q)
    np.testing.assert_array_equal(robot.data.M[np.triu_indices(robot.nv)],
                                  m[np.triu_indices(robot.nv)])  # fmt: skip
    assert robot.kinematics.data is not robot.data


def test_poses_along_a_motion_are_the_poses_at_each_sample():
    robot = armrl.load_robot("xarm7")
    q = np.random.default_rng(6).uniform(-1, 1, size=(5, robot.nv))
    p, rot = robot.kinematics.poses(q, "link5")
    assert p.shape == (5, 3) and rot.shape == (5, 3, 3)
    for k in range(5):
        pk, rk = robot.frame_pose(q[k], "link5")
        np.testing.assert_array_equal(p[k], pk)
        np.testing.assert_array_equal(rot[k], rk)


def test_an_unknown_frame_is_one_line_listing_the_frames():
    robot = armrl.load_robot("paper_arm")
    with pytest.raises(RobotError) as err:
        robot.frame_pose(np.zeros(2), "gripper")
    text = str(err.value)
    assert "\n" not in text and "no frame 'gripper'" in text
    assert all(name in text for name in robot.frames)


def test_a_scenario_names_its_frame_or_gets_the_robots_frames_in_one_line():
    base = armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=0.1)
    assert base.reference.frame == "tool"
    chosen = armrl.scenario_from_dict({**base.table, "reference": {**base.table["reference"],
                                                                   "frame": "link1"}})  # fmt: skip
    assert chosen.reference.frame == "link1"
    with pytest.raises(armrl.ArmrlError, match=r"reference\.frame: must be one of world, base"):
        armrl.scenario_from_dict({**base.table, "reference": {**base.table["reference"],
                                                              "frame": "hand"}})  # fmt: skip
