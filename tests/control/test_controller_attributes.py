"""The controller's settings, set between steps, change what the next step does."""

import numpy as np
import pytest
from conftest import SCENARIOS

import armrl
from armrl.core.errors import ArmrlError


def _case1(**overrides):
    return armrl.load_scenario(SCENARIOS / "paper_case1.toml", **overrides)


def _twins(scenario, steps=20):
    """Two controllers built alike and stepped alike; return them and the next sample."""
    pair = [armrl.build_controller(scenario), armrl.build_controller(scenario)]
    q0, dq0 = armrl.initial_state(scenario)
    period = scenario.period

    def sample(k):
        t = k * period
        return t, q0 + 0.02 * np.sin(3.0 * t + np.arange(q0.size)), dq0 + 0.06 * np.cos(3.0 * t)

    for k in range(steps):
        for c in pair:
            c.step(*sample(k))
    return pair, (lambda k=steps: sample(k))


def _weights(controller):
    return controller.learner.weights[:2].copy()


def test_learn_false_freezes_the_weights_from_the_next_step():
    (a, b), sample = _twins(_case1(duration=1.0))
    before = _weights(b)
    b.learn = False
    assert b.learn is False
    for c in (a, b):
        c.step(*sample())
    np.testing.assert_array_equal(_weights(b), before)
    assert not np.array_equal(_weights(a), before)
    b.learn = True
    b.step(*sample(21))
    assert not np.array_equal(_weights(b), before)


def test_actor_false_takes_the_actors_input_away_from_the_next_step():
    (a, b), sample = _twins(_case1(duration=1.0))
    b.actor = False
    for c in (a, b):
        c.step(*sample())
    assert np.any(a.last.u_actor != 0.0)
    np.testing.assert_array_equal(b.last.u_actor, 0.0)
    assert not np.array_equal(a.last.tau, b.last.tau)


def test_actor_set_on_without_a_test_is_applied_and_dated_from_the_next_step():
    scenario = _case1(duration=1.0)
    c = armrl.build_controller(scenario, actor=False)
    q, dq = armrl.initial_state(scenario)
    c.step(0.0, q, dq)
    assert c.deployed_at is None and not np.any(c.last.u_actor)
    c.actor = True
    c.step(0.001, q, dq)
    assert c.deployed_at == 0.001 and np.any(c.last.u_actor)


def test_a_wider_trust_region_lets_the_measured_state_into_the_learning():
    (a, b), sample = _twins(_case1(duration=1.0))
    assert a.trust_region == (0.5, 1.0)  # the states above lie outside it (|s| about 21 rad/s)
    b.trust_region = (10.0, 100.0)
    assert b.trust_region == (10.0, 100.0)
    for c in (a, b):
        c.step(*sample())
    assert not np.array_equal(_weights(a), _weights(b))
    b.trust_region = None
    assert b.trust_region is None


def test_a_deployment_tolerance_withholds_the_actor_until_the_weights_pass_it():
    (a, b), sample = _twins(_case1(duration=1.0))
    assert a.deploy_tolerance is None and a.deployed_at == 0.0
    b.deploy_tolerance = 1e-12  # no window has been tested against it yet
    for c in (a, b):
        c.step(*sample())
    assert np.any(a.last.u_actor != 0.0)
    np.testing.assert_array_equal(b.last.u_actor, 0.0)
    b.deploy_tolerance = None
    b.step(*sample(21))
    assert np.any(b.last.u_actor != 0.0)


def test_a_torque_limit_clips_the_next_step_and_goes_with_the_watchdogs():
    (a, b), sample = _twins(_case1(duration=1.0))
    assert a.torque_limit is None and a.watchdog is not None
    b.torque_limit = [1e-3, 2e-3]
    np.testing.assert_array_equal(b.torque_limit, [1e-3, 2e-3])
    for c in (a, b):
        c.step(*sample())
    assert np.all(np.abs(a.last.tau) > 2e-3)
    np.testing.assert_array_equal(np.abs(b.last.tau), [1e-3, 2e-3])
    assert b.clipped_steps == 1 and a.clipped_steps == 0
    b.watchdog = None  # its limit (none here) goes, the controller's own stays
    b.step(*sample(21))
    np.testing.assert_array_equal(np.abs(b.last.tau), [1e-3, 2e-3])
    b.torque_limit = None
    b.step(*sample(22))
    assert np.all(np.abs(b.last.tau) > 2e-3)


def test_the_watchdogs_limit_stays_under_a_looser_torque_limit():
    scenario = armrl.load_scenario(SCENARIOS / "track.toml", duration=0.2)
    c = armrl.build_controller(scenario)
    effort = c.watchdog.limit.copy()
    c.torque_limit = 2.0 * effort
    q, dq = armrl.initial_state(scenario)
    c.step(0.0, q + 0.5, dq + 30.0)  # far off: RISE asks for more than the effort
    assert np.all(np.abs(c.last.tau) <= effort) and np.any(np.abs(c.last.tau) == effort)


def test_a_new_cost_weight_changes_the_next_bellman_error_and_the_extrapolation_costs():
    scenario = _case1(duration=1.0)
    (a, b), sample = _twins(scenario)
    q_before = scenario.Q.copy()
    b.Q = 10.0 * a.Q
    np.testing.assert_array_equal(b.Q, 10.0 * a.Q)
    np.testing.assert_array_equal(scenario.Q, q_before)  # the controller's is its own copy
    np.testing.assert_allclose(b.extrapolation.r, 10.0 * a.extrapolation.r, rtol=1e-14)
    for c in (a, b):
        c.step(*sample())
    assert a.last.delta != b.last.delta
    with pytest.raises(ValueError, match="read-only"):
        b.Q[0, 0] = 1.0  # a view: set a new one instead


def test_the_same_cost_weight_set_again_changes_nothing():
    (a, b), sample = _twins(_case1(duration=1.0))
    b.Q = a.Q.copy()
    for k in range(20, 25):
        for c in (a, b):
            c.step(*sample(k))
    np.testing.assert_array_equal(_weights(a), _weights(b))
    np.testing.assert_array_equal(a.last.tau, b.last.tau)


@pytest.mark.parametrize(
    "name, value, words",
    [
        ("learn", "no", "controller.learn: must be True or False, got 'no'"),
        ("actor", 1, "controller.actor: must be True or False"),
        ("trust_region", (0.0, 1.0), "controller.trust_region: must be None or two half-widths"),
        ("deploy_tolerance", float("nan"), "controller.deploy_tolerance: must be None or a"),
        ("torque_limit", [1.0, 2.0, 3.0], "controller.torque_limit: must be None or 2 limits"),
        ("torque_limit", [1.0, -2.0], "controller.torque_limit: must be None or 2 limits"),
        ("Q", np.eye(3), "controller.Q: must be a finite (4, 4) matrix, got (3, 3)"),
        ("Q", np.triu(np.ones((4, 4))), "controller.Q: must be symmetric"),
        ("Q", -np.eye(4), "controller.Q: must be positive semidefinite"),
    ],
)
def test_a_bad_setting_is_refused_in_one_line_and_changes_nothing(name, value, words):
    c = armrl.build_controller(_case1(duration=0.2))
    before = np.array(getattr(c, name), dtype=float) if getattr(c, name) is not None else None
    with pytest.raises(ArmrlError, match=None) as raised:
        setattr(c, name, value)
    assert str(raised.value).startswith(words) and "\n" not in str(raised.value)
    after = getattr(c, name)
    if before is None:
        assert after is None
    else:
        np.testing.assert_array_equal(np.array(after, dtype=float), before)


class Tracker:
    """A user's controller with attributes of its own under names armrl also uses."""

    def __init__(self, n):
        self.reference = np.zeros(n)  # its own set point, not an armrl reference
        self.watchdog = True
        self.rise = 0.5
        self.limit_brake = "soft"
        self.feedforward = {"report": "none"}
        self.clipped_steps = "never"
        self.learner = "sgd"

    def step(self, t, q, dq):
        return 40.0 * (self.reference - q) - 8.0 * dq


def test_a_controller_with_attributes_of_its_own_runs():
    scenario = _case1(duration=0.3)
    s = armrl.simulate(scenario, controller=Tracker(2), progress=False).summary.to_dict()
    assert s["status"] == "ok" and s["controller"] == "Tracker"
    assert s["clipped_steps"] == 0 and s["watchdog"] is None
    # scored against the scenario's reference, the only one armrl knows here
    assert s["tracking"]["max_abs_error_rad"] > 0


def test_a_weight_fault_leaves_a_controller_without_critic_weights_alone():
    scenario = _case1(duration=0.3)
    scenario = armrl.scenario_from_dict({**scenario.table, "faults": {"nan_weight_time": 0.1}})
    s = armrl.simulate(scenario, controller=Tracker(2), progress=False).summary.to_dict()
    assert s["status"] == "ok"
