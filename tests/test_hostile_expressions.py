"""Layout files are data: their expressions are parsed by a whitelist
(curvedswim.model.expressions) and can never run code, exhaust memory or hang.

Also: the shipped layouts parse to exactly what SymPy's parse_expr gave them,
ordinary expressions keep their values, and layouts too large to derive are
refused with the number and the limit."""

import math
import time
import tomllib
from importlib import resources

import pytest
import sympy as sp
from sympy.parsing.sympy_parser import parse_expr, standard_transformations

from curvedswim import LayoutError, load_layout
from curvedswim.cli import main
from curvedswim.model.expressions import (
    ExpressionError,
    ExpressionSyntaxError,
    ExpressionTooLarge,
    UnknownNameError,
    parse_expression,
)
from curvedswim.model.layout import shipped_layouts
from curvedswim.model.layout_parser import functions
from curvedswim.model.layout_schema import MAX_POINT_MASSES, MAX_SHAPE_VARIABLES

EXPLOIT = "theta_v + 0*Symbol.__new__.__globals__['__builtins__']['__import__']('os').system('touch pwned')"

FUNCTIONS = functions()
CALLABLE = {name: function for name, function in FUNCTIONS.items() if callable(function)}
x, y, R, theta_v = sp.symbols("x y R theta_v")
SYMBOLS = {"x": x, "y": y, "R": R, "theta_v": theta_v}


def layout_text(latitude="theta_v", shape_variables=1, masses=2) -> str:
    """A valid sphere layout with SHAPE_VARIABLES shape variables and MASSES
    point masses on the equator, the first of them at LATITUDE."""
    lines = ['name = "hostile"', "[surface]", 'kind = "sphere"', "radius = 0.5"]
    names = ["theta_v"] + [f"s{j}" for j in range(1, shape_variables)]
    for name in names:
        lines += [f"[shape.{name}]", "min = 0.0", "max = 0.7"]
    for index in range(masses):
        lines += ["[[mass]]", f'name = "m{index}"', "mass = 0.1",
                  f'longitude = "{names[index % len(names)]} + {index / masses!r}"',
                  f'latitude = "{latitude if index == 0 else 0}"']
    lines += ["[[body]]", 'name = "frame"', "inertia_zz = 0.01"]
    return "\n".join(lines) + "\n"


def write(tmp_path, text):
    path = tmp_path / "layout.toml"
    path.write_text(text)
    return path


# -- (a) the exploit -------------------------------------------------------------


def test_the_exploit_runs_nothing_when_loaded(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = write(tmp_path, layout_text(latitude=EXPLOIT))
    with pytest.raises(LayoutError) as raised:
        load_layout(path)
    assert not (tmp_path / "pwned").exists()
    assert raised.value.key == "mass[0] (m0).latitude"
    assert "is not allowed (attribute access (.__new__) is not allowed)" in str(raised.value)


def test_the_exploit_runs_nothing_through_the_cli(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    path = write(tmp_path, layout_text(latitude=EXPLOIT))
    assert main(["derive", str(path)]) == 2
    captured = capsys.readouterr()
    assert not (tmp_path / "pwned").exists()
    assert captured.out == ""
    assert len(captured.err.splitlines()) == 1, captured.err
    assert str(path) in captured.err and "attribute access" in captured.err


# -- (b) hostile expressions -----------------------------------------------------

HOSTILE = [
    # (what, expression, words of the message)
    ("the exploit", EXPLOIT, "attribute access (.__new__)"),
    ("dunder chain", "().__class__.__bases__[0].__subclasses__()", "not allowed"),
    ("class of a tuple", "().__class__.__bases__[0]", "not allowed"),
    ("attribute of a symbol", "x.__class__", "attribute access (.__class__)"),
    ("attribute of a number", "(1).real", "attribute access (.real)"),
    ("method of a string", "'os'.join('ab')", "attribute access (.join)"),
    ("import", "__import__('os')", "unknown name '__import__'"),
    ("eval", "eval('1')", "unknown name 'eval'"),
    ("exec", "exec('x = 1')", "unknown name 'exec'"),
    ("open", "open('/etc/passwd')", "unknown name 'open'"),
    ("SymPy's Symbol", "Symbol('x')", "unknown name 'Symbol'"),
    ("SymPy's Integer", "Integer(3)", "unknown name 'Integer'"),
    ("lambda", "lambda: 1", "lambda is not allowed"),
    ("called lambda", "(lambda: x)()", "lambda is not allowed"),
    ("list comprehension", "[x for x in (1, 2)]", "list comprehension"),
    ("generator expression", "sin(x for x in y)", "generator expression"),
    ("keyword argument", "sin(x=1)", "keyword argument (x=...)"),
    ("double-star arguments", "sin(**x)", "keyword argument (**...)"),
    ("starred arguments", "atan2(*x)", "unpacking with *"),
    ("string", "'x'", "a string"),
    ("string repeated", "'1'*100000000", "a string"),
    ("f-string", "f'{x}'", "f-string"),
    ("walrus", "(y := 2)", "assignment with :="),
    ("if expression", "x if y else 1", "if-else expression"),
    ("comparison", "x < y", "comparison"),
    ("and", "x and y", "'and' / 'or'"),
    ("or", "x or y", "'and' / 'or'"),
    ("subscript", "x[0]", "indexing with [...]"),
    ("xor for a power", "x^2", "'^' is not a power here; write **"),
    ("modulo", "x % 2", "'%'"),
    ("complex literal", "1j", "complex number 1j"),
    ("boolean", "True", "True is not allowed"),
    ("None", "None", "None is not allowed"),
    ("calling a symbol", "x(2)", "'x' is not a function"),
    ("calling a constant", "pi(2)", "'pi' is not a function"),
    ("a function as a value", "sin + 1", "'sin' is a function"),
    ("too many arguments", "sin(x, y)", "sin takes 1 argument, not 2"),
    ("too few arguments", "atan2(y)", "atan2 takes 2 arguments, not 1"),
    ("arguments SymPy cannot compare", "Max(1, sqrt(-1))", "Max cannot take these arguments"),
    ("tower of powers", "9**9**9", "exponent 387420489 is beyond the limit of 1000"),
    ("big power", "2**100000", "exponent 100000 is beyond the limit of 1000"),
    ("power of a power", "10**(10**10)", "exponent 10000000000 is beyond the limit of 1000"),
    ("power with a big result", "7**999", "about 10**844; numbers beyond 10**300"),
    ("power with a tiny result", "(1/3)**700", "about 10**-334; numbers beyond 10**300"),
    ("root to a big power", "sqrt(10**30)**1000", "about 10**15000; numbers beyond 10**300"),
    ("product with a big result", "10**300*10**300*10**300", "601 digits; numbers beyond 10**300"),
    ("huge integer literal", "1" * 400, "has 400 digits; at most 30"),
    ("huge hex literal", "0x" + "f" * 1000, "has 1205 digits; at most 30"),
    ("float literal beyond a double", "1e999999", "has 1000000 digits written out; at most 30"),
    ("float literal of high precision", "1e308", "has 309 digits written out; at most 30"),
    ("float literal of many digits", "0." + "3" * 50, "has 50 digits written out; at most 30"),
    ("100 000 characters", "x+" * 50_000 + "x", "100001 characters long; at most 10000"),
    ("nesting 10 000 deep", "(" * 10_000 + "x" + ")" * 10_000, "20001 characters long; at most 10000"),
    ("functions nested 100 deep", "sin(" * 100 + "x" + ")" * 100, "nested 101 levels deep; at most 60"),
    ("too many terms", "+".join(["x*y"] * 2000), "7999 terms; at most 5000"),
    ("Max of many arguments", "Max(" + ", ".join(f"{k}*x" for k in range(1, 30)) + ")", "29 arguments in all"),
    ("nested Max", "Max(" + ", ".join(f"Max(x, {k}*y, {k}*x)" for k in range(6)) + ")", "at most 16"),
    ("null byte", "x\0", "null bytes"),
    ("not an expression", "theta +* (2", "invalid syntax"),
]


@pytest.mark.parametrize("what,text,words", HOSTILE, ids=[case[0] for case in HOSTILE])
def test_hostile_expression_is_refused_quickly_in_plain_words(what, text, words):
    started = time.perf_counter()
    with pytest.raises(ExpressionError) as raised:
        parse_expression(text, SYMBOLS, CALLABLE)
    assert time.perf_counter() - started < 1.0, what
    message = str(raised.value)
    assert words in message, message
    assert len(message) < 300, message


@pytest.mark.parametrize("text", [
    "(" * 10_000 + "x" + ")" * 10_000,  # Python's tokenizer: too many nested parentheses
    "-" * 100_000 + "x",  # Python's parser runs out of stack
    "x+" * 10_000 + "x",  # Python's AST construction: maximum recursion depth
])
def test_nesting_beyond_pythons_parser_is_a_short_error(text):
    started = time.perf_counter()
    with pytest.raises((ExpressionSyntaxError, ExpressionTooLarge)) as raised:
        parse_expression(text, SYMBOLS, CALLABLE, max_length=len(text))
    assert time.perf_counter() - started < 1.0
    assert len(str(raised.value)) < 300, str(raised.value)


def test_unknown_names_are_all_named_sorted():
    with pytest.raises(UnknownNameError) as raised:
        parse_expression("foo + bar*sin(baz) + x", SYMBOLS, CALLABLE)
    assert raised.value.names == ["bar", "baz", "foo"]
    assert "unknown names 'bar', 'baz', 'foo'" in str(raised.value)


def test_a_function_that_returns_no_number_is_refused():
    with pytest.raises(ExpressionError, match="not a number-valued expression"):
        parse_expression("truth()", {}, {"truth": lambda: sp.true})


def test_refusals_in_a_layout_keep_the_layout_errors_form(tmp_path):
    with pytest.raises(LayoutError) as raised:
        load_layout(write(tmp_path, layout_text(latitude="9**9**9")))
    assert raised.value.key == "mass[0] (m0).latitude"
    assert raised.value.problem == ("expression '9**9**9' is too large (the exponent 387420489 is beyond the "
                                    "limit of 1000)")
    with pytest.raises(LayoutError, match=r"uses undeclared symbol\(s\) a, b; a coordinate may use"):
        load_layout(write(tmp_path, layout_text(latitude="b*theta_v + a")))


# -- (c) the shipped layouts mean what they meant --------------------------------


def _expression_strings(table: dict) -> list[str]:
    """Every expression string of a layout's [[mass]] and [[body]] entries (names aside)."""
    found = []

    def collect(value):
        if isinstance(value, str):
            found.append(value)
        elif isinstance(value, list):
            for item in value:
                collect(item)

    for entry in table["mass"] + table.get("body", []):
        for key, value in entry.items():
            if key != "name":
                collect(value)
    return found


@pytest.mark.parametrize("name", shipped_layouts())
def test_shipped_layouts_parse_exactly_as_parse_expr_did(name):
    table = tomllib.loads((resources.files("curvedswim") / "layouts" / f"{name}.toml").read_text())
    names = ["R", *table.get("parameters", {}), *table["shape"]]
    symbols = {symbol: sp.Symbol(symbol) for symbol in names}
    # The recipe the layout loader used before, on trusted files only.
    old_globals = {"Integer": sp.Integer, "Float": sp.Float, "Rational": sp.Rational, "Symbol": sp.Symbol,
                   **FUNCTIONS}
    texts = _expression_strings(table)
    assert texts
    for text in texts:
        old = parse_expr(text, local_dict=dict(symbols), global_dict=dict(old_globals),
                         transformations=standard_transformations)
        assert sp.srepr(parse_expression(text, symbols, CALLABLE)) == sp.srepr(old), text


# -- (d) ordinary expressions ------------------------------------------------------


def test_ordinary_expressions_keep_their_values():
    def value(text, **at):
        expr = parse_expression(text, SYMBOLS, CALLABLE)
        return float(expr.subs({SYMBOLS[name]: number for name, number in at.items()}))

    assert value("atan2(y, x)", x=-1.0, y=0.5) == pytest.approx(math.atan2(0.5, -1.0), rel=1e-15)
    assert value("-theta_v**2/2", theta_v=0.3) == pytest.approx(-0.045, rel=1e-15)
    assert value("sqrt(R**2 - 1)", R=2.0) == pytest.approx(math.sqrt(3.0), rel=1e-15)
    assert value("pi/4") == pytest.approx(math.pi / 4, rel=1e-15)
    assert value("1e-3") == 0.001
    assert value("2*E**x - exp(x)", x=0.5) == pytest.approx(math.exp(0.5), rel=1e-15)
    assert value("Max(x, y, 0) + Abs(-x) + log(x, 2)", x=4.0, y=5.0) == pytest.approx(5 + 4 + 2, rel=1e-15)
    assert value("  x + 1 ", x=1.0) == 2.0  # padding in a file is no indent error


def test_numbers_are_built_as_parse_expr_built_them():
    assert parse_expression("1/2", {}, {}) == sp.Rational(1, 2)
    assert sp.srepr(parse_expression("0.35", {}, {})) == sp.srepr(sp.Float("0.35"))
    assert sp.srepr(parse_expression("-x", SYMBOLS, {})) == "Mul(Integer(-1), Symbol('x'))"
    assert parse_expression("2*pi/3", {}, {}) == 2 * sp.pi / 3
    assert parse_expression("+x - -y", SYMBOLS, {}) == x + y


def test_long_sums_are_not_deep_nesting():
    text = " - ".join(f"{k}*x**{k}" for k in range(1, 100))  # a chain 99 long, as deep as its one term
    assert parse_expression(text, SYMBOLS, CALLABLE) == x - sum(k * x**k for k in range(2, 100))


# -- (e) layouts too large to derive ----------------------------------------------


def test_too_many_point_masses_are_refused_before_anything_is_derived(tmp_path):
    path = write(tmp_path, layout_text(masses=MAX_POINT_MASSES + 1))
    with pytest.raises(LayoutError) as raised:
        load_layout(path)
    assert raised.value.key == "mass"
    assert f"{MAX_POINT_MASSES + 1} point masses; at most {MAX_POINT_MASSES}" in str(raised.value)
    assert "[[body]]" in str(raised.value)  # how to go beyond


def test_too_many_shape_variables_are_refused_before_anything_is_derived(tmp_path):
    path = write(tmp_path, layout_text(shape_variables=MAX_SHAPE_VARIABLES + 1))
    with pytest.raises(LayoutError) as raised:
        load_layout(path)
    assert raised.value.key == "shape"
    assert f"{MAX_SHAPE_VARIABLES + 1} shape variables; at most {MAX_SHAPE_VARIABLES}" in str(raised.value)


def test_layouts_at_the_limits_load(tmp_path):
    assert len(load_layout(write(tmp_path, layout_text(masses=MAX_POINT_MASSES))).masses) == MAX_POINT_MASSES
    layout = load_layout(write(tmp_path, layout_text(shape_variables=MAX_SHAPE_VARIABLES)))
    assert len(layout.shape) == MAX_SHAPE_VARIABLES
