"""Every module armrl imports is a declared dependency, and every declared dependency is used."""

import ast
import importlib.metadata
import re
import sys
import tomllib

from conftest import ROOT

# Distributions whose modules importlib.metadata cannot map (cmeel installs them under its prefix).
MODULE_DISTRIBUTION = {"pinocchio": "pin", "ruckig": "ruckig"}  # ruckig: one compiled module
# Declared for the data it ships, not for a module: example-robot-data's URDFs and meshes.
DATA_ONLY = {"example-robot-data": "example-robot-data"}


def _name(requirement: str) -> str:
    return re.split(r"[<>=!~\[; ]", requirement, maxsplit=1)[0].lower().replace("_", "-")


def _declared() -> tuple[set[str], set[str]]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    core = {_name(r) for r in project["dependencies"]}
    extras = {_name(r) for key, reqs in project["optional-dependencies"].items() if key != "test"
              for r in reqs}  # fmt: skip
    return core, extras


def _imported_modules() -> set[str]:
    found = set()
    for path in (ROOT / "armrl").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split(".")[0])
    return found - set(sys.stdlib_module_names) - {"armrl", "__future__"}


def _distributions(module: str) -> set[str]:
    """The distributions that install ``module`` (MuJoCo's comes from several)."""
    if module in MODULE_DISTRIBUTION:
        return {MODULE_DISTRIBUTION[module]}
    names = importlib.metadata.packages_distributions().get(module)
    assert names, f"module {module} comes from no installed distribution"
    return {name.lower().replace("_", "-") for name in names}


def test_every_import_is_declared():
    core, extras = _declared()
    undeclared = {m for m in _imported_modules() if not _distributions(m) & (core | extras)}
    assert not undeclared, f"imported but not declared in pyproject.toml: {sorted(undeclared)}"


def test_every_declared_dependency_is_used():
    core, _ = _declared()
    used = set().union(*(_distributions(m) for m in _imported_modules()))
    unused = core - used - set(DATA_ONLY)
    assert not unused, f"declared in pyproject.toml but never imported: {sorted(unused)}"
    robot_module = (ROOT / "armrl" / "robot" / "model.py").read_text()
    assert all(marker in robot_module for marker in DATA_ONLY.values())
