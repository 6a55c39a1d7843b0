"""What the results check and show: the plant-based check, exact weights of a terms basis, the
figures' error and torque panels, the printout and ``armrl --version``."""

import dataclasses

import matplotlib.pyplot as plt
import numpy as np
import pytest
from conftest import PAPER_ARM, PAPER_ARM_LIMITED, SCENARIOS, run_cli

import armrl
from armrl.control.basis import InertiaBasis, PolynomialBasis
from armrl.control.ground_truth import exact_cost, ground_truth_P, weights_in_basis
from armrl.results import plots
from armrl.results.printout import reached, run_lines
from armrl.results.result import table1

INERTIA_TERMS = ["e1^2", "e1*e2", "e2^2", "s1^2*M11", "s1*s2*M12", "s2^2*M22"]


def _track(duration=1.0, mass_scale=1.0, inertia_scale=1.0, basis=None, robot=PAPER_ARM):
    table = armrl.load_scenario(SCENARIOS / "track.toml", robot=str(robot)).table
    unc = {**table["uncertainty"], "mass_scale": mass_scale, "inertia_scale": inertia_scale}
    learning = table["learning"] if basis is None else {**table["learning"], "basis": basis}
    data = {**table, "duration": duration, "uncertainty": unc, "learning": learning}
    return armrl.scenario_from_dict(data)


@pytest.fixture(scope="module")
def track_runs():
    return {
        "same": armrl.simulate(_track(duration=2.5), progress=False),
        "off": armrl.simulate(_track(2.5, mass_scale=2.5, inertia_scale=0.3), progress=False),
    }


def test_the_plant_check_sees_a_model_that_differs_from_the_plant(track_runs):
    same, off = track_runs["same"].summary, track_runs["off"].summary
    for s in (same, off):
        pc = s.plant_check
        assert pc is not None and "plant_check" in s.to_dict()
        assert len(pc.cost_to_go_measured) == len(pc.cost_to_go_predicted) > 0
        assert pc.max_abs_bellman_error_along_run > 0 and pc.mean_running_cost_along_run > 0
    # model = plant: the plant's check is the model's, and W* solves the plant's HJB
    assert same.plant_check.exact_weights_max_abs_bellman_error_at_check_states <= 1e-9
    np.testing.assert_allclose(
        same.plant_check.max_abs_bellman_error_at_check_states,
        same.learning.max_abs_bellman_error_at_check_states,
        rtol=1e-6,
    )
    # masses x2.5, inertias x0.3 in the model: W* of the model is far from solving the plant's
    assert off.plant_check.exact_weights_max_abs_bellman_error_at_check_states > 1.0
    assert off.plant_check.max_relative_bellman_error_at_check_states > 0.1


def test_the_ground_truth_cost_is_recognised_from_q():
    P = np.array([[2.0, -2.0], [-2.0, 3.0]])
    lam, R = np.array([[15.6, 10.6], [10.6, 10.4]]), 0.25 * np.eye(2)
    Q = exact_cost(2, P, lam, R).Q
    np.testing.assert_allclose(ground_truth_P(Q, R, lam), P, rtol=0, atol=1e-12)
    other = Q.copy()
    other[0, 0] += 1.0
    assert ground_truth_P(other, R, lam) is None


def test_the_inertia_basis_written_as_terms_gets_its_exact_weights(rng):
    robot = armrl.load_robot(PAPER_ARM)
    P = np.array([[2.0, -0.5], [-0.5, 1.0]])
    points = [
        armrl.control.basis.make_point(robot, rng.uniform(-1, 1, 8), np.zeros(2), np.eye(2))
        for _ in range(40)
    ]
    found = weights_in_basis(PolynomialBasis(INERTIA_TERMS, 2), points, P)
    np.testing.assert_allclose(found, InertiaBasis(2).exact_weights(P), rtol=0, atol=1e-12)
    # without s2^2 M22 the value function is not in the span: no weights are claimed
    assert weights_in_basis(PolynomialBasis(INERTIA_TERMS[:-1], 2), points, P) is None


def test_a_terms_basis_with_the_ground_truth_cost_is_checked_exactly():
    result = armrl.simulate(_track(duration=0.3, basis={"terms": INERTIA_TERMS}), progress=False)
    lr = result.summary.learning
    named = armrl.simulate(_track(duration=0.3), progress=False).summary.learning
    np.testing.assert_allclose(lr.exact_weights, named.exact_weights, rtol=0, atol=1e-9)
    assert lr.max_weight_error is not None
    assert "–" not in table1(result) and "n/a" not in table1(result)


def _axis_with(fig, label: str):
    return [ax for ax in fig.axes if label in ax.get_ylabel()]


def test_the_error_panels_show_each_joint_at_its_size(track_runs):
    result = track_runs["same"]
    e_max = np.abs(result.e).max(axis=0)
    assert e_max.max() < 0.01  # the errors this is about: far below the old ±0.2 rad axis
    fig = plots.tracking(result)
    names = result.summary.joint_names
    assert names == list(armrl.load_robot(PAPER_ARM).joint_names)
    panels = _axis_with(fig, "|e|")
    assert len(panels) == 2  # one per joint
    for j, ax in enumerate(panels):
        assert ax.get_yscale() == "log"
        lo, hi = ax.get_ylim()
        assert lo < e_max[j] / 10 and hi > 0.05  # its error and the settle bar both in view
    assert [ax.get_ylabel() for ax in fig.axes[::2]][:2] == [f"{n} [rad]" for n in names]
    dash = plots.dashboard(result)
    assert any(ax.get_yscale() == "log" and names[0] in str(ax.get_legend_handles_labels())
               for ax in dash.axes)  # fmt: skip
    plt.close("all")


def test_each_joint_is_drawn_in_its_own_unit(track_runs):
    result = track_runs["same"]
    units = {"position": ["rad", "m"], "velocity": ["rad/s", "m/s"], "effort": ["N m", "N"]}
    summary = dataclasses.replace(result.summary, joint_names=["yaw", "lift"], joint_units=units)
    lifted = armrl.Result(summary, result.arrays)
    labels = [ax.get_ylabel() for ax in plots.tracking(lifted).axes]
    assert {"yaw [rad]", "lift [m]", "|e| [rad]", "|e| [m]"} <= set(labels)
    assert {"yaw [N m]", "lift [N]"} <= {ax.get_ylabel() for ax in plots.torque(lifted).axes}
    plt.close("all")


def test_torque_is_drawn_against_each_joints_effort_limits():
    result = armrl.simulate(_track(duration=0.5, robot=PAPER_ARM_LIMITED), progress=False)
    fig = plots.torque(result)
    effort = result.summary.effort_Nm
    for j, name in enumerate(result.summary.joint_names):
        (ax,) = _axis_with(fig, name)
        levels = {round(float(line.get_ydata()[0]), 9) for line in ax.get_lines()[2:]}
        assert {round(effort[j], 9), round(-effort[j], 9)} <= levels
        lo, hi = ax.get_ylim()
        assert lo <= -effort[j] and hi >= effort[j]
    plt.close("all")


def test_the_printout_keeps_significant_digits_and_names_the_worst_joint(track_runs):
    s = track_runs["same"].summary
    tracking = dataclasses.replace(
        s.tracking, rms_error_rad=3.1e-5, max_abs_error_late_rad=[2e-5, 4.2e-5]
    )
    text = "\n".join(run_lines(dataclasses.replace(s, tracking=tracking)))
    assert "RMS error 3.1e-05 rad" in text and "0.0000" not in text
    assert f"4.2e-05 rad at {s.joint_names[1]}" in text
    assert "on the plant" in text


def test_the_message_says_what_the_weights_reached(track_runs):
    learned = track_runs["same"].summary.learning
    far = dataclasses.replace(learned, max_weight_error=0.23, approximation=False)
    assert "not at its solution" in reached(far) and "0.23" in reached(far)
    near = dataclasses.replace(learned, max_weight_error=3e-13, approximation=False)
    assert reached(near).startswith("weights on the model's stabilizing HJB solution")


def test_version_prints_the_libraries_and_exits_0():
    import mujoco
    import numba
    import pinocchio

    proc = run_cli("--version")
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    for name, version in (
        ("armrl", "0."),
        ("Pinocchio", pinocchio.__version__),
        ("NumPy", np.__version__),
        ("Numba", numba.__version__),
        ("MuJoCo", mujoco.__version__),
    ):
        assert f"{name} {version}" in out, out


def test_figures_of_a_robot_with_no_effort_limit_are_drawn():
    # effort="0" on both joints of example-robot-data's double pendulum: no limit stated
    scenario = armrl.load_scenario(SCENARIOS / "track.toml", robot="double_pendulum", duration=0.5)
    result = armrl.simulate(scenario, progress=False)
    assert not np.isfinite(result.summary.effort_Nm).any()
    for draw in (plots.torque, plots.dashboard, plots.tracking):
        fig = draw(result)
        for ax in fig.axes:
            assert np.all(np.isfinite(ax.get_ylim()))
    texts = [t.get_text() for ax in plots.torque(result).axes for t in ax.texts]
    assert texts.count("no effort limit stated") == 2
    plt.close("all")


def test_a_summary_reports_non_finite_bellman_terms_instead_of_crashing(monkeypatch):
    from armrl.results import printout
    from armrl.sim import learning as summarize
    from armrl.sim.build import build_controller

    scenario = armrl.load_scenario(SCENARIOS / "track.toml", robot=str(PAPER_ARM))
    controller = build_controller(scenario)
    points = summarize.check_points(scenario, controller)
    real = summarize.point_terms

    def overflowing(*args):  # the terms of gains so large their squares overflow
        terms = real(*args)
        terms.phi[:] = np.inf
        return terms

    monkeypatch.setattr(summarize, "point_terms", overflowing)
    learned = summarize.learning_summary(scenario, controller, points)
    assert learned.max_abs_bellman_error_at_check_states is None and learned.branch == "unknown"
    assert "max |delta| = not finite" in printout._outcome(learned, "tracks")
