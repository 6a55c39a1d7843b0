"""Every reference checked before the run: its position against the joint limits, its velocity
against the velocity limits, and the torque it needs against the effort limits."""

import re

import numpy as np
import pinocchio as pin
import pytest
from conftest import SCENARIOS, run_cli

import armrl
from armrl.control.motion.spline import JointSpline
from armrl.control.reference import Blend, Sinusoid
from armrl.core.errors import ArmrlError
from armrl.scenario import controller_robot
from armrl.scenario.files import parse_file, scenario_toml

# paper_case1.toml (limits ±2π, no effort or velocity limit), its first joint's sinusoid moved up:
# q1 = 3 sin t + 4 rad reaches 7 rad at t = π/2 s, past the upper limit 2π = 6.283 rad
PAST_A_LIMIT = f"""extends = "{SCENARIOS / "paper_case1.toml"}"
duration = 2.0
[reference]
offset = [4.0, 0.0]
[controller]
joint_limits = false
"""


def _panda_track(**controller) -> dict:
    """track.toml on the Panda, its gains given by hand (no design), ``controller`` added."""
    table = parse_file(SCENARIOS / "track.toml", {"robot": "panda", "duration": 0.2})
    gains = {"lambda1": 10.0, "lambda2": 20.0, "rise_bandwidth": 100.0, "gamma1_per_inertia": 1.0}
    table["controller"] = {**gains, "feedforward": "model", **controller}
    return table


# the Panda stretched out: joint 2 holds the arm level; a model with masses 80 % high needs
# 1.8 x 55.7 = 100 N m there, above its 87 N m
STRETCHED = {"kind": "step", "value": [0.0, 1.5, 0.0, -0.3, 0.0, 1.8, 0.0]}


def _one_line(proc) -> str:
    line = proc.stderr.strip()
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert "\n" not in line and "Traceback" not in line, line
    return line


def test_a_sinusoid_past_a_joint_limit_is_refused_in_one_line(tmp_path):
    path = tmp_path / "past.toml"
    path.write_text(PAST_A_LIMIT)
    out = tmp_path / "out"
    line = _one_line(run_cli("run", path, "--out", out, "--no-html", "--no-figures"))
    assert re.search(
        r"reference: joint '\w+' reaches 7 rad at t = 1\.57 s, above its upper limit 6\.283 rad; "
        r"keep the reference inside the joint's limits .*, or set controller\.joint_limits = true "
        r"to hold it inside them, or set controller\.position_limits = \"warn\" to run it anyway$",
        line,
    ), line
    assert not out.exists()  # nothing written
    # held inside its limits (the default), the same reference runs
    path.write_text(PAST_A_LIMIT.replace("joint_limits = false", "joint_limits = true"))
    s = armrl.simulate(armrl.load_scenario(path), progress=False).summary
    assert s.success and s.reference_check["position"]["over_limit"] == []
    assert s.joint_limits["reference_held_inside"] == [s.joint_names[0]]


def test_with_position_limits_warn_it_runs_degraded_with_the_figures(tmp_path):
    path = tmp_path / "past.toml"
    path.write_text(PAST_A_LIMIT + 'position_limits = "warn"\n')
    s = armrl.simulate(armrl.load_scenario(path), progress=False).summary
    assert s.status == "degraded"
    first = s.joint_names[0]
    assert (
        f'the reference leaves the joint limits (controller.position_limits = "warn"): joint '
        f"'{first}' reaches 7 rad at t = 1.57 s, above its upper limit 6.283 rad"
    ) in s.status_reasons
    position = s.to_dict()["reference_check"]["position"]
    assert position["check"] == "warn" and position["over_limit"] == [first]
    assert position["highest"][0] == pytest.approx(7.0, abs=1e-12)  # 3 sin(π/2) + 4, sampled
    assert position["highest_time_s"][0] == pytest.approx(np.pi / 2, abs=1e-12)
    assert position["upper"] == pytest.approx([2 * np.pi] * 2) and position["units"] == ["rad"] * 2
    assert position["lowest"][1] == pytest.approx(3 * np.cos(2.0), abs=1e-12)  # at the run's end


def test_a_step_the_arm_cannot_hold_is_refused_with_hand_given_gains(tmp_path):
    table = _panda_track()
    table["reference"] = dict(STRETCHED)
    table["uncertainty"] = {"mass_scale": 1.8}
    with pytest.raises(ArmrlError) as info:
        armrl.simulate(armrl.scenario_from_dict(table), progress=False)
    line = str(info.value)
    assert "\n" not in line
    assert re.search(
        r"reference: joint 'panda_joint2' carries a gravity load of 100\.\d N m at t = 0 s along "
        r"the reference, above its effort limit 87 N m; move the reference where the arm can hold "
        r"itself up, or check the URDF's effort limits .* uncertainty\.mass_scale\), or set "
        r'controller\.effort_limits = "warn" to run it anyway$',
        line,
    ), line
    # the same from the command line: exit 2, nothing written
    path = tmp_path / "heavy.toml"
    path.write_text(scenario_toml(table))
    out = tmp_path / "out"
    proc = run_cli("run", path, "--out", out, "--no-html", "--no-figures")
    assert _one_line(proc) == f"armrl: error: {path}: {line.split(': ', 1)[1]}"
    assert not out.exists()


def test_where_gains_auto_refuses_the_design_s_line_is_the_only_one():
    table = _panda_track()
    table["controller"] = {"gains": "auto", "feedforward": "model"}
    table["reference"] = dict(STRETCHED)
    table["uncertainty"] = {"mass_scale": 1.8}
    with pytest.raises(armrl.ScenarioError) as info:
        armrl.scenario_from_dict(table)  # refused at the design, before any run
    line = str(info.value)
    assert line.count("panda_joint2") == 1 and "controller.gains" in line, line
    # with hand-given gains nothing designs: the check before the run refuses, once
    table = _panda_track()
    table["reference"] = dict(STRETCHED)
    table["uncertainty"] = {"mass_scale": 1.8}
    with pytest.raises(ArmrlError, match="effort_limits") as info:
        armrl.simulate(armrl.scenario_from_dict(table), progress=False)
    assert str(info.value).count("panda_joint2") == 1


def test_with_effort_limits_warn_the_summary_has_the_model_s_torque():
    table = _panda_track(effort_limits="warn")
    table["reference"] = dict(STRETCHED)
    table["uncertainty"] = {"mass_scale": 1.8}
    sc = armrl.scenario_from_dict(table)
    s = armrl.simulate(sc, progress=False).summary
    assert s.status == "degraded"
    said = (
        'the reference needs more than the effort limit (controller.effort_limits = "warn"): '
        "joint 'panda_joint2' carries a gravity load of 100."
    )
    assert any(r.startswith(said) for r in s.status_reasons), s.status_reasons
    effort = s.reference_check["effort"]
    model = controller_robot(sc)  # the URDF's masses x 1.8
    held = armrl.scenario_reference(sc)(0.0)[0]  # the step, held inside the joints' bands
    gravity = pin.computeGeneralizedGravity(model.model, model.model.createData(), held)
    np.testing.assert_allclose(effort["peak"], np.abs(gravity), rtol=1e-12, atol=1e-12)
    assert effort["over_limit"] == ["panda_joint2"] and effort["check"] == "warn"
    assert effort["limit"] == [87.0] * 4 + [12.0] * 3 and effort["units"] == ["N m"] * 7
    assert effort["peak_over_limit"][1] == pytest.approx(abs(gravity[1]) / 87.0)


def test_the_torque_is_the_model_s_inverse_dynamics_with_its_friction_and_armature():
    from armrl.control.reference_check import check_reference

    robot = armrl.load_robot("panda", lock=["*finger*"], armature=0.05)
    robot.damping = np.full(7, 0.8)  # [N m s/rad]
    robot.friction_coulomb = np.full(7, 1.5)  # [N m]
    centre = 0.5 * (robot.lower + robot.upper)
    omega = np.array([1.0, 2.0, 1.0, 2.0, 1.0, 2.0, 1.0])  # [rad/s]
    sinusoid = Sinusoid(np.full(7, 0.3), omega, np.zeros(7), centre)
    actions = dict.fromkeys(("position", "velocity", "effort"), "warn")
    found = check_reference(robot, sinusoid, 10.0, 1e-3, actions, "test")
    expected = np.zeros(7)
    for t in np.linspace(0.0, 2 * np.pi, 4001):  # one common period, finely
        q, dq, ddq = sinusoid(t)
        tau = robot.mass_matrix(q) @ ddq + robot.coriolis_matrix(q, dq) @ dq + robot.gravity(q)
        expected = np.maximum(expected, np.abs(tau + 0.8 * dq + 1.5 * np.sign(dq)))
    np.testing.assert_allclose(found.effort.peak, expected, rtol=2e-3)
    without = armrl.load_robot("panda", lock=["*finger*"])  # no armature, no friction
    bare = check_reference(without, sinusoid, 10.0, 1e-3, actions, "test").effort.peak
    assert np.all(found.effort.peak > bare + 0.3)  # each joint's armature and friction count


def test_a_spline_past_its_velocity_limit_is_refused_and_its_figures_reported():
    from armrl.control.reference_check import check_reference

    robot = armrl.load_robot("panda", lock=["*finger*"])
    # joint 1 from -0.75 to 0.75 rad in 1 s, at rest at both ends: 1.875 x 1.5 = 2.8125 rad/s
    # at t = 0.5 s, above its 2.175 rad/s
    q = np.zeros((2, 7))
    q[:, 0] = [-0.75, 0.75]
    q[:, 3], q[:, 5] = -1.5, 1.6  # [rad]: outside their guard bands
    spline = JointSpline(np.array([0.0, 1.0]), q, np.zeros((2, 7)), np.zeros((2, 7)))
    actions = dict.fromkeys(("position", "velocity", "effort"), "refuse")
    with pytest.raises(ArmrlError) as info:
        check_reference(robot, spline, 5.0, 1e-3, actions, "spline")
    assert str(info.value) == (
        "spline: joint 'panda_joint1' needs 2.812 rad/s at t = 0.5 s, above its velocity limit "
        "2.175 rad/s; slow the motion (its knots further apart in time), or set "
        'controller.velocity_limits = "warn" to run it anyway'
    )
    # from Python, in a scenario, let run: the summary has its figures
    table = _panda_track(velocity_limits="warn")
    table["reference"] = {"kind": "custom", "trajectory": spline}
    table["initial"] = {"q": q[0].tolist(), "dq": 0.0}
    table["duration"] = 1.0  # [s]: the whole motion
    s = armrl.simulate(armrl.scenario_from_dict(table), progress=False).summary
    velocity = s.reference_check["velocity"]
    assert velocity["peak"][0] == pytest.approx(1.875 * 1.5, rel=1e-9)
    assert velocity["peak_time_s"][0] == pytest.approx(0.5, abs=1e-9)
    assert velocity["over_limit"] == ["panda_joint1"] and s.reference_check["samples"] > 1000
    assert any("the reference needs more than the velocity limit" in r for r in s.status_reasons)
    position = s.reference_check["position"]
    assert position["lowest"][0] == pytest.approx(-0.75) and position["highest"][0] == 0.75


def test_a_blend_past_a_limit_is_told_to_lengthen():
    from armrl.control.reference_check import check_reference

    robot = armrl.load_robot("panda", lock=["*finger*"])
    start = 0.5 * (robot.lower + robot.upper)
    blend = Blend(Sinusoid(np.zeros(7), np.zeros(7), np.zeros(7), start), 0.2)
    away = start.copy()
    away[0] += 1.0  # [rad]: 1.875 / 0.2 = 9.4 rad/s through the blend
    blend.anchor(0.0, away, np.zeros(7))
    actions = dict.fromkeys(("position", "velocity", "effort"), "refuse")
    with pytest.raises(ArmrlError, match=r"lengthen reference\.blend \(now 0\.2 s\)"):
        check_reference(robot, blend, 5.0, 1e-3, actions, "blend")
    actions["velocity"] = "warn"  # the torque of the blend's acceleration is refused next
    with pytest.raises(ArmrlError, match=r"joint1' needs .*controller\.effort_limits") as info:
        check_reference(robot, blend, 5.0, 1e-3, actions, "blend")
    assert "lengthen reference.blend (now 0.2 s)" in str(info.value)
    # a start outside the limits: the blend starts there, and the start is what to move
    outside = Blend(blend.nominal, 2.0)
    outside.anchor(0.0, np.where(np.arange(7) == 1, 2.0, start), np.zeros(7))  # above 1.7628 rad
    with pytest.raises(ArmrlError) as info:
        check_reference(robot, outside, 5.0, 1e-3, actions, "start")
    assert str(info.value).startswith(
        "start: joint 'panda_joint2' reaches 2 rad at t = 0 s, above its upper limit 1.763 rad; "
        "the run starts there: start inside the joint's limits (initial.q or q_range), or set "
        'controller.position_limits = "warn"'
    ), info.value


def test_a_reference_without_an_exosystem_held_inside_the_limits_runs():
    # the Panda's joint 6 at 0 rad is inside its guard band (its range is [-0.0175, 3.7525] rad):
    # the reference is held, and the learning reads q̈_ref along it (it has no exosystem)
    def trajectory(t):
        q = np.array([0.3 * np.sin(t), 0.0, 0.0, -1.5, 0.0, 0.0, 0.0])
        dq = np.array([0.3 * np.cos(t), 0, 0, 0, 0, 0, 0.0])
        return q, dq, np.array([-0.3 * np.sin(t), 0, 0, 0, 0, 0, 0.0])

    table = _panda_track(position_limits="warn")  # a motion given is refused where it is held
    table["reference"] = {"kind": "custom", "trajectory": trajectory}
    s = armrl.simulate(armrl.scenario_from_dict(table), progress=False).summary
    assert s.joint_limits["reference_held_inside"] == ["panda_joint6"]
    assert s.status == "degraded" and "inside the guard band" in " ".join(s.status_reasons)


@pytest.mark.parametrize("margin, refused", [(0.05, True), (0.0, False)])
def test_a_motion_the_guard_band_would_move_is_refused_not_changed(tmp_path, margin, refused):
    # a recording whose Panda joint 4 reaches -0.15 rad: inside its limit (-0.0698 rad) but
    # within 5 % of its range of it, where the controller would hold the reference at -0.22 rad
    t = np.linspace(0.0, 2.0, 201)  # [s]
    q = np.tile([0.0, 0.0, 0.0, -1.0, 0.0, 1.6, 0.0], (t.size, 1))
    q[:, 3] = -1.0 + 0.85 * np.sin(np.pi * t / 4) ** 2  # [rad]: -1 to -0.15, at rest at both ends
    np.savez(tmp_path / "near.npz", t=t, q=q)
    table = _panda_track(joint_limit_margin=margin)
    table.update(duration=2.0, initial={"q": "reference"},
                 reference={"kind": "file", "path": str(tmp_path / "near.npz")})  # fmt: skip
    (tmp_path / "near.toml").write_text(scenario_toml(table))
    proc = run_cli("run", str(tmp_path / "near.toml"), "--out", str(tmp_path / "out"),
                   "--no-figures", "--no-html")  # fmt: skip
    if refused:
        line = _one_line(proc)
        assert "joint 'panda_joint4' reaches -0.15 rad at t = 2 s, inside the guard band" in line
        assert "controller.joint_limit_margin" in line and not (tmp_path / "out").exists()
    else:  # no band: the motion runs as given
        assert proc.returncode == 0, proc.stderr
