"""Each joint's units: rad and N m for a revolute joint, m and N for a prismatic one.

``Robot.units`` gives one :class:`JointUnits` per joint, in coordinate order; every report, figure
axis and message names a joint's quantities in its own units from there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class JointUnits:
    """The units of one joint's quantities (SI, as the URDF states them)."""

    kind: str  # "revolute" or "prismatic" (continuous joints are revolute)
    position: str  # "rad" or "m"
    velocity: str  # "rad/s" or "m/s"
    acceleration: str  # "rad/s^2" or "m/s^2"
    effort: str  # "N m" or "N"
    damping: str  # "N m s/rad" or "N s/m"
    inertia: str  # "kg m^2" or "kg": what M_jj is
    settle_band: float  # [position unit] |e_j| below which the joint counts as settled (default)
    workspace_margin: float  # [position unit] the gain design's samples past what q_ref sweeps
    unbounded_half_range: float  # [position unit] a joint without stated limits: ± this

    def as_dict(self) -> dict:
        """``{"position", "velocity", "effort", "damping"}``: the units a report names."""
        return {k: getattr(self, k) for k in ("position", "velocity", "effort", "damping")}

    @property
    def prismatic(self) -> bool:
        """Whether the joint translates (lengths in m, forces in N)."""
        return self.kind == "prismatic"


#: The settle bands (``[expect] settle_band`` by default): 0.05 rad for a revolute joint; for a
#: prismatic one what that angle moves the end of a 0.2 m link by, 0.01 m.
SETTLE_BAND_RAD = 0.05  # [rad]
SETTLE_BAND_M = 0.01  # [m]
#: How far past what the reference sweeps the gain design samples the inertia: 0.2 rad, 0.04 m.
WORKSPACE_MARGIN_RAD = 0.2  # [rad]
WORKSPACE_MARGIN_M = 0.04  # [m]
#: The range taken for a joint whose limits are not stated: one turn, ±π rad; ±0.6 m (about π rad
#: at the end of a 0.2 m link).
UNBOUNDED_RAD = np.pi  # [rad]
UNBOUNDED_M = 0.6  # [m]

REVOLUTE = JointUnits("revolute", "rad", "rad/s", "rad/s^2", "N m", "N m s/rad", "kg m^2",
                      SETTLE_BAND_RAD, WORKSPACE_MARGIN_RAD, UNBOUNDED_RAD)  # fmt: skip
PRISMATIC = JointUnits("prismatic", "m", "m/s", "m/s^2", "N", "N s/m", "kg", SETTLE_BAND_M,
                       WORKSPACE_MARGIN_M, UNBOUNDED_M)  # fmt: skip


def joint_units(kind: str) -> JointUnits:
    """The units of a joint of URDF type ``kind`` (``prismatic``, else revolute)."""
    return PRISMATIC if kind == "prismatic" else REVOLUTE
