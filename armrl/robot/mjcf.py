"""MJCF robots: read as MuJoCo reads them, checked, and given to both engines.

MuJoCo is the authority on what an MJCF file means: it compiles the file (``<include>``,
``<default>`` classes, ``<compiler angle>``, ``meshdir``/``assetdir``), and each joint's range,
damping, friction loss, armature and effort limit are read from its compiled model. The
controller's Pinocchio model comes from Pinocchio's MJCF parser on the same text (includes
expanded, asset folders made absolute), and is checked against MuJoCo's when the robot is loaded:
the joint order, ``M(q)`` and gravity at sampled configurations.

Only fixed-base arms are accepted: a free joint, a ball joint that is not locked, a joint spring,
an equality constraint or a tendon that couples moving joints, an actuator that drives
anything but one joint, or a moving body whose inertia MuJoCo would take from its geoms, is
refused in one line that names it and what to change. What is done to the file's text first is
:mod:`armrl.robot.mjcf_text`'s; MuJoCo's side (the compiled model, the plant's model) is
:mod:`armrl.robot.mujoco_model`'s.
"""

from __future__ import annotations

import fnmatch
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from armrl.core.errors import RobotError
from armrl.robot.mjcf_text import expand, without_geometry
from armrl.robot.mujoco_model import (
    compile_spec,
    dynamics_spec,
    first_line,
    mujoco_module,
    read_spec,
)
from armrl.robot.urdf import DEGREES_LIKE, UNBOUNDED_MARK, JointInfo

#: ``M(q)`` and ``G(q)`` of Pinocchio's parse and MuJoCo's must agree to this, relative.
AGREEMENT_RTOL = 1e-8


def read_mjcf(source, lock: tuple[str, ...] = ()):
    """Read an MJCF robot: its text for both engines, its joints, the locked ones.

    Returns:
        ``(xml, joints, locked, gravity)``: the expanded MJCF, a
        :class:`~armrl.robot.urdf.JointInfo` per moving joint in MuJoCo's order (with its
        armature and where its effort limit came from), ``{name: value}`` of the locked joints,
        and MuJoCo's gravity ``(3,)`` [m/s²].

    Raises:
        RobotError: a malformed or unsupported file, naming what and how to fix it.
    """
    where = f"MJCF {source.label}"
    mujoco = mujoco_module(where)
    base = source.urdf.parent if source.urdf is not None else Path.cwd()
    xml = expand(source.text, base, where)
    check_inertia(xml, where)
    bare = compile_spec(read_spec(mujoco, without_geometry(xml), where), where)  # actuators and all
    names = [mujoco.mj_id2name(bare, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(bare.njnt)]
    for j, name in enumerate(names):
        if not name:
            body = mujoco.mj_id2name(bare, mujoco.mjtObj.mjOBJ_BODY, bare.jnt_bodyid[j])
            raise RobotError(where, f"a joint of body '{body}' has no name; name it")
    locked = {name: _lock_value(bare, j) for j, name in enumerate(names)
              if any(fnmatch.fnmatchcase(name, p) for p in lock)}  # fmt: skip
    _check_structure(mujoco, bare, names, locked, where)
    radian = any(c.get("angle") == "radian" for c in ET.fromstring(xml).iter("compiler"))
    joints = [_joint(mujoco, bare, j, name, where if radian else None)
              for j, name in enumerate(names) if name not in locked]  # fmt: skip
    if not joints:
        raise RobotError(where, "no movable joints")
    gravity_off = bare.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY
    return xml, joints, locked, np.zeros(3) if gravity_off else bare.opt.gravity.copy()


def check_inertia(xml: str, where: str) -> None:
    """Refuse a moving body whose inertia MuJoCo would take from its geoms.

    armrl needs each moving body's ``<inertial>`` stated: its Pinocchio model reads no geometry,
    and its plants need no mesh file.
    """
    root = ET.fromstring(xml)
    from_geoms = any(c.get("inertiafromgeom") == "true" for c in root.findall("compiler"))

    def inside(element: ET.Element, tag: str):  # children, and those of <frame> children
        for child in element:
            if child.tag == tag:
                yield child
            elif child.tag == "frame":
                yield from inside(child, tag)

    def walk(body: ET.Element, moving: bool) -> None:
        moving = moving or any(True for _ in inside(body, "joint")) or (
            any(True for _ in inside(body, "freejoint")))  # fmt: skip
        has_geom = any(True for _ in inside(body, "geom"))
        if moving and has_geom and (from_geoms or body.find("inertial") is None):
            raise RobotError(
                where,
                f"body '{body.get('name', '?')}' takes its inertia from its geoms; armrl "
                "needs each moving body's <inertial> stated: write it into the file",
            )
        for child in inside(body, "body"):
            walk(child, moving)

    for world in root.findall("worldbody"):
        for body in inside(world, "body"):
            walk(body, False)


def _lock_value(model, j: int) -> float:
    """Where a locked joint is held: at 0, or at the limit nearest to 0 [rad or m]."""
    if not model.jnt_limited[j]:
        return 0.0
    lo, hi = model.jnt_range[j]
    return float(min(max(0.0, lo), hi))


def _check_structure(mujoco, model, names: list[str], locked: dict, where: str) -> None:
    """Refuse what a fixed-base chain of one-coordinate joints cannot be."""
    moving = [j for j, name in enumerate(names) if name not in locked]
    for j in moving:
        _check_joint(mujoco, model, j, names[j], where)
    bodies = model.jnt_bodyid[moving]
    for b in np.unique(bodies):
        if np.count_nonzero(bodies == b) > 1:
            both = [names[j] for j in moving if model.jnt_bodyid[j] == b]
            raise RobotError(
                where,
                f"body '{mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b)}' has the joints "
                f"{both}; armrl takes one joint per body (Pinocchio's MJCF parser merges them): "
                "put each in a body of its own, or lock all but one",
                joint=both[0],
            )
    couplings = _Couplings(mujoco, model, names, set(moving), where)
    couplings.check_equalities()
    couplings.check_tendons()
    couplings.check_actuators()


def _check_joint(mujoco, model, j: int, name: str, where: str) -> None:
    """Refuse a moving joint that is free, a ball, or has a spring."""
    kind = model.jnt_type[j]
    if kind == mujoco.mjtJoint.mjJNT_FREE:
        raise RobotError(
            where,
            f"joint '{name}' is a free joint; armrl controls fixed-base arms: "
            "delete it (the base is then welded to the world)",
            joint=name,
        )
    if kind == mujoco.mjtJoint.mjJNT_BALL:
        raise RobotError(
            where,
            f"joint '{name}' is a ball joint; armrl models one coordinate per "
            f'joint: lock it (scenario key lock = ["{name}"])',
            joint=name,
        )
    if model.jnt_stiffness[j] != 0.0:
        raise RobotError(
            where,
            f"joint '{name}' has a spring (stiffness "
            f"{model.jnt_stiffness[j]:g}); armrl's plants model no joint springs: remove it, "
            f'or lock the joint (scenario key lock = ["{name}"])',
            joint=name,
        )


class _Couplings:
    """The refusals of what couples moving joints: equalities, tendons, actuators."""

    def __init__(self, mujoco, model, names: list[str], free: set[int], where: str):
        self.mujoco, self.model, self.names, self.free, self.where = (
            mujoco, model, names, free, where)  # fmt: skip
        self.moved_by = _joints_moving_bodies(model)

    def _label(self, kind, i: int, default: str) -> str:
        return self.mujoco.mj_id2name(self.model, kind, i) or default

    def tendon_joints(self, t: int) -> set[int]:
        """The joints tendon ``t`` spans: its joints, and those moving the sites it runs over."""
        model, wrap = self.model, self.mujoco.mjtWrap
        found = set()
        for w in range(model.tendon_adr[t], model.tendon_adr[t] + model.tendon_num[t]):
            if model.wrap_type[w] == wrap.mjWRAP_JOINT:
                found.add(int(model.wrap_objid[w]))
            elif model.wrap_type[w] == wrap.mjWRAP_SITE:
                found |= self.moved_by[model.site_bodyid[model.wrap_objid[w]]]
        return found

    def refuse(self, what: str, joints: set[int]) -> None:
        """Refuse ``what`` if it couples any moving joint of ``joints``."""
        listed = sorted(self.names[j] for j in joints & self.free)
        if listed:
            raise RobotError(
                self.where,
                f"{what} couples joints {', '.join(map(repr, listed))}; armrl does not "
                f"model coupled joints: lock them (scenario key lock = {listed!r})",
                joint=listed[0],
            )

    def equality_joints(self, e: int) -> set[int]:
        """The joints equality constraint ``e`` couples (every joint for a kind not known)."""
        model, eq = self.model, self.mujoco.mjtEq
        kind, a, b = model.eq_type[e], model.eq_obj1id[e], model.eq_obj2id[e]
        if kind == eq.mjEQ_JOINT:
            return {int(a)} | ({int(b)} if b >= 0 else set())
        if kind == eq.mjEQ_TENDON:
            return self.tendon_joints(a) | (self.tendon_joints(b) if b >= 0 else set())
        if kind in (eq.mjEQ_CONNECT, eq.mjEQ_WELD):
            if model.eq_objtype[e] == self.mujoco.mjtObj.mjOBJ_SITE:
                a, b = model.site_bodyid[a], model.site_bodyid[b] if b >= 0 else 0
            return self.moved_by[a] ^ self.moved_by[max(int(b), 0)]
        return set(range(model.njnt))

    def check_equalities(self) -> None:
        """Refuse an equality constraint that couples moving joints."""
        for e in range(self.model.neq):
            label = self._label(self.mujoco.mjtObj.mjOBJ_EQUALITY, e, f"#{e}")
            self.refuse(f"equality constraint '{label}'", self.equality_joints(e))

    def check_tendons(self) -> None:
        """Refuse a tendon with a spring, damping or a limit that couples moving joints."""
        model = self.model
        for t in range(model.ntendon):
            used = (model.tendon_stiffness[t] > 0 or np.any(model.tendon_damping[t] > 0)
                    or model.tendon_limited[t])  # fmt: skip
            if used:
                label = self._label(self.mujoco.mjtObj.mjOBJ_TENDON, t, str(t))
                self.refuse(f"tendon '{label}'", self.tendon_joints(t))

    def check_actuators(self) -> None:
        """Refuse an actuator through a tendon coupling moving joints, or on no joint."""
        model, trn = self.model, self.mujoco.mjtTrn
        for a in range(model.nu):
            label = self._label(self.mujoco.mjtObj.mjOBJ_ACTUATOR, a, f"#{a}")
            kind = model.actuator_trntype[a]
            if kind == trn.mjTRN_TENDON:
                tendon = model.actuator_trnid[a, 0]
                self.refuse(f"actuator '{label}' (through a tendon)", self.tendon_joints(tendon))
            elif kind != trn.mjTRN_JOINT and self.free:
                through = trn(kind).name.removeprefix("mjTRN_").lower()
                raise RobotError(
                    self.where,
                    f"actuator '{label}' drives a {through}, not a joint; armrl applies "
                    'joint torques: remove it, or give it a joint transmission (joint="...")',
                )


def _joints_moving_bodies(model) -> list[set[int]]:
    """For each body, the joints between it and the world."""
    moved: list[set[int]] = [set() for _ in range(model.nbody)]
    for b in range(1, model.nbody):
        own = {j for j in range(model.njnt) if model.jnt_bodyid[j] == b}
        moved[b] = moved[model.body_parentid[b]] | own
    return moved


def _joint(mujoco, model, j: int, name: str, radian_file: str | None) -> JointInfo:
    """A joint of the compiled (unlocked) model as armrl takes it.

    ``radian_file``: the file's label where its ``<compiler angle="radian">``: a hinge range
    beyond two turns there is taken for degrees and refused.
    """
    slide = model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE
    limited = bool(model.jnt_limited[j])
    lower, upper = model.jnt_range[j] if limited else (-np.inf, np.inf)
    if radian_file and not slide and DEGREES_LIKE < max(abs(lower), abs(upper)) < UNBOUNDED_MARK:
        raise RobotError(
            radian_file,
            f"joint '{name}' has range [{lower:g}, {upper:g}] rad, more than two "
            'turns: the numbers look like degrees in a file whose <compiler angle="radian">; '
            "write them "
            f"in radians ([{np.radians(lower):.4g}, {np.radians(upper):.4g}]) or set "
            'angle="degree" (MuJoCo\'s default)',
            joint=name,
        )
    dof = model.jnt_dofadr[j]
    effort, source = _effort(mujoco, model, j)
    return JointInfo(
        name=name,
        kind="prismatic" if slide else ("revolute" if limited else "continuous"),
        lower=float(lower),
        upper=float(upper),
        effort=effort,
        velocity=np.inf,
        damping=float(model.dof_damping[dof]),
        friction=float(model.dof_frictionloss[dof]),
        armature=float(model.dof_armature[dof]),
        effort_source=source,
    )


def _effort(mujoco, model, j: int) -> tuple[float, str]:
    """A joint's effort limit [N m or N] and where it came from (0: none stated)."""
    if model.jnt_actfrclimited[j]:
        lo, hi = model.jnt_actfrcrange[j]
        return float(min(abs(lo), abs(hi))), "actuatorfrcrange"
    total, parts = 0.0, []
    for a in range(model.nu):
        on_joint = model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
        if not on_joint or model.actuator_trnid[a, 0] != j:
            continue
        label = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"#{a}"
        gear = abs(model.actuator_gear[a, 0])
        limits = []
        motor = (model.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED
                 and model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE)  # fmt: skip
        if motor and model.actuator_ctrllimited[a]:
            ctrl = np.abs(model.actuator_ctrlrange[a]).min() * abs(model.actuator_gainprm[a, 0])
            limits.append((gear * ctrl, f"motor '{label}' ctrlrange × gear"))
        if model.actuator_forcelimited[a]:
            force = np.abs(model.actuator_forcerange[a]).min()
            limits.append((gear * force, f"actuator '{label}' forcerange × gear"))
        if not limits:
            return 0.0, f"actuator '{label}' states no range"
        value, text = min(limits)
        total += value
        parts.append(text)
    return (total, " + ".join(parts)) if parts else (0.0, "none stated")


def pinocchio_model(xml: str, where: str, gravity: np.ndarray):
    """Pinocchio's model of the expanded MJCF ``xml`` (read from a temporary file)."""
    import pinocchio as pin

    with tempfile.TemporaryDirectory(prefix="armrl-mjcf-") as folder:
        path = Path(folder) / "robot.xml"
        path.write_text(without_geometry(xml), encoding="utf-8")
        try:
            model = pin.buildModelFromMJCF(str(path))
        except (RuntimeError, ValueError, IndexError) as exc:
            raise RobotError(where, f"Pinocchio cannot build it ({first_line(exc)})") from exc
    model.gravity.linear = np.asarray(gravity, float)
    return model


def check_agreement(robot, configs: np.ndarray) -> None:
    """Refuse an MJCF robot whose Pinocchio model and MuJoCo model disagree.

    Compared at ``configs`` ``(K, n)``: the joint order, ``M(q)`` (MuJoCo's ``mj_fullM``,
    armature included) and gravity (``qfrc_bias`` at rest).
    """
    import pinocchio as pin

    where = f"MJCF {robot.source.label}"
    mujoco = mujoco_module(where)
    model = compile_spec(dynamics_spec(mujoco, robot.xml, where, robot.locked), where)
    order = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]
    if order != list(robot.joint_names):
        raise RobotError(where, f"Pinocchio reads the joints in the order {robot.joint_names}, "
                         f"MuJoCo in {tuple(order)}")  # fmt: skip
    model.dof_armature[:] = robot.model.armature  # the file's, or what replaced it
    data = mujoco.MjData(model)
    full = np.zeros((model.nv, model.nv))
    for q in configs:
        data.qpos[:], data.qvel[:] = q, 0.0
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        mass = pin.crba(robot.model, robot.data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        gravity = pin.computeGeneralizedGravity(robot.model, robot.data, q)
        for what, mine, theirs in (("M(q)", mass, full), ("gravity", gravity, data.qfrc_bias)):
            scale = max(np.abs(theirs).max(), 1e-12)
            if np.abs(mine - theirs).max() > AGREEMENT_RTOL * scale:
                k = np.unravel_index(np.argmax(np.abs(mine - theirs)), np.shape(mine))
                raise RobotError(
                    where,
                    f"Pinocchio's and MuJoCo's {what} differ at q = "
                    f"{np.round(q, 3).tolist()} (entry {tuple(map(int, k))}: {mine[k]:.6g} "
                    f"against {theirs[k]:.6g}); armrl reads what both parsers read alike: "
                    "bodies with <inertial>, one joint per body, no <frame>",
                )
