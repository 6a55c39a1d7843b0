"""Motions as users give them: waypoints, recorded files and Cartesian paths.

Each kind is read from a scenario's ``[reference]`` table and becomes a
:class:`~armrl.control.motion.spline.JointSpline`, a joint motion with continuous ``q̇_ref`` and
``q̈_ref`` that the controller's step reads through a compiled evaluator.
May import: control.reference, robot, core.
Must not import: plant, results, viz, scenario, sim, commands.
"""

from armrl.control.motion import cartesian, recorded, waypoints  # noqa: F401
from armrl.control.motion.spline import JointSpline

__all__ = ["JointSpline"]
