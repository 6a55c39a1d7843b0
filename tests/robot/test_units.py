"""Each joint's quantities in its own units: rad and N m, or m and N for a prismatic joint."""

import numpy as np
import pytest
from conftest import LIFT_ARM, SCENARIOS

import armrl
from armrl.commands.compare import table
from armrl.control import RiseGains, gain_condition
from armrl.control import safety_kernel as safety
from armrl.control import step_kernel as sk
from armrl.results.tracking import tracking_metrics
from armrl.robot.units import SETTLE_BAND_M, SETTLE_BAND_RAD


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


LIFT_TEXT = LIFT_ARM.read_text()


def lift_variant(tmp_path, changes: dict[str, str]):
    """The lift arm with each ``old`` text replaced by its ``new`` one (checked to occur)."""
    text = LIFT_TEXT
    for old, new in changes.items():
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def lift_run(tmp_path_factory):
    """0.5 s of track.toml on the lift arm, its elbow's effort "0" (not stated)."""
    path = lift_variant(tmp_path_factory.mktemp("lift"), {'effort="10"': 'effort="0"'})
    scenario = armrl.load_scenario(SCENARIOS / "track.toml", robot=str(path), duration=0.5)
    return scenario, armrl.simulate(scenario, progress=False)


def test_summary_gives_each_joint_its_units(lift_run):
    s = lift_run[1].summary.to_dict()
    assert s["joint_names"] == ["yaw", "lift", "elbow"]
    assert s["joint_units"]["position"] == ["rad", "m", "rad"]
    assert s["joint_units"]["effort"] == ["N m", "N", "N m"]
    assert s["tracking"]["units"] == ["rad", "m", "rad"]
    assert s["rise_gain_condition"]["units"] == ["N m", "N", "N m"]
    # the settle band is per joint, in the joint's unit
    assert s["tracking"]["settle_band"] == [SETTLE_BAND_RAD, SETTLE_BAND_M, SETTLE_BAND_RAD]


def test_effort_zero_is_said_to_be_read_as_not_stated(lift_run):
    notes = lift_run[1].summary.robot_notes
    assert len(notes) == 1 and "'elbow'" in notes[0] and "not stated" in notes[0]
    assert "'lift'" not in notes[0] and "'yaw'" not in notes[0]


def test_gain_condition_holds_per_joint_for_designed_gains(lift_run):
    scenario, result = lift_run
    assert scenario.controller.design is not None  # gains = "auto"
    cond = result.summary.rise_gain_condition
    assert cond.holds is True and cond.failing == []
    # each joint against its own bounds: the disturbance is a share of each joint's effort
    z1 = np.array(cond.zeta1_per_joint)
    assert z1[1] > z1[0] and cond.zeta1 == z1.max()
    for j, joint in enumerate(scenario.controller.design.joints):
        assert cond.gamma1[j] == pytest.approx(joint.gamma1)
        assert joint.gamma1 > cond.required[j]


def test_gain_condition_names_each_failing_joint():
    gains = RiseGains(ks=np.ones(3), lambda2=np.full(3, 10.0), gamma1=np.array([3.0, 30.0, 1.0]))
    report = gain_condition(
        gains, np.array([1.0, 25.0, 0.5]), np.zeros(3), ["yaw", "lift", "elbow"]
    )
    assert report["holds"] is True and report["zeta1"] == 25.0
    report = gain_condition(
        gains, np.array([5.0, 25.0, 5.0]), np.zeros(3), ["yaw", "lift", "elbow"]
    )
    assert report["holds"] is False and report["failing"] == ["yaw", "elbow"]


def test_settle_band_is_each_joint_s_own():
    t = np.linspace(0.0, 1.0, 11)
    e = np.zeros((11, 2))
    e[:, 1] = 0.02  # [m]: inside 0.05 but outside a lift's 0.01 m band
    assert tracking_metrics(t, e, 1.0, None, np.full(2, SETTLE_BAND_RAD))["settle_time_s"] == 0.0
    banded = tracking_metrics(t, e, 1.0, None, np.array([SETTLE_BAND_RAD, SETTLE_BAND_M]))
    assert banded["settle_time_s"] is None


def test_compare_table_names_the_worst_joint_in_its_unit():
    row = {
        "controller": "adp_rise",
        "status": "ok",
        "cost_u_eff": 1.0,
        "max_abs_error_last_half_rad": [1e-3, 4e-3, 1e-4],
        "peak_torque_Nm": [5.0, 50.0, 1.0],
        "joint_names": ["yaw", "lift", "elbow"],
        "joint_units": {"position": ["rad", "m", "rad"], "effort": ["N m", "N", "N m"]},
        "settle_band": [0.05, 0.01, 0.05],
        "effort_Nm": [20.0, 60.0, 10.0],
    }
    text = table([row])
    assert "0.004 m (lift)" in text and "50 N (lift)" in text
    assert "N m" not in text.splitlines()[0]  # the header names no unit for mixed joints


def test_watchdog_names_the_joint_and_its_unit(lift_run):
    scenario = lift_run[0]
    ctrl = armrl.build_controller(scenario)
    q = np.clip(np.zeros(3), ctrl.robot.lower, ctrl.robot.upper)
    ctrl.step(0.0, q, np.zeros(3))
    ctrl.step_state.joint[sk.Joint.U_ACTOR] = [0.0, 1e4, 0.0]  # [N] on the lift, past its 60 N
    ctrl.watchdog.act(safety.ACTOR_PAST_EFFORT, 0.1, q, np.zeros(3), ctrl.robot.mass_matrix(q))
    reason = ctrl.watchdog.events[-1]["reason"]
    assert "of joint 'lift'" in reason and "60 N" in reason and "N m" not in reason


def test_gain_design_reports_each_joint_s_units(lift_run):
    design = lift_run[1].summary.gain_design
    lift = design["joints"][1]
    assert lift["joint"] == "lift" and lift["units"]["torque"] == "N"
    assert lift["units"]["inertia"] == "kg" and design["joints"][0]["units"]["torque"] == "N m"
