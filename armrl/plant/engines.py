"""The physics engines a run's plant can use (``[simulation] engine``), by name."""

from __future__ import annotations

from armrl.core.contracts import Plant
from armrl.plant.mujoco_plant import MujocoPlant, import_mujoco
from armrl.plant.pinocchio_plant import PinocchioPlant

#: Plant classes by engine name; each is a :class:`armrl.core.contracts.Plant`.
ENGINES = {"pinocchio": PinocchioPlant, "mujoco": MujocoPlant}


def check_engine(engine: str) -> None:
    """Refuse, in one line, an engine that is not installed."""
    if engine == "mujoco":
        import_mujoco()


def make_plant(scenario, disturbance) -> Plant:
    """The plant of ``scenario`` in its engine (``[simulation] engine``).

    Args:
        scenario: the resolved scenario (its robot, ``[uncertainty]``, ``[simulation]``).
        disturbance: ``d(t)`` ``(n,)`` [N m] the plant applies (:func:`armrl.scenario_disturbance`).
    """
    return ENGINES[scenario.simulation.engine].from_scenario(scenario, disturbance)
