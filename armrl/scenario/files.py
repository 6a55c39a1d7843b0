"""The first step of reading a scenario: the file's tables, complete and checked at the top level.

:func:`parse_file` reads the TOML, resolves ``extends`` (paths relative to the file that names
them; what the extending file states replaces the base's forms of the same value), makes a
robot path and a reference's ``path`` absolute (each relative to the file that names it),
applies the overrides and checks the top level (known sections and keys, the required ones,
the scalar settings); no robot is needed. The result is plain data:
:func:`write_scenario` writes it back as TOML, beside a run's results, and reading that file gives
the same scenario, so a run can be re-run from its folder alone.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import get_args

import numpy as np

from armrl.core.errors import ScenarioError
from armrl.core.schema import default_of, parse
from armrl.robot.source import is_urdf_text
from armrl.scenario.alternatives import check_forms, merge
from armrl.scenario.models import TopLevel
from armrl.scenario.reader import Reader

#: The tables of a scenario file, in the order of its top level's keys.
SECTIONS = tuple(k for k, v in TopLevel.model_fields.items() if dict in (v.annotation,
                 *get_args(v.annotation)))  # fmt: skip
#: The values a caller may replace (the CLI's flags); ``engine`` is ``simulation.engine``.
OVERRIDABLE = ("seed", "duration", "mode", "name", "robot", "engine")


def absolute_robot(robot: str, folder: Path) -> str:
    """A ``robot`` value with its file made absolute (relative to ``folder``).

    A name and URDF text stay as they are; a xacro file keeps its ``name:=value`` arguments.
    """
    if is_urdf_text(robot) or not robot.strip():
        return robot
    if (folder / robot).is_file():  # a path, even one with spaces in it
        return str((folder / robot).resolve())
    head, _, args = robot.strip().partition(" ")
    if "/" not in head and not head.endswith((".urdf", ".xacro", ".xml", ".mjcf")):
        return robot  # a robot's name
    path = str((folder / head).resolve())  # an absolute path stays as it is
    return f"{path} {args.strip()}" if args.strip() else path


def _absolute_paths(data: dict, folder: Path) -> dict:
    """The robot's file, its package folders and ``[reference] path`` made absolute."""
    reference = data.get("reference")
    if isinstance(reference, dict) and isinstance(reference.get("path"), str):
        path = Path(reference["path"]).expanduser()
        data["reference"] = {**reference, "path": str((folder / path).resolve())}
    if isinstance(data.get("robot"), str):
        data["robot"] = absolute_robot(data["robot"], folder)
    dirs = data.get("package_dirs")
    if isinstance(dirs, list) and all(isinstance(d, str) for d in dirs):
        data["package_dirs"] = [str((folder / d).resolve()) for d in dirs]
    return data


def _read_toml(path: Path, source: str, key: str = "") -> dict:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(source, key, f"no such scenario file {path}" if key else
                            "no such scenario file") from None  # fmt: skip
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(source, key, f"{path} cannot be read ({exc})" if key else
                            f"cannot be read ({exc})") from exc  # fmt: skip
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        where = f"{path} is " if key else ""
        raise ScenarioError(source, key, f"{where}not valid TOML ({exc})") from exc


def _extend(data: dict, path: Path, seen: tuple) -> dict:
    """``extends = "other.toml"``: the other file's tables, with this file's keys on top.

    A key of this file replaces the other forms of its value in the base
    (:func:`armrl.scenario.alternatives.merge`); a base that states two forms of one value is
    refused with its own name.
    """
    data = _absolute_paths(data, path.parent)
    if "extends" not in data:
        return data
    base_path = data.pop("extends")
    if not isinstance(base_path, str):
        raise ScenarioError(str(path), "extends", f"must be a file name, got {base_path!r}")
    full = (path.parent / base_path).resolve()
    if full in seen:
        raise ScenarioError(str(path), "extends", f"{base_path} extends itself, in a loop")
    base = _read_toml(full, str(path), "extends")
    check_forms(base, str(full))
    return merge(_extend(base, full, (*seen, full)), data)


def parse_file(path: str | Path, overrides: dict | None = None) -> dict:
    """The scenario file's tables, ``extends`` merged in and ``overrides`` applied, checked.

    A ``robot`` override that is a path is taken relative to the working folder.

    Raises:
        ScenarioError: a missing or malformed file, an unknown or missing top-level key, a bad
            scalar value.
    """
    path = Path(path)
    source = str(path)
    data = _extend(_read_toml(path, source).copy(), path, seen=(path.resolve(),))
    data.setdefault("name", path.stem)
    return parse_dict(data, source, overrides=overrides)


def parse_dict(
    data: dict, source: str = "<dict>", base_dir: Path | None = None, overrides: dict | None = None
) -> dict:
    """Check a scenario's top level and return its tables (a new dict) with ``overrides`` on top.

    A relative robot path is resolved against ``base_dir`` (the working folder by default).
    """
    rd = Reader(source)
    data = dict(rd.table("scenario", data))
    _absolute_paths(data, Path(base_dir or "."))
    _override(rd, data, overrides or {})
    if "extends" in data:
        rd.fail("extends", "names a base file: only a scenario file can extend one")
    data.setdefault("name", Path(source).stem)
    parse(TopLevel, data, source, "")
    for name in ("lock", "seed", "mode"):
        data.setdefault(name, default_of(TopLevel, name))
    return data


def _override(rd: Reader, data: dict, overrides: dict) -> None:
    """Replace the values ``overrides`` names (``engine``: ``simulation.engine``), in place."""
    for key, value in overrides.items():
        if key not in OVERRIDABLE:
            rd.fail(key, f"only {', '.join(OVERRIDABLE)} can be replaced")
        if key == "robot":
            value = absolute_robot(str(value), Path("."))
        if key == "engine":
            data["simulation"] = {**rd.table("simulation", data.get("simulation", {})),
                                  "engine": value}  # fmt: skip
            continue
        data[key] = value


def _plain(value, key: str):
    """``value`` as TOML data (arrays as lists); refuse what TOML cannot hold."""
    if isinstance(value, dict):
        return {k: _plain(v, f"{key}.{k}" if key else k) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v, key) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist(), key)
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        raise ScenarioError("", key, f"{value} cannot be written to a scenario file")
    if not isinstance(value, str | int | float | bool):
        raise ScenarioError(
            "", key, f"a {type(value).__name__} cannot be written to a scenario file"
        )
    return value


def scenario_toml(table: dict) -> str:
    """The TOML text of a scenario's tables (as :func:`parse_file` returns them).

    Raises:
        ScenarioError: a value a file cannot hold (a callable or a basis object given in Python).
    """
    import tomli_w

    return tomli_w.dumps(_plain(table, ""))
