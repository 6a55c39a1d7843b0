"""Compiled kernels are not run stale after a file compiled into them changes."""

import ast
import dis
import importlib
import inspect
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path
from types import ModuleType

from numba.extending import is_jitted

import armrl
from armrl.control import friction, step_kernel
from armrl.core.kernel_cache import cached_kernels, compiled_sources, drop_stale

PACKAGE = Path(armrl.__file__).parent


def _imported_from(module: str, name: str) -> str:
    """The module a ``from X import name`` of ``module`` names, else ``module`` itself."""
    tree = ast.parse(inspect.getsource(sys.modules[module]))
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and any(a.name == name for a in node.names):
            return node.module
    return module


def _loaded_by(kernel, seen: set) -> set[str]:
    """The modules whose functions or constants a kernel loads, through the kernels it calls.

    Read from the bytecode (every ``LOAD_GLOBAL``), which is what Numba freezes into the compiled
    code; a constant's module is the one its name is imported from.
    """
    func = kernel.py_func
    out = {func.__module__}
    for ins in dis.get_instructions(func):
        if ins.opname != "LOAD_GLOBAL" or ins.argval not in func.__globals__:
            continue
        value = func.__globals__[ins.argval]
        if is_jitted(value):
            if value not in seen:
                seen.add(value)
                out |= _loaded_by(value, seen)
        elif inspect.isclass(value):
            out.add(value.__module__)
        elif not isinstance(value, ModuleType):
            out.add(_imported_from(func.__module__, ins.argval))
    return {m for m in out if m.startswith("armrl.")}


def _files(modules) -> set[Path]:
    return {Path(sys.modules[m].__file__).resolve() for m in modules}


def test_every_module_the_step_compiles_in_is_in_its_digest():
    digest = set(compiled_sources(step_kernel))
    loaded = _loaded_by(step_kernel.control_step, set())
    assert "armrl.control.basis.base" in loaded  # PAIRS, PAPER: the basis codes
    assert _files(loaded) <= digest, sorted(map(str, _files(loaded) - digest))
    # the fastmath flags of a kernel's decorator are compiled in too
    assert (PACKAGE / "control" / "learning_kernel.py").resolve() in digest


def test_the_friction_identifier_is_checked_against_the_step_kernel_rows():
    loaded = set()
    for kernel in cached_kernels(friction):
        loaded |= _loaded_by(kernel, set())
    assert "armrl.control.step_kernel" in loaded  # Joint.E, Joint.S, ... row indices
    assert _files(loaded) <= set(compiled_sources(friction))


def test_every_module_whose_kernels_compile_in_another_file_checks_its_cache():
    sources = [p for p in PACKAGE.rglob("*.py") if "cache=True" in p.read_text()]
    checked = []
    for path in sources:
        name = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        module = importlib.import_module(name)
        if len(compiled_sources(module)) > 1:
            assert "\ndrop_stale(__name__)" in path.read_text(), f"{name} never calls drop_stale"
            checked.append(name)
    assert {"armrl.control.step_kernel", "armrl.control.friction"} <= set(checked)


def test_another_digest_flushes_every_cached_kernel_of_the_module(monkeypatch):
    wanted = {
        step_kernel: {step_kernel.control_step, step_kernel.settle_torque},  # a callee, cached
        friction: {friction.identify_into, friction.friction_into},
    }
    for module, some in wanted.items():
        kernels = cached_kernels(module)
        assert some <= set(kernels)
        flushed = []
        for kernel in kernels:
            monkeypatch.setattr(kernel, "recompile", lambda k=kernel, f=flushed: f.append(k))
        stamp = Path(kernels[0].stats.cache_path) / f"{module.__name__}.depends"
        drop_stale(module.__name__)  # the stamp of these sources (written at import)
        flushed.clear()
        good = stamp.read_text()
        drop_stale(module.__name__)
        assert not flushed  # the same sources: the cache stands
        kept = json.loads(good)
        try:
            touched = {path: [size, mtime + 1] for path, (size, mtime) in kept["files"].items()}
            stamp.write_text(json.dumps({**kept, "files": touched}))
            drop_stale(module.__name__)
            assert not flushed  # touched, not changed: the same digest
            assert stamp.read_text() == good
            stamp.write_text(json.dumps({**kept, "digest": "of other sources"}))
            drop_stale(module.__name__)  # the files' times are the stamp's: not read again
            assert not flushed
            stamp.write_text(json.dumps({"digest": "of other sources", "files": touched}))
            drop_stale(module.__name__)
            assert flushed == kernels
            assert stamp.read_text() == good
        finally:
            stamp.write_text(good)


TOY = {
    "__init__.py": "",
    "rows.py": "ROW = 1\n",
    "inner.py": """
        import numba
        from toy.rows import ROW
        from armrl.core.kernel_cache import drop_stale

        @numba.njit(cache=True)
        def pick(x):
            return x[ROW]

        drop_stale(__name__)
    """,
    "outer.py": """
        import numba
        from toy.inner import pick
        from armrl.core.kernel_cache import drop_stale

        @numba.njit(cache=True)
        def scaled(x):
            return 10.0 * pick(x)

        @numba.njit(cache=True)
        def top(x):
            return scaled(x) + 1.0

        drop_stale(__name__)
    """,
    "run.py": """
        import numpy as np
        from toy.outer import top
        print(top(np.arange(5.0)), sum(top.stats.cache_hits.values()))
    """,
}


def test_a_kernel_follows_an_edit_of_a_constant_in_another_module(tmp_path):
    """Numba alone would keep ``top`` and ``scaled`` (cached in outer.py) at the old row."""
    toy = tmp_path / "toy"
    toy.mkdir()
    for name, text in TOY.items():
        (toy / name).write_text(textwrap.dedent(text))
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    env.pop("NUMBA_DISABLE_JIT", None)

    def run() -> list[str]:
        out = subprocess.run(
            [sys.executable, str(toy / "run.py")], env=env, capture_output=True, text=True
        )
        assert out.returncode == 0, out.stderr
        return out.stdout.split()

    assert run() == ["11.0", "0"]  # compiled
    assert run() == ["11.0", "1"]  # from the cache: nothing changed, nothing flushed
    (toy / "rows.py").write_text("ROW = 2  # moved\n")
    assert run() == ["21.0", "0"]  # the edit seen through inner.py and outer.py's caches
    assert run() == ["21.0", "1"]
