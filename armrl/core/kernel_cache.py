"""Numba's on-disk cache of a module's kernels, kept in step with every file compiled into them.

Numba checks a cached function against the file it is defined in only ("cache invalidation fails
to recognize changes in functions defined in a different file", its documentation says), and a
function compiled afresh links the machine code of the cached functions it calls as their own
caches hold it. So a module whose cached kernels call another module's kernels or read its
constants (an ``IntEnum`` of row indices, a basis code, the ``fastmath`` flags) ends with
``drop_stale(__name__)``: the digest of every file their code or constants come from
(:func:`compiled_sources`) is kept beside the cache, and another digest flushes every cached
kernel of the module, before any of them is called.

Numba has no public API for this: the dependency-aware cache it lacks is a long-open request
upstream (numba/numba#1833, and #9304 for a key a library could set). What is used here are two
public names of a dispatcher, no private one: ``recompile()`` (documented), which drops its
compiled code and flushes its cache, and called at import, before any signature is compiled,
compiles nothing; and ``stats.cache_path`` (public, not documented), where its cache is. That
``recompile`` flushes the cache is Numba's behaviour (checked on 0.68), not its documentation:
``tests/core/test_compiled_cache.py`` checks it end to end, and this module is the one place that
relies on it.
"""

from __future__ import annotations

import ast
import hashlib
import json
import os
import sys
from functools import cache
from importlib.util import resolve_name
from pathlib import Path
from types import ModuleType

from numba.extending import is_jitted


def cached_kernels(module: ModuleType) -> list:
    """The functions defined in ``module`` and compiled with ``cache=True``, by name."""
    return [
        value
        for _, value in sorted(vars(module).items())
        if is_jitted(value)
        and value.py_func.__module__ == module.__name__
        and value.stats.cache_path is not None
    ]


def compiled_sources(module: ModuleType) -> list[Path]:
    """Every file of ``module``'s package its cached kernels take code or constants from.

    Followed from each kernel's source: every name it (its decorator included) uses, through the
    imports, definitions and assignments of the module defining it, to the functions it calls
    and the constants and classes it reads; the module's own file included. Names from other
    packages (NumPy, Numba) are not followed: Numba's cache answers for itself.
    """
    package = module.__name__.partition(".")[0]
    files: set[Path] = set()
    todo = [(module.__name__, kernel.py_func.__name__) for kernel in cached_kernels(module)]
    seen: set[tuple[str, str]] = set()
    while todo:
        item = todo.pop()
        if item in seen:
            continue
        seen.add(item)
        home, dotted = item
        name, _, attribute = dotted.partition(".")
        for node in _definitions(home).get(name, ()):
            if not isinstance(node, ast.Import | ast.ImportFrom):
                files.add(_file(home))
                todo.extend((home, used) for used in _used(node))
                continue
            source, inner = _imported(home, node, name)
            if source.partition(".")[0] != package:
                continue
            if inner is None:  # a module: its file, and the name used in it
                files.add(_file(source))
                if attribute:
                    todo.append((source, attribute))
            else:
                todo.append((source, f"{inner}.{attribute}" if attribute else inner))
    return sorted(files)


def drop_stale(name: str) -> None:
    """Flush the cache of every cached kernel of module ``name`` if a file compiled in changed.

    Call it at the end of the module, so that it runs at import, before any kernel is compiled.
    The stamp beside the cache holds the files' digest and, to skip reading them at each import
    while none has changed, their sizes and modification times.
    """
    module = sys.modules[name]
    kernels = cached_kernels(module)
    if not kernels:
        return
    stamp = Path(kernels[0].stats.cache_path) / f"{name}.depends"
    try:
        kept = json.loads(stamp.read_text())
        if kept["files"] == _stats(kept["files"]):
            return
    except (OSError, ValueError, KeyError, TypeError):
        kept = {}
    try:
        sources = compiled_sources(module)
        digest = hashlib.sha256()
        for path in sources:
            digest.update(str(path).encode() + b"\0" + path.read_bytes())
        now = {"digest": digest.hexdigest(), "files": _stats([str(p) for p in sources])}
    except (OSError, SyntaxError):  # no sources to read (nor to change): Numba's check stands
        return
    try:
        if kept.get("digest") != now["digest"]:
            for kernel in kernels:
                kernel.recompile()
        stamp.write_text(json.dumps(now))
    except OSError:  # a cache that cannot be written: it is left as it is
        pass


def _stats(paths) -> dict[str, list[int]]:
    """``{path: [size, modification time [ns]]}`` of each file (OSError where one is gone)."""
    return {path: [(st := os.stat(path)).st_size, st.st_mtime_ns] for path in paths}


def _file(module: str) -> Path:
    return Path(sys.modules[module].__file__).resolve()


@cache
def _definitions(module: str) -> dict[str, list[ast.stmt]]:
    """The module's top-level statements that bind each name (inside ``if`` and ``try`` too)."""
    out: dict[str, list[ast.stmt]] = {}
    for name, node in _bindings(ast.parse(_file(module).read_bytes()).body):
        out.setdefault(name, []).append(node)
    return out


def _bindings(body: list[ast.stmt]):
    """``(name, statement)`` for each name a statement of ``body`` binds, in the file's order."""
    for node in body:
        yield from ((name, node) for name in _bound(node))
        yield from _bindings(_inner(node))


def _bound(node: ast.stmt) -> list[str]:
    """The names a definition, an import or an assignment binds (none for other statements)."""
    if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
        return [node.name]
    if isinstance(node, ast.Import | ast.ImportFrom):
        return [(alias.asname or alias.name).partition(".")[0] for alias in node.names]
    if isinstance(node, ast.Assign | ast.AnnAssign | ast.AugAssign):
        targets = node.targets if isinstance(node, ast.Assign) else [node.target]
        return [leaf.id for t in targets for leaf in ast.walk(t) if isinstance(leaf, ast.Name)]
    return []


def _inner(node: ast.stmt) -> list[ast.stmt]:
    """The statements an ``if``, ``with`` or ``try`` holds, in the file's order."""
    if isinstance(node, ast.If | ast.With):
        return [*node.body, *getattr(node, "orelse", [])]
    if isinstance(node, ast.Try):
        handlers = [inner for handler in node.handlers for inner in handler.body]
        return [*node.body, *handlers, *node.orelse, *node.finalbody]
    return []


def _used(node: ast.stmt) -> set[str]:
    """The names a definition reads: ``name``, and ``name.attribute`` for an attribute of one."""
    used = set()
    for leaf in ast.walk(node):
        if isinstance(leaf, ast.Name) and isinstance(leaf.ctx, ast.Load):
            used.add(leaf.id)
        elif isinstance(leaf, ast.Attribute) and isinstance(leaf.value, ast.Name):
            used.add(f"{leaf.value.id}.{leaf.attr}")
    return used


def _imported(home: str, node: ast.Import | ast.ImportFrom, name: str) -> tuple[str, str | None]:
    """Where an import in module ``home`` takes ``name`` from: ``(module, name in it)``.

    The name in it is None where ``name`` is a module.
    """
    for alias in node.names:
        if (alias.asname or alias.name).partition(".")[0] != name:
            continue
        if isinstance(node, ast.Import):
            return (alias.name if alias.asname else name), None
        package = sys.modules[home].__package__ or ""
        base = "." * node.level + (node.module or "")
        source = resolve_name(base, package) if node.level else base
        whole = f"{source}.{alias.name}"
        if isinstance(sys.modules.get(whole), ModuleType):
            return whole, None
        return source, alias.name
    raise AssertionError(f"{name} is not imported by this statement of {home}")
