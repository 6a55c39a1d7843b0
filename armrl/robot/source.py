"""Where a robot comes from, and where the files its URDF names are.

A robot is named by a name (``paper_arm``, or an example-robot-data robot), by a URDF file, by a
xacro file with its arguments (``arm.urdf.xacro prefix:=left_``, compiled by xacrodoc, no ROS
needed), by an MJCF file (MuJoCo's format, root element ``<mujoco>``), or given as URDF or MJCF
text in Python. The ``package://NAME/...`` files of its URDF (meshes,
for playback) are looked for in the folders given (``package_dirs``, as Pinocchio takes them:
folders holding packages), in the robot's own folders (walking up from its file to the package
whose ``package.xml`` is ``NAME``), in ``ROS_PACKAGE_PATH`` and in ``AMENT_PREFIX_PATH``'s
``share`` folders.
"""

from __future__ import annotations

import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path

from armrl.core.errors import RobotError
from armrl.robot.mjcf_text import inline_includes

#: Robots shipped by example-robot-data, by name: (folder under ``robots/``, URDF inside it).
EXAMPLE_ROBOTS = {
    "panda": ("panda_description", "urdf/panda.urdf"),
    "ur3": ("ur_description", "urdf/ur3_robot.urdf"),
    "ur5": ("ur_description", "urdf/ur5_robot.urdf"),
    "ur10": ("ur_description", "urdf/ur10_robot.urdf"),
    "kinova": ("kinova_description", "robots/kinova.urdf"),
    "double_pendulum": ("double_pendulum_description", "urdf/double_pendulum.urdf"),
    "z1": ("z1_description", "urdf/z1.urdf"),
    "xarm7": ("xarm_description", "urdf/xarm7.urdf"),
    "baxter": ("baxter_description", "urdf/baxter.urdf"),
}

#: The paper's 2-DOF arm, shipped with armrl.
PAPER_ARM = Path(__file__).parent / "data" / "paper_arm.urdf"


def example_robot_data_share() -> Path | None:
    """Return the ``share`` folder that holds ``example-robot-data/robots``, or None."""
    for entry in sys.path:
        share = Path(entry) / "cmeel.prefix" / "share"
        if (share / "example-robot-data" / "robots").is_dir():
            return share
    return None


@dataclass(frozen=True)
class RobotSource:
    """A robot's URDF (or MJCF) and the folders its ``package://`` files resolve in.

    Attributes:
        urdf: the file it was read from (the ``.xacro`` for a xacro robot); None for text.
        text: the URDF (compiled, for a xacro robot), or the MJCF (a file's with its
            ``<include>`` files inlined).
        package_dirs: folders holding the packages its ``package://`` files name.
        format: ``"urdf"`` or ``"mjcf"``.
    """

    urdf: Path | None
    text: str
    package_dirs: tuple[Path, ...]
    format: str = "urdf"

    @property
    def label(self) -> str:
        """What to call it in messages."""
        return str(self.urdf) if self.urdf is not None else f"<{self.format.upper()} text>"


def is_urdf_text(ref: str) -> bool:
    """Whether a robot reference is URDF (or MJCF) text rather than a name or a path."""
    return ref.lstrip().startswith("<")


def is_mjcf(text: str) -> bool:
    """Whether robot text is MJCF: its root element, past any prolog, is ``<mujoco>``."""
    return _MJCF_ROOT.match(text) is not None


#: A prolog (declarations, comments, a DOCTYPE) and then ``<mujoco``. Each item of the prolog
#: ends at its first terminator and the repetition is possessive, so a long prolog that is not
#: followed by ``<mujoco`` fails in one pass instead of backtracking through every way of
#: splitting its comments.
_MJCF_ROOT = re.compile(
    r"\ufeff?\s*(?:<\?(?:(?!\?>).)*\?>\s*|<!--(?:(?!-->).)*-->\s*"
    r"|<!DOCTYPE[^\[>]*(?:\[[^\]]*\])?\s*>\s*)*+<mujoco[\s>/]",
    re.DOTALL,
)


def split_ref(ref: str) -> tuple[str, dict[str, str]]:
    """``"arm.urdf.xacro a:=1 b:=x"`` → ``("arm.urdf.xacro", {"a": "1", "b": "x"})``."""
    if Path(ref).exists():  # a path with spaces in it
        return ref, {}
    head, *rest = ref.split()
    args = {}
    for token in rest:
        name, sep, value = token.partition(":=")
        if not sep or not name:
            raise RobotError(f"robot '{ref}'", f"'{token}' is not a xacro argument name:=value")
        args[name] = value
    return head, args


def ros_package_dirs() -> list[Path]:
    """The folders of ``ROS_PACKAGE_PATH`` and the ``share`` folders of ``AMENT_PREFIX_PATH``."""
    dirs = [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    prefixes = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return dirs + [p / "share" for p in prefixes]


def _finder(start: Path | None, dirs: list[Path]):
    """The package finder of xacrodoc, set to look in ``dirs`` and up from ``start``."""
    from xacrodoc import packages

    packages.reset()
    existing = [str(d) for d in dirs if d.is_dir()]
    if existing:
        packages.look_in(existing)
    if start is not None:
        packages.walk_up_from(start)
    return packages


def _package_roots(text: str, start: Path | None, dirs: list[Path]) -> tuple[Path, ...]:
    """The folders holding each package that the URDF's ``package://`` URIs name."""
    names = sorted(set(re.findall(r"package://([^/\"']+)/", text)))
    roots = list(dirs)
    finder = _finder(start, dirs) if names else None
    for name in names:
        if any((d / name).is_dir() for d in dirs):
            continue
        try:
            roots.append(Path(finder.get_path(name)).parent)
        except (finder.PackageNotFoundError, ValueError, OSError):
            continue  # its files stay unresolved: playback says so, nothing else needs them
    return tuple(dict.fromkeys(p.resolve() for p in roots))


def _xacro(path: Path, args: dict[str, str], dirs: list[Path]) -> str:
    """The URDF of a xacro file (``$(find NAME)`` resolved like ``package://``)."""
    try:
        from xacrodoc import XacroDoc
    except ImportError:
        raise RobotError(
            f"robot {path}", "xacro files need xacrodoc: pip install xacrodoc"
        ) from None
    from armrl.robot.xacro_sandbox import refusal, restricted

    _finder(path.parent, dirs)
    try:
        with restricted():  # no expression of the file runs code
            doc = XacroDoc.from_file(path, walk_up=False, subargs=args, resolve_packages=False)
            return doc.to_urdf_string()
    except Exception as exc:  # xacro raises many kinds; all mean the file cannot be compiled
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        first = refusal(exc) or first
        raise RobotError(f"robot {path}", f"xacro cannot compile it ({first})") from exc


def resolve_robot(ref: str | Path, package_dirs=()) -> RobotSource:
    """Find and read the URDF of a name, a URDF or xacro file (with arguments), or URDF text.

    Args:
        ref: ``paper_arm``, a name of :data:`EXAMPLE_ROBOTS`, a ``.urdf`` or MJCF path, a
            ``.xacro`` path followed by ``name:=value`` arguments, or the URDF or MJCF itself.
        package_dirs: folders holding the packages its ``package://`` URIs name.

    Raises:
        RobotError: the file does not exist or cannot be read, the name is not known, the xacro
            does not compile.
    """
    ref = str(ref)
    dirs = [Path(d).resolve() for d in package_dirs] + ros_package_dirs()
    if is_urdf_text(ref):
        if is_mjcf(ref):
            return RobotSource(None, ref, (), "mjcf")
        return RobotSource(None, ref, _package_roots(ref, None, dirs))
    if ref == "paper_arm":
        return _read_file(PAPER_ARM, [PAPER_ARM.parent, *dirs])
    if ref in EXAMPLE_ROBOTS:
        share = _example_robot_share(ref)
        folder, rel = EXAMPLE_ROBOTS[ref]
        return _read_file(share / "example-robot-data" / "robots" / folder / rel, [share, *dirs])
    head, args = split_ref(ref)
    path = Path(head)
    if not path.is_file():
        names = ", ".join(["paper_arm", *EXAMPLE_ROBOTS])
        raise RobotError(
            f"robot '{ref}'",
            f"no such URDF file (or .xacro, or MJCF), and not a known robot name ({names})",
        )
    if path.suffix == ".xacro":
        text = _xacro(path, args, dirs)
        return RobotSource(path, text, _package_roots(text, path.parent, [path.parent, *dirs]))
    if args:
        raise RobotError(f"robot '{ref}'", "arguments name:=value are for xacro files only")
    return _read_file(path, [path.parent.resolve(), *dirs])


def _example_robot_share(name: str) -> Path:
    """example-robot-data's ``share`` folder, refused in one line where it is not installed."""
    share = example_robot_data_share()
    if share is None:
        raise RobotError(
            f"robot '{name}'",
            "example-robot-data is not installed; run `pip install example-robot-data`",
        )
    return share


def _read_file(path: Path, dirs: list[Path]) -> RobotSource:
    """A URDF or MJCF file's robot; its ``package://`` files found in ``dirs``."""
    try:
        text = path.read_bytes().decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotError(f"URDF {path}", f"cannot be read ({exc})") from exc
    if is_mjcf(text):  # its includes inlined: the text alone is the robot (a sweep's workers)
        return RobotSource(path, inline_includes(text, path.parent, f"MJCF {path}"), (), "mjcf")
    return RobotSource(path, text, _package_roots(text, path.parent, dirs))
