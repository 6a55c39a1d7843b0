import dataclasses

import numpy as np
import pytest
from conftest import SCENARIOS, learning_only_unconverged

import armrl
from armrl.core.errors import ScenarioError


@pytest.mark.parametrize("case", [1, 2, 3])
def test_shipped_paper_scenarios_load(case):
    sc = armrl.load_scenario(SCENARIOS / f"paper_case{case}.toml")
    assert sc.n == 2 and sc.duration == 150.0 and sc.probe.until == 100.0
    np.testing.assert_array_equal(sc.learning.exact_weights, [2, -4, 3, 2.5, 1, 1, 1, 0.5])
    np.testing.assert_array_equal(sc.controller.lambda1, [[15.6, 10.6], [10.6, 10.4]])
    assert sc.learning.kc == 800 and sc.learning.ka1 == 0.01 and sc.learning.ka2 == 1
    assert sc.learning.initial_weights is None and sc.learning.initial_weight_range == (-1, 1)


def test_overrides():
    sc = armrl.load_scenario(SCENARIOS / "paper_case1.toml", seed=7, duration=3.0, mode="paper")
    assert (sc.seed, sc.duration, sc.mode) == (7, 3.0, "paper")
    with pytest.raises(ScenarioError, match="duration: must be > 0"):
        sc.with_overrides(duration=-1.0)


BASE = (SCENARIOS / "paper_case1.toml").read_text()


def _write(tmp_path, text):
    path = tmp_path / "s.toml"
    path.write_text(text.replace('"../robots/paper_arm.urdf"', '"paper_arm"'))
    return path


@pytest.mark.parametrize(
    "old, new, needle",
    [
        ("duration = 150.0", "duration = -5.0", "duration: must be > 0, got -5"),
        ("duration = 150.0", 'duration = "long"', "duration: must be a number"),
        ("kc = 800.0", "kcc = 800.0", "learning.kcc: unknown key"),
        ("kc = 800.0", "kc = -800.0", "learning.kc: must be > 0"),
        (
            "R = [[0.25, 0.0], [0.0, 0.25]]",
            "R = [[0.25, 0.0], [0.0, -0.25]]",
            "cost.R: must be positive definite",
        ),
        (
            "R = [[0.25, 0.0], [0.0, 0.25]]",
            "R = [[0.25, 0.0, 0.0]]",
            "cost.R: must have shape (2, 2)",
        ),
        (
            "lambda1 = [[15.6, 10.6], [10.6, 10.4]]",
            "lambda1 = [[1.0, 2.0], [2.0, 1.0]]",
            "controller.lambda1: must be positive definite",
        ),
        (
            "lambda1 = [[15.6, 10.6], [10.6, 10.4]]",
            "lambda1 = [[1.0, 2.0], [0.0, 1.0]]",
            "controller.lambda1: must be symmetric",
        ),
        (
            "gamma1 = [5.0, 5.0]",
            "gamma1 = [5.0, 0.0]",
            "controller.gamma1: every entry must be > 0",
        ),
        (
            "gamma0 = [100.0, 300.0, 300.0, 1.0, 1.0, 1.0, 1.0, 1.0]",
            "gamma0 = [100.0, 300.0, 300.0, 1.0, 1.0, 1.0, 1.0]",
            "learning.gamma0: must have shape (8, 8)",
        ),
        (
            "gamma0 = [100.0, 300.0, 300.0, 1.0, 1.0, 1.0, 1.0, 1.0]",
            "gamma0 = [100.0, 300.0, 300.0, 1.0, 1.0, 1.0, 1.0, -1.0]",
            "learning.gamma0: must be positive definite",
        ),
        ("controller_rate = 1000.0", "controller_rate = 300.0", "must be a whole multiple of dt"),
        ("seed = 0", "seed = -1", "seed: must be >= 0"),
        ('mode = "default"', 'mode = "fast"', "mode: must be one of default, paper"),
        ('basis = "paper"', 'basis = "neural"', "learning.basis: must be one of"),
        (
            'kind = "sinusoid"\namplitude = [3.0, 3.0]',
            'kind = "zigzag"\namplitude = [3.0, 3.0]',
            "reference.kind: must be one of",
        ),
        ("[probe]", "[probez]", "probez: unknown key"),
        ("phi1 = 0.01", "phi1 = 5.0", "learning.phi1: must be below the smallest eigenvalue"),
    ],
)
def test_bad_values_name_file_key_and_value(tmp_path, old, new, needle):
    assert old in BASE
    path = _write(tmp_path, BASE.replace(old, new, 1))
    with pytest.raises(ScenarioError) as info:
        armrl.load_scenario(path)
    message = str(info.value)
    assert needle in message and str(path) in message and "\n" not in message


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(ScenarioError, match="no such scenario file"):
        armrl.load_scenario(tmp_path / "nope.toml")
    path = tmp_path / "bad.toml"
    path.write_text("duration = = 3")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        armrl.load_scenario(path)
    path.write_text(BASE.replace('"../robots/paper_arm.urdf"', '"missing.urdf"'))
    with pytest.raises(ScenarioError, match="robot: .*no such URDF"):
        armrl.load_scenario(path)


def test_dimensions_follow_the_robot(tmp_path):
    path = _write(tmp_path, BASE.replace('robot = "../robots/paper_arm.urdf"', 'robot = "ur5"'))
    with pytest.raises(
        ScenarioError, match=r"reference.amplitude: must have shape \(6,\), got shape \(2,\)"
    ):
        armrl.load_scenario(path)
    data = {
        "robot": "ur5",
        "duration": 1.0,
        "reference": {"kind": "step", "value": 0.0},
        "cost": {"Q": 1.0, "R": 1.0},
        "controller": {"lambda1": 1.0, "lambda2": 1.0, "ks": 1.0, "gamma1": 1.0},
        "learning": {
            "basis": "paper",
            "kc": 1.0,
            "nu": 1.0,
            "ka1": 0.0,
            "ka2": 1.0,
            "gamma0": 1.0,
            "phi1": 0.1,
        },
    }
    with pytest.raises(ScenarioError, match="'paper' is the 2-DOF basis"):
        armrl.scenario_from_dict(data)


def test_scenario_from_dict_with_callables():
    data = {
        "robot": "paper_arm",
        "duration": 0.5,
        "reference": {
            "kind": "custom",
            "trajectory": lambda t: (np.ones(2) * t, np.ones(2), np.zeros(2)),
        },
        "disturbance": {"kind": "custom", "function": lambda t: np.zeros(2)},
        "cost": {"Q": np.eye(4).tolist(), "R": 1.0},
        "controller": {"lambda1": 5.0, "lambda2": 10.0, "ks": 20.0, "gamma1": 1.0},
        "learning": {
            "basis": "inertia",
            "kc": 10.0,
            "nu": 1.0,
            "ka1": 0.0,
            "ka2": 1.0,
            "gamma0": 10.0,
            "phi1": 0.1,
        },
    }
    sc = armrl.scenario_from_dict(data)
    assert sc.learning.gamma0.shape == (6, 6)
    result = armrl.simulate(sc, progress=False)
    assert learning_only_unconverged(result.summary), result.summary.status_reasons  # in 0.5 s
    # another seed is another run: other initial weights, another trajectory
    other = armrl.simulate(dataclasses.replace(sc, seed=3), progress=False)
    drawn = result.summary.to_dict()["initial_weights"]["critic_drawn"]
    assert other.summary.to_dict()["initial_weights"]["critic_drawn"] != drawn
    assert not np.array_equal(other.q, result.q)


@pytest.mark.parametrize(
    "path",
    sorted(SCENARIOS.rglob("*.toml")),
    ids=lambda p: str(p.relative_to(SCENARIOS)),
)
def test_every_shipped_scenario_loads(path):
    scenario = armrl.load_scenario(path)
    assert scenario.duration > 0 and scenario.n >= 2
