"""The package's layout: folders by stage, checked layers, small modules."""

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
