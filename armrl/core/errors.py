"""The exceptions armrl raises for a user's mistake.

Every one of them carries a message that names what is wrong and how to fix it; the CLI prints
that message on one line and exits with code 2.
"""

from __future__ import annotations


class ArmrlError(Exception):
    """Base class of every error armrl raises for bad input; its message is one line."""

    def __str__(self) -> str:
        return super().__str__().replace("\r", "\\r").replace("\n", "\\n")


class WorkerFailure(Exception):
    """A sweep's worker failed, not for the input: its one-line message names it (exit 1)."""

    def __str__(self) -> str:
        return super().__str__().replace("\r", "\\r").replace("\n", "\\n")


class RobotError(ArmrlError):
    """A URDF that cannot be used: missing, malformed, or with an unsupported joint."""


class ScenarioError(ArmrlError):
    """A scenario file or override that is missing, malformed, or out of range."""

    def __init__(self, source: str, key: str, problem: str):
        self.source = source
        self.key = key
        self.problem = problem
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{key}: {problem}" if key else f"{where}{problem}")
