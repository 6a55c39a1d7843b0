"""Refuse, before anything is allocated, a run whose arrays cannot fit in this machine's memory.

The memory counted is what the operating system reports available (``psutil``: on Linux
``MemAvailable``, which counts the page cache it can drop), not the total; swap is not counted.
"""

from __future__ import annotations

import psutil

from armrl.core.errors import ArmrlError

GIB = 2**30  # [bytes]
FLOAT = 8  # [bytes] of a float64
#: What a run needs beyond its arrays' count: a factor on them (temporaries, the allocator's
#: slack; 169 bytes a step measured against 148.8 counted on the paper arm) and [bytes] more
#: for its summary, figures and files.
MARGIN, HEADROOM = 1.25, 256 * 2**20


def available_bytes() -> int:
    """The memory this machine can give a process now [bytes]."""
    return int(psutil.virtual_memory().available)


def require(nbytes: float, what: str, lower: str) -> None:
    """Refuse, in one line, ``nbytes`` [bytes] that do not fit in the available memory.

    Args:
        nbytes: what the arrays need.
        what: what needs them, for the message.
        lower: the keys that make them smaller, for the message.

    Raises:
        ArmrlError: more than :func:`available_bytes` is needed.
    """
    free = available_bytes()
    if nbytes > free:
        raise ArmrlError(
            f"{what} needs about {_gib(nbytes)} GiB of memory, more than the "
            f"{_gib(free)} GiB this machine has available; lower {lower}"
        )


def _gib(nbytes: float) -> str:
    gib = nbytes / GIB
    return f"{gib:,.1f}" if gib < 1e6 else f"{gib:.3g}"


def run_bytes(
    steps: int, log_every: int, n: int, weights: int, *, extra_per_step: float = 0.0
) -> float:
    """[bytes] of a run's arrays: per controller step and per log sample.

    Per step: the time, ``e``, ``s``, ``u``, ``τ`` ``(n,)`` each, the sample instants, and the
    cost's ``[e, s]`` made at the end; ``extra_per_step`` floats more (``u_eff``, jitter,
    missed samples, step times). Per log sample: the series of :data:`armrl.results.result.SERIES`
    (``10 n + 3 N + 8`` floats), and the frame's two rotations ``(3, 3)`` the summary computes.
    """
    rows = -(-steps // log_every)
    per_step = 1 + 4 * n + 1 + 2 * n + extra_per_step
    per_row = 10 * n + 3 * weights + 8 + 18
    return FLOAT * (float(steps) * per_step + float(rows) * per_row)


RUN_KEYS = "duration, simulation.controller_rate or simulation.log_rate"


def check_run(steps: int, log_every: int, n: int, weights: int, *, extra_per_step: float = 0.0,
              runs: int = 1) -> None:  # fmt: skip
    """Refuse a run whose arrays (``runs`` at once) do not fit in memory.

    Args:
        steps: the run's controller steps.
        log_every: controller steps per log sample.
        n: joints.
        weights: the basis's weights ``N``.
        extra_per_step: floats a step more than :func:`run_bytes` counts.
        runs: runs at once.

    Raises:
        ArmrlError: naming the size and the keys to lower.
    """
    arrays = run_bytes(steps, log_every, n, weights, extra_per_step=extra_per_step)
    nbytes = runs * (MARGIN * arrays + HEADROOM)  # [bytes], what a run near the limit needs
    many = f"{runs} runs at once" if runs > 1 else "the run"
    keys = RUN_KEYS + (" (or --workers)" if runs > 1 else "")
    require(nbytes, f"{many} ({steps:.3g} controller steps of {n} joints)", keys)
