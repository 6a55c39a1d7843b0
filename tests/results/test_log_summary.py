"""A loop's own log summarised as armrl summarises its runs (:func:`armrl.summarize_log`)."""

import json

import numpy as np
import pytest
from conftest import SCENARIOS

import armrl
from armrl.results.summary import Summary


@pytest.fixture(scope="module")
def logged_run():
    """3 s of Case 1 logged at the controller's rate, late window from 1 s: the log of a loop."""
    table = armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=3.0).table
    rate = table["simulation"]["controller_rate"]
    simulation = {**table["simulation"], "log_rate": rate}
    expect = {"late_start": 1.0, "settle_band": [0.05, 0.02]}
    scenario = armrl.scenario_from_dict({**table, "simulation": simulation, "expect": expect})
    return scenario, armrl.simulate(scenario, progress=False)


def _summarise(scenario, run, **kwargs):
    return armrl.summarize_log(run.t, run.q, run.dq, run.tau, run.q_ref, scenario.model,
                               expect=scenario.expect, **kwargs)  # fmt: skip


def test_a_logged_run_gets_the_runs_own_tracking_and_effort(logged_run, tmp_path):
    scenario, run = logged_run
    out = tmp_path / "log"
    log = _summarise(scenario, run, out=out).summary
    assert log.tracking == run.summary.tracking  # settle time, windows, bands, every figure
    assert log.tracking.late_start_s == 1.0 and log.tracking.max_abs_error_late_rad is not None
    assert log.peak_torque_Nm == run.summary.peak_torque_Nm
    assert log.peak_torque_over_effort == run.summary.peak_torque_over_effort
    assert log.velocity["peak"] == run.summary.velocity["peak"]
    ts, mine = run.summary.task_space, log.task_space
    assert mine.frame == ts.frame and mine.late == ts.late and mine.last_half == ts.last_half
    assert log.duration_s == run.summary.duration_s
    assert log.controller_period_s == pytest.approx(scenario.period, rel=1e-9)
    written = Summary.load(out / "summary.json")
    assert written.tracking == log.tracking and written.learning is None
    assert json.loads((out / "summary.json").read_text())["tracking"]["late_start_s"] == 1.0
    assert sorted(p.name for p in (out / "figures").iterdir()) == [
        "task_space.png",
        "torque.png",
        "tracking.png",
    ]


def test_a_logged_run_gets_the_runs_oscillation_figures(logged_run):
    scenario, run = logged_run
    mine, theirs = _summarise(scenario, run).summary.oscillation, run.summary.oscillation
    assert mine["window_s"] == pytest.approx(theirs["window_s"], rel=1e-9)
    assert mine["oscillating"] == theirs["oscillating"]
    for key in ("torque_line", "torque_line_hz", "torque_sustain"):  # the torque: the same log
        np.testing.assert_allclose(mine[key], theirs[key], rtol=1e-9, atol=1e-15)
    # the reference's velocity differentiated from q_ref (1e-9 of it here), not its own
    np.testing.assert_allclose(mine["velocity_error_rms"], theirs["velocity_error_rms"], rtol=1e-6)


def test_the_bounds_of_expect_are_checked_on_a_log(logged_run):
    scenario, run = logged_run
    bounds = {**scenario.expect, "max_abs_error_late_rad": 1e-12}
    log = armrl.summarize_log(run.t, run.q, run.dq, run.tau, run.q_ref, scenario.model,
                              expect=bounds).summary  # fmt: skip
    assert log.expectations.holds is False and log.status == "degraded"
    assert any("max_abs_error_late_rad" in reason for reason in log.status_reasons)


def test_a_log_of_the_wrong_shape_is_refused_in_one_line(logged_run, tmp_path):
    scenario, run = logged_run
    with pytest.raises(armrl.ArmrlError, match=r"tau must be \(T, n\) = \(\d+, 2\)"):
        armrl.summarize_log(run.t, run.q, run.dq, run.tau[:, :1], run.q_ref, scenario.model,
                            out=tmp_path / "bad")  # fmt: skip
    with pytest.raises(armrl.ArmrlError, match="expect.max_abs_error_after_5s_rad: is now max_abs"):
        armrl.summarize_log(run.t, run.q, run.dq, run.tau, run.q_ref, scenario.model,
                            expect={"max_abs_error_after_5s_rad": 0.1})  # fmt: skip
    assert not (tmp_path / "bad").exists()


@pytest.mark.parametrize(
    ("expect", "message"),
    [
        ({"settle_band": -1}, r"summarize_log: expect\.settle_band: .*> 0"),
        ({"settle_band": 0}, r"summarize_log: expect\.settle_band: .*> 0"),
        ({"settle_band": float("nan")}, r"summarize_log: expect\.settle_band: "),
        ({"settle_band": [0.05, 0.02, 0.01]}, r"summarize_log: expect\.settle_band: .*\(2,\)"),
        ({"late_start": -3}, r"summarize_log: expect\.late_start: .*>= 0"),
        ({"late_start": "x"}, r"summarize_log: expect\.late_start: "),
        (5, r"summarize_log: expect must be a dict of \[expect\]'s keys .*got int 5"),
    ],
)
def test_expect_of_a_log_is_checked_as_the_expect_section_is(logged_run, expect, message):
    scenario, run = logged_run
    with pytest.raises(armrl.ArmrlError, match=message) as refused:
        armrl.summarize_log(run.t, run.q, run.dq, run.tau, run.q_ref, scenario.model,
                            expect=expect)  # fmt: skip
    assert "\n" not in str(refused.value)


def test_a_log_for_a_robot_that_is_not_one_is_refused_in_one_line(logged_run):
    _, run = logged_run
    with pytest.raises(armrl.ArmrlError, match="robot must be an armrl Robot, got str 'panda'"):
        armrl.summarize_log(run.t, run.q, run.dq, run.tau, run.q_ref, "panda")


def test_a_log_with_a_non_finite_sample_is_refused_naming_the_first(logged_run, tmp_path):
    scenario, run = logged_run
    q = run.q.copy()
    q[7, 1] = q[9, 0] = np.nan
    with pytest.raises(armrl.ArmrlError, match=r"q\[7, 1\] is nan \(sample 7, t = [\d.e-]+ s"):
        armrl.summarize_log(run.t, q, run.dq, run.tau, run.q_ref, scenario.model,
                            out=tmp_path / "bad")  # fmt: skip
    assert not (tmp_path / "bad").exists()
