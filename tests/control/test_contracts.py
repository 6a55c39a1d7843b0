"""The contracts between a run's sides: a user's controller and reference told what they lack.

``armrl.check_controller`` and ``armrl.check_reference`` refuse a broken object in one line;
the loop and the summary read a controller only through the parts the check states, and probe
no controller or plant with getattr/hasattr/isinstance.
"""

import ast
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import PAPER_ARM, SCENARIOS

import armrl
from armrl.core.errors import ArmrlError

ROOT = Path(__file__).resolve().parents[2]


class NoStep:
    pass


class StepNotCallable:
    step = 3.0


class StepTakesOne:
    def step(self, t):
        return np.zeros(2)


class WordPeriod:
    period = "fast"

    def step(self, t, q, dq):
        return -dq


class Damper:
    period = 0.001

    def step(self, t, q, dq):
        return -10.0 * dq


@pytest.mark.parametrize(
    ("obj", "said"),
    [
        (NoStep(), r"^controller: a NoStep has no method step\(t, q, dq\) -> tau; pass an object"),
        (StepNotCallable(), r"^controller: a StepNotCallable has no method step"),
        (StepTakesOne(), r"^controller: StepTakesOne\.step\(t\) cannot be called as step\(t, q, "),
        (WordPeriod(), r"^controller: its period is 'fast', not a positive number of seconds"),
    ],
)
def test_a_broken_controller_is_told_in_one_line_what_it_lacks(obj, said):
    with pytest.raises(ArmrlError, match=said) as caught:
        armrl.check_controller(obj)
    assert "\n" not in str(caught.value)


def test_a_controller_whose_period_is_not_the_scenarios_is_refused():
    with pytest.raises(ArmrlError, match=r"its period is 0.001 s but the scenario samples it "
                       r"every 0.002 s \(simulation.controller_rate\)"):  # fmt: skip
        armrl.check_controller(Damper(), 0.002)
    assert armrl.check_controller(Damper(), 0.001).period == 0.001


def test_a_users_attributes_of_armrls_names_are_the_users_own():
    class Mine(Damper):
        reference = np.zeros(3)
        watchdog = True
        rise = "yes"
        clipped_steps = True  # a bool is no count

    parts = armrl.check_controller(Mine())
    assert parts.name == "Mine" and parts.period == 0.001
    assert parts.reference is None and parts.watchdog is None and parts.rise is None
    assert parts.learning is None and parts.learner is None and parts.clipped_steps() == 0


def test_armrls_controller_states_its_parts():
    scenario = armrl.load_scenario(SCENARIOS / "track.toml", robot=str(PAPER_ARM), duration=0.2)
    controller = armrl.build_controller(scenario)
    parts = armrl.check_controller(controller, scenario.period)
    assert isinstance(parts, armrl.ControllerParts)
    assert parts.learning is controller and parts.learner is controller.learner
    assert parts.reference is controller.reference and parts.rise is controller.rise
    assert parts.watchdog is controller.watchdog and parts.step == controller.step
    assert parts.clipped_steps() == controller.clipped_steps == 0


def test_simulate_refuses_a_broken_controller_before_running():
    scenario = armrl.load_scenario(SCENARIOS / "track.toml", robot=str(PAPER_ARM), duration=0.2)
    with pytest.raises(ArmrlError, match=r"StepTakesOne\.step\(t\) cannot be called"):
        armrl.simulate(scenario, controller=StepTakesOne(), progress=False)


def _two_joint(t):
    return np.array([np.sin(t), 0.0]), np.array([np.cos(t), 0.0]), np.array([-np.sin(t), 0.0])


@pytest.mark.parametrize(
    ("obj", "n", "said"),
    [
        (np.zeros(2), None, r"^reference: a ndarray is not callable; give it __call__\(t\)"),
        (lambda t: (np.zeros(2), np.zeros(2)), None, r"returned 2 values; return three"),
        (lambda t: (np.zeros(2), np.zeros(3), np.zeros(2)), None, r"shapes \(2,\), \(3,\), \(2,\)"),
        (_two_joint, 3, r"returned arrays of shapes \(2,\), \(2,\), \(2,\); each must be \(3,\)"),
        (lambda t: (np.zeros(2), np.full(2, np.nan), np.zeros(2)), 2, r"a dq_ref that is not fin"),
        (lambda t: 1.0, None, r"did not give \(q_ref, dq_ref, ddq_ref\)"),
    ],
)
def test_a_broken_reference_is_told_in_one_line_what_it_lacks(obj, n, said):
    with pytest.raises(ArmrlError, match=said) as caught:
        armrl.check_reference(obj, n)
    assert "\n" not in str(caught.value)


def test_a_reference_of_armrl_or_a_function_passes():
    scenario = armrl.load_scenario(SCENARIOS / "track.toml", robot=str(PAPER_ARM), duration=0.2)
    armrl.check_reference(armrl.scenario_reference(scenario), scenario.n)
    armrl.check_reference(_two_joint, 2)


PROBES = {"getattr", "hasattr", "isinstance"}


def _probed(tree: ast.AST):
    """``(line, text)`` of every getattr/hasattr/isinstance of a controller or a plant."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            if node.func.id in PROBES and node.args:
                subject = ast.unparse(node.args[0])
                if node.func.id == "hasattr" or re.search(r"controller|plant|parts", subject):
                    yield node.lineno, ast.unparse(node)


def test_no_controller_or_plant_is_probed_in_the_loop_or_the_results():
    found = []
    for folder in ("sim", "results"):
        for path in sorted((ROOT / "armrl" / folder).glob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            found += [f"{path.name}:{line}: {text}" for line, text in _probed(tree)]
    assert not found, found


def test_the_loop_and_summary_get_a_typed_record_of_the_run():
    import dataclasses

    from armrl.sim.record import RunRecord

    assert dataclasses.is_dataclass(RunRecord) and RunRecord.__dataclass_params__.frozen
    source = (ROOT / "armrl" / "sim" / "summarize.py").read_text(encoding="utf-8")
    assert 'run["' not in source and "run.get(" not in source


def test_the_plants_share_a_base_and_not_each_others_code():
    from armrl.plant.base import PlantBase
    from armrl.plant.mujoco_plant import MujocoPlant
    from armrl.plant.pinocchio_plant import PinocchioPlant

    assert issubclass(PinocchioPlant, PlantBase) and issubclass(MujocoPlant, PlantBase)
    assert not issubclass(MujocoPlant, PinocchioPlant)
    for unused in ("step_rk4", "step_imex", "step_euler", "_fill_grid"):
        assert not hasattr(MujocoPlant, unused), unused


def test_the_baselines_are_controllers_of_armrl():
    from armrl.commands import compare
    from armrl.control import baselines

    assert armrl.PD is baselines.PD and armrl.ComputedTorque is baselines.ComputedTorque
    assert not [name for name, value in vars(compare).items()
                if isinstance(value, type) and value.__module__ == compare.__name__
                and hasattr(value, "step")]  # fmt: skip
    scenario = armrl.load_scenario(SCENARIOS / "track.toml", robot=str(PAPER_ARM), duration=0.2)
    pd = compare.make_controller(scenario, "pd")
    assert isinstance(pd, armrl.PD) and armrl.check_controller(pd).reference is pd.reference


@pytest.mark.parametrize("engine", ["pinocchio", "mujoco"])
def test_both_plants_and_the_parts_they_meet_follow_the_protocols(engine):
    from armrl.core import contracts
    from armrl.scenario.reader import Reader

    scenario = armrl.load_scenario(SCENARIOS / "track.toml", robot=str(PAPER_ARM), duration=0.2,
                                   engine=engine)  # fmt: skip
    disturbance = armrl.scenario_disturbance(scenario)
    assert isinstance(disturbance, armrl.Disturbance)
    assert isinstance(armrl.make_plant(scenario, disturbance), armrl.Plant)
    assert isinstance(Reader("here"), contracts.ScenarioReader)
    controller = armrl.build_controller(scenario)
    controller.step(0.0, *armrl.initial_state(scenario))
    assert isinstance(controller, armrl.Controller)
    assert isinstance(controller.last, contracts.StepRecord)
    assert isinstance(controller.learner, contracts.Learner)
    assert isinstance(controller.reference, armrl.Reference)
