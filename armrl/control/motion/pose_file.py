"""A CSV of a frame's poses over time: ``t, x, y, z`` and optionally ``qx, qy, qz, qw``.

The header names the columns, in any order; time in [s], positions in [m] in the base frame,
the quaternion (``qw`` its scalar part) of the frame's orientation in the base frame.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

#: The columns a pose file has, and the quaternion's it may have.
POSITION_COLUMNS = ("t", "x", "y", "z")
QUATERNION_COLUMNS = ("qx", "qy", "qz", "qw")


class PoseFileError(ValueError):
    """A pose file that cannot be read; its message names the row or column and the fix."""


def read_pose_file(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """``(t (K,) [s], p (K, 3) [m], quaternions (K, 4) (qx, qy, qz, qw) or None)``.

    Raises:
        PoseFileError: no such file, a missing or unknown column, an empty, non-numeric or
            non-finite value, time not strictly increasing or negative, fewer than two rows, a
            zero quaternion.
    """
    rows = _rows(path)
    header = _header(path, rows[0])
    values = _values(path, header, rows[1:])
    col = {name: values[:, j] for j, name in enumerate(header)}
    t = _times(path, col["t"])
    p = np.column_stack([col[c] for c in POSITION_COLUMNS[1:]])
    if QUATERNION_COLUMNS[0] not in col:
        return t, p, None
    return t, p, _quaternions(path, np.column_stack([col[c] for c in QUATERNION_COLUMNS]))


def _rows(path: Path) -> list[list[str]]:
    """The file's rows of text, at least its header."""
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            rows = list(csv.reader(handle))
    except FileNotFoundError:
        raise PoseFileError(f"no such file {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise PoseFileError(f"{path} cannot be read ({exc})") from None
    if not rows:
        raise PoseFileError(f"{path} is empty; it needs a header t, x, y, z and rows of poses")
    return rows


def _header(path: Path, row: list[str]) -> list[str]:
    """The columns' names: each known once, the positions' all, the quaternion's all or none."""
    header = [name.strip() for name in row]
    known = POSITION_COLUMNS + QUATERNION_COLUMNS
    for name in header:
        if name not in known or header.count(name) > 1:
            what = "repeated" if name in known else "unknown"
            raise PoseFileError(f"{path}: column {name!r} is {what}; the columns are "
                                f"{', '.join(POSITION_COLUMNS)} and optionally "
                                f"{', '.join(QUATERNION_COLUMNS)}")  # fmt: skip
    missing = [c for c in POSITION_COLUMNS if c not in header]
    if any(c in header for c in QUATERNION_COLUMNS):
        missing += [c for c in QUATERNION_COLUMNS if c not in header]
    if missing:
        raise PoseFileError(f"{path}: no column {', '.join(missing)} in its header")
    return header


def _values(path: Path, header: list[str], rows: list[list[str]]) -> np.ndarray:
    """The rows' numbers ``(K, columns)``, ``K >= 2``."""
    values = np.empty((len(rows), len(header)))
    for i, row in enumerate(rows):
        if len(row) != len(header):
            raise PoseFileError(f"{path}, row {i + 2}: {len(row)} values for {len(header)} "
                                "columns")  # fmt: skip
        for j, text in enumerate(row):
            values[i, j] = _number(path, i + 2, header[j], text)
    if len(values) < 2:
        raise PoseFileError(f"{path}: {len(values)} poses; a path needs two or more rows")
    return values


def _times(path: Path, t: np.ndarray) -> np.ndarray:
    """The times ``(K,)`` [s]: from 0 or later, strictly increasing."""
    if t[0] < 0:
        raise PoseFileError(f"{path}, row 2: time {t[0]:g} s is negative; start at t >= 0")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise PoseFileError(f"{path}, row {i + 2}: time {t[i]:g} s does not come after "
                            f"{t[i - 1]:g} s; times must increase strictly")  # fmt: skip
    return t


def _quaternions(path: Path, quat: np.ndarray) -> np.ndarray:
    """The quaternions ``(K, 4)`` normalised, with one sign along the path; none zero."""
    norms = np.linalg.norm(quat, axis=1)
    if np.any(norms < 1e-9):
        i = int(np.flatnonzero(norms < 1e-9)[0])
        raise PoseFileError(f"{path}, row {i + 2}: the quaternion is zero; give a rotation")
    quat = quat / norms[:, None]
    flips = np.concatenate([[1.0], np.cumprod(np.sign(np.sum(quat[1:] * quat[:-1], axis=1)))])
    return quat * np.where(flips == 0, 1.0, flips)[:, None]  # one sign along the path


def _number(path: Path, row: int, column: str, text: str) -> float:
    text = text.strip()
    if not text:
        raise PoseFileError(f"{path}, row {row}, column {column}: empty; give a number")
    try:
        value = float(text)
    except ValueError:
        raise PoseFileError(f"{path}, row {row}, column {column}: {text!r} is not a "
                            "number") from None  # fmt: skip
    if not math.isfinite(value):
        raise PoseFileError(f"{path}, row {row}, column {column}: {text} is not finite")
    return value
