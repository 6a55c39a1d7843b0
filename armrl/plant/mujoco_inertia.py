"""Link inertias MuJoCo refuses, and what balancing them changes.

MuJoCo requires the principal moments ``A, B, C`` of every body to satisfy the triangle
inequality (``A + B ≥ C``), as the moments of a real body do; Pinocchio accepts any positive
semi-definite tensor, so a URDF can run on the Pinocchio plant and be refused by MuJoCo.
``[simulation] balance_inertia = true`` lets MuJoCo's compiler balance such a link (its
``balanceinertia``: the three moments replaced by their mean), which makes the MuJoCo plant
another robot than the URDF; :func:`mass_matrix_change` measures by how much.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np

from armrl.core.errors import ArmrlError, EngineError
from armrl.robot.model import joint_ranges


def principal_moments(xml: str) -> dict[str, np.ndarray]:
    """Each link's principal moments of inertia ``(3,)`` [kg m²], ascending, from the URDF."""
    out = {}
    for link in ET.fromstring(xml).findall("link"):
        tensor = link.find("inertial/inertia")
        if tensor is None:
            continue
        v = {k: float(tensor.get(k, 0.0)) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
        full = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]],
                         [v["ixz"], v["iyz"], v["izz"]]])  # fmt: skip
        out[link.get("name", "?")] = np.linalg.eigvalsh(full)
    return out


def unbalanced_links(xml: str) -> list[str]:
    """The links whose principal moments break the triangle inequality ``A + B ≥ C``."""
    return [name for name, m in principal_moments(xml).items()
            if m[0] + m[1] < m[2] * (1.0 - 1e-9)]  # fmt: skip


def compile_error(exc: ValueError, xml: str, label: str) -> ArmrlError:
    """One line for MuJoCo's refusal to compile ``label``: the link named where it is one."""
    text = str(exc).strip()
    first = text.splitlines()[0] if text else type(exc).__name__
    named = re.search(r"Element name '([^']*)'", text)
    if "balanceinertia" not in text:
        where = f", element '{named[1]}'" if named else ""
        return EngineError("mujoco", f"MuJoCo cannot compile {label} ({first}{where})")
    links = [named[1]] if named else unbalanced_links(xml)
    moments = principal_moments(xml)
    said = ", ".join(
        f"'{name}'"
        + (
            f" (principal moments {_moments(moments[name])} kg m²)" if name in moments else ""
        )  # fmt: skip
        for name in links
    )
    return EngineError(
        "mujoco",
        f"link {said} of {label} breaks the triangle inequality of inertia "
        "(A + B >= C), which MuJoCo requires and Pinocchio does not; correct its <inertia>, "
        "or set [simulation] balance_inertia = true to let MuJoCo balance it (the summary's "
        "balanced_inertia reports the change in M(q))",
    )


def _moments(m: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in m) + ")"


def mass_matrix_change(mujoco, m, robot, qpos: np.ndarray, dof: np.ndarray,
                       samples: int = 32) -> float:  # fmt: skip
    """``max ‖M_mujoco(q) − M(q)‖₂ / ‖M(q)‖₂`` over ``samples`` configurations.

    ``M(q)`` is the URDF's (Pinocchio's, of ``robot``); the configurations are drawn uniformly
    in the joint ranges (unbounded joints: ``[-π, π]``) with a fixed seed. ``qpos``, ``dof``:
    where each of the robot's joints sits in MuJoCo's ``qpos`` and ``qvel``, ``(n,)``.
    """
    d = mujoco.MjData(m)
    lo, hi = joint_ranges(robot)
    unit, column = np.zeros(m.nv), np.zeros(m.nv)
    worst = 0.0
    for q in np.random.default_rng(0).uniform(lo, hi, size=(samples, robot.nv)):
        d.qpos[:] = m.qpos0
        d.qpos[qpos] = q
        mujoco.mj_forward(m, d)
        ours = np.zeros((robot.nv, robot.nv))
        for j, k in enumerate(dof):  # M e_k, column by column (mj_mulM: the same in MuJoCo 3, 4)
            unit[:] = 0.0
            unit[k] = 1.0
            mujoco.mj_mulM(m, d, column, unit)
            ours[:, j] = column[dof]
        urdf = robot.mass_matrix(q)
        worst = max(worst, np.linalg.norm(ours - urdf, 2) / np.linalg.norm(urdf, 2))
    return float(worst)


def balance_report(mujoco, m, robot, qpos, dof) -> dict:
    """The summary's ``balanced_inertia``: the links balanced and the change in ``M(q)``."""
    return {
        "links": unbalanced_links(robot.xml),
        "mass_matrix_max_relative_change": mass_matrix_change(mujoco, m, robot, qpos, dof),
        "what": "max over 32 configurations drawn in the joint ranges of "
        "||M_mujoco(q) - M_urdf(q)||_2 / ||M_urdf(q)||_2",
    }
