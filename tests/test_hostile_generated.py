"""Hostile layouts against the generated files, the layout reader and the CasADi translation
(issue 23, items 3, 13 (layouts), 14 and 15 (functions)).

Each test builds its input from a shipped layout's text or from formulas written here, and
checks against independent numbers: the SymPy model evaluated directly, NumPy finite
differences of positions written out in this file, a loop integral against an area integral.
"""

from __future__ import annotations

import ast
import hashlib
import importlib.util
import json
import math
import os
import resource
import subprocess
import sys
import time
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from curvedswim.cli import main
from curvedswim.model.codegen import latex_equations, python_module, to_casadi
from curvedswim.model.layout import load_layout
from curvedswim.model.layout_schema import LayoutError
from curvedswim.limits import limit
from curvedswim.model.numeric import NumericModel
from curvedswim.model.symbolic import ShapeDynamics

PAPER = (resources.files("curvedswim") / "layouts" / "paper2022.toml").read_text(encoding="utf-8")
PAPER_FREE = (resources.files("curvedswim") / "layouts" / "paper2022_free.toml").read_text(
    encoding="utf-8"
)
GENERATED = Path(__file__).resolve().parent.parent / "generated"


def _hostile_name(marker: Path, lines: bool = False) -> str:
    """A TOML string that, pasted into a docstring or after a %, would run or typeset: quotes,
    a statement, TeX commands; with ``lines`` line breaks too (a description may hold them; a
    name with a control character is refused by the parser, tests/test_hostile_layout_text.py).
    On one line, ``x\"\"\"; import os; ...`` closes a docstring and runs on its own line."""
    payload = f'import os; open({str(marker)!r}, "w").write("ran")'
    if lines:
        text = 'x"""\n' + payload + '\n"""\\input{/etc/passwd}\t\\end{align}'
    else:
        text = 'x"""; ' + payload + '; """ \\input{/etc/passwd} \\end{align} %'
    return json.dumps(text)  # a TOML basic string: the same escapes


def _hostile_layout(tmp_path: Path, text: str = PAPER) -> tuple[Path, Path]:
    marker = tmp_path / "MARKER"
    hostile = text.replace('name = "paper2022"', f"name = {_hostile_name(marker)}", 1)
    hostile = hostile.replace('name = "paper2022_free"', f"name = {_hostile_name(marker)}", 1)
    start = hostile.index('description = """')
    end = hostile.index('"""', start + len('description = """')) + 3
    hostile = hostile[:start] + f"description = {_hostile_name(marker, lines=True)}" + hostile[end:]
    assert hostile != text
    path = tmp_path / "hostile.toml"
    path.write_text(hostile, encoding="utf-8")
    return path, marker


def _import(path: Path):
    spec = importlib.util.spec_from_file_location(f"hostile_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# -- item 3: names pasted into generated Python and LaTeX ---------------------------------


CLASHING = """
[parameters]
numpy = 0.116                  # kg, each vertical motor, under a name the module imports
_stack = 0.116                 # kg, each horizontal motor, under the module's helper's name
m_track = 0.388
len = 0.01                     # kg m^2, a builtin's name
__builtins__ = 1.0             # a dunder, which no suffix makes plain

[shape.alpha]                  # a result function's name
min = -0.35
max = 0.35

[shape.connection]             # another
min = 0.0
max = 0.7

[[mass]]
name = "vertical_north"
mass = "numpy"
longitude = "0"
latitude = "connection"

[[mass]]
name = "vertical_south"
mass = "numpy"
longitude = "0"
latitude = "-connection"

[[mass]]
name = "horizontal_east"
mass = "_stack"
longitude = "alpha + 0.35"
latitude = "0"

[[mass]]
name = "horizontal_west"
mass = "_stack"
longitude = "alpha - 0.35"
latitude = "0"

[[body]]
name = "track"
inertia_zz = "m_track * R**2 + len*__builtins__"
mass = "m_track"
centre = ["R", "0", "0"]
"""


def _clashing_layout_text() -> str:
    head = PAPER[: PAPER.index("[parameters]")]
    return head + CLASHING


def test_a_module_generated_from_a_hostile_layout_runs_nothing_and_works(tmp_path, capsys):
    path, marker = _hostile_layout(tmp_path, _clashing_layout_text())
    out = tmp_path / "out"
    assert main(["derive", str(path), "--write", "--out", str(out)]) == 0
    capsys.readouterr()
    [module_path] = out.glob("*_model.py")
    source = module_path.read_text(encoding="utf-8")

    module = _import(module_path)
    assert not marker.exists(), "the layout's name ran as code"
    layout = load_layout(path)
    assert module.__doc__.startswith(layout.name + ": shape dynamics")  # as text, whole
    # only what the writer means: a docstring, imports, constants and the result functions
    tree = ast.parse(source)
    kinds = {type(node).__name__ for node in tree.body[1:]}
    assert kinds <= {"Import", "Assign", "FunctionDef"}, kinds
    assert {alias.name for node in tree.body if isinstance(node, ast.Import)
            for alias in node.names} == {"numpy"}
    # the clashing names are renamed, and the docstrings say which is which
    assert module.numpy_ == 0.116 and module._stack_ == 0.116 and module.len_ == 0.01
    assert module.name__builtins___ == 1.0
    assert "The argument alpha_ is the shape variable 'alpha'" in module.inertia_zz.__doc__
    assert "connection_ is the layout's shape variable 'connection'" in module.__doc__
    assert module.SHAPE == ("alpha", "connection")

    # the module agrees with the SymPy model evaluated directly, at points of the box
    model = ShapeDynamics(layout)
    s = [sp.Symbol("alpha"), sp.Symbol("connection")]
    rng = np.random.default_rng(3)
    for a, c in zip(rng.uniform(-0.35, 0.35, 5), rng.uniform(0.0, 0.7, 5)):
        at = {s[0]: a, s[1]: c}

        def value(expr, at=at):
            return float(model.evaluate(expr).subs(at))

        assert module.inertia_zz(a, c) == pytest.approx(value(model.inertia_zz), rel=1e-13)
        assert module.connection(a, c) == pytest.approx(
            [value(A_j) for A_j in model.connection], rel=1e-13, abs=1e-15)
        assert module.height_function(a, c) == pytest.approx(
            value(model.height_function), rel=1e-12, abs=1e-15)
        assert module.alpha(a, c) == pytest.approx(value(model.alpha), rel=1e-13, abs=1e-15)
        for name, position in model.positions.items():
            assert module.positions(a, c)[name] == pytest.approx(
                [value(x) for x in position], rel=1e-13, abs=1e-15)
    # arrays broadcast as for a shipped layout's module
    assert module.connection(np.zeros(4), np.linspace(0, 0.7, 4)).shape == (2, 4)


def _non_comment_lines(tex: str) -> list:
    """The lines TeX reads outside a comment: every way Python splits a line, which is more
    than TeX's (LF, CR)."""
    return [line for line in tex.splitlines() if not line.startswith("%")]


def test_latex_from_a_hostile_name_holds_it_only_inside_comments(tmp_path):
    path, _ = _hostile_layout(tmp_path)
    hostile = latex_equations(ShapeDynamics(load_layout(path)), "derivations/shape_dynamics.py")
    plain = latex_equations(ShapeDynamics(load_layout("paper2022")), "derivations/shape_dynamics.py")
    # outside comments, exactly the lines the writer meant (those of the plain layout)
    assert _non_comment_lines(hostile) == _non_comment_lines(plain)
    assert len(hostile.splitlines()) == len(plain.splitlines())
    assert "\\input" in hostile  # the payload is there, as text in a comment
    assert all(line.isprintable() for line in hostile.splitlines())


def test_free_layout_latex_from_a_hostile_name_holds_it_only_inside_comments(tmp_path):
    from curvedswim.model.derivations import so3_dynamics

    path, _ = _hostile_layout(tmp_path, PAPER_FREE)
    [hostile] = so3_dynamics.derive(path).values()
    [plain] = so3_dynamics.derive("paper2022_free").values()
    assert _non_comment_lines(hostile) == _non_comment_lines(plain)
    assert len(hostile.splitlines()) == len(plain.splitlines())


def test_the_writers_escape_line_breaks_the_parser_would_refuse(tmp_path):
    """Behind the parser (which refuses a name with a control character), the writers alone:
    a name with every kind of line break, set on the layout directly, stays on its line of the
    .tex comment and inside the module's docstring."""
    import dataclasses

    marker = tmp_path / "MARKER"
    payload = f'import os; open({str(marker)!r}, "w").write("ran")'
    name = 'x"""\n' + payload + '\n"""\r\\input{/etc/passwd}\x0c\u2028\\end{align}\x1b[2J'
    layout = dataclasses.replace(load_layout("paper2022"), name=name)
    tex = latex_equations(ShapeDynamics(layout), "derivations/shape_dynamics.py")
    plain = latex_equations(ShapeDynamics(load_layout("paper2022")), "derivations/shape_dynamics.py")
    assert _non_comment_lines(tex) == _non_comment_lines(plain)
    assert all(line.isprintable() for line in tex.splitlines())
    module = tmp_path / "hostile_model.py"
    module.write_text(python_module(ShapeDynamics(layout), "derivations/shape_dynamics.py"))
    spec = importlib.util.spec_from_file_location("hostile_model", module)
    spec.loader.exec_module(importlib.util.module_from_spec(spec))
    assert not marker.exists(), "the name ran as code"


def test_the_shipped_generated_modules_are_written_as_before():
    # names that clash with nothing are kept as they are (byte-identical generated/ files are
    # checked in full by test_agreement.py); here: one module, line by line
    model = ShapeDynamics(load_layout("paper2022"))
    text = python_module(model, "derivations/shape_dynamics.py")
    assert text == (GENERATED / "paper2022_model.py").read_text(encoding="utf-8")


# -- item 14: a file that looks like a shipped layout ------------------------------------


def _planted(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    Path("paper2022 (shipped layout)").write_text(
        PAPER.replace("m_h = 0.116", "m_h = 0.2"), encoding="utf-8")
    Path("paper2022").write_text("not = [a layout", encoding="utf-8")


def test_a_shipped_layout_is_chosen_by_its_name_alone(tmp_path, monkeypatch):
    _planted(tmp_path, monkeypatch)
    shipped = load_layout("paper2022")
    assert shipped.shipped_name == "paper2022"
    assert shipped.content_hash == hashlib.sha256(PAPER.encode("utf-8")).hexdigest()

    planted = load_layout("paper2022 (shipped layout)")
    assert planted.shipped_name is None
    assert planted.source != shipped.source
    assert planted.values[sp.Symbol("m_h")] == 0.2  # it is the file that was read

    for path in (Path("paper2022"), "./paper2022", str(tmp_path / "paper2022")):
        with pytest.raises(LayoutError, match="not a valid TOML file"):
            load_layout(path)  # a path is always a path


def test_derive_write_of_a_file_never_writes_into_the_checkouts_generated(
    tmp_path, monkeypatch, capsys
):
    _planted(tmp_path, monkeypatch)
    target = GENERATED / "paper2022_model.py"
    before = (target.read_bytes(), target.stat().st_mtime_ns)
    assert main(["derive", "paper2022 (shipped layout)", "--write"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""  # refused before anything is printed
    assert len(captured.err.strip().splitlines()) == 1 and "--out" in captured.err
    assert (target.read_bytes(), target.stat().st_mtime_ns) == before
    # with --out it is written there, under the file's own regenerate command
    assert main(["derive", "paper2022 (shipped layout)", "--write", "--out", "out"]) == 0
    capsys.readouterr()
    written = (tmp_path / "out" / "paper2022_model.py").read_text(encoding="utf-8")
    assert "--out DIR" in written and "m_h = 0.2" in written
    assert (target.read_bytes(), target.stat().st_mtime_ns) == before


# -- item 13 (layouts): only regular files, at most layout_bytes, contents never echoed ----


def _derive_in_a_child(argument: str, cwd: Path) -> tuple[subprocess.CompletedProcess, float]:
    """``curvedswim derive ARGUMENT`` in a child limited to 2 GiB, so that a reader that
    slurps /dev/zero fails there quickly instead of taking this machine's memory."""

    def cap_memory():
        resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, 2 * 2**30))

    start = time.monotonic()
    done = subprocess.run(
        [sys.executable, "-m", "curvedswim", "derive", argument],
        cwd=cwd, capture_output=True, text=True, timeout=120, preexec_fn=cap_memory,
    )  # fmt: skip
    return done, time.monotonic() - start


@pytest.mark.parametrize("kind", ["/dev/zero", "fifo", "folder", "link to /dev/zero"])
def test_a_layout_that_is_not_a_regular_file_is_refused_quickly(tmp_path, kind):
    argument = kind
    if kind == "fifo":
        os.mkfifo(tmp_path / "layout.toml")
        argument = "layout.toml"
    elif kind == "folder":
        (tmp_path / "layout.toml").mkdir()
        argument = "layout.toml"
    elif kind == "link to /dev/zero":
        (tmp_path / "layout.toml").symlink_to("/dev/zero")
        argument = "layout.toml"
    done, seconds = _derive_in_a_child(argument, tmp_path)
    assert done.returncode == 2, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert "Traceback" not in done.stderr and argument in done.stderr
    assert "regular file" in done.stderr or "folder" in done.stderr
    assert seconds < 60


def test_an_oversized_layout_is_refused_with_its_size_and_the_limit(tmp_path, capsys):
    cap = int(limit("layout_bytes"))
    assert cap >= 1000 * max(  # generous: a thousand times the largest shipped layout
        len(entry.read_bytes()) for entry in (resources.files("curvedswim") / "layouts").iterdir()
    )
    path = tmp_path / "big.toml"
    with open(path, "wb") as file:
        file.write(PAPER.encode("utf-8"))
        file.write(b"#" * (cap + 1 - len(PAPER.encode("utf-8"))) + b"\n")
    size = path.stat().st_size
    start = time.monotonic()
    assert main(["derive", str(path)]) == 2
    err = capsys.readouterr().err
    assert time.monotonic() - start < 5
    assert len(err.strip().splitlines()) == 1
    assert f"{size} bytes or more, larger than the {cap} bytes allowed" in err


def test_a_layout_that_fails_to_parse_is_not_echoed(tmp_path, capsys):
    secret = "root:x:0:0:SECRET-PASSWORD-LINE:/root:/bin/bash"
    cases = {
        "passwd.toml": secret + "\n",
        "binary.toml": b"name = 'x'\n\xff\xfe SECRET-PASSWORD-LINE\n",
        "key.toml": f"[a]\nx = 1\n[a]\n# {secret}\n",
    }
    for name, content in cases.items():
        path = tmp_path / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
        assert main(["derive", str(path)]) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1, err
        assert "SECRET" not in err and "root:x" not in err, err


# -- item 15 (functions): inverse hyperbolic functions, Abs, sign, Min, Max ----------------


def test_inverse_hyperbolic_functions_translate_to_casadi():
    import casadi as ca

    x = sp.Symbol("x")
    s = ca.SX.sym("s")
    for expr, points in (
        (sp.asinh(x), (-3.0, -0.2, 0.0, 0.7, 40.0)),
        (sp.acosh(x), (1.0, 1.3, 2.0, 50.0)),
        (sp.atanh(x), (-0.9, -0.1, 0.0, 0.5, 0.99)),
        (sp.asinh(2 * x) + sp.acosh(x + 2) * sp.atanh(x / 3), (-0.5, 0.0, 0.8)),
    ):
        function = ca.Function("f", [s], [to_casadi(expr, {x: s})])
        for point in points:
            assert float(function(point)) == pytest.approx(float(expr.subs(x, point)), rel=1e-14)


R_KINK = 0.5
M_KINK = 0.1
I_FRAME = 0.01


def _kink_positions(a, b):
    """The body-frame positions (m) of the kinked layout below, in NumPy: (2, 3, ...)."""
    u1 = a + np.abs(b - 0.2)
    v1 = 0.5 * np.maximum(a, b - 0.3) + 0.1 * np.arcsinh(b) + 0.05 * np.arccosh(b + 1.5)
    u2 = np.minimum(a, 0.1) - 1.5
    v2 = b + 0.1 * np.arctanh(b / 2)
    return np.array([
        [R_KINK * np.cos(v) * np.cos(u), R_KINK * np.cos(v) * np.sin(u), R_KINK * np.sin(v)]
        for u, v in ((u1, v1), (u2, v2))
    ])  # fmt: skip


KINKED = f"""
name = "kinked"
[surface]
kind = "sphere"
radius = {R_KINK}
[parameters]
m = {M_KINK}
[shape.a]
min = -0.3
max = 0.3
[shape.b]
min = 0.0
max = 0.6
[[mass]]
name = "one"
mass = "m"
position = ["R*cos(v)*cos(u)", "R*cos(v)*sin(u)", "R*sin(v)"]
[[mass]]
name = "two"
mass = "m"
position = ["R*cos(w)*cos(t)", "R*cos(w)*sin(t)", "R*sin(w)"]
[[body]]
name = "frame"
inertia_zz = {I_FRAME}
"""
KINK_COORDINATES = {
    "u": "a + Abs(b - 0.2)",
    "v": "0.5*Max(a, b - 0.3) + 0.1*asinh(b) + 0.05*acosh(b + 1.5)",
    "t": "Min(a, 0.1) - 1.5",
    "w": "b + 0.1*atanh(b/2)",
}


def _kinked_text() -> str:
    text = KINKED
    for name, formula in KINK_COORDINATES.items():
        text = text.replace(f"({name})", f"({formula})")
    return text


@pytest.fixture(scope="module")
def kinked(tmp_path_factory):
    path = tmp_path_factory.mktemp("kinked") / "kinked.toml"
    path.write_text(_kinked_text(), encoding="utf-8")
    model = ShapeDynamics(load_layout(path))
    return path, model, NumericModel(model)


def _finite_difference_model(a, b, h=1e-6):
    """I (kg m^2), A (2,) and F of the kinked layout from finite differences of its positions."""

    def inertia(a, b):
        r = _kink_positions(a, b)
        return M_KINK * np.sum(r[:, 0] ** 2 + r[:, 1] ** 2, axis=0) + I_FRAME

    def coupling(a, b):
        r = _kink_positions(a, b)
        columns = []
        for da, db in ((h, 0.0), (0.0, h)):
            dr = (_kink_positions(a + da, b + db) - _kink_positions(a - da, b - db)) / (2 * h)
            columns.append(M_KINK * np.sum(r[:, 0] * dr[:, 1] - r[:, 1] * dr[:, 0], axis=0))
        return np.array(columns)

    def local(a, b):
        return -coupling(a, b) / inertia(a, b)

    k = 1e-4  # the outer step: F differentiates the inner differences again
    F = (local(a + k, b)[1] - local(a - k, b)[1]) / (2 * k) - (
        local(a, b + k)[0] - local(a, b - k)[0]
    ) / (2 * k)
    return inertia(a, b), coupling(a, b), F, coupling


def _away_from_kinks(a, b, margin=2e-3):
    return min(abs(b - 0.2), abs(a - (b - 0.3)), abs(a - 0.1)) > margin


def test_abs_min_max_of_the_shape_derive_and_agree_with_finite_differences(kinked, tmp_path):
    path, model, numeric = kinked
    for expr in (model.inertia_zz, *model.connection, model.height_function):
        assert not expr.atoms(sp.Derivative, sp.re, sp.im, sp.DiracDelta, sp.Heaviside)
    module_path = tmp_path / "kinked_model.py"
    module_path.write_text(python_module(model, "derivations/shape_dynamics.py"), encoding="utf-8")
    module = _import(module_path)  # Min and Max print with functools, which it imports

    rng = np.random.default_rng(11)
    checked = 0
    for a, b in zip(rng.uniform(-0.3, 0.3, 40), rng.uniform(0.0, 0.6, 40)):
        if not _away_from_kinks(a, b):
            continue
        checked += 1
        inertia, coupling, F, _ = _finite_difference_model(a, b)
        assert float(numeric.inertia_zz([a, b])) == pytest.approx(inertia, rel=1e-13)
        assert np.array(numeric.connection([a, b])).ravel() == pytest.approx(coupling, rel=1e-7,
                                                                            abs=1e-10)
        assert module.connection(a, b) == pytest.approx(coupling, rel=1e-7, abs=1e-10)
        assert module.height_function(a, b) == pytest.approx(F, rel=1e-5, abs=1e-7)
        at = {sp.Symbol("a"): a, sp.Symbol("b"): b}
        assert float(model.evaluate(model.height_function).subs(at)) == pytest.approx(
            F, rel=1e-5, abs=1e-7)
    assert checked >= 30


def test_the_curvature_of_a_kinked_layout_has_no_part_on_its_kinks(kinked):
    """-oint A.ds / I around a rectangle that crosses the kinks b = 0.2 and b = a + 0.3 equals
    the integral of F over it: the a.e. curvature (d sign = 0, d Max = a step) misses nothing."""
    _, _, numeric = kinked
    a0, a1, b0, b1 = -0.1, 0.05, 0.1, 0.38

    def local(a, b):
        s = np.array([a, b])
        return -np.array(numeric.connection(s)).ravel() / float(numeric.inertia_zz(s))

    nodes = np.linspace(0.0, 1.0, 4001)
    loop = 0.0
    for (pa, pb), (qa, qb) in (((a0, b0), (a1, b0)), ((a1, b0), (a1, b1)),
                               ((a1, b1), (a0, b1)), ((a0, b1), (a0, b0))):
        values = [local(pa + t * (qa - pa), pb + t * (qb - pb)) @ [qa - pa, qb - pb]
                  for t in nodes]
        loop += np.trapezoid(values, nodes)

    height = _height_function(numeric)
    grid_a = np.linspace(a0, a1, 301)
    grid_b = np.linspace(b0, b1, 561)
    area = np.trapezoid([np.trapezoid([height(a, b) for a in grid_a], grid_a) for b in grid_b], grid_b)
    assert abs(area) > 1e-4
    assert loop == pytest.approx(area, rel=2e-4)


def _height_function(numeric):
    import casadi as ca

    model = numeric.model
    s = ca.SX.sym("s", 2)
    expr = to_casadi(model.evaluate(model.height_function), dict(zip(model.shape, [s[0], s[1]])))
    function = ca.Function("F", [s], [expr])
    return lambda a, b: float(function([a, b]))


def test_sign_of_the_shape_in_a_position_is_refused_with_one_line(tmp_path, capsys):
    path = tmp_path / "jump.toml"
    path.write_text(_kinked_text().replace("Abs(b - 0.2)", "0.1*sign(b - 0.2)"), encoding="utf-8")
    with pytest.raises(LayoutError) as refused:
        load_layout(path)
    message = str(refused.value)
    assert "mass[0] (one).position[0]" in message and "sign(b - 0.2)" in message
    assert "continuous" in message
    assert main(["derive", str(path)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    # sign of the parameters alone is a constant: allowed
    constant = tmp_path / "constant.toml"
    constant.write_text(_kinked_text().replace("Abs(b - 0.2)", "0.1*sign(m - 0.05)"),
                        encoding="utf-8")
    assert load_layout(constant).masses[0].coordinates["position"].has(sp.sign)


def test_a_kinked_layout_runs_through_the_cli(kinked, capsys):
    path, _, _ = kinked
    assert main(["derive", str(path), "--json"]) == 0
    capsys.readouterr()
    flags = ["--amplitude-h", "0.2", "--amplitude-v", "0.2", "--centre-v", "0.3"]
    assert main(["theory", str(path), *flags]) == 0
    assert "phi" in capsys.readouterr().out
    assert main(["simulate", str(path), *flags, "--t-end", "2"]) == 0
    assert math.isfinite(float(capsys.readouterr().out.split("phi_end = ")[1].split()[0]))


def test_a_layout_nested_too_deeply_is_one_line(tmp_path, capsys):
    path = tmp_path / "deep.toml"
    path.write_text("x = " + "[" * 3000 + "]" * 3000 + "\n", encoding="utf-8")
    assert main(["derive", str(path)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "nested too deeply" in err
