"""Playback of runs in Meshcat: a self-contained HTML file, or a live viewer on 127.0.0.1.

May import: robot, core.
Must not import: plant, control, results, scenario, sim, commands.
"""
