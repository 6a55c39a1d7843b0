"""Each joint's quantities in its own units: rad and N m, or m and N for a prismatic joint."""

from conftest import LIFT_ARM

import armrl


def test_robot_units_follow_each_joint_type():
    robot = armrl.load_robot(LIFT_ARM)
    assert robot.joint_names == ("yaw", "lift", "elbow")
    units = robot.units
    assert [u.position for u in units] == ["rad", "m", "rad"]
    assert [u.velocity for u in units] == ["rad/s", "m/s", "rad/s"]
    assert [u.effort for u in units] == ["N m", "N", "N m"]
    assert [u.damping for u in units] == ["N m s/rad", "N s/m", "N m s/rad"]
    assert [u.prismatic for u in units] == [False, True, False]


def test_continuous_and_locked_joints_keep_revolute_units():
    robot = armrl.load_robot("panda", lock=["*finger*"])
    assert {u.position for u in robot.units} == {"rad"}
