"""Every random draw of a run, and the stream it comes from.

A run's draws come from independent ``numpy.random`` generators seeded by ``(seed, stream)``, one
stream per purpose, so changing one purpose's draws never shifts another's, and
``scenario.with_overrides(seed=k)`` is a new run.

- ``INITIAL_STATE`` (1): random ``q(0)``, ``q̇(0)`` (:func:`armrl.sim.build.initial_state`);
- ``WEIGHTS`` (2): random initial critic and actor weights
  (:func:`armrl.sim.build.build_controller`);
- ``EXTRAPOLATION`` (3): the extrapolation states near the reference (same);
- ``CHECK`` (4): the states the learned branch is checked at
  (:func:`armrl.sim.learning.check_points`);
- ``SENSOR_NOISE`` (5): Gaussian sensor noise (:class:`armrl.plant.faults.Faults`);
- ``CLOCK`` (13): the sample-time jitter (:func:`armrl.plant.sensors.sample_times`);
- ``MISSED_SAMPLES`` (17): which samples the controller misses (:func:`armrl.plant.sensors.missed`);
- ``FAULT_INJECTION`` (19): which joint or weight an injected NaN hits (:mod:`armrl.plant.faults`);
- ``PROBE`` (7): the probe's phases (:class:`armrl.control.probe.Probe`);
- ``DISTURBANCE`` (11): random disturbance levels
  (:class:`armrl.plant.disturbance.RandomDisturbance`);
  the ``k``-th part of a sum draws with the seed ``seed + 7919 k``.

Draws that do not depend on the run's seed use fixed seeds where they happen: the configurations
at which a robot's mass matrix is checked and its effort scale measured (:mod:`armrl.robot.model`),
the plant's step-size check (:mod:`armrl.plant.base`), the gain design's sampled
configurations (:mod:`armrl.control.gains`), and those that decide the inertia basis's terms
(:meth:`armrl.control.basis.InertiaBasis.for_robot`).
"""

from __future__ import annotations

import enum

import numpy as np


class Stream(enum.IntEnum):
    """The random streams of a run (see the table above)."""

    INITIAL_STATE = 1
    WEIGHTS = 2
    EXTRAPOLATION = 3
    CHECK = 4
    SENSOR_NOISE = 5
    PROBE = 7
    DISTURBANCE = 11
    CLOCK = 13
    MISSED_SAMPLES = 17
    FAULT_INJECTION = 19


#: Seed offset between the parts of a sum of disturbances.
PART_OFFSET = 7919


def rng(seed: int, stream: Stream) -> np.random.Generator:
    """The generator of one stream of a run's seed."""
    return np.random.default_rng([seed, int(stream)])
