"""A second plant: the same robot simulated by MuJoCo, to check the controller against.

An MJCF robot is MuJoCo's own file (:func:`armrl.robot.mujoco_model.dynamics_spec`: its options
and inertias, without geometry or actuators). For a URDF, MuJoCo compiles the robot's own URDF
(its visual and collision geometry left out: contacts are off), with the bodies of fixed joints
kept as bodies (``fusestatic`` off), the inertias of the URDF (not from geometry), the locked
joints removed at their values, and the joint limits off unless ``simulation.joint_limits`` asks
for them. The plant's damping and Coulomb friction (the
URDF's as ``[uncertainty]`` changes it) become MuJoCo's joint damping and friction loss, and the
robot's armature MuJoCo's. MuJoCo takes the friction loss as a soft constraint: made as stiff as
it allows (:data:`FRICTION_SOLIMP`, ``mujoco_friction = "stiff"``) or with MuJoCo's default
solver settings (``"default"``); the Pinocchio plant takes it as a hard one
(:func:`armrl.plant.integrators.friction_solve`). MuJoCo's friction loss has one level: a static
friction above the Coulomb friction is not in this plant (its report says so).
Each step is MuJoCo's RK4 (or its semi-implicit Euler, for ``integrator = "euler"``) at the
plant's step; the controller's torque is held over the period
through the generalized applied force, minus the disturbance evaluated at each RK4 stage's time
(MuJoCo's control callback). The truth that scores the run (``f + d``) is computed with
Pinocchio on the same model.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

from armrl.core.errors import ArmrlError, EngineError
from armrl.plant.base import PlantBase, point_mass
from armrl.plant.mujoco_inertia import balance_report, compile_error
from armrl.robot.mujoco_model import dynamics_spec

#: The friction loss's constraint, made as stiff as MuJoCo allows so that it approximates the dry
#: friction of the Pinocchio plant: a time constant of two plant steps, critically damped
#: (``solref``), and an impedance of 0.99–0.999 (``solimp``). With MuJoCo's defaults (0.02 s,
#: 0.9–0.95) the friction is soft enough to let a light joint creep.
FRICTION_TIME_CONSTANT_STEPS = 2.0
FRICTION_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)


def import_mujoco():
    """The ``mujoco`` module, or one line saying how to install it."""
    try:
        import mujoco
    except ImportError:
        raise EngineError(
            "mujoco", "MuJoCo is not installed; install it with `pip install mujoco`"
        ) from None
    return mujoco


def _mujoco_urdf(xml: str, limits: bool) -> str:
    """The URDF as MuJoCo's plant reads it.

    Without visual and collision elements (no mesh files needed), without the ``<mimic>`` tags
    (armrl refuses a mimic joint that is not locked, and a locked one is removed), with the joint
    limits only where they are enforced, and with each inertia tensor that is only positive
    semi-definite (a thin rod's) made definite by 1e-9 of its trace, as MuJoCo requires.
    """
    root = ET.fromstring(xml)
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
        tensor = link.find("inertial/inertia")
        if tensor is not None:
            _make_definite(tensor)
    for joint in root.findall("joint"):
        for mimic in joint.findall("mimic"):
            joint.remove(mimic)
        limit = joint.find("limit")
        if limit is not None and not limits:
            limit.attrib.pop("lower", None)
            limit.attrib.pop("upper", None)
    return ET.tostring(root, encoding="unicode")


def _make_definite(tensor: ET.Element) -> None:
    """Add 1e-9 of its trace to the diagonal of an ``<inertia>`` that is only semi-definite."""
    keys = ("ixx", "iyy", "izz")
    trace = sum(float(tensor.get(k, 0.0)) for k in keys)
    if trace <= 0:
        return
    values = {k: float(tensor.get(k, 0.0)) for k in ("ixy", "ixz", "iyz")}
    values.update({k: float(tensor.get(k, 0.0)) for k in keys})
    full = np.array([[values["ixx"], values["ixy"], values["ixz"]],
                     [values["ixy"], values["iyy"], values["iyz"]],
                     [values["ixz"], values["iyz"], values["izz"]]])  # fmt: skip
    if np.linalg.eigvalsh(full)[0] <= 1e-9 * trace:
        for k in keys:
            tensor.set(k, repr(values[k] + 1e-9 * trace))


def _missing(name: str, label: str, known) -> ArmrlError:
    """The one line for a joint of the robot that MuJoCo's model of it does not have."""
    return EngineError("mujoco", f"MuJoCo's model of {label} has no joint {name!r} (it has "
                      f"{', '.join(repr(k) for k in known) or 'none'})")  # fmt: skip


def _spec_joint(spec, name: str, label: str):
    """The joint ``name`` of ``spec``; a name it does not have is an :class:`ArmrlError`."""
    joint = spec.joint(name)
    if joint is None:
        raise _missing(name, label, [j.name for j in spec.joints])
    return joint


def joint_ids(mujoco, m, names, label: str) -> list[int]:
    """The ids of the joints ``names`` in the compiled model ``m`` (never MuJoCo's -1)."""
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) for name in names]
    for name, i in zip(names, ids, strict=True):
        if i < 0:
            known = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, k) for k in range(m.njnt)]
            raise _missing(name, label, known)
    return ids


def _lock(mujoco, spec, name: str, value: float, label: str) -> None:
    """Remove the joint ``name`` of ``spec``, its body held where the joint is at ``value``."""
    joint = _spec_joint(spec, name, label)
    body = joint.parent
    axis = np.asarray(joint.axis, float) / np.linalg.norm(joint.axis)
    if joint.type == mujoco.mjtJoint.mjJNT_SLIDE:
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, np.asarray(body.quat, float))
        body.pos = np.asarray(body.pos, float) + rot.reshape(3, 3) @ (value * axis)
    elif value != 0.0:
        turn, quat = np.zeros(4), np.zeros(4)
        mujoco.mju_axisAngle2Quat(turn, axis, value)
        mujoco.mju_mulQuat(quat, np.asarray(body.quat, float), turn)
        body.quat = quat
    spec.delete(joint)


class MujocoPlant(PlantBase):
    """The true robot in MuJoCo, with the same friction, disturbance and faults.

    Args:
        robot, uncertainty, disturbance, dt: as :class:`~armrl.plant.base.PlantBase`'s (its
            Pinocchio model scores ``f + d``).
        integrator: ``"rk4"`` or ``"euler"`` (MuJoCo's semi-implicit Euler).
        joint_limits: MuJoCo enforces the joints' limits.
        friction: ``"stiff"`` (the friction loss as stiff as MuJoCo allows) or ``"default"``.
        balance_inertia: let MuJoCo balance a link's inertia that breaks the triangle
            inequality (:mod:`armrl.plant.mujoco_inertia`).
    """

    engine = "mujoco"

    def __init__(self, robot, uncertainty, disturbance, dt: float, integrator: str = "rk4", *,
                 joint_limits: bool = False, friction: str = "stiff",
                 balance_inertia: bool = False):  # fmt: skip
        super().__init__(robot, uncertainty, disturbance, dt)
        mujoco = self._mujoco = import_mujoco()
        self._stiff = friction == "stiff"
        spec = self._robot_spec(joint_limits)
        spec.compiler.balanceinertia = balance_inertia
        spec.option.timestep = self.h
        spec.option.integrator = (
            mujoco.mjtIntegrator.mjINT_RK4
            if integrator == "rk4"
            else mujoco.mjtIntegrator.mjINT_EULER
        )
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        self._joint_options(spec, joint_limits)
        try:
            self._spec, self._m = spec, spec.compile()
        except ValueError as exc:
            raise compile_error(exc, self.robot.xml, self.robot.source.label) from exc
        self._d = mujoco.MjData(self._m)
        self._index(self.robot.nv)
        if balance_inertia:  # what balancing the links' inertias changed (the summary's)
            self.balanced_inertia = balance_report(mujoco, self._m, self.robot, self._qpos,
                                                   self._dof)  # fmt: skip

    @classmethod
    def from_scenario(cls, scenario, disturbance) -> MujocoPlant:
        """The plant of ``scenario`` (its robot, ``[uncertainty]`` and ``[simulation]``)."""
        sim = scenario.simulation
        return cls(scenario.model, scenario.uncertainty, disturbance, sim.dt, sim.integrator,
                   joint_limits=sim.joint_limits, friction=sim.mujoco_friction,
                   balance_inertia=sim.balance_inertia)  # fmt: skip

    def _robot_spec(self, limits: bool):
        """MuJoCo's spec of the robot: an MJCF file itself, or the URDF as MuJoCo reads it."""
        mujoco, robot = self._mujoco, self.robot
        if robot.source.format == "mjcf":  # the file itself, as MuJoCo reads it
            return dynamics_spec(mujoco, robot.xml, robot.source.label, robot.locked)
        spec = mujoco.MjSpec.from_string(_mujoco_urdf(robot.xml, limits))
        spec.compiler.fusestatic = False
        spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
        for name, value in robot.locked.items():
            _lock(mujoco, spec, name, value, robot.source.label)
        return spec

    def _joint_options(self, spec, limits: bool) -> None:
        """Each joint's damping, friction loss, armature and limit, as the plant has them."""
        mujoco, robot = self._mujoco, self.robot
        for k, name in enumerate(robot.joint_names):
            joint = _spec_joint(spec, name, robot.source.label)
            joint.damping = [float(self.viscous[k]), 0.0, 0.0]  # linear (no polynomial terms)
            joint.frictionloss = float(self.coulomb[k])
            joint.armature = float(robot.model.armature[k])
            if self._stiff:
                joint.solref_friction = [FRICTION_TIME_CONSTANT_STEPS * self.h, 1.0]
                joint.solimp_friction = list(FRICTION_SOLIMP)
            joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE if limits and np.isfinite(
                robot.upper[k]) else mujoco.mjtLimited.mjLIMITED_FALSE  # fmt: skip

    def _index(self, n: int) -> None:
        """Each of the robot's joints in MuJoCo: its id, and where it sits in ``qpos``, ``qvel``."""
        m, mujoco = self._m, self._mujoco
        if m.nv != n:
            raise EngineError("mujoco", f"MuJoCo has {m.nv} joints where Pinocchio has {n}")
        self._joints = joint_ids(mujoco, m, self.robot.joint_names, self.robot.source.label)
        self._qpos = np.array([m.jnt_qposadr[i] for i in self._joints])
        self._dof = np.array([m.jnt_dofadr[i] for i in self._joints])
        self._joint_of_dof = np.full(m.nv, -1)
        self._joint_of_dof[self._dof] = np.arange(n)

    def advance(self, t: float, q, dq, tau, duration: float):
        """``(q, q̇)`` after ``duration`` [s] from ``t`` [s] with ``tau`` held (zero-order hold)."""
        mujoco, m, d = self._mujoco, self._m, self._d
        d.qpos[self._qpos], d.qvel[self._dof], d.time = q, dq, t
        held = np.zeros(m.nv)
        held[self._dof] = tau
        disturbance = self.disturbance
        dof = self._dof

        def applied(_m, data):  # at every RK4 stage, at that stage's time
            data.qfrc_applied[:] = held
            data.qfrc_applied[dof] -= disturbance(data.time)

        count, h = self.substeps(duration)
        mujoco.set_mjcb_control(applied)
        m.opt.timestep = h  # another step than the plant's own for a sample moved by jitter
        try:
            for _ in range(count):
                mujoco.mj_step(m, d)
        finally:
            mujoco.set_mjcb_control(None)
            m.opt.timestep = self.h
        if self._has_coulomb:
            self._applied = self._friction_loss()
        return d.qpos[self._qpos].copy(), d.qvel[self._dof].copy()

    def _friction_loss(self) -> np.ndarray:
        """The friction loss MuJoCo's constraint applied at the last step, ``(n,)`` [N m]."""
        d, applied = self._d, np.zeros(self._dof.size)
        rows = d.efc_type[: d.nefc] == self._mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF
        joints = self._joint_of_dof[d.efc_id[: d.nefc][rows]]
        applied[joints] = -d.efc_force[: d.nefc][rows]  # it resists: F = -(constraint force)
        return applied

    def friction_report(self) -> dict:
        """The plant's friction per joint as MuJoCo has it (friction loss, one level)."""
        model = (
            "MuJoCo frictionloss, stiffened" if self._stiff else "MuJoCo frictionloss, defaults"
        ) if self._has_coulomb else "viscous"  # fmt: skip
        report = self._friction_report(model, None, None)  # the solver's steps: MuJoCo's own
        report["static_Nm"] = report["coulomb_Nm"]  # MuJoCo's friction loss has one level
        if self.friction.has_static:
            report["note"] = "static friction above Coulomb is not modelled (one level)"
        return report

    def add_payload(self, mass: float, frame: str) -> None:
        """Add ``mass`` [kg] at ``frame``'s origin, in MuJoCo and in scoring.

        MuJoCo's body of the frame's joint is the Pinocchio joint's body, in that joint's frame:
        the mass goes at the frame's placement on its joint, in both.
        """
        super().add_payload(mass, frame)
        body, lever = self.payload_site(frame)
        mujoco, m = self._mujoco, self._m
        joint = self.robot.joint_names.index(self.robot.model.names[body])
        b = m.jnt_bodyid[self._joints[joint]]  # that joint's body, as in the Pinocchio plant
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, m.body_iquat[b])
        rot = rot.reshape(3, 3)
        inertia = pin.Inertia(m.body_mass[b], m.body_ipos[b].copy(),
                              rot @ np.diag(m.body_inertia[b]) @ rot.T)  # fmt: skip
        total = inertia + point_mass(mass, lever)
        i = total.inertia
        body = self._spec.body(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b))
        body.mass, body.ipos = total.mass, total.lever.copy()
        body.fullinertia = [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]
        self._m, self._d = self._spec.recompile(self._m, self._d)

    @staticmethod
    def version() -> str:
        """MuJoCo's version."""
        return import_mujoco().__version__
