"""A run that cannot fit in memory is refused before anything is allocated; one that fits runs."""

import importlib

import numpy as np
import pytest
from conftest import SCENARIOS

import armrl
from armrl.core import memory
from armrl.core.errors import ArmrlError
from armrl.sim.sizes import check_memory

CASE1 = SCENARIOS / "paper_case1.toml"


def test_the_estimate_covers_what_a_run_allocates():
    scenario = armrl.load_scenario(CASE1, duration=0.5)
    result = armrl.simulate(scenario, progress=False)
    steps, n = 500, scenario.n
    logged = sum(a.nbytes for a in result.arrays.values())
    per_step = steps * (1 + 4 * n + 1) * 8  # t_fast, e, s, u, tau; the sample instants
    weights = scenario.learning.gamma0.shape[0]
    assert logged + per_step <= memory.run_bytes(steps, 10, n, weights)


def test_a_run_that_does_not_fit_is_refused_before_allocating(monkeypatch):
    scenario = armrl.load_scenario(CASE1, duration=2.0)
    monkeypatch.setattr(memory, "available_bytes", lambda: 1000)
    allocated = []
    module = importlib.import_module("armrl.sim.simulate")
    monkeypatch.setattr(module, "RunLog", lambda *a, **k: allocated.append(a))
    with pytest.raises(ArmrlError, match=r"the run \(2e\+03 controller steps of 2 joints\) needs "
                       r"about .* GiB .* lower duration, simulation.controller_rate or "
                       r"simulation.log_rate"):  # fmt: skip
        armrl.simulate(scenario, progress=False)
    assert not allocated


def test_a_random_disturbance_that_does_not_fit_is_refused():
    from armrl.plant.disturbance import RandomDisturbance

    with pytest.raises(ArmrlError, match="raise disturbance.hold"):
        RandomDisturbance(np.zeros(2), np.ones(2), hold=1e-12, duration=1e6, seed=0)


def test_a_run_whose_arrays_just_fit_is_refused_for_want_of_headroom(monkeypatch):
    scenario = armrl.load_scenario(CASE1, duration=2.0)
    steps, weights = 2001, scenario.learning.gamma0.shape[0]
    arrays = memory.run_bytes(steps, 10, scenario.n, weights, extra_per_step=1.0)  # step times
    monkeypatch.setattr(memory, "available_bytes", lambda: int(1.1 * arrays))
    with pytest.raises(ArmrlError, match="GiB of memory"):
        check_memory(scenario, time_steps=True)


def test_the_bottom_layer_counts_numbers_not_a_scenario(monkeypatch):
    """``core.memory.check_run`` takes the run's sizes; the scenario is read in ``sim``."""
    monkeypatch.setattr(memory, "available_bytes", lambda: memory.HEADROOM + 10**6)
    memory.check_run(100, 10, 2, 5)  # 100 steps of 2 joints: a few kB
    with pytest.raises(ArmrlError, match=r"2 runs at once \(1e\+06 controller steps of 7 joints"):
        memory.check_run(10**6, 10, 7, 30, runs=2)
