"""Friction identified online (``feedforward = "identify"``): kernel, scenario key, a run."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import PAPER_ARM_LIMITED

from armrl.control import step_kernel as sk
from armrl.control.friction import IdentifyingFeedforward
from armrl.robot.model import load_robot

PERIOD = 1e-3  # [s]


def _identify(coulomb, viscous, start_coulomb, start_viscous, seconds=20.0, speed=0.5, wave=0.2):
    """Run the identifier against a joint that tracks its reference exactly.

    The torque each step applied is the plant's friction at the velocity, ``c sign(q̇) + b q̇``,
    plus a disturbance (a constant and a sinusoid of ``wave`` times the Coulomb friction): what
    a controller that tracks applies.
    Returns the identifier.
    """
    robot = load_robot(PAPER_ARM_LIMITED)  # 1000 N m drives: the bound, 250 N m, is far off
    robot.friction_coulomb = np.asarray(start_coulomb, float)
    robot.damping = np.asarray(start_viscous, float)
    ff = IdentifyingFeedforward(robot, start=0.5)
    n = robot.nv
    joint = np.zeros((sk.JOINT_ROWS, n))
    period = np.array([PERIOD])
    ff.bind(joint, period, np.eye(n) * 5.0)  # e = s = 0: the measured velocity is the reference's
    frequency = np.array([1.0, 1.3])  # [rad/s]
    for k in range(int(seconds / PERIOD)):
        t = k * PERIOD
        dq = speed * np.cos(frequency * t)
        q, ddq = np.zeros(n), np.zeros(n)
        rigid = ff._rigid(q, dq, ddq)
        joint[sk.Joint.FEEDFORWARD] = ff(q, dq, ddq)
        d = np.asarray(coulomb) * (0.3 + wave * np.sin(2.7 * t))
        joint[sk.Joint.TAU] = (
            rigid + np.asarray(coulomb) * np.sign(dq) + np.asarray(viscous) * dq + d
        )
    return ff


def test_identifies_coulomb_and_viscous_friction_from_the_applied_torque():
    exact = _identify([2.0, 5.0], [1.5, 0.5], [1.0, 1.0], [0.0, 2.0], wave=0.0)
    np.testing.assert_allclose(exact.theta[0], [2.0, 5.0], rtol=1e-3)
    np.testing.assert_allclose(exact.theta[1], [1.5, 0.5], rtol=1e-2)
    # a disturbance of 20 % of the Coulomb friction that a 20 s window does not average out
    ff = _identify([2.0, 5.0], [1.5, 0.5], [1.0, 1.0], [0.0, 2.0])
    np.testing.assert_allclose(ff.theta[0], [2.0, 5.0], rtol=0.02)
    report = ff.report()
    assert report["model_coulomb_Nm"] == [1.0, 1.0]  # the URDF's, where it started
    assert report["coulomb_Nm"] == pytest.approx(list(ff.theta[0]))


def test_friction_the_urdf_overstates_is_projected_to_zero_not_below():
    ff = _identify([0.0, 0.0], [0.0, 0.0], [3.0, 3.0], [2.0, 2.0])
    assert np.all(ff.theta[:2] >= 0.0)
    assert np.all(ff.theta[0] < 0.05 * 3.0)


def test_a_joint_at_rest_gives_no_sample():
    ff = _identify([2.0, 2.0], [1.0, 1.0], [1.0, 1.0], [0.5, 0.5], seconds=2.0, speed=0.0)
    np.testing.assert_array_equal(ff.theta[0], [1.0, 1.0])
    np.testing.assert_array_equal(ff.theta[1], [0.5, 0.5])


def test_unbound_it_is_the_urdf_friction_at_the_reference():
    robot = load_robot("paper_arm")
    robot.friction_coulomb = np.array([1.0, 2.0])
    robot.damping = np.array([0.5, 0.0])
    ff = IdentifyingFeedforward(robot, smoothing=1e-9)
    q, dq, ddq = np.zeros(2), np.array([0.3, -0.2]), np.zeros(2)
    rigid = ff._rigid(q, dq, ddq)
    np.testing.assert_allclose(ff(q, dq, ddq) - rigid, [1.0 + 0.15, -2.0], atol=1e-12)


def test_scenario_key_builds_the_identifier_and_the_summary_reports_it(tmp_path):
    from armrl.scenario import load_scenario
    from armrl.sim.build import build_controller
    from armrl.sim.simulate import simulate

    path = tmp_path / "s.toml"
    path.write_text(
        'extends = "{}"\nrobot = "paper_arm"\nduration = 5.0\n'
        '[controller]\nfeedforward = "identify"\n'.format(
            (
                __import__("pathlib").Path(__file__).parents[2]
                / "scenarios"
                / "track_friction.toml"
            ).as_posix()
        )
    )
    scenario = load_scenario(path)
    controller = build_controller(scenario)
    assert isinstance(controller.feedforward, IdentifyingFeedforward)
    result = simulate(scenario, controller=controller, progress=False)
    found = result.summary.friction_identified
    assert found is not None
    plant = result.summary.plant_friction
    assert found["plant_coulomb_Nm"] == plant["coulomb_Nm"]
    assert len(found["coulomb_error_fraction"]) == 2
    assert found["identified_s"] > 0.0
    assert found["coulomb_Nm"] != found["model_coulomb_Nm"]  # it moved off the URDF's
    from armrl.commands.cli import friction_line

    assert "identified Coulomb friction" in friction_line(result.summary)
    from armrl.results.plots import figure_names, save_figures

    assert "friction" in figure_names(result)
    assert (tmp_path / "figures" / "friction.png") in save_figures(result, tmp_path / "figures")


def test_paper_and_model_feedforward_have_no_identified_friction(tmp_path):
    from armrl.scenario import load_scenario
    from armrl.sim.build import build_controller

    scenario = load_scenario(
        __import__("pathlib").Path(__file__).parents[2] / "scenarios" / "paper_case1.toml"
    )
    assert build_controller(scenario).feedforward is None
