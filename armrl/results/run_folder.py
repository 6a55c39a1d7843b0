"""Output folders: one run's results and nothing else, replaced whole.

A command writes into a fresh folder beside ``--out`` and, when everything is written, puts it in
place of ``--out`` in one step: where the folder already exists, the two are exchanged atomically
(Linux ``renameat2(RENAME_EXCHANGE)``; elsewhere two renames) and the old one is deleted. A reader
sees the old results or the new ones, never a mix. A folder that armrl did not write is refused,
never deleted.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from armrl.core.errors import ArmrlError
from armrl.results.writing import current_umask

#: Files by which a folder is recognised as armrl's: a run (``summary.json``), a comparison
#: (``compare.json``) or a sweep (``sweep_summary.json`` or its ``seeds/`` folder).
MARKERS = ("summary.json", "compare.json", "sweep_summary.json", "seeds")

_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def check_out(out: Path, option: str = "--out") -> None:
    """Refuse ``out`` unless it is missing, empty, or a folder armrl wrote."""
    if not out.exists():
        return
    if not out.is_dir():
        raise ArmrlError(f"{option} {out}: exists and is not a folder; choose another path")
    if any(out.iterdir()) and not any((out / name).exists() for name in MARKERS):
        raise ArmrlError(
            f"{option} {out}: a folder armrl did not write (no {', '.join(MARKERS[:3])}); "
            "choose a new or empty folder"
        )


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically where the system can; False where it cannot."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
        rename = libc.renameat2
    except (OSError, AttributeError):
        return False
    rc = rename(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    return rc == 0


def _replace(stage: Path, out: Path) -> None:
    if not out.exists():
        os.replace(stage, out)
        return
    if _exchange(stage, out):
        shutil.rmtree(stage)  # now the old results
        return
    old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
    os.replace(out, old / out.name)
    os.replace(stage, out)
    shutil.rmtree(old)


def write_folder(out: Path, fill: Callable[[Path], None], option: str = "--out") -> None:
    """Have ``fill(folder)`` write the results, then put them in place of ``out``, whole.

    Raises:
        ArmrlError: ``out`` is a file, or a non-empty folder armrl did not write.
    """
    check_out(out, option)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    stage.chmod(0o777 & ~current_umask())  # mkdtemp makes it private; it becomes the run folder
    try:
        fill(stage)
        _replace(stage, out)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
