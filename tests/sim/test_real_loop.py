"""What a robot's loop does: encoders, estimated velocity, a jittery clock, the watchdog, limits."""

import copy

import numpy as np
import pytest
from conftest import SCENARIOS, run_cli

import armrl
from armrl.control.gains import GainOptions, design_gains
from armrl.control.joint_limits import LimitBrake, keep_inside
from armrl.control.reference import Sinusoid
from armrl.plant.sensors import (
    Encoder,
    SensorSpec,
    VelocityEstimator,
    missed,
    sample_times,
    velocity_transfer,
)

T = 0.001  # [s]


def test_encoders_read_whole_counts_per_joint_kind():
    enc = Encoder.of(("revolute", "prismatic", "revolute"), 131072, 1e-5)
    q = np.array([0.123456789, 0.0123456, -2.0])
    read = enc.read(q)
    step = np.array([2 * np.pi / 131072, 1e-5, 2 * np.pi / 131072])
    counts = read / step
    assert np.allclose(counts, np.round(counts), atol=1e-6)
    assert np.all(np.abs(read - q) <= 0.5 * step + 1e-15)
    assert np.array_equal(Encoder.of(("revolute",), 0, 0.0).read(q[:1]), q[:1])


@pytest.mark.parametrize("kind", ["difference", "filtered"])
def test_velocity_estimate_follows_a_ramp_and_skips_a_bad_sample(kind):
    est = VelocityEstimator(2, T, kind, cutoff=200.0, order=1)
    v = np.array([0.5, -1.0])  # [rad/s]
    out = [est.update(k * T, v * k * T) for k in range(300)]
    assert np.allclose(out[-1], v, rtol=1e-6)
    bad = est.update(300 * T, np.array([np.nan, 0.0]))
    assert np.all(np.isnan(bad))
    # the next good sample continues from the last good one, over the time since it
    assert np.allclose(est.update(301 * T, v * 301 * T), v, rtol=1e-6)


def test_clock_jitter_and_missed_samples_are_drawn_as_stated():
    times = sample_times(T, 20000, 0.1, seed=3)
    offsets = times - np.arange(times.size) * T
    assert offsets[0] == 0.0 and np.max(np.abs(offsets)) <= 0.1 * T
    assert np.max(np.abs(offsets)) > 0.09 * T  # it does jitter
    skip = missed(20000, 0.01, seed=3)
    assert not skip[0] and 0.007 < skip.mean() < 0.013


def test_the_gain_design_keeps_the_loop_contracting_with_the_velocity_filter():
    robot = armrl.load_robot("ur5")
    ref = Sinusoid(np.full(6, 0.2), np.ones(6), np.zeros(6), np.zeros(6))
    args = dict(zeta1=np.full(6, 1.0), zeta2=np.full(6, 1.0), horizon=2.0, samples=8)
    plain = design_gains(robot, T, ref, GainOptions(**args))
    difference = velocity_transfer(SensorSpec(velocity="difference"), T)
    filtered = velocity_transfer(
        SensorSpec(velocity="filtered", velocity_filter_order=2, velocity_cutoff=100.0), T
    )
    diff = design_gains(robot, T, ref, GainOptions(**args, velocity=difference))
    lowpass = design_gains(robot, T, ref, GainOptions(**args, velocity=filtered))
    # the difference (a half-sample lag) costs the one-step loop nothing; a low-pass costs gain
    assert diff.schedule == pytest.approx(plain.schedule, rel=0.02)
    assert lowpass.schedule < 0.5 * plain.schedule


def test_auto_cut_offs_are_per_joint_narrower_where_the_noise_would_not_fit():
    from armrl.plant.sensors import CUTOFFS, encoder_resolution, velocity_noise
    from armrl.scenario.cutoffs import noise_over

    base = armrl.load_scenario(SCENARIOS / "track_real_loop.toml", robot="panda")
    cutoff = np.array(base.sensors.velocity_cutoff)
    assert cutoff.shape == (7,) and set(cutoff) <= set(CUTOFFS)
    assert cutoff[1] < cutoff[6]  # the shoulder, heavy, filtered more than the last wrist joint
    design = base.controller.design
    assert tuple(cutoff) == design.velocity_cutoff
    kinds = tuple(j.kind for j in base.model.joints)
    noise = velocity_noise(base.sensors, T, encoder_resolution(base.sensors, kinds))
    assert not noise_over(design, noise)[:, cutoff > CUTOFFS[-1]].any()
    light = armrl.load_scenario(SCENARIOS / "track_real_loop.toml", robot="paper_arm")
    assert light.sensors.velocity_cutoff == (CUTOFFS[0], CUTOFFS[0])


def test_per_joint_filters_follow_a_ramp():
    est = VelocityEstimator(3, T, "filtered", cutoff=np.array([50.0, 200.0, 400.0]), order=1)
    v = np.array([0.5, -1.0, 2.0])  # [rad/s]
    out = [est.update(k * T, v * k * T) for k in range(400)]
    assert np.allclose(out[-1], v, rtol=1e-6)
    assert out[3][0] / v[0] < 0.6 and out[3][2] / v[2] > 0.9  # 50 Hz lags, 400 Hz hardly


def test_the_plant_advances_over_an_interval_off_its_grid():
    sc = armrl.load_scenario(SCENARIOS / "ground_truth.toml", robot="paper_arm", duration=1.0)
    from armrl.plant.disturbance import make_disturbance
    from armrl.plant.engines import make_plant

    plant = make_plant(sc, make_disturbance(sc.disturbance, 2, 1.0, 0))
    q, dq, tau = np.array([0.3, -0.2]), np.array([0.1, 0.4]), np.array([5.0, -2.0])
    once = plant.advance(0.0, q, dq, tau, 1.1e-3)
    fine = (q, dq)
    for k in range(110):
        fine = plant.step_rk4(k * 1e-5, *fine, tau, 1e-5)
    assert np.allclose(once[0], fine[0], atol=1e-10) and np.allclose(once[1], fine[1], atol=1e-8)


def _track(robot, duration, **sections):
    base = armrl.load_scenario(SCENARIOS / "track.toml", robot=robot)
    table = copy.deepcopy(base.table)
    table["duration"] = duration
    table.update(sections)
    return armrl.scenario_from_dict(table, base.source)


@pytest.mark.parametrize("robot", ["ur3", "panda"])
@pytest.mark.parametrize(
    "faults, reason",
    [
        ({"nan_measurement_time": 4.0}, "the measurement is not finite"),
        ({"nan_weight_time": 4.0}, "the learned weights are not finite"),
    ],
    ids=["NaN measurement", "NaN critic weight"],
)
def test_the_watchdog_keeps_the_torque_finite_within_effort_and_says_so(robot, faults, reason):
    r = armrl.simulate(_track(robot, 8.0, faults=faults), progress=False)
    s = r.summary
    assert s.status == "degraded", s.message
    event = s.watchdog["events"][0]
    assert event["reason"] == reason and event["time_s"] == pytest.approx(4.0, abs=2e-3)
    assert reason in s.message
    assert np.all(np.isfinite(r.tau)) and max(s.peak_torque_over_effort) <= 1.0
    assert np.all(np.isfinite(r.Wc))
    late = np.abs(r.e[r.t >= 6.0])  # recovered within 2 s
    assert late.max() <= 0.01


def test_learning_that_keeps_blowing_up_is_reset_then_frozen_and_reported():
    sc = _track("ur5", 4.0)
    table = copy.deepcopy(sc.table)
    table["controller"]["watchdog_weight_limit"] = 1e-3  # every weight vector fails it
    r = armrl.simulate(armrl.scenario_from_dict(table, sc.source), progress=False)
    w = r.summary.watchdog
    assert r.summary.status == "degraded"
    assert w["learning_resets"] == 3 and w["learning_frozen_at_s"] is not None
    assert "frozen" in w["events"][-1]["action"]
    assert np.all(np.isfinite(r.tau)) and max(r.summary.peak_torque_over_effort) <= 1.0


def test_a_dead_sensor_gets_gravity_compensation_after_the_hold():
    sc = _track("ur5", 1.0)
    controller = armrl.build_controller(sc)
    q = sc.model.lower * 0.0 + 0.3
    for k in range(20):
        controller.step(k * T, q, np.zeros(6))
    held = controller.step(20 * T, np.full(6, np.nan), np.zeros(6))
    assert np.array_equal(held, controller.last.tau)  # the last torque, for a short loss
    for k in range(21, 21 + 60):  # 60 ms without a finite reading
        tau = controller.step(k * T, np.full(6, np.nan), np.zeros(6))
    assert np.allclose(tau, np.clip(controller.robot.gravity(q), -sc.model.effort, sc.model.effort))
    event = controller.watchdog.events[-1]
    assert event["samples"] == 61 and "gravity" in event["action"]
    assert controller.watchdog.held_samples == 61


def test_without_the_watchdog_one_nan_sample_ends_the_run():
    sc = _track("ur5", 6.0, faults={"nan_measurement_time": 4.0})
    table = copy.deepcopy(sc.table)
    table["controller"]["watchdog"] = False
    s = armrl.simulate(armrl.scenario_from_dict(table, sc.source), progress=False).summary
    assert s.status == "diverged"


def test_a_reference_past_the_limits_is_held_inside_them():
    robot = armrl.load_robot("ur5")
    lo, hi = robot.lower, robot.upper
    centre = 0.5 * (lo + hi)
    ref = Sinusoid(0.6 * (hi - lo), np.ones(6), np.zeros(6), centre)  # out past both limits
    held, joints = keep_inside(ref, lo, hi, 0.05, 10.0)
    assert joints == list(range(6))
    out = np.zeros((3, 6))
    for t in np.linspace(0.0, 10.0, 501):
        held.into(t, out)
        assert np.all(out[0] >= lo + 0.05 * (hi - lo) - 1e-12)
        assert np.all(out[0] <= hi - 0.05 * (hi - lo) + 1e-12)
    inside = Sinusoid(0.1 * (hi - lo), np.ones(6), np.zeros(6), centre)
    assert keep_inside(inside, lo, hi, 0.05, 10.0) == (inside, [])


def test_the_brake_slows_a_joint_moving_into_its_band_only():
    brake = LimitBrake(np.array([-1.0, -1.0]), np.array([1.0, 1.0]), 0.1, np.array([10.0, 10.0]),
                       None)  # fmt: skip
    M = np.eye(2)
    tau = np.zeros(2)
    brake.apply(np.array([0.9, 0.0]), np.array([1.0, 1.0]), M, tau)  # joint 1 halfway in
    assert tau[0] == pytest.approx(-5.0) and tau[1] == 0.0
    tau[:] = 0.0
    brake.apply(np.array([0.9, -0.95]), np.array([-1.0, 1.0]), M, tau)  # both moving back
    assert np.all(tau == 0.0) and brake.slowed_steps == [1, 0]


def test_a_run_whose_reference_leaves_the_limits_stays_inside_and_reports_it():
    # the elbow's limits are ±π: a step to 3.3 rad asks past one
    step = {"kind": "step", "value": [0.0, -1.5, 3.3, -1.5, 0.0, 0.0], "blend": 2.0}
    r = armrl.simulate(_track("ur5", 6.0, reference=step), progress=False)
    limits = r.summary.joint_limits
    assert limits["reference_held_inside"] == ["elbow_joint"]
    assert max(limits["max_past_limit"]) == 0.0
    assert np.max(r.q_ref[:, 2]) <= np.pi * 0.9 + 1e-9


def test_track_real_loop_meets_its_bars(tmp_path):
    done = run_cli("run", SCENARIOS / "track_real_loop.toml", "--robot", "z1", "--seed", "4",
                   "--out", tmp_path, "--no-figures", "--no-html")  # fmt: skip
    assert done.returncode == 0, done.stderr
    s = armrl.Summary.load(tmp_path / "summary.json")
    assert s.status == "ok" and s.expectations.holds, s.expectations
    assert max(s.tracking.max_abs_error_late_rad) <= 0.01
    assert max(s.peak_torque_over_effort) <= 1.0 and s.clipped_steps == 0
    assert s.learning.max_weight_error <= 1e-6
    sensors = s.sensors
    assert sensors["encoder_counts"] == 131072 and sensors["velocity"] == "filtered"
    assert sensors["missed_sample_count"] > 0 and sensors["interval_max_s"] > 1.05e-3


def test_bad_sensors_get_one_line():
    base = armrl.load_scenario(SCENARIOS / "track_real_loop.toml")
    for change, words in [
        ({"velocity": "kalman"}, "sensors.velocity"),
        ({"velocity_cutoff": 600.0}, "below half the controller rate"),
        ({"jitter": 0.7}, "sensors.jitter"),
    ]:
        table = copy.deepcopy(base.table)
        table["sensors"].update(change)
        with pytest.raises(armrl.ScenarioError) as info:
            armrl.scenario_from_dict(table, base.source)
        assert words in str(info.value) and "\n" not in str(info.value)
