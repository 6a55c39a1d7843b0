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

What is allowed is bounded too: each power, product, shift, sum, ``%`` and ``round`` of the
expression is evaluated by :func:`bounded`, which refuses, before computing it, a whole number of
more than :data:`MAX_BITS` bits (``9**9**9``) or a string or list of more than :data:`MAX_ITEMS`
items, so that no expression takes unbounded time or memory.
"""

from __future__ import annotations

import ast
import builtins
import contextlib
import math
import operator
import re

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


#: The largest whole number an expression may make [bits] (a double reaches 2^1024).
MAX_BITS = 1 << 16
#: The longest string, list or tuple an expression may make [items].
MAX_ITEMS = 1 << 20
#: The name under which the evaluated code finds :func:`bounded` (a file cannot name it: names
#: starting ``_`` are refused).
_BOUNDED = "_armrl_bounded"
_ARITHMETIC = {ast.Pow: "**", ast.Mult: "*", ast.LShift: "<<", ast.Add: "+", ast.Mod: "%"}
_APPLY = {"**": operator.pow, "*": operator.mul, "<<": operator.lshift, "+": operator.add,
          "%": operator.mod, "round": round}  # fmt: skip
#: A ``%`` conversion's width and precision (``*``: taken from the arguments).
_FIELD = re.compile(r"%(?:\([^)]*\))?[#0\- +]*(\*|\d*)(?:\.(\*|\d*))?")


class ExpressionRefused(Exception):
    """An expression of a xacro file that could reach beyond its values."""


def _whole(value) -> bool:
    return isinstance(value, int)


def _size(op: str, a, b) -> tuple[float, str]:
    """What ``a op b`` would make: ``(size, unit)``, bits of a whole number or items."""
    sequence = (str, list, tuple)
    if op == "**" and _whole(a) and _whole(b) and b > 0 and abs(a) > 1:
        return b * math.log2(abs(a)), "bits"
    if op == "<<" and _whole(a) and _whole(b) and a != 0:
        return a.bit_length() + max(b, 0), "bits"
    if op == "round" and _whole(a) and _whole(b) and b < 0:  # computes 10^-b
        return -b * math.log2(10), "bits"
    if op == "*" and _whole(a) and _whole(b):
        return a.bit_length() + b.bit_length(), "bits"
    if op == "*" and (isinstance(a, sequence) or isinstance(b, sequence)):
        items, count = (a, b) if isinstance(a, sequence) else (b, a)
        return (len(items) * count if _whole(count) else 0), "items"
    if op == "+" and isinstance(a, sequence) and isinstance(b, sequence):
        return len(a) + len(b), "items"
    if op == "%" and isinstance(a, str):  # the widths and precisions of its conversions
        sizes = [part for field in _FIELD.findall(a) for part in field if part]
        given = sum(int(part) for part in sizes if part != "*")
        args = b if isinstance(b, tuple) else (b,)
        starred = sum(abs(v) for v in args if _whole(v)) if "*" in sizes else 0
        return len(a) + given + starred, "items"
    return 0, "bits"


def bounded(op: str, a, b):
    """``a op b`` (``op``: ``**``, ``*``, ``<<``, ``+``, ``%`` or ``round``), refused if too large.

    Raises:
        ExpressionRefused: a whole number of more than :data:`MAX_BITS` bits, or a string or
            list of more than :data:`MAX_ITEMS` items, would be made.
    """
    size, unit = _size(op, a, b)
    limit = MAX_BITS if unit == "bits" else MAX_ITEMS
    if size > limit:
        what = "a whole number" if unit == "bits" else "a sequence"
        raise ExpressionRefused(
            f"makes {what} of about {size:.3g} {unit} ({op}), more than the {limit} armrl "
            "evaluates; write the value itself"
        )
    return _APPLY[op](a, b)


class _Bounded(ast.NodeTransformer):
    """Each power, product, shift, sum and ``%``, and ``round(x, n)``: a call of :func:`bounded`."""

    @staticmethod
    def _call(node, op: str, a, b) -> ast.Call:
        call = ast.Call(ast.Name(_BOUNDED, ast.Load()), [ast.Constant(op), a, b], [])
        return ast.copy_location(call, node)

    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        self.generic_visit(node)
        op = _ARITHMETIC.get(type(node.op))
        return node if op is None else self._call(node, op, node.left, node.right)

    def visit_Call(self, node: ast.Call) -> ast.AST:
        self.generic_visit(node)
        plain = isinstance(node.func, ast.Name) and node.func.id == "round"
        if plain and len(node.args) == 2 and not node.keywords:
            return self._call(node, "round", *node.args)
        return node


def bounded_code(text: str):
    """The compiled expression with its arithmetic through :func:`bounded`; None: no syntax."""
    try:
        tree = ast.parse(str(text).strip(), mode="eval")
    except (SyntaxError, ValueError):
        return None
    return compile(ast.fix_missing_locations(_Bounded().visit(tree)), "<expression>", "eval")


def _evaluate(code, where: str, text: str, globals, locals=None):
    try:
        return eval(code, globals, locals)  # checked by check(), its arithmetic bounded
    except ExpressionRefused as exc:
        raise ExpressionRefused(f"{where} '{str(text).strip()[:80]}' {exc}") from None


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

    def safe_eval(expr, globals, locals=None):  # xacro's, with the arithmetic bounded
        where = "expression ${...}"
        check(expr, where, lambda name: _property(globals, name))
        code = bounded_code(expr)
        if code is None:  # a syntax error: xacro's to report
            return plain(expr, globals, locals)
        globals.update(__builtins__={_BOUNDED: bounded})  # no other builtin, as xacro does
        return _evaluate(code, where, expr, globals, locals)

    def bounded_eval(source, globals, locals):  # the eval that xacro's $(eval ...) calls
        code = bounded_code(source)
        if code is None:
            return eval(source, globals, locals)  # a syntax error, for xacro to report
        return _evaluate(code, "$(eval ...)", source, {**globals, _BOUNDED: bounded}, locals)

    def checked_eval(text, context):
        check(text, "$(eval ...)", lambda name: name in context.get("arg", {}), extension=True)
        return extension(text, context)

    xacro.safe_eval, substitution_args._eval = safe_eval, checked_eval
    substitution_args.eval = bounded_eval  # found before the builtin by the module's _eval
    try:
        yield
    finally:
        xacro.safe_eval, substitution_args._eval = plain, extension
        del substitution_args.eval
