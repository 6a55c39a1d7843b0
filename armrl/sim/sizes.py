"""A run's size from its scenario, checked before anything is allocated."""

from __future__ import annotations

from armrl.core.memory import check_run
from armrl.scenario import Scenario


def check_memory(
    scenario: Scenario, *, effective: bool = False, time_steps: bool = False, runs: int = 1
) -> None:
    """Refuse a scenario whose run's arrays (``runs`` at once) do not fit in memory.

    ``effective`` and ``time_steps`` are those of :func:`armrl.sim.simulate.simulate`.

    Raises:
        ArmrlError: naming the size and the keys to lower.
    """
    sim, spec, n = scenario.simulation, scenario.sensors, scenario.n
    substeps = round(1.0 / (sim.controller_rate * sim.dt))
    steps = int(scenario.duration // (substeps * sim.dt) + 1)  # at least simulate's count
    weights = int(scenario.learning.gamma0.shape[0]) if scenario.learning is not None else 0
    extra = (n if effective else 0) + bool(spec.jitter) + 1.125 * bool(spec.missed_samples)
    log_every = round(sim.controller_rate / sim.log_rate)
    check_run(steps, log_every, n, weights, extra_per_step=extra + time_steps, runs=runs)
