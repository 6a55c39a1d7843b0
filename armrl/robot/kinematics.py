"""Forward kinematics of a robot's frames: poses and Jacobians in the base frame.

Pinocchio computes them (``framesForwardKinematics``, ``computeFrameJacobian``) on data of their
own, so reading a pose never disturbs the dynamics' data. Frames are the URDF's links and the
frames Pinocchio adds for fixed joints' children (``BODY`` and ``OP_FRAME``).
"""

from __future__ import annotations

from fnmatch import fnmatch

import numpy as np
import pinocchio as pin

from armrl.core.errors import RobotError

#: Names a URDF's tool frame conventionally has, in the order they are preferred.
TOOL_NAMES = ("tool0", "*_tcp", "tcp", "tool", "ee_link", "*end_effector", "*_eef", "eef", "*_ee")

_KINDS = (pin.FrameType.BODY, pin.FrameType.OP_FRAME)


class Kinematics:
    """The frames of a Pinocchio model, their poses and Jacobians, on data of their own.

    Args:
        model: the robot's Pinocchio model (``nq = nv = n``).
        label: how errors name the robot (its file or name).
    """

    def __init__(self, model: pin.Model, label: str = "robot"):
        self.model = model
        self.data = model.createData()
        self.label = label
        self.frames = tuple(
            f.name for f in model.frames if f.type in _KINDS and f.name != "universe"
        )

    @property
    def tool_frame(self) -> str:
        """The frame a tool is at: a conventional tool frame's name, else the chain's last link.

        The names of :data:`TOOL_NAMES` are tried in order; where none is a frame, the link of
        the deepest joint (the most joints from the base; the last of them where several are as
        deep) is taken.
        """
        for pattern in TOOL_NAMES:
            hits = [name for name in self.frames if fnmatch(name, pattern)]
            if hits:
                return hits[0]
        depth = np.zeros(self.model.njoints, int)
        for j in range(1, self.model.njoints):
            depth[j] = depth[self.model.parents[j]] + 1
        last = int(np.flatnonzero(depth == depth.max())[-1])
        on_last = [f.name for f in self.model.frames if f.type in _KINDS and f.parentJoint == last]
        return on_last[0] if on_last else self.frames[-1]

    def frame_id(self, frame: str) -> int:
        """The Pinocchio index of ``frame``; an unknown name is refused, listing the frames.

        Raises:
            RobotError: no frame of that name.
        """
        if frame not in self.frames:
            raise RobotError(
                self.label, f"no frame {frame!r}; its frames are {', '.join(self.frames)}"
            )
        return self.model.getFrameId(frame)

    def body(self, frame: str) -> int:
        """The Pinocchio joint whose body carries ``frame`` (a link, or a fixed child of one).

        0 (the universe) for a frame fixed to the base, which no joint moves.

        Raises:
            RobotError: no frame of that name.
        """
        return int(self.model.frames[self.frame_id(frame)].parentJoint)

    def frame_pose(self, q: np.ndarray, frame: str) -> tuple[np.ndarray, np.ndarray]:
        """The frame's position ``(3,)`` [m] and rotation ``(3, 3)`` in the base frame at ``q``."""
        fid = self.frame_id(frame)
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, float))
        placement = self.data.oMf[fid]
        return placement.translation.copy(), placement.rotation.copy()

    def frame_jacobian(self, q: np.ndarray, frame: str) -> np.ndarray:
        """The frame's Jacobian ``(6, n)`` at ``q``: rows linear [m/rad], then angular [1].

        In the base frame's axes, about the frame's origin (Pinocchio's
        ``LOCAL_WORLD_ALIGNED``): ``[ṗ; ω] = J q̇``.
        """
        fid = self.frame_id(frame)
        return pin.computeFrameJacobian(
            self.model, self.data, np.asarray(q, float), fid, pin.LOCAL_WORLD_ALIGNED
        ).copy()

    def poses(self, q: np.ndarray, frame: str) -> tuple[np.ndarray, np.ndarray]:
        """The frame's positions ``(T, 3)`` [m] and rotations ``(T, 3, 3)`` along ``q (T, n)``."""
        fid = self.frame_id(frame)
        q = np.atleast_2d(np.asarray(q, float))
        p, rot = np.empty((len(q), 3)), np.empty((len(q), 3, 3))
        for k, qk in enumerate(q):
            pin.forwardKinematics(self.model, self.data, qk)
            pin.updateFramePlacement(self.model, self.data, fid)
            p[k] = self.data.oMf[fid].translation
            rot[k] = self.data.oMf[fid].rotation
        return p, rot
