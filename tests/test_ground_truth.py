"""The closed-form ground truth, and the robot-relative keys of ground_truth.toml."""

import numpy as np
import pytest
from conftest import SCENARIOS

import armrl
from armrl.errors import ArmrlError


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


def test_locked_joints_are_fixed():
    full = armrl.load_robot("panda")
    arm = armrl.load_robot("panda", lock=["*finger*"])
    assert (full.nv, arm.nv) == (9, 7)
    q = np.array([0.1, -0.5, 0.2, -2.0, 0.3, 1.5, 0.4])
    np.testing.assert_allclose(
        arm.mass_matrix(q), full.mass_matrix(np.r_[q, 0, 0])[:7, :7], atol=1e-12
    )


def test_ground_truth_scenario_follows_the_robot():
    sc = armrl.load_scenario(SCENARIOS / "ground_truth.toml", robot="panda")
    assert sc.n == 7 and sc.lock
    lo, hi = (
        armrl.load_robot("panda", lock=sc.lock).lower,
        armrl.load_robot("panda", lock=sc.lock).upper,
    )
    np.testing.assert_allclose(sc.reference.offset, 0.5 * (lo + hi))
    np.testing.assert_allclose(sc.reference.amplitude, 0.075 * (hi - lo))
    assert sc.learning.exact_weights is not None and sc.learning.extrapolation_points == 4 * 56
    assert sc.initial.on_reference
    assert np.all(sc.controller.ks > -1.0)


@pytest.mark.parametrize(
    "robot, file",
    [
        ("ur5", "ground_truth.toml"),
        ("panda", "ground_truth.toml"),
        ("double_pendulum", "ground_truth_light.toml"),
    ],
)
def test_ground_truth_learns_the_exact_weights(robot, file):
    sc = armrl.load_scenario(SCENARIOS / file, robot=robot)
    s = armrl.simulate(sc, progress=False).summary
    assert s["status"] == "ok" and s["branch"] == "stabilizing"
    assert s["max_weight_error"] <= 0.01
