"""Messages that name the cause, for every joint they apply to (the lift arm's variants)."""

import tomllib

import pytest
from conftest import SCENARIOS
from test_units import lift_variant

import armrl
from armrl.core.errors import RobotError, ScenarioError


def _track(path, **keys):
    return armrl.load_scenario(SCENARIOS / "track.toml", robot=str(path), duration=1.0, **keys)


def test_an_effort_below_the_gravity_load_says_so_in_newtons(tmp_path):
    path = lift_variant(tmp_path, {'effort="60"': 'effort="20"'})  # it carries 2.3 kg
    with pytest.raises(ScenarioError) as exc:
        _track(path)
    text = str(exc.value)
    # 2.3 kg x 9.81 m/s² = 22.6 N, x 1.2: track.toml's model has masses 20 % high
    assert "joint 'lift' carries a gravity load of 27.1 N" in text
    assert "above its effort limit 20 N" in text and "N m" not in text
    assert "amplitude" not in text  # a smaller reference cannot help
    assert len(text.splitlines()) == 1


def test_every_joint_short_of_effort_is_named(tmp_path):
    path = lift_variant(tmp_path, {'effort="20"': 'effort="0.001"', 'effort="10"': 'effort="0.01"'})
    with pytest.raises(ScenarioError) as exc:
        _track(path)
    text = str(exc.value)
    assert "joint 'yaw' needs about" in text and "effort limit is 0.001 N m" in text
    assert "joint 'elbow' carries a gravity load" in text  # 0.8 kg at 0.15 m: 1.18 N m
    assert "'lift'" not in text


def test_a_limit_without_effort_names_the_joint(tmp_path):
    path = lift_variant(tmp_path, {'upper="0.4" effort="60" ': 'upper="0.4" '})
    with pytest.raises(RobotError, match="joint 'lift': its limit has no effort;"):
        armrl.load_robot(path)
    path = lift_variant(tmp_path, {'effort="60" velocity="0.5"': ""})
    with pytest.raises(RobotError, match="joint 'lift': its limit has no effort and velocity;"):
        armrl.load_robot(path)


def test_a_revolute_joint_without_limit_names_the_joint(tmp_path):
    old = '<limit lower="-2.6" upper="2.6" effort="20" velocity="2.0"/>'
    path = lift_variant(tmp_path, {old: ""})
    with pytest.raises(RobotError, match="joint 'yaw' \\(revolute\\) has no <limit>"):
        armrl.load_robot(path)


def test_limits_in_degrees_are_refused_naming_every_joint(tmp_path):
    path = lift_variant(
        tmp_path,
        {
            'lower="-2.0" upper="2.0"': 'lower="-160" upper="160"',
            'lower="-2.6" upper="2.6"': 'lower="-90" upper="90"',
        },
    )
    with pytest.raises(RobotError) as exc:
        armrl.load_robot(path)
    text = str(exc.value)
    assert "joint 'elbow' has limits [-160, 160]" in text and "joint 'yaw'" in text
    assert "degrees" in text and "radians" in text and "'lift'" not in text
    assert "-2.793" in text  # what they are in radians
    assert len(text.splitlines()) == 1


def test_an_unbounded_marker_is_not_taken_for_degrees(tmp_path):
    path = lift_variant(tmp_path, {'lower="-2.6" upper="2.6"': 'lower="-1e16" upper="1e16"'})
    assert armrl.load_robot(path).upper[0] == 1e16


def test_a_coarse_encoder_is_refused_naming_the_joint(tmp_path):
    data = tomllib.loads((SCENARIOS / "track.toml").read_text())
    data.update(robot=str(lift_variant(tmp_path, {})), duration=1.0)
    data["sensors"] = {"linear_resolution": 1.0, "encoder_counts": 131072}  # [m] a count
    with pytest.raises(ScenarioError) as exc:
        armrl.scenario_from_dict(data)
    text = str(exc.value)
    assert "sensors.linear_resolution" in text and "joint 'lift'" in text
    assert "0.4 m in 0.4 counts of 1 m" in text and "'yaw'" not in text
    data["sensors"] = {"encoder_counts": 16}  # a count of 0.39 rad on the revolute joints
    with pytest.raises(ScenarioError) as exc:
        armrl.scenario_from_dict(data)
    assert "joint 'yaw'" in str(exc.value) and "joint 'elbow'" in str(exc.value)


def test_an_effort_that_holds_gravity_only_without_margin_says_so(tmp_path):
    path = lift_variant(tmp_path, {'effort="60"': 'effort="30"'})  # 27.1 N by the model
    with pytest.raises(ScenarioError) as exc:
        _track(path)
    text = str(exc.value)
    assert "joint 'lift' carries a gravity load of 27.1 N, which with 20% model error needs" in text
    assert "above its effort limit 30 N" in text and "a smaller reference cannot help" in text
