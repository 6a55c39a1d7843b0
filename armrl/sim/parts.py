"""The parts of a controller the loop reads besides ``step``: only those of a kind it knows.

Any object with ``step(t, q, dq) -> tau`` is a controller, and its other attributes are its own:
the loop and the summary read an attribute only where it is what armrl's controllers hold under
that name (a :class:`~armrl.control.watchdog.Watchdog` as ``watchdog``, one of the references of
:mod:`armrl.control.reference` as ``reference``, ...). A user's ``self.reference = np.zeros(3)``
or ``self.watchdog = True`` is then left alone: the run is scored against the scenario's
reference and has no watchdog.
"""

from __future__ import annotations

from numbers import Integral

from armrl.control.feedforward import ModelFeedforward
from armrl.control.joint_limits import LimitBrake
from armrl.control.motion import JointSpline
from armrl.control.reference import Blend, CustomReference, Sinusoid, Step
from armrl.control.rise import Rise
from armrl.control.watchdog import Watchdog

#: The kind each attribute the loop reads must be of.
KINDS = {
    "reference": (Sinusoid, Step, CustomReference, JointSpline, Blend),
    "rise": Rise,
    "watchdog": Watchdog,
    "limit_brake": LimitBrake,
    "feedforward": ModelFeedforward,
}


def part(controller, name: str):
    """``controller.name`` where it is of the kind :data:`KINDS` names, else None."""
    value = getattr(controller, name, None)
    return value if isinstance(value, KINDS[name]) else None


def clipped_steps(controller) -> int:
    """The controller's count of clipped steps, where it keeps one (an integer), else 0."""
    count = getattr(controller, "clipped_steps", 0)
    return int(count) if isinstance(count, Integral) and not isinstance(count, bool) else 0
