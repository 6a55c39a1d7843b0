"""The plant's joint friction: the URDF's, changed as ``[uncertainty]`` says, and its report.

The controller's model keeps the URDF's ``<dynamics damping friction>``; the plant has
``b = s_b b_urdf + b_extra`` and ``f_c = s_c f_urdf + f_extra`` per joint (``s``: the
``*_friction_scale`` keys), with ``unstated_*`` in place of the URDF's value on the joints whose
URDF states none, and a static (breakaway) level ``f_s = r f_c`` (``static_friction_ratio``)
that falls to ``f_c`` over the Stribeck velocity ``v_s``:
``F(q̇) = b q̇ + (f_c + (f_s - f_c) exp(-(q̇/v_s)²)) sign(q̇)``, a joint at rest sticking while
its push stays within ``f_s``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PlantFriction:
    """The friction the plant has, per joint.

    Attributes:
        viscous: ``(n,)`` damping [N m s/rad].
        coulomb: ``(n,)`` Coulomb (sliding) friction [N m].
        static: ``(n,)`` static (breakaway) friction [N m], ``>= coulomb``.
        stribeck_velocity: [rad/s] the speed over which ``static`` falls to ``coulomb``.
    """

    viscous: np.ndarray
    coulomb: np.ndarray
    static: np.ndarray
    stribeck_velocity: float = 0.01

    @property
    def has_static(self) -> bool:
        """Whether any joint's static friction exceeds its Coulomb friction."""
        return bool(np.any(self.static > self.coulomb))

    def level(self, dq: np.ndarray) -> np.ndarray:
        """The dry friction's level at the velocity ``dq`` ``(n,)`` [N m] (Stribeck curve)."""
        if not self.has_static:
            return self.coulomb
        fall = np.exp(-np.square(dq / self.stribeck_velocity))
        return self.coulomb + (self.static - self.coulomb) * fall

    def report(self) -> dict:
        """The plant's friction per joint, as ``summary.json`` states it."""
        return {
            "viscous_Nms_per_rad": self.viscous.tolist(),
            "coulomb_Nm": self.coulomb.tolist(),
            "static_Nm": self.static.tolist(),
            "stribeck_velocity_rad_per_s": self.stribeck_velocity,
        }


def _urdf_or_unstated(urdf: np.ndarray, scale: float, unstated) -> np.ndarray:
    """``scale × urdf``, with ``unstated`` on the joints whose URDF value is 0."""
    out = scale * urdf
    if unstated is not None:
        out = np.where(urdf > 0, out, unstated)
    return out


def plant_friction(robot, uncertainty) -> PlantFriction:
    """The plant's friction: ``robot``'s URDF friction changed by the ``[uncertainty]`` spec."""
    u, zero = uncertainty, np.zeros(robot.nv)
    viscous = _urdf_or_unstated(robot.damping, u.viscous_friction_scale,
                                u.unstated_viscous_friction)  # fmt: skip
    coulomb = _urdf_or_unstated(robot.friction_coulomb, u.coulomb_friction_scale,
                                u.unstated_coulomb_friction)  # fmt: skip
    viscous = viscous + (u.viscous_friction if u.viscous_friction is not None else zero)
    coulomb = coulomb + (u.coulomb_friction if u.coulomb_friction is not None else zero)
    return PlantFriction(viscous, coulomb, u.static_friction_ratio * coulomb,
                         u.stribeck_velocity)  # fmt: skip
