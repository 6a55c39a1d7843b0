"""URDF files: where a robot's file is, and what Pinocchio's parser does not check or do.

Pinocchio builds the model (:func:`armrl.robot.model.load_robot`); before that, this module refuses
what armrl cannot use (XML entities, joint types other than fixed-base chains, negative masses,
inertia tensors that are not positive semi-definite), reads each joint's limits and friction,
turns continuous joints into revolute ones with unbounded limits (one angle per joint, where
Pinocchio would use ``(cos, sin)``), and finds the value each locked joint is held at.
"""

from __future__ import annotations

import fnmatch
import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from armrl.core.errors import RobotError
from armrl.robot.source import RobotSource

SUPPORTED_JOINTS = ("revolute", "continuous", "prismatic", "fixed")
DEGREES_LIKE = 4.0 * np.pi  # [rad] a revolute limit beyond two turns reads as degrees ...
UNBOUNDED_MARK = 1e3  # [rad] ... up to this; larger ones mark "no limit" (1e16 in some URDFs)


@dataclass(frozen=True)
class JointInfo:
    """One actuated joint: its name, type and limits (``inf`` where the file gives none)."""

    name: str
    kind: str
    lower: float  # [rad] or [m]
    upper: float  # [rad] or [m]
    effort: float  # [N m] or [N]
    velocity: float  # [rad/s] or [m/s]
    damping: float  # [N m s/rad] or [N s/m]
    friction: float  # [N m] or [N]
    armature: float = 0.0  # rotor inertia [kg m²] or [kg]
    effort_source: str = "URDF <limit effort>"  # where ``effort`` came from


def lock_value(joint: ET.Element, where: str) -> float:
    """Where a locked joint is held: at 0, or at the limit nearest to 0 [rad or m]."""
    name = joint.get("name", "?")
    limit = joint.find("limit")
    if limit is None or joint.get("type") == "continuous":
        return 0.0
    try:
        lo, hi = float(limit.get("lower", "-inf")), float(limit.get("upper", "inf"))
    except ValueError as exc:
        raise RobotError(where, f"joint '{name}': its limits are not numbers", joint=name) from exc
    return min(max(0.0, lo), hi)


def mimic_group(root: ET.Element, name: str) -> list[str]:
    """The joints coupled with joint ``name`` by ``<mimic>``, in the file's order.

    The joint it mimics (up the chain: a mimicked joint may mimic another), and every joint that
    mimics any of them; locking them all leaves none of the coupling (a hand's fingers: all of
    them, not only the one that mimics).
    """
    leader = {j.get("name"): m.get("joint") for j in root.findall("joint")
              if (m := j.find("mimic")) is not None}  # fmt: skip

    def top(joint: str) -> str:
        seen = {joint}
        while joint in leader and leader[joint] not in seen:
            joint = leader[joint]
            seen.add(joint)
        return joint

    group = top(name)
    return [j.get("name") for j in root.findall("joint") if top(j.get("name")) == group]


def parse_urdf(
    source: RobotSource, lock: tuple[str, ...] = ()
) -> tuple[str, list[JointInfo], dict[str, float]]:
    """Read the URDF, check it, and return Pinocchio-ready XML, the joints and the locked ones.

    Continuous joints become revolute joints with infinite limits, so that each has one
    coordinate (``nq == nv``). Movable joints whose names match a pattern of ``lock``
    (``fnmatch``) are returned as ``{name: value}`` (:func:`lock_value`), for Pinocchio's
    reduced model, and not in the joint list.
    """
    where = f"URDF {source.label}"
    root = _robot_element(source.text, where)
    links = {link.get("name") for link in root.findall("link")}
    if not links:
        raise RobotError(where, "no <link> elements")
    for link in root.findall("link"):
        _check_inertial(where, link)
    problems = [p for j in root.findall("joint") if (p := _limit_problem(j))]
    if problems:  # every joint whose limits are wrong, not the first only
        raise RobotError(where, "; ".join(problems))
    joints: list[JointInfo] = []
    locked: dict[str, float] = {}
    for joint in root.findall("joint"):
        if _check_joint(joint, links, where) == "fixed":
            continue
        name = joint.get("name", "?")
        if any(fnmatch.fnmatchcase(name, pattern) for pattern in lock):
            locked.update([_locked(joint, links, where)])
            continue
        if joint.find("mimic") is not None:
            raise _mimic_refusal(root, joint, where)
        joints.append(_joint_info(joint, where))
    if not joints:
        raise RobotError(where, "no movable joints")
    return ET.tostring(root, encoding="unicode"), joints, locked


def _robot_element(text: str, where: str) -> ET.Element:
    """The ``<robot>`` element of a URDF's text; no XML entities."""
    raw = text.encode("utf-8")
    if b"<!ENTITY" in raw:
        raise RobotError(where, "XML entities are not allowed in a URDF; expand them by hand")
    try:
        root = ET.fromstring(raw)
    except ET.ParseError as exc:
        raise RobotError(where, f"not well-formed XML ({exc})") from exc
    if root.tag != "robot":
        raise RobotError(where, f"the root element is <{root.tag}>, expected <robot>")
    return root


def _check_joint(joint: ET.Element, links: set[str], where: str) -> str:
    """A joint's type, refused where armrl does not support it or a link it names is missing."""
    name, kind = joint.get("name", "?"), joint.get("type", "")
    if kind not in SUPPORTED_JOINTS:
        raise RobotError(
            where,
            f"joint '{name}' has type '{kind}'; armrl supports fixed-base chains of "
            f"{', '.join(SUPPORTED_JOINTS)} joints",
            joint=name,
        )
    for tag in ("parent", "child"):
        el = joint.find(tag)
        link = el.get("link") if el is not None else None
        if link not in links:
            raise RobotError(
                where, f"joint '{name}' names {tag} link '{link}', not defined", joint=name
            )
    return kind


def _mimic_refusal(root: ET.Element, joint: ET.Element, where: str) -> RobotError:
    """The one line for a joint that mimics another and is not locked."""
    name = joint.get("name", "?")
    coupled = json.dumps(mimic_group(root, name))
    return RobotError(
        where,
        f"joint '{name}' mimics joint '{joint.find('mimic').get('joint')}'; armrl does not "
        f"model coupled joints: lock every joint of the coupling (scenario key lock = "
        f"{coupled}, or load_robot(..., lock={coupled}))",
        joint=name,
    )


def _locked(joint: ET.Element, links: set[str], where: str) -> tuple[str, float]:
    """A locked joint's name and value (:func:`lock_value`), its element made Pinocchio's.

    A joint named as a link is renamed: Pinocchio's reduced model cannot tell their frames apart
    (stack-of-tasks/pinocchio#2313). A continuous one becomes revolute, unbounded.
    """
    name = joint.get("name", "?")
    if name in links:
        name = f"{name} (locked joint)"
        joint.set("name", name)
    value = lock_value(joint, where)
    if joint.get("type") == "continuous":
        joint.set("type", "revolute")
        joint.append(ET.Element("limit", lower="-1e30", upper="1e30", effort="inf",
                                velocity="inf"))  # fmt: skip
    return name, value


def _joint_info(joint: ET.Element, where: str) -> JointInfo:
    """A movable joint's limits and friction; a continuous one made revolute, unbounded."""
    name, kind = joint.get("name", "?"), joint.get("type", "")
    limit, dyn = joint.find("limit"), joint.find("dynamics")

    def attr(el, key, default):
        try:
            return float(el.get(key, default)) if el is not None else float(default)
        except ValueError as exc:
            raise RobotError(
                where, f"joint '{name}': {key}='{el.get(key)}' is not a number", joint=name
            ) from exc

    lower, upper = attr(limit, "lower", "-inf"), attr(limit, "upper", "inf")
    if kind == "continuous":
        lower, upper = -np.inf, np.inf
        joint.set("type", "revolute")
        if limit is None:
            limit = ET.SubElement(joint, "limit", effort="inf", velocity="inf")
        limit.set("lower", "-1e30")
        limit.set("upper", "1e30")
    return JointInfo(
        name=name,
        kind=kind,
        lower=lower,
        upper=upper,
        effort=attr(limit, "effort", "inf"),
        velocity=attr(limit, "velocity", "inf"),
        damping=attr(dyn, "damping", 0.0),
        friction=attr(dyn, "friction", 0.0),
    )


def _check_inertial(where: str, link: ET.Element) -> None:
    inertial = link.find("inertial")
    if inertial is None:
        return
    name = link.get("name")
    mass = inertial.find("mass")
    try:
        m = float(mass.get("value")) if mass is not None else 0.0
        inertia = inertial.find("inertia")
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        i = {k: float(inertia.get(k, 0.0)) for k in keys} if inertia is not None else None
    except (TypeError, ValueError) as exc:
        raise RobotError(where, f"link '{name}': inertial values are not numbers") from exc
    if m < 0.0:  # zero is fine: frames, flanges and welded bases carry none (as in Pinocchio)
        raise RobotError(where, f"link '{name}' has mass {m:g}; a mass must be >= 0")
    if i is not None:
        inertia_matrix = np.array(
            [
                [i["ixx"], i["ixy"], i["ixz"]],
                [i["ixy"], i["iyy"], i["iyz"]],
                [i["ixz"], i["iyz"], i["izz"]],
            ]
        )
        if np.linalg.eigvalsh(inertia_matrix).min() < 0.0:
            raise RobotError(
                where, f"link '{name}' has an inertia tensor that is not positive semi-definite"
            )


def _limit_problem(joint: ET.Element) -> str | None:
    """What urdfdom would refuse without naming the cause, or limits in degrees; None if fine.

    A revolute or prismatic joint needs a ``<limit>`` and every ``<limit>`` an ``effort`` and a
    ``velocity`` (urdfdom's rule; Pinocchio then reports only "not a valid URDF model"). A
    revolute limit beyond two turns (:data:`DEGREES_LIKE`) but below :data:`UNBOUNDED_MARK` is
    taken for degrees: URDF angles are radians.
    """
    name, kind = joint.get("name", "?"), joint.get("type", "")
    if kind not in ("revolute", "prismatic", "continuous"):
        return None
    limit = joint.find("limit")
    unit = "N" if kind == "prismatic" else "N m"
    if limit is None:
        if kind == "continuous":
            return None
        return (
            f"joint '{name}' ({kind}) has no <limit>; a {kind} joint needs "
            f'<limit lower=".." upper=".." effort=".." velocity=".."/> (effort in {unit})'
        )
    missing = [key for key in ("effort", "velocity") if limit.get(key) is None]
    if missing:
        what = " and ".join(missing)
        return (
            f"joint '{name}': its limit has no {what}; URDF requires "
            + ("it" if len(missing) == 1 else "them")
            + ": add "
            + " ".join(f'{key}=".."' for key in missing)
            + " to its <limit>"
            + (
                f' (effort in {unit}; effort="0" where it is not known)'
                if "effort" in missing
                else ""
            )
        )
    if kind != "revolute":
        return None
    try:
        lo, hi = (float(limit.get(k, "0")) for k in ("lower", "upper"))
    except ValueError:
        return None  # said where the limits are read
    if DEGREES_LIKE < max(abs(lo), abs(hi)) < UNBOUNDED_MARK:
        return (
            f"joint '{name}' has limits [{lo:g}, {hi:g}], more than two turns: they look like "
            f"degrees; URDF angles are in radians ([{np.radians(lo):.4g}, "
            f"{np.radians(hi):.4g}] rad), or make the joint continuous"
        )
    return None
