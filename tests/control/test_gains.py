"""Gains designed from the robot: the sampled loop's margin, the gain condition, the limits."""

import numpy as np
import pytest
from conftest import SCENARIOS

import armrl
from armrl.control.gains import GainOptions, design_gains, loop_radius
from armrl.control.reference import make_reference
from armrl.robot.model import joint_ranges
from armrl.scenario import controller_robot


def _design(robot_name, **kw):
    sc = armrl.load_scenario(SCENARIOS / "ground_truth.toml", robot=robot_name)
    robot = controller_robot(sc)
    zero = np.zeros(sc.n)
    kw = {"zeta1": zero, "zeta2": zero, **kw}
    return robot, sc, design_gains(robot, 1e-3, make_reference(sc.reference), GainOptions(**kw))


@pytest.mark.parametrize("name", ["paper_arm", "ur5", "panda", "xarm7"])
@pytest.mark.parametrize("schedule", [True, False], ids=["scheduled", "constant"])
def test_the_sampled_loop_has_the_stated_gain_margin(name, schedule):
    robot, sc, design = _design(name, margin=4.0, schedule=schedule)
    lo, hi = joint_ranges(robot)
    # at configurations the design did not sample (inside the reference's sweep) the loop holds
    # with K and with 3.9 K, and not with 8 K: the margin is the one stated, not far more
    configs = np.random.default_rng(7).uniform(
        np.maximum(sc.reference.params["offset"] - sc.reference.params["amplitude"], lo),
        np.minimum(sc.reference.params["offset"] + sc.reference.params["amplitude"], hi),
        size=(16, robot.nv),
    )
    B = np.diag(robot.damping)

    def worst(factor):
        return max(
            loop_radius(M, B, 1e-3, factor * np.diag(np.atleast_1d(design.k(M))) if not schedule
                        else factor * design.k(M))
            for M in map(robot.mass_matrix, configs)
        )  # fmt: skip

    assert worst(1.0) < 1.0 and worst(3.9) < 1.0
    assert worst(8.0) > 1.0


def test_gamma1_meets_the_gain_condition_with_a_margin():
    robot, sc, design = _design("ur5", zeta1=np.full(6, 5.0), zeta2=np.full(6, 20.0))
    for j in design.joints:
        assert j.gamma1 >= 1.5 * (j.zeta1 + j.zeta2 / j.lambda2) * (1 - 1e-12)
        assert j.zeta1 >= 5.0 and j.zeta2 >= 20.0  # the stated bounds are included
        assert j.gamma1 >= 1.5 * (j.rate + j.rate2 / j.lambda2) * (1 - 1e-12)
        assert j.lambda2 <= j.fast_pole / 10 * (1 + 1e-12)


def test_a_damped_joint_s_limit_is_set_by_its_damping():
    robot, _, design = _design("xarm7", schedule=False)
    last = design.joints[-1]  # 1.4e-4 kg m², 2 N m s/rad: m/b = 70 µs, far below 1 ms
    x = last.damping * 1e-3 / (2 * last.inertia_min)
    assert last.loop_limit == pytest.approx(last.damping / np.tanh(x))
    assert last.damping <= last.loop_limit < 1.01 * last.damping


def test_the_design_refuses_what_no_gains_can_do():
    robot = armrl.load_robot("ur5")
    sc = armrl.load_scenario(SCENARIOS / "ground_truth.toml")
    with pytest.raises(armrl.ArmrlError, match="joint 'shoulder_pan_joint' needs about"):
        options = GainOptions(zeta1=np.full(6, 200.0), zeta2=np.zeros(6))
        design_gains(robot, 1e-3, make_reference(sc.reference), options)


def test_the_summary_reports_the_design_per_joint(tmp_path):
    sc = armrl.load_scenario(SCENARIOS / "paper_case1_tuned.toml", duration=0.5)
    s = armrl.simulate(sc, progress=False).summary.to_dict()
    joints = s["gain_design"]["joints"]
    assert [j["joint"] for j in joints] == ["joint1", "joint2"]
    assert s["gain_design"]["gain_margin"] == 4.0
    assert np.allclose([j["lambda1"] for j in joints], [15.6, 10.4])  # the paper's, kept
    assert s["rise_gain_condition"]["holds"] is True
