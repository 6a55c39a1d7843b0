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

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, WithJsonSchema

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
        params, errors = model.model_validate({k: plain(v) for k, v in table.items()}), []
    except ValidationError as exc:
        params, errors = None, exc.errors()
    refused = refusal(model, table, errors)
    if refused is not None:
        path = ".".join(part for part in (where, refused[0]) if part)
        raise ScenarioError(source, path.replace(".[", "["), refused[1])
    return params


# ------------------------------------------------ the kinds' forms and refusals in words


#: A callable (only a scenario given in Python holds one; a file cannot).
Function = Annotated[Callable, WithJsonSchema({"description": "a callable, in Python only"})]


def per_joint(**limits: Any) -> Any:
    """The form :data:`PerJoint` with each entry within ``limits`` (``gt=0``, ``ge=0, le=1``)."""
    entry = Annotated[float, Field(allow_inf_nan=False, **limits)]
    return entry | list[entry]


def checked(schema: dict) -> Any:
    """A value its kind checks itself (a basis's terms), described to editors by ``schema``."""
    return Annotated[Any, WithJsonSchema(schema)]


def plain(value: Any) -> Any:
    """``value`` with NumPy arrays and scalars as lists and numbers (a scenario from Python)."""
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    return value


def refusal(model: type[Section], table: dict, errors: list[dict]) -> tuple[str, str] | None:
    """The key path (within the table) and the one-line problem of a table, or None.

    An unknown key comes first, its hint naming the model's keys and those the table's reader
    took before (a :class:`armrl.scenario.reader.Table`'s ``asked``: ``kind``, ``blend``); then
    a key given with one it ``excludes``; then the first key's error (``errors``, pydantic's):
    a list's wrong entry where there is one, else a bound the value breaks, else the forms the
    key may take.
    """
    for error in errors:
        if error["type"] == "extra_forbidden":
            asked = {k for k in getattr(table, "asked", ()) if isinstance(k, str)}
            known = ", ".join(sorted(set(model.model_fields) | asked))
            return str(error["loc"][0]), f"unknown key; known keys here are: {known}"
    for name, field in model.model_fields.items():
        extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
        other = next((k for k in extra.get("excludes", ()) if k in table), None)
        if name in table and other is not None:
            return name, f"give {name} or {other}, not both"
    if not errors:
        return None
    mine = [e for e in errors if e["loc"][:1] == errors[0]["loc"][:1]]
    inner = [e for e in mine if any(isinstance(part, int) for part in e["loc"])]
    bounds = [e for e in mine if not e["type"].endswith("_type")]
    error = (inner or bounds or mine)[0]
    name = str(error["loc"][0]) if error["loc"] else ""
    if len(mine) > 1 and error is mine[0] and not (inner or bounds):  # no form of a union fits
        value = error["input"]
        return name, f"must be {_forms(model, name)}, got {type(value).__name__} {value!r}"
    parts = _parts(model, error["loc"])
    path = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in parts)
    return path.removeprefix("."), _wording(error, model.model_fields.get(name))


def _parts(model: type[Section], loc: tuple) -> list:
    """``loc`` without the tags pydantic gives a union's forms (``'list[float]'``)."""
    fields, out = set(model.model_fields), list(loc[:1])
    for part in loc[1:]:
        if isinstance(part, int) or part in fields:
            out.append(part)
    return out


def _forms(model: type[Section], name: str) -> str:
    """A key's forms in words, from its JSON Schema (``a number or a list of numbers``)."""
    words = {"number": "a number", "integer": "a whole number", "boolean": "true, false",
             "string": "a string", "array": "a list", "object": "a table"}  # fmt: skip
    items = {"number": " of numbers", "string": " of strings", "object": " of tables"}

    def word(form: dict) -> str:
        text = words.get(form.get("type", ""), "")
        return text + items.get(form.get("items", {}).get("type"), "") if text == "a list" else text

    schema = model.model_json_schema()["properties"][name]
    forms = list(dict.fromkeys(w for w in map(word, schema.get("anyOf", [schema])) if w))
    return ", ".join(forms[:-1]) + " or " + forms[-1] if len(forms) > 1 else "".join(forms)


#: pydantic's bounds, as the messages write them.
_BOUNDS = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
           "less_than_equal": "<="}  # fmt: skip
#: pydantic's type errors: what the value must be.
_TYPES = {"float_type": "a number", "int_type": "a whole number", "bool_type": "true or false",
          "string_type": "a string", "list_type": "a list", "dict_type": "a table",
          "callable_type": "a callable (in a scenario given in Python)"}  # fmt: skip


def _wording(error: dict, field) -> str:
    """One pydantic error in the readers' words: what the value must be, and what it is.

    A bound of a key bounded on both sides is written as its interval (``in (0, 1]``).
    """
    value, ctx, kind = error.get("input"), error.get("ctx", {}), error["type"]
    if kind == "missing":
        return "is required"
    if kind in _BOUNDS:
        return f"must be {_interval(field) or _BOUNDS[kind] + ' ' + _number(ctx)}, got {value:g}"
    if kind == "finite_number":
        return f"must be finite, got {value}"
    if kind == "literal_error":
        expected = ctx["expected"].replace(" or ", ", ").replace("'", "")
        return f"must be one of {expected}; got {value!r}"
    if kind in ("too_short", "too_long"):
        least = "at least" if kind == "too_short" else "at most"
        count = ctx.get("min_length" if kind == "too_short" else "max_length")
        entries = "entry" if count == 1 else "entries"
        return f"must have {least} {count} {entries}, got {len(value)}: {value!r}"
    if kind in _TYPES:
        return f"must be {_TYPES[kind]}, got {type(value).__name__} {value!r}"
    return f"{error['msg'][0].lower()}{error['msg'][1:]}, got {value!r}"


def _number(ctx: dict) -> str:
    return f"{next(iter(ctx.values())):g}"


def _interval(field) -> str:
    """``in (0, 1]`` for a field bounded on both sides, else ``""``."""
    marks = {type(m).__name__: m for m in getattr(field, "metadata", ())}
    low = marks.get("Gt") or marks.get("Ge")
    high = marks.get("Lt") or marks.get("Le")
    if low is None or high is None:
        return ""
    lo = f"({low.gt:g}" if "Gt" in marks else f"[{low.ge:g}"
    hi = f"{high.lt:g})" if "Lt" in marks else f"{high.le:g}]"
    return f"in {lo}, {hi}"
