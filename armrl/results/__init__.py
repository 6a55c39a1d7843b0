"""What a run produces: the logged arrays, the typed summary, tracking, files and figures.

Owns :class:`~armrl.results.result.Result`, :class:`~armrl.results.summary.Summary`, the tracking
figures and ``[expect]`` checks, safe writing, the run folder, the printout and the matplotlib
figures, and the same for a loop's own log (:mod:`armrl.results.log_summary`). Plain data: it knows
no controller, plant or scenario, so a run folder is read, compared and drawn without building
either.
May import: robot, core.
Must not import: plant, control, viz, scenario, sim, commands.
"""
