"""Scenario keys declared once: each key's type, default, range, unit, description, exclusions.

Every table of a scenario file is a :class:`Section` (a pydantic model): its fields are the
table's keys, declared with :func:`key`. The parsing (:func:`parse`), the defaults (of the
resolved specs too: :func:`defaults_of`), the documentation's tables and the JSON Schema
``armrl schema`` prints (:func:`section_schema`) are all generated from these models. A kind of a
registry (:mod:`armrl.core.kinds`) declares its own keys as a ``Params`` section.

Values that depend on the robot (a number or one per joint, a fraction of each joint's range)
are typed here by their form and resolved against the robot by the kind or section that reads
them.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Callable
from types import UnionType
from typing import Annotated, Any, ClassVar, Literal, TypeVar, Union, get_args, get_origin

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, WithJsonSchema

from armrl.core.errors import ScenarioError

#: A finite number (an integer is one too; ``true`` is not).
Number = Annotated[float, Field(allow_inf_nan=False)]


def number(**limits: Any) -> Any:
    """A finite number within pydantic's bounds (``gt``, ``ge``, ``lt``, ``le``)."""
    return Annotated[float, Field(allow_inf_nan=False, **limits)]


def whole(**limits: Any) -> Any:
    """A whole number within pydantic's bounds (``ge``, ``le``)."""
    return Annotated[int, Field(**limits)]


def per_joint(**limits: Any) -> Any:
    """A number or a list of numbers (one per joint, resolved against the robot), each bounded."""
    one = number(**limits)
    return one | list[one]


#: A number, or a list of numbers (one per joint, resolved against the robot).
PerJoint = per_joint()
#: A number, a list (its diagonal), or a list of lists (a matrix), resolved against the robot.
Matrix = Number | list[Number] | list[list[Number]]
#: ``[low, high]``.
Interval = Annotated[list[Number], Field(min_length=2, max_length=2)]
#: A callable (only a scenario given in Python holds one; a file cannot).
Function = Annotated[Callable, WithJsonSchema({"description": "a callable, in Python only"})]


def checked(schema: dict) -> Any:
    """A value its kind checks itself (a basis's terms), described to editors by ``schema``."""
    return Annotated[Any, WithJsonSchema(schema)]


class Section(BaseModel):
    """A scenario table: its keys are the fields; any other key is refused.

    Numbers are strict (``true`` is not a number, ``"1"`` is not one either); an integer is a
    number.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    #: Groups of keys of which a table gives exactly one (each group one value in its forms).
    one_of: ClassVar[tuple[tuple[str, ...], ...]] = ()

    def given(self) -> dict:
        """The keys the file gave, with their values (the defaults left out)."""
        return {k: getattr(self, k) for k in self.model_fields_set}


S = TypeVar("S", bound=Section)


def key(
    default: Any = ...,
    *,
    doc: str,
    unit: str = "",
    excludes: tuple[str, ...] = (),
    why: str | dict[str, str] = "",
    **limits: Any,
) -> Any:
    """A scenario key: a pydantic field with its description, unit and exclusions.

    Args:
        default: the value where the file gives none (``...``: the key is required).
        doc: one line for the reference documentation and the JSON Schema's ``description``.
        unit: the unit of the value (``"s"``, ``"rad/s"``, ``"N m"``; ``""``: none).
        excludes: the keys of the same table that cannot be given with this one.
        why: the problem named at this key where both are given (by default: "give this key or
            the other, not both"); a dict: by the other key.
        **limits: pydantic's bounds (``gt``, ``ge``, ``lt``, ``le``, ``min_length``, ...).
    """
    extra = {}
    if unit:
        extra["unit"] = unit
    if excludes:
        extra["excludes"] = list(excludes)
    if why:
        extra["why"] = why
    return Field(default, description=doc, json_schema_extra=extra or None, **limits)


def unit_of(model: type[Section], name: str) -> str:
    """The unit :func:`key` gave field ``name`` of ``model`` (``""``: none)."""
    extra = model.model_fields[name].json_schema_extra
    return extra.get("unit", "") if isinstance(extra, dict) else ""


def exclusions(model: type[Section]) -> list[tuple[str, str, str]]:
    """``(key, other, why)`` for each exclusion a key of ``model`` declares, in field order."""
    out = []
    for name, info in model.model_fields.items():
        extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
        why = extra.get("why", "")
        for other in extra.get("excludes", ()):
            out.append((name, other, why.get(other, "") if isinstance(why, dict) else why))
    return out


def default_of(model: type[Section], name: str) -> Any:
    """The default of field ``name`` of ``model`` (a copy: a list default is not shared)."""
    return copy.deepcopy(model.model_fields[name].default)


def defaults_of(model: type[Section], **resolved: Any):
    """A class decorator (below ``@dataclass``): the spec's defaults are the model's.

    Each field of the spec that is a key of ``model`` with a default takes that default (a list
    as a tuple), or the value ``resolved`` gives it where the resolved spec holds another form
    (``velocity_cutoff = "auto"`` resolves to None; ``...``: the spec has no default).
    """

    def decorate(cls):
        for name in cls.__annotations__:
            if name in resolved:
                if resolved[name] is not ...:
                    setattr(cls, name, resolved[name])
                continue
            info = model.model_fields.get(name)
            if info is None or info.is_required():
                continue
            value = info.default
            setattr(cls, name, tuple(value) if isinstance(value, list) else value)
        return cls

    return decorate


def plain(value: Any) -> Any:
    """``value`` as the data a file holds: arrays and tuples as lists, NumPy scalars as numbers."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, tuple):
        return [plain(v) for v in value]
    if isinstance(value, list):
        return [plain(v) for v in value]
    return value


def parse(model: type[S], table: dict, source: str, where: str) -> S:
    """``table`` read as ``model``; the first problem raised as one :class:`ScenarioError`.

    The exclusions the keys declare are checked too (two forms of one value refused).

    Args:
        model: the section's model.
        table: the file's table (its keys as written; in Python, arrays and tuples too).
        source: the scenario's source, for the message.
        where: the table's key path (``"simulation"``, ``"reference"``), for the message.

    Raises:
        ScenarioError: naming the key's path, the value, what is allowed.
    """
    if not isinstance(table, dict):
        raise ScenarioError(
            source, where, f"must be a table of keys, got {type(table).__name__} {table!r}"
        )
    data = {k: plain(v) if isinstance(k, str) and k in model.model_fields else v
            for k, v in table.items()}  # fmt: skip
    try:
        parsed, errors = model.model_validate(data), []
    except ValidationError as exc:
        parsed, errors = None, sorted(exc.errors(), key=lambda e: _RANK.get(e["type"], 1))
    if errors and errors[0]["type"] != "missing":  # an unknown key, then a wrong value
        _refuse(model, table, data, errors, source, where)
    _check_forms(model, table, source, where)
    if errors:  # a required key left out
        _refuse(model, table, data, errors, source, where)
    return parsed


def _check_forms(model: type[Section], table: dict, source: str, where: str) -> None:
    """Refuse two keys one excludes, and a group of :attr:`Section.one_of` not given once."""
    for name, other, why in exclusions(model):
        if name in table and other in table:
            problem = why or f"give {name} or {other}, not both"
            raise ScenarioError(source, _path(where, name), problem)
    for group in model.one_of:
        given = [k for k in group if k in table]
        if len(given) != 1:
            both = f" (not both {given[0]} and {given[1]})" if given else ""
            raise ScenarioError(source, _path(where, group[0]),
                                f"give exactly one of {_and(group)}{both}")  # fmt: skip


def _refuse(model, table, data, errors, source, where):
    """Raise the :class:`ScenarioError` of the first of pydantic's ``errors``."""
    field = errors[0]["loc"][0] if errors[0]["loc"] else ""
    mine = [e for e in errors if e["loc"] and e["loc"][0] == field] or errors[:1]
    known = set(model.model_fields) | {k for k in getattr(table, "asked", ()) if
                                       isinstance(k, str)}  # fmt: skip
    info = model.model_fields.get(field)
    allowed = describe(info.annotation) if info is not None else ""
    problem = _problem(mine, data.get(field), known, allowed)
    if mine[0]["type"] == "missing" and info is not None:
        problem += f": {_needed(info, _path(where, str(field)))}"
    raise ScenarioError(source, _path(where, str(field)), problem)


def _needed(info, path: str) -> str:
    """What to give for a required key, from its description (a table: by its name)."""
    text = plain_text(info.description or "")
    extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
    if text and extra.get("unit"):
        text += f" [{extra['unit']}]"
    if describe(info.annotation) == "a table":
        return f"give a [{path}] table ({text})" if text else f"give a [{path}] table"
    return text or f"give {describe(info.annotation)}"


def plain_text(text: str) -> str:
    """A description as plain text: the docs' cross-references as their text, ``x`` as `x`."""
    text = re.sub(r"\{(?:ref|doc)\}`([^`<]*?)\s*(?:<[^>]*>)?`", r"\1", text)
    return text.replace("``", "`")


#: The order the errors of a table are told in: an unknown key first (a typo is why a key seems
#: missing), then a wrong value, then a missing key.
_RANK = {"extra_forbidden": 0, "missing": 2}


def _and(names) -> str:
    return ", ".join(names[:-1]) + f" and {names[-1]}" if len(names) > 1 else names[0]


def _or(names) -> str:
    return ", ".join(names[:-1]) + f" or {names[-1]}" if len(names) > 1 else names[0]


def _path(where: str, name: str) -> str:
    return ".".join(part for part in (where, name) if part)


_NAMES = {float: "a number", int: "a whole number", bool: "true or false", str: "a string",
          dict: "a table"}  # fmt: skip
_PLURALS = {float: "numbers", int: "whole numbers", bool: "booleans", str: "strings",
            dict: "tables"}  # fmt: skip


def describe(annotation: Any, plural: bool = False) -> str:
    """What a value of ``annotation`` is, in words (``"a number or a list of numbers"``)."""
    origin, args = get_origin(annotation), get_args(annotation)
    if origin is Annotated:
        return describe(args[0], plural)
    if origin in (Union, UnionType):
        return _or([describe(a, plural) for a in args if a is not type(None)])
    if origin is Literal:
        options = [f'"{a}"' if isinstance(a, str) else repr(a) for a in args]
        return options[0] if len(options) == 1 else "one of " + ", ".join(options)
    if origin is list:
        inner = describe(args[0], plural=True) if args else "values"
        return f"lists of {inner}" if plural else f"a list of {inner}"
    table = _PLURALS if plural else _NAMES
    return table.get(annotation, "a value" if not plural else "values")


def _show(value: Any) -> str:
    if isinstance(value, bool):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:g}"
    return repr(value)


def _options(error: dict) -> list[str]:
    return re.findall(r"'([^']*)'", str(error.get("ctx", {}).get("expected", "")))


#: pydantic's errors of a value's type (any other is an error of the value: a bound, a length).
_TYPE_ERRORS = {"float_type", "int_type", "int_from_float", "bool_type", "string_type",
                "list_type", "dict_type", "model_type", "literal_error", "none_required",
                "is_instance_of", "callable_type"}  # fmt: skip


def _problem(errors: list[dict], whole: Any, known: set[str], allowed: str) -> str:
    """One line for the pydantic errors of one key: what is wrong and what is allowed."""
    errors = [e for e in errors if e["type"] != "none_required"] or errors  # no None in a file
    first = errors[0]
    if first["type"] == "extra_forbidden":
        return f"unknown key; known keys here are: {', '.join(sorted(known))}"
    if first["type"] == "missing":
        return "is required"
    values = [e for e in errors if e["type"] not in _TYPE_ERRORS]
    if values:
        return _value_problem(values[0], whole)
    if first["type"] == "callable_type":
        return f"must be a callable (in a scenario given in Python), got {whole!r}"
    if len(errors) == 1 and first["type"] == "literal_error" and isinstance(first["input"], str):
        return f"must be one of {', '.join(_options(first))}; got {first['input']!r}"
    if len(errors) == 1 and first["type"] == "literal_error":
        return f"must be a string, got {type(whole).__name__} {whole!r}"
    return f"must be {allowed or 'another value'}, got {type(whole).__name__} {whole!r}"


def _value_problem(error: dict, whole: Any) -> str:
    """One line for an error of the value (its type is right): a bound, a length, finiteness."""
    ctx, value = error.get("ctx", {}), error.get("input")
    entry = any(isinstance(part, int) for part in error["loc"][1:])
    bounds = {"greater_than": (">", "gt"), "greater_than_equal": (">=", "ge"),
              "less_than": ("below", "lt"), "less_than_equal": ("<=", "le")}  # fmt: skip
    if error["type"] in bounds:
        sign, name = bounds[error["type"]]
        if entry:
            return f"every entry must be {sign} {_show(ctx[name])}, got {whole}"
        return f"must be {sign} {_show(ctx[name])}, got {_show(value)}"
    if error["type"] == "finite_number":
        return f"must be finite{' numbers' if entry else ''}, got {_show(value)}"
    if error["type"] in ("too_short", "too_long"):
        least = "at least" if error["type"] == "too_short" else "at most"
        count = ctx.get("min_length" if error["type"] == "too_short" else "max_length")
        rows = [part for part in error["loc"][1:] if isinstance(part, int)]
        where = f"entry {rows[0]} " if rows and value is not whole else ""
        entries = "entry" if count == 1 else "entries"
        if count == 2 and not rows:
            return f"must be [low, high], got {whole!r}"
        return f"{where}must have {least} {count} {entries}, got {len(value)}: {value!r}"
    return f"{error['msg'][:1].lower()}{error['msg'][1:]}, got {whole!r}"


def section_schema(model: type[Section], complete: bool = True) -> dict:
    """The JSON Schema of one table: pydantic's, each exclusion as ``not: required``.

    A group of :attr:`Section.one_of` (exactly one of its keys) is a ``oneOf`` of ``required``.
    ``complete=False`` describes a table of a file that extends another: its required keys may
    come from the base (none is required; two keys of one group are still refused).
    """
    schema = model.model_json_schema()
    schema.pop("title", None)
    for prop in schema.get("properties", {}).values():
        _no_null(prop)
    _finite(schema)
    rules = [{"not": {"required": [a, b]}} for a, b, _ in exclusions(model)]
    for group in model.one_of:
        if complete:
            rules.append({"oneOf": [{"required": [k]} for k in group]})
        else:
            rules += [{"not": {"required": [a, b]}} for a in group for b in group if a < b]
    if rules:
        schema["allOf"] = rules
    if not complete:
        schema.pop("required", None)
    return schema


#: The largest finite number (a float's): the bound that keeps ``inf`` out of a schema's number.
LARGEST = float(np.finfo(float).max)


def _finite(node: Any) -> None:
    """Each number of the schema ``node`` bounded by :data:`LARGEST` on each side without a bound.

    A scenario's numbers are finite; TOML's ``inf`` and ``-inf`` fail these bounds. ``nan``
    fails no comparison, and JSON Schema has no keyword that refuses it: armrl's parsing does.
    """
    if isinstance(node, dict):
        if node.get("type") == "number":
            if "minimum" not in node and "exclusiveMinimum" not in node:
                node["minimum"] = -LARGEST
            if "maximum" not in node and "exclusiveMaximum" not in node:
                node["maximum"] = LARGEST
        for value in node.values():
            _finite(value)
    elif isinstance(node, list):
        for value in node:
            _finite(value)


def _no_null(prop: dict) -> None:
    """A key's schema without pydantic's ``null`` branch (a file leaves the key out instead)."""
    prop.pop("title", None)
    if prop.get("unit") and prop.get("description"):
        prop["description"] += f" [{prop['unit']}]"
    if prop.get("default", 0) is None:
        prop.pop("default")
    branches = [b for b in prop.get("anyOf", ()) if b != {"type": "null"}]
    if "anyOf" in prop:
        prop.pop("anyOf")
        if len(branches) == 1:
            prop.update(branches[0])
        else:
            prop["anyOf"] = branches
