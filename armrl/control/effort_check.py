"""Whether each joint's effort limit covers what the reference needs, said per joint by cause.

A joint whose limit is below its own gravity load along the reference cannot hold the arm up
whatever the reference does: the URDF's effort (or its masses) is wrong, and lowering the
reference's amplitude will not help. Every joint short of effort is named, each in its unit.
"""

from __future__ import annotations

import numpy as np

from armrl.core.errors import ArmrlError

#: What a reference that needs more than the effort limits can do, where its kind says nothing.
ADVICE = "lower the disturbance or the reference's amplitude or frequency"


def check_effort(robot, needed: np.ndarray, gravity: tuple, model_error: float, where: str,
                 advice: str = ADVICE) -> None:  # fmt: skip
    """Refuse, in one line naming every joint short of effort and why.

    Args:
        robot: the controller's model (:class:`armrl.robot.model.Robot`).
        needed: what the reference needs at most per joint, model error and disturbance
            included ``(n,)`` [N m or N].
        gravity: ``(load, at_rest)``: the largest gravity load of each joint along the
            reference, and what holding it needs with the model error (Coulomb friction
            included), ``(n,)`` each.
        model_error: the share of the model's torque it may miss (0.2: 20 %).
        where: what the line starts with, the error's ``subject`` (``gains = "auto"``).
        advice: what to change where the reference asks too much (its kind's ``slower``).

    Raises:
        ArmrlError: some joint's effort limit is below ``needed``.
    """
    effort, (load, at_rest) = robot.effort, gravity
    over = np.nonzero(needed > effort)[0]
    if not over.size:
        return
    heavy, holding, short = [], [], []
    for j in over:
        name, unit = robot.joint_names[j], robot.units[j].effort
        if load[j] > effort[j]:
            heavy.append(
                f"joint '{name}' carries a gravity load of {load[j]:.3g} {unit} along the "
                f"reference, above its effort limit {effort[j]:.3g} {unit}"
            )
        elif at_rest[j] > effort[j]:
            holding.append(
                f"joint '{name}' carries a gravity load of {load[j]:.3g} {unit}, which with "
                f"{model_error:.0%} model error needs {at_rest[j]:.3g} {unit} to hold, above its "
                f"effort limit {effort[j]:.3g} {unit}"
            )
        else:
            short.append(
                f"joint '{name}' needs about {needed[j]:.3g} {unit} but its effort limit is "
                f"{effort[j]:.3g} {unit}"
            )
    parts = []
    if heavy:
        parts.append(
            "; ".join(heavy) + ": no reference can fit; check the URDF's effort limits and the "
            "masses the joint carries (the loads are the controller's model's: the URDF's masses "
            "times uncertainty.mass_scale)"
        )
    if holding:
        parts.append(
            "; ".join(holding) + ": a smaller reference cannot help; check the URDF's effort "
            "limits and masses (the loads are the controller's model's: the URDF's masses times "
            "uncertainty.mass_scale), or lower controller.model_error"
        )
    if short:
        parts.append(
            "; ".join(short) + f" (the reference, {model_error:.0%} model error and the stated "
            f"disturbance); {advice}"
        )
    raise ArmrlError("; and ".join(parts), subject=where)
