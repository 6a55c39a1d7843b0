"""The Python API for a loop of one's own: the scenario's draws, as simulate makes them."""

import importlib

import numpy as np
import pytest
from conftest import PAPER_ARM, SCENARIOS

import armrl
from armrl.core.errors import ScenarioError
from armrl.plant.engines import make_plant

simulate_module = importlib.import_module("armrl.sim.simulate")  # the module, not armrl.simulate()


def _tables(robot):
    """A short track.toml on the paper arm: random start, blended start, random disturbance."""
    base = armrl.load_scenario(SCENARIOS / "track.toml", robot=str(PAPER_ARM)).table
    sim = {"dt": 0.001, "controller_rate": 500.0, "log_rate": 50.0}
    return {**base, "robot": robot, "lock": [], "duration": 0.6, "seed": 5, "simulation": sim}


@pytest.fixture(scope="module")
def scenario():
    return armrl.scenario_from_dict(_tables(armrl.load_robot(PAPER_ARM)))


@pytest.fixture(scope="module")
def run(scenario):
    """simulate's result, and the disturbance object it gave the plant."""
    seen = {}
    real = simulate_module.make_plant

    def spy(sc, disturbance):
        seen["disturbance"] = disturbance
        return real(sc, disturbance)

    simulate_module.make_plant = spy
    try:
        result = armrl.simulate(scenario, progress=False)
    finally:
        simulate_module.make_plant = real
    return result, seen["disturbance"]


def test_scenario_from_dict_takes_a_loaded_robot(scenario):
    robot = armrl.load_robot(PAPER_ARM)
    sc = armrl.scenario_from_dict(_tables(robot))
    assert sc.model is robot and sc.n == 2
    by_path = armrl.scenario_from_dict(_tables(str(PAPER_ARM)))
    np.testing.assert_array_equal(sc.R, by_path.R)
    np.testing.assert_array_equal(sc.controller.ks, by_path.controller.ks)
    assert sc.table["robot"] == str(PAPER_ARM.resolve())  # written as its file: it reloads


def test_a_loaded_robot_is_written_so_that_it_loads_again(tmp_path):
    panda = armrl.load_robot("panda", lock=["*finger*"])
    sc = armrl.scenario_from_dict({**_tables(panda), "duration": 0.1})
    path = tmp_path / "scenario.toml"
    armrl.scenario.write_scenario(sc, path)
    again = armrl.load_scenario(path)
    assert again.n == sc.n == 7 and again.model.joint_names == panda.joint_names
    with pytest.raises(ScenarioError, match="lock: a loaded Robot is used as it was loaded"):
        armrl.scenario_from_dict({**_tables(panda), "lock": ["*finger*"]})


def test_period_and_steps_are_simulates(scenario, run):
    result, _ = run
    assert scenario.period == 0.002 and scenario.steps == 300
    every = round(scenario.simulation.controller_rate / scenario.simulation.log_rate)
    expected = np.arange(result.t.size) * every * scenario.period
    np.testing.assert_array_equal(result.t, expected)  # t = k period, bit for bit


def test_initial_state_and_reference_are_simulates(scenario, run):
    result, _ = run
    q0, dq0 = armrl.initial_state(scenario)
    np.testing.assert_array_equal(result.q[0], q0)
    np.testing.assert_array_equal(result.dq[0], dq0)
    assert np.ptp(q0) > 0  # drawn, not a default
    reference = armrl.scenario_reference(scenario)
    armrl.control.reference.anchor_at_start(reference, 0.0, q0, dq0)  # as the controller anchors it
    assert isinstance(reference, armrl.control.reference.Blend)  # the blended start is reproduced
    q_ref = np.array([reference(t)[0] for t in result.t])
    np.testing.assert_array_equal(result.q_ref, q_ref)


def test_disturbance_is_simulates(scenario, run):
    _, applied = run
    mine = armrl.scenario_disturbance(scenario)
    times = np.linspace(0.0, scenario.steps * scenario.period, 997)
    ours = np.array([mine(t) for t in times])
    np.testing.assert_array_equal(ours, [applied(t) for t in times])
    assert np.ptp(ours) > 0


def test_an_own_loop_reproduces_simulate_bit_for_bit(scenario, run):
    """The README's loop: the same controller, start, disturbance and sampling as simulate."""
    result, _ = run
    controller = armrl.build_controller(scenario)
    plant = make_plant(scenario, armrl.scenario_disturbance(scenario))
    q, dq = armrl.initial_state(scenario)
    every = round(scenario.simulation.controller_rate / scenario.simulation.log_rate)
    logged = []
    for k in range(scenario.steps):
        t = k * scenario.period
        if k % every == 0:
            logged.append(q)
        tau = controller.step(t, q, dq)
        q, dq = plant.advance(t, q, dq, tau, scenario.period)
    np.testing.assert_array_equal(np.array(logged), result.q)


def test_a_run_of_ones_own_controller_is_saved_without_a_table_1(tmp_path):
    # a controller that does not learn has no weights: its folder has no table1.md nor weights
    scenario = armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=0.3)

    class Damper:
        def step(self, t, q, dq):
            return -50.0 * dq

    result = armrl.simulate(scenario, controller=Damper(), progress=False)
    armrl.save_run(scenario, result, tmp_path / "run")
    names = sorted(p.name for p in (tmp_path / "run").iterdir())
    assert names == ["figures", "playback.html", "result.npz", "scenario.toml", "summary.json"]
    figures = {p.stem for p in (tmp_path / "run" / "figures").iterdir()}
    assert {"tracking", "torque", "dashboard"} <= figures
    assert not figures & {"critic_weights", "actor_weights", "bellman_error"}


@pytest.mark.parametrize(
    "trajectory, needle",
    [
        (lambda t: (np.zeros(2), np.zeros(2)), "returned 2 values; return three"),
        (lambda t: (np.zeros(3),) * 3, "each must be (2,)"),
        (lambda t: (np.full(2, np.nan),) * 3, "a q_ref that is not finite"),
        (lambda t: 1.0, "did not give (q_ref, dq_ref, ddq_ref)"),
    ],
)
def test_a_broken_python_reference_is_refused_when_the_scenario_is_read(trajectory, needle):
    base = armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=0.2).table
    table = {**base, "reference": {"kind": "custom", "trajectory": trajectory}}
    with pytest.raises(armrl.ScenarioError, match=r"^<dict>: reference\.trajectory: ") as err:
        armrl.scenario_from_dict(table)
    assert needle in str(err.value) and "\n" not in str(err.value)
