"""MJCF robots: read as MuJoCo reads them, the same model in both engines, refused in one line."""

import json
import shutil

import numpy as np
import pytest
from browser import MESH_COUNT_JS, open_page, require_chromium
from conftest import ROOT, SCENARIOS, run_cli

import armrl
from armrl.core.errors import RobotError
from armrl.scenario.files import parse_file

ARM = ROOT / "robots" / "mjcf_arm" / "arm.xml"

#: A two-link arm to vary per test: ``{joints}``, ``{extra}`` (top-level elements) and
#: ``{tip}`` (what the second body holds) are filled in.
TEMPLATE = """<mujoco model="t">
  <compiler angle="radian"/>
  <worldbody>
    <body name="a" pos="0 0 0.1">
      <inertial pos="0 0 0.1" mass="1" diaginertia="0.01 0.01 0.01"/>
      {joint_a}
      <body name="b" pos="0 0 0.2">
        <inertial pos="0.1 0 0" mass="0.5" diaginertia="0.001 0.002 0.003"/>
        <joint name="j2" axis="0 1 0" range="-1 1"/>
        {tip}
      </body>
    </body>
  </worldbody>
  {extra}
</mujoco>
"""


def _mjcf(tmp_path, joint_a='<joint name="j1" axis="0 0 1" range="-1 1"/>', tip="", extra=""):
    path = tmp_path / "robot.xml"
    path.write_text(TEMPLATE.format(joint_a=joint_a, tip=tip, extra=extra))
    return path


def test_the_shipped_arm_is_read_as_mujoco_reads_it():
    robot = armrl.load_robot(ARM)
    assert robot.joint_names == ("yaw", "shoulder", "elbow")
    # degrees (compiler angle) into radians, the include's default classes, childclass
    assert np.allclose(robot.upper, np.radians([170, 120, 150]))
    assert np.allclose(robot.damping, [0.4, 0.4, 0.2])
    assert np.allclose(robot.model.armature, [0.05, 0.05, 0.02])
    # effort: motor ctrlrange × gear, forcerange × gear, the joint's actuatorfrcrange
    assert np.allclose(robot.effort, [20.0, 40.0, 15.0])
    assert [j.effort_source.split()[0] for j in robot.joints] == ["motor", "actuator",
                                                                  "actuatorfrcrange"]  # fmt: skip


def test_mass_matrix_and_gravity_equal_mujocos_at_100_configurations():
    import mujoco

    from armrl.robot.mujoco_model import dynamics_spec

    robot = armrl.load_robot(ARM)
    model = dynamics_spec(mujoco, robot.xml, "arm").compile()
    data = mujoco.MjData(model)
    full = np.zeros((3, 3))
    rng = np.random.default_rng(7)
    for q in rng.uniform(robot.lower, robot.upper, size=(100, 3)):
        data.qpos[:], data.qvel[:] = q, 0.0
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        mass = robot.mass_matrix(q)
        assert np.abs(mass - full).max() <= 1e-9 * np.abs(full).max()
        assert np.allclose(robot.gravity(q), data.qfrc_bias, rtol=1e-9, atol=1e-12)


def test_friction_loss_damping_and_armature_come_from_the_file(tmp_path):
    joint = ('<joint name="j1" axis="0 0 1" range="-1 1" damping="0.3" frictionloss="0.7" '
             'armature="0.2"/>')  # fmt: skip
    robot = armrl.load_robot(_mjcf(tmp_path, joint_a=joint))
    assert robot.damping[0] == 0.3 and robot.friction_coulomb[0] == 0.7
    assert robot.model.armature[0] == 0.2
    # a joint no actuator drives and with no force range states no limit
    assert np.all(np.isinf(robot.effort))
    assert robot.joints[0].effort_source == "none stated"


def test_mjcf_text_is_a_robot_too():
    text = TEMPLATE.format(joint_a='<joint name="j1" axis="0 0 1"/>', tip="", extra="")
    robot = armrl.load_robot(text)
    assert robot.source.format == "mjcf" and robot.joint_names == ("j1", "j2")
    assert robot.joints[0].kind == "continuous" and np.isinf(robot.upper[0])


def test_a_locked_joint_is_held_in_both_engines(tmp_path):
    import mujoco

    from armrl.robot.mujoco_model import dynamics_spec

    joint = '<joint name="j1" axis="0 0 1" range="0.3 1"/>'  # held at its limit nearest 0
    robot = armrl.load_robot(_mjcf(tmp_path, joint_a=joint), lock=["j1"])
    assert robot.joint_names == ("j2",) and robot.locked == {"j1": 0.3}
    model = dynamics_spec(mujoco, robot.xml, "t", robot.locked).compile()
    data = mujoco.MjData(model)
    data.qpos[:] = 0.4
    mujoco.mj_forward(model, data)
    assert np.allclose(robot.gravity(np.array([0.4])), data.qfrc_bias, atol=1e-12)


def test_an_equality_between_locked_joints_is_accepted(tmp_path):
    extra = '<equality><joint joint1="j1" joint2="j2"/></equality>'
    tip = ('<body name="c" pos="0.2 0 0"><inertial pos="0.05 0 0" mass="0.2" '
           'diaginertia="1e-4 1e-4 1e-4"/><joint name="j3" axis="0 1 0"/></body>')  # fmt: skip
    with pytest.raises(RobotError, match="couples joints 'j1', 'j2'.*lock them"):
        armrl.load_robot(_mjcf(tmp_path, tip=tip, extra=extra))
    robot = armrl.load_robot(_mjcf(tmp_path, tip=tip, extra=extra), lock=["j1", "j2"])
    assert robot.joint_names == ("j3",)


BAD = {
    "free joint": ('<freejoint name="float"/>', "", "", "'float' is a free joint"),
    "joint spring": ('<joint name="j1" axis="0 0 1" stiffness="3"/>', "", "", "has a spring"),
    "ball joint": ('<joint name="j1" type="ball"/>', "", "", "ball joint; armrl models one"),
    "missing include": (None, "", '<include file="nothere.xml"/>', "<include file='nothere.xml'>"),
    "tendon coupling": (None, "", '<tendon><fixed name="t" stiffness="5"><joint joint="j1" '
                        'coef="1"/><joint joint="j2" coef="-1"/></fixed></tendon>',
                        "tendon 't' couples joints 'j1', 'j2'"),
    "mesh outside": (None, "", '<asset><mesh name="m" file="../../etc/passwd.stl"/></asset>',
                     "lies outside its folder"),
    "entity": (None, "", "", "XML entities are not allowed"),
    "frame": (None, '<frame pos="0.1 0 0"><geom size="0.01"/></frame>', "",
              "a <frame> (unnamed) is not read"),
    "radian range in degrees": ('<joint name="j1" axis="0 0 1" range="-170 170"/>', "", "",
                                "joint 'j1' has range [-170, 170] rad, more than two turns"),
    "actuator on a site": (None, '<site name="s"/>', '<actuator><motor name="m" site="s" '
                           'gear="0 0 0 0 0 1"/></actuator>', "actuator 'm' drives a site, not"),
    "two joints in a body": ('<joint name="j1" axis="0 0 1"/><joint name="j0" axis="0 1 0"/>',
                             "", "", "body 'a' has the joints ['j1', 'j0']"),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(BAD))
def test_malformed_or_unsupported_mjcf_is_one_line_and_nothing_written(tmp_path, case):
    joint, tip, extra, message = BAD[case]
    path = _mjcf(tmp_path, **({"joint_a": joint} if joint else {}), tip=tip, extra=extra)
    if case == "entity":
        text = path.read_text()
        path.write_text('<!DOCTYPE m [<!ENTITY x "1">]>\n' + text.replace('mass="1"', 'mass="&x;"'))
    out = tmp_path / "run"
    proc = run_cli("run", SCENARIOS / "track.toml", "--robot", path, "--duration", "0.1",
                   "--out", out)  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr and not out.exists()


def test_a_body_whose_inertia_comes_from_its_geoms_is_refused(tmp_path):
    tip = '<body name="c"><joint name="j3"/><geom size="0.1"/></body>'
    path = _mjcf(tmp_path, tip=tip)
    with pytest.raises(RobotError, match="body 'c' takes its inertia from its geoms"):
        armrl.load_robot(path)


def test_the_engines_agree_on_the_shipped_arm_with_the_controller_in_the_loop():
    table = parse_file(SCENARIOS / "track.toml", {"robot": str(ARM), "duration": 10.0})
    # Coulomb friction, which the two plants model differently (README), off; all else as in
    # track.toml: a random start, a sinusoid and a random disturbance, a model 20 % off
    table["uncertainty"] = {**table["uncertainty"], "coulomb_friction_effort_fraction": 0.0}
    mujoco = {**table, "simulation": {**table["simulation"], "engine": "mujoco"}}
    a = armrl.simulate(armrl.scenario_from_dict(table), progress=False)
    b = armrl.simulate(armrl.scenario_from_dict(mujoco), progress=False)
    assert a.success and b.success
    assert np.abs(a.q - b.q).max() <= 1e-6  # [rad] over 10 s, at every logged sample
    assert a.summary.effort_source == b.summary.effort_source


@pytest.mark.browser
def test_playback_of_an_mjcf_run_draws_its_mesh_and_primitives(tmp_path):
    require_chromium()
    from playwright.sync_api import sync_playwright

    out = tmp_path / "run"
    proc = run_cli("run", SCENARIOS / "track.toml", "--robot", ARM, "--duration", "3",
                   "--out", out, "--no-figures")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["effort_source"][2] == "actuatorfrcrange"
    requests = []
    with sync_playwright() as pw:
        browser, page = open_page(pw, out / "playback.html", requests)
        try:
            # the base's mesh, three capsules and a sphere, for the robot and for its ghost
            assert page.evaluate(MESH_COUNT_JS) == 10
            page.wait_for_timeout(300)
            first = page.screenshot()
            page.wait_for_timeout(1500)
            assert page.screenshot() != first
        finally:
            browser.close()
    fetched = [url for url in requests if not url.startswith(("file://", "data:", "blob:"))]
    assert requests and not fetched, fetched


def test_a_scene_that_includes_the_arm_is_the_arm(tmp_path):
    # as MuJoCo's model collections ship them: scene.xml includes the robot, adds a floor
    for item in ARM.parent.iterdir():
        target = tmp_path / item.name
        target.symlink_to(item, target_is_directory=item.is_dir())
    scene = tmp_path / "scene.xml"
    floor = '<worldbody><geom name="floor" type="plane" size="2 2 0.1"/></worldbody>'
    scene.write_text(f'<mujoco model="scene"><include file="arm.xml"/>{floor}</mujoco>')
    robot, arm, q = armrl.load_robot(scene), armrl.load_robot(ARM), np.zeros(3)
    assert robot.joint_names == ("yaw", "shoulder", "elbow")
    assert np.allclose(robot.mass_matrix(q), arm.mass_matrix(q))


def test_a_sweep_of_the_arm_with_includes_completes_from_another_folder(tmp_path):
    # the workers get the robot's text alone: its includes must be in it, not in their folder
    out = tmp_path / "sweep"
    args = ("sweep", SCENARIOS / "track.toml", "--robot", ARM, "--seeds", "0:1", "--workers", 1,
            "--duration", 0.5, "--out", out)  # fmt: skip
    proc = run_cli(*args, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "sweep_summary.json").read_text())
    assert summary["seeds_done"] == 1 and summary["failed_seeds"] == [], summary
    assert json.loads((out / "seeds" / "0.json").read_text())["robot"] == str(ARM)
    again = run_cli(*args, cwd=tmp_path)  # the worker ran the client's scenario: resumed as done
    # resumed, not run again: the same seed, finished (0.5 s is too short for the learning to
    # converge, so its status is degraded)
    assert again.returncode == 0 and "1 seeds: 0 ok, 1 degraded, 0 diverged" in again.stdout, (
        again.stdout + again.stderr
    )


def test_the_robot_s_text_holds_its_includes_and_its_hash_follows_them(tmp_path):
    from armrl.sim.summarize import scenario_hash

    shutil.copytree(ARM.parent, tmp_path / "arm")
    copy = tmp_path / "arm" / "arm.xml"
    text = armrl.load_robot(copy).source.text
    assert "<include" not in text and 'class="wrist"' in text  # defaults.xml, inlined
    loaded = armrl.load_robot(text)  # the text alone is the robot, read from any folder
    assert loaded.joint_names == ("yaw", "shoulder", "elbow")
    assert np.allclose(loaded.damping, [0.4, 0.4, 0.2])
    before = scenario_hash(armrl.load_scenario(SCENARIOS / "track.toml", robot=copy))
    defaults = tmp_path / "arm" / "defaults.xml"
    defaults.write_text(defaults.read_text().replace('damping="0.2"', 'damping="0.3"'))
    after = scenario_hash(armrl.load_scenario(SCENARIOS / "track.toml", robot=copy))
    assert after != before  # another included file: another robot


def test_a_doctype_or_a_byte_order_mark_is_still_mjcf(tmp_path):
    text = TEMPLATE.format(joint_a='<joint name="j1" axis="0 0 1"/>', tip="", extra="")
    (tmp_path / "bom.xml").write_text("\ufeff" + text, encoding="utf-8")
    (tmp_path / "doc.xml").write_text("<!DOCTYPE mujoco>\n" + text)
    for name in ("bom.xml", "doc.xml"):
        assert armrl.load_robot(tmp_path / name).source.format == "mjcf"


def test_the_effort_of_an_asymmetric_ctrlrange_is_its_smaller_side(tmp_path):
    extra = '<actuator><motor joint="j1" gear="10" ctrlrange="-1 5"/></actuator>'
    assert armrl.load_robot(_mjcf(tmp_path, extra=extra)).effort[0] == 10.0


def test_disabled_gravity_and_a_locked_joint_with_a_ref_agree_in_both_engines(tmp_path):
    extra = '<option><flag gravity="disable"/></option>'
    robot = armrl.load_robot(_mjcf(tmp_path, extra=extra))
    assert np.allclose(robot.gravity(np.zeros(2)), 0.0)
    joint = '<joint name="j1" axis="0 1 0" ref="0.4" range="-1 1"/>'
    robot = armrl.load_robot(_mjcf(tmp_path, joint_a=joint), lock=["j1"])  # checked at load
    assert robot.joint_names == ("j2",)


def test_playback_draws_the_visual_geoms_not_the_collision_ones(tmp_path):
    from armrl.viz.playback import visual_model

    tip = ('<geom name="look" type="box" size="0.1 0.02 0.02" contype="0" conaffinity="0"/>'
           '<geom name="hit" type="capsule" size="0.02 0.1"/>')  # fmt: skip
    names = [
        g.name for g in visual_model(armrl.load_robot(_mjcf(tmp_path, tip=tip))).geometryObjects
    ]
    assert names == ["look"]


@pytest.mark.parametrize(
    ("text", "mjcf"),
    [
        ("<mujoco/>", True),
        ('\ufeff<?xml version="1.0"?>\n<!-- a -- b -->\n<!DOCTYPE m [<!ENTITY x "1">]>\n'
         '<mujoco model="a">', True),
        ("<?xml?><!--c--><!--d--><mujoco>", True),
        ("<!-- <mujoco> -->\n<robot name='r'/>", False),  # a root named in a comment
        ("<mujocox/>", False),
        ("<!-- one --><!-- two -->" * 40 + "<robot name='r'/>", False),  # a long prolog
    ],
)  # fmt: skip
def test_mjcf_text_is_told_from_urdf_text_by_its_root_past_the_prolog(text, mjcf):
    from armrl.robot.source import is_mjcf

    assert is_mjcf(text) is mjcf
