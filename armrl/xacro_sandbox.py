"""xacro's expressions, checked before xacro evaluates them: a xacro file cannot run code.

xacro evaluates ``${...}`` with Python's ``eval`` (no builtins, names starting ``__`` refused) and
``$(eval ...)`` with every builtin (``open``, ``exec``: a file could write files and run
programs). While armrl compiles a xacro, :func:`restricted` puts a check in front of both: each
expression is parsed and refused, before it is evaluated, where it

- reads an attribute that starts with ``_`` or reaches into frames, code and generators
  (``gi_frame``, ``f_globals``, ``co_code``, ...), or the attributes ``format``, ``mro``,
  ``type``, ``vars`` (which reach any attribute by name);
- in ``$(eval ...)``, names a builtin outside :data:`SAFE_BUILTINS`.

What ROS description packages write (arithmetic, comparisons, ``arg('x')``, ``math.pi``,
conditionals, ``int(...)``, ``len(...)``) passes.
"""

from __future__ import annotations

import ast
import builtins
import contextlib

#: The builtins a ``$(eval ...)`` may call.
SAFE_BUILTINS = frozenset(
    "abs all any bool dict divmod enumerate filter float int len list map max min range repr "
    "reversed round set sorted str sum tuple zip True False None".split()
)
_PREFIXES = ("_", "gi_", "cr_", "ag_", "f_", "co_", "tb_", "func_", "im_")
_ATTRIBUTES = frozenset({"format", "format_map", "mro", "type", "vars"})
_BUILTINS = frozenset(dir(builtins))


class ExpressionRefused(Exception):
    """An expression of a xacro file that could reach beyond its values."""


def check(text: str, where: str, *, with_builtins: bool = False) -> None:
    """Refuse an expression (see the module's docstring); a syntax error is xacro's to report.

    Raises:
        ExpressionRefused: naming the expression and what in it is refused.
    """
    try:
        tree = ast.parse(str(text).strip(), mode="eval")
    except (SyntaxError, ValueError):
        return
    for node in ast.walk(tree):
        bad = None
        if isinstance(node, ast.Attribute) and (
            node.attr.startswith(_PREFIXES) or node.attr in _ATTRIBUTES
        ):
            bad = f"the attribute '{node.attr}'"
        elif (
            with_builtins
            and isinstance(node, ast.Name)
            and node.id in _BUILTINS
            and node.id not in SAFE_BUILTINS
        ):
            bad = f"the builtin '{node.id}'"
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


@contextlib.contextmanager
def restricted():
    """Within it, xacro evaluates only expressions that pass :func:`check`."""
    import xacro
    from xacro import substitution_args

    plain, extension = xacro.safe_eval, substitution_args._eval

    def safe_eval(expr, globals, locals=None):
        check(expr, "expression ${...}")
        return plain(expr, globals, locals)

    def checked_eval(text, context):
        check(text, "$(eval ...)", with_builtins=True)
        return extension(text, context)

    xacro.safe_eval, substitution_args._eval = safe_eval, checked_eval
    try:
        yield
    finally:
        xacro.safe_eval, substitution_args._eval = plain, extension
