"""Move armrl's modules into folders by stage of the data flow, and rewrite every reference.

Run once, at the root of a clean armrl tree (the merged main)::

    python tools/relayout.py            # check, then move and rewrite (stages the result)
    python tools/relayout.py --check    # only the checks: what would move, what is unknown
    python tools/relayout.py --plan     # the table and the folders' docstrings, as Markdown
    python tools/relayout.py --contracts  # the import-linter contracts it appends to pyproject

The move is table-driven (:data:`MOVES`). Before anything changes the script checks that every
entry of ``armrl/`` has a place in the table (a module added since the table was written is
listed and the run stops: give it a row), that no destination exists, that the tree is clean, and
that the files it replaces whole are the versions it was written for. A second run refuses
(``armrl/core/`` exists). Everything is computed in memory first; only then are files moved
(``git mv``) and written.

Rewrites, all word-boundary aware and done in one pass per file (a rewritten name is never
rewritten again): dotted names (``from armrl.x import``, ``import armrl.x``, ``armrl.x.y`` in code
and strings, ``mock.patch``/``monkeypatch`` targets, ``armrl.cli:main``), ``from armrl import x``
of a module, and paths (``armrl/x.py``, ``armrl/x/``, ``"armrl" / "x.py"``). ``armrl.simulate``
not followed by a dot is the function ``armrl/__init__.py`` exports and is left alone (except
after ``from``/``import`` or as a whole quoted string, where it names the module).
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

#: old path under armrl/ -> new path under armrl/ (a module, or a folder moved whole).
#: A row whose old path is absent is skipped (modules other branches add; written ahead).
MOVES: dict[str, str] = {
    # core: the shared vocabulary; imports nothing of armrl
    "errors.py": "core/errors.py",
    "kinds.py": "core/kinds.py",
    "seeds.py": "core/seeds.py",
    "memory.py": "core/memory.py",
    # robot: where a robot comes from, and its Pinocchio model
    "robot.py": "robot/model.py",
    "robot_source.py": "robot/source.py",
    "urdf.py": "robot/urdf.py",
    "mjcf.py": "robot/mjcf.py",
    "mjcf_text.py": "robot/mjcf_text.py",
    "xacro_sandbox.py": "robot/xacro_sandbox.py",
    "units.py": "robot/units.py",
    "data": "robot/data",
    # control: the controller and what it is designed from (controllers/ becomes control/)
    "controllers": "control",
    "basis": "control/basis",
    "gains.py": "control/gains.py",
    "effort_check.py": "control/effort_check.py",
    "reference.py": "control/reference.py",
    "joint_limits.py": "control/joint_limits.py",
    "ground_truth.py": "control/ground_truth.py",
    # plant: what is simulated, and what stands between it and the controller
    "plant.py": "plant/pinocchio_plant.py",
    "mujoco_plant.py": "plant/mujoco_plant.py",
    "mujoco_inertia.py": "plant/mujoco_inertia.py",
    "plant_friction.py": "plant/friction.py",
    "integrators.py": "plant/integrators.py",
    "engines.py": "plant/engines.py",
    "disturbance.py": "plant/disturbance.py",
    "faults.py": "plant/faults.py",
    "sensors.py": "plant/sensors.py",
    # scenario: as today, plus the "auto" cut-offs it resolves with the gains
    "cutoffs.py": "scenario/cutoffs.py",
    # sim: the run
    "build.py": "sim/build.py",
    "simulate.py": "sim/simulate.py",
    "summarize.py": "sim/summarize.py",
    "plant_check.py": "sim/plant_check.py",
    # results: what a run produces, as plain data and files
    "results.py": "results/result.py",
    "summary.py": "results/summary.py",
    "tracking.py": "results/tracking.py",
    "writing.py": "results/writing.py",
    "run_folder.py": "results/run_folder.py",
    "plots.py": "results/plots.py",
    "printout.py": "results/printout.py",
    # commands: what a user starts
    "cli.py": "commands/cli.py",
    "compare.py": "commands/compare.py",
    "sweep.py": "commands/sweep.py",
    "bench.py": "commands/bench.py",
    "figure_workers.py": "commands/figure_workers.py",
}

#: entries of armrl/ that stay where they are
KEEP = {"__init__.py", "scenario", "viz", "__pycache__"}

#: The folders, top of the layers first, and the first lines of each one's __init__.py.
FOLDERS: dict[str, str] = {
    "commands": """\
What a user starts: the command line, baselines, sweeps, benchmarks, figure workers.

Owns ``armrl`` (:mod:`~armrl.commands.cli`), :mod:`~armrl.commands.compare`,
:mod:`~armrl.commands.sweep`, :mod:`~armrl.commands.bench` and the worker processes that draw a
run's figures while it simulates. The top layer: nothing imports it.
May import: any part of armrl.
Must not import: nothing is forbidden; nothing else in armrl imports this folder.""",
    "sim": """\
The run: a resolved scenario built into objects, one loop, and the run's summary.

Owns :func:`~armrl.sim.simulate.simulate` (the only loop that steps a plant, for every command),
:mod:`~armrl.sim.build` (reference, disturbance, basis, controller from a scenario) and
:mod:`~armrl.sim.summarize` with the checks against the plant. It joins the controller and the
plant; they never meet elsewhere. Each stage hands the next a plain, documented object, and only
this loop holds both the controller and the plant's true model and disturbance.
May import: scenario, plant, control, results, viz, robot, core.
Must not import: commands.""",
    "scenario": """\
Scenarios: what to simulate, read from TOML (or a dict), and resolved against the robot.

Owns the file's tables, their checks and the resolved scenario; it reads the specs of every
stage below it (references, bases, gains, disturbances, faults, sensors, engines, tracking
windows) and designs what ``"auto"`` asks for (gains, cut-offs): that is why it sits above the
plant and the controller, and below the loop that runs what it resolved.
May import: plant, control, results, viz, robot, core.
Must not import: sim, commands.""",
    "plant": """\
What is simulated: the true robot in either engine, and what lies between it and the controller.

Owns the Pinocchio plant and its Runge–Kutta step, the MuJoCo plant, the engines by name, the
plant's friction, the disturbance ``d(t)``, the faults and the sensors and clock. The controller
never reads any of it.
May import: robot, core.
Must not import: control, results, viz, scenario, sim, commands.""",
    "control": """\
The controller: sliding variable, RISE, online actor–critic, and what it is designed from.

Owns the controller and its compiled step (``step_kernel``, ``learning_kernel``), the watchdog,
the probe and warm start, the bases ψ (:mod:`armrl.control.basis`), the gains and their design,
the reference and its exosystem, the joint limits and the exact value to check learning against.
It sees only ``t, q, q̇`` and the robot's model, so the same controller object drives a
simulated plant and a real robot's loop (``step(t, q, dq) -> τ``).
May import: robot, core.
Must not import: plant, results, viz, scenario, sim, commands.""",
    "results": """\
What a run produces: the logged arrays, the typed summary, tracking, files and figures.

Owns :class:`~armrl.results.result.Result`, :class:`~armrl.results.summary.Summary`, the
tracking figures and ``[expect]`` checks, safe writing, the run folder, the printout and the
matplotlib figures. Plain data: it knows no controller, plant or scenario, so a run folder is
read, compared and drawn without building either.
May import: robot, core.
Must not import: plant, control, viz, scenario, sim, commands.""",
    "viz": """\
Playback of runs in Meshcat: a self-contained HTML file, or a live viewer on 127.0.0.1.

May import: robot, core.
Must not import: plant, control, results, scenario, sim, commands.""",
    "robot": """\
Robots: where a robot comes from (URDF, xacro, MJCF, a name) and its Pinocchio model.

Owns the sources and their checks, the joints' units, the bundled paper arm (``data/``) and
:class:`~armrl.robot.model.Robot`, loaded once per scenario.
May import: core.
Must not import: any other folder.""",
    "core": """\
The shared vocabulary: the user's errors, the registries of kinds, the random streams.

Owns :class:`~armrl.core.errors.ArmrlError` and its kinds, the registries a scenario's ``kind``
names, every random draw's stream, and the memory check made before a run allocates. At the
bottom, so that every layer can raise a user's error and draw from its own stream.
May import: nothing of armrl.
Must not import: any folder.""",
}

#: subpackages under a folder: the first lines of their __init__.py
SUBFOLDERS: dict[str, str] = {
    "control/basis": """\
Bases ψ(X) of the critic and the actor: written, named, or compiled into the step.

May import: robot, core, and the controller's other modules.
Must not import: plant, results, viz, scenario, sim, commands.""",
}

#: the layers contract and the forbidden contracts, for the moved tree
CONTRACTS = """
[tool.importlinter]
root_package = "armrl"

[[tool.importlinter.contracts]]
name = "Each stage imports only the layers below it"
type = "layers"
layers = [
    "armrl.commands",
    "armrl.sim",
    "armrl.scenario",
    "armrl.plant | armrl.control | armrl.results | armrl.viz",
    "armrl.robot",
    "armrl.core",
]

[[tool.importlinter.contracts]]
name = "The controller never reads the plant, the scenario or the loop"
type = "forbidden"
source_modules = ["armrl.control"]
forbidden_modules = ["armrl.plant", "armrl.scenario", "armrl.sim", "armrl.commands"]

[[tool.importlinter.contracts]]
name = "Results are plain data: no controller, plant or scenario"
type = "forbidden"
source_modules = ["armrl.results"]
forbidden_modules = ["armrl.control", "armrl.plant", "armrl.scenario", "armrl.sim"]
"""

#: tests/test_layout.py is replaced whole: the sha256 of the version the new one was written from
TEST_LAYOUT_ORIGINAL_SHA = "c6936a196fc3963993e7c0987d32f39f824b29e756ae15dc74ed5c21d1f66e55"

TEST_LAYOUT = r'''"""The package's layout: folders by stage, checked layers, small modules."""

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT

PACKAGE = ROOT / "armrl"
MAX_LINES = 400
MAX_ENTRIES = 10
LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")


def _module(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module(p): p for p in sorted(PACKAGE.rglob("*.py"))}
FOLDERS = sorted(p.parent for p in PACKAGE.rglob("__init__.py") if p.parent != PACKAGE)


def _lint(root: Path) -> subprocess.CompletedProcess:
    """``lint-imports`` on the package at ``root``, with the contracts of its pyproject.toml."""
    env = {**os.environ, "PYTHONPATH": str(root)}
    return subprocess.run(
        [str(LINT_IMPORTS), "--config", str(root / "pyproject.toml"), "--no-cache"],
        cwd=root,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )


def test_the_layers_hold():
    run = _lint(ROOT)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "0 broken" in run.stdout


def test_an_upward_import_breaks_the_layers(tmp_path):
    # the same tool on a two-layer package whose lower layer imports the upper one
    package = tmp_path / "pkg"
    for name in ("top", "low"):
        (package / name).mkdir(parents=True)
        (package / name / "__init__.py").write_text("")
    (package / "__init__.py").write_text("")
    (package / "low" / "part.py").write_text("import pkg.top\n")
    (tmp_path / "pyproject.toml").write_text(
        '[tool.importlinter]\nroot_package = "pkg"\n\n[[tool.importlinter.contracts]]\n'
        'name = "layers"\ntype = "layers"\nlayers = ["pkg.top", "pkg.low"]\n'
    )
    run = _lint(tmp_path)
    assert run.returncode != 0
    assert "pkg.low.part -> pkg.top" in run.stdout


def test_the_top_level_is_a_few_folders():
    entries = sorted(
        p.name for p in PACKAGE.iterdir() if p.name not in ("__init__.py", "__pycache__")
    )
    assert len(entries) <= MAX_ENTRIES, entries


@pytest.mark.parametrize("folder", FOLDERS, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_each_folder_says_its_job_and_its_imports(folder):
    doc = ast.get_docstring(ast.parse((folder / "__init__.py").read_text(encoding="utf-8")))
    assert doc, f"{folder}/__init__.py has no docstring"
    head = doc.split("\n\n")[:3]
    assert any("May import:" in part for part in head), folder
    assert any("Must not import:" in part for part in head), folder


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_module_is_over_400_lines(name):
    lines = MODULES[name].read_text(encoding="utf-8").count("\n")
    assert lines <= MAX_LINES, f"{MODULES[name]} has {lines} lines"


def test_one_loop_steps_plant_and_controller():
    # every command runs through armrl.sim.simulate: only its loop advances a plant
    advancing = sorted(
        name
        for name, path in MODULES.items()
        if any(
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr == "advance"
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
        )
    )
    assert advancing == ["armrl.sim.simulate"]
    scripts = [ROOT / "scenarios" / "paper_cases.py", ROOT / "scenarios" / "arms.py"]
    for path in scripts:  # the scripts sweep; they do not loop over seeds themselves
        assert "from armrl.commands.sweep import" in path.read_text(encoding="utf-8"), path
'''

#: README: the map of "What a run does" is replaced by the layout (between these markers)
README_START = "## What a run does\n\n```\n"
README_END = "The controller sees only"
README_MAP = """## What a run does

```
armrl/
  core/       errors, the registries of kinds, random streams, the memory check
  robot/      where a robot comes from (URDF, xacro, MJCF, a name) → its Pinocchio model
  control/    the controller: sliding variable, RISE, actor–critic and its compiled step;
              bases ψ (control/basis/), gains, reference, joint limits, watchdog
  plant/      what is simulated: Pinocchio or MuJoCo plant, RK4, friction, d(t), faults, sensors
  results/    what a run produces: result.npz arrays, typed summary.json, tracking, figures
  scenario/   the scenario file: parsed (files.py), then resolved against the robot
  sim/        the run: the scenario built into objects, one loop (simulate.py), its summary
  viz/        playback in Meshcat (HTML file or live viewer)
  commands/   the command line, baselines (compare), sweeps, benchmarks, figure workers
```

A run flows down the stages: scenario → robot → reference and controller → the loop on the plant
→ result, summary → run folder, figures, playback. Imports go the other way only: each folder
imports only the layers below it (commands → sim → scenario → plant | control | results | viz →
robot → core), which `lint-imports` checks in the test suite (the contracts are in
`pyproject.toml`). Each folder's `__init__.py` says what it owns and what it may import. A test
checks that no module is over 400 lines and that only `armrl/sim/simulate.py` steps a plant.

"""

#: exact edits of single files (after the move, at the new path): (path, old, new)
EDITS = [
    (
        "armrl/commands/bench.py",
        "ROOT = Path(__file__).resolve().parents[1]",
        "ROOT = Path(__file__).resolve().parents[2]",
    ),
]

TEXT_SUFFIXES = {
    ".py",
    ".md",
    ".toml",
    ".ipynb",
    ".txt",
    ".cfg",
    ".ini",
    ".yaml",
    ".yml",
    ".json",
    ".xml",
    ".rst",
    ".sh",
    ".urdf",
    ".xacro",
    "",
}


def fail(lines: list[str]) -> None:
    """Stop, naming every problem found."""
    print("relayout: nothing was changed:", file=sys.stderr)
    for line in lines:
        print(f"  - {line}", file=sys.stderr)
    sys.exit(2)


def dotted(path: str) -> str:
    """The module name of a path under armrl/ (``robot/model.py`` -> ``robot.model``)."""
    return path.removesuffix(".py").replace("/", ".")


def present_moves(root: Path) -> dict[str, str]:
    """The rows of :data:`MOVES` whose source exists in this tree."""
    return {old: new for old, new in MOVES.items() if (root / "armrl" / old).exists()}


def name_map(moves: dict[str, str]) -> dict[str, str]:
    """Old dotted names (after ``armrl.``) -> new ones, for modules and packages."""
    return {dotted(old): dotted(new) for old, new in moves.items() if old != "data"}


def exported(root: Path) -> set[str]:
    """The names armrl/__init__.py imports (what ``from armrl import x`` may mean but a module)."""
    tree = ast.parse((root / "armrl" / "__init__.py").read_text(encoding="utf-8"))
    return {
        alias.asname or alias.name
        for node in tree.body
        if isinstance(node, ast.ImportFrom)
        for alias in node.names
    }


#: stands for "armrl" in what one step wrote, so that the next step does not rewrite it again
SENTINEL = "\x00ARMRL\x01"


class Rewriter:
    """The one-pass rewrite of a file's text."""

    def __init__(self, moves: dict[str, str], exports: set[str]):
        self.names = name_map(moves)
        self.exports = exports
        self.shadowed = exports & set(self.names)  # armrl.simulate: the function, when bare
        alternatives = "|".join(sorted(map(re.escape, self.names), key=len, reverse=True))
        self.dotted = re.compile(rf"(?<![\w.@/-])armrl\.({alternatives})(?![\w])")
        modules = [o for o in moves if o.endswith(".py")]
        packages = [o for o in moves if not o.endswith(".py")]
        mod_alt = "|".join(re.escape(m) for m in sorted(modules, key=len, reverse=True))
        pkg_alt = "|".join(re.escape(p) for p in sorted(packages, key=len, reverse=True))
        self.paths = re.compile(rf"(?<![\w.@-])armrl/(?:({mod_alt})(?![\w])|({pkg_alt})(?=/|\b))")
        self.moves = moves
        old_alt = "|".join(re.escape(o) for o in sorted(moves, key=len, reverse=True))
        self.joined = re.compile(rf"""(["'])armrl\1(\s*/\s*)(["'])({old_alt})\3""")
        self.from_armrl = re.compile(
            r"(?P<indent>^[ \t]*|(?<=\"))from armrl import "
            r"(?P<names>\w+(?: as \w+)?(?:, *\w+(?: as \w+)?)*)",
            re.M,
        )
        self.problems: list[str] = []

    def _dotted(self, match: re.Match, text: str) -> str:
        old = match.group(1)
        end = match.end()
        following = text[end : end + 2]
        if old in self.shadowed and not re.match(r"\.\w", following):
            before = text[match.start() - 1 : match.start()]
            whole_string = before in "\"'" and before and following[:1] == before
            imported = re.search(
                r"\b(?:from|import)\s+$", text[max(0, match.start() - 12) : match.start()]
            )
            if not (whole_string or imported):
                return match.group(0)  # the function armrl exports
        return f"armrl.{self.names[old]}"

    def _path(self, match: re.Match) -> str:
        old = match.group(1) or match.group(2)
        return f"armrl/{self.moves[old]}"

    def _from_armrl(self, match: re.Match, where: str) -> str:
        groups: dict[str, list[str]] = {}
        for item in (part.strip() for part in match.group("names").split(",")):
            name = item.split(" as ")[0]
            if name in self.names and name not in self.exports:
                parent, _, leaf = f"armrl.{self.names[name]}".rpartition(".")
                groups.setdefault(parent, []).append(item.replace(name, leaf, 1))
            else:
                groups.setdefault("armrl", []).append(item)
        if list(groups) == ["armrl"]:
            return match.group(0)
        if len(groups) > 1 and not where.endswith(".py"):
            self.problems.append(f"{where}: `{match.group(0).strip()}` mixes folders; split it")
            return match.group(0)
        indent = match.group("indent")
        lines = [
            f"from {parent.replace('armrl', SENTINEL, 1)} import {', '.join(items)}"
            for parent, items in groups.items()
        ]
        return indent + f"\n{indent}".join(lines)

    def __call__(self, text: str, where: str) -> str:
        """The text with every old name and path replaced by its new one."""
        text = self.from_armrl.sub(lambda m: self._from_armrl(m, where), text)
        text = self.dotted.sub(lambda m: self._dotted(m, text), text)
        text = self.joined.sub(self._joined, text)
        return self.paths.sub(self._path, text).replace(SENTINEL, "armrl")

    def _joined(self, match: re.Match) -> str:
        """``"armrl" / "robot.py"`` (a pathlib join) -> ``"armrl" / "robot" / "model.py"``."""
        quote, slash, _, old = match.groups()
        parts = ["armrl", *self.moves[old].split("/")]
        return slash.join(f"{quote}{part}{quote}" for part in parts)


def tracked_text_files(root: Path) -> list[str]:
    """The tree's tracked text files (this script and its plan excluded)."""
    listed = subprocess.run(
        ["git", "ls-files", "-z"], cwd=root, capture_output=True, check=True
    ).stdout.decode()
    files = []
    for name in filter(None, listed.split("\0")):
        if name.startswith("tools/") or Path(name).suffix not in TEXT_SUFFIXES:
            continue
        path = root / name
        if path.is_file():
            try:
                path.read_text(encoding="utf-8")
            except UnicodeDecodeError:
                continue
            files.append(name)
    return files


def new_path(name: str, moves: dict[str, str]) -> str:
    """Where a tracked file is after the move."""
    for old, new in sorted(moves.items(), key=lambda kv: len(kv[0]), reverse=True):
        if name == f"armrl/{old}" or name.startswith(f"armrl/{old}/"):
            return f"armrl/{new}" + name[len(f"armrl/{old}") :]
    return name


#: folders whose old docstring's first line the new head says again (it is dropped)
RESTATED = {"control", "viz"}


def with_docstring_head(text: str, head: str, restated: bool = False) -> str:
    """A package's __init__.py text with ``head`` as the first lines of its docstring.

    With ``restated`` the old docstring's summary line is dropped (the head says it again).
    """
    match = re.match(r'(\s*)"""(.*?)"""', text, re.S)
    if not match:
        return f'"""{head}\n"""\n\n{text}'
    old = match.group(2).strip("\n")
    if restated:
        old = old.partition("\n")[2].strip("\n")
        if not old:
            return f'"""{head}\n"""' + text[match.end() :]
    return f'"""{head}\n\n{old}\n"""' + text[match.end() :]


def checks(root: Path, allow_dirty: bool) -> dict[str, str]:
    """Every reason not to run, or the rows that apply."""
    problems = []
    package = root / "armrl"
    if not (package / "__init__.py").is_file():
        fail([f"{root} is not an armrl tree (no armrl/__init__.py): run at the tree's root"])
    if (package / "core").exists():
        fail(["armrl/core/ exists: the layout is applied already (the script runs once)"])
    unknown = sorted(
        p.name for p in package.iterdir() if p.name not in KEEP and p.name not in MOVES
    )
    for name in unknown:
        problems.append(f"armrl/{name} has no row in MOVES: decide its folder and add it")
    moves = present_moves(root)
    for old, new in moves.items():
        if (package / new).exists() and new != "control":
            problems.append(f"armrl/{new} exists already (destination of armrl/{old})")
    if (package / "control").exists():
        problems.append("armrl/control exists already (destination of armrl/controllers)")
    if not allow_dirty:
        status = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        if status.strip():
            problems.append("the tree has uncommitted changes: commit or stash them first")
    layout = root / "tests" / "test_layout.py"
    digest = hashlib.sha256(layout.read_bytes()).hexdigest() if layout.exists() else "absent"
    if digest != TEST_LAYOUT_ORIGINAL_SHA:
        problems.append(
            "tests/test_layout.py is not the version the new one replaces "
            f"(sha256 {digest[:12]}): merge its changes into TEST_LAYOUT in this script"
        )
    for path, old, _ in EDITS:
        source = root / "armrl" / path.removeprefix("armrl/")
        source = next((package / o for o, n in moves.items() if f"armrl/{n}" == path), source)
        if not source.exists() or old not in source.read_text(encoding="utf-8"):
            problems.append(f"{path}: the line `{old}` to edit is not there; edit by hand")
    pyproject = (root / "pyproject.toml").read_text(encoding="utf-8")
    if "[tool.importlinter]" in pyproject:
        problems.append("pyproject.toml has a [tool.importlinter] table already")
    if '"data/*.urdf"' not in pyproject:
        problems.append('pyproject.toml: package-data "data/*.urdf" not found; fix it by hand')
    rewrite = Rewriter(MOVES, {"simulate", "Robot", "Summary"})
    for text, want in SELFTEST:
        if rewrite(text, "x.py") != want:
            problems.append(f"the rewrite is wrong on {text!r}: run --selftest")
    if problems:
        fail(problems)
    return moves


#: why the table is as it is, and what is left to do by hand after a run (in --plan)
NOTES = """\
## Decisions

- Folders are layers of the imports, not only stages: the scenario reads the specs of every
  stage (disturbance, faults, sensors, engines, tracking windows, gains), so what is simulated
  (`plant/`) and the loop that joins controller and plant (`sim/`) are two folders, below and
  above `scenario/`. `plant/`, `control/`, `results/` and `viz/` are independent of each other.
- `controllers/` becomes `control/` whole (its `__init__` re-exports stay), with `basis/` under
  it; `gains`, `reference`, `joint_limits`, `ground_truth`, `effort_check` join it.
- `cutoffs.py` goes to `scenario/`: it resolves `velocity_cutoff = "auto"` from the gains
  (control) and the sensors' noise (plant), which only a layer above both may import.
- `plant_check.py` goes to `sim/`, not `results/`: it loads the scenario's plant robot.
  `printout.py` goes to `results/`: `summarize` (in `sim/`) prints with it.
- `errors`, `kinds`, `seeds` and `memory` form `core/`: 9 entries in `armrl/` besides
  `__init__.py`, one to spare. `armrl.ArmrlError` and the other names `armrl/__init__.py`
  exports are unchanged.
- Renamed where the folder now says it: `robot.py` -> `robot/model.py`, `robot_source.py` ->
  `robot/source.py`, `plant.py` -> `plant/pinocchio_plant.py`, `plant_friction.py` ->
  `plant/friction.py`, `results.py` -> `results/result.py`.

## After running it (by hand)

- Rewrap the docstring/comment lines the longer names pushed over 100 columns (the script lists
  them; `ruff check .` shows them too), then `ruff check . && ruff format --check .`.
- Reinstall the editable package so the console script follows the entry point:
  `.venv/bin/pip install -e . --no-deps` (`armrl` now starts `armrl.commands.cli:main`).
- `pytest tests/test_layout.py` (it runs `lint-imports`), then the suite.
- DESIGN.md §5 (outside the repository) names the old paths.
- Commit the staged move as one commit ("Move before you rewrite").
"""


def plan() -> str:
    """The table and the folders' docstrings, as Markdown."""
    out = ["# armrl's layout: folders by stage of the data flow", ""]
    out += ["Generated by `python tools/relayout.py --plan`.", ""]
    out += ["| now | after the move | module name after |", "|---|---|---|"]
    out += [f"| `armrl/{o}` | `armrl/{n}` | `armrl.{dotted(n)}` |" for o, n in MOVES.items()]
    out += ["", "Kept where they are: `armrl/scenario/`, `armrl/viz/`, `armrl/__init__.py`.", ""]
    out += ["## The folders, top of the layers first (their `__init__.py` docstrings)", ""]
    for folder, doc in {**FOLDERS, **SUBFOLDERS}.items():
        out += [f"### `armrl/{folder}/`", "", "```", doc, "```", ""]
    out += ["## The contracts (appended to pyproject.toml)", "", "```toml", CONTRACTS.strip()]
    out += ["```", "", NOTES]
    return "\n".join(out)


def apply(root: Path, moves: dict[str, str]) -> None:
    """Compute every new text, then move and write."""
    rewrite = Rewriter(moves, exported(root))
    texts = {}
    for name in tracked_text_files(root):
        old = (root / name).read_text(encoding="utf-8")
        new = rewrite(old, name)
        if new != old:
            texts[new_path(name, moves)] = new
    if rewrite.problems:
        fail(rewrite.problems)
    texts["tests/test_layout.py"] = TEST_LAYOUT

    package = root / "armrl"
    git = ["git", "-C", str(root)]
    links = {  # relative symlinks (armrl/data/paper_arm.urdf) must point where they did
        link: link.resolve()
        for old in moves
        for link in [package / old, *(package / old).rglob("*")]
        if link.is_symlink()
    }
    for stale in package.rglob("__pycache__"):  # caches keyed by the old paths
        shutil.rmtree(stale)
    if "controllers" in moves:  # the folder is renamed whole, before anything moves into it
        subprocess.run([*git, "mv", "armrl/controllers", "armrl/control"], check=True)
    for old, new in moves.items():
        if old == "controllers":
            continue
        (package / new).parent.mkdir(parents=True, exist_ok=True)
        subprocess.run([*git, "mv", f"armrl/{old}", f"armrl/{new}"], check=True)

    for link, target in links.items():
        moved = root / new_path(link.relative_to(root).as_posix(), moves)
        moved.unlink()
        moved.symlink_to(os.path.relpath(target, moved.parent))
    for name, text in texts.items():
        (root / name).write_text(text, encoding="utf-8")
    for path, old, new in EDITS:
        target = root / path
        target.write_text(target.read_text(encoding="utf-8").replace(old, new, 1))
    for folder, head in {**FOLDERS, **SUBFOLDERS}.items():
        init = package / folder / "__init__.py"
        if init.exists():
            text = init.read_text(encoding="utf-8")
            init.write_text(with_docstring_head(text, head, folder in RESTATED))
        else:
            init.parent.mkdir(parents=True, exist_ok=True)
            init.write_text(f'"""{head}\n"""\n', encoding="utf-8")

    pyproject = root / "pyproject.toml"
    text = pyproject.read_text(encoding="utf-8")
    text = text.replace('"data/*.urdf"', '"robot/data/*.urdf"')
    text = text.replace("test = [\n", 'test = [\n    "import-linter>=2.1",\n', 1)
    pyproject.write_text(text.rstrip("\n") + "\n" + CONTRACTS, encoding="utf-8")

    readme = root / "README.md"
    text = readme.read_text(encoding="utf-8")
    start, end = text.find(README_START), text.find(README_END)
    if 0 <= start < end:
        readme.write_text(text[:start] + README_MAP + text[end:], encoding="utf-8")
    else:
        print("relayout: README.md's map not found: replace it by hand (see --plan)")

    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if Path(ruff).exists():  # the rewritten imports in isort's order, and formatted
        subprocess.run([ruff, "check", "--select", "I", "--fix", "-q", "."], cwd=root, check=False)
        subprocess.run([ruff, "format", "-q", "."], cwd=root, check=False)
        long = subprocess.run(
            [ruff, "check", "--select", "E501", "--output-format", "concise", "-q", "."],
            cwd=root,
            capture_output=True,
            text=True,
            check=False,
        ).stdout.strip()
        if long:
            print("relayout: lines the longer names made too long (rewrap by hand):\n" + long)
    else:
        print("relayout: ruff not found: run `ruff check --select I --fix . && ruff format .`")
    subprocess.run([*git, "add", "-A", "armrl", "tests", "pyproject.toml", "README.md"], check=True)
    subprocess.run([*git, "add", "-u"], check=True)
    print(f"relayout: moved {len(moves)} entries, rewrote {len(texts)} files; staged, uncommitted")
    print("next: ruff check --fix . && ruff format . ; pytest tests/test_layout.py; lint-imports")


#: (text, what the rewrite makes of it): checked by ``--selftest``
SELFTEST = [
    ('(ROOT / "armrl" / "robot.py")', '(ROOT / "armrl" / "robot" / "model.py")'),
    (
        "from armrl import simulate, plots",
        "from armrl import simulate\nfrom armrl.results import plots",
    ),
    ("    from armrl import integrators as rk", "    from armrl.plant import integrators as rk"),
    ('    "from armrl import plots\\n",', '    "from armrl.results import plots\\n",'),
    ("armrl.simulate(scenario)", "armrl.simulate(scenario)"),
    (":func:`armrl.simulate` loop", ":func:`armrl.simulate` loop"),
    ('import_module("armrl.simulate")', 'import_module("armrl.sim.simulate")'),
    ("from armrl.simulate import simulate", "from armrl.sim.simulate import simulate"),
    ("armrl.simulate.make_plant", "armrl.sim.simulate.make_plant"),
    ("dev@armrl.invalid", "dev@armrl.invalid"),
    ("armrl.robot_source.X armrl.robot.Robot", "armrl.robot.source.X armrl.robot.model.Robot"),
    (
        "armrl/robot.py armrl/basis/ armrl/data/a",
        "armrl/robot/model.py armrl/control/basis/ armrl/robot/data/a",
    ),
    ('armrl = "armrl.cli:main"', 'armrl = "armrl.commands.cli:main"'),
    ("from armrl.controllers import step_kernel", "from armrl.control import step_kernel"),
    ('patch("armrl.plant.Plant.advance")', 'patch("armrl.plant.pinocchio_plant.Plant.advance")'),
    ("armrl.plantx armrl.plant_friction", "armrl.plantx armrl.plant.friction"),
]


def selftest() -> None:
    """Check the rewrite on :data:`SELFTEST` (with the full table and ``simulate`` exported)."""
    rewrite = Rewriter(MOVES, {"simulate", "Robot", "Summary"})
    wrong = [(t, rewrite(t, "x.py"), want) for t, want in SELFTEST if rewrite(t, "x.py") != want]
    for text, got, want in wrong:
        print(f"selftest: {text!r} -> {got!r}, not {want!r}", file=sys.stderr)
    print(f"selftest: {len(SELFTEST) - len(wrong)} of {len(SELFTEST)} rewrites right")
    sys.exit(1 if wrong else 0)


def main() -> None:
    """Parse the arguments and run."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true", help="only check; change nothing")
    parser.add_argument("--plan", action="store_true", help="print the table as Markdown")
    parser.add_argument("--selftest", action="store_true", help="check the rewrite's cases")
    parser.add_argument("--contracts", action="store_true", help="print the contracts' TOML")
    parser.add_argument("--allow-dirty", action="store_true", help="run on uncommitted changes")
    args = parser.parse_args()
    if args.plan:
        print(plan())
        return
    if args.selftest:
        selftest()
    if args.contracts:
        print(CONTRACTS.strip())
        return
    root = Path.cwd()
    moves = checks(root, args.allow_dirty)
    if args.check:
        for old, new in moves.items():
            print(f"armrl/{old} -> armrl/{new}")
        print("relayout: checks pass")
        return
    apply(root, moves)


if __name__ == "__main__":
    main()
