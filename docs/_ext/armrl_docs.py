"""The generated pages of armrl's documentation, and the one place that names internal modules.

Everything the docs say about armrl's internals goes through :data:`INTERNAL` (module paths)
below: the scenario readers whose keys the reference lists, the command line's parser, the
summary's dataclasses. After a move of armrl's modules, this dict is the one edit.

The scenario reference is generated from the readers themselves: the keys of each table are
the ones the readers' own "unknown key" hint lists (:class:`Table` records every key a reader
asks about), their types and limits are recorded by a :class:`Reader` that notes each typed
read (a sentinel value stops the read there), and their defaults are the fields of the spec
dataclasses. Only units and one-line descriptions are written by hand, in
``docs/reference/scenario_keys.toml``; a key a reader accepts without a description there, or a
description of a key no reader accepts, stops the build.
"""

from __future__ import annotations

import dataclasses
import importlib
import re
import tomllib
from pathlib import Path

#: Every internal module path the docs use (the public API is ``armrl.<name>``).
INTERNAL = {
    "cli": "armrl.cli",  # the parser-building function below
    "cli_parser": "_parser",
    "files": "armrl.scenario.files",  # parse_dict, TOP_LEVEL, SECTIONS: the top level
    "resolve": "armrl.scenario.resolve",  # resolve(): every section's reader
    "reader": "armrl.scenario.reader",  # Reader, the typed reads
    "specs": "armrl.scenario.specs",  # the sections' dataclasses (defaults)
    "sensors": "armrl.sensors",  # SensorSpec
    "faults": "armrl.faults",  # FaultSpec
    "reference": "armrl.reference",  # REFERENCES
    "disturbance": "armrl.disturbance",  # DISTURBANCES
    "basis": "armrl.basis",  # BASES
    "summary": "armrl.summary",  # summary_keys, Tracking
}

#: Internal paths named in the pages' prose, as MyST substitutions (``{{ p_armrl_sensors }}``).
MENTIONS = {
    "p_armrl_gains_design_gains": "`armrl.gains.design_gains`",
    "p_armrl_controllers_rise_py": "`armrl/controllers/rise.py`",
    "p_armrl_controllers_friction": "`armrl.controllers.friction`",
    "p_armrl_integrators_friction_solve": "`armrl.integrators.friction_solve`",
    "p_armrl_sensors": "`armrl.sensors`",
    "p_armrl_controllers_watchdog": "`armrl.controllers.watchdog`",
    "p_armrl_controllers_safety_kernel_py": "`armrl/controllers/safety_kernel.py`",
    "p_armrl_joint_limits": "`armrl.joint_limits`",
    "p_armrl_controllers_step_kernel_py": "`armrl/controllers/step_kernel.py`",
    "p_armrl_integrators_py": "`armrl/integrators.py`",
    "p_armrl_figure_workers_py": "`armrl/figure_workers.py`",
    "p_armrl_bench_py": "`armrl/bench.py`",
    "p_armrl_xacro_sandbox": "`armrl.xacro_sandbox`",
    "p_armrl_summary_summary": "`armrl.summary.Summary`",
    "p_armrl_viz_server": "`armrl.viz.server`",
    "p_armrl_scenario_files_parse_file": "`armrl.scenario.files.parse_file`",
    "p_armrl_scenario_alternatives_alternatives": "`armrl.scenario.alternatives.ALTERNATIVES`",
    "p_armrl_reference_references": "`armrl.reference.REFERENCES`",
    "p_armrl_disturbance_disturbances": "`armrl.disturbance.DISTURBANCES`",
    "p_armrl_basis_bases": "`armrl.basis.BASES`",
    "p_armrl_basis_custombasis_psi_n": "`armrl.basis.CustomBasis(psi, n)`",
    "p_armrl_engines_make_plant_scenario_d": "`armrl.engines.make_plant(scenario, d)`",
    "p_armrl_scenario_write_scenario": "`armrl.scenario.write_scenario`",
}

#: Where each stage of a run lives (module paths: after a move, edit here).
DATA_FLOW = """\
```
scenario file → tables              armrl/scenario/files.py    (parse: extends, overrides; no robot)
  robot (URDF/xacro → Pinocchio)    armrl/robot_source.py, armrl/urdf.py, armrl/robot.py (once)
  → resolved scenario               armrl/scenario/resolve.py  (sections against the robot)
  → reference + exosystem           armrl/reference.py
  → controller                      armrl/controllers/  (sliding variable, RISE, actor–critic,
                                                         model feedforward; step_kernel.py and
                                                         learning_kernel.py: the compiled step)
        basis ψ                     armrl/basis/         (basis/polynomial.py: terms written in
                                                         the scenario; pairs.py, paper.py: the
                                                         bases compiled into the step)
        gains                       armrl/gains.py      (RISE gains designed from the robot)
  → simulator (fixed step, ZOH)     armrl/simulate.py   (one loop for every command)
        plant                       armrl/plant.py      (true model + friction + d(t); RK4 in
                                                         place: armrl/integrators.py), or
                                    armrl/mujoco_plant.py (the URDF in MuJoCo; armrl/engines.py)
  → summary, result                 armrl/summarize.py → armrl/summary.py (typed summary.json),
                                    armrl/tracking.py, armrl/plant_check.py (V̂ on the plant),
                                    armrl/results.py (result.npz), armrl/printout.py (stdout)
  → run folder, figures, playback   armrl/run_folder.py, armrl/plots.py, armrl/viz/ (drawn by
                                    workers started before the run: armrl/figure_workers.py)
```

Around it: `armrl/build.py` turns a resolved scenario into the run's objects (its random draws
are listed in `armrl/seeds.py`, one stream each), `armrl/kinds.py` holds the registries of the
kinds a scenario names (references, disturbances, bases), `armrl/ground_truth.py` gives the exact
answer for any robot, `armrl/compare.py` the baselines (controllers like any other, run by the
same loop), `armrl/faults.py` the faults, `armrl/sweep.py` and `armrl/bench.py` the Monte Carlo
and the benchmarks, `armrl/cli.py` the command line. A test checks that the package has no
import cycle and no module over 400 lines, and that only `armrl/simulate.py` steps a plant.

"""

DOCS = Path(__file__).resolve().parents[1]
KEYS_FILE = DOCS / "reference" / "scenario_keys.toml"
GENERATED = DOCS / "reference" / "generated"
ROBOT = "ur5"  # six joints, so n, 2n and N read apart in the shapes
BASE_SCENARIO = DOCS.parent / "scenarios" / "track.toml"
HAND_GAINS = {"lambda1": 5.0, "lambda2": 10.0, "ks": 10.0, "gamma1": 10.0}  # no design: fast


def module(name: str):
    """The internal module ``INTERNAL[name]``."""
    return importlib.import_module(INTERNAL[name])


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


def recording_reader(base):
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
                except Exception:  # noqa: BLE001 - _Probed, or a check the probe cannot pass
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
        self.robot = armrl.load_robot(ROBOT)
        base = files.parse_file(BASE_SCENARIO, {"duration": 1.0})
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
        from armrl.errors import ScenarioError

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
        except Exception:  # noqa: BLE001 - _Probed, or a check before the typed read
            pass

    def table_keys(self, path: str, content: dict) -> set[str]:
        """The keys the readers accept in the table at ``path``, with ``content`` in it."""
        keys = self._hint(_place(self.base, path, {**content, "frobnicate": 1}))
        for key in sorted(keys):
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
    return out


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


# ---------------------------------------------------------------- the other generated pages


def api_reference() -> str:
    """The MyST text of the API page: an autodoc entry for every name in ``armrl.__all__``."""
    import armrl

    out = ["```{eval-rst}"]
    for name in sorted(armrl.__all__, key=str.lower):
        if name == "__version__":
            out += [".. py:data:: armrl.__version__", "",
                    f"   armrl's version, ``{armrl.__version__}``.", ""]  # fmt: skip
            continue
        obj = getattr(armrl, name)
        if isinstance(obj, type):
            out += [f".. autoclass:: armrl.{name}", "   :members:", "   :show-inheritance:", ""]
        else:
            out += [f".. autofunction:: armrl.{name}", ""]
    return "\n".join([*out, "```", ""])


def cli_reference() -> str:
    """The MyST text of the CLI page: sphinx-argparse on the parser-building function."""
    return "\n".join(
        [
            "```{argparse}",
            f":module: {INTERNAL['cli']}",
            f":func: {INTERNAL['cli_parser']}",
            ":prog: armrl",
            "```",
            "",
        ]
    )


def cli_parser():
    """The command line's parser, as ``armrl`` builds it."""
    return getattr(module("cli"), INTERNAL["cli_parser"])()


PAGES = {
    "data_flow.md": lambda: DATA_FLOW,
    "scenario_tables.md": scenario_reference,
    "api_entries.md": api_reference,
    "cli_entries.md": cli_reference,
}


def write_pages(app=None) -> None:
    """Write the generated pages (only those whose text changed, so Sphinx keeps its cache)."""
    GENERATED.mkdir(parents=True, exist_ok=True)
    for name, make in PAGES.items():
        path = GENERATED / name
        text = make()
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")


def missing_reference(app, env, node, contnode):
    """Resolve ``armrl.<internal path>.Name`` to the public ``armrl.Name`` where there is one.

    Other internal paths (modules the API reference does not document) are shown as code,
    without a link; anything else is left to Sphinx (and nitpicky reports it).
    """
    from docutils import nodes

    import armrl

    target = node.get("reftarget", "").lstrip("~")
    if node.get("refdomain") != "py":
        return None
    if not target.startswith("armrl."):
        # a short name in an armrl docstring (``TermError``, ``SERIES``): an internal object
        context = node.get("py:module") or ""
        if context.startswith("armrl") and "." not in target and _internal(target):
            return nodes.literal(target, contnode.astext())
        return None
    name = target.rsplit(".", 1)[-1]
    if name in armrl.__all__ and target != f"armrl.{name}":
        domain = env.get_domain("py")
        return domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"],
                                   f"armrl.{name}", node, contnode)  # fmt: skip
    parts = target.split(".")
    if len(parts) >= 3 and parts[1] in armrl.__all__:  # armrl.Class.attribute, not documented
        return None
    return nodes.literal(target, contnode.astext())


def _internal(name: str) -> bool:
    """Whether ``name`` is defined in a module of armrl, or is an attribute of a public class."""
    import sys

    import armrl

    if any(
        hasattr(getattr(armrl, n), name)
        for n in armrl.__all__
        if isinstance(getattr(armrl, n), type)
    ):
        return True
    modules = [m for k, m in sys.modules.items() if k.startswith("armrl") and m is not None]
    return any(name in vars(m) for m in modules)


def setup(app):
    """The Sphinx extension: generated pages before reading, internal references resolved."""
    app.connect("builder-inited", write_pages)
    app.connect("missing-reference", missing_reference)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
