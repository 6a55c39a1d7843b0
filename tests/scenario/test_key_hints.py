"""An unknown key's message names every key its table has: the readers' own key set."""

import re

import pytest
from conftest import SCENARIOS

import armrl
from armrl.core.errors import ScenarioError

TRACK = armrl.scenario.files.parse_file(SCENARIOS / "track.toml", {"robot": "paper_arm"})


def _known(section: str, table: dict) -> set[str]:
    tables = {**TRACK, "duration": 1.0, section: {**table, "frobnicate": 1}}
    with pytest.raises(ScenarioError, match=rf"{section}\.frobnicate: unknown key") as err:
        armrl.scenario_from_dict(tables)
    return set(re.search("known keys here are: (.*)$", str(err.value))[1].split(", "))


@pytest.mark.parametrize(
    "section, table, keys",
    [
        ("reference", {"amplitude": 0.1, "frequency": 1.0}, {"kind", "blend", "frame", "amplitude",
         "amplitude_fraction", "frequency", "phase", "offset", "offset_fraction"}),
        ("reference", {"kind": "step", "value": 0.1}, {"kind", "blend", "frame", "value"}),
        ("disturbance", {"kind": "sinusoid", "amplitude": 1.0}, {"kind", "amplitude",
         "amplitude_effort_fraction", "frequency", "phase", "offset", "offset_effort_fraction"}),
        ("disturbance", {"kind": "random", "low": 0.0, "high": 1.0, "hold": 0.5}, {"kind", "low",
         "high", "hold", "low_effort_fraction", "high_effort_fraction"}),
        ("disturbance", {}, {"kind"}),
        ("initial", {}, {"q", "dq", "q_range", "q_range_fraction", "dq_range"}),
        ("uncertainty", {}, {"mass_scale", "inertia_scale", "viscous_friction",
         "coulomb_friction", "viscous_friction_effort_fraction",
         "coulomb_friction_effort_fraction", "coulomb_friction_scale", "viscous_friction_scale",
         "unstated_coulomb_friction", "unstated_viscous_friction",
         "unstated_coulomb_friction_effort_fraction",
         "unstated_viscous_friction_effort_fraction", "static_friction_ratio",
         "stribeck_velocity"}),
        ("cost", {"Q": 1.0, "R": 0.1}, {"Q", "R", "R_bandwidth", "P", "P_per_inertia"}),
    ],
)  # fmt: skip
def test_the_hint_names_every_key_of_the_table(section, table, keys):
    assert _known(section, table) == keys


def test_the_learning_hint_names_the_basis():
    known = _known("learning", TRACK["learning"])
    assert {"basis", "kc", "warm_start_gain", "warm_start_bandwidth", "reset_keep"} <= known
