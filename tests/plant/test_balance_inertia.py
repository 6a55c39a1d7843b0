"""A link whose inertia MuJoCo refuses: named in one line, and balanced on request."""

import pytest
from conftest import PAPER_ARM, SCENARIOS

import armrl
from armrl.core.errors import ArmrlError, ScenarioError
from armrl.plant.engines import make_plant

pytest.importorskip("mujoco")


@pytest.fixture(scope="module")
def lopsided(tmp_path_factory):
    """The paper arm with link2's moments (0.01, 0.01, 0.2): 0.01 + 0.01 < 0.2."""
    text = PAPER_ARM.read_text()
    old = 'ixx="0.01" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"'
    assert text.count(old) == 1
    path = tmp_path_factory.mktemp("urdf") / "lopsided.urdf"
    path.write_text(text.replace(old, old.replace('iyy="0.2"', 'iyy="0.01"')))
    return path


def _plant(robot, **simulation):
    sc = armrl.load_scenario(SCENARIOS / "track.toml", robot=str(robot), duration=0.2,
                             engine="mujoco")  # fmt: skip
    table = {**sc.table, "simulation": {**sc.table["simulation"], **simulation}}
    sc = armrl.scenario_from_dict(table)
    return make_plant(sc, armrl.scenario_disturbance(sc))


def test_the_link_is_named_and_the_key_offered(lopsided):
    armrl.load_robot(lopsided)  # Pinocchio takes it
    with pytest.raises(ArmrlError) as err:
        _plant(lopsided)
    text = str(err.value)
    assert "link 'link2' (principal moments (0.01, 0.01, 0.2) kg m²)" in text
    assert "balance_inertia = true" in text and "\n" not in text


def test_balancing_reports_the_change_in_the_mass_matrix(lopsided):
    report = _plant(lopsided, balance_inertia=True).balanced_inertia
    assert report["links"] == ["link2"]
    assert 0.01 < report["mass_matrix_max_relative_change"] < 0.5
    exact = _plant(PAPER_ARM, balance_inertia=True).balanced_inertia  # nothing to balance
    assert exact["links"] == [] and exact["mass_matrix_max_relative_change"] < 1e-12
    assert _plant(PAPER_ARM).balanced_inertia is None


def test_balance_inertia_needs_mujoco():
    table = armrl.load_scenario(SCENARIOS / "track.toml", robot="paper_arm").table
    table = {**table, "simulation": {"balance_inertia": True}}
    with pytest.raises(ScenarioError, match='balance_inertia: needs engine = "mujoco"'):
        armrl.scenario_from_dict(table)
