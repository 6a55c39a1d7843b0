"""Robot models: a URDF (or an example-robot-data name) turned into Pinocchio dynamics.

The plant of the paper's eq. (1), ``M(q) q̈ + C(q, q̇) q̇ + G(q) + F(q̇) + d = τ``, with
``M`` from CRBA, ``C`` in Christoffel form (so ``Ṁ = C + Cᵀ``), ``G`` the generalized gravity and
``F(q̇) = damping ⊙ q̇ + friction ⊙ sign(q̇)`` from each joint's ``<dynamics>`` tag. Pinocchio
parses the URDF and locks joints (``buildReducedModel``); :mod:`armrl.robot.urdf` checks it first.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from armrl.core.errors import RobotError
from armrl.robot.kinematics import Kinematics
from armrl.robot.mjcf import check_agreement, pinocchio_model, read_mjcf
from armrl.robot.model_urdf import model_urdf
from armrl.robot.source import RobotSource, resolve_robot
from armrl.robot.units import JointUnits, joint_units
from armrl.robot.urdf import JointInfo, parse_urdf


class Robot:
    """A fixed-base manipulator: Pinocchio model, data and joint information.

    All vectors are in joint order (``names``), of length ``n = nq = nv``.
    """

    def __init__(self, model: pin.Model, joints: list[JointInfo], source: RobotSource, xml: str,
                 locked: dict[str, float] | None = None):  # fmt: skip
        self.model = model
        self.locked = dict(locked or {})  # the URDF's joints held fixed: name → value [rad or m]
        self.data = model.createData()
        self.joints = tuple(joints)
        self.source = source
        self.xml = xml
        self.damping = np.array([j.damping for j in joints])
        self.friction_coulomb = np.array([j.friction for j in joints])
        self.kinematics = Kinematics(model, f"{source.format.upper()} {source.label}")

    @classmethod
    def from_model(cls, model: pin.Model, name: str = "model", armature=None) -> Robot:
        """A robot from a Pinocchio model built in memory (its joints, bodies, limits).

        The model is written as URDF (:func:`armrl.robot.model_urdf.model_urdf`: revolute and
        prismatic joints, each body's inertia, the limits, damping and friction Pinocchio
        holds; a limit Pinocchio leaves at its default is none) and loaded from that text as
        :func:`load_robot` loads any URDF, with the same checks; so the scenario written
        beside a run's results holds the robot. A model's own frames (``addFrame``) are not
        kept: the frames are the joints' links.

        Args:
            model: the Pinocchio model (one coordinate per joint).
            name: the robot's name.
            armature: as :func:`load_robot`'s; None: the model's ``armature``.

        Raises:
            RobotError: ``model`` not a ``pinocchio.Model``, a joint of more than one
                coordinate, or a model :func:`load_robot` refuses.
        """
        if not isinstance(model, pin.Model):
            raise RobotError("Robot.from_model", f"model must be a pinocchio.Model, got "
                             f"{type(model).__name__} {model!r:.80}; build one with "
                             "pinocchio (pin.Model(), addJoint, appendBodyToJoint), or load a "
                             "URDF with armrl.load_robot", argument="model")  # fmt: skip
        armature = np.array(model.armature, float) if armature is None else armature
        return load_robot(model_urdf(model, name), armature=armature)

    @property
    def frames(self) -> tuple[str, ...]:
        """The names of the robot's frames (its links and their fixed children)."""
        return self.kinematics.frames

    @property
    def tool_frame(self) -> str:
        """The default frame of a tool (:attr:`armrl.robot.kinematics.Kinematics.tool_frame`)."""
        return self.kinematics.tool_frame

    def frame_pose(self, q: np.ndarray, frame: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Position ``(3,)`` [m] and rotation ``(3, 3)`` of ``frame`` (the tool's) at ``q``."""
        return self.kinematics.frame_pose(q, frame or self.tool_frame)

    def frame_jacobian(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """Jacobian ``(6, n)`` of ``frame`` (the tool's) at ``q``, linear rows first, base axes."""
        return self.kinematics.frame_jacobian(q, frame or self.tool_frame)

    @property
    def armature(self) -> np.ndarray:
        """Rotor inertia on each joint ``(n,)`` [kg m² or kg] (Pinocchio's ``model.armature``)."""
        return np.asarray(self.model.armature, float).copy()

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
    def units(self) -> tuple[JointUnits, ...]:
        """Each joint's units (:class:`armrl.robot.units.JointUnits`), in coordinate order.

        ``units[i].position`` is ``"rad"`` or ``"m"``, ``.velocity`` ``"rad/s"``/``"m/s"``,
        ``.effort`` ``"N m"``/``"N"``, ``.damping`` ``"N m s/rad"``/``"N s/m"``.
        """
        return tuple(joint_units(j.kind) for j in self.joints)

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

    @property
    def velocity_limit(self) -> np.ndarray:
        """Velocity limits ``(n,)`` [rad/s or m/s]: the URDF's ``<limit velocity>``.

        The values Pinocchio reads into ``model.velocityLimit``; ``inf`` where the file states
        none (an MJCF, unless it states one) or 0, read as "not stated", like the effort.
        """
        velocity = np.array([j.velocity for j in self.joints])
        return np.where(velocity > 0, velocity, np.inf)

    @property
    def effort_not_stated(self) -> tuple[str, ...]:
        """The names of the joints whose URDF effort is 0, read as "not stated" (no limit)."""
        return tuple(j.name for j in self.joints if not j.effort > 0)

    def notes(self) -> list[str]:
        """What armrl assumed of the URDF that a report should say (one line each)."""
        notes = []
        names = self.effort_not_stated
        if names:
            quoted = ", ".join(f"'{n}'" for n in names)
            said = (
                "no actuatorfrcrange and no actuator range in the MJCF"
                if self.source.format == "mjcf"
                else 'effort="0" in the URDF read as not stated'
            )
            notes.append(
                f"{said} (no effort limit) for joint(s) {quoted}: "
                "nothing is clipped there and effort fractions use the joint's gravity load"
            )
        slow = [j.name for j in self.joints if j.velocity == 0]  # an MJCF states none: inf
        if slow:
            quoted = ", ".join(f"'{n}'" for n in slow)
            notes.append(
                f'velocity="0" in the URDF read as not stated (no velocity limit) for joint(s) '
                f"{quoted}"
            )
        return notes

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

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """``M(q) q̈ + C(q, q̇) q̇ + G(q)`` ``(n,)`` [N m or N], the armature in ``M`` (RNEA).

        Without the friction (:meth:`friction`).
        """
        return pin.rnea(self.model, self.data, q, dq, ddq).copy()

    def friction(self, dq: np.ndarray) -> np.ndarray:
        """Joint friction ``F(q̇) = damping ⊙ q̇ + friction ⊙ sign(q̇)``, ``(n,)``."""
        return self.damping * dq + self.friction_coulomb * np.sign(dq)

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint acceleration ``q̈`` under torque ``tau`` (friction included), ``(n,)``."""
        return pin.aba(self.model, self.data, q, dq, tau - self.friction(dq)).copy()

    def copy(self) -> Robot:
        """A copy with its own Pinocchio model and data (the plant's, which a fault may change)."""
        return Robot(self.model.copy(), list(self.joints), self.source, self.xml, self.locked)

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
        return Robot(model, list(self.joints), self.source, self.xml, self.locked)


def joint_ranges(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)`` of each joint ``(n,)``; an unbounded one's is ``±`` its half range.

    That is its units' ``unbounded_half_range``: π rad, 0.6 m (:mod:`armrl.robot.units`).
    """
    lo, hi = robot.lower.copy(), robot.upper.copy()
    unbounded = ~np.isfinite(lo) | ~np.isfinite(hi) | (hi <= lo)
    half = np.array([u.unbounded_half_range for u in robot.units])
    lo[unbounded], hi[unbounded] = -half[unbounded], half[unbounded]
    return lo, hi


def load_robot(
    path_or_name: str | Path,
    lock: tuple[str, ...] | list[str] = (),
    package_dirs=(),
    armature=None,
) -> Robot:
    """Load a robot from a name, a URDF, xacro or MJCF file, or URDF or MJCF text.

    Args:
        path_or_name: ``paper_arm`` or an example-robot-data name (``panda``, ``ur5``, ...,
            :data:`armrl.robot.source.EXAMPLE_ROBOTS`), a URDF file, a xacro file followed by
            its arguments (``"arm.urdf.xacro prefix:=left_"``), an MJCF file (root element
            ``<mujoco>``; :mod:`armrl.robot.mjcf`), or the URDF or MJCF itself (text that starts
            with ``<``; an MJCF text's includes and assets are found from the current folder).
        lock: ``fnmatch`` patterns of joints to lock (fixed at 0, or at the limit nearest it),
            e.g. ``["*finger*"]`` for a gripper that should not move.
        package_dirs: folders holding the packages that ``package://`` URIs name (besides the
            robot's own folders, ``ROS_PACKAGE_PATH`` and ``AMENT_PREFIX_PATH``).
        armature: rotor inertia reflected through each joint's gear [kg m² or kg], one number
            for every joint or ``(n,)`` (None: the source's, 0 for a URDF). It adds to
            ``M(q)``'s diagonal (Pinocchio's ``model.armature``, MuJoCo's ``dof_armature``).

    Raises:
        RobotError: missing or malformed URDF, or a joint armrl does not support.
    """
    source = resolve_robot(path_or_name, package_dirs)
    where = f"{source.format.upper()} {source.label}"
    if source.format == "mjcf":
        xml, joints, locked, gravity = read_mjcf(source, tuple(lock))
        full = pinocchio_model(xml, where, gravity)
    else:
        xml, joints, locked = parse_urdf(source, tuple(lock))
        full = None
    try:
        model = pin.buildModelFromXML(xml) if full is None else full
        unread = [name for name in locked if not model.existJointName(name)]
        if unread:
            raise RobotError(where, f"Pinocchio's parse has no joint {unread[0]!r} to lock")
        if locked:  # held at their values, the bodies they carry merged into their parents
            model = pin.buildReducedModel(model, *lock_configuration(model, locked))
    except (RuntimeError, ValueError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RobotError(where, f"Pinocchio cannot build it ({first})") from exc
    if model.nq != model.nv or model.nv != len(joints):
        raise RobotError(where, f"expected one coordinate per joint, got nq={model.nq}")
    order = [model.names[i] for i in range(1, model.njoints)]
    by_name = {j.name: j for j in joints}
    if set(order) != set(by_name):
        raise RobotError(where, f"Pinocchio reads the joints {order}, expected {list(by_name)}")
    joints = [by_name[name] for name in order]
    if source.format == "mjcf":  # MuJoCo's reading of the armature is the one both engines use
        model.armature = np.array([j.armature for j in joints])
    if armature is not None:  # the scenario's (or caller's) replaces the file's
        model.armature[:] = _armature(armature, model.nv, source.label)
    robot = Robot(model, joints, source, xml, locked)
    _check_mass_matrix(robot)
    if source.format == "mjcf":
        lo, hi = joint_ranges(robot)
        check_agreement(robot, np.random.default_rng(0).uniform(lo, hi, size=(8, robot.nq)))
    return robot


def lock_configuration(model: pin.Model, locked: dict[str, float]) -> tuple[list[int], np.ndarray]:
    """The joint ids of ``locked`` in the full ``model`` and the configuration that holds them.

    Each locked joint is at its value (a ball joint at its neutral pose), the others at neutral.
    """
    ids = [model.getJointId(name) for name in locked]
    q_lock = pin.neutral(model)
    for jid, value in zip(ids, locked.values(), strict=True):
        if model.joints[jid].nq == 1:
            q_lock[model.joints[jid].idx_q] = value
    return ids, q_lock


def _armature(value, n: int, label: str) -> np.ndarray:
    """The armature ``(n,)`` [kg m²] from one number or a list; refused in one line if wrong."""
    arr = np.asarray(value, float) if not isinstance(value, bool) else np.array(np.nan)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise RobotError(label, f"armature must be one number >= 0 or {n} of them (one per "
                         f"moving joint), got {value!r}", argument="armature")  # fmt: skip
    return arr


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
            where = f"{robot.source.format.upper()} {robot.source.label}"
            raise RobotError(
                where,
                f"joint '{joint}' moves no mass (M(q) is singular at "
                f"q = {np.round(q, 3).tolist()}); give the links it moves a positive mass or "
                "inertia, or lock it (scenario key lock, or load_robot(..., lock=[...]))",
                joint=joint,
            )
