"""The run: a resolved scenario built into objects, one loop, and the run's summary.

Owns :func:`~armrl.sim.simulate.simulate` (the only loop that steps a plant, for every command),
:mod:`~armrl.sim.build` (reference, disturbance, basis, controller from a scenario) and
:mod:`~armrl.sim.summarize` (the learning's figures and the checks against the plant in
:mod:`~armrl.sim.learning`; what the loop hands it, a :class:`~armrl.sim.record.RunRecord`).
It joins the controller and the plant; they never meet elsewhere. Each stage hands the next a
plain, documented object, and only this loop holds both the controller and the plant's true
model and disturbance.
May import: scenario, plant, control, results, viz, robot, core.
Must not import: commands.
"""
