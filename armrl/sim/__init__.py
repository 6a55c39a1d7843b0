"""The run: a resolved scenario built into objects, one loop, and the run's summary.

Owns :func:`~armrl.sim.simulate.simulate` (the only loop that steps a plant, for every command),
:mod:`~armrl.sim.build` (reference, disturbance, basis, controller from a scenario) and
:mod:`~armrl.sim.summarize` with the checks against the plant. It joins the controller and the
plant; they never meet elsewhere. Each stage hands the next a plain, documented object, and only
this loop holds both the controller and the plant's true model and disturbance.
May import: scenario, plant, control, results, viz, robot, core.
Must not import: commands.
"""
