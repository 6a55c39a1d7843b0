"""A Python callable reference written to a scenario file: sampled into a recording beside it.

A ``kind = "custom"`` reference (a function of time, given in Python) cannot be written as TOML.
:func:`writable_tables` samples it at every controller period over the run, and one period
past its end, into the arrays of an NPZ recording (``t``, ``q``, ``dq``, ``ddq`` and ``centre``,
the configuration the per-inertia keys read the inertia at), and replaces the ``[reference]``
table by ``kind = "file"`` naming that NPZ: the file kind runs quintic Hermite pieces through
``(q, q̇, q̈)`` at the controller's samples, which are the values the run read. Where the table
does not say where the run starts, it says ``[initial] q = "random"``, as before (a file
reference would otherwise start on itself).
"""

from __future__ import annotations

import numpy as np

from armrl.control.reference import make_reference
from armrl.core.errors import ScenarioError

#: The name of the recording a callable reference is written to, beside the scenario file.
REFERENCE_FILE = "reference.npz"
#: The ``[reference]`` keys every kind has, kept in the written table.
COMMON = ("blend", "frame")


def writable_tables(scenario) -> tuple[dict, dict | None]:
    """The tables a scenario file holds of ``scenario``, and the arrays of its recording.

    Returns:
        ``(tables, arrays)``: ``arrays`` (``t`` ``(T,)`` [s], ``q``, ``dq``, ``ddq`` ``(T, n)``,
        ``centre`` ``(n,)``) to be written as :data:`REFERENCE_FILE` beside the file, or None
        where the reference is not a callable one.

    Raises:
        ScenarioError: the callable returns something other than three finite ``(n,)`` arrays.
    """
    table = scenario.table
    if scenario.reference.kind != "custom":
        return table, None
    reference = make_reference(scenario.reference, blend=False)
    count = int(np.ceil(scenario.duration / scenario.period - 1e-9)) + 2
    t = np.arange(count) * scenario.period  # [s]: the controller's samples, and one past the end
    rows = np.empty((3, count, scenario.n))
    for k, tk in enumerate(t):
        try:
            rows[:, k] = reference(float(tk))
        except (TypeError, ValueError) as exc:
            raise ScenarioError(scenario.source, "reference.trajectory",
                                f"at t = {tk:g} s it must return three ({scenario.n},) arrays "
                                f"(q_ref, dq_ref, ddq_ref): {exc}") from exc  # fmt: skip
    if not np.all(np.isfinite(rows)):
        k = int(np.argwhere(~np.isfinite(rows))[0, 1])
        raise ScenarioError(scenario.source, "reference.trajectory",
                            f"is not finite at t = {t[k]:g} s; it cannot be written")  # fmt: skip
    arrays = {"t": t, "q": rows[0], "dq": rows[1], "ddq": rows[2], "centre": reference.centre()}
    stated = table["reference"]
    written = {"kind": "file", "path": REFERENCE_FILE}
    written.update({k: stated[k] for k in COMMON if k in stated})
    initial = dict(table.get("initial", {}))
    initial.setdefault("q", "random")
    return {**table, "reference": written, "initial": initial}, arrays
