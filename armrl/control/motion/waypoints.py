"""Waypoints in joint coordinates, moved between time-optimally and jerk-limited (Ruckig)."""
