"""Scenario keys declared once: each key's type, default, range, unit, description, exclusions.

Every table of a scenario file is a :class:`Section` (a pydantic model): its fields are the
table's keys, declared with :func:`key`. The parsing, the defaults, the documentation's tables
and the JSON Schema ``armrl schema`` prints are all generated from these models. A kind of a
registry (:mod:`armrl.core.kinds`) declares its own keys as a ``Params`` section.

Values that depend on the robot (a number or one per joint, a fraction of each joint's range)
are typed here by their form and resolved against the robot by the kind or section that reads
them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Annotated, Any, TypeVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError, WithJsonSchema

from armrl.core.errors import ScenarioError
from armrl.core.refusals import plain, refusal

#: A finite number (an integer is one too; ``true`` is not).
Number = Annotated[float, Field(allow_inf_nan=False)]
#: A number, or a list of numbers (one per joint, resolved against the robot).
PerJoint = Number | list[Number]
#: A number, a list (its diagonal), or a list of lists (a matrix), resolved against the robot.
Matrix = Number | list[Number] | list[list[Number]]


class Section(BaseModel):
    """A scenario table: its keys are the fields; any other key is refused.

    Numbers are strict (``true`` is not a number, ``"1"`` is not one either); an integer is a
    number.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


S = TypeVar("S", bound=Section)


def key(
    default: Any = ...,
    *,
    doc: str,
    unit: str = "",
    excludes: tuple[str, ...] = (),
    **limits: Any,
) -> Any:
    """A scenario key: a pydantic field with its description, unit and exclusions.

    Args:
        default: the value where the file gives none (``...``: the key is required).
        doc: one line for the reference documentation and the JSON Schema's ``description``.
        unit: the unit of the value (``"s"``, ``"rad/s"``, ``"N m"``; ``""``: none).
        excludes: the keys of the same table that cannot be given with this one.
        **limits: pydantic's bounds (``gt``, ``ge``, ``lt``, ``le``, ``min_length``, ...).
    """
    extra = {}
    if unit:
        extra["unit"] = unit
    if excludes:
        extra["excludes"] = list(excludes)
    return Field(default, description=doc, json_schema_extra=extra or None, **limits)


def parse(model: type[S], table: dict, source: str, where: str) -> S:
    """``table`` read as ``model``; the first problem raised as one :class:`ScenarioError`.

    Args:
        model: the section's model.
        table: the file's table (its keys as written).
        source: the scenario's source, for the message.
        where: the table's key path (``"simulation"``, ``"reference"``), for the message.

    Raises:
        ScenarioError: naming the key's path, the value, what is allowed.
    """
    try:
        params, errors = model.model_validate({k: plain(v) for k, v in table.items()}), []
    except ValidationError as exc:
        params, errors = None, exc.errors()
    refused = refusal(model, table, errors)
    if refused is not None:
        path = ".".join(part for part in (where, refused[0]) if part)
        raise ScenarioError(source, path.replace(".[", "["), refused[1])
    return params


# ------------------------------------------------ forms of the kinds' keys


#: A callable (only a scenario given in Python holds one; a file cannot).
Function = Annotated[Callable, WithJsonSchema({"description": "a callable, in Python only"})]


def per_joint(**limits: Any) -> Any:
    """The form :data:`PerJoint` with each entry within ``limits`` (``gt=0``, ``ge=0, le=1``)."""
    entry = Annotated[float, Field(allow_inf_nan=False, **limits)]
    return entry | list[entry]


def checked(schema: dict) -> Any:
    """A value its kind checks itself (a basis's terms), described to editors by ``schema``."""
    return Annotated[Any, WithJsonSchema(schema)]
