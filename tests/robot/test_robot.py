import numpy as np
import pytest
from conftest import PAPER_ARM, paper_dynamics

import armrl
from armrl.core.errors import RobotError


def test_paper_arm_matches_eq_28(rng):
    robot = armrl.load_robot(PAPER_ARM)
    assert (robot.nq, robot.nv) == (2, 2)
    for _ in range(50):
        q, dq = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-5, 5, 2)
        M, C, Gv = paper_dynamics(q, dq)
        np.testing.assert_allclose(robot.mass_matrix(q), M, atol=1e-9, rtol=0)
        np.testing.assert_allclose(robot.coriolis_matrix(q, dq), C, atol=1e-9, rtol=0)
        np.testing.assert_allclose(robot.gravity(q), Gv, atol=1e-9, rtol=0)
        np.testing.assert_allclose(robot.mass_matrix_inverse(q), np.linalg.inv(M), atol=1e-9)


def test_paper_arm_by_name_is_the_same_file():
    assert armrl.load_robot("paper_arm").nv == 2


@pytest.mark.parametrize("name", ["panda", "ur5", "ur10", "kinova", "double_pendulum"])
def test_example_robots_load_with_one_coordinate_per_joint(name, rng):
    robot = armrl.load_robot(name, lock=["*finger_joint2"])  # panda's mimic joint
    assert robot.nq == robot.nv == len(robot.joint_names) >= 2
    q = np.clip(rng.uniform(-1, 1, robot.nq), robot.lower, robot.upper)
    dq = rng.uniform(-1, 1, robot.nv)
    M = robot.mass_matrix(q)
    assert np.linalg.eigvalsh(M).min() > 0
    # M q̈ + C q̇ + G + F = τ, checked against Pinocchio's forward dynamics
    tau = rng.uniform(-5, 5, robot.nv)
    ddq = robot.forward_dynamics(q, dq, tau)
    lhs = M @ ddq + robot.coriolis_matrix(q, dq) @ dq + robot.gravity(q) + robot.friction(dq)
    np.testing.assert_allclose(lhs, tau, atol=1e-8 * max(1.0, np.abs(tau).max()))


def test_continuous_joints_are_unbounded_angles():
    robot = armrl.load_robot("kinova")
    kinds = {j.name: j.kind for j in robot.joints}
    continuous = [i for i, j in enumerate(robot.joints) if j.kind == "continuous"]
    assert continuous, kinds
    assert np.all(np.isinf(robot.lower[continuous])) and np.all(np.isinf(robot.upper[continuous]))


def test_coriolis_is_christoffel_form(rng):
    """Ṁ = C + Cᵀ (finite differences of M along q̇)."""
    robot = armrl.load_robot("ur5")
    q, dq = rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6)
    h = 1e-6
    M_dot = (robot.mass_matrix(q + h * dq) - robot.mass_matrix(q - h * dq)) / (2 * h)
    C = robot.coriolis_matrix(q, dq)
    np.testing.assert_allclose(M_dot, C + C.T, atol=1e-6)


def test_scaled_copy_changes_inertia_only_of_the_copy(rng):
    robot = armrl.load_robot(PAPER_ARM)
    q = rng.uniform(-1, 1, 2)
    scaled = robot.scaled(mass_scale=2.0, inertia_scale=2.0)
    np.testing.assert_allclose(scaled.mass_matrix(q), 2.0 * robot.mass_matrix(q), rtol=1e-12)
    np.testing.assert_allclose(scaled.gravity(q), 2.0 * robot.gravity(q), rtol=1e-12)
    np.testing.assert_allclose(robot.mass_matrix(q), armrl.load_robot(PAPER_ARM).mass_matrix(q))


ARM = """<robot name="a"><link name="base"/>
<link name="l1"><inertial><mass value="{mass}"/>
<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
<joint name="j1" type="{kind}"><parent link="base"/><child link="{child}"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1" effort="10" velocity="1"/></joint></robot>"""


@pytest.mark.parametrize(
    "text, needle",
    [
        ("this is not xml", "not well-formed XML"),
        ("<robot name='a'></robot>", "no <link>"),
        (ARM.format(mass=1, ixx=1, kind="floating", child="l1"), "joint 'j1' has type 'floating'"),
        (ARM.format(mass=1, ixx=1, kind="planar", child="l1"), "joint 'j1' has type 'planar'"),
        (ARM.format(mass=1, ixx=1, kind="revolute", child="nowhere"), "child link 'nowhere'"),
        (ARM.format(mass=-1, ixx=1, kind="revolute", child="l1"), "link 'l1' has mass -1"),
        (ARM.format(mass=1, ixx=-3, kind="revolute", child="l1"), "not positive semi-definite"),
        ("<!DOCTYPE r [<!ENTITY x 'y'>]><robot name='a'/>", "entities"),
    ],
)
def test_bad_urdf_names_the_problem(tmp_path, text, needle):
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(RobotError, match=needle) as info:
        armrl.load_robot(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_unknown_robot_name():
    with pytest.raises(RobotError, match="not a known robot name"):
        armrl.load_robot("no_such_robot")


# Two moving links, a massless base that carries inertia (as PyBullet's KUKA iiwa has) and a
# massless flange (as its Panda's link8); {m2}, {i2}: the second link's mass and inertia.
MASSLESS = """<robot name="m">
<link name="world"/>
<link name="base"><inertial><mass value="0"/>
<inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/></inertial></link>
<joint name="weld" type="fixed"><parent link="world"/><child link="base"/></joint>
<link name="l1"><inertial><origin xyz="0.2 0 0"/><mass value="1"/>
<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
<limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
<link name="l2"><inertial><origin xyz="0.2 0 0"/><mass value="{m2}"/>
<inertia ixx="{i2}" ixy="0" ixz="0" iyy="{i2}" iyz="0" izz="{i2}"/></inertial></link>
<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.4 0 0"/>
<axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
<link name="flange"><inertial><mass value="0"/>
<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
<joint name="mount" type="fixed"><parent link="l2"/><child link="flange"/></joint>
</robot>"""


def test_massless_frames_and_bases_are_accepted_as_pinocchio_does(tmp_path):
    path = tmp_path / "m.urdf"
    path.write_text(MASSLESS.format(m2=0.5, i2=0.002))
    robot = armrl.load_robot(path)
    assert robot.joint_names == ("j1", "j2")
    assert np.linalg.eigvalsh(robot.mass_matrix(np.array([0.3, -0.7]))).min() > 0


def test_a_joint_that_moves_no_mass_is_refused_by_name(tmp_path):
    path = tmp_path / "m.urdf"
    path.write_text(MASSLESS.format(m2=0, i2=0))
    with pytest.raises(RobotError, match="joint 'j2' moves no mass") as info:
        armrl.load_robot(path)
    assert "lock" in str(info.value) and "\n" not in str(info.value)
