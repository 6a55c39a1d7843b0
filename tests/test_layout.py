"""The package's layout: folders by stage, checked layers, short functions, clean lint."""

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT

PACKAGE = ROOT / "armrl"
MAX_FUNCTION_LINES = 60  # from `def` to its last line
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


def _compiled(node: ast.FunctionDef) -> bool:
    """A Numba kernel: decorated with ``numba.njit`` (or ``njit``)."""
    for deco in node.decorator_list:
        target = deco.func if isinstance(deco, ast.Call) else deco
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name == "njit":
            return True
    return False


def long_functions(root: Path) -> list[str]:
    """Every function of the package at ``root`` over the limit, but the compiled kernels."""
    found = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and not _compiled(node):
                lines = node.end_lineno - node.lineno + 1
                if lines > MAX_FUNCTION_LINES:
                    where = f"{path.relative_to(root.parent)}:{node.lineno}"
                    found.append(f"{where} {node.name} ({lines})")
    return found


def test_no_function_is_over_60_lines_but_the_compiled_kernels():
    assert long_functions(PACKAGE) == []


def test_a_long_function_is_found(tmp_path):
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_FUNCTION_LINES))
    (tmp_path / "m.py").write_text(f"def f():\n{body}\n\n\n@numba.njit\ndef g():\n{body}\n")
    assert [line.split()[-2] for line in long_functions(tmp_path)] == ["f"]


def test_lint_holds_with_the_complexity_rules():
    # ruff's C901, PLR0912, PLR0915 and RUF100 (no `noqa` that suppresses nothing)
    ruff = Path(sys.executable).with_name("ruff")
    done = subprocess.run([str(ruff), "check", str(ROOT)], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-2000:]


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


def test_the_tests_mirror_the_package():
    # tests/<folder>/ holds the tests of armrl/<folder>/; the top level, the cross-cutting ones
    tests = ROOT / "tests"
    folders = [p for p in tests.rglob("*") if p.is_dir() and any(p.glob("test_*.py"))]
    assert len(folders) >= 8
    for folder in folders:
        if folder != tests:
            assert (PACKAGE / folder.relative_to(tests) / "__init__.py").is_file(), folder
