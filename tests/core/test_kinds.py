"""A new kind of disturbance is one class and its registration, outside the package."""

import numpy as np
import pytest
from conftest import SCENARIOS, run_cli

import armrl
from armrl.core.errors import ScenarioError
from armrl.plant.disturbance import DISTURBANCES, make_disturbance
from armrl.scenario.files import parse_file


class Ramp:
    """``d = slope ⊙ min(t, until)``: a load that builds up, then holds."""

    kind = "ramp"

    def __init__(self, slope, until):
        self.slope, self.until = slope, until

    @classmethod
    def read(cls, rd, where, table, robot):
        got = rd.keys(where, table, {
            "slope": lambda k, v: rd.vector(k, v, robot.nv),
            "until": lambda k, v: rd.number(k, v, positive=True),
        })  # fmt: skip
        if "slope" not in got or "until" not in got:
            rd.fail(where, "a ramp needs slope and until")
        return got

    def __call__(self, t):
        return self.slope * min(t, self.until)

    def joint_bounds(self):
        return np.abs(self.slope) * self.until, np.abs(self.slope)

    def bounds(self):
        z1, z2 = self.joint_bounds()
        return float(z1.max()), float(z2.max())


@pytest.fixture
def ramp(monkeypatch):
    monkeypatch.setattr(DISTURBANCES, "_classes", dict(DISTURBANCES._classes))  # undone after
    DISTURBANCES.register(Ramp)


def _with_ramp(disturbance):
    table = parse_file(SCENARIOS / "track.toml", {"duration": 1.0, "robot": "paper_arm"})
    table["disturbance"] = disturbance
    return armrl.scenario_from_dict(table)


def test_a_registered_kind_is_read_built_and_run(ramp):
    sc = _with_ramp({"kind": "ramp", "slope": [1.0, -2.0], "until": 0.5})
    d = make_disturbance(sc.disturbance, sc.n, sc.duration, sc.seed)
    assert isinstance(d, Ramp)
    np.testing.assert_allclose(d(0.25), [0.25, -0.5])
    # the designed gains meet the gain condition for the ramp's own bounds
    assert sc.controller.design is not None
    result = armrl.simulate(sc, progress=False)
    condition = result.summary.rise_gain_condition
    assert (condition.zeta1, condition.zeta2) == (1.0, 2.0)
    assert result.success and condition.holds
    # it acts on the plant: the true f + d of the log has the ramp in it
    baseline = armrl.simulate(_with_ramp({"kind": "none"}), progress=False)
    assert not np.allclose(result.f_plus_d, baseline.f_plus_d)


def test_a_registered_kind_can_be_part_of_a_sum_and_checks_its_keys(ramp):
    sc = _with_ramp({"kind": "sum", "parts": [
        {"kind": "ramp", "slope": [1.0, 1.0], "until": 0.5},
        {"kind": "sinusoid", "amplitude": [0.5, 0.5]},
    ]})  # fmt: skip
    d = make_disturbance(sc.disturbance, sc.n, sc.duration, sc.seed)
    np.testing.assert_allclose(d.joint_bounds()[0], [1.0, 1.0])
    with pytest.raises(ScenarioError, match=r"disturbance.slope: must have shape \(2,\)"):
        _with_ramp({"kind": "ramp", "slope": [1.0, 2.0, 3.0], "until": 1.0})
    with pytest.raises(ScenarioError, match="disturbance.steepness: unknown key"):
        _with_ramp({"kind": "ramp", "slope": [1.0, 1.0], "until": 1.0, "steepness": 2})


def test_an_unregistered_kind_is_refused_with_the_known_ones(tmp_path):
    path = tmp_path / "ramp.toml"
    path.write_text(
        f'extends = "{SCENARIOS / "track.toml"}"\nrobot = "paper_arm"\n'
        '[disturbance]\nkind = "ramp"\nslope = [1.0, 1.0]\nuntil = 0.5\n'
    )
    proc = run_cli("run", path, "--out", tmp_path / "out")
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1
    assert "disturbance.kind: must be one of sinusoid, random, custom, none, sum;" in proc.stderr
