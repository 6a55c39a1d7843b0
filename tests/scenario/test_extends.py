"""``extends``: what the extending file states replaces the base's forms of the same value."""

import numpy as np
import pytest
from conftest import SCENARIOS

import armrl
from armrl.control.reference import REFERENCES
from armrl.core.errors import ScenarioError
from armrl.plant.disturbance import DISTURBANCES
from armrl.scenario.alternatives import ALTERNATIVES
from armrl.scenario.files import parse_file

TRACK = SCENARIOS / "track.toml"


def _child(tmp_path, body, base=TRACK, name="child.toml"):
    path = tmp_path / name
    path.write_text(f'extends = "{base}"\nrobot = "paper_arm"\nduration = 1.0\n{body}')
    return path


def test_amplitude_and_R_replace_the_bases_fractions(tmp_path):
    path = _child(tmp_path, "[reference]\namplitude = [0.3, 0.2]\n[cost]\nR = 0.01\n")
    sc = armrl.load_scenario(path)
    np.testing.assert_array_equal(sc.reference.params["amplitude"], [0.3, 0.2])
    np.testing.assert_array_equal(sc.R, 0.01 * np.eye(2))
    table = parse_file(path)
    assert "amplitude_fraction" not in table["reference"] and "R_bandwidth" not in table["cost"]
    assert table["reference"]["offset_fraction"] == 0.5  # what the child does not state stays


def test_every_other_form_replaces_the_bases(tmp_path):
    body = """
[initial]
q_range = [-0.2, 0.2]
[disturbance]
kind = "sinusoid"
amplitude = 1.0
[uncertainty]
viscous_friction = 0.1
coulomb_friction = 0.2
[cost]
Q = 1.0
R = 0.1
[controller]
lambda1 = 5.0
lambda2 = 1.0
ks = 20.0
gamma1_per_inertia = 2.0
[learning]
warm_start_gain = 3.0
basis = "quadratic"
gamma0 = 1.0
"""
    sc = armrl.load_scenario(_child(tmp_path, body))
    assert sc.initial.q_range == (-0.2, 0.2) and sc.disturbance.kind == "sinusoid"
    np.testing.assert_array_equal(sc.uncertainty.viscous_friction, [0.1, 0.1])
    np.testing.assert_array_equal(sc.Q, np.eye(4))
    assert sc.controller.design is None and np.all(sc.controller.ks == 20.0)
    assert sc.learning.warm_start_gain == 3.0 and sc.learning.basis.kind == "quadratic"


def test_designed_gains_replace_the_bases_and_a_kind_its_keys(tmp_path):
    hand = _child(tmp_path, "[controller]\nlambda1 = 5.0\nlambda2 = 1.0\nks = 20.0\ngamma1 = 3.0\n"
                  '[reference]\nkind = "step"\nvalue = [0.1, 0.2]\n', name="hand.toml")  # fmt: skip
    sc = armrl.load_scenario(hand)
    # another kind replaces the base's table whole: its blend too
    assert sc.reference.kind == "step" and sc.reference.blend == 0.0
    step = _child(tmp_path, "[reference]\nvalue = [0.3, 0.2]\n", hand, "step.toml")
    np.testing.assert_array_equal(armrl.load_scenario(step).reference.params["value"], [0.3, 0.2])
    auto = _child(tmp_path, '[controller]\ngains = "auto"\n[initial]\nq = "reference"\n', hand)
    sc = armrl.load_scenario(auto)
    assert sc.controller.design is not None and sc.initial.on_reference


def test_a_conflict_inside_one_file_names_that_file(tmp_path):
    base = tmp_path / "base.toml"
    base.write_text(f'extends = "{TRACK}"\n[reference]\namplitude = 0.1\n'
                    "amplitude_fraction = 0.2\n")  # fmt: skip
    with pytest.raises(ScenarioError) as err:
        armrl.load_scenario(_child(tmp_path, "[cost]\nR = 0.1\n", base))
    assert str(err.value).startswith(f"{base}: reference.amplitude_fraction: give amplitude or")
    both = _child(tmp_path, "[cost]\nR = 0.1\nR_bandwidth = 3.0\n", name="both.toml")
    with pytest.raises(ScenarioError, match=f"^{both}: cost.R: give exactly one of R and"):
        armrl.load_scenario(both)


@pytest.mark.parametrize(
    "section, group", [(s, g) for s, groups in ALTERNATIVES.items() for g in groups]
)
def test_each_declared_pair_is_refused_by_its_reader(section, group):
    """The forms merged as alternatives are the ones the section readers refuse together."""
    base = armrl.load_scenario(TRACK, robot="paper_arm", duration=1.0).table
    values = {"q_range": [-0.1, 0.1], "q_range_fraction": [0.4, 0.6], "gains": "auto",
              "gain_margin": 4.0, "gain_schedule": True, "Q": 1.0, "P": 1.0,
              "P_per_inertia": 1.0}  # fmt: skip
    table = {k: dict(v) if isinstance(v, dict) else v for k, v in base.items()}
    registry = {"reference": REFERENCES, "disturbance": DISTURBANCES}.get(section)
    if registry is not None:  # the kind whose own keys the group is
        kind = next(k for k in registry.names() if registry.params(k) is not None
                    and all(f[0] in registry.params(k).model_fields for f in group))  # fmt: skip
        table[section] = {"kind": kind}
        if kind == "random":
            table[section].update({"low": -1.0, "high": 1.0, "hold": 0.5})
        if kind == "sinusoid" and section == "disturbance":
            table[section].update({"amplitude": 1.0})
        if kind == "sinusoid" and section == "reference":
            table[section].update({"frequency": 1.0})
    if section == "controller":
        table["controller"] = {"lambda1": 5.0, "lambda2": 1.0, "ks": 20.0, "gamma1": 2.0}
    if section == "cost":
        table["cost"] = {"R": 0.1}
    for form in group[:2]:
        table[section][form[0]] = values.get(form[0], 1.0)
    with pytest.raises(ScenarioError, match="not both|exactly one of|designed by|applies to"):
        armrl.scenario_from_dict(table)


def test_a_paths_other_shape_replaces_the_bases_path_whole(tmp_path):
    # circle.toml's circle (center, radius, period, normal) extended by a line: only the line's
    # keys, the kind kept; the same shape merges key by key
    line = tmp_path / "line.toml"
    line.write_text(f'extends = "{SCENARIOS / "circle.toml"}"\nduration = 1.0\n[reference]\n'
                    'shape = "line"\npoints = [[0.49, 0.11, 0.43], [0.39, 0.11, 0.43]]\n'
                    "speed = 0.05\n")  # fmt: skip
    table = parse_file(line)
    assert table["reference"] == {"kind": "cartesian", "shape": "line", "speed": 0.05,
                                  "points": [[0.49, 0.11, 0.43], [0.39, 0.11, 0.43]]}  # fmt: skip
    assert armrl.load_scenario(line).reference.kind == "cartesian"
    wider = tmp_path / "wider.toml"
    wider.write_text(f'extends = "{SCENARIOS / "circle.toml"}"\n[reference]\nradius = 0.05\n')
    assert parse_file(wider)["reference"]["center"] == [0.3872, 0.1092, 0.4318]
