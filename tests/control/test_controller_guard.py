"""What the controller does at the edges: a start off the reference, a reset, the clip, the hold."""

import copy

import numpy as np
import pytest
from conftest import SCENARIOS

import armrl
from armrl.control.reference import make_reference, reference_into
from armrl.control.rise import RHO, RHO_BEFORE

T = 0.001  # [s]


def _scenario(path, duration, *, robot=None, blend=None, controller=None, seed=3):
    base = armrl.load_scenario(SCENARIOS / path, seed=seed, **({"robot": robot} if robot else {}))
    table = copy.deepcopy(base.table)
    table["duration"] = duration
    if blend is not None:
        table["reference"]["blend"] = blend
    table["controller"].update(controller or {})
    return armrl.scenario_from_dict(table, base.source)


def test_a_start_at_rest_off_the_reference_leaves_no_bias():
    # scheduled gains (gains = "auto"), no blend: s(0) far from 0
    sc = _scenario("paper_case1_tuned.toml", 8.0, blend=0.0)
    s = armrl.simulate(sc, progress=False).summary.to_dict()
    # the start asks for more than the 1000 N m actuators: clipped, and degraded for it alone
    assert s["clipped_steps"] > 0 and s["status"] == "degraded", s["message"]
    assert len(s["status_reasons"]) == 1 and "clipped the torque" in s["status_reasons"][0]
    assert max(s["tracking"]["max_abs_error_late_rad"]) <= 1e-3


def test_a_reset_while_the_arm_moves_leaves_no_bias():
    sc = _scenario("paper_case1_tuned.toml", 8.0, blend=0.0)
    controller = armrl.build_controller(sc)
    reset = []

    def at_sample(t, q, q_ref):
        if not reset and t >= 0.1:  # in the start's transient: |s| far from 0
            reset.append(float(np.abs(controller.last.s).max()))
            controller.reset()

    s = armrl.simulate(sc, controller=controller, on_sample=at_sample, progress=False).summary
    assert reset and reset[0] > 1.0
    assert max(s.to_dict()["tracking"]["max_abs_error_late_rad"]) <= 1e-3


def _braked_step(watchdog: bool, nan_weights: bool = False):
    """One step of the UR5's controller with every joint deep in its upper band, moving out."""
    sc = _scenario("track.toml", 1.0, robot="ur5", blend=0.0, controller={"watchdog": watchdog})
    controller = armrl.build_controller(sc, actor=False)  # the torque is f̂ + ε̂ and the brake
    if nan_weights:
        controller.learner.weights[0, 0] = np.nan
    robot = controller.robot
    q = robot.upper - 0.01 * (robot.upper - robot.lower)
    tau = controller.step(0.0, q, np.full(6, 2.0))
    return controller, tau, robot.effort


@pytest.mark.parametrize(
    "watchdog, nan_weights", [(False, False), (True, False), (True, True)],
    ids=["no watchdog", "watchdog", "watchdog repairing the learning"],
)  # fmt: skip
def test_the_brake_comes_before_the_clip_and_every_clip_holds_rise_and_counts(
    watchdog, nan_weights
):
    controller, tau, effort = _braked_step(watchdog, nan_weights)
    assert np.all(np.abs(tau) <= effort)
    clipped = np.abs(tau) == effort
    assert clipped.any() and controller.clipped_steps == 1
    state = controller.rise.state
    assert np.array_equal(state[RHO, clipped], state[RHO_BEFORE, clipped])  # anti-windup
    assert not np.any(state[RHO, ~clipped] == state[RHO_BEFORE, ~clipped])
    if watchdog:
        assert controller.watchdog.report()["clipped_steps"] == 1
        assert controller.watchdog.degraded == nan_weights


def test_a_sensor_dead_from_the_start_gets_gravity_at_the_reference_start():
    sc = _scenario("track.toml", 1.0, robot="ur5")
    controller = armrl.build_controller(sc)
    start = np.zeros((3, 6))
    reference_into(make_reference(sc.reference, blend=False), 0.0, start)
    q = np.full(6, np.nan)
    q[1] = start[0, 1] + 0.4  # one joint reads, the others never do
    for k in range(60):  # 60 ms: past the 50 ms hold
        tau = controller.step(k * T, q, np.zeros(6))
    pose = start[0].copy()
    pose[1] = q[1]
    effort = sc.model.effort
    assert np.allclose(tau, np.clip(controller.robot.gravity(pose), -effort, effort))
    assert not np.allclose(tau, np.clip(controller.robot.gravity(np.zeros(6)), -effort, effort))


def test_the_gravity_holds_clip_counts_and_its_event_says_where_it_holds():
    controller = armrl.build_controller(_scenario("track.toml", 1.0, robot="ur5"))
    controller.torque_limit = np.ones(6)  # [N m]: below the arm's gravity torque
    q = np.full(6, np.nan)
    for k in range(60):  # 60 ms: past the 50 ms hold
        tau = controller.step(k * T, q, np.zeros(6))
    assert np.abs(tau).max() == 1.0 and controller.clipped_steps > 0
    assert "the reference's start for joints never read" in controller.watchdog.events[-1]["action"]
