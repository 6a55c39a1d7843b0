"""A run's status: ``ok`` only where nothing happened that a user would want to know about;
otherwise ``degraded``, each finding a line of ``status_reasons`` and of the printout."""

import copy
import dataclasses

import numpy as np
import pytest
from conftest import SCENARIOS

import armrl
from armrl.results.printout import run_lines


def _table(path, **overrides) -> dict:
    return copy.deepcopy(armrl.load_scenario(SCENARIOS / path, **overrides).table)


def _run(table: dict):
    return armrl.simulate(armrl.scenario_from_dict(table), progress=False).summary


def _reasons(summary, start: str) -> list[str]:
    return [r for r in summary.status_reasons if r.startswith(start)]


@pytest.fixture(scope="module")
def case1_short():
    """Case 1 for 2 s: a run with nothing to report but its learning, not converged so soon."""
    return armrl.simulate(
        armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=2.0), progress=False
    ).summary


def test_a_clipped_torque_is_degraded():
    # the paper's arm with 1000 N m actuators: Case 1's start asks for up to 1e4 N m
    s = armrl.simulate(
        armrl.load_scenario(SCENARIOS / "faults" / "torque_saturation.toml", duration=3.0),
        progress=False,
    ).summary
    assert s.clipped_steps > 0 and s.status == "degraded", s.message
    assert _reasons(s, "the controller clipped the torque at the effort limits in "), s
    text = "\n".join(run_lines(s))
    assert "\n  degraded: the controller clipped the torque" in text


def test_a_torque_past_its_effort_limit_unclipped_is_degraded():
    # the paper's arm with 1000 N m actuators and no clip: Case 1's start asks for up to 1e4 N m
    table = _table("paper_case1.toml", duration=1.0)
    table["robot"] = str(SCENARIOS.parent / "robots" / "paper_arm_limited.urdf")
    table["controller"] = {**table["controller"], "anti_windup": False}
    s = _run(table)
    assert s.clipped_steps == 0 and s.status == "degraded", s.message
    assert _reasons(s, "torque over its effort limit, unclipped: joint 'joint1' "), s


def test_a_torque_saturated_by_the_actuators_is_degraded():
    table = _table("faults/torque_saturation.toml", duration=2.0)
    table["controller"]["anti_windup"] = False  # the controller does not clip: the drives do
    s = _run(table)
    assert s.clipped_steps == 0 and s.status == "degraded", s.message
    assert _reasons(s, "the actuators saturated the torque in "), s.status_reasons


def test_a_velocity_past_its_limit_is_degraded():
    # a start at rest away from the reference, without a blend and without a clip: the Panda's
    # joints overshoot their 2.175 rad/s while the reference itself moves at 0.43 rad/s at most
    table = _table("track.toml", robot="panda", duration=1.0)
    table["reference"]["blend"] = 0.0
    table["controller"]["anti_windup"] = False
    s = _run(table)
    assert s.clipped_steps == 0 and s.status == "degraded", s.message
    assert s.velocity["over_limit"] and not s.velocity["reference_over_limit"]
    (reason,) = _reasons(s, "velocity over its limit: ")
    j = s.joint_names.index(s.velocity["over_limit"][0])
    assert f"joint '{s.joint_names[j]}' reached " in reason
    assert s.velocity["peak"][j] > s.velocity["limit"][j] == 2.175


def test_a_sustained_oscillation_is_degraded():
    # Case 1 with RISE's sign gain 100 times the paper's: a limit cycle of the sampled loop at
    # 16 Hz, which the 100 Hz log aliases away, while the error stays within 4 mrad and the
    # learning converges; the paper's gain leaves none
    figures = {}
    for gamma1 in (500.0, 5.0):
        table = _table("paper_case1.toml", duration=10.0)
        table["controller"]["gamma1"] = [gamma1, gamma1]
        s = _run(table)
        figures[gamma1] = s
        if gamma1 == 500.0:
            assert s.status == "degraded", s.message
            assert max(s.tracking.max_abs_error_last_half_rad) < 0.005
            (reason,) = s.status_reasons  # the oscillation alone
            assert reason.startswith("a sustained oscillation over the last 1 s")
            assert "joint 'joint2' velocity error" in reason and "at 16 Hz" in reason
            assert s.oscillation["oscillating"] == ["joint1", "joint2"]
        else:
            assert s.oscillation["oscillating"] == [] and s.status == "ok", s.status_reasons
    from armrl.results import oscillation

    slow, fast = figures[5.0].oscillation, figures[500.0].oscillation
    assert max(fast["velocity_error_rms"]) > 2 * oscillation.VELOCITY_RMS
    assert min(fast["torque_line"]) > 10 * oscillation.TORQUE_LINE
    assert fast["torque_line_hz"] == [16.0, 16.0] and min(fast["torque_line_share"]) > 0.9
    assert max(slow["velocity_error_rms"]) < 0.1 * oscillation.VELOCITY_RMS
    assert max(slow["torque_line"]) < 0.5 * oscillation.TORQUE_LINE


def test_the_oscillation_figures_tell_a_cycle_from_noise_and_from_a_transient():
    from armrl.results import oscillation

    period, steps = 1e-3, 2000
    t = np.arange(steps) * period
    effort, names = np.array([100.0]), ["j"]

    def report(ve, tau):  # a velocity error ė and a torque, (K, 1)
        return oscillation.oscillation_report(ve, tau, period, effort, names)

    tone = 0.05 * np.sin(2 * np.pi * 125.0 * t)[:, None]  # [rad/s]: 0.035 rad/s RMS
    cycle = report(tone, 5.0 * tone / 0.05)  # and a 5 N m torque line, 5 % of effort
    assert cycle["oscillating"] == ["j"] and cycle["torque_line_hz"] == [125.0]
    np.testing.assert_allclose(cycle["velocity_error_rms"], 0.05 / np.sqrt(2), rtol=0.02)
    np.testing.assert_allclose(cycle["torque_line"], 0.05, rtol=0.05)
    # broadband noise of the same power: no line holds a quarter of it
    noise = np.random.default_rng(0).normal(0.0, 0.05 / np.sqrt(2), (steps, 1))
    assert report(noise, 100.0 * noise)["oscillating"] == []
    # a transient that dies out within the window: not a cycle
    dying = tone * np.exp(-(t - t[-1000]) / 0.1)[:, None]
    assert report(dying, 100.0 * dying)["oscillating"] == []
    # a slow motion (the reference's): below the high-pass filter
    slow = 0.5 * np.sin(2 * np.pi * 1.0 * t)[:, None]
    assert report(slow, 50.0 * slow)["oscillating"] == []
    # half a second or less of run is not measured
    assert report(tone[:900], tone[:900]) is None


def test_a_learning_that_did_not_converge_is_degraded():
    table = _table("track.toml", duration=4.0)
    table["learning"]["kc"] = 1e-9  # the critic barely moves from its start
    s = _run(table)
    assert s.learning.branch != "stabilizing" and s.status == "degraded", s.message
    assert _reasons(s, "the learning did not converge: its weights do not solve the model's HJB")


def test_what_counts_as_a_learning_that_did_not_converge(case1_short):
    from armrl.results.status import learning_reason

    done = dataclasses.replace(case1_short.learning, max_weight_error=1e-9, actor_deployed_at_s=0.5)
    assert learning_reason(done, deployable=True) is None
    unknown = dataclasses.replace(done, branch="unknown")
    assert "branch unknown" in learning_reason(unknown, deployable=True)
    # a basis that cannot hold the value function solves no HJB: its branch says nothing
    assert learning_reason(dataclasses.replace(unknown, approximation=True), True) is None
    far = dataclasses.replace(done, max_weight_error=0.5)  # W* = (31): max |W*| = 4
    assert "max |W - W*| = 0.5, above 0.01" in learning_reason(far, deployable=True)
    # a model that differs from the one the stated W* was written for: W* is not its solution,
    # and the distance to it says nothing of the learning
    other = dataclasses.replace(far, exact_weights_relative_bellman_error_at_check_states=0.9)
    assert learning_reason(other, deployable=True) is None
    never = dataclasses.replace(done, actor_deployed_at_s=None)
    assert "never deployed" in learning_reason(never, deployable=True)
    assert learning_reason(never, deployable=False) is None  # the actor switched off


def test_an_unmet_expectation_is_degraded():
    table = _table("paper_case1.toml", duration=6.0)
    table["expect"] = {"max_abs_error_late_rad": 1e-9}
    s = _run(table)
    assert not s.expectations.holds and s.status == "degraded", s.message
    (reason,) = _reasons(s, "[expect] not met: ")
    assert "max_abs_error_late_rad = [" in reason and "(bound 1e-09)" in reason


def test_case1_states_no_torque_limit_and_its_printout_says_so(case1_short):
    # the paper states no torque limit: its arm's URDF states none (effort="0")
    assert np.all(np.isinf(armrl.load_robot("paper_arm").effort))
    s = case1_short
    assert s.effort_Nm == [np.inf, np.inf] and s.to_dict()["effort_Nm"] == [np.inf, np.inf]
    assert max(s.peak_torque_Nm) > 1000.0 and s.clipped_steps == 0
    text = "\n".join(run_lines(s))
    assert 'effort="0" in the URDF read as not stated (no effort limit)' in text
    assert "N m at joint1 (no limit stated)" in text
    assert "of its limit" not in text
