"""Run folders hold one run's results; the robot is recorded so that the run replays anywhere, and
the resolved scenario beside them re-runs it exactly."""

import json
import shutil

import pytest
from conftest import ROOT, SCENARIOS, run_cli

import armrl


def _run(out, *extra, cwd=None, scenario=SCENARIOS / "paper_case1.toml"):
    proc = run_cli("run", scenario, "--out", out, "--seed", "1", *extra, cwd=cwd)
    assert proc.returncode == 0, proc.stderr
    return json.loads((out / "summary.json").read_text())


def test_a_second_run_replaces_the_folder_whole(tmp_path):
    out = tmp_path / "run"
    _run(out, "--duration", "1")
    assert (out / "figures").is_dir() and (out / "playback.html").exists()
    summary = _run(out, "--duration", "0.5", "--no-figures", "--no-html")
    assert summary["duration_s"] == 0.5
    assert sorted(p.name for p in out.iterdir()) == [
        "result.npz",
        "scenario.toml",
        "summary.json",
        "table1.md",
    ]
    assert not list(tmp_path.glob(".run.*"))  # no staging or old folder left behind


def test_a_folder_armrl_did_not_write_is_refused_and_kept(tmp_path):
    out = tmp_path / "thesis"
    out.mkdir()
    (out / "chapter1.tex").write_text("precious")
    proc = run_cli("run", SCENARIOS / "paper_case1.toml", "--out", out, "--duration", "0.5")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "a folder armrl did not write" in lines[0], proc.stderr
    assert [p.name for p in out.iterdir()] == ["chapter1.tex"]
    assert (out / "chapter1.tex").read_text() == "precious"


def test_the_robot_is_recorded_so_the_run_replays_from_any_folder(tmp_path):
    # the scenario names its URDF relative to itself, as the shipped files do
    summary = _run(tmp_path / "a", "--duration", "0.2", "--no-html", "--no-figures", cwd=ROOT,
                   scenario="scenarios/paper_case1.toml")  # fmt: skip
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    again = _run(tmp_path / "b", "--duration", "0.2", "--no-html", "--no-figures", cwd=elsewhere,
                 scenario=SCENARIOS / "paper_case1.toml")  # fmt: skip
    assert summary["robot"] == str(ROOT / "robots" / "paper_arm.urdf")
    assert summary["scenario_hash"] == again["scenario_hash"]
    robot = armrl.load_robot(summary["robot"], lock=summary["lock"])  # what `armrl play` loads
    assert robot.nv == 2


def test_the_hash_follows_the_robot_s_contents_not_its_place(tmp_path):
    urdf = (ROOT / "robots" / "paper_arm.urdf").read_text()
    (tmp_path / "copy.urdf").write_text(urdf)
    (tmp_path / "heavier.urdf").write_text(
        urdf.replace('<mass value="1.25"/>', '<mass value="1.3"/>')
    )
    from armrl.sim.summarize import scenario_hash

    base = SCENARIOS / "paper_case1.toml"
    here = scenario_hash(armrl.load_scenario(base))
    assert scenario_hash(armrl.load_scenario(base, robot=tmp_path / "copy.urdf")) == here
    assert scenario_hash(armrl.load_scenario(base, robot=tmp_path / "heavier.urdf")) != here


@pytest.mark.parametrize(
    ("scenario", "extra"),
    [  # extends, a robot by name, designed gains, fractions of the effort; a relative URDF path
        ("scenarios/ablations/track_constant_gains.toml", ("--robot", "ur5", "--seed", "3")),
        ("scenarios/paper_case2.toml", ("--robot", "robots/paper_arm.urdf", "--mode", "paper")),
    ],
)
def test_the_resolved_scenario_re_runs_the_run_byte_for_byte(tmp_path, scenario, extra):
    first = tmp_path / "first"
    proc = run_cli("run", scenario, "--out", first, "--duration", "0.4", "--no-html",
                   "--no-figures", *extra, cwd=ROOT)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    moved = tmp_path / "moved"  # the folder alone, anywhere, from any working folder
    shutil.copytree(first, moved)
    proc = run_cli("run", moved / "scenario.toml", "--out", tmp_path / "again", "--no-html",
                   "--no-figures", cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    again = tmp_path / "again"
    assert (again / "result.npz").read_bytes() == (first / "result.npz").read_bytes()
    assert (again / "scenario.toml").read_text() == (first / "scenario.toml").read_text()
    a, b = (json.loads((d / "summary.json").read_text()) for d in (first, again))
    assert a["scenario_hash"] == b["scenario_hash"] and a["seed"] == b["seed"]
