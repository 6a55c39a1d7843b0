"""``armrl schema``: the JSON Schema of a scenario file, for editors.

Save it (``armrl schema > scenario.schema.json``) and begin a scenario file with
``#:schema ./scenario.schema.json``: an editor with TOML support (taplo, Even Better TOML)
then completes and checks its keys. The schema is generated from the models that declare the
keys (:mod:`armrl.scenario.json_schema`).
"""

from __future__ import annotations

import json

from armrl.scenario.json_schema import scenario_schema


def schema_text() -> str:
    """The JSON Schema of a scenario file, as indented JSON text (one trailing newline)."""
    return json.dumps(scenario_schema(), indent=2, ensure_ascii=False) + "\n"
