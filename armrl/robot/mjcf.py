"""MJCF files: MuJoCo's robot models, read as MuJoCo reads them, for both engines.

MuJoCo is the authority on what an MJCF file means: it compiles the file (``<include>``,
``<default>`` classes, ``<compiler angle>``, ``meshdir``/``assetdir``), and each joint's range,
damping, friction loss, armature and effort limit are read from its compiled model. The
controller's Pinocchio model comes from Pinocchio's MJCF parser on the same text (includes
expanded, asset folders made absolute), and is checked against MuJoCo's when the robot is loaded:
the joint order, ``M(q)`` and gravity at sampled configurations.

Only fixed-base arms are accepted: a free joint, a ball joint that is not locked, a joint spring,
an equality constraint or a tendon that couples moving joints, or an actuator that drives
anything but one joint, is refused in one line that names it and what to lock. What is done to
the file's text first is :mod:`armrl.robot.mjcf_text`'s.
"""

from __future__ import annotations

import fnmatch
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from armrl.core.errors import RobotError
from armrl.robot.mjcf_text import check_inertia, expand, without_geometry
from armrl.robot.urdf import DEGREES_LIKE, UNBOUNDED_MARK, JointInfo

#: ``M(q)`` and ``G(q)`` of Pinocchio's parse and MuJoCo's must agree to this, relative.
AGREEMENT_RTOL = 1e-8


def _mujoco(where: str):
    try:
        import mujoco
    except ImportError:
        raise RobotError(f"{where}: MJCF robots need MuJoCo: pip install mujoco") from None
    return mujoco


def _first_line(exc: Exception) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _spec(mujoco, xml: str, where: str):
    try:
        return mujoco.MjSpec.from_string(xml)
    except ValueError as exc:
        raise RobotError(f"{where}: MuJoCo cannot read it ({_first_line(exc)})") from exc


#: What a plant's model leaves out of an MJCF: all but bodies, joints, inertias and options.
DROPPED = ("actuators", "sensors", "equalities", "tendons", "keys", "pairs", "excludes", "geoms",
           "meshes", "skins", "hfields", "textures", "materials", "sites")  # fmt: skip


def dynamics_spec(mujoco, xml: str, where: str, locked: dict[str, float] | None = None):
    """The model as a plant simulates it: no geometry, actuator, sensor, equality or key.

    Its bodies keep the file's inertias (and no gravity compensation); the joints in ``locked``
    are removed, their bodies held where the joint is at its value. The geometry is removed, so
    no mesh file is needed.
    """
    spec = _spec(mujoco, xml, where)
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    for group in DROPPED:
        for item in list(getattr(spec, group)):
            spec.delete(item)
    for body in spec.bodies:  # the file's gravity compensation is the controller's job here
        body.gravcomp = 0.0
    spec.option.density = spec.option.viscosity = 0.0  # no fluid forces: neither model has them
    spec.option.wind = np.zeros(3)
    if locked:
        _hold(mujoco, spec, locked, where)
    return spec


def _hold(mujoco, spec, locked: dict[str, float], where: str) -> None:
    """Remove the locked joints of ``spec``, each body fixed where its joint holds it."""
    model = _compile(spec, where)
    for name, value in locked.items():
        joint = spec.joint(name)
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        body = joint.parent
        bid = model.jnt_bodyid[jid]
        pos, quat = model.body_pos[bid].copy(), model.body_quat[bid].copy()
        value = value - model.qpos0[model.jnt_qposadr[jid]]  # from the joint's ref position
        if model.jnt_type[jid] == mujoco.mjtJoint.mjJNT_SLIDE:
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, quat)
            pos = pos + rot.reshape(3, 3) @ (value * model.jnt_axis[jid])
        elif model.jnt_type[jid] == mujoco.mjtJoint.mjJNT_HINGE and value != 0.0:
            turn, rot = np.zeros(4), np.zeros(9)
            mujoco.mju_axisAngle2Quat(turn, model.jnt_axis[jid], value)
            mujoco.mju_quat2Mat(rot, quat)
            anchor = model.jnt_pos[jid]  # the body turns about the joint's anchor
            turned = np.zeros(9)
            mujoco.mju_quat2Mat(turned, turn)
            pos = pos + rot.reshape(3, 3) @ (anchor - turned.reshape(3, 3) @ anchor)
            mujoco.mju_mulQuat(quat, quat.copy(), turn)
        body.pos, body.quat = pos, quat
        body.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT
        spec.delete(joint)


def _compile(spec, where: str):
    try:
        return spec.compile()
    except ValueError as exc:
        raise RobotError(f"{where}: MuJoCo cannot compile it ({_first_line(exc)})") from exc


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
    mujoco = _mujoco(where)
    base = source.urdf.parent if source.urdf is not None else Path.cwd()
    xml = expand(source.text, base, where)
    check_inertia(xml, where)
    bare = _compile(_spec(mujoco, without_geometry(xml), where), where)  # actuators and all
    names = [mujoco.mj_id2name(bare, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(bare.njnt)]
    for j, name in enumerate(names):
        if not name:
            body = mujoco.mj_id2name(bare, mujoco.mjtObj.mjOBJ_BODY, bare.jnt_bodyid[j])
            raise RobotError(f"{where}: a joint of body '{body}' has no name; name it")
    locked = {name: _lock_value(bare, j) for j, name in enumerate(names)
              if any(fnmatch.fnmatchcase(name, p) for p in lock)}  # fmt: skip
    _check_structure(mujoco, bare, names, locked, where)
    radian = any(c.get("angle") == "radian" for c in ET.fromstring(xml).iter("compiler"))
    joints = [_joint(mujoco, bare, j, name, where if radian else None)
              for j, name in enumerate(names) if name not in locked]  # fmt: skip
    if not joints:
        raise RobotError(f"{where}: no movable joints")
    gravity_off = bare.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY
    return xml, joints, locked, np.zeros(3) if gravity_off else bare.opt.gravity.copy()


def _lock_value(model, j: int) -> float:
    """Where a locked joint is held: at 0, or at the limit nearest to 0 [rad or m]."""
    if not model.jnt_limited[j]:
        return 0.0
    lo, hi = model.jnt_range[j]
    return float(min(max(0.0, lo), hi))


def _check_structure(mujoco, model, names: list[str], locked: dict, where: str) -> None:  # noqa: C901, PLR0912
    """Refuse what a fixed-base chain of one-coordinate joints cannot be."""
    obj = mujoco.mjtObj
    moving = [j for j, name in enumerate(names) if name not in locked]
    for j in moving:
        kind = model.jnt_type[j]
        if kind == mujoco.mjtJoint.mjJNT_FREE:
            raise RobotError(
                f"{where}: joint '{names[j]}' is a free joint; armrl controls fixed-base arms: "
                "delete it (the base is then welded to the world)"
            )
        if kind == mujoco.mjtJoint.mjJNT_BALL:
            raise RobotError(
                f"{where}: joint '{names[j]}' is a ball joint; armrl models one coordinate per "
                f'joint: lock it (scenario key lock = ["{names[j]}"])'
            )
        if model.jnt_stiffness[j] != 0.0:
            raise RobotError(
                f"{where}: joint '{names[j]}' has a spring (stiffness "
                f"{model.jnt_stiffness[j]:g}); armrl's plants model no joint springs: remove it, "
                f'or lock the joint (scenario key lock = ["{names[j]}"])'
            )
    bodies = model.jnt_bodyid[moving]
    for b in np.unique(bodies):
        if np.count_nonzero(bodies == b) > 1:
            both = [names[j] for j in moving if model.jnt_bodyid[j] == b]
            raise RobotError(
                f"{where}: body '{mujoco.mj_id2name(model, obj.mjOBJ_BODY, b)}' has the joints "
                f"{both}; armrl takes one joint per body (Pinocchio's MJCF parser merges them): "
                "put each in a body of its own, or lock all but one"
            )
    moved_by = _joints_moving_bodies(model)
    free = {j for j in moving}

    def tendon_joints(t: int) -> set[int]:
        found = set()
        for w in range(model.tendon_adr[t], model.tendon_adr[t] + model.tendon_num[t]):
            if model.wrap_type[w] == mujoco.mjtWrap.mjWRAP_JOINT:
                found.add(int(model.wrap_objid[w]))
            elif model.wrap_type[w] == mujoco.mjtWrap.mjWRAP_SITE:
                found |= moved_by[model.site_bodyid[model.wrap_objid[w]]]
        return found

    def refuse(what: str, joints: set[int]) -> None:
        listed = sorted(names[j] for j in joints & free)
        if listed:
            raise RobotError(
                f"{where}: {what} couples joints {', '.join(map(repr, listed))}; armrl does not "
                f"model coupled joints: lock them (scenario key lock = {listed!r})"
            )

    for e in range(model.neq):
        label = mujoco.mj_id2name(model, obj.mjOBJ_EQUALITY, e) or f"#{e}"
        kind, a, b = model.eq_type[e], model.eq_obj1id[e], model.eq_obj2id[e]
        if kind == mujoco.mjtEq.mjEQ_JOINT:
            joints = {int(a)} | ({int(b)} if b >= 0 else set())
        elif kind == mujoco.mjtEq.mjEQ_TENDON:
            joints = tendon_joints(a) | (tendon_joints(b) if b >= 0 else set())
        elif kind in (mujoco.mjtEq.mjEQ_CONNECT, mujoco.mjtEq.mjEQ_WELD):
            if model.eq_objtype[e] == obj.mjOBJ_SITE:
                a, b = model.site_bodyid[a], model.site_bodyid[b] if b >= 0 else 0
            joints = moved_by[a] ^ moved_by[max(int(b), 0)]
        else:
            joints = set(range(model.njnt))
        refuse(f"equality constraint '{label}'", joints)
    for t in range(model.ntendon):
        used = (model.tendon_stiffness[t] > 0 or np.any(model.tendon_damping[t] > 0)
                or model.tendon_limited[t])  # fmt: skip
        if used:
            refuse(f"tendon '{mujoco.mj_id2name(model, obj.mjOBJ_TENDON, t) or t}'",
                   tendon_joints(t))  # fmt: skip
    for a in range(model.nu):
        label = mujoco.mj_id2name(model, obj.mjOBJ_ACTUATOR, a) or f"#{a}"
        kind = model.actuator_trntype[a]
        if kind == mujoco.mjtTrn.mjTRN_TENDON:
            tendon = model.actuator_trnid[a, 0]
            refuse(f"actuator '{label}' (through a tendon)", tendon_joints(tendon))
        elif kind != mujoco.mjtTrn.mjTRN_JOINT and free:
            through = mujoco.mjtTrn(kind).name.removeprefix("mjTRN_").lower()
            raise RobotError(
                f"{where}: actuator '{label}' drives a {through}, not a joint; armrl applies "
                'joint torques: remove it, or give it a joint transmission (joint="...")'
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
            f"{radian_file}: joint '{name}' has range [{lower:g}, {upper:g}] rad, more than two "
            'turns: the numbers look like degrees in a file whose <compiler angle="radian">; '
            "write them "
            f"in radians ([{np.radians(lower):.4g}, {np.radians(upper):.4g}]) or set "
            'angle="degree" (MuJoCo\'s default)'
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
            raise RobotError(f"{where}: Pinocchio cannot build it ({_first_line(exc)})") from exc
    model.gravity.linear = np.asarray(gravity, float)
    return model


def check_agreement(robot, configs: np.ndarray) -> None:
    """Refuse an MJCF robot whose Pinocchio model and MuJoCo model disagree.

    Compared at ``configs`` ``(K, n)``: the joint order, ``M(q)`` (MuJoCo's ``mj_fullM``,
    armature included) and gravity (``qfrc_bias`` at rest).
    """
    import pinocchio as pin

    where = f"MJCF {robot.source.label}"
    mujoco = _mujoco(where)
    model = _compile(dynamics_spec(mujoco, robot.xml, where, robot.locked), where)
    order = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]
    if order != list(robot.joint_names):
        raise RobotError(f"{where}: Pinocchio reads the joints in the order {robot.joint_names}, "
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
                    f"{where}: Pinocchio's and MuJoCo's {what} differ at q = "
                    f"{np.round(q, 3).tolist()} (entry {tuple(map(int, k))}: {mine[k]:.6g} "
                    f"against {theirs[k]:.6g}); armrl reads what both parsers read alike: "
                    "bodies with <inertial>, one joint per body, no <frame>"
                )
