"""A basis written as expressions: ``terms = ["e1^2", "s1^2*cos(q2)", "s1*s2*M12", ...]``.

Each term is an expression in the symbols of one augmented state: ``e_i``, ``s_i``, ``q_i``
(``= qr_i - e_i``), ``qr_i``, ``dqr_i`` and the entries ``M_ij`` of the inertia matrix (``i, j``
from 1). The text is parsed by Python's own parser into a tree that is checked node by node —
numbers, those symbols, ``+ - * / ^``, and the functions of :data:`FUNCTIONS` — and built into a
SymPy expression; it is never evaluated. SymPy gives the exact derivatives: ``∂ψ/∂s``, and the
time derivative along the motion, ``∂ψ/∂e ė + ∂ψ/∂s ṡ + ∂ψ/∂q q̇ + ∂ψ/∂qr q̇r + ∂ψ/∂dqr q̈r +
∂ψ/∂M : Ṁ`` with ``Ṁ = C + Cᵀ``; all three are compiled once (common subexpressions shared).
"""

from __future__ import annotations

import ast
import functools
import itertools
import math
import re
from typing import TYPE_CHECKING

import numpy as np

from armrl.control.basis.base import Point
from armrl.core.errors import ArmrlError
from armrl.core.schema import Section, checked, key, parse

if TYPE_CHECKING:  # SymPy is imported where a basis is written out, not with armrl
    import sympy as sp

#: The functions a term may call.
FUNCTIONS = ("sin", "cos", "tan", "exp", "sqrt", "tanh")  # SymPy's, by name
FAMILIES = ("e", "s", "q", "qr", "dqr")
MAX_TERM_LENGTH = 400  # characters
MAX_EXPONENT = 12
MAX_TERMS = 1000  # a basis's functions: each is differentiated and compiled


def _symbols(n: int) -> dict[str, sp.Symbol]:
    """The symbols of a state of ``n`` joints, by name (``M21`` is ``M12``)."""
    import sympy as sp

    out = {f"{f}{i}": sp.Symbol(f"{f}{i}", real=True) for f in FAMILIES for i in range(1, n + 1)}
    for i, j in itertools.combinations_with_replacement(range(1, n + 1), 2):
        out[f"M{i}{j}"] = out[f"M{j}{i}"] = sp.Symbol(f"M{i}{j}", real=True)
    return out


class TermError(ArmrlError):
    """A term that cannot be a basis function; its message names the term and the problem."""


def parse_term(text, symbols: dict[str, sp.Symbol]) -> sp.Expr:
    """The SymPy expression of one term, checked node by node; never evaluated.

    Raises:
        TermError: not a string, too long, a syntax error, an unknown symbol, a function outside
            :data:`FUNCTIONS`, or any other construct.
    """
    if not isinstance(text, str):
        raise TermError(f'term {text!r}: must be a string such as "e1*s2"')
    if not text.strip() or len(text) > MAX_TERM_LENGTH:
        raise TermError(f"term {text!r}: must be a non-empty expression of at most "
                        f"{MAX_TERM_LENGTH} characters")  # fmt: skip
    try:
        tree = ast.parse(text.replace("^", "**").strip(), mode="eval")
    except SyntaxError:
        raise TermError(f"term {text!r}: not an expression (a syntax error)") from None
    return _build(tree.body, text, symbols)


def _build(node, text: str, symbols):
    """The SymPy expression of a node of a term's tree, checked by its kind (:data:`_NODES`)."""
    build = _NODES.get(type(node))
    expr = build(node, text, symbols) if build is not None else None
    if expr is None:
        what = type(node).__name__
        raise TermError(f"term {text!r}: '{ast.unparse(node)}' ({what}) is not allowed; a term "
                        "uses numbers, symbols, + - * / ^ and " + ", ".join(FUNCTIONS))  # fmt: skip
    return expr


def _binary(node: ast.BinOp, text: str, symbols):
    """``+ - * / ^`` of two terms; a division by zero or an exponent out of range refused."""
    import sympy as sp

    if type(node.op) not in (ast.Add, ast.Mult, ast.Sub, ast.Div, ast.Pow):
        return None
    left, right = _build(node.left, text, symbols), _build(node.right, text, symbols)
    if isinstance(node.op, ast.Div) and right == 0:
        raise TermError(f"term {text!r}: divides by zero")
    if isinstance(node.op, ast.Pow) and not (right.is_Integer and 0 <= int(right) <= MAX_EXPONENT):
        raise TermError(f"term {text!r}: an exponent must be a whole number from 0 to "
                        f"{MAX_EXPONENT}")  # fmt: skip
    if isinstance(node.op, ast.Pow):
        return left ** int(right)
    ops = {ast.Add: sp.Add, ast.Mult: sp.Mul, ast.Sub: lambda a, b: a - b,
           ast.Div: lambda a, b: a / b}  # fmt: skip
    return ops[type(node.op)](left, right)


def _unary(node: ast.UnaryOp, text: str, symbols):
    """``-x`` and ``+x``."""
    if not isinstance(node.op, ast.USub | ast.UAdd):
        return None
    value = _build(node.operand, text, symbols)
    return -value if isinstance(node.op, ast.USub) else value


def _constant(node: ast.Constant, text: str, symbols):
    """A finite number (not ``True``, not a string)."""
    import sympy as sp

    if type(node.value) not in (int, float):
        return None
    if not np.isfinite(node.value):
        raise TermError(f"term {text!r}: {node.value} is not a finite number")
    return sp.Integer(node.value) if isinstance(node.value, int) else sp.Float(node.value)


def _name(node: ast.Name, text: str, symbols):
    """A symbol of the state."""
    if node.id not in symbols:
        raise TermError(f"term {text!r}: unknown symbol '{node.id}'; the symbols are e1.., "
                        "s1.., q1.., qr1.., dqr1.. and M11.. (joints from 1)")  # fmt: skip
    return symbols[node.id]


def _call(node: ast.Call, text: str, symbols):
    """One of :data:`FUNCTIONS` of one argument."""
    import sympy as sp

    if not (isinstance(node.func, ast.Name) and not node.keywords and len(node.args) == 1):
        return None
    if node.func.id not in FUNCTIONS:
        raise TermError(f"term {text!r}: function '{node.func.id}' is not one of "
                        f"{', '.join(FUNCTIONS)}")  # fmt: skip
    return getattr(sp, node.func.id)(_build(node.args[0], text, symbols))


#: How each kind of node of a term's tree is built (any other kind is refused).
_NODES = {ast.BinOp: _binary, ast.UnaryOp: _unary, ast.Constant: _constant, ast.Name: _name,
          ast.Call: _call}  # fmt: skip


def monomials(n: int, of, degrees, times=None) -> list[str]:
    """The monomials of the given total ``degrees`` in the variables ``of``, as terms.

    Args:
        n: joints.
        of: families (``"e"``, ``"s"``, ``"q"``, ``"qr"``, ``"dqr"``: all ``n`` of them) or
            single symbols (``"e1"``), in order.
        degrees: total degrees, each from 1 to :data:`MAX_EXPONENT`.
        times: ``"M"``: each degree-2 monomial ``x_i y_j`` times ``M_ij`` (the inertia basis's
            s-block); or None.

    Raises:
        TermError: an unknown variable or a degree out of range.
    """
    names = _variables(n, of)
    _check_degrees(degrees, times)
    count = sum(math.comb(len(names) + d - 1, d) for d in degrees)
    if count > MAX_TERMS:
        raise TermError(
            subject="monomials",
            problem=f"they give {count:,} terms; a basis has at most {MAX_TERMS} "
            "terms; give fewer variables or lower degrees",
        )
    terms = []
    for degree in degrees:
        for combo in itertools.combinations_with_replacement(names, degree):
            term = "*".join(_power(name, k) for name, k in _counts(combo))
            if times == "M":
                i, j = (re.sub(r"^\D+", "", c) for c in combo)
                term += f"*M{min(i, j, key=int)}{max(i, j, key=int)}"
            terms.append(term)
    return terms


def _variables(n: int, of) -> list[str]:
    """The symbols ``of`` names, in order: each family's ``n``, or a single symbol."""
    if isinstance(of, str) or not isinstance(of, list | tuple) or not of:
        raise TermError(
            subject="monomials",
            problem=f'\'of\' must be a list of variables such as ["e", "s"], got {of!r}',
        )
    names = []
    for item in of:
        single = isinstance(item, str) and re.fullmatch(r"(e|s|q|qr|dqr)[1-9][0-9]*", item)
        if item in FAMILIES:
            names += [f"{item}{i}" for i in range(1, n + 1)]
        elif single and int(re.sub(r"^\D+", "", item)) <= n:
            names.append(item)
        else:
            raise TermError(
                subject="monomials",
                problem=f"unknown variable {item!r} in 'of'; use e, s, q, qr, dqr "
                f"or one of them with a joint number from 1 to {n}",
            )
    return names


def _check_degrees(degrees, times) -> None:
    """Degrees: whole numbers from 1 to :data:`MAX_EXPONENT`; ``times``: None or ``"M"``."""
    if not isinstance(degrees, list | tuple) or not degrees or not all(
            type(d) is int and 1 <= d <= MAX_EXPONENT for d in degrees):  # fmt: skip
        raise TermError(
            subject="monomials",
            problem=f"'degrees' must be a list of whole numbers from 1 to "
            f"{MAX_EXPONENT}, got {degrees!r}",
        )
    if times not in (None, "M"):
        raise TermError(subject="monomials", problem=f"'times' can only be \"M\", got {times!r}")
    if times == "M" and list(degrees) != [2]:
        raise TermError(
            subject="monomials",
            problem='times = "M" pairs degree-2 monomials x_i y_j with M_ij; give degrees = [2]',
        )


def _counts(combo):
    return [(name, len(list(group))) for name, group in itertools.groupby(combo)]


def _power(name: str, k: int) -> str:
    return name if k == 1 else f"{name}^{k}"


class Monomials(Section):
    """A family of monomials (``[learning.basis] monomials``), checked by :func:`monomials`."""

    of: checked({"type": "array", "items": {"type": "string"}}) = key(
        doc="families `e`, `s`, `q`, `qr`, `dqr`, or single symbols (`e1`)"
    )
    degrees: checked(
        {"type": "array", "items": {"type": "integer", "minimum": 1, "maximum": MAX_EXPONENT}}
    ) = key(doc="the degrees of the monomials")
    times: checked({"enum": ["M"]}) = key(None, doc='`"M"`: each `x_i y_j` times `M_ij`')


#: The JSON form of one family (``monomials`` is one or a list of them).
_FAMILY = Monomials.model_json_schema()


class PolynomialBasis:
    """A basis of expressions in the augmented state (see the module's docstring).

    Args:
        terms: the expressions, in order.
        n: number of joints.

    Raises:
        TermError: a term that does not parse, or one that does not vanish at ``e = s = 0`` (a
            value function does) or is identically zero.
    """

    kind = "polynomial"

    def __init__(self, terms, n: int):
        import sympy as sp

        symbols = _symbols(n)
        self.n = n
        if isinstance(terms, str) or not isinstance(terms, list | tuple) or not terms:
            raise TermError(f"terms: must be a list of expressions, got {terms!r}")
        if len(terms) > MAX_TERMS:
            raise TermError(f"terms: {len(terms):,} terms; a basis has at most {MAX_TERMS} terms")
        exprs = [parse_term(t, symbols) for t in terms]
        zero = {symbols[f"{f}{i}"]: 0 for f in ("e", "s") for i in range(1, n + 1)}
        for text, expr in zip(terms, exprs, strict=True):
            if sp.simplify(expr) == 0:
                raise TermError(f"term {text!r}: is identically zero")
            if sp.simplify(expr.subs(zero)) != 0:
                raise TermError(f"term {text!r}: does not vanish at e = s = 0, as a value "
                                "function does; multiply it by e or s")  # fmt: skip
        self.size = len(exprs)
        self.names = tuple(str(t) for t in terms)
        self.exprs = tuple(exprs)
        self._compile(symbols)

    def _compile(self, symbols) -> None:
        """Compile values, ``∂ψ/∂s`` and the rate; each takes the state's arrays as they are."""
        import sympy as sp

        n = self.n
        fam = {f: [symbols[f"{f}{i}"] for i in range(1, n + 1)] for f in FAMILIES}
        # M's rows; below the diagonal, symbols no term uses (a term's M21 is M12)
        rows = [[symbols[f"M{i}{j}"] if i <= j else sp.Symbol(f"_M{i}{j}")
                 for j in range(1, n + 1)] for i in range(1, n + 1)]  # fmt: skip
        m_rates = [[sp.Symbol(f"d_M{i}{j}") for j in range(1, n + 1)] for i in range(1, n + 1)]
        rates = {f: [sp.Symbol(f"d_{x}") for x in fam[f]] for f in FAMILIES}
        state = [fam["e"], fam["s"], fam["q"], fam["qr"], fam["dqr"], rows]
        grad = [sp.diff(expr, s) for expr in self.exprs for s in fam["s"]]
        rate = []
        for expr in self.exprs:
            total = sum(sp.diff(expr, x) * dx for f in FAMILIES
                        for x, dx in zip(fam[f], rates[f], strict=True))  # fmt: skip
            for i in range(n):
                for j in range(i, n):  # Ṁ is symmetric: M_ij stands for M_ij and M_ji
                    total += sp.diff(expr, rows[i][j]) * m_rates[i][j]
            rate.append(total)
        moving = [rates[f] for f in FAMILIES]
        self.uses_inertia = any(
            expr.has(rows[i][j]) for expr in self.exprs for i in range(n) for j in range(i, n)
        )
        self._arguments = state
        self._values = sp.lambdify(state, self.exprs, modules="math", cse=True)
        self._grad = sp.lambdify(state, grad, modules="math", cse=True)
        self._rate = sp.lambdify([*state, *moving, m_rates], rate, modules="math", cse=True)
        self._no_rate = np.zeros((n, n)).tolist()

    def _state(self, p: Point) -> tuple:
        # as lists: arithmetic on Python floats is several times faster than on NumPy scalars
        return p.e.tolist(), p.s.tolist(), p.q.tolist(), p.q_ref.tolist(), p.dq_ref.tolist(), (
            p.M.tolist())  # fmt: skip

    def values(self, p: Point) -> np.ndarray:
        """``ψ(X)``, ``(N,)``."""
        return np.array(self._values(*self._state(p)), float)

    def raising_term(self, p: Point) -> str | None:
        """The first term whose evaluation at ``p`` raises (a math domain or range error)."""
        import sympy as sp

        for name, expr in zip(self.names, self.exprs, strict=True):
            try:
                sp.lambdify(self._arguments, expr, modules="math")(*self._state(p))
            except (ArithmeticError, ValueError):
                return name
        return None

    def grad_s(self, p: Point) -> np.ndarray:
        """``∂ψ/∂s``, ``(N, n)``."""
        return np.array(self._grad(*self._state(p)), float).reshape(self.size, self.n)

    def rate(self, p: Point, de: np.ndarray, ds: np.ndarray) -> np.ndarray:
        """``dψ/dt`` along ``(ė, ṡ, q̇, q̇r, q̈r, Ṁ)``, ``(N,)``."""
        m_dot = p.M_dot.tolist() if self.uses_inertia else self._no_rate
        rates = de.tolist(), ds.tolist(), p.dq.tolist(), p.dq_ref.tolist(), p.ddq_ref.tolist()
        return np.array(self._rate(*self._state(p), *rates, m_dot), float)

    @classmethod
    def from_monomials(cls, n: int, of, degrees, times=None) -> PolynomialBasis:
        """The basis of :func:`monomials` (e.g. ``of=["e", "s"], degrees=[2, 4]``)."""
        return cls(monomials(n, of, degrees, times), n)

    Monomials = Monomials

    class Params(Section):
        """The keys of a basis written in the file (``kind = "polynomial"`` is implied)."""

        terms: checked({"type": "array", "items": {"type": "string"}}) = key(
            None, doc="the basis functions, as expressions"
        )
        monomials: checked({"anyOf": [_FAMILY, {"type": "array", "items": _FAMILY}]}) = key(
            None,
            doc="{ref}`families of monomials <scenario-learning-basis-monomials>`: a table, or "
            "a list of tables",
        )

    @classmethod
    def read(cls, rd, where: str, table: dict, robot) -> dict:
        """``terms`` and/or ``monomials`` (a table, or a list of tables), checked on ``robot``.

        Terms that vanish at every sampled state of the robot, or that are linear combinations
        of the ones before them there, are refused by name.
        """
        params = parse(cls.Params, table, rd.source, where)
        if params.terms is None and params.monomials is None:
            rd.fail(where, "give terms = [...] and/or monomials = {of = [...], degrees = [...]}")
        terms = cls._read_monomials(rd, f"{where}.monomials", params.monomials, robot.nv)
        listed = [] if params.terms is None else params.terms
        if isinstance(listed, str) or not isinstance(listed, list):
            rd.fail(f"{where}.terms", f"must be a list of expressions, got {listed!r}")
        terms += listed
        try:
            strings = all(isinstance(t, str) for t in terms)  # else the basis says which is not
            basis = compiled(tuple(terms), robot.nv) if strings else cls(terms, robot.nv)
            check_on_robot(basis, robot)
        except TermError as exc:
            rd.fail(where, str(exc))
        return {"terms": terms}

    @classmethod
    def _read_monomials(cls, rd, where: str, families, n: int) -> list[str]:
        """The terms of ``families``: None, a table or a list of tables (:class:`Monomials`)."""
        terms = []
        many = isinstance(families, list)
        for k, family in enumerate(families if many else [] if families is None else [families]):
            key_path = where + (f"[{k}]" if many else "")
            spec = parse(cls.Monomials, rd.table(key_path, family), rd.source, key_path)
            try:
                terms += monomials(n, spec.of, spec.degrees, spec.times)
            except TermError as exc:
                rd.fail(where, exc.problem)
        return terms

    @classmethod
    def build(cls, params: dict, robot) -> PolynomialBasis:
        """The basis for the controller's model."""
        return compiled(tuple(params["terms"]), robot.nv)


@functools.lru_cache(maxsize=32)
def compiled(terms: tuple, n: int) -> PolynomialBasis:
    """The basis of ``terms``, compiled once per process (a basis holds no state of a run)."""
    return PolynomialBasis(list(terms), n)


#: The states :func:`check_on_robot` evaluates terms at, for its messages.
SAMPLED_STATES = "e, s and dqr in ±1, q in the joint ranges"


def check_on_robot(basis, robot, samples: int = 0, seed: int = 0) -> None:
    """Refuse a term not finite at a sampled state, zero at every one, or linear in earlier ones.

    States: joint positions uniform in the joint ranges (unbounded: ±π), errors, sliding
    variables and reference velocities uniform in ±1 (fixed seed).

    Raises:
        TermError: naming the term.
    """
    from armrl.control.basis.base import make_point
    from armrl.robot.model import joint_ranges

    n, count = robot.nv, samples or max(60, 3 * basis.size)
    gen = np.random.default_rng(seed)
    lo, hi = joint_ranges(robot)
    rows = []
    for _ in range(count):
        e, s, dqr = (gen.uniform(-1.0, 1.0, n) for _ in range(3))
        q_ref = gen.uniform(lo, hi) + e
        X = np.concatenate([e, s, q_ref, dqr])
        rows.append(_values(basis, make_point(robot, X, np.zeros(n), np.eye(n))))
    values = np.array(rows)
    for k, name in enumerate(basis.names):  # an overflow: inf, or nan from inf - inf, 0 * inf
        if not np.all(np.isfinite(values[:, k])):
            value = values[~np.isfinite(values[:, k]), k][0]
            raise TermError(f"term {name!r}: is {value} at a state of this robot "
                            f"({SAMPLED_STATES}): its value overflows a double (beyond "
                            f"{np.finfo(float).max:.3g}); make its constants smaller")  # fmt: skip
    scale = np.abs(values).max(axis=0)
    for k, name in enumerate(basis.names):
        if not scale[k] > 1e-12 * max(1.0, scale.max()):
            raise TermError(f"term {name!r}: is zero at every state of this robot")
    unit = values / scale
    for k, name in enumerate(basis.names[1:], start=1):
        coef, *_ = np.linalg.lstsq(unit[:, :k], unit[:, k], rcond=None)
        if np.linalg.norm(unit[:, :k] @ coef - unit[:, k]) <= 1e-8 * np.linalg.norm(unit[:, k]):
            raise TermError(f"term {name!r}: is a linear combination of the terms before it "
                            "(on this robot); remove it")  # fmt: skip


def _values(basis, p: Point) -> np.ndarray:
    """``ψ`` at ``p``; a term that cannot be evaluated there (math's errors) refused by name."""
    try:
        return basis.values(p)
    except (ArithmeticError, ValueError) as exc:  # sqrt of a negative, exp beyond a double
        name = basis.raising_term(p) if hasattr(basis, "raising_term") else None
        raise TermError(f"term {name or basis.names[0]!r}: cannot be evaluated at a state of "
                        f"this robot ({SAMPLED_STATES}): {exc} (a square root of a negative "
                        "number, or an exp beyond a double's range); keep its arguments in "
                        "range") from None  # fmt: skip
