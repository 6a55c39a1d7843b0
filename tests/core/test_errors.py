"""Errors carry fields: what a caller reads of an error, it reads there, not in the message."""

import pickle
import sys

import numpy as np
import pytest

import armrl
from armrl.control.basis.polynomial import TermError, monomials
from armrl.control.effort_check import check_effort
from armrl.control.ground_truth import exact_cost
from armrl.core.errors import ArmrlError, EngineError, RobotError, ScenarioError
from armrl.plant.mujoco_plant import import_mujoco

URDF = """<robot name="r">
  <link name="base"/>
  <link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"/></inertial></link>
  <joint name="slider" type="{kind}"><parent link="base"/><child link="a"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
</robot>"""

MJCF = """<mujoco><worldbody><body name="a"><freejoint name="float"/>
  <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody></mujoco>"""


def test_the_message_is_its_subject_and_its_problem():
    error = ArmrlError("must be positive", subject="exact_cost")
    assert str(error) == "exact_cost: must be positive"
    assert (error.subject, error.problem) == ("exact_cost", "must be positive")
    plain = ArmrlError("the whole line")
    assert str(plain) == "the whole line" and plain.subject == "" and plain.problem == str(plain)


@pytest.mark.parametrize(
    ("source", "key", "message"),
    [
        ("a.toml", "simulation.dt", "a.toml: simulation.dt: too big"),
        ("a.toml", "", "a.toml: too big"),
        ("", "simulation.dt", "simulation.dt: too big"),
        ("", "", "too big"),
    ],
)
def test_a_scenario_error_says_its_source_and_key_as_it_did(source, key, message):
    error = ScenarioError(source, key, "too big")
    assert str(error) == message
    assert (error.source, error.key, error.problem) == (source, key, "too big")


def test_the_fields_survive_a_pickle():
    errors = [
        RobotError("URDF arm.urdf", "joint 'j' is odd", joint="j", argument="lock"),
        ScenarioError("a.toml", "simulation.dt", "too big"),
        EngineError("mujoco", "not installed"),
        TermError("'of' must be a list", subject="monomials"),
    ]
    for error in errors:
        back = pickle.loads(pickle.dumps(error))
        assert type(back) is type(error) and str(back) == str(error)
        assert vars(back) == vars(error)


def test_a_urdf_joint_armrl_does_not_support_is_named_in_a_field():
    with pytest.raises(RobotError) as info:
        armrl.load_robot(URDF.format(kind="floating"))
    error = info.value
    assert error.robot == "URDF <URDF text>" and error.joint == "slider"
    assert error.argument is None
    assert error.problem.startswith("joint 'slider' has type 'floating'")
    assert str(error) == f"{error.robot}: {error.problem}"


def test_an_mjcf_free_joint_is_named_in_a_field():
    with pytest.raises(RobotError) as info:
        armrl.load_robot(MJCF)
    assert info.value.joint == "float" and info.value.robot == "MJCF <MJCF text>"


def test_an_armature_that_cannot_be_is_the_armature_argument_s_fault():
    with pytest.raises(RobotError) as info:
        armrl.load_robot("paper_arm", armature=-1.0)
    assert info.value.argument == "armature" and info.value.joint is None
    assert info.value.problem.startswith("armature must be one number >= 0")


def test_an_engine_that_is_not_installed_is_named_in_a_field(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # its import fails
    with pytest.raises(EngineError) as info:
        import_mujoco()
    error = info.value
    assert error.engine == "mujoco" and error.subject == "engine mujoco"
    assert error.problem == "MuJoCo is not installed; install it with `pip install mujoco`"
    assert str(error) == f"engine mujoco: {error.problem}"


def test_exact_cost_is_the_subject_of_its_refusals():
    with pytest.raises(ArmrlError) as info:
        exact_cost(2, P=-1.0, lambda1=1.0, R=1.0)
    assert info.value.subject == "exact_cost"
    assert info.value.problem.startswith("P must be positive definite")


def test_monomials_is_the_subject_of_its_refusals():
    with pytest.raises(TermError) as info:
        monomials(2, ["x"], [2], None)
    assert info.value.subject == "monomials"
    assert info.value.problem.startswith("unknown variable 'x' in 'of'")


def test_the_effort_check_s_subject_is_what_it_is_told():
    robot = armrl.load_robot(URDF.format(kind="prismatic"))  # effort 10 N
    zero = np.zeros(robot.nv)
    with pytest.raises(ArmrlError) as info:
        check_effort(robot, np.full(robot.nv, 20.0), (zero, zero), 0.2, 'gains = "auto"')
    assert info.value.subject == 'gains = "auto"'
    assert info.value.problem.startswith("joint ")
