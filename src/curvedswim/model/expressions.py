"""Parsing the arithmetic of layout files without ever running Python.

A layout file is shared like a data file, so loading one must be as safe as
loading a CSV.  Its coordinates, masses and inertias are formulas such as
``"R*cos(theta_h + 0.35)"``; :func:`parse_expression` reads one with Python's
own parser (``ast.parse``, which only builds a syntax tree) and then walks the
tree with a whitelist, building the SymPy expression node by node.  Nothing is
evaluated as Python: no ``eval``, ``exec``, ``parse_expr`` or ``sympify`` of a
string, so no attribute chain, import or lambda can reach the interpreter.

Allowed, and nothing else:

* int and float literals (not complex, not True/False, not strings);
* names of the given symbols and the constants ``pi`` and ``E``;
* ``+ - * / **`` between two terms, and ``-`` or ``+`` in front of one;
* calls of a given function by its name, with positional arguments only.

Anything else (attributes, indexing, lambdas, comprehensions, keywords,
comparisons, ``and``/``or``, strings, f-strings, ``:=``, ...) is refused with an
:class:`ExpressionError` naming the construct in plain words.  Limits keep a
hostile file from exhausting time or memory instead: the text's length, the
number of terms, the nesting depth, the digits of a literal, the size of a
power (``9**9**9`` is refused before anything is computed), of any number
that arises, and the arguments of Min and Max (SymPy compares every pair).
Each refusal gives the number and the limit.

The derivation expands every expression (``sympy.expand``, inside function
arguments too) and multiplies the results, so the built expression's size as a
polynomial is bounded as well (:func:`polynomial_size`): its total degree after
nesting (``((a+1)**1000)**1000`` is ``(a+1)**1000000``, of degree 10**6), and
the number of terms its expansion would make (``(a+b+c+d+1)**200`` would make
C(204, 4), about 7e7).  A layout checks them against the limits
``polynomial_degree`` and ``expansion_terms`` of :mod:`curvedswim.limits`.

Numbers and operations are built exactly as SymPy's ``parse_expr`` built them
(evaluation on): ``1/2`` is ``Rational(1, 2)``, ``0.35`` is ``Float('0.35')``
and ``-x`` is ``Mul(-1, x)``, so a layout means what it meant before.

>>> import sympy as sp
>>> theta, R = sp.symbols("theta R")
>>> parse_expression("R*cos(theta + 0.35)/2", {"theta": theta, "R": R}, {"cos": sp.cos})
R*cos(theta + 0.35)/2
>>> try:
...     parse_expression("theta.__class__", {"theta": theta}, {})
... except ExpressionError as error:
...     print(error)
attribute access (.__class__) is not allowed, in 'theta.__class__'
>>> try:
...     parse_expression("9**9**9", {}, {})
... except ExpressionTooLarge as error:
...     print(error)
the exponent 387420489 is beyond the limit of 1000, in '9**9**9'
>>> try:
...     parse_expression("7**999", {}, {})
... except ExpressionTooLarge as error:
...     print(error)
the power would be about 10**844; numbers beyond 10**300 are not allowed, in '7**999'
"""

from __future__ import annotations

import ast
import inspect
import math
import operator
from decimal import Decimal

import mpmath
import sympy as sp
from ..errors import CurvedswimError

__all__ = [
    "CONSTANTS",
    "ExpressionError",
    "ExpressionSyntaxError",
    "ExpressionTooLarge",
    "UnknownNameError",
    "parse_expression",
    "polynomial_size",
    "shorten",
]

CONSTANTS = {"pi": sp.pi, "E": sp.E}

MAX_LENGTH = 10_000  # characters of text
MAX_NODES = 5_000  # terms: numbers, names, operations and calls
MAX_DEPTH = 60  # levels of nesting; a chain a + b - c + ... (or a * b / c ...) is one level
MAX_LITERAL_DIGITS = 30  # of an integer or a float literal (1e30 has 31 written out)
MAX_EXPONENT = 1_000  # |exponent| of a power whose exponent is a number
MAX_NUMBER_DIGITS = (
    300  # numbers (numerators, denominators) up to 10**300, a power's result included
)
MAX_MIN_MAX_ARGUMENTS = 16  # in all calls of a function taking any number of arguments (Min, Max)

SHORT_TEXT = 80  # characters of the expression quoted in a message

# The operations that chain left to right, by family: a + b - c, a * b / c.
_ADDITIVE = {ast.Add: operator.add, ast.Sub: operator.sub}
_MULTIPLICATIVE = {ast.Mult: operator.mul, ast.Div: operator.truediv}
_REFUSED_OPERATORS = {
    ast.FloorDiv: "'//' (floor division)",
    ast.Mod: "'%' (remainder)",
    ast.MatMult: "'@'",
    ast.LShift: "'<<'",
    ast.RShift: "'>>'",
    ast.BitOr: "'|'",
    ast.BitAnd: "'&'",
    ast.Invert: "'~'",
    ast.Not: "'not'",
}
_REFUSED_CONSTRUCTS = {
    ast.Subscript: "indexing with [...]",
    ast.Lambda: "lambda",
    ast.IfExp: "an if-else expression",
    ast.ListComp: "a list comprehension",
    ast.SetComp: "a set comprehension",
    ast.DictComp: "a dict comprehension",
    ast.GeneratorExp: "a generator expression",
    ast.BoolOp: "'and' / 'or'",
    ast.Compare: "a comparison",
    ast.NamedExpr: "assignment with :=",
    ast.JoinedStr: "an f-string",
    ast.Starred: "unpacking with *",
    ast.List: "a list [...]",
    ast.Tuple: "a tuple (...)",
    ast.Set: "a set {...}",
    ast.Dict: "a dict {...}",
    ast.Await: "await",
    ast.Yield: "yield",
    ast.YieldFrom: "yield from",
}


class ExpressionError(CurvedswimError):
    """An expression that is refused; ``problem`` says why in plain words.

    ``verdict`` is what a caller may write after the expression ("is not
    allowed"); the subclasses refine it.
    """

    verdict = "is not allowed"

    def __init__(self, text: str, problem: str):
        self.problem = problem
        super().__init__(f"{problem}, in {shorten(text)!r}")


class ExpressionSyntaxError(ExpressionError):
    """The text is not a Python expression at all."""

    verdict = "does not parse"


class ExpressionTooLarge(ExpressionError):
    """The expression is beyond one of the size limits."""

    verdict = "is too large"


class UnknownNameError(ExpressionError):
    """The expression uses names that are neither symbols, constants nor functions.

    ``names`` lists all of them, sorted, so a caller can report them at once.
    """

    def __init__(self, text: str, names: list[str]):
        self.names = names
        quoted = ", ".join(f"'{name}'" for name in names)
        super().__init__(text, f"unknown name{'s' if len(names) > 1 else ''} {quoted}")


def shorten(text: str, limit: int = SHORT_TEXT) -> str:
    """TEXT itself, or its first characters and '...' if it is longer than LIMIT."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def parse_expression(
    text: str,
    symbols: dict[str, sp.Symbol],
    functions: dict[str, callable],
    *,
    max_length: int = MAX_LENGTH,
    max_nodes: int = MAX_NODES,
    max_depth: int = MAX_DEPTH,
    max_literal_digits: int = MAX_LITERAL_DIGITS,
    max_exponent: int = MAX_EXPONENT,
    max_number_digits: int = MAX_NUMBER_DIGITS,
    max_min_max_arguments: int = MAX_MIN_MAX_ARGUMENTS,
    max_degree: int | None = None,
    max_terms: int | None = None,
) -> sp.Expr:
    """The SymPy expression that TEXT writes, or an ExpressionError saying why not.

    ``symbols`` maps the names TEXT may use to their symbols (they take
    precedence over the constants pi and E); ``functions`` maps the names it may
    call to SymPy functions, which must return SymPy expressions.  A function
    with SymPy's ``nargs`` takes that many arguments; a plain Python function
    takes exactly its parameters without defaults (``sqrt(x)``, never
    ``sqrt(x, evaluate)``).  The keyword limits are described in the module's
    docstring; ``max_degree`` and ``max_terms``, the bounds of :func:`polynomial_size`, are
    checked when given (a layout gives the limits ``polynomial_degree`` and
    ``expansion_terms``, as its expressions are expanded in the derivation).
    """
    if len(text) > max_length:
        raise ExpressionTooLarge(
            text, f"the text is {len(text)} characters long; at most {max_length} are allowed"
        )
    text = (
        text.strip()
    )  # a formula in a file may be padded; Python's parser would call that an indent
    try:
        tree = ast.parse(text, mode="eval").body
    except SyntaxError as problem:  # the message only: its .text would repeat the whole expression
        where = f" at character {problem.offset}" if problem.offset else ""
        raise ExpressionSyntaxError(text, f"{problem.msg}{where}") from None
    except (RecursionError, MemoryError):
        raise ExpressionTooLarge(
            text, f"nested too deeply for Python's parser; at most {max_depth} levels are allowed"
        ) from None
    nodes, depth, names = _measure(tree)
    if nodes > max_nodes:
        raise ExpressionTooLarge(text, f"it has {nodes} terms; at most {max_nodes} are allowed")
    if depth > max_depth:
        raise ExpressionTooLarge(
            text, f"it is nested {depth} levels deep; at most {max_depth} are allowed"
        )
    known = symbols.keys() | CONSTANTS.keys() | functions.keys()
    builder = _Builder(
        text,
        symbols,
        functions,
        unknown_names=sorted(names - known),
        max_literal_digits=max_literal_digits,
        max_exponent=max_exponent,
        max_number_digits=max_number_digits,
        max_min_max_arguments=max_min_max_arguments,
    )
    expr = builder.build(tree)
    if not isinstance(expr, sp.Expr):
        raise ExpressionError(
            text, f"its value {shorten(str(expr))} is not a number-valued expression"
        )
    if max_degree is not None or max_terms is not None:
        _check_polynomial_size(text, expr, max_degree, max_terms)
    return expr


def polynomial_size(expr: sp.Expr) -> tuple[int, float]:
    """(degree, terms): bounds on the total degree of EXPR as a polynomial and on the number of
    terms ``sympy.expand`` would make of it, the largest over EXPR and every function argument
    in it (each argument is expanded as its own polynomial).

    Symbols and function values (``cos(theta)``, ``x**y``) count as variables of degree 1;
    sums take the largest degree and add their terms; products add degrees and multiply terms;
    a power of a number n multiplies the degree by |n| (rounded up) and makes, of a sum of k
    terms, C(|n| + k - 1, k - 1) terms (the multinomial expansion).  A quotient counts as a
    product (the denominator is expanded too).  ``terms`` is a float (exact below 10**15),
    so that an astronomic count costs nothing to tell.

    >>> a, b, c, d = sp.symbols("a b c d")
    >>> polynomial_size((a + b + c + d + 1)**200)
    (200, 70058751.0)
    >>> polynomial_size(sp.cos((a + 1)**3) * a**2)
    (3, 4.0)
    """
    sizes: dict = {}  # node -> (degree, terms), shared subexpressions measured once
    largest = [0, 0.0]

    def measure(node) -> tuple[int, float]:
        known = sizes.get(node)
        if known is not None:
            return known
        if not node.free_symbols:
            size = (0, 1.0)
        elif node.is_Symbol:
            size = (1, 1.0)
        elif node.is_Add:
            parts = [measure(arg) for arg in node.args]
            size = (max(p[0] for p in parts), math.fsum(p[1] for p in parts))
        elif node.is_Mul:
            parts = [measure(arg) for arg in node.args]
            size = (sum(p[0] for p in parts), math.prod(p[1] for p in parts))
        elif node.is_Pow and node.exp.is_Number and node.exp.is_finite:
            base_degree, base_terms = measure(node.base)
            whole = int(sp.ceiling(abs(node.exp)))
            size = (whole * base_degree, _multinomial_terms(whole, base_terms))
        else:  # a function of its arguments, or a power with a symbolic exponent: a variable
            for arg in node.args:
                measure(arg)
            size = (1, 1.0)
        sizes[node] = size
        largest[0], largest[1] = max(largest[0], size[0]), max(largest[1], size[1])
        return size

    measure(expr)
    return largest[0], largest[1]


def _multinomial_terms(power: int, terms: float) -> float:
    """C(power + terms - 1, terms - 1): the terms of a sum of TERMS terms to the POWER,
    expanded; exact while it is below 10**15, else from log-gamma (inf beyond floats)."""
    if terms <= 1 or power == 0:
        return 1.0
    if math.isinf(terms):
        return math.inf
    logarithm = math.lgamma(power + terms) - math.lgamma(terms) - math.lgamma(power + 1)
    if logarithm < math.log(1e15):
        return float(math.comb(power + int(terms) - 1, power))
    return math.exp(logarithm) if logarithm < 700 else math.inf


def _written_count(count: float) -> str:
    """COUNT as an integer, or as 'about 10**N' when it is too large to write out."""
    if count < 1e15:
        return str(int(count))
    return "about 10**" + ("300+" if math.isinf(count) else f"{math.log10(count):.0f}")


def _check_polynomial_size(text: str, expr: sp.Expr, max_degree, max_terms):
    """Refuse EXPR when its polynomial degree or expansion is beyond the limits given (see
    polynomial_size), with the number, the limit and the variable that lifts it."""
    degree, terms = polynomial_size(expr)
    if max_degree is not None and degree > max_degree:
        raise ExpressionTooLarge(
            text,
            f"its polynomial degree is {degree} (the exponents of nested powers multiply); at "
            f"most {max_degree} is allowed (set CURVEDSWIM_MAX_POLYNOMIAL_DEGREE to allow more)",
        )
    if max_terms is not None and terms > max_terms:
        raise ExpressionTooLarge(
            text,
            f"expanded, it would make {_written_count(terms)} terms; at most {max_terms} are "
            "allowed (set CURVEDSWIM_MAX_EXPANSION_TERMS to allow more)",
        )


def _measure(tree: ast.AST) -> tuple[int, int, set]:
    """The number of expression nodes, the nesting depth and the names used.

    Iterative, so a tree too deep to recurse over is measured (and refused)
    safely.  The left operand of ``a + b - c`` that is itself a sum counts at
    the same depth, as :meth:`_Builder.chain` folds such chains without
    recursion: a sum of 100 terms is not nested 100 deep.
    """
    count, deepest, names = 0, 0, set()
    stack = [(tree, 1)]
    while stack:
        node, depth = stack.pop()
        if isinstance(node, ast.expr):
            count += 1
            deepest = max(deepest, depth)
        if isinstance(node, ast.Name):
            names.add(node.id)
        chain = _chain_operators(node)
        for child in ast.iter_child_nodes(node):
            flat = chain is not None and child is node.left and _chain_operators(child) is chain
            stack.append((child, depth if flat or not isinstance(child, ast.expr) else depth + 1))
    return count, deepest, names


def _is_call_by_name(node: ast.AST) -> bool:
    return isinstance(node, ast.Call) and isinstance(node.func, ast.Name)


def _first_written(node: ast.AST) -> ast.AST:
    """Of a chain of refused postfix operations such as ``a.b[c](d).e``, the one
    written first (the innermost, ``.b``), which is the one a reader sees first."""
    while True:
        if isinstance(node, (ast.Attribute, ast.Subscript)):
            inner = node.value
        elif isinstance(node, ast.Call) and not _is_call_by_name(node):
            inner = node.func
        else:
            return node
        if isinstance(inner, (ast.Constant, ast.Name, ast.BinOp, ast.UnaryOp)) or _is_call_by_name(
            inner
        ):
            return node
        node = inner


def _chain_operators(node: ast.AST) -> dict | None:
    """The operator family (+ - or * /) of a binary operation that chains, else None."""
    if isinstance(node, ast.BinOp):
        for family in (_ADDITIVE, _MULTIPLICATIVE):
            if type(node.op) in family:
                return family
    return None


def _decimal_digits(number: int) -> int:
    """How many decimal digits |NUMBER| has, without str() (which Python refuses past 4300
    digits)."""
    number = abs(number)
    digits = max(1, int((number.bit_length() - 1) * math.log10(2)) + 1)  # exact or one short
    return digits + (number >= 10**digits)


def _accepted_argument_counts(function) -> sp.Set | set | None:
    """The numbers of positional arguments FUNCTION takes, or None if that cannot be told."""
    if hasattr(
        function, "nargs"
    ):  # a SymPy Function class: {1}, {1, 2}, or Naturals0 for Min and Max
        return function.nargs
    try:
        parameters = inspect.signature(function).parameters.values()
    except (TypeError, ValueError):
        return None
    positional = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    return {
        sum(1 for p in parameters if p.kind in positional and p.default is inspect.Parameter.empty)
    }


def _describe_counts(counts) -> str:
    numbers = sorted(counts)
    return f"{' or '.join(str(n) for n in numbers)} argument{'' if numbers == [1] else 's'}"


class _Builder:
    """Builds the SymPy expression of a measured tree, refusing what is not allowed.

    Each node is checked before its operands, left to right, so the message
    names the first offending construct as one reads it.
    """

    def __init__(
        self,
        text,
        symbols,
        functions,
        *,
        unknown_names,
        max_literal_digits,
        max_exponent,
        max_number_digits,
        max_min_max_arguments,
    ):
        self.text, self.symbols, self.functions = text, symbols, functions
        self.encoded_lines = text.encode("utf-8").splitlines(
            keepends=True
        )  # split as Python's parser does
        self.unknown_names = unknown_names
        self.max_literal_digits, self.max_exponent = max_literal_digits, max_exponent
        self.max_number_digits = max_number_digits
        self.max_min_max_arguments = max_min_max_arguments
        self.min_max_arguments = 0  # so far, in all calls

    def refuse(self, problem: str) -> ExpressionError:
        return ExpressionError(self.text, problem)

    def too_large(self, problem: str) -> ExpressionTooLarge:
        return ExpressionTooLarge(self.text, problem)

    def written(self, node: ast.AST) -> str:
        """NODE's text as written: ast.get_source_segment, without splitting the
        whole text again for every node (its offsets count UTF-8 bytes)."""
        lines = self.encoded_lines[node.lineno - 1 : node.end_lineno]
        if len(lines) == 1:
            return lines[0][node.col_offset : node.end_col_offset].decode("utf-8")
        return b"".join(
            [lines[0][node.col_offset :], *lines[1:-1], lines[-1][: node.end_col_offset]]
        ).decode("utf-8")

    def source(self, node: ast.AST) -> str:
        """NODE's text, shortened for a message."""
        return shorten(self.written(node), 40)

    def build(self, node: ast.AST) -> sp.Basic:
        if isinstance(node, ast.Constant):
            return self.literal(node)
        if isinstance(node, ast.Name):
            return self.name(node)
        if isinstance(node, ast.BinOp):
            return self.chain(node) if _chain_operators(node) else self.binary(node)
        if isinstance(node, ast.UnaryOp):
            return self.unary(node)
        if _is_call_by_name(node):
            return self.call(node)
        raise self.refuse(f"{self.construct(_first_written(node))} is not allowed")

    def construct(self, node: ast.AST) -> str:
        """What NODE is, in plain words."""
        if isinstance(node, ast.Attribute):
            return f"attribute access (.{node.attr})"
        if isinstance(node, ast.Call):
            return f"calling {self.source(node.func)} (only a function can be called, by its name)"
        return _REFUSED_CONSTRUCTS.get(type(node), f"the Python construct {type(node).__name__}")

    # -- leaves ----------------------------------------------------------------

    def literal(self, node: ast.Constant) -> sp.Number:
        value = node.value
        if isinstance(value, bool):
            raise self.refuse(f"{value} is not allowed (write {int(value)})")
        if isinstance(value, int):
            digits = _decimal_digits(value)
            if digits > self.max_literal_digits:
                raise self.too_large(
                    f"the integer literal {self.source(node)} has {digits} digits; at most "
                    f"{self.max_literal_digits} are allowed"
                )
            return sp.Integer(value)
        if isinstance(value, float):
            written = self.written(node).replace("_", "")
            # SymPy gives a float literal the precision of its digits written out: 1e308 would
            # carry 309
            digits = max(len(Decimal(written).as_tuple().digits), Decimal(written).adjusted() + 1)
            if digits > self.max_literal_digits:
                raise self.too_large(
                    f"the float literal {self.source(node)} has {digits} digits written out; "
                    f"at most {self.max_literal_digits} are allowed"
                )
            return sp.Float(
                written
            )  # from the text, as parse_expr did: '0.1' keeps its decimal precision
        if isinstance(value, complex):
            raise self.refuse(f"the complex number {self.source(node)} is not allowed")
        if isinstance(value, (str, bytes)):
            raise self.refuse(f"a string ({self.source(node)}) is not allowed")
        raise self.refuse(f"{value!r} is not allowed")

    def name(self, node: ast.Name) -> sp.Expr:
        if node.id in self.symbols:
            return self.symbols[node.id]
        if node.id in CONSTANTS:
            return CONSTANTS[node.id]
        if node.id in self.functions:
            raise self.refuse(f"'{node.id}' is a function; call it, like {node.id}(x)")
        raise UnknownNameError(self.text, self.unknown_names)

    # -- operations --------------------------------------------------------------

    def chain(self, node: ast.BinOp) -> sp.Expr:
        """a + b - c + ... (or a * b / c ...), folded left to right without recursing down the
        chain."""
        family, whole = _chain_operators(node), node
        steps = []
        while _chain_operators(node) is family:
            steps.append((family[type(node.op)], node.right))
            node = node.left
        result = self.build(node)
        for operation, operand in reversed(steps):
            result = self.checked_size(operation(result, self.build(operand)), whole)
        return result

    def binary(self, node: ast.BinOp) -> sp.Expr:
        if isinstance(node.op, ast.BitXor):
            raise self.refuse("'^' is not a power here; write **")
        if not isinstance(node.op, ast.Pow):
            raise self.refuse(f"{_REFUSED_OPERATORS[type(node.op)]} is not allowed")
        base, exponent = self.build(node.left), self.build(node.right)
        self.check_power(base, exponent)
        return self.checked_size(base**exponent, node)

    def unary(self, node: ast.UnaryOp) -> sp.Expr:
        if not isinstance(node.op, (ast.USub, ast.UAdd)):
            raise self.refuse(f"{_REFUSED_OPERATORS[type(node.op)]} is not allowed")
        operand = self.build(node.operand)
        return -operand if isinstance(node.op, ast.USub) else +operand

    def call(self, node: ast.Call) -> sp.Expr:
        name = node.func.id
        if name not in self.functions:
            if name in self.symbols or name in CONSTANTS:
                raise self.refuse(f"'{name}' is not a function")
            raise UnknownNameError(self.text, self.unknown_names)
        if node.keywords:
            keyword = node.keywords[0]
            written = f"{keyword.arg}=..." if keyword.arg else "**..."
            raise self.refuse(
                f"a keyword argument ({written}) is not allowed; give {name}'s arguments in order"
            )
        arguments = [self.build(argument) for argument in node.args]  # refuses *unpacking, too
        function = self.functions[name]
        counts = _accepted_argument_counts(function)
        if counts is not None and len(arguments) not in counts:
            raise self.refuse(f"{name} takes {_describe_counts(counts)}, not {len(arguments)}")
        if isinstance(counts, sp.Set) and not isinstance(counts, sp.FiniteSet):
            self.min_max_arguments += len(arguments)
            if self.min_max_arguments > self.max_min_max_arguments:
                raise self.too_large(
                    f"{self.min_max_arguments} arguments in all to {name} and other functions that "
                    f"take any number of them; at most {self.max_min_max_arguments} are allowed "
                    "(SymPy compares every pair)"
                )
        try:
            result = function(*arguments)
        except (
            TypeError,
            ValueError,
            ArithmeticError,
        ) as problem:  # e.g. Min(1, sqrt(-1)): not comparable
            raise self.refuse(f"{name} cannot take these arguments ({problem})") from None
        return self.checked_size(result, node)

    # -- sizes -------------------------------------------------------------------

    def check_power(self, base: sp.Expr, exponent: sp.Expr):
        """Refuse a power before computing it: a numeric exponent beyond the
        limit, or a number to a number whose result would have too many digits."""
        if not (exponent.is_Number and exponent.is_finite):
            return  # a symbolic exponent stays symbolic: nothing is computed
        if abs(exponent) > self.max_exponent:
            raise self.too_large(
                f"the exponent {shorten(str(exponent), 40)} is beyond the limit of "
                f"{self.max_exponent}"
            )
        if base.is_number:
            magnitude = sp.Abs(base).evalf(15)
            if magnitude.is_Float and magnitude != 0:
                power_of_ten = float(exponent) * float(mpmath.log10(mpmath.mpf(magnitude)))
                if abs(power_of_ten) > self.max_number_digits:
                    raise self.too_large(
                        f"the power would be about 10**{power_of_ten:.0f}; numbers beyond "
                        f"10**{self.max_number_digits} are not allowed"
                    )

    def checked_size(self, result: sp.Basic, node: ast.AST) -> sp.Basic:
        """RESULT, unless the rational number in it (itself, or the leading
        coefficient of a sum or product) has a numerator or denominator beyond
        the limit: products of numbers grow too."""
        number = result.args[0] if isinstance(result, (sp.Add, sp.Mul)) else result
        if (
            isinstance(number, sp.Rational)
            and max(abs(number.p), number.q) > 10**self.max_number_digits
        ):
            digits = _decimal_digits(max(abs(number.p), number.q))
            raise self.too_large(
                f"{self.source(node)} makes a number of {digits} digits; numbers beyond "
                f"10**{self.max_number_digits} are not allowed"
            )
        return result
