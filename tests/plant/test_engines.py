"""MuJoCo as a second plant: the same trajectories as Pinocchio's where the models agree."""

import json

import numpy as np
import pytest
from conftest import SCENARIOS, run_cli

import armrl
from armrl.scenario.files import parse_file


def _both(path, **overrides):
    """The scenario with each engine, resolved from the same tables."""
    table = parse_file(path, overrides)
    mujoco = {**table, "simulation": {**table.get("simulation", {}), "engine": "mujoco"}}
    return armrl.scenario_from_dict(table), armrl.scenario_from_dict(mujoco)


def test_the_engines_agree_on_the_paper_arm_with_the_controller_in_the_loop():
    pin_sc, mj_sc = _both(SCENARIOS / "paper_case1.toml", duration=10.0)
    a, b = armrl.simulate(pin_sc, progress=False), armrl.simulate(mj_sc, progress=False)
    assert a.success and b.success
    assert (a.summary.engine, b.summary.engine) == ("pinocchio", "mujoco")
    assert b.t.size == a.t.size == 1000
    assert np.abs(a.q - b.q).max() <= 1e-6  # [rad] over 10 s, at every logged sample
    assert np.abs(a.tau - b.tau).max() <= 1e-4  # [N m]


def test_a_payload_fault_reaches_the_mujoco_plant():
    pin_sc, mj_sc = _both(SCENARIOS / "faults" / "payload.toml", duration=12.0)  # at 10 s
    assert pin_sc.faults.payload_mass > 0
    a, b = armrl.simulate(pin_sc, progress=False), armrl.simulate(mj_sc, progress=False)
    assert np.abs(a.q - b.q).max() <= 1e-6
    free = armrl.simulate(
        armrl.scenario_from_dict({**mj_sc.table, "faults": {}}), progress=False
    )  # without the payload the MuJoCo run is another one
    assert np.abs(free.q - b.q).max() > 1e-4


def test_the_summary_names_the_engine_and_its_version(tmp_path):
    import mujoco

    out = tmp_path / "run"
    proc = run_cli("run", SCENARIOS / "paper_case1.toml", "--engine", "mujoco", "--duration",
                   "0.5", "--out", out, "--no-figures")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["engine"] == "mujoco" and summary["versions"]["mujoco"] == mujoco.__version__
    assert 'engine = "mujoco"' in (out / "scenario.toml").read_text()
    assert (out / "playback.html").stat().st_size > 0  # playback as with the other engine


def test_compare_runs_on_either_engine(tmp_path):
    proc = run_cli("compare", SCENARIOS / "paper_case1.toml", "--engine", "mujoco",
                   "--duration", "0.5", "--out", tmp_path / "cmp")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    rows = json.loads((tmp_path / "cmp" / "compare.json").read_text())
    # in 0.5 s the learning has not converged: the two learning controllers are degraded for it
    assert [r["status"] for r in rows] == ["degraded", "degraded", "ok", "ok"]


def test_missing_mujoco_is_one_line_and_nothing_is_written(tmp_path):
    fake = tmp_path / "site" / "mujoco"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("raise ImportError('No module named mujoco')\n")
    out = tmp_path / "run"
    import os
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site")}
    proc = subprocess.run(
        [sys.executable, "-m", "armrl.commands.cli", "run", str(SCENARIOS / "paper_case1.toml"),
         "--engine", "mujoco", "--out", str(out)],
        capture_output=True, text=True, env=env, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "MuJoCo is not installed" in lines[0], proc.stderr
    assert "pip install" in lines[0] and "simulation.engine" in lines[0]
    assert not out.exists() and not list(tmp_path.glob(".run*"))


def test_joint_limits_need_mujoco_and_hold_there():
    table = parse_file(SCENARIOS / "paper_case1.toml", {"duration": 0.5})
    table["simulation"] = {**table["simulation"], "joint_limits": True}
    with pytest.raises(armrl.ScenarioError, match="simulation.joint_limits: needs engine"):
        armrl.scenario_from_dict(table)
    two_link = SCENARIOS.parent / "tests/robots/two_link_description/urdf/two_link.urdf.xacro"
    table = parse_file(SCENARIOS / "track.toml", {"duration": 2.0, "robot": str(two_link)})
    table["reference"] = {"kind": "step", "value": [0.0, 3.5]}  # past the elbow's 2.5 rad
    table["simulation"] = {**table["simulation"], "engine": "mujoco", "joint_limits": False}
    guarded = armrl.simulate(armrl.scenario_from_dict(table), progress=False)
    # the controller keeps its reference 5 % of the range inside the limit: 2.25 rad
    assert guarded.summary.joint_limits["reference_held_inside"] == ["elbow"]
    assert guarded.q_ref[:, 1].max() <= 2.25 + 1e-9 and guarded.q[:, 1].max() < 2.3
    # asks past the limit, which the check before the run refuses unless told to let it run
    table["controller"] = {**table["controller"], "joint_limits": False, "position_limits": "warn"}
    free = armrl.simulate(armrl.scenario_from_dict(table), progress=False)
    table["simulation"]["joint_limits"] = True
    limited = armrl.simulate(armrl.scenario_from_dict(table), progress=False)
    assert free.q[:, 1].max() > 3.0
    assert limited.q[:, 1].max() < 2.7 and abs(limited.q[-1, 1] - 2.5) < 0.1  # soft, at 2.5 rad


def test_an_engine_override_is_resolved_like_the_file_s():
    sc = armrl.load_scenario(SCENARIOS / "paper_case1.toml")
    moved = sc.with_overrides(engine="mujoco", seed=3)
    assert (moved.simulation.engine, moved.seed, sc.simulation.engine) == ("mujoco", 3, "pinocchio")
    assert moved.table["simulation"]["engine"] == "mujoco"
