"""The closed-form ground truth, and the robot-relative keys of ground_truth.toml."""

from pathlib import Path

import numpy as np
import pytest
from conftest import SCENARIOS

import armrl
from armrl.core.errors import ArmrlError
from armrl.robot.source import example_robot_data_share


def test_exact_cost_reproduces_the_papers_q():
    cost = armrl.exact_cost(
        armrl.load_robot("paper_arm"), [[2, -2], [-2, 3]], [[15.6, 10.6], [10.6, 10.4]], 0.25
    )
    np.testing.assert_allclose(
        cost.Q, [[40, 2, -4, 4], [2, 40, 4, -6], [-4, 4, 4, 0], [4, -6, 0, 4]], atol=1e-12
    )


def test_exact_cost_names_the_failing_condition():
    with pytest.raises(ArmrlError, match="Q is not positive definite: 2 \\(P lambda1"):
        armrl.exact_cost(2, np.eye(2), 0.1 * np.eye(2), 10 * np.eye(2))
    with pytest.raises(ArmrlError, match="P must be positive definite"):
        armrl.exact_cost(2, -np.eye(2), np.eye(2), np.eye(2))


def test_structural_zeros_of_the_mass_matrix_leave_the_basis():
    robot = armrl.load_robot("ur5")
    basis = armrl.exact_cost(robot, 1.0, 4.0, 0.5).basis
    assert basis.size == 41 and "s5 s6 M56" not in basis.names  # M56 = 0 at every q


def test_a_wrist_50000_times_lighter_than_the_base_is_learnt_exactly():
    # the roll moves 1e-6 kg m², the yaw 0.056: the extrapolation states span each joint's s by
    # its inertia (extrapolation_balance); with one half-width for all, the roll's weights moved
    # the Bellman error by 2e-5 of the others', and the learning diverged (0.89 from W*, the
    # watchdog resetting it)
    sc = armrl.load_scenario(
        SCENARIOS / "ground_truth.toml",
        robot=Path(__file__).parents[1] / "robots/light_wrist.xml",
        duration=20.0,
    )
    summary = armrl.simulate(sc, progress=False).summary
    assert summary.status == "ok", summary.message
    assert summary.learning.max_weight_error <= 1e-6


def test_locked_joints_are_fixed():
    full = armrl.load_robot("panda", lock=["*finger_joint2"])  # the mimic joint; joint1 moves
    arm = armrl.load_robot("panda", lock=["*finger*"])
    assert (full.nv, arm.nv) == (8, 7)
    q = np.array([0.1, -0.5, 0.2, -2.0, 0.3, 1.5, 0.4])
    np.testing.assert_allclose(
        arm.mass_matrix(q), full.mass_matrix(np.r_[q, 0])[:7, :7], atol=1e-12
    )


def test_ground_truth_scenario_follows_the_robot():
    sc = armrl.load_scenario(SCENARIOS / "ground_truth.toml", robot="panda")
    assert sc.n == 7 and sc.lock
    lo, hi = (
        armrl.load_robot("panda", lock=sc.lock).lower,
        armrl.load_robot("panda", lock=sc.lock).upper,
    )
    np.testing.assert_allclose(sc.reference.params["offset"], 0.5 * (lo + hi))
    np.testing.assert_allclose(sc.reference.params["amplitude"], 0.075 * (hi - lo))
    assert sc.learning.exact_weights is not None and sc.learning.extrapolation_points == 4 * 56
    assert sc.initial.on_reference
    assert np.all(sc.controller.ks > -1.0)


def test_ground_truth_locks_hands_and_nothing_else():
    lock = armrl.load_scenario(SCENARIOS / "ground_truth.toml").lock
    joints = {
        "panda": 7,  # two finger joints locked
        "z1": 6,  # its jointGripper locked
        _example("so_arm_description/urdf/so100.urdf"): 5,  # its gripper locked
        _example("finger_edu_description/robots/finger_edu.urdf"): 3,  # a finger, not a hand
    }
    for robot, n in joints.items():
        assert armrl.load_robot(robot, lock=lock).nv == n, robot


def _example(path):
    """A URDF of example-robot-data that armrl has no name for."""
    return str(example_robot_data_share() / "example-robot-data" / "robots" / path)


# Beyond the Panda and the UR5: light wrists whose couplings M_ij are 1e-4 of the shoulder's
# (ur3, kinova, so100), Coulomb friction (z1), joint damping too stiff for the 1 ms step (xarm7),
# a 2-DOF arm of 1e-3 kg m² (double pendulum), a manipulator named "finger" (finger_edu: the
# lock patterns must not take its joints).
@pytest.mark.parametrize(
    "robot",
    [
        "ur5",
        "panda",
        "ur3",
        "kinova",
        "z1",
        "xarm7",
        "double_pendulum",
        _example("so_arm_description/urdf/so100.urdf"),
        _example("finger_edu_description/robots/finger_edu.urdf"),
    ],
)
def test_ground_truth_learns_the_exact_weights(robot):
    sc = armrl.load_scenario(SCENARIOS / "ground_truth.toml", robot=robot)
    s = armrl.simulate(sc, progress=False).summary.to_dict()
    assert s["status"] == "ok" and s["branch"] == "stabilizing"
    assert s["max_weight_error"] <= 0.01


@pytest.mark.parametrize("robot", ["ur5", "z1"])
def test_ground_truth_tracks_within_a_milliradian(robot):
    """The tracking targets on two arms, one with friction (the docs' results have all thirteen)."""
    s = armrl.simulate(
        armrl.load_scenario(SCENARIOS / "ground_truth.toml", robot=robot), progress=False
    ).summary.to_dict()
    assert s["status"] == "ok" and s["branch"] == "stabilizing"
    assert max(s["tracking"]["max_abs_error_late_rad"]) <= 0.001
    assert max(s["peak_torque_over_effort"]) <= 1.0 and s["clipped_steps"] == 0
    assert s["max_weight_error"] <= 1e-6


def test_the_tuned_paper_case_tracks_within_a_milliradian_inside_the_limits():
    result = armrl.simulate(
        armrl.load_scenario(SCENARIOS / "paper_case1_tuned.toml", seed=3), progress=False
    )
    s = result.summary.to_dict()
    late = result.t >= 10.0
    assert s["status"] == "ok" and s["max_weight_error"] <= 1e-6
    assert np.abs(result.e[late]).max() <= 0.001  # the 100 Hz log, over t >= 10 s
    assert max(s["peak_torque_Nm"]) <= 1000.0 and s["clipped_steps"] == 0


def test_track_holds_its_bars_on_the_ur5():
    s = armrl.simulate(
        armrl.load_scenario(SCENARIOS / "track.toml"), progress=False
    ).summary.to_dict()
    assert s["status"] == "ok" and s["tracking"]["settle_time_s"] <= 1.0
    assert max(s["tracking"]["max_abs_error_late_rad"]) <= 0.005
    assert max(s["peak_torque_over_effort"]) <= 1.0 and s["clipped_steps"] == 0
    assert s["max_weight_error"] <= 1e-6
