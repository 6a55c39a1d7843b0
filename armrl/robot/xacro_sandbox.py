"""xacro's expressions, checked before xacro evaluates them: a xacro file cannot run code.

xacro evaluates ``${...}`` and ``$(eval ...)`` with Python's ``eval``, next to its ``python`` and
``xacro`` namespaces (``type``, ``vars``, ``load_yaml``: a file could read files and run
programs). While armrl compiles a xacro, :func:`restricted` puts a check in front of both: each
expression is parsed and evaluated only if every node of it is on an allowlist:

- constants: numbers, booleans and strings that neither start with ``_`` nor contain ``__``;
- names: the file's properties and macro parameters (``$(eval ...)``: its arguments) and
  :data:`NAMES` (math and conversions); ``math.NAME`` for a name of :data:`NAMES`;
- arithmetic, comparisons, ``and``/``or``/``not``, ``a if c else b``, lists and tuples;
- calls to :data:`CALLS` (``$(eval ...)`` also ``arg('x')``);
- subscripts of a list, tuple, string or property by constants and arithmetic.

Anything else (attributes, ``python``, ``xacro``, ``load_yaml``, lambdas, comprehensions,
f-strings, a name or attribute starting ``_``) is refused in one line, naming what.
"""

from __future__ import annotations

import ast
import builtins
import contextlib

#: The functions an expression may call.
CALLS = frozenset(
    "sin cos tan asin acos atan atan2 sinh cosh tanh sqrt exp log log10 radians degrees hypot "
    "floor ceil fabs abs min max round int float str bool len".split()
)
#: The names an expression may use besides its properties.
NAMES = CALLS | frozenset("pi e tau inf True False true false".split())
_REFUSED = frozenset({"python", "xacro", "load_yaml", "dotify", "abs_filename", "__builtins__"})
_BUILTINS = frozenset(dir(builtins))
_OPS = (ast.operator, ast.unaryop, ast.cmpop, ast.boolop, ast.expr_context)
_NODES = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.BoolOp, ast.Compare, ast.IfExp, ast.List,
          ast.Tuple, ast.Slice, ast.keyword, *_OPS)  # fmt: skip
_INDEX = (ast.Constant, ast.Name, ast.BinOp, ast.UnaryOp, ast.Slice, *_OPS)


class ExpressionRefused(Exception):
    """An expression of a xacro file that could reach beyond its values."""


def _refused(node: ast.AST, known, extension: bool) -> str | None:
    """What in ``node`` is refused, or None (``known(name)``: a property or argument)."""
    if isinstance(node, ast.Attribute):
        plain = isinstance(node.value, ast.Name) and node.value.id == "math"
        return None if plain and node.attr in NAMES else f"the attribute '{node.attr}'"
    if isinstance(node, ast.Name):
        name = node.id
        if name.startswith("_") or name in _REFUSED:
            return f"the name '{name}'"
        if name in NAMES or (extension and name == "arg") or (name != "math" and known(name)):
            return None
        return f"the builtin '{name}'" if name in _BUILTINS else f"the name '{name}'"
    if isinstance(node, ast.Constant):
        v = node.value
        if isinstance(v, str):
            return f"the string '{v[:20]}'" if v.startswith("_") or "__" in v else None
        return None if isinstance(v, (int, float)) else f"the constant {v!r}"
    if isinstance(node, ast.Call):
        f = node.func
        ok = (isinstance(f, ast.Name) and (f.id in CALLS or (extension and f.id == "arg"))) or (
            isinstance(f, ast.Attribute) and f.attr in CALLS
        )
        return None if ok else "a call of something that is not a math function or conversion"
    if isinstance(node, ast.Subscript):
        base = isinstance(node.value, (ast.Name, ast.List, ast.Tuple, ast.Constant, ast.Subscript))
        index = all(isinstance(n, _INDEX) for n in ast.walk(node.slice))
        return None if base and index else "a subscript other than of a value by a number"
    return None if isinstance(node, _NODES) else f"a {type(node).__name__}"


def check(text: str, where: str, known=lambda name: False, *, extension: bool = False) -> None:
    """Refuse an expression (see the module's docstring); a syntax error is xacro's to report.

    Args:
        text: the expression.
        where: how the message names it.
        known: whether a name is one of the file's properties (``${...}``) or arguments.
        extension: a ``$(eval ...)`` (``arg(...)`` allowed).

    Raises:
        ExpressionRefused: naming the expression and what in it is refused.
    """
    try:
        tree = ast.parse(str(text).strip(), mode="eval")
    except (SyntaxError, ValueError):
        return
    nodes = list(ast.walk(tree))
    plain = {id(n.value) for n in nodes if isinstance(n, ast.Attribute) and n.attr in NAMES}
    nodes = [n for n in nodes if id(n) not in plain or n.id != "math"]  # math.NAME's math
    order = [n for n in nodes if isinstance(n, ast.Attribute)]  # attributes named first
    order += [n for n in nodes if isinstance(n, ast.Name)] + nodes
    for node in order:
        bad = _refused(node, known, extension)
        if bad:
            raise ExpressionRefused(
                f"{where} '{str(text).strip()[:80]}' uses {bad}, which armrl does not evaluate"
            )


def refusal(exc: BaseException) -> str | None:
    """The message of the :class:`ExpressionRefused` behind ``exc`` (xacro wraps it), or None."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, ExpressionRefused):
            return str(exc)
        seen.add(id(exc))
        exc = getattr(exc, "exc", None) or exc.__cause__ or exc.__context__
    return None


def _property(symbols, name: str) -> bool:
    """Whether ``name`` is a property or macro parameter of the file (not one of xacro's own)."""
    from xacro import Table

    while isinstance(symbols, Table):
        if dict.__contains__(symbols, name):
            return True
        symbols = symbols.parent
    return False


@contextlib.contextmanager
def restricted():
    """Within it, xacro evaluates only expressions that pass :func:`check`."""
    import xacro
    from xacro import substitution_args

    plain, extension = xacro.safe_eval, substitution_args._eval

    def safe_eval(expr, globals, locals=None):
        check(expr, "expression ${...}", lambda name: _property(globals, name))
        return plain(expr, globals, locals)

    def checked_eval(text, context):
        check(text, "$(eval ...)", lambda name: name in context.get("arg", {}), extension=True)
        return extension(text, context)

    xacro.safe_eval, substitution_args._eval = safe_eval, checked_eval
    try:
        yield
    finally:
        xacro.safe_eval, substitution_args._eval = plain, extension
