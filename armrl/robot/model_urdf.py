"""A Pinocchio model built in memory, written as the URDF that Pinocchio reads back as it.

Each joint of the model becomes a URDF joint (revolute or prismatic about its axis; revolute
without finite limits becomes continuous) with its placement, limits (an effort or velocity
limit Pinocchio leaves at its default is written ``0``, armrl's "not stated"), damping and
friction, and
the body it carries a link with its inertia at its centre of mass. The first link is the base
(the model's universe). What a URDF cannot hold is refused in one line: a joint with other than
one coordinate (a ball, a free flyer, a continuous joint of two coordinates, a composite).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

from armrl.core.errors import RobotError

#: Pinocchio's joint models by short name: the URDF type and the axis (None: the model's own).
JOINT_TYPES = {
    "JointModelRX": ("revolute", (1.0, 0.0, 0.0)),
    "JointModelRY": ("revolute", (0.0, 1.0, 0.0)),
    "JointModelRZ": ("revolute", (0.0, 0.0, 1.0)),
    "JointModelRevoluteUnaligned": ("revolute", None),
    "JointModelPX": ("prismatic", (1.0, 0.0, 0.0)),
    "JointModelPY": ("prismatic", (0.0, 1.0, 0.0)),
    "JointModelPZ": ("prismatic", (0.0, 0.0, 1.0)),
    "JointModelPrismaticUnaligned": ("prismatic", None),
}
#: The URDF's ``<inertia>`` attributes and their entries of the tensor.
INERTIA_KEYS = {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1), "iyz": (1, 2),
                "izz": (2, 2)}  # fmt: skip
#: Beyond this a limit is taken as none (Pinocchio's default is the largest float).
NO_LIMIT = 1e29


def _number(value) -> str:
    return repr(float(value))


def _numbers(values) -> str:
    return " ".join(_number(v) for v in values)


def _joint_type(model: pin.Model, i: int, name: str) -> tuple[str, np.ndarray]:
    """The URDF type and the unit axis ``(3,)`` of joint ``i``, or one line refusing it."""
    joint = model.joints[i]
    known = JOINT_TYPES.get(joint.shortname())
    if known is None:
        raise RobotError(
            "Pinocchio model",
            f"joint '{name}' is a {joint.shortname()}, which armrl does not support; build the "
            "arm of revolute and prismatic joints (one coordinate each)",
            joint=name,
        )
    kind, axis = known
    return kind, np.array(axis if axis is not None else joint.extract().axis, float)


def _link(root: ET.Element, name: str, inertia: pin.Inertia | None) -> None:
    """A ``<link>`` with ``inertia`` at its centre of mass (none for a massless base)."""
    link = ET.SubElement(root, "link", name=name)
    if inertia is None or inertia.mass <= 0.0:
        return
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz=_numbers(inertia.lever), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=_number(inertia.mass))
    tensor = {k: _number(inertia.inertia[r, c]) for k, (r, c) in INERTIA_KEYS.items()}
    ET.SubElement(inertial, "inertia", **tensor)


def _stated(value: float) -> bool:
    return bool(np.isfinite(value)) and abs(value) <= NO_LIMIT


def _rate(value: float) -> str:
    """An effort or velocity limit; ``"0"`` (armrl's "not stated") where Pinocchio has none."""
    return _number(value) if _stated(value) else "0"


def _joint(root: ET.Element, model: pin.Model, i: int, links: list[str]) -> None:
    """The URDF ``<joint>`` of the model's joint ``i``, from link ``links[parent]``."""
    name = model.names[i]
    kind, axis = _joint_type(model, i, name)
    iq, iv = model.joints[i].idx_q, model.joints[i].idx_v
    lower, upper = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
    bounded = _stated(lower) and _stated(upper)
    if kind == "revolute" and not bounded:
        kind = "continuous"
    joint = ET.SubElement(root, "joint", name=name, type=kind)
    placement = model.jointPlacements[i]
    ET.SubElement(joint, "origin", xyz=_numbers(placement.translation),
                  rpy=_numbers(pin.rpy.matrixToRpy(placement.rotation)))  # fmt: skip
    ET.SubElement(joint, "parent", link=links[model.parents[i]])
    ET.SubElement(joint, "child", link=links[i])
    ET.SubElement(joint, "axis", xyz=_numbers(axis))
    limit = {"effort": _rate(model.effortLimit[iv]), "velocity": _rate(model.velocityLimit[iv])}
    if bounded:
        limit.update(lower=_number(lower), upper=_number(upper))
    ET.SubElement(joint, "limit", **limit)
    ET.SubElement(joint, "dynamics", damping=_number(model.damping[iv]),
                  friction=_number(model.friction[iv]))  # fmt: skip


def model_urdf(model: pin.Model, name: str = "model") -> str:
    """The URDF text of ``model`` (the robot ``name``); Pinocchio reads it back as ``model``.

    Raises:
        RobotError: a joint a URDF of armrl's cannot hold.
    """
    if model.njoints < 2:
        raise RobotError("Pinocchio model", "it has no joints; add the arm's joints to it")
    root = ET.Element("robot", name=name)
    links = ["base_link", *(f"{model.names[i]}_link" for i in range(1, model.njoints))]
    _link(root, links[0], None)
    for i in range(1, model.njoints):
        _link(root, links[i], model.inertias[i])
        _joint(root, model, i, links)
    return ET.tostring(root, encoding="unicode")
