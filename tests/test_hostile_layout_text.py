"""Hostile layout text (issue 23, items 8, 10 and the layout parts of 15 and 17): look-alike
names, polynomial bombs, deep nesting, a byte-order mark and control characters in names."""

import math
import time

import numpy as np
import pytest
import sympy as sp

from curvedswim import LayoutError, load_layout
from curvedswim.cli import main
from curvedswim.model.expressions import polynomial_size
from curvedswim.model.layout_parser import derivation_terms
from curvedswim.limits import limit
from curvedswim.model.shipped import shipped_layouts
from curvedswim.model.symbolic import ShapeDynamics


def sphere(
    parameters="m_v = 0.116\na = 0.1\nb = 0.1\nc = 0.1\nd = 0.1",
    latitude="theta_v",
    mass="m_v",
    name='"probe"',
    mass_name='"north"',
    description='"a probe"',
) -> str:
    """A two-mass layout on a sphere whose second mass has LATITUDE and MASS."""
    return f'''name = {name}
description = {description}
motion = "rotation_z"

[surface]
kind = "sphere"
radius = 0.46

[parameters]
{parameters}

[shape.theta_h]
min = -0.35
max = 0.35

[shape.theta_v]
min = 0.0
max = 0.7

[[mass]]
name = "east"
mass = "m_v"
longitude = "theta_h"
latitude = "0.1*theta_v"

[[mass]]
name = {mass_name}
mass = "{mass}"
longitude = "0.3"
latitude = "{latitude}"

[[body]]
name = "track"
inertia_zz = "m_v * R**2"
'''


def write(tmp_path, text, name="layout.toml", encoding="utf-8"):
    path = tmp_path / name
    path.write_bytes(text.encode(encoding))
    return path


def refusal(tmp_path, text) -> LayoutError:
    with pytest.raises(LayoutError) as raised:
        load_layout(write(tmp_path, text))
    message = str(raised.value)
    assert "\n" not in message and "\x1b" not in message
    return raised.value


def mass_value(layout, name):
    mass = next(m for m in layout.masses if m.name == name)
    return float(mass.mass.subs(layout.values))


@pytest.fixture(autouse=True)
def no_model_cache(monkeypatch):
    monkeypatch.setenv("CURVEDSWIM_NO_MODEL_CACHE", "1")


# -- 8. look-alike names ------------------------------------------------------------------------


def test_a_fullwidth_name_clashing_with_a_parameter_is_refused_naming_both(tmp_path):
    # on main the mass silently took m_h's 0.116 (Python's parser reads "ｍ_h" as "m_h")
    text = sphere(parameters='m_v = 0.116\nm_h = 0.116\n"ｍ_h" = 5.0', mass="ｍ_h")
    error = refusal(tmp_path, text)
    assert error.key == "parameters.ｍ_h"
    assert "'\\uff4d_h'" in error.problem and "'m_h'" in error.problem
    assert "parameters.m_h" in error.problem


def test_a_fullwidth_name_alone_binds_to_its_own_value(tmp_path):
    # on main this was "undeclared symbol m_h": the table held the name as written
    layout = load_layout(
        write(tmp_path, sphere(parameters='m_v = 0.116\n"ｍ_h" = 5.0', mass="ｍ_h"))
    )
    assert mass_value(layout, "north") == 5.0
    assert mass_value(layout, "east") == 0.116


@pytest.mark.parametrize(
    "parameters, where",
    [
        ('m_v = 0.116\nfix = 1.0\n"ﬁx" = 2.0', "parameters.ﬁx"),  # the ligature fi
        ('m_v = 0.116\n"ℌ" = 1.0\nH = 2.0', "parameters.H"),  # black-letter H
    ],
)
def test_two_parameters_that_normalise_alike_are_refused(tmp_path, parameters, where):
    error = refusal(tmp_path, sphere(parameters=parameters))
    assert error.key == where
    assert "both read as" in error.problem


def test_a_shape_variable_that_reads_like_a_parameter_is_refused(tmp_path):
    text = (
        sphere()
        .replace("[shape.theta_h]", '[shape."ａ"]')
        .replace('longitude = "theta_h"', 'longitude = "ａ"')
    )
    error = refusal(tmp_path, text)
    assert error.key == "shape.ａ" and "parameters.a" in error.problem


def test_two_masses_whose_names_read_alike_are_refused(tmp_path):
    error = refusal(tmp_path, sphere(mass_name='"ｅast"'))
    assert error.key.endswith(".name") and "mass[0] (east).name" in error.problem


# -- 10. polynomial bombs ----------------------------------------------------------------------


@pytest.mark.parametrize(
    "latitude, numbers",
    [
        ("((theta_v + 1)**1000)**1000", ("1000000", "32")),  # nesting bypassed the exponent limit
        ("0.01*(a + b + c + d + theta_v)**200", ("200", "32")),  # reached 2 GB in expand
        ("0.01*(a + b + theta_v)**1000", ("1000", "32")),  # ran for minutes
        ("0.01*(a + b + c + d + theta_h + theta_v)**8", ("1287", "32")),  # terms, low degree
    ],
)
def test_polynomial_bombs_are_refused_quickly_with_the_numbers(tmp_path, latitude, numbers):
    start = time.perf_counter()
    error = refusal(tmp_path, sphere(latitude=latitude))
    assert time.perf_counter() - start < 2
    assert error.key == "mass[1] (north).latitude"
    for number in numbers:
        assert number in error.problem
    assert "CURVEDSWIM_MAX_" in error.problem


def test_masses_that_together_would_make_the_derivation_too_large_are_refused(tmp_path):
    # each coordinate is within the limits of one expression, three of them are not
    text = sphere()
    for sign in ("+", "-", "+ 0.5 +"):
        text += (
            f'\n[[mass]]\nmass = "m_v"\nlongitude = "theta_h {sign} 0.1*(a + theta_h)**10"\n'
            'latitude = "0.1*(b + theta_v)**10"\n'
        )
    error = refusal(tmp_path, text)
    assert error.key == "mass" and "CURVEDSWIM_MAX_DERIVATION_TERMS" in error.problem


def test_the_limits_leave_headroom_over_the_shipped_layouts():
    largest_degree, largest_terms, largest_total = 0, 0.0, 0.0
    for name in shipped_layouts():
        layout = load_layout(name)
        for mass in layout.masses:
            for key, expr in mass.coordinates.items():
                for component in list(expr) if key == "position" else [expr]:
                    degree, terms = polynomial_size(component)
                    largest_degree, largest_terms = (
                        max(largest_degree, degree),
                        max(largest_terms, terms),
                    )
        largest_total = max(
            largest_total, derivation_terms(layout.masses, lambda m: m.coordinates)[0]
        )
    assert 8 * largest_degree <= limit("polynomial_degree")
    assert 8 * largest_terms <= limit("expansion_terms")
    assert 8 * largest_total <= limit("derivation_terms")


def test_a_moderately_large_polynomial_loads_and_derives(tmp_path):
    # a mass on a flat disc (rho = u) at a profile of 12 terms: I(s) is sum m rho(s)^2 + I_b
    text = """name = "disc_polynomial"
motion = "rotation_z"
[surface]
kind = "revolution"
radius = 0.46
coordinate = "u"
rho = "u"
z = "0"
[parameters]
m_v = 0.116
a = 0.1
[shape.theta_h]
min = -0.35
max = 0.35
[shape.theta_v]
min = 0.0
max = 0.7
[[mass]]
name = "one"
mass = "m_v"
profile = "R*(1 + 0.1*theta_v)"
longitude = "theta_h"
[[mass]]
name = "two"
mass = "m_v"
profile = "R + 0.1*(a + theta_v)**10"
longitude = "theta_h + 0.35"
[[body]]
name = "track"
inertia_zz = "m_v * R**2"
"""
    start = time.perf_counter()
    model = ShapeDynamics(load_layout(write(tmp_path, text)))
    inertia, curvature = model.inertia_zz, model.curvature
    assert time.perf_counter() - start < 60
    theta_h, theta_v = sp.symbols("theta_h theta_v")
    point = {theta_h: 0.2, theta_v: 0.5}
    R, m, a = 0.46, 0.116, 0.1
    expected = m * (R * (1 + 0.1 * 0.5)) ** 2 + m * (R + 0.1 * (a + 0.5) ** 10) ** 2 + m * R**2
    assert math.isclose(float(model.evaluate(inertia).subs(point)), expected, rel_tol=1e-12)
    assert curvature.shape == (2, 2)


# -- 15. deep nesting ------------------------------------------------------------------------------


def test_a_toml_nested_3000_levels_is_one_layout_error(tmp_path):
    error = refusal(tmp_path, sphere() + "deep = " + "[" * 3000 + "]" * 3000 + "\n")
    assert "nested too deeply" in str(error)


def test_a_deep_value_is_not_echoed(tmp_path):
    # 150 levels parse as TOML; the message must neither recurse nor print the whole value
    error = refusal(tmp_path, sphere(name="[" * 150 + "1" + "]" * 150))
    assert error.key == "name" and len(str(error)) < 300


# -- 17. byte-order mark and control characters ---------------------------------------------------


def test_a_layout_with_a_byte_order_mark_loads_as_without(tmp_path):
    text = sphere(latitude="theta_v**2")
    plain = load_layout(write(tmp_path, text, "plain.toml"))
    marked = load_layout(write(tmp_path, "\ufeff" + text, "marked.toml"))
    assert (tmp_path / "marked.toml").read_bytes().startswith(b"\xef\xbb\xbf")
    assert ShapeDynamics(marked).curvature == ShapeDynamics(plain).curvature
    assert marked.values == plain.values


@pytest.mark.parametrize(
    "changes, key, shown",
    [
        ({"name": '"evil\\u001b[31m"'}, "name", "'\\x1b'"),
        ({"name": '"right\\u202eleft"'}, "name", "'\\u202e'"),
        ({"description": '"line\\u001b[2Jclear"'}, "description", "'\\x1b'"),
        ({"description": '"carriage\\rreturn"'}, "description", "'\\r'"),
        ({"mass_name": '"north\\u001b[31m"'}, "mass[1] (north\\x1b[31m).name", "'\\x1b'"),
    ],
)
def test_control_characters_in_names_are_refused_and_shown_escaped(tmp_path, changes, key, shown):
    error = refusal(tmp_path, sphere(**changes))
    assert error.key == key
    assert shown in error.problem


def test_a_description_may_hold_newlines_and_tabs(tmp_path):
    layout = load_layout(write(tmp_path, sphere(description='"one\\n\\ttwo"')))
    assert layout.description == "one\n\ttwo"


def test_the_cli_refuses_a_bomb_with_one_line_and_exit_2(tmp_path, capsys):
    path = write(tmp_path, sphere(latitude="((theta_v + 1)**1000)**1000"))
    start = time.perf_counter()
    assert main(["derive", str(path)]) == 2
    assert time.perf_counter() - start < 5
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "1000000" in lines[0] and "latitude" in lines[0]
    assert captured.out == ""


def test_the_inertia_of_the_probe_is_what_numpy_says(tmp_path):
    # the probe layout itself is sound: I(s) of two masses on the sphere plus the track
    layout = load_layout(write(tmp_path, sphere(latitude="theta_v**2")))
    inertia = ShapeDynamics(layout).evaluate(ShapeDynamics(layout).inertia_zz)
    theta_v = sp.Symbol("theta_v")
    R, m = 0.46, 0.116
    expected = m * R**2 * (np.cos(0.1 * 0.5) ** 2 + np.cos(0.5**2) ** 2 + 1)
    assert math.isclose(float(inertia.subs({theta_v: 0.5})), expected, rel_tol=1e-12)
