"""The scenario reference, rendered from the models that declare the scenario's keys.

Every table of a scenario file is a :class:`armrl.core.schema.Section`: the file's own tables
are :data:`armrl.scenario.models.SECTIONS` and :class:`~armrl.scenario.models.TopLevel`, the
kind-bearing ones (``[reference]``, ``[disturbance]``, ``learning.basis``) the keys they share
and each registered kind's ``Params``. Each key's type, limits, unit, default and description are
the model's; a key without a description stops the build. Internal module paths come from
:data:`armrl_docs.INTERNAL`.
"""

from __future__ import annotations

import inspect
import re
from types import UnionType
from typing import Annotated, Any, Literal, Union, get_args, get_origin

from armrl_docs import module
from pydantic_core import PydanticUndefined

#: The kind-bearing tables: ``(table, module of the registry, registry, module and name of the
#: keys every kind shares)``.
KINDS = (
    ("reference", "reference", "REFERENCES", "reference", "ReferenceShared"),
    ("disturbance", "disturbance", "DISTURBANCES", "disturbance", "DisturbanceShared"),
    ("learning.basis", "basis", "BASES", "models", "BasisShared"),
)

# ---------------------------------------------------------------- the tables


def tables() -> list[tuple[str, str, list]]:
    """Every table a scenario has: ``(name, path, [(key, model), ...])``, keys in order."""
    models = module("models")
    out = [("top level", "", _keys(models.TopLevel))]
    for section in module("files").SECTIONS:
        if section in models.SECTIONS:
            out.append((section, section, _keys(models.SECTIONS[section])))
        for path, where, registry, home, shared in KINDS:
            if path.split(".")[0] == section:
                out += _kind_tables(path, getattr(module(where), registry),
                                    getattr(module(home), shared))  # fmt: skip
        if section == "learning":  # a polynomial basis's families of monomials
            family = module("basis").BASES["polynomial"].Monomials
            out.append(("learning.basis.monomials", "learning.basis.monomials", _keys(family)))
    return out


def _keys(model) -> list:
    return [(name, model) for name in model.model_fields]


def _kind_tables(path: str, registry, shared) -> list:
    out = []
    for kind in registry.names():
        params = registry.params(kind)
        keys = _keys(shared) + (_keys(params) if params is not None else [])
        out.append((f"{path} ({kind})", path, keys))
    return out


def _note(name: str) -> str:
    """The text above a table: its model's docstring past the first line (or the kind's)."""
    models = module("models")
    model = models.SECTIONS.get(name) or (models.TopLevel if name == "top level" else None)
    found = re.match(r"^(.*) \((.*)\)$", name)
    if found:
        path, kind = found.groups()
        where, registry = next((w, r) for p, w, r, _, _ in KINDS if p == path)
        model = getattr(module(where), registry).params(kind)
        if model is None:
            return "This kind reads its table itself (it declares no `Params`)."
    lines = inspect.cleandoc(model.__doc__ or "").splitlines()[1:] if model is not None else []
    return " ".join(line.strip() for line in lines if line.strip())


# ---------------------------------------------------------------- one key's cells


def type_text(annotation: Any) -> str:
    """The type of a key in words: ``number or list of numbers``, ``"rk4" or "euler"``."""
    origin, args = get_origin(annotation), get_args(annotation)
    if origin is Annotated:
        return type_text(args[0])
    if origin in (Union, UnionType):
        return " or ".join(type_text(a) for a in args if a is not type(None))
    if origin is Literal:
        return " or ".join(f'"{a}"' for a in args)
    if origin is list:
        inner = type_text(args[0]) if args else "values"
        return f"list of {_plural(inner)}"
    names = {float: "number", int: "integer", bool: "boolean", str: "string", dict: "table"}
    return names.get(annotation, "a value; in Python, an object")


def _plural(text: str) -> str:
    words = {"number": "numbers", "integer": "integers", "string": "strings",
             "boolean": "booleans", "table": "tables"}  # fmt: skip
    return words.get(text, text.replace("list of", "lists of", 1))


#: pydantic's bounds (annotated_types' ``Gt``, ...) by their class's name: attribute, sign.
_SIGNS = {"Gt": ("gt", ">"), "Ge": ("ge", "≥"), "Lt": ("lt", "<"), "Le": ("le", "≤")}


def _number(value) -> str:
    return str(value) if isinstance(value, int) else f"{value:g}"


def _bounds(annotation: Any, metadata=()) -> list[str]:
    """The bounds pydantic checks on a value of ``annotation`` (every branch, each once)."""
    out = []
    for item in metadata:
        if type(item).__name__ in _SIGNS:
            name, sign = _SIGNS[type(item).__name__]
            out.append(f"{sign} {_number(getattr(item, name))}")
        out += _bounds(None, getattr(item, "metadata", ()))  # a FieldInfo's own
    origin, args = get_origin(annotation), get_args(annotation)
    if origin is Annotated:
        out += _bounds(args[0], args[1:])
    elif origin in (Union, UnionType, list):
        for arg in args:
            out += _bounds(arg)
    return list(dict.fromkeys(out))


def json_type_text(schema: dict) -> str:
    """A JSON Schema's type in words: ``list of strings``, ``"M"``, ``table or list of tables``."""
    if "anyOf" in schema:
        return " or ".join(json_type_text(s) for s in schema["anyOf"])
    if "enum" in schema:
        return " or ".join(f'"{v}"' for v in schema["enum"])
    names = {"number": "number", "integer": "integer", "string": "string", "boolean": "boolean",
             "object": "table"}  # fmt: skip
    if schema.get("type") == "array":
        return f"list of {_plural(json_type_text(schema.get('items', {})))}"
    return names.get(schema.get("type", ""), "a value; in Python, an object")


def limits_text(model, name: str) -> str:
    """The bounds of key ``name`` of ``model``, and what it cannot be given with."""
    schema = module("schema")
    info = model.model_fields[name]
    out = _bounds(info.annotation, info.metadata)
    out += [f"not with `{other}`" for key, other, _ in schema.exclusions(model) if key == name]
    out += [f"exactly one of {', '.join(f'`{k}`' for k in group)}"
            for group in model.one_of if name == group[0]]  # fmt: skip
    return ", ".join(out)


def show(value) -> str:
    """A default as a file writes it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(show(v) for v in value) + "]"
    if isinstance(value, dict):
        return str(value) if value else "—"
    return str(value)


def default_text(model, name: str) -> str:
    """``required``, ``—`` (none: the key is optional), or the default as a file writes it."""
    default = model.model_fields[name].default
    if default is PydanticUndefined:
        return "required"
    return "—" if default is None else show(default)


def row(model, name: str) -> list[str]:
    """The cells of key ``name``: key, type, limits, unit, default, description."""
    info, schema = model.model_fields[name], module("schema")
    kind = type_text(info.annotation)
    given = [m.json_schema for m in info.metadata if type(m).__name__ == "WithJsonSchema"]
    if given:  # a value its kind checks itself, typed for editors by its JSON Schema
        kind = json_type_text(given[0])
    if name == "kind" and model.__name__.endswith("Shared"):
        kind = "string"
    return [f"`{name}`", kind, limits_text(model, name) or "—", schema.unit_of(model, name) or
            "—", default_text(model, name), info.description or ""]  # fmt: skip


# ---------------------------------------------------------------- the page


def scenario_reference() -> str:
    """The MyST text of the scenario reference: one table per scenario table, every key.

    Raises:
        RuntimeError: a key has no description.
    """
    problems, out = [], []
    for name, path, keys in tables():
        title = "Top level" if not path else f"`[{path}]`" + name.removeprefix(path)
        anchor = "scenario-" + re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-")
        out += [f"({anchor})=", f"## {title}", ""]
        note = _note(name)
        if note:
            out += [note, ""]
        out += [
            "| key | type | limits | unit | default | what it is |",
            "|---|---|---|---|---|---|",
        ]
        for key, model in sorted(keys, key=lambda k: (k[0] != "kind", k[0])):
            cells = row(model, key)
            if not cells[-1]:
                problems.append(f"{name}: {key} has no description")
            out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        out.append("")
    if problems:
        raise RuntimeError("the scenario reference is incomplete:\n" + "\n".join(problems))
    return "\n".join(out)
