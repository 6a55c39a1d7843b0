"""What a joint reference must give: three finite ``(n,)`` arrays at a time, checked in one line.

:func:`check_reference` is the contract of :class:`armrl.core.contracts.Reference` held against a
user's object; armrl's own references meet it by construction.
"""

from __future__ import annotations

import numpy as np

from armrl.core.errors import ArmrlError


def check_reference(reference, n: int | None = None, t: float = 0.0) -> None:
    """Check that ``reference`` is a joint reference: ``reference(t) -> (q_ref, q̇_ref, q̈_ref)``.

    It is called once at ``t`` [s]: it must return three finite arrays of one shape ``(n,)``
    (``n`` joints where given). An ``into(t, out)`` it has must be callable.

    Raises:
        ArmrlError: one line naming what the object lacks or returned, and how to fix it.
    """
    kind = type(reference).__name__
    if not callable(reference):
        raise ArmrlError(
            f"a {kind} is not callable; give it __call__(t) -> (q_ref, dq_ref, ddq_ref)",
            subject="reference",
        )
    into = getattr(reference, "into", None)
    if into is not None and not callable(into):
        raise ArmrlError(
            f"a {kind}'s into is not a method into(t, out); remove it", subject="reference"
        )
    try:
        rows = reference(t)
        parts = [np.asarray(row, dtype=float) for row in rows]
    except (TypeError, ValueError) as exc:
        raise ArmrlError(
            f"{kind}({t:g}) did not give (q_ref, dq_ref, ddq_ref) ({exc}); return "
            "three arrays of one value per joint",
            subject="reference",
        ) from None
    _check_rows(kind, t, parts, n)


def _check_rows(kind: str, t: float, parts: list[np.ndarray], n: int | None) -> None:
    """Refuse rows of a reference at ``t`` [s] that are not three finite ``(n,)`` arrays."""
    shapes = [p.shape for p in parts]
    if len(parts) != 3:
        raise ArmrlError(
            f"{kind}({t:g}) returned {len(parts)} values; return three, (q_ref, dq_ref, ddq_ref)",
            subject="reference",
        )
    want = (n,) if n is not None else parts[0].shape
    if len(want) != 1 or any(shape != want for shape in shapes):
        expected = f"({n},)" if n is not None else "(n,), one value per joint"
        raise ArmrlError(
            f"{kind}({t:g}) returned arrays of shapes "
            f"{', '.join(str(s) for s in shapes)}; each must be {expected}",
            subject="reference",
        )
    for name, part in zip(("q_ref", "dq_ref", "ddq_ref"), parts, strict=True):
        if not np.all(np.isfinite(part)):
            raise ArmrlError(
                f"{kind}({t:g}) returned a {name} that is not finite", subject="reference"
            )
