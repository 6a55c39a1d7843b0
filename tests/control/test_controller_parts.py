"""The controller as a frozen configuration, the compiled step's named state, and the step.

The watchdog and the joint-limit brake act on it through its methods, never on its arrays.
"""

import dataclasses
import inspect

import numpy as np
import pytest
from conftest import SCENARIOS

import armrl
from armrl.control import joint_limits, step_kernel, watchdog
from armrl.control.controller_config import ControllerConfig
from armrl.control.step_state import StepState

# the kernel's names of RISE's and the learner's arrays, which the state names by their owner
KERNEL_NAMES = {"coeffs": "rise_coeffs", "state": "rise_state", "gains": "law"}


def test_the_step_state_names_the_kernels_arguments_in_their_order():
    kernel = inspect.signature(step_kernel.control_step.py_func).parameters
    after = [KERNEL_NAMES.get(name, name) for name in list(kernel)[5:]]  # after t, q, dq, M, C
    assert list(StepState._fields) == after


def test_the_controller_is_built_from_a_frozen_configuration_it_reads():
    scenario = armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=0.01)
    controller = armrl.build_controller(scenario)
    config = controller.config
    assert isinstance(config, ControllerConfig)
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.period = 0.5
    assert controller.robot is config.robot and controller.basis is config.basis
    assert controller.period == config.period == scenario.period
    np.testing.assert_array_equal(controller.R_inv, np.linalg.inv(scenario.R))
    assert isinstance(controller.step_state, StepState)
    assert controller.step_state.weights is controller.learner.weights  # shared, not copied


def test_a_setting_changes_the_state_not_the_configuration():
    scenario = armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=0.01)
    controller = armrl.build_controller(scenario)
    controller.learn = False
    controller.torque_limit = np.full(scenario.n, 5.0)
    assert controller.config.learn is True and controller.config.torque_limit is None
    assert controller.learn is False and controller.torque_limit.tolist() == [5.0] * scenario.n


@pytest.mark.parametrize("module", [watchdog, joint_limits], ids=lambda m: m.__name__)
def test_the_watchdog_and_the_brake_name_none_of_the_steps_rows(module):
    """They act through the controller's methods: the layout of its arrays is its own."""
    source = inspect.getsource(module)
    for name in ("step_kernel", "Joint.", "Scalar.", "PerState.", "_joint", "_scalars"):
        assert name not in source, f"{module.__name__} names {name}"


def test_the_brake_keeps_its_rows_and_only_reads_the_steps_count():
    scenario = armrl.load_scenario(SCENARIOS / "track.toml", robot="ur5", duration=0.01)
    controller = armrl.build_controller(scenario)
    brake = controller.limit_brake
    assert brake is not None
    assert not np.shares_memory(brake.rows, controller.step_state.joint)
    assert brake.slowed_steps == [0] * scenario.n
