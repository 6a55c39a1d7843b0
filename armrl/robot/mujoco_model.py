"""MuJoCo's model of an MJCF robot: the file's text compiled, and the model a plant simulates.

MuJoCo is the authority on what an MJCF file means: :mod:`armrl.robot.mjcf` reads the joints of
the model compiled here, and :func:`dynamics_spec` is the model as armrl's MuJoCo plant
simulates it (:mod:`armrl.plant.mujoco_plant`): the file's bodies, joints, inertias and options,
without geometry, actuators, sensors, equalities or keys, the locked joints removed.
"""

from __future__ import annotations

import numpy as np

from armrl.core.errors import RobotError


def mujoco_module(where: str):
    """The ``mujoco`` module, or a :class:`RobotError` of robot ``where`` saying how to get it."""
    try:
        import mujoco
    except ImportError:
        raise RobotError(where, "MJCF robots need MuJoCo: pip install mujoco") from None
    return mujoco


def first_line(exc: Exception) -> str:
    """The first line of a library's exception (its class's name where it says nothing)."""
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def read_spec(mujoco, xml: str, where: str):
    """MuJoCo's ``MjSpec`` of the MJCF text ``xml``."""
    try:
        return mujoco.MjSpec.from_string(xml)
    except ValueError as exc:
        raise RobotError(where, f"MuJoCo cannot read it ({first_line(exc)})") from exc


def compile_spec(spec, where: str):
    """MuJoCo's compiled ``MjModel`` of ``spec``."""
    try:
        return spec.compile()
    except ValueError as exc:
        raise RobotError(where, f"MuJoCo cannot compile it ({first_line(exc)})") from exc


#: What a plant's model leaves out of an MJCF: all but bodies, joints, inertias and options.
DROPPED = ("actuators", "sensors", "equalities", "tendons", "keys", "pairs", "excludes", "geoms",
           "meshes", "skins", "hfields", "textures", "materials", "sites")  # fmt: skip


def dynamics_spec(mujoco, xml: str, where: str, locked: dict[str, float] | None = None):
    """The model as a plant simulates it: no geometry, actuator, sensor, equality or key.

    Its bodies keep the file's inertias (and no gravity compensation); the joints in ``locked``
    are removed, their bodies held where the joint is at its value. The geometry is removed, so
    no mesh file is needed.
    """
    spec = read_spec(mujoco, xml, where)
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
    model = compile_spec(spec, where)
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
