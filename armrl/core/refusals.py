"""A scenario table's problem in one line, in the readers' words, from pydantic's errors.

:func:`armrl.core.schema.parse` validates a table against its model; :func:`refusal` picks the
first problem of the table and words it: two keys one ``excludes``, an unknown key with the keys
known, a list's wrong entry, a bound the value breaks, the forms a key may take.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def plain(value: Any) -> Any:
    """``value`` with NumPy arrays and scalars as lists and numbers (a scenario from Python)."""
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    return value


def refusal(model, table: dict, errors: list[dict]) -> tuple[str, str] | None:
    """The key path (within ``table``) and the one-line problem of a table, or None.

    ``model`` is the table's :class:`armrl.core.schema.Section`.

    A key given with one it ``excludes`` comes first; then an unknown key, its hint naming the
    model's keys and those the table's reader took before (a
    :class:`armrl.scenario.reader.Table`'s ``asked``: ``kind``, ``blend``); then the first
    key's error (``errors``, pydantic's):
    a list's wrong entry where there is one, else a bound the value breaks, else the forms the
    key may take.
    """
    for name, field in model.model_fields.items():
        extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
        other = next((k for k in extra.get("excludes", ()) if k in table), None)
        if name in table and other is not None:
            return name, f"give {name} or {other}, not both"
    for error in errors:
        if error["type"] == "extra_forbidden":
            asked = {k for k in getattr(table, "asked", ()) if isinstance(k, str)}
            known = ", ".join(sorted(set(model.model_fields) | asked))
            return str(error["loc"][0]), f"unknown key; known keys here are: {known}"
    if not errors:
        return None
    mine = [e for e in errors if e["loc"][:1] == errors[0]["loc"][:1]]
    inner = [e for e in mine if any(isinstance(part, int) for part in e["loc"])]
    bounds = [e for e in mine if not e["type"].endswith("_type")]
    error = (inner or bounds or mine)[0]
    name = str(error["loc"][0]) if error["loc"] else ""
    if len(mine) > 1 and not (inner or bounds):  # no form of a union fits
        value = error["input"]
        return name, f"must be {_forms(model, name)}, got {type(value).__name__} {value!r}"
    parts = _parts(model, error["loc"])
    path = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in parts)
    return path.removeprefix("."), _wording(error, model.model_fields.get(name))


def _parts(model, loc: tuple) -> list:
    """``loc`` without the tags pydantic gives a union's forms (``'list[float]'``)."""
    fields, out = set(model.model_fields), list(loc[:1])
    for part in loc[1:]:
        if isinstance(part, int) or part in fields:
            out.append(part)
    return out


def _forms(model, name: str) -> str:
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
