"""Registries of the kinds a scenario names by ``kind``: references, disturbances and bases.

A kind is one class. It states its name as ``kind``, declares its own keys as ``Params`` (a
:class:`armrl.core.schema.Section`; a kind without one reads any keys its ``read`` knows), reads
its own scenario table with ``read(rd, where, table, robot) -> params`` (checked values, ``rd`` a
:class:`armrl.scenario.reader.Reader`, ``where`` the table's key path, ``robot`` the model the
values are resolved against), and is built by ``build(params, context)`` where it needs more than
its params (by default ``cls(**params)``): for a disturbance the context is a
:class:`RunContext`, for a basis the controller's robot model. Registering it makes the name
valid in scenario files::

    @DISTURBANCES.register
    class Ramp:
        kind = "ramp"
        ...

A kind declares its keys as ``Params``, a :class:`~armrl.core.schema.Section`: the reference
documentation and the JSON Schema of the scenario list them (:meth:`Registry.params`). A kind
without one reads its table itself and is an open table in the JSON Schema.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armrl.core.schema import Section, parse, section_schema


@dataclass(frozen=True)
class RunContext:
    """What a kind may need to build its object for one run.

    Attributes:
        n: number of joints.
        duration: simulated time [s].
        seed: the run's seed (draw from :func:`armrl.core.seeds.rng` with a stream of your own).
    """

    n: int
    duration: float
    seed: int


@dataclass(frozen=True)
class MotionContext:
    """What a kind that builds its motion before the run reads besides its table.

    A kind asks for it with ``reads_context = True``: its ``read`` is then called as
    ``read(rd, where, table, robot, context)``.

    Attributes:
        folder: the scenario file's folder (None for a scenario given in Python): what a
            relative path in the table is read from.
        start: where the run starts, ``(n,)`` [rad or m], where the scenario fixes it
            (``[initial] q``), else None.
        period: the controller's period [s].
        duration: the run's length [s].
        frame: the frame the reference names (``ReferenceSpec.frame``).
        velocity_limits: ``[controller] velocity_limits`` as the scenario states it
            (``"refuse"`` or ``"warn"``): whether a motion past a velocity limit is refused
            where it is read, naming its row.
    """

    folder: Path | None
    start: np.ndarray | None
    period: float
    duration: float
    frame: str = ""
    velocity_limits: str = "refuse"


class NoParameters:
    """Base of a kind whose table has no keys of its own (``read`` refuses any)."""

    class Params(Section):
        """No keys of its own."""

    @classmethod
    def read(cls, rd, where: str, table: dict, robot) -> dict:
        """No keys."""
        parse(cls.Params, table, rd.source, where)
        return {}


class Registry:
    """The classes of one family (``what``, e.g. ``"disturbance"``), by their ``kind``."""

    def __init__(self, what: str):
        self.what = what
        self._classes: dict[str, type] = {}

    def register(self, cls: type) -> type:
        """Add ``cls`` under ``cls.kind`` (usable as a class decorator); returns ``cls``."""
        kind = getattr(cls, "kind", None)
        if not isinstance(kind, str) or not kind:
            raise TypeError(f"a {self.what} kind needs a class attribute kind = '<name>'")
        if not callable(getattr(cls, "read", None)):
            raise TypeError(f"{self.what} kind '{kind}' needs a classmethod read(rd, where, ...)")
        self._classes[kind] = cls
        return cls

    def names(self) -> tuple[str, ...]:
        """The registered kinds, in the order they were registered."""
        return tuple(self._classes)

    def __contains__(self, kind: str) -> bool:
        return kind in self._classes

    def __getitem__(self, kind: str) -> type:
        return self._classes[kind]

    def params(self, kind: str):
        """The :class:`~armrl.core.schema.Section` of ``kind``'s own keys (its ``Params``).

        None where the kind reads its table itself (it has no ``Params``).
        """
        params = getattr(self._classes[kind], "Params", None)
        return params if isinstance(params, type) and issubclass(params, Section) else None

    def schema(self, shared: type[Section], default: str | None = None, complete=True) -> dict:
        """The JSON Schema of a table of one of these kinds: one branch per kind.

        Each branch is ``kind`` (that kind's name) with the keys ``shared`` declares for every
        kind and the kind's own ``Params``; a kind without ``Params`` is an open table (any
        other key). The branch of ``default`` does not need ``kind``. ``complete=False``: a
        table of a file that extends another (:func:`~armrl.core.schema.section_schema`).
        """
        branches = []
        for kind in self.names():
            schema = section_schema(shared, complete)
            schema["properties"]["kind"] = {"const": kind}
            params = self.params(kind)
            if params is not None:
                own = section_schema(params, complete)
                schema["properties"].update(own.get("properties", {}))
                schema["required"] = own.get("required", [])
                schema["allOf"] = own.get("allOf", [])
            else:
                schema.pop("additionalProperties", None)
            if kind != default:
                schema["required"] = [*schema.get("required", []), "kind"]
            branches.append(
                {k: v for k, v in schema.items() if v not in ([], {}) or k == "properties"}
            )
        doc = (shared.__doc__ or self.what).strip().splitlines()[0]
        return {"type": "object", "description": doc, "anyOf": branches}

    def build(self, kind: str, params: dict, context):
        """The object of ``kind`` built from its ``params`` (and ``context``, where it asks)."""
        cls = self._classes[kind]
        build = getattr(cls, "build", None)
        return build(params, context) if build is not None else cls(**params)
