"""MJCF text: includes inlined, asset folders made absolute and checked, geometry left out.

What armrl does to an MJCF file's text before MuJoCo or Pinocchio reads it
(:mod:`armrl.robot.mjcf`), so that the text alone is the robot wherever it is read: every
``<include>`` inlined (found from the main file's folder, as MuJoCo finds it), ``meshdir``,
``texturedir`` and ``assetdir`` made absolute, every asset file checked to lie inside its folder;
and the text without its geometry, for the models that read no mesh.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from armrl.core.errors import RobotError


def inline_includes(text: str, base: Path, where: str) -> str:
    """The MJCF with every ``<include>`` inlined (found from ``base``, the main file's folder).

    The text of a file without includes is returned as it is. What is inlined keeps its meaning
    wherever the text is read: MuJoCo finds asset folders from the main file's folder, not from
    an included file's.

    Raises:
        RobotError: an XML entity, a malformed file, a missing or recursive include.
    """
    root = _parse(text, where)
    if root.find(".//include") is None:
        return text
    _inline(root, base, where, seen=())
    return ET.tostring(root, encoding="unicode")


def expand(text: str, base: Path, where: str) -> str:
    """The MJCF with every ``<include>`` inlined and its asset folders made absolute.

    Include files are found relative to ``base`` (the main file's folder), as MuJoCo finds
    them; ``meshdir``, ``texturedir`` and ``assetdir`` are made absolute so that the text can be
    read from anywhere.

    Raises:
        RobotError: an XML entity, a malformed file, a missing or recursive include.
    """
    root = _parse(text, where)
    if root.tag != "mujoco":
        raise RobotError(where, f"the root element is <{root.tag}>, expected <mujoco>")
    _inline(root, base, where, seen=())
    worlds = root.findall("worldbody")
    for world in worlds[1:]:  # MuJoCo merges them; Pinocchio reads the first only
        worlds[0].extend(list(world))
        root.remove(world)
    for frame in root.iter("frame"):
        raise RobotError(
            where,
            f"a <frame> ({frame.get('name') or 'unnamed'}) is not read by Pinocchio's "
            "MJCF parser; fold its pos/quat into the bodies it holds",
        )
    compilers = root.findall("compiler") or [ET.SubElement(root, "compiler")]
    for compiler in compilers:
        for key in ("assetdir", "meshdir", "texturedir"):
            if compiler.get(key) is not None:
                compiler.set(key, str((base / compiler.get(key)).resolve()))
    assets = compilers[-1].get("assetdir", str(base.resolve()))
    for key in ("meshdir", "texturedir"):  # where MuJoCo looks when the file names no folder
        if all(c.get(key) is None for c in compilers):
            compilers[-1].set(key, assets)
    _check_asset_files(root, base, where)
    return ET.tostring(root, encoding="unicode")


#: Asset elements with files, and the compiler folder each is found in (``assetdir`` otherwise).
ASSET_FOLDERS = {"mesh": "meshdir", "skin": "meshdir", "hfield": "meshdir",
                 "texture": "texturedir"}  # fmt: skip


def asset_files(root: ET.Element, base: Path):
    """Each asset file an MJCF names: ``(tag, file as written, folder, resolved path)``."""
    compiler = {}
    for element in root.findall("compiler"):
        compiler.update(element.attrib)
    for tag, key in ASSET_FOLDERS.items():
        folder = Path(compiler.get(key) or compiler.get("assetdir") or base).resolve()
        for element in root.iter(tag):
            if element.get("file") is not None:
                yield tag, element.get("file"), folder, (folder / element.get("file")).resolve()


def _check_asset_files(root: ET.Element, base: Path, where: str) -> None:
    """Refuse an asset file that lies outside its folder (so no file elsewhere is ever read)."""
    for tag, name, folder, path in asset_files(root, base):
        if not path.is_relative_to(folder):
            raise RobotError(
                where,
                f"{tag} file '{name}' lies outside its folder {folder}; armrl reads "
                "no file outside a model's asset folders: move it there",
            )


def _parse(text: str, where: str) -> ET.Element:
    if "<!ENTITY" in text:
        raise RobotError(where, "XML entities are not allowed; expand them by hand")
    try:
        return ET.fromstring(text.encode("utf-8"))
    except ET.ParseError as exc:
        raise RobotError(where, f"not well-formed XML ({exc})") from exc


def _inline(element: ET.Element, base: Path, where: str, seen: tuple[Path, ...]) -> None:
    for k, child in enumerate(list(element)):
        if child.tag != "include":
            _inline(child, base, where, seen)
            continue
        name = child.get("file")
        if not name:
            raise RobotError(where, "an <include> has no file attribute")
        path = (base / name).resolve()
        if path in seen:
            raise RobotError(where, f"<include file='{name}'> includes itself")
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise RobotError(where, f"<include file='{name}'>: cannot read {path} "
                             f"({exc.__class__.__name__})") from None  # fmt: skip
        included = _parse(text, f"{where} (include {name})")
        if included.tag != "mujoco":
            raise RobotError(where, f"included file {name} has root <{included.tag}>, "
                             "expected <mujoco>")  # fmt: skip
        _inline(included, path.parent, where, (*seen, path))  # nested: from its own folder
        element.remove(child)
        for offset, grandchild in enumerate(included):
            element.insert(k + offset, grandchild)


def without_geometry(xml: str) -> str:
    """The MJCF without geoms and meshes (their files need not exist), all else kept."""
    root = ET.fromstring(xml)
    for parent in root.iter():
        for child in list(parent):
            if child.tag in ("geom", "mesh", "skin", "hfield", "texture", "material"):
                parent.remove(child)
    for element in root.iter():  # what named a removed element
        for key in ("geom1", "geom2", "material"):
            element.attrib.pop(key, None)
    for parent in root.iter():
        for child in list(parent):
            if child.tag in ("pair", "exclude") and parent.tag == "contact":
                parent.remove(child)
    return ET.tostring(root, encoding="unicode")
