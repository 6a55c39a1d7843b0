"""A loop armrl did not run, summarised: its arguments checked as a scenario's are, then measured.

:func:`summarize_log` is :func:`armrl.results.log_summary.measure_log` behind the checks a
scenario's reader makes: ``expect`` read as ``[expect]`` is (its keys, ranges, a band per joint),
the robot a :class:`~armrl.robot.model.Robot`. Each refusal is one line naming the argument.
"""

from __future__ import annotations

from pathlib import Path

from armrl.core.errors import ArmrlError
from armrl.results.log_summary import measure_log
from armrl.results.result import Result
from armrl.robot.model import Robot
from armrl.scenario.reader import Reader
from armrl.scenario.sections import read_expect


def summarize_log(
    t, q, dq, tau, q_ref, robot: Robot, *, dq_ref=None, expect: dict | None = None,
    frame: str | None = None, name: str = "log", out: str | Path | None = None,
) -> Result:  # fmt: skip
    """Measure a loop's log as ``armrl run`` measures a run; with ``out``, write its folder.

    The arguments are those of :func:`~armrl.results.log_summary.measure_log`; ``expect`` is
    ``scenario.expect`` or a dict of ``[expect]``'s keys, read as a scenario file's ``[expect]``.

    Raises:
        ArmrlError: ``robot`` not a :class:`~armrl.robot.model.Robot`, ``expect`` not a dict or
            refused as ``[expect]`` would be (e.g. ``settle_band`` not > 0 or not one per joint,
            ``late_start`` not a number >= 0), a series of the wrong shape or not finite, times
            not increasing, or ``out`` a folder armrl did not write.
    """
    if not isinstance(robot, Robot):
        raise ArmrlError(f"summarize_log: robot must be an armrl Robot, got "
                         f"{type(robot).__name__} {robot!r:.80}; pass armrl.load_robot(...)"
                         )  # fmt: skip
    if expect is not None and not isinstance(expect, dict):
        raise ArmrlError(f"summarize_log: expect must be a dict of [expect]'s keys (or "
                         f"scenario.expect), got {type(expect).__name__} {expect!r}")  # fmt: skip
    checked = read_expect(Reader("summarize_log"), expect or {}, robot)
    return measure_log(t, q, dq, tau, q_ref, robot, dq_ref=dq_ref, expect=checked, frame=frame,
                       name=name, out=out)  # fmt: skip
