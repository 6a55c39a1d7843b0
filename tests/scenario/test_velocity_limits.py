"""Velocity limits: read from the robot's file, the reference checked against them before the run,
the plant's peak velocity reported against them."""

import copy
import re

import numpy as np
from conftest import ROOT, SCENARIOS, run_cli

import armrl
from armrl.control.reference import Blend, Sinusoid, Step

# track.toml on the Panda, a step to the centre of its ranges reached over a 0.4 s blend from
# the random start: joint 1 needs about 3.2 rad/s, its limit is 2.175 rad/s
FAST_STEP = f"""extends = "{SCENARIOS / "track.toml"}"
robot = "panda"
duration = 1.0
[reference]
kind = "step"
value = [0.0, 0.0, 0.0, -1.5708, 0.0, 1.8675, 0.0]
blend = 0.4
"""


def test_the_urdf_velocity_limits_are_read_as_pinocchio_reads_them():
    for name in ("panda", "ur5"):
        robot = armrl.load_robot(name, lock=["*finger*"])
        np.testing.assert_array_equal(robot.velocity_limit, robot.model.velocityLimit)
    panda = armrl.load_robot("panda", lock=["*finger*"])
    assert panda.velocity_limit.tolist() == [2.175] * 4 + [2.61] * 3
    # velocity="0", as for the effort, is "not stated": no limit (the paper's arm states none)
    for name in ("paper_arm", "double_pendulum"):
        assert np.all(np.isinf(armrl.load_robot(name).velocity_limit)), name
    # an MJCF states none
    assert np.all(np.isinf(armrl.load_robot(ROOT / "robots/mjcf_arm/arm.xml").velocity_limit))


def test_a_reference_beyond_a_velocity_limit_is_refused_before_the_run(tmp_path):
    path = tmp_path / "fast_step.toml"
    path.write_text(FAST_STEP)
    out = tmp_path / "out"
    proc = run_cli("run", path, "--out", out, "--no-html", "--no-figures")
    assert proc.returncode == 2, proc.stdout
    line = proc.stderr.strip()
    assert "\n" not in line and "Traceback" not in line, line
    assert re.search(
        r"reference: joint 'panda_joint1' needs 3\.\d+ rad/s at t = 0\.2 s, above its velocity "
        r"limit 2\.175 rad/s",
        line,
    ), line
    assert "lengthen reference.blend (now 0.4 s)" in line
    assert 'controller.velocity_limits = "warn"' in line
    assert not out.exists()  # nothing written


def test_with_velocity_limits_warn_the_run_goes_ahead_degraded(tmp_path):
    path = tmp_path / "fast_step.toml"
    path.write_text(FAST_STEP + '[controller]\nvelocity_limits = "warn"\n')
    s = armrl.simulate(armrl.load_scenario(path), progress=False).summary
    assert s.status == "degraded", s.message
    reasons = " | ".join(s.status_reasons)
    assert "the reference needs more than the velocity limit" in reasons
    assert "velocity over its limit: joint 'panda_joint1' reached" in reasons
    v = s.velocity
    assert v["reference_check"] == "warn" and "panda_joint1" in v["reference_over_limit"]
    assert v["limit"][0] == 2.175 and v["reference_peak"][0] > 3.0 and v["peak"][0] > 3.0
    assert "panda_joint1" in v["over_limit"] and v["peak_over_limit"][0] > 1.3
    assert s.to_dict()["velocity"]["units"] == ["rad/s"] * 7


def test_the_plant_peak_velocity_is_taken_at_every_controller_step():
    base = armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=1.0)
    peaks = {}
    for log_rate in (1000.0, 100.0):
        table = copy.deepcopy(base.table)
        table["simulation"]["log_rate"] = log_rate
        r = armrl.simulate(armrl.scenario_from_dict(table), progress=False)
        peaks[log_rate] = r.summary.velocity["peak"]
        if log_rate == 1000.0:  # every step logged: the logged maximum is the peak
            np.testing.assert_array_equal(peaks[log_rate], np.abs(r.dq).max(axis=0))
        else:  # the log misses the peak step, the summary does not
            assert np.all(np.abs(r.dq).max(axis=0) < peaks[log_rate])
    assert peaks[100.0] == peaks[1000.0]


def test_the_reference_is_sampled_by_its_own_time_scale_not_the_runs_length():
    from armrl.control.velocity_check import SAMPLES_PER_SCALE, reference_speed, sample_times

    robot = armrl.load_robot("panda", lock=["*finger*"])
    amplitude = np.full(7, 0.6)  # [rad]
    omega = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 4.5])  # [rad/s]
    sinusoid = Sinusoid(amplitude, omega, np.zeros(7), np.zeros(7))
    short = sample_times(sinusoid, 30.0, 1e-3)
    long = sample_times(sinusoid, 3000.0, 1e-3)
    np.testing.assert_array_equal(short, long)  # one period of the slowest joint, whatever T
    assert short.size == SAMPLES_PER_SCALE * 6 + 1
    for horizon in (4.0, 30.0, 3000.0):
        speed = reference_speed(robot, sinusoid, horizon, 1e-3)
        np.testing.assert_allclose(speed.peak, amplitude * omega, rtol=2e-3)
        assert speed.over == (3, 4, 5, 6)  # 2.4 to 3.6 rad/s against 2.175 and 2.61
    # a blend is sampled over its own duration, however long the run
    blend = Blend(Step(np.zeros(7)), 0.4)
    blend.anchor(0.0, np.full(7, 0.8), np.zeros(7))
    for horizon in (1.0, 3000.0):
        speed = reference_speed(robot, blend, horizon, 1e-3)
        np.testing.assert_allclose(speed.peak, 1.875 * 0.8 / 0.4, rtol=1e-9)  # at τ = ½
        np.testing.assert_allclose(speed.peak_time, 0.2)


def test_the_shipped_scenarios_pass_the_check():
    from armrl.control.contracts import check_controller
    from armrl.sim.simulate import check_reference_at_start

    paths = sorted(SCENARIOS.glob("*.toml")) + sorted(SCENARIOS.glob("*/*.toml"))
    paths += sorted((ROOT / "armrl" / "commands" / "data").glob("*.toml"))
    for path in paths:
        scenario = armrl.load_scenario(path)
        parts = check_controller(armrl.build_controller(scenario))
        found = check_reference_at_start(scenario, parts)
        for check in (found.position, found.velocity, found.effort):  # none let run either
            assert not check.over, (path.name, check.text)
