"""The JSON Schema of a scenario file, generated from its models, for editors and checks.

``armrl schema`` prints it. A scenario file whose first line is ``#:schema <path or URL>`` (a
TOML comment: armrl reads past it) gets completion and checking from an editor's TOML support
(taplo, Even Better TOML). The schema describes one file: a file that states ``extends`` may
leave out what its base states (no key is required of it), one that does not must be complete.
"""

from __future__ import annotations

import copy

from armrl.control.basis import BASES
from armrl.control.reference import REFERENCES, ReferenceShared
from armrl.core.schema import plain_text, section_schema
from armrl.plant.disturbance import DISTURBANCES, DisturbanceShared
from armrl.scenario.models import SECTIONS, BasisShared, Learning, TopLevel

DIALECT = "https://json-schema.org/draft/2020-12/schema"


def _basis(complete: bool) -> dict:
    """``learning.basis``: a kind's name, or a table of a kind (``terms``: a polynomial).

    The table's branch applies to a table only (``if``/``else``), so a validator names its
    unknown key rather than that neither form fits.
    """
    table = BASES.schema(BasisShared, default="polynomial", complete=complete)
    doc = Learning.model_fields["basis"].description
    kinds = {"type": "string", "enum": list(BASES.names())}
    table = {k: v for k, v in table.items() if k != "description"}
    return {"description": doc, "if": {"type": "string"}, "then": kinds, "else": table}


def _sections(complete: bool) -> dict:
    """The schema of each table of the file, by its name."""
    out = {name: section_schema(model, complete) for name, model in SECTIONS.items()}
    out["learning"]["properties"]["basis"] = _basis(complete)
    out["reference"] = REFERENCES.schema(ReferenceShared, default="sinusoid", complete=complete)
    out["disturbance"] = DISTURBANCES.schema(DisturbanceShared, default="none", complete=complete)
    for name, model in SECTIONS.items():
        out[name]["description"] = (model.__doc__ or name).strip().splitlines()[0]
    return out


def file_schema(complete: bool) -> dict:
    """The schema of one file: complete (no ``extends``) or extending another."""
    schema = section_schema(TopLevel, complete)
    schema["properties"].update(_sections(complete))
    return schema


def scenario_schema() -> dict:
    """The JSON Schema of a scenario file (draft 2020-12).

    Its keys and types are those of a file that extends another (nothing required); a file
    without ``extends`` must also be complete (``$defs/complete``).
    """
    schema = file_schema(complete=False)
    out = {
        "$schema": DIALECT,
        "title": "armrl scenario",
        **schema,
        "description": "A scenario of armrl: what to simulate (`armrl run FILE`).",
        "if": {"not": {"required": ["extends"]}},
        "then": {"$ref": "#/$defs/complete"},
        "$defs": {"complete": file_schema(complete=True)},
    }
    return _hoisted(out)


def _hoisted(schema: dict) -> dict:
    """``schema`` with its nested ``$defs`` at the root and its descriptions as plain text.

    ``$ref`` looks for a definition at the root of the document.
    """
    schema = copy.deepcopy(schema)
    found: dict = {}

    def walk(node):
        if isinstance(node, dict):
            found.update(node.pop("$defs", {}) if node is not schema else {})
            if isinstance(node.get("description"), str):
                node["description"] = plain_text(node["description"])
            for value in node.values():
                walk(value)
        elif isinstance(node, list):
            for value in node:
                walk(value)

    walk(schema)
    schema["$defs"] = {**found, **schema.get("$defs", {})}
    return schema
