"""What the plants answer for: MuJoCo's joints found by name, each step's excursion past limits."""

import importlib

import numpy as np
import pytest
from conftest import SCENARIOS, learning_only_unconverged

import armrl
from armrl.plant.disturbance import make_disturbance
from armrl.plant.engines import make_plant
from armrl.scenario.files import parse_file


def test_a_joint_mujoco_s_model_lacks_is_named_not_indexed_as_minus_one(monkeypatch):
    mujoco = pytest.importorskip("mujoco")
    mujoco_plant = importlib.import_module("armrl.plant.mujoco_plant")
    table = parse_file(SCENARIOS / "paper_case1.toml", {"duration": 0.1})
    table["simulation"] = {**table["simulation"], "engine": "mujoco"}
    sc = armrl.scenario_from_dict(table)
    disturbance = make_disturbance(sc.disturbance, sc.n, 0.1, 0)
    plant = make_plant(sc, disturbance)  # the model as it is: every joint found
    assert plant._joints == [0, 1]
    assert mujoco.mj_name2id(plant._m, mujoco.mjtObj.mjOBJ_JOINT, "joint3") == -1  # unchecked
    with pytest.raises(armrl.ArmrlError, match=r"has no joint 'joint3' \(it has 'joint1', 'j"):
        mujoco_plant.joint_ids(mujoco, plant._m, ("joint1", "joint3"), "paper_arm")

    original = mujoco_plant._mujoco_urdf  # MuJoCo's model renames joint2: the robot's is missing
    monkeypatch.setattr(mujoco_plant, "_mujoco_urdf",
                        lambda *a: original(*a).replace('"joint2"', '"other"'))  # fmt: skip
    with pytest.raises(armrl.ArmrlError) as info:
        make_plant(sc, disturbance)
    line = str(info.value)
    assert "engine mujoco" in line and "no joint 'joint2'" in line and "'other'" in line
    assert "\n" not in line


def test_an_excursion_past_a_limit_between_log_samples_is_reported(monkeypatch):
    sc = armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=0.1)
    assert round(sc.simulation.controller_rate / sc.simulation.log_rate) == 10
    simulate_module = importlib.import_module("armrl.sim.simulate")
    out_by = 0.05  # [rad] past joint 1's upper limit, for one controller step
    calls = []

    def plant_with_a_kick(scenario, disturbance):
        plant = make_plant(scenario, disturbance)
        advance, upper = plant.advance, plant.robot.upper

        def kicked(t, q, dq, tau, duration):
            k = len(calls)
            if k == 16:  # back on the true trajectory after one step
                q = calls[15]
            q_next, dq_next = advance(t, q, dq, tau, duration)
            calls.append(q_next.copy())
            if k == 15:  # the state at step 16, between the log's samples at 10 and 20
                q_next = q_next.copy()
                q_next[0] = upper[0] + out_by
            return q_next, dq_next

        plant.advance = kicked
        return plant

    monkeypatch.setattr(simulate_module, "make_plant", plant_with_a_kick)
    r = armrl.simulate(sc, progress=False)
    assert learning_only_unconverged(r.summary) and len(calls) == 100  # in 0.1 s
    upper = armrl.load_robot("paper_arm").upper
    assert np.all(r.q <= upper)  # no log sample saw it
    past = r.summary.joint_limits["max_past_limit"]
    assert past[0] == pytest.approx(out_by, rel=1e-9) and past[1] == 0.0
