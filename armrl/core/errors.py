"""The exceptions armrl raises for a user's mistake.

Every one of them carries a message that names what is wrong and how to fix it; the CLI prints
that message on one line and exits with code 2. The message is made of fields a caller reads
instead of its text: ``subject`` (what is wrong: a file, an engine, a function's input) and
``problem`` (what is wrong with it and how to fix it), and the fields of each kind (a robot's
joint, an engine's name, a scenario's key).
"""

from __future__ import annotations


class ArmrlError(Exception):
    """Base class of every error armrl raises for bad input; its message is one line.

    Args:
        problem: what is wrong and how to fix it.
        subject: what it is about (``"exact_cost"``, ``'gains = "auto"'``); the message is
            ``"subject: problem"``, or the problem alone where there is none.

    Attributes:
        subject, problem: as given; a caller that says the subject its own way (a scenario's
            key) takes the ``problem``.
    """

    def __init__(self, problem: str, *, subject: str = ""):
        self.subject = subject
        self.problem = problem
        super().__init__(f"{subject}: {problem}" if subject else problem)

    def __str__(self) -> str:
        return super().__str__().replace("\r", "\\r").replace("\n", "\\n")

    def __reduce__(self):  # its fields survive a pickle (a worker's process, a cache)
        return _restore, (type(self), self.args, self.__dict__)


def _restore(cls: type[ArmrlError], args: tuple, fields: dict) -> ArmrlError:
    error = cls.__new__(cls, *args)
    error.args = args
    error.__dict__.update(fields)
    return error


class WorkerFailure(Exception):
    """A sweep's worker failed, not for the input: its one-line message names it (exit 1)."""

    def __str__(self) -> str:
        return super().__str__().replace("\r", "\\r").replace("\n", "\\n")


class RobotError(ArmrlError):
    """A robot that cannot be used: missing, malformed, or with an unsupported joint.

    Args:
        robot: the robot as messages name it (``"URDF arm.urdf"``, ``"robot 'ur5'"``).
        problem: what is wrong with it and how to fix it.
        joint: the joint at fault, where it is one.
        argument: the argument of :func:`armrl.robot.model.load_robot` at fault (``"armature"``)
            where it is not the robot itself.
    """

    def __init__(
        self, robot: str, problem: str, *, joint: str | None = None, argument: str | None = None
    ):
        self.robot = robot
        self.joint = joint
        self.argument = argument
        super().__init__(problem, subject=robot)


class EngineError(ArmrlError):
    """A physics engine that cannot run the robot: not installed, or a model it cannot build.

    Args:
        engine: the engine's name (``"mujoco"``).
        problem: what is wrong and how to fix it.
    """

    def __init__(self, engine: str, problem: str):
        self.engine = engine
        super().__init__(problem, subject=f"engine {engine}")


class ScenarioError(ArmrlError):
    """A scenario file or override that is missing, malformed, or out of range.

    Args:
        source: the scenario's file (or ``"<dict>"``), "" for none.
        key: the key at fault (``"simulation.dt"``), "" for the whole scenario.
        problem: what is wrong and how to fix it.
    """

    def __init__(self, source: str, key: str, problem: str):
        self.source = source
        self.key = key
        where = f"{source}: " if source else ""
        super().__init__(problem, subject=f"{where}{key}" if key else source)
