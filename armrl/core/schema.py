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

from typing import Annotated, Any, TypeVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from armrl.core.errors import ScenarioError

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
        return model.model_validate(dict(table))
    except ValidationError as exc:
        error = exc.errors()[0]
        path = ".".join(str(part) for part in (where, *error["loc"]) if part != "")
        raise ScenarioError(source, path, _problem(model, error)) from None


def _problem(model: type[Section], error: dict) -> str:
    """One line for a pydantic error: what is wrong with the value and what is allowed."""
    if error["type"] == "extra_forbidden":
        known = ", ".join(sorted(model.model_fields))
        return f"unknown key; known keys here are: {known}"
    if error["type"] == "missing":
        return "is required"
    return f"{error['msg'].lower()}, got {error.get('input')!r}"
