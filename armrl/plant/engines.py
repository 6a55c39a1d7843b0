"""The physics engines a run's plant can use (``[simulation] engine``), by name."""

from __future__ import annotations

from armrl.plant.mujoco_plant import MujocoPlant, import_mujoco
from armrl.plant.pinocchio_plant import Plant

#: Plant classes by engine name; each follows :class:`armrl.plant.pinocchio_plant.Plant`'s protocol.
ENGINES = {"pinocchio": Plant, "mujoco": MujocoPlant}


def check_engine(engine: str) -> None:
    """Refuse, in one line, an engine that is not installed."""
    if engine == "mujoco":
        import_mujoco()


def make_plant(scenario, disturbance) -> Plant:
    """The plant of ``scenario`` in its engine."""
    return ENGINES[scenario.simulation.engine](scenario, disturbance)
