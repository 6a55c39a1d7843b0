"""A recording's rows read from a CSV or NPZ file, each failure one line naming the file and row.

:func:`read_recording` returns the times and joint positions (and, from an NPZ, velocities and
accelerations) as the file gives them, checked: every value a finite number, one column per
joint, times strictly increasing. It calls ``fail(problem)`` (which raises) on the first fault.
"""

from __future__ import annotations

import csv
import io
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: The arrays an NPZ recording may hold (``t`` and ``q`` required).
NPZ_ARRAYS = ("t", "q", "dq", "ddq", "centre")
#: What a ``columns`` value names besides a joint: the time, or nothing (the column is ignored).
TIME, IGNORED = "t", ""


@dataclass(frozen=True)
class Recording:
    """The rows of a recording, as its file gives them.

    Attributes:
        name: the file's name, for messages.
        t: times ``(T,)`` [s], strictly increasing.
        q: joint positions ``(T, n)`` [rad or m], the robot's joint order.
        dq, ddq: velocities and accelerations ``(T, n)``, where the file gives them, else None.
        centre: the configuration ``(n,)`` the file names as the motion's centre, or None.
        rows: what each row is called in messages (``"line 7"`` of a CSV, ``"row 6"`` of an NPZ).
        joints: the robot's joint names, in coordinate order.
    """

    name: str
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray | None
    ddq: np.ndarray | None
    centre: np.ndarray | None
    rows: tuple[str, ...]
    joints: tuple[str, ...]


def read_recording(path: Path, joints: tuple[str, ...], columns: dict, fail) -> Recording:
    """The checked rows of the CSV or NPZ at ``path`` for a robot with ``joints``.

    Args:
        path: the file (``.csv`` or ``.npz``).
        joints: the robot's joint names, in coordinate order.
        columns: a CSV's headers mapped to what they are (``"t"``, a joint, ``""`` to ignore).
        fail: called with a one-line problem (and ``"columns"`` where the problem is that key's);
            it raises.
    """
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".npz"):
        fail(f"{path.name}: a recording is a .csv or an .npz file; rename it or convert it")
    if not path.is_file():
        where = "is a folder" if path.exists() else "does not exist"
        fail(f"{path} {where}; give the path of a CSV or NPZ, relative to the scenario's folder")
    if suffix == ".npz":
        if columns:
            fail(f"maps a CSV's columns; {path.name}'s q is in the robot's joint order: remove "
                 "columns", "columns")  # fmt: skip
        rec = _read_npz(path, joints, fail)
    else:
        rec = _read_csv(path, joints, columns, fail)
    _check_times(rec, fail)
    return rec


def _read_csv(path: Path, joints, columns: dict, fail) -> Recording:
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        fail(f"{path.name} cannot be read as text ({exc}); save it as UTF-8 CSV")
    reader = csv.reader(io.StringIO(text), skipinitialspace=True)
    try:
        rows = [(reader.line_num, row) for row in reader if any(f.strip() for f in row)]
    except csv.Error as exc:
        fail(f"{path.name}: not a valid CSV ({exc})")
    if not rows:
        fail(f"{path.name} is empty; it needs a header (t and the joints' names) and rows")
    header = [h.strip() for h in rows[0][1]]
    used = _header_meaning(path.name, header, joints, columns, fail)
    lines, values = [], []
    for line, row in rows[1:]:
        if len(row) != len(header):
            fail(f"{path.name}: line {line} has {len(row)} fields, the header {len(header)}; "
                 "give every row one value per column")  # fmt: skip
        values.append([_number(path.name, line, header[i], row[i], fail) for i in used.values()])
        lines.append(f"line {line}")
    names = list(used)
    if not values:
        fail(f"{path.name} has a header but no rows; add the recorded samples")
    data = np.array(values)  # (T, columns used)
    t = data[:, names.index(TIME)]
    q = np.stack([data[:, names.index(j)] for j in joints], axis=1)
    return Recording(path.name, t, q, None, None, None, tuple(lines), tuple(joints))


def _header_meaning(name: str, header: list, joints, columns: dict, fail) -> dict:
    """``{meaning: column index}`` of the columns used (``"t"`` and each joint)."""
    unknown_keys = [k for k in columns if k not in header]
    if unknown_keys:
        fail(f"maps '{unknown_keys[0]}', which {name} has no column of (its columns: "
             f"{', '.join(header)}); map one of those", "columns")  # fmt: skip
    used: dict[str, int] = {}
    for i, head in enumerate(header):
        if not head:
            fail(f"{name}: column {i + 1} of the header has no name; name it (t or a joint)")
        meaning = columns.get(head, head)
        if meaning == IGNORED:
            continue
        if meaning != TIME and meaning not in joints and head in columns:
            fail(f"maps column '{head}' of {name} to '{meaning}', which is neither t nor a joint "
                 f"of the robot ({', '.join(joints)}); map it to one of those, or to \"\" to "
                 "ignore it", "columns")  # fmt: skip
        if meaning != TIME and meaning not in joints:
            fail(f"{name}: column '{head}' is neither t nor a joint of the robot "
                 f"({', '.join(joints)}); rename it, or map it in reference.columns "
                 f"(\"{head}\" = \"<joint>\", or \"\" to ignore it)")  # fmt: skip
        if meaning in used:
            fail(
                f"{name}: columns '{header[used[meaning]]}' and '{head}' both give "
                f"{'the time' if meaning == TIME else f'joint {meaning!r}'}; keep one"
            )
        used[meaning] = i
    for needed in (TIME, *joints):
        if needed not in used:
            what = "the time (t)" if needed == TIME else f"joint '{needed}'"
            fail(f"{name}: no column gives {what} (its columns: {', '.join(header)}); add it, "
                 "or map a column to it in reference.columns")  # fmt: skip
    return used


def _number(name: str, line: int, column: str, field: str, fail) -> float:
    field = field.strip()
    if not field:
        fail(f"{name}: line {line}, column '{column}': empty field; fill it or delete the row")
    try:
        value = float(field)
    except ValueError:
        fail(f"{name}: line {line}, column '{column}': '{field}' is not a number; give a number")
    if not np.isfinite(value):
        fail(f"{name}: line {line}, column '{column}': {field} is not a finite number; "
             "remove the row or fill the gap")  # fmt: skip
    return value


def _read_npz(path: Path, joints, fail) -> Recording:
    n = len(joints)
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        fail(f"{path.name} cannot be read as an NPZ ({exc}); write it with numpy.savez")
    extra = [k for k in arrays if k not in NPZ_ARRAYS]
    if extra:
        fail(f"{path.name}: unknown array '{extra[0]}'; an NPZ recording holds "
             f"{', '.join(NPZ_ARRAYS)} (t and q required)")  # fmt: skip
    for key in ("t", "q"):
        if key not in arrays:
            fail(f"{path.name} has no array '{key}'; it needs t (T,) [s] and q (T, {n})")
    shapes = {"t": "(T,)", "q": f"(T, {n})", "dq": f"(T, {n})", "ddq": f"(T, {n})",
              "centre": f"({n},)"}  # fmt: skip
    out = {}
    for key, value in arrays.items():
        if not (np.issubdtype(value.dtype, np.floating) or np.issubdtype(value.dtype, np.integer)):
            fail(f"{path.name}: array '{key}' holds {value.dtype}, not numbers")
        count = len(arrays["t"]) if arrays["t"].ndim == 1 else -1
        want = (n,) if key == "centre" else (count,) if key == "t" else (count, n)
        if value.shape != want or count < 0:
            fail(
                f"{path.name}: array '{key}' has shape {value.shape}, not {shapes[key]} "
                f"(T = {count if count >= 0 else 'the length of t'} rows, {n} joints)"
            )
        out[key] = value.astype(float)
    for key, value in out.items():
        bad = np.argwhere(~np.isfinite(value))
        if bad.size:
            at = ", ".join(str(int(i)) for i in bad[0])
            what = f" (joint '{joints[bad[0][-1]]}')" if value.ndim == 2 or key == "centre" else ""
            fail(f"{path.name}: {key}[{at}]{what} is {value[tuple(bad[0])]}, not a finite "
                 "number; remove the row or fill the gap")  # fmt: skip
    rows = tuple(f"row {i}" for i in range(len(out["t"])))
    return Recording(path.name, out["t"], out["q"], out.get("dq"), out.get("ddq"),
                     out.get("centre"), rows, tuple(joints))  # fmt: skip


def _check_times(rec: Recording, fail) -> None:
    back = np.nonzero(np.diff(rec.t) <= 0)[0]
    if back.size:
        i = int(back[0]) + 1
        fail(f"{rec.name}: {rec.rows[i]}: t = {rec.t[i]:.9g} s is not after {rec.rows[i - 1]}'s "
             f"{rec.t[i - 1]:.9g} s; the times must strictly increase")  # fmt: skip
