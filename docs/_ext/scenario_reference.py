"""The scenario reference, generated from the readers that accept the keys.

The keys of each table are the ones the readers' own "unknown key" hint lists (their ``Table``
records every key a reader asks about), their types and limits are recorded by a ``Reader``
that notes each typed read (a sentinel value stops the read there), and their defaults are the
fields of the spec dataclasses. Only units and one-line descriptions are written by hand, in
``docs/reference/scenario_keys.toml``; a key a reader accepts without a description there, or a
description of a key no reader accepts, stops the build. Internal module paths come from
:data:`armrl_docs.INTERNAL`.
"""

from __future__ import annotations

import dataclasses
import re
import tomllib

from armrl_docs import DOCS, module

KEYS_FILE = DOCS / "reference" / "scenario_keys.toml"
ROBOT = "panda"  # seven joints (its fingers locked), so n, 2n and N read apart in the shapes
BASE_SCENARIO = DOCS.parent / "scenarios" / "track.toml"
HAND_GAINS = {"lambda1": 5.0, "lambda2": 10.0, "ks": 10.0, "gamma1": 10.0}  # no design: fast

# ---------------------------------------------------------------- the readers, recorded


class _Probe:
    def __repr__(self) -> str:
        return "<probe>"


PROBE = _Probe()


class _Probed(Exception):
    """A typed read met :data:`PROBE`: its type is recorded, the read goes no further."""


def _limits(positive=False, nonnegative=False, low=None, high=None) -> str:
    out = []
    if positive:
        out.append("> 0")
    if nonnegative:
        out.append("≥ 0")
    if low is not None:
        out.append(f"≥ {_number(low)}")
    if high is not None:
        out.append(f"≤ {_number(high)}")
    return ", ".join(out)


def _number(value) -> str:
    return str(value) if isinstance(value, int) else f"{value:g}"


def recording_reader(base):  # noqa: C901
    """A subclass of the readers' ``Reader`` that notes the type and limits of each read key."""

    class Recorder(base):
        log: dict = {}
        sizes: dict = {}

        def _note(self, key, kind, limits, value, size=None):
            Recorder.log.setdefault(key, (kind, limits, size))
            if value is PROBE:
                raise _Probed(key)

        def number(self, key, value, *, positive=False, nonnegative=False, low=None, high=None):
            self._note(key, "number", _limits(positive, nonnegative, low, high), value)
            return super().number(key, value, positive=positive, nonnegative=nonnegative,
                                  low=low, high=high)  # fmt: skip

        def fraction(self, key, value):
            self._note(key, "number", "in [0, 1)", value)
            return super().fraction(key, value)

        def integer(self, key, value, *, low=None, high=None):
            self._note(key, "integer", _limits(low=low, high=high), value)
            return super().integer(key, value, low=low, high=high)

        def boolean(self, key, value):
            self._note(key, "boolean", "", value)
            return super().boolean(key, value)

        def string(self, key, value):
            self._note(key, "string", "", value)
            return super().string(key, value)

        def choice(self, key, value, options):
            self._note(key, "string", "one of " + ", ".join(f'"{o}"' for o in options), value)
            return super().choice(key, value, options)

        def array(self, key, value, shape):
            self._note(key, "array", "", value, size=tuple(shape))
            return super().array(key, value, shape)

        def vector(self, key, value, n, *, positive=False, nonnegative=False, high=None):
            limits = _limits(positive, nonnegative)
            limits = ", ".join(x for x in (limits, f"within ±{high:g}" if high else "") if x)
            self._note(key, "vector", limits, value, size=(n,))
            return super().vector(key, value, n, positive=positive, nonnegative=nonnegative,
                                  high=high)  # fmt: skip

        def spd(self, key, value, n, *, high=None):
            limits = "symmetric positive definite" + (f", within ±{high:g}" if high else "")
            self._note(key, "matrix", limits, value, size=(n, n))
            return super().spd(key, value, n, high=high)

        def interval(self, key, value):
            self._note(key, "interval", "low ≤ high", value)
            return super().interval(key, value)

        def function(self, key, value):
            self._note(key, "callable", "in Python only", value)
            return super().function(key, value)

        def keys(self, section, value, spec):
            for key, read in spec.items():  # every key's type, before the real read
                try:
                    read(f"{section}.{key}", PROBE)
                except Exception:
                    pass
            return super().keys(section, value, spec)

    return Recorder


class _Readers:
    """The scenario readers run with :func:`recording_reader`, on one robot."""

    def __init__(self):
        import armrl

        files, resolve = module("files"), module("resolve")
        self.files, self.resolve = files, resolve
        self.recorder = recording_reader(module("reader").Reader)
        base = files.parse_file(BASE_SCENARIO, {"duration": 1.0})
        self.robot = armrl.load_robot(ROBOT, lock=base["lock"])
        controller = {k: v for k, v in base["controller"].items() if k == "feedforward"}
        self.base = {**base, "controller": {**controller, **HAND_GAINS}}
        scenario = self._resolve(self.base)
        self.n, self.size = self.robot.nv, scenario.learning.gamma0.shape[0]

    def _resolve(self, tables):
        saved = self.resolve.Reader, self.files.Reader
        self.resolve.Reader = self.files.Reader = self.recorder
        try:
            return self.resolve.resolve(
                self.files.parse_dict(tables, "<docs>"), "<docs>", self.robot
            )
        finally:
            self.resolve.Reader, self.files.Reader = saved

    def _hint(self, tables) -> set[str]:
        from armrl import ScenarioError

        try:
            self._resolve(tables)
        except ScenarioError as exc:
            found = re.search(r"frobnicate: unknown key; known keys here are: (.*)$", str(exc))
            if found:
                return {k for k in found[1].split(", ") if k}
            raise RuntimeError(f"no key hint for {tables}: {exc}") from exc
        raise RuntimeError(f"an unknown key was accepted in {tables}")

    def _probe(self, tables) -> None:
        try:
            self._resolve(tables)
        except Exception:
            pass

    def table_keys(self, path: str, content: dict) -> set[str]:
        """The keys the readers accept in the table at ``path``, with ``content`` in it."""
        keys = self._hint(_place(self.base, path, {**content, "frobnicate": 1}))
        for key in sorted(keys):  # the keys read outside ``Reader.keys``, one by one
            if f"{path}.{key}" not in self.recorder.log:
                self._probe(_place(self.base, path, {**content, key: PROBE}))
        return keys

    def top_keys(self) -> set[str]:
        """The top level's keys (``extends`` is read from files before the checks)."""
        keys = self._hint({**self.base, "frobnicate": 1})
        for key in sorted(keys - set(self.files.SECTIONS)):
            self._probe({**self.base, key: PROBE})
        return keys | {"extends"}

    def type_of(self, key_path: str) -> tuple[str, str]:
        """``(type, limits)`` as recorded, shapes in ``n`` (joints), ``2n`` and ``N`` (basis)."""
        kind, limits, size = self.recorder.log.get(key_path, ("", "", None))
        if size is None:
            return kind, limits
        names = {self.n: "n", 2 * self.n: "2n", self.size: "N"}
        shape = ", ".join(names.get(s, str(s)) for s in size)
        if kind == "vector":
            return f"number or ({shape},)", limits
        if kind == "matrix":
            return f"({shape}) matrix, or its diagonal", limits
        return f"({shape}) numbers", limits


def _place(base: dict, path: str, content: dict) -> dict:
    """``base`` with the table at ``path`` (``"learning.basis"``) replaced by ``content``."""
    parts = path.split(".")
    out = dict(base)
    node = out
    for part in parts[:-1]:
        node[part] = dict(node.get(part, {}))
        node = node[part]
    node[parts[-1]] = content
    return out


def _kinds(registry: str, attribute: str) -> list[str]:
    return list(getattr(module(registry), attribute).names())


def tables() -> list[tuple[str, str, dict]]:
    """Every table a scenario has: ``(name, path, content that selects it)``."""
    out = [("top level", "", {})]
    for section in module("files").SECTIONS:
        if section == "reference":
            out += [(f"reference ({k})", "reference", {"kind": k})
                    for k in _kinds("reference", "REFERENCES")]  # fmt: skip
        elif section == "disturbance":
            none = [{"kind": "none"}]  # a sum needs a part
            out += [(f"disturbance ({k})", "disturbance", {"kind": k, "parts": none} if k == "sum"
                     else {"kind": k}) for k in _kinds("disturbance", "DISTURBANCES")]  # fmt: skip
        elif section == "cost":
            out.append(("cost", "cost", {"Q": 1.0, "R": 0.1}))
        else:
            out.append((section, section, {}))
        if section == "learning":
            out += [(f"learning.basis ({k})", "learning.basis", {"kind": k})
                    for k in _kinds("basis", "BASES")]  # fmt: skip
            out.append(("learning.basis.monomials", "learning.basis.monomials",
                        {"of": ["e"], "degrees": [2]}))  # fmt: skip
    return out


def accepted_keys() -> dict[str, set[str]]:
    """Every table's name and the keys its readers accept (a test compares the reference)."""
    readers = _Readers()
    return {name: _accepted(readers, name, path, content) for name, path, content in tables()}


def _accepted(readers: _Readers, name: str, path: str, content: dict) -> set[str]:
    if not path:
        return readers.top_keys()
    if path == "learning.basis":  # a table may name its kind (read_basis pops it first)
        return readers.table_keys(path, content) | {"kind"}
    if path == "learning.basis.monomials":
        tables = _place(readers.base, "learning.basis", {"monomials": {**content, "frobnicate": 1}})
        return readers._hint(tables)
    return readers.table_keys(path, content)


# ---------------------------------------------------------------- the scenario reference


def _spec_defaults() -> dict[str, dict]:
    specs = module("specs")
    classes = {
        "simulation": specs.SimulationSpec,
        "initial": specs.InitialSpec,
        "controller": specs.ControllerSpec,
        "learning": specs.LearningSpec,
        "probe": specs.ProbeSpec,
        "uncertainty": specs.UncertaintySpec,
        "sensors": module("sensors").SensorSpec,
        "faults": module("faults").FaultSpec,
    }
    out = {}
    for section, cls in classes.items():
        out[section] = {
            f.name: f.default
            for f in dataclasses.fields(cls)
            if f.default is not dataclasses.MISSING and f.default is not None
        }
    out["controller"].update(_design_defaults())
    return out


def _design_defaults() -> dict:
    """The ``gains = "auto"`` options' defaults: those of :class:`armrl.GainOptions`."""
    import armrl

    control = module("control")
    defaults = {f.name: f.default for f in dataclasses.fields(armrl.GainOptions)}
    return {key: defaults[control._DESIGN_ARGS.get(key, key)]
            for key in ("gain_margin", "model_error", "lambda1_max", "gain_schedule")}  # fmt: skip


def _show(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, tuple):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    return str(value)


def _section_of(name: str) -> str:
    return name.split(" (")[0]


def _described(docs: dict, name: str) -> dict:
    """The hand-written entries of table ``name``: its own, then its section's shared ones."""
    section = _section_of(name)
    kind = re.search(r"\((.*)\)", name)
    shared = docs.get(section, {}) if kind else {}
    own = docs.get(f"{section}.{kind[1]}", {}) if kind else docs.get(section, {})
    return {**{k: v for k, v in shared.items() if isinstance(v, dict)}, **own}


def scenario_reference() -> str:
    """The MyST text of the scenario reference: one table per scenario table, every key.

    Raises:
        RuntimeError: a key a reader accepts has no description, or a description names a key
            no reader accepts.
    """
    docs = tomllib.loads(KEYS_FILE.read_text(encoding="utf-8"))
    readers = _Readers()
    defaults = _spec_defaults()
    problems, out = [], []
    for name, path, content in tables():
        keys = _accepted(readers, name, path, content)
        described = _described(docs, name)
        problems += [f"{name}: {k} has no description in {KEYS_FILE.name}"
                     for k in sorted(keys - set(described))]  # fmt: skip
        problems += [f"{name}: {k} is described but no reader accepts it"
                     for k in sorted(set(described) - keys)]  # fmt: skip
        title = "Top level" if not path else f"`[{path}]`" + name.removeprefix(path)
        anchor = "scenario-" + re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-")
        out += [f"({anchor})=", f"## {title}", ""]
        note = docs.get("tables", {}).get(name)
        if note:
            out += [note, ""]
        out += [
            "| key | type | limits | unit | default | what it is |",
            "|---|---|---|---|---|---|",
        ]
        where = f"{path}." if path else ""
        for key in sorted(keys, key=lambda k: (k != "kind", k)):
            entry = described.get(key, {})
            kind, limits = readers.type_of(where + key)
            kind = entry.get("type", kind) or "—"
            limits = "; ".join(x for x in (limits, entry.get("limits", "")) if x) or "—"
            default = entry.get("default")
            if default is None and key in defaults.get(_section_of(name), {}):
                default = _show(defaults[_section_of(name)][key])
            cells = [f"`{key}`", kind, limits, entry.get("unit", "—"), default or "—",
                     entry.get("doc", "")]  # fmt: skip
            out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        out.append("")
    if problems:
        raise RuntimeError("the scenario reference is out of date:\n" + "\n".join(problems))
    return "\n".join(out)
