"""Robots as users have them: xacro files in description packages, package:// files, URDF text."""

import json
import re
import shutil

import numpy as np
import pytest
from conftest import PAPER_ARM, ROOT, SCENARIOS, run_cli

import armrl
from armrl.core.errors import RobotError
from armrl.viz.playback import PlaybackUnavailable, visual_model

PACKAGE = ROOT / "tests" / "robots" / "two_link_description"
XACRO = PACKAGE / "urdf" / "two_link.urdf.xacro"


def test_a_xacro_robot_from_a_description_package_runs_track_toml(tmp_path):
    out = tmp_path / "run"
    proc = run_cli("run", SCENARIOS / "track.toml", "--robot", f"{XACRO} length:=0.5",
                   "--out", out, "--no-figures")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "ok" and s["branch"] == "stabilizing"
    assert s["duration_s"] == 30.0 and s["tracking"]["settle_time_s"] <= 1.0
    assert max(s["tracking"]["max_abs_error_late_rad"]) <= 0.005  # [rad], every joint
    assert max(s["peak_torque_over_effort"]) <= 1.0 and s["clipped_steps"] == 0
    assert s["max_weight_error"] <= 1e-6
    assert (out / "playback.html").stat().st_size > 100_000  # its package:// mesh was found


def test_xacro_arguments_reach_the_robot():
    short = armrl.load_robot(f"{XACRO} length:=0.3 prefix:=left_")
    long = armrl.load_robot(f"{XACRO} length:=0.6")
    assert short.joint_names == ("left_shoulder", "left_elbow")
    assert long.joint_names == ("shoulder", "elbow")
    q = np.array([0.2, 0.4])
    assert long.mass_matrix(q)[0, 0] > 2 * short.mass_matrix(q)[0, 0]
    with pytest.raises(RobotError, match="'length=0.3' is not a xacro argument name:=value"):
        armrl.load_robot(f"{XACRO} length=0.3")


def test_package_files_resolve_from_the_robot_s_own_folders():
    geometry = visual_model(armrl.load_robot(XACRO))
    meshes = {g.meshPath for g in geometry.geometryObjects}
    assert meshes == {str(PACKAGE / "meshes" / "rod.stl")}


def _urdf_elsewhere(tmp_path):
    """The compiled URDF, in a folder outside the package that its package:// URIs name."""
    text = armrl.load_robot(XACRO).source.text
    path = tmp_path / "elsewhere" / "two_link.urdf"
    path.parent.mkdir()
    path.write_text(text)
    return path, text


def test_package_files_resolve_from_ros_package_path_and_package_dirs(tmp_path, monkeypatch):
    path, text = _urdf_elsewhere(tmp_path)
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    with pytest.raises(PlaybackUnavailable, match="rod.stl"):
        visual_model(armrl.load_robot(path))
    workspace = tmp_path / "ws" / "src"
    shutil.copytree(PACKAGE, workspace / "two_link_description")
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(workspace))
    found = {g.meshPath for g in visual_model(armrl.load_robot(path)).geometryObjects}
    assert found == {str(workspace / "two_link_description" / "meshes" / "rod.stl")}
    monkeypatch.delenv("ROS_PACKAGE_PATH")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "ws"))  # <prefix>/share/<package>
    shutil.copytree(PACKAGE, tmp_path / "ws" / "share" / "two_link_description")
    assert visual_model(armrl.load_robot(path)).ngeoms == 2
    monkeypatch.delenv("AMENT_PREFIX_PATH")
    robot = armrl.load_robot(text, package_dirs=[PACKAGE.parent])  # URDF text, in Python
    assert robot.source.urdf is None and visual_model(robot).ngeoms == 2


def test_play_looks_for_the_meshes_in_the_run_s_package_dirs(tmp_path, monkeypatch):
    path, _ = _urdf_elsewhere(tmp_path)  # its package is found by package_dirs alone
    for name in ("ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH"):
        monkeypatch.delenv(name, raising=False)
    scenario = tmp_path / "s.toml"
    scenario.write_text(f'extends = "{SCENARIOS / "track.toml"}"\nrobot = "{path}"\n'
                        f'package_dirs = ["{PACKAGE.parent}"]\n')  # fmt: skip
    out = tmp_path / "run"
    proc = run_cli("run", scenario, "--duration", "0.2", "--no-figures", "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert (out / "playback.html").stat().st_size > 100_000  # the run found its mesh
    assert json.loads((out / "summary.json").read_text())["package_dirs"] == [str(PACKAGE.parent)]
    proc = run_cli("play", out, "--speed", "100", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "plays the run once" in proc.stdout


def test_urdf_text_is_the_same_robot_as_its_file():
    from_text = armrl.load_robot(PAPER_ARM.read_text())
    from_file = armrl.load_robot(PAPER_ARM)
    q = np.array([0.3, -0.7])
    np.testing.assert_array_equal(from_text.mass_matrix(q), from_file.mass_matrix(q))
    assert from_text.source.label == "<URDF text>"


def test_a_mimic_joint_is_refused_unless_it_is_locked():
    with pytest.raises(RobotError) as info:
        armrl.load_robot("panda")
    message = str(info.value)
    assert "joint 'panda_finger_joint2' mimics joint 'panda_finger_joint1'" in message
    assert "lock" in message and "\n" not in message
    assert armrl.load_robot("panda", lock=["*finger_joint2"]).nv == 8  # the finger still moves


def test_following_the_mimic_refusal_s_advice_gives_the_arm(tmp_path):
    with pytest.raises(RobotError) as info:
        armrl.load_robot("panda")
    advice = str(info.value).split("scenario key lock = ", 1)[1].split(", or load_robot", 1)[0]
    lock = json.loads(advice)
    assert lock == ["panda_finger_joint1", "panda_finger_joint2"]
    robot = armrl.load_robot("panda", lock=lock)
    assert robot.joint_names == tuple(f"panda_joint{k}" for k in range(1, 8))
    assert {j.kind for j in robot.joints} == {"revolute"}
    scenario = tmp_path / "s.toml"  # as a scenario key, in TOML, the same
    scenario.write_text(f'extends = "{SCENARIOS / "track.toml"}"\nrobot = "panda"\n'
                        f"lock = {advice}\n")  # fmt: skip
    assert armrl.load_scenario(scenario).model.joint_names == robot.joint_names


def test_the_mimic_advice_names_the_whole_coupling(tmp_path):
    # three fingers: grip_b mimics grip, grip_c mimics grip_b
    urdf = PAPER_ARM.read_text()
    tip = re.findall(r'<child link="([^"]+)"', urdf)[-1]
    inertia = 'ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"'
    hand = ""
    for k, (name, mimics) in enumerate([("grip", None), ("grip_b", "grip"), ("grip_c", "grip_b")]):
        hand += (
            f'<link name="f{k}"><inertial><mass value="0.1"/><inertia {inertia}/></inertial></link>'
            f'<joint name="{name}" type="prismatic"><parent link="{tip}"/><child link="f{k}"/>'
            '<axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/>'
            + (f'<mimic joint="{mimics}"/>' if mimics else "")
            + "</joint>\n"
        )
    path = tmp_path / "hand.urdf"
    path.write_text(urdf.replace("</robot>", hand + "</robot>"))
    for lock in ([], ["grip_b"], ["grip", "grip_b"]):
        with pytest.raises(RobotError, match=re.escape('lock = ["grip", "grip_b", "grip_c"]')):
            armrl.load_robot(path, lock=lock)
    assert armrl.load_robot(path, lock=["grip", "grip_b", "grip_c"]).nv == 2


@pytest.mark.parametrize(
    ("robot", "problem"),
    [
        (f"{XACRO} length:=", "xacro cannot compile it"),  # an empty number
        ("missing/arm.urdf.xacro", "no such URDF file"),
    ],
)
def test_a_xacro_that_cannot_be_compiled_is_one_line(tmp_path, robot, problem):
    out = tmp_path / "run"
    proc = run_cli("run", SCENARIOS / "track.toml", "--robot", robot, "--out", out)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and problem in lines[0], proc.stderr
    assert not out.exists()


def test_the_xacro_allowlist_keeps_what_description_packages_write():
    from armrl.robot.xacro_sandbox import ExpressionRefused, check

    props = {"m", "l", "prefix", "xs"}.__contains__
    for text in ("m * l * l / 12", "math.pi / 2 + sin(0.1)", "prefix + 'link'", "xs[1 + 1]",
                 "-l if m > 1 else radians(90)", "int(max(m, 2)) % 3"):  # fmt: skip
        check(text, "${...}", props)
    check("arg('x') * 2", "$(eval ...)", extension=True)
    for text in ("math.os", "xs.real", "python['type'](1)", "xs['__class__']", "sorted(xs)"):
        with pytest.raises(ExpressionRefused):
            check(text, "${...}", props)
