"""The compiled step's state by name: each array's rows are one IntEnum, read as constants."""

from enum import IntEnum

import numpy as np
import pytest
from conftest import SCENARIOS

import armrl
from armrl.control import step_kernel as sk
from armrl.control.safety_kernel import GUARD_ROWS
from armrl.control.step_kernel import Joint, Mat, PerState, Scalar

GROUPS = {Joint: "joint", Mat: "mats", Scalar: "scalars", PerState: "per_state"}


@pytest.mark.parametrize("group", GROUPS, ids=lambda g: g.__name__)
def test_each_array_has_its_rows_as_one_named_group(group):
    assert issubclass(group, IntEnum)
    values = [member.value for member in group]
    assert values == list(range(len(values))), group  # one row each, none skipped
    for member in group:  # no row is left as a bare module constant beside its group
        assert not hasattr(sk, member.name), f"step_kernel.{member.name} beside {group.__name__}"


def test_the_arrays_sizes_follow_their_groups():
    assert sk.SCALARS == len(Scalar)
    assert sk.JOINT_ROWS == Joint.GUARD + GUARD_ROWS
    assert len(Mat) == 2 and len(PerState) == 5


def test_a_step_writes_the_rows_it_names():
    scenario = armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=0.01)
    controller = armrl.build_controller(scenario)
    q, dq = armrl.initial_state(scenario)
    tau = controller.step(0.0, q, dq)
    joint, scalars = controller.step_state.joint, controller.step_state.scalars
    np.testing.assert_array_equal(joint[Joint.TAU], tau)
    np.testing.assert_array_equal(joint[Joint.E], joint[Joint.Q_REF] - q)
    assert scalars[Scalar.STEPS] == 1.0 and scalars[Scalar.T_LAST] == 0.0
    assert scalars[Scalar.PERIOD] == scenario.period
