"""Robots: where a robot comes from (URDF, xacro, MJCF, a name) and its Pinocchio model.

Owns the sources and their checks, the joints' units, the bundled paper arm (``data/``) and
:class:`~armrl.robot.model.Robot`, loaded once per scenario.
May import: core.
Must not import: any other folder.
"""
