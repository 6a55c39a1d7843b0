"""The numbers a run is judged by come from the scenario and the joints' units, not from names.

``[expect] late_start`` [s] starts the late window, ``[expect] settle_band`` gives each joint's
band in its unit; the workspace margin and the range of an unbounded joint follow the joint's
kind; the payload goes on the link ``[faults] payload_link`` names (the tool frame's by default).
"""

import dataclasses

import numpy as np
import pytest
from conftest import LIFT_ARM, SCENARIOS, cli_in_process

import armrl
from armrl.control.reference_torque import workspace
from armrl.plant.engines import make_plant
from armrl.plant.faults import Faults, FaultSpec
from armrl.plant.sensors import SensorSpec, coarse_encoders
from armrl.results.summary import Summary, TaskSpace, Tracking
from armrl.robot.model import joint_ranges
from armrl.sim.build import scenario_disturbance

CASE1 = SCENARIOS / "paper_case1.toml"


def _case1(duration: float, **sections):
    table = armrl.load_scenario(CASE1, duration=duration).table
    return armrl.scenario_from_dict({**table, **sections}, str(CASE1))


def test_no_key_of_the_summary_names_a_number():
    for cls in (Tracking, TaskSpace):
        for field in dataclasses.fields(cls):
            assert not any(c.isdigit() for c in field.name), (cls.__name__, field.name)


@pytest.fixture(scope="module")
def stated_run():
    """2 s of Case 1 whose [expect] starts the late window at 1 s and asks a 1e-9 rad band."""
    scenario = _case1(2.0, expect={"late_start": 1.0, "settle_band": 1e-9})
    return scenario, armrl.simulate(scenario, progress=False)


def test_the_late_window_starts_where_the_scenario_says(stated_run):
    scenario, result = stated_run
    tr, ts = result.summary.tracking, result.summary.task_space
    assert tr.late_start_s == 1.0 and ts.late.start_s == 1.0
    late = result.t >= 1.0  # the logged samples of the window (the summary uses every step)
    assert np.all(np.asarray(tr.max_abs_error_late_rad) >= np.abs(result.e[late]).max(axis=0))
    assert np.all(np.asarray(tr.max_abs_error_late_rad) <= np.abs(result.e).max(axis=0))
    assert result.summary.expectations is None  # late_start and settle_band bound nothing
    # without the key the window starts at 5 s: a 2 s run has none
    default = armrl.simulate(_case1(2.0), progress=False).summary
    assert default.tracking.late_start_s == 5.0 and default.tracking.max_abs_error_late_rad is None


def test_the_settle_band_is_the_scenarios(stated_run):
    _, result = stated_run
    tr = result.summary.tracking
    assert tr.settle_band == [1e-9, 1e-9] and tr.settle_time_s is None
    assert "never settled inside the settle band (1e-09 rad per joint)" in result.summary.message


def test_a_bound_on_the_late_window_is_checked():
    scenario = _case1(2.0, expect={"late_start": 1.0, "max_abs_error_late_rad": 1e-9})
    checks = armrl.simulate(scenario, progress=False).summary.expectations
    assert checks.holds is False and list(checks.checks) == ["max_abs_error_late_rad"]


@pytest.mark.parametrize("late_start", [2.0, 7.5])
def test_a_late_start_at_or_past_the_duration_is_refused_at_read(late_start):
    said = (r"expect\.late_start: the late window would be empty; give late_start below "
            rf"duration \(2 s\), got {late_start:g} s")  # fmt: skip
    with pytest.raises(armrl.ScenarioError, match=said) as err:
        _case1(2.0, expect={"late_start": late_start})
    assert "\n" not in str(err.value)
    assert _case1(2.0, expect={"late_start": 1.9}).expect["late_start"] == 1.9


def test_the_cli_refuses_a_late_start_past_the_duration_in_one_line(tmp_path):
    path = tmp_path / "late.toml"
    path.write_text(f'extends = "{CASE1}"\nduration = 1.0\n[expect]\nlate_start = 5.0\n')
    out = tmp_path / "run"
    done = cli_in_process("run", path, "--out", out)
    assert done.returncode == 2 and not out.exists()
    assert len(done.stderr.strip().splitlines()) == 1 and "late window would be" in done.stderr


def test_a_window_named_by_its_start_is_refused_naming_the_new_keys():
    with pytest.raises(armrl.ScenarioError) as err:
        _case1(2.0, expect={"max_abs_error_after_5s_rad": 0.03})
    message = str(err.value)
    assert "expect.max_abs_error_after_5s_rad" in message
    assert "max_abs_error_late_rad" in message and "late_start = 5" in message


def test_the_cli_refuses_the_old_key_in_one_line_and_writes_nothing(tmp_path):
    path = tmp_path / "old.toml"
    path.write_text(
        f'extends = "{CASE1}"\nduration = 1.0\n[expect]\nmax_abs_error_after_5s_rad = 0.03\n'
    )
    out = tmp_path / "run"
    done = cli_in_process("run", path, "--out", out)
    assert done.returncode == 2 and not out.exists()
    assert len(done.stderr.strip().splitlines()) == 1 and "late_start = 5" in done.stderr


def test_one_band_for_joints_of_both_kinds_is_refused():
    table = armrl.load_scenario(SCENARIOS / "track.toml", robot=str(LIFT_ARM), duration=0.5).table
    with pytest.raises(armrl.ScenarioError, match="give one band per joint, each in its unit"):
        armrl.scenario_from_dict({**table, "expect": {"settle_band": 0.05}})
    scenario = armrl.scenario_from_dict({**table, "expect": {"settle_band": [0.1, 0.02, 0.1]}})
    assert scenario.expect["settle_band"] == [0.1, 0.02, 0.1]


def test_the_workspace_margin_follows_the_joints_units():
    robot = armrl.load_robot(LIFT_ARM)  # yaw [rad], lift [m], elbow [rad]
    middle = 0.5 * (robot.lower + robot.upper)
    lo, hi = workspace(np.tile(middle, (3, 1)), robot)
    np.testing.assert_allclose(middle - lo, [0.2, 0.04, 0.2], rtol=1e-12)
    np.testing.assert_allclose(hi - middle, [0.2, 0.04, 0.2], rtol=1e-12)


def test_an_unbounded_prismatic_joint_is_not_taken_as_plus_minus_pi_metres(tmp_path):
    text = LIFT_ARM.read_text()
    stated = '<limit lower="0.0" upper="0.4" effort="60"'
    assert text.count(stated) == 1
    text = text.replace(stated, '<limit lower="0" upper="0" effort="60"')  # the lift: unbounded
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    robot = armrl.load_robot(path)
    lo, hi = joint_ranges(robot)
    assert (lo[1], hi[1]) == (-0.6, 0.6)  # [m], not ±π m
    # an encoder of 2 cm reads that range in 60 counts (in 2π m it would read 314)
    [(key, problem)] = coarse_encoders(SensorSpec(linear_resolution=0.02), robot)
    assert key == "linear_resolution" and "'lift' would read its range of 1.2 m in 60" in problem


class _Recorder:
    """A plant that records where a payload goes (its robot is real)."""

    def __init__(self, robot):
        self.robot = robot
        self.payloads = []

    def add_payload(self, mass, frame):
        self.payloads.append((mass, frame))


def test_the_payload_goes_on_the_tool_frames_body_not_the_last_joints():
    panda = armrl.load_robot("panda", lock=["panda_finger_joint2"])  # a finger is its last joint
    model = panda.model
    assert model.names[model.njoints - 1].startswith("panda_finger")
    plant = _Recorder(panda)
    faults = Faults(FaultSpec(payload_mass=1.0, payload_time=0.0), plant, 0, 1e-3)
    faults.actuate(0.0, np.zeros(panda.nv))
    [(mass, frame)] = plant.payloads
    body = panda.kinematics.body(frame)
    assert mass == 1.0 and frame == panda.tool_frame and model.names[body] == "panda_joint7"
    assert faults.report()["payload_link"] == panda.tool_frame


def test_the_payload_goes_on_the_link_the_scenario_names():
    scenario = _case1(1.0, faults={"payload_mass": 2.0, "payload_link": "link1"})
    assert scenario.faults.payload_link == "link1"
    plant = make_plant(scenario, scenario_disturbance(scenario))
    masses = [plant.robot.model.inertias[j].mass for j in (1, 2)]
    Faults(scenario.faults, plant, 0, scenario.period).actuate(0.0, np.zeros(2))
    after = [plant.robot.model.inertias[j].mass for j in (1, 2)]
    assert after == pytest.approx([masses[0] + 2.0, masses[1]], abs=1e-12)
    with pytest.raises(armrl.ScenarioError, match="faults.payload_link"):
        _case1(1.0, faults={"payload_mass": 2.0, "payload_link": "no_such_link"})
    with pytest.raises(armrl.ScenarioError, match="is fixed to the base"):
        _case1(1.0, faults={"payload_mass": 2.0, "payload_link": scenario.model.frames[0]})


def test_a_summary_that_names_the_window_by_its_start_reads_as_the_late_window():
    old = Summary.from_dict({"tracking": {"max_abs_error_after_5s_rad": [1e-3, 2e-3]}})
    assert old.tracking.max_abs_error_late_rad == [1e-3, 2e-3]
    assert old.tracking.late_start_s == 5.0
