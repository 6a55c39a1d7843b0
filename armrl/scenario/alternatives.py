"""Values a scenario can state in more than one form, and how ``extends`` merges them.

``amplitude`` or ``amplitude_fraction``, ``R`` or ``R_bandwidth``, hand-set gains or
``gains = "auto"``: each group of :data:`ALTERNATIVES` is one value, and a file gives at most one
form of it (the section readers refuse two). A file that extends another replaces what it states:
a key of the extending file removes the base's other forms of the same value, a ``kind`` other
than the base's (or a Cartesian path's ``shape``) replaces the base's table whole, and a value
that is itself a table
(``learning.basis``) is replaced whole. A base file that gives two forms of one value is refused
with its own name, as the readers refuse the file read.
"""

from __future__ import annotations

from armrl.control.reference import REFERENCES
from armrl.core.errors import ScenarioError
from armrl.core.kinds import Registry
from armrl.core.schema import Section, exclusions
from armrl.plant.disturbance import DISTURBANCES
from armrl.scenario.models import SECTIONS


def _groups(model: type[Section]) -> tuple:
    """The groups of forms of one value a section's keys declare: exclusions and ``one_of``."""
    groups = [((b,), (a,)) for a, b, _ in exclusions(model)]  # the base form first
    groups += [tuple((k,) for k in group) for group in model.one_of]
    return tuple(groups)


def _kind_groups(registry: Registry) -> tuple:
    """The groups of a kind-bearing section: its kinds' own exclusions (one of each pair)."""
    groups: list = []
    for kind in registry.names():
        params = registry.params(kind)
        for group in _groups(params) if params is not None else ():
            if set(group) not in [set(g) for g in groups]:
                groups.append(group)
    return tuple(groups)


ALTERNATIVES: dict[str, tuple[tuple[tuple[str, ...], ...], ...]] = {
    **{name: _groups(model) for name, model in SECTIONS.items() if _groups(model)},
    "reference": _kind_groups(REFERENCES),
    "disturbance": _kind_groups(DISTURBANCES),
}

KINDS = {"reference": "sinusoid", "disturbance": "none"}

#: Keys whose value, a table, an extending file replaces whole rather than key by key.
WHOLE = {"learning": ("basis",)}


def merge(base: dict, child: dict) -> dict:
    """A scenario's tables: ``base``'s, with what ``child`` states replacing what it states."""
    out = dict(base)
    for key, value in child.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge_section(key, out[key], value)
        else:
            out[key] = value
    return out


#: Keys that, within a kind, decide the other keys as a kind does: another value replaces the
#: base's table whole (a Cartesian path's ``shape``).
SUBKINDS = {"reference": ("shape",)}


def _merge_section(section: str, base: dict, child: dict) -> dict:
    default = KINDS.get(section)
    if default is not None and "kind" in child and child["kind"] != base.get("kind", default):
        return dict(child)
    if any(key in child and child[key] != base.get(key) for key in SUBKINDS.get(section, ())):
        return {**({"kind": base["kind"]} if "kind" in base else {}), **child}
    dropped = set()
    for group in ALTERNATIVES.get(section, ()):
        stated = [form for form in group if any(k in child for k in form)]
        if stated:
            dropped.update(k for form in group if form not in stated for k in form)
    if section == "initial" and child.get("q") == "reference":
        dropped.add("dq")  # set by the reference
    out = {k: v for k, v in base.items() if k not in dropped}
    whole = WHOLE.get(section, ())
    for key, value in child.items():
        nested = isinstance(value, dict) and isinstance(out.get(key), dict) and key not in whole
        out[key] = merge(out[key], value) if nested else value
    return out


def check_forms(data: dict, source: str) -> None:
    """Refuse two forms of one value in the tables of one file, naming the file.

    Raises:
        ScenarioError: the file ``source`` states two forms of one value.
    """
    for section, groups in ALTERNATIVES.items():
        table = data.get(section)
        tables = [(section, table)] if isinstance(table, dict) else []
        if section == "disturbance" and isinstance(table, dict):
            parts = table.get("parts")
            if isinstance(parts, list):
                tables += [(f"{section}.parts[{k}]", p) for k, p in enumerate(parts)
                           if isinstance(p, dict)]  # fmt: skip
        for where, values in tables:
            for group in groups:
                given = [next(k for k in form if k in values) for form in group
                         if any(k in values for k in form)]  # fmt: skip
                if len(given) > 1:
                    raise ScenarioError(
                        source, f"{where}.{given[1]}", f"give {given[0]} or {given[1]}, not both"
                    )
    initial = data.get("initial")
    if isinstance(initial, dict) and initial.get("q") == "reference":
        if initial.get("dq", "reference") != "reference":
            raise ScenarioError(
                source, "initial.dq", 'is set by q = "reference"; remove it (or say "reference")'
            )
