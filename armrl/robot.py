"""Robot models: a URDF (or an example-robot-data name) turned into Pinocchio dynamics.

The plant of the paper's eq. (1), ``M(q) q̈ + C(q, q̇) q̇ + G(q) + F(q̇) + d = τ``, with
``M`` from CRBA, ``C`` in Christoffel form (so ``Ṁ = C + Cᵀ``), ``G`` the generalized gravity and
``F(q̇) = damping ⊙ q̇ + friction ⊙ sign(q̇)`` from each joint's ``<dynamics>`` tag.
"""

from __future__ import annotations

import fnmatch
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from armrl.errors import RobotError

SUPPORTED_JOINTS = ("revolute", "continuous", "prismatic", "fixed")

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
    """Where a robot came from: its URDF and the folders its ``package://`` meshes resolve in."""

    urdf: Path
    package_dirs: tuple[Path, ...]


def resolve_robot(path_or_name: str | Path) -> RobotSource:
    """Find the URDF for a path or an example-robot-data name.

    Raises:
        RobotError: the file does not exist, or the name is not known.
    """
    text = str(path_or_name)
    if text == "paper_arm":
        return RobotSource(PAPER_ARM, (PAPER_ARM.parent,))
    if text in EXAMPLE_ROBOTS:
        share = example_robot_data_share()
        if share is None:
            raise RobotError(
                f"robot '{text}': example-robot-data is not installed; "
                "run `pip install example-robot-data`"
            )
        folder, rel = EXAMPLE_ROBOTS[text]
        return RobotSource(share / "example-robot-data" / "robots" / folder / rel, (share,))
    path = Path(text)
    if not path.is_file():
        names = ", ".join(["paper_arm", *EXAMPLE_ROBOTS])
        raise RobotError(f"robot '{text}': no such URDF file, and not a known robot name ({names})")
    return RobotSource(path, (path.parent,))


@dataclass(frozen=True)
class JointInfo:
    """One actuated joint: its URDF name, type and limits (``inf`` where the URDF gives none)."""

    name: str
    kind: str
    lower: float  # [rad] or [m]
    upper: float  # [rad] or [m]
    effort: float  # [N m] or [N]
    velocity: float  # [rad/s] or [m/s]
    damping: float  # [N m s/rad] or [N s/m]
    friction: float  # [N m] or [N]


def _lock(joint: ET.Element, where: str) -> None:
    """Make a movable joint fixed, at 0 or at the limit nearest to it."""
    name = joint.get("name", "?")
    limit = joint.find("limit")
    value = 0.0
    if limit is not None and joint.get("type") != "continuous":
        try:
            lo, hi = float(limit.get("lower", "-inf")), float(limit.get("upper", "inf"))
        except ValueError as exc:
            raise RobotError(f"{where}: joint '{name}': its limits are not numbers") from exc
        value = min(max(0.0, lo), hi)
    if value != 0.0:
        axis_el = joint.find("axis")
        axis = np.array(
            [
                float(x)
                for x in (axis_el.get("xyz", "1 0 0") if axis_el is not None else "1 0 0").split()
            ]
        )
        axis = axis / np.linalg.norm(axis)
        origin = joint.find("origin")
        if origin is None:
            origin = ET.SubElement(joint, "origin")
        xyz = np.array([float(x) for x in origin.get("xyz", "0 0 0").split()])
        rpy = np.array([float(x) for x in origin.get("rpy", "0 0 0").split()])
        rot = pin.rpy.rpyToMatrix(*rpy)
        if joint.get("type") == "prismatic":
            xyz = xyz + rot @ (value * axis)
        else:
            rot = rot @ pin.exp3(value * axis)
        origin.set("xyz", " ".join(f"{v:.17g}" for v in xyz))
        origin.set("rpy", " ".join(f"{v:.17g}" for v in pin.rpy.matrixToRpy(rot)))
    joint.set("type", "fixed")


def _parse_urdf(source: RobotSource, lock: tuple[str, ...] = ()) -> tuple[str, list[JointInfo]]:
    """Read the URDF, check its joints, and return Pinocchio-ready XML and the joint list.

    Continuous joints become revolute joints with infinite limits, so that each has one
    coordinate (``nq == nv``). Movable joints whose names match a pattern of ``lock``
    (``fnmatch``) become fixed joints at 0, or at the limit nearest to 0.
    """
    where = f"URDF {source.urdf}"
    try:
        raw = source.urdf.read_bytes()
    except OSError as exc:
        raise RobotError(f"{where}: cannot be read ({exc.strerror})") from exc
    if b"<!ENTITY" in raw:
        raise RobotError(f"{where}: XML entities are not allowed in a URDF; expand them by hand")
    try:
        root = ET.fromstring(raw)
    except ET.ParseError as exc:
        raise RobotError(f"{where}: not well-formed XML ({exc})") from exc
    if root.tag != "robot":
        raise RobotError(f"{where}: the root element is <{root.tag}>, expected <robot>")
    links = {link.get("name") for link in root.findall("link")}
    if not links:
        raise RobotError(f"{where}: no <link> elements")
    for link in root.findall("link"):
        _check_inertial(where, link)
    joints: list[JointInfo] = []
    for joint in root.findall("joint"):
        name = joint.get("name", "?")
        kind = joint.get("type", "")
        if kind not in SUPPORTED_JOINTS:
            raise RobotError(
                f"{where}: joint '{name}' has type '{kind}'; armrl supports fixed-base chains of "
                f"{', '.join(SUPPORTED_JOINTS)} joints"
            )
        for tag in ("parent", "child"):
            el = joint.find(tag)
            link = el.get("link") if el is not None else None
            if link not in links:
                raise RobotError(f"{where}: joint '{name}' names {tag} link '{link}', not defined")
        if kind == "fixed":
            continue
        if any(fnmatch.fnmatchcase(name, pattern) for pattern in lock):
            _lock(joint, where)
            continue
        limit = joint.find("limit")
        dyn = joint.find("dynamics")

        def attr(el, key, default, joint_name=name):
            try:
                return float(el.get(key, default)) if el is not None else float(default)
            except ValueError as exc:
                raise RobotError(
                    f"{where}: joint '{joint_name}': {key}='{el.get(key)}' is not a number"
                ) from exc

        lower, upper = attr(limit, "lower", "-inf"), attr(limit, "upper", "inf")
        if kind == "continuous":
            lower, upper = -np.inf, np.inf
            joint.set("type", "revolute")
            if limit is None:
                limit = ET.SubElement(joint, "limit", effort="inf", velocity="inf")
            limit.set("lower", "-1e30")
            limit.set("upper", "1e30")
        joints.append(
            JointInfo(
                name=name,
                kind=kind,
                lower=lower,
                upper=upper,
                effort=attr(limit, "effort", "inf"),
                velocity=attr(limit, "velocity", "inf"),
                damping=attr(dyn, "damping", 0.0),
                friction=attr(dyn, "friction", 0.0),
            )
        )
    if not joints:
        raise RobotError(f"{where}: no movable joints")
    return ET.tostring(root, encoding="unicode"), joints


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
        raise RobotError(f"{where}: link '{name}': inertial values are not numbers") from exc
    if m < 0.0:  # zero is fine: frames, flanges and welded bases carry none (as in Pinocchio)
        raise RobotError(f"{where}: link '{name}' has mass {m:g}; a mass must be >= 0")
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
                f"{where}: link '{name}' has an inertia tensor that is not positive semi-definite"
            )


class Robot:
    """A fixed-base manipulator: Pinocchio model, data and joint information.

    All vectors are in joint order (``names``), of length ``n = nq = nv``.
    """

    def __init__(self, model: pin.Model, joints: list[JointInfo], source: RobotSource, xml: str):
        self.model = model
        self.data = model.createData()
        self.joints = tuple(joints)
        self.source = source
        self.xml = xml
        self.damping = np.array([j.damping for j in joints])
        self.friction_coulomb = np.array([j.friction for j in joints])

    @property
    def name(self) -> str:
        """The URDF's robot name."""
        return self.model.name

    @property
    def nq(self) -> int:
        """Number of configuration coordinates."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Number of velocity coordinates (equal to ``nq``)."""
        return self.model.nv

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the actuated joints, in coordinate order."""
        return tuple(j.name for j in self.joints)

    @property
    def lower(self) -> np.ndarray:
        """Lower position limits ``(n,)`` [rad or m]; ``-inf`` for continuous joints."""
        return np.array([j.lower for j in self.joints])

    @property
    def upper(self) -> np.ndarray:
        """Upper position limits ``(n,)`` [rad or m]; ``inf`` for continuous joints."""
        return np.array([j.upper for j in self.joints])

    @property
    def effort(self) -> np.ndarray:
        """Effort limits ``(n,)`` [N m or N].

        ``inf`` where the URDF states none, or 0, which URDFs use for "not stated" (the double
        pendulum of example-robot-data).
        """
        effort = np.array([j.effort for j in self.joints])
        return np.where(effort > 0, effort, np.inf)

    def effort_scale(self, samples: int = 64) -> np.ndarray:
        """What "a fraction of the effort" refers to, ``(n,)`` [N m or N].

        The effort limit, or where none is stated the largest gravity torque of the joint over
        its range.
        """
        effort = self.effort
        if np.all(np.isfinite(effort)):
            return effort
        lo, hi = joint_ranges(self)
        configs = np.random.default_rng(0).uniform(lo, hi, size=(samples, self.nv))
        gravity = np.max([np.abs(self.gravity(q)) for q in configs], axis=0)
        return np.where(np.isfinite(effort), effort, gravity)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia ``M(q)``, ``(n, n)``, symmetric positive definite."""
        return pin.crba(self.model, self.data, q).copy()

    def mass_matrix_inverse(self, q: np.ndarray) -> np.ndarray:
        """``M(q)⁻¹``, ``(n, n)`` (Pinocchio's ``computeMinverse``)."""
        return pin.computeMinverse(self.model, self.data, q).copy()

    def coriolis_matrix(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Coriolis matrix ``C(q, q̇)``, ``(n, n)``, Christoffel form (``Ṁ - 2C`` skew)."""
        return pin.computeCoriolisMatrix(self.model, self.data, q, dq).copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Generalized gravity ``G(q)``, ``(n,)`` [N m or N]."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def friction(self, dq: np.ndarray) -> np.ndarray:
        """Joint friction ``F(q̇) = damping ⊙ q̇ + friction ⊙ sign(q̇)``, ``(n,)``."""
        return self.damping * dq + self.friction_coulomb * np.sign(dq)

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint acceleration ``q̈`` under torque ``tau`` (friction included), ``(n,)``."""
        return pin.aba(self.model, self.data, q, dq, tau - self.friction(dq)).copy()

    def scaled(self, mass_scale: float = 1.0, inertia_scale: float = 1.0) -> Robot:
        """A copy whose link masses and rotational inertias are scaled (a model error)."""
        model = self.model.copy()
        for k in range(1, len(model.inertias)):
            inertia = model.inertias[k]
            model.inertias[k] = pin.Inertia(
                inertia.mass * mass_scale,
                inertia.lever.copy(),
                inertia.inertia * inertia_scale,
            )
        return Robot(model, list(self.joints), self.source, self.xml)


def joint_ranges(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)`` of each joint, with unbounded ones taken as ``[-π, π]``, ``(n,)``."""
    lo, hi = robot.lower.copy(), robot.upper.copy()
    unbounded = ~np.isfinite(lo) | ~np.isfinite(hi) | (hi <= lo)
    lo[unbounded], hi[unbounded] = -np.pi, np.pi
    return lo, hi


def load_robot(path_or_name: str | Path, lock: tuple[str, ...] | list[str] = ()) -> Robot:
    """Load a robot from a URDF path or an example-robot-data name (``panda``, ``ur5``, ...).

    Args:
        path_or_name: a URDF file, or a name of :data:`EXAMPLE_ROBOTS` or ``paper_arm``.
        lock: ``fnmatch`` patterns of joints to lock (fixed at 0, or at the limit nearest it),
            e.g. ``["*finger*"]`` for a gripper that should not move.

    Raises:
        RobotError: missing or malformed URDF, or a joint armrl does not support.
    """
    source = resolve_robot(path_or_name)
    xml, joints = _parse_urdf(source, tuple(lock))
    try:
        model = pin.buildModelFromXML(xml)
    except (RuntimeError, ValueError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RobotError(f"URDF {source.urdf}: Pinocchio cannot build it ({first})") from exc
    if model.nq != model.nv or model.nv != len(joints):
        raise RobotError(
            f"URDF {source.urdf}: expected one coordinate per joint, got nq={model.nq}"
        )
    order = [model.names[i] for i in range(1, model.njoints)]
    by_name = {j.name: j for j in joints}
    robot = Robot(model, [by_name[name] for name in order], source, xml)
    _check_mass_matrix(robot)
    return robot


def _check_mass_matrix(robot: Robot, samples: int = 8) -> None:
    """Refuse a robot whose ``M(q)`` is singular: a moving joint that moves no mass.

    Checked at ``q = 0`` (clipped to the limits) and at ``samples`` configurations drawn in the
    joint ranges (unbounded joints: ±π). The joint named is the one the null direction of
    ``M`` moves most.
    """
    lo, hi = joint_ranges(robot)
    configs = [np.clip(np.zeros(robot.nq), robot.lower, robot.upper)]
    configs += list(np.random.default_rng(0).uniform(lo, hi, size=(samples, robot.nq)))
    for q in configs:
        lam, vec = np.linalg.eigh(robot.mass_matrix(q))
        if lam[0] <= 1e-12 * max(1.0, lam[-1]):
            joint = robot.joint_names[int(np.argmax(np.abs(vec[:, 0])))]
            raise RobotError(
                f"URDF {robot.source.urdf}: joint '{joint}' moves no mass (M(q) is singular at "
                f"q = {np.round(q, 3).tolist()}); give the links it moves a positive mass or "
                "inertia, or lock it (scenario key lock, or load_robot(..., lock=[...]))"
            )
