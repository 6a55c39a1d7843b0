"""The learning with any motion: V* = eᵀPe + ½ sᵀM(q)s does not depend on the reference.

For the ground-truth cost the exact weights W* are the same whatever the arm is asked to follow,
so the critic must reach them on a motion with no exosystem too: waypoints (at rest at each), a
recorded file and a Cartesian path through inverse kinematics, the learning reading q̈_ref along
the motion at the states it samples. Each run is a shipped scenario at a seed other than its own.
"""

import pytest
from conftest import SCENARIOS

import armrl


@pytest.mark.parametrize(
    "name, reference",
    [
        ("circle.toml", None),
        ("replay.toml", None),
        # repeating, so that 30 s show every part of the motion more than once
        ("waypoints.toml", {"kind": "waypoints", "points_fraction": [0.42, 0.58, 0.5],
                            "repeat": True}),
    ],
)  # fmt: skip
def test_the_weights_reach_the_exact_ones_on_a_motion_without_exosystem(name, reference):
    scenario = armrl.load_scenario(SCENARIOS / name, seed=3)
    if reference is not None:
        table = {**scenario.table, "reference": reference, "duration": 30.0}
        scenario = armrl.scenario_from_dict(table, scenario.source)
    assert getattr(armrl.scenario_reference(scenario), "exosystem", True) is None
    summary = armrl.simulate(scenario, progress=False).summary
    assert summary.learning.max_weight_error <= 1e-6, summary.learning.max_weight_error
    assert summary.status == "ok", summary.status_reasons
