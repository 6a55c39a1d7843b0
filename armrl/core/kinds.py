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
from typing import Annotated, Any

import numpy as np
from pydantic import Field, WithJsonSchema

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
        """The JSON Schema of a table of one of these kinds: its branch chosen by ``kind``.

        A kind's branch holds ``kind`` (that kind's name), the keys ``shared`` declares for every
        kind and the kind's own ``Params``; a kind without ``Params`` is an open table (any
        other key). Each branch applies where the table names its kind (``if``/``then``), so a
        validator names the key a branch refuses. Where ``kind`` is left out, the branch of
        ``default`` applies; ``complete=False`` (a table of a file that extends another, see
        :func:`~armrl.core.schema.section_schema`) leaves the kind to the base: the keys of any
        kind are allowed. A key typed :func:`tables_of` this family holds tables of their own
        kind (``$defs``).
        """
        branches = {kind: self._branch(kind, shared, complete) for kind in self.names()}
        absent = branches.get(default) if complete else _any_of_keys(branches.values())
        rules = [
            {"if": {"properties": {"kind": {"const": kind}}, "required": ["kind"]}, "then": branch}
            for kind, branch in branches.items()
        ]
        otherwise = absent or {"required": ["kind"]}
        rules.append({"if": {"not": {"required": ["kind"]}}, "then": otherwise})
        keys = {  # every key, for an editor's completion (each branch checks its own)
            "kind": {**section_schema(shared)["properties"]["kind"], "enum": list(self.names())},
            **_any_of_keys(branches.values())["properties"],
        }
        doc = (shared.__doc__ or self.what).strip().splitlines()[0]
        out = {"type": "object", "description": doc, "properties": keys, "allOf": rules}
        if _refers(out, self.what):  # a table of tables of this family: each one complete
            whole = _resolved(out, self.what) if complete else self.schema(shared, default)
            out["$defs"] = {self.what: {k: v for k, v in whole.items() if k != "$defs"}}
        return _resolved(out, self.what)

    def _branch(self, kind: str, shared: type[Section], complete: bool) -> dict:
        """The schema of a table of ``kind``: the shared keys and the kind's own."""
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
        schema.pop("description", None)
        return {k: v for k, v in schema.items() if v not in ([], {}) or k == "properties"}

    def build(self, kind: str, params: dict, context):
        """The object of ``kind`` built from its ``params`` (and ``context``, where it asks)."""
        cls = self._classes[kind]
        build = getattr(cls, "build", None)
        return build(params, context) if build is not None else cls(**params)


def tables_of(what: str) -> Any:
    """A key holding a list of tables of the family ``what`` (e.g. a sum's ``parts``).

    Each table is read as one of that family's tables, of its own kind; the JSON Schema
    (:meth:`Registry.schema`) types each as such.
    """
    schema = {"type": "array", "minItems": 1, "items": {"type": "object", _TABLES_OF: what}}
    return Annotated[list[dict], Field(min_length=1), WithJsonSchema(schema)]


#: The mark of the items of :func:`tables_of` in a schema, resolved by :meth:`Registry.schema`.
_TABLES_OF = "tablesOf"


def _refers(node: Any, what: str) -> bool:
    """Whether ``node`` (a schema) holds items :func:`tables_of` ``what``."""
    if isinstance(node, dict):
        return node.get(_TABLES_OF) == what or any(_refers(v, what) for v in node.values())
    return isinstance(node, list) and any(_refers(v, what) for v in node)


def _resolved(node: Any, what: str) -> Any:
    """``node`` with the items :func:`tables_of` ``what`` as a ``$ref`` to its ``$defs``."""
    if isinstance(node, dict):
        if node.get(_TABLES_OF) == what:
            return {"$ref": f"#/$defs/{what}"}
        return {k: _resolved(v, what) for k, v in node.items()}
    if isinstance(node, list):
        return [_resolved(v, what) for v in node]
    return node


def _any_of_keys(branches) -> dict:
    """A table of any of ``branches``' kinds: each key any branch allows, no other key.

    Open where a branch is open (a kind without ``Params``); a key two kinds type differently
    takes either type.
    """
    branches = list(branches)
    keys: dict[str, list] = {}
    for branch in branches:
        for name, prop in branch["properties"].items():
            if name != "kind" and prop not in keys.setdefault(name, []):
                keys[name].append(prop)
    out = {"properties": {k: v[0] if len(v) == 1 else {"anyOf": v} for k, v in keys.items()}}
    if all(b.get("additionalProperties") is False for b in branches):
        out["additionalProperties"] = False
    return out
