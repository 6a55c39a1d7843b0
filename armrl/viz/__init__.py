"""Playback of runs in Meshcat: a self-contained HTML file, or a live viewer on 127.0.0.1."""
