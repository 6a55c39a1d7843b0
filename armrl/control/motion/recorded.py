"""A recorded joint motion read from a CSV or NPZ file and interpolated smoothly.

``[reference] kind = "file"``: the file's rows (:mod:`armrl.control.motion.recording`) at any
sample rate, their times shifted so that the first row is at ``t = 0``, become the knots of a
:class:`~armrl.control.motion.spline.JointSpline`:

- positions alone: the quintic spline through them (``scipy.interpolate.make_interp_spline``,
  ``k = 5``), or with ``smoothing = σ`` [rad] the smoothest quintic spline whose RMS distance
  from each joint's recorded positions is ``σ`` (FITPACK's smoothing spline, ``s = T σ²`` for
  ``T`` rows: for a quantised or noisy recording, σ the noise's RMS, ``Δ/√12`` for a
  quantisation step ``Δ``);
- positions and velocities (an NPZ's ``dq``): quintic Hermite pieces through both, the
  accelerations those of the cubic spline through the velocities;
- positions, velocities and accelerations: quintic Hermite pieces through all three.

``q``, ``q̇`` and ``q̈`` are continuous. Past the last row the motion holds its last point at rest,
or with ``loop = true`` starts again: the last row must then repeat the first (the period is
the time from the first row to the last) and the spline is periodic, so ``q̇`` and ``q̈`` are
continuous across the wrap too.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import make_interp_spline, splev, splrep

from armrl.control.motion.recording import Recording, read_recording
from armrl.control.motion.spline import JointSpline
from armrl.control.reference import REFERENCES
from armrl.control.velocity_check import ROUNDING as VELOCITY_ROUNDING
from armrl.core.schema import Number, Section, key, parse

#: How far [rad or m] a looped file's last row may be from its first (beyond ``3 σ`` smoothing).
LOOP_GAP = 1e-6
#: How far past a joint limit [rad or m] a recorded point still counts as inside (rounding).
LIMIT_ROUNDING = 1e-9


@REFERENCES.register
@dataclass(frozen=True, eq=False)
class RecordedMotion(JointSpline):
    """A joint motion from a file's rows; ``n`` joints.

    Attributes:
        centre_at: the configuration ``(n,)`` the per-inertia keys read the inertia at (an NPZ's
            ``centre``), or None: the middle of each joint's range of motion.
        file: the file's name, for messages.
        deviation: the largest ``|q_ref - q_file|`` [rad or m] at the file's rows: 0 (to
            rounding) without smoothing.
    """

    centre_at: np.ndarray | None = None
    file: str = ""
    deviation: float = 0.0

    kind = "file"
    reads_context = True
    starts_on_reference = True

    class Params(Section):
        """The keys of ``[reference] kind = "file"``."""

        path: str = key(
            doc="a recorded joint motion: a CSV (a header of `t` [s] and the joints' names, in "
            "any order, one row per sample) or an NPZ (`t` (T,) [s], `q` (T, n) in the robot's "
            "joint order, optional `dq`, `ddq` (T, n) and `centre` (n,)); relative to the "
            "scenario file's folder (from Python, the working folder); any sample rate, the "
            "times shifted so the first row is at t = 0; the run starts on its first point "
            "unless `[initial]` gives `q`"
        )
        columns: dict[str, str] = key(
            {},
            doc="a CSV's headers mapped to what they are: `t`, a joint's name, or `\"\"` to "
            'ignore the column, e.g. `{ time = "t", j1 = "panda_joint1", gripper = "" }`; '
            "a header not mapped is itself `t` or a joint's name, any other is refused",
        )
        smoothing: Number = key(
            0.0,
            doc="0: the quintic spline through the positions; σ > 0: the smoothest quintic "
            "spline whose RMS distance from each joint's positions is σ (for a quantised "
            "recording, `Δ/√12` for a step `Δ`); positions alone",
            unit="rad",
            ge=0,
        )
        loop: bool = key(
            False,
            doc="past the last row: `false` holds the last point at rest, `true` starts again "
            "(the last row must repeat the first; the spline is periodic, so q̇ and q̈ stay "
            "continuous)",
        )

    @classmethod
    def read(cls, rd, where: str, table: dict, robot, context) -> dict:
        """The knots of the file's motion: :class:`Params`, the file read and checked."""
        params = parse(cls.Params, table, rd.source, where)
        path = Path(params.path).expanduser()
        if not path.is_absolute():
            path = (context.folder or Path.cwd()) / path
        fail = lambda problem, key="path": rd.fail(f"{where}.{key}", problem)  # noqa: E731
        rec = read_recording(path, robot.joint_names, params.columns, fail)
        _check_limits(rec, robot, fail)
        q, dq, ddq = fit(rec, params.smoothing, params.loop, fail)
        if context.velocity_limits == "refuse":
            _check_speed(rec, dq, robot, fail)
        return {
            "times": rec.t - rec.t[0],
            "q": q,
            "dq": dq,
            "ddq": ddq,
            "after": "loop" if params.loop else "hold",
            "centre_at": rec.centre,
            "file": rec.name,
            "deviation": float(np.abs(q - rec.q).max()),
        }

    def centre(self) -> np.ndarray:
        """The file's ``centre``, else the middle of the range each joint moves over, ``(n,)``."""
        return self.centre_at if self.centre_at is not None else super().centre()

    @property
    def slower(self) -> str:
        """What to do about a motion faster than a joint's velocity limit."""
        return f"slow the motion of {self.file} (stretch its times)"


def _check_limits(rec: Recording, robot, fail) -> None:
    """Refuse the first row with a joint outside its limits, naming the row, time and joint."""
    lo, hi = robot.lower - LIMIT_ROUNDING, robot.upper + LIMIT_ROUNDING
    outside = np.argwhere((rec.q < lo) | (rec.q > hi))
    if outside.size:
        i, j = (int(v) for v in outside[0])
        unit = robot.units[j].position
        below = rec.q[i, j] < lo[j]
        side, limit = (
            ("below its lower", robot.lower[j]) if below else ("above its upper", robot.upper[j])
        )
        fail(f"{rec.name}: {rec.rows[i]} (t = {rec.t[i]:.6g} s): joint "
             f"'{robot.joint_names[j]}' at {rec.q[i, j]:.6g} {unit} is {side} limit "
             f"{limit:.6g} {unit}; keep the motion inside the joint's range")  # fmt: skip


def _check_speed(rec: Recording, dq: np.ndarray, robot, fail) -> None:
    """Refuse the row where the motion is fastest past a joint's velocity limit, naming it."""
    over = np.abs(dq) / robot.velocity_limit  # (T, n): a share of each joint's limit
    i, j = np.unravel_index(int(np.argmax(over)), over.shape)
    if over[i, j] > 1.0 + VELOCITY_ROUNDING:
        unit = robot.units[j].velocity
        fail(f"{rec.name}: {rec.rows[i]} (t = {rec.t[i]:.6g} s): joint '{robot.joint_names[j]}' "
             f"moves at {abs(dq[i, j]):.4g} {unit}, above its velocity limit "
             f"{robot.velocity_limit[j]:.4g} {unit}; slow the motion (stretch its times) or "
             'set controller.velocity_limits = "warn" to run it anyway')  # fmt: skip


def fit(rec: Recording, smoothing: float, loop: bool, fail):
    """The knots ``(q, q̇, q̈)``, each ``(T, n)``, of a recording's rows (see the module).

    Args:
        rec: the rows.
        smoothing: the RMS distance σ [rad or m] the positions may keep from the rows; 0
            interpolates them.
        loop: the motion repeats (the last row repeats the first).
        fail: called with a one-line problem; it raises.
    """
    given = _check_rows(rec, smoothing, fail)
    if loop:
        _check_loop(rec, max(LOOP_GAP, 3.0 * smoothing), fail)
    periodic = "periodic" if loop else None
    if given == "q, dq and ddq":
        return rec.q.copy(), rec.dq, rec.ddq
    if given == "q and dq":
        dq = rec.dq.copy()
        if loop:
            dq[-1] = dq[0]
        return (
            rec.q.copy(),
            dq,
            make_interp_spline(rec.t, dq, k=3, axis=0, bc_type=periodic)(rec.t, 1),
        )
    q = rec.q.copy()
    if loop:
        q[-1] = q[0]
    return _positions_fit(rec.t, q, smoothing, loop)


def _check_rows(rec: Recording, smoothing: float, fail) -> str:
    """What the recording gives (``"q"``, ``"q and dq"``, ``"q, dq and ddq"``), checked.

    Refused: ``ddq`` without ``dq``, too few rows for the spline, smoothing of velocities.
    """
    given = "q, dq and ddq" if rec.ddq is not None else "q and dq" if rec.dq is not None else "q"
    if rec.ddq is not None and rec.dq is None:
        fail(f"{rec.name} gives ddq without dq; add dq, or remove ddq")
    needed = {"q": 6, "q and dq": 4, "q, dq and ddq": 2}[given]
    if len(rec.t) < needed:
        spline = {6: "a quintic spline", 4: "the cubic spline through dq", 2: "a motion"}[needed]
        fail(f"{rec.name} has {len(rec.t)} rows; {spline} needs at least {needed}: record more "
             "samples")  # fmt: skip
    if smoothing > 0 and given != "q":
        fail(f"{rec.name} gives {given}: smoothing is for positions alone; set smoothing = 0 "
             "or give q alone")  # fmt: skip
    return given


def _positions_fit(t: np.ndarray, q: np.ndarray, smoothing: float, loop: bool):
    """``(q, q̇, q̈)`` ``(T, n)`` of the quintic through (σ = 0) or near (σ > 0) positions."""
    if smoothing == 0:
        spline = make_interp_spline(t, q, k=5, axis=0, bc_type="periodic" if loop else None)
        return spline(t), spline(t, 1), spline(t, 2)
    out = np.empty((3, *q.shape))
    for j in range(q.shape[1]):
        tck = splrep(t, q[:, j], k=5, s=len(t) * smoothing**2, per=loop)
        for d in range(3):
            out[d, :, j] = splev(t, tck, der=d)
    return out[0], out[1], out[2]


def _check_loop(rec: Recording, gap: float, fail) -> None:
    for name, rows in (("q", rec.q), ("dq", rec.dq), ("ddq", rec.ddq)):
        if rows is None:
            continue
        far = np.nonzero(np.abs(rows[-1] - rows[0]) > gap)[0]
        if far.size:
            j = int(far[0])
            fail(f"{rec.name}: loop = true needs the last row to repeat the first (within "
                 f"{gap:.3g}), but {name} of joint '{rec.joints[j]}' is {rows[0, j]:.6g} at "
                 f"{rec.rows[0]} and {rows[-1, j]:.6g} at {rec.rows[-1]}; end the file where it "
                 "starts, or set loop = false")  # fmt: skip
