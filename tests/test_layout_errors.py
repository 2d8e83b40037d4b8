"""Bad layout files: one clear LayoutError naming the file, the key and the problem,
and from the CLI a message on stderr with exit status 2 (no traceback)."""

import pytest

from curvedswim import LayoutError, ShapeDynamics, load_layout
from curvedswim.cli import main

GOOD = """\
name = "good"
[surface]
kind = "sphere"
radius = 0.5
[shape.theta]
min = 0.0
max = 0.7
[[mass]]
name = "north"
mass = 0.1
longitude = "0"
latitude = "theta"
[[mass]]
name = "east"
mass = 0.1
longitude = "theta"
latitude = "0"
[[body]]
name = "frame"
inertia_zz = 0.01
"""


def write(tmp_path, text, name="layout.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_the_base_layout_is_good(tmp_path):
    model = ShapeDynamics(load_layout(write(tmp_path, GOOD)))
    assert [s.name for s in model.shape] == ["theta"]


CASES = [
    # (what, replace this, with this, key named in the message, words of the problem)
    (
        "unknown top-level key",
        'name = "good"',
        'name = "good"\ncolour = "red"',
        "colour",
        "unknown key",
    ),
    (
        "misspelt mass key",
        'latitude = "theta"',
        'lattitude = "theta"',
        "mass[0] (north).lattitude",
        "did you mean 'latitude'",
    ),
    (
        "missing mass",
        'mass = 0.1\nlongitude = "0"',
        'longitude = "0"',
        "mass[0] (north).mass",
        "missing",
    ),
    (
        "zero mass",
        'mass = 0.1\nlongitude = "0"',
        'mass = 0\nlongitude = "0"',
        "mass[0] (north).mass",
        "positive",
    ),
    (
        "negative mass",
        'mass = 0.1\nlongitude = "0"',
        'mass = -0.2\nlongitude = "0"',
        "mass[0] (north).mass",
        "positive",
    ),
    (
        "mass that moves with the shape",
        'mass = 0.1\nlongitude = "0"',
        'mass = "0.1*theta"\nlongitude = "0"',
        "mass[0] (north).mass",
        "undeclared symbol(s) theta",
    ),
    (
        "expression that does not parse",
        'latitude = "theta"',
        'latitude = "theta +* (2"',
        "mass[0] (north).latitude",
        "does not parse",
    ),
    (
        "undeclared symbol",
        'latitude = "theta"',
        'latitude = "theta_x"',
        "mass[0] (north).latitude",
        "undeclared symbol(s) theta_x",
    ),
    (
        "coordinate of the other surface",
        'latitude = "theta"',
        'height = "theta"',
        "mass[0] (north).height",
        "cylinder coordinate",
    ),
    (
        "latitude past the pole",
        'latitude = "theta"',
        'latitude = "3*theta"',
        "mass[0] (north).latitude",
        "off the surface",
    ),
    (
        "Cartesian position off the sphere",
        'longitude = "0"\nlatitude = "theta"',
        'position = ["0.5*cos(theta)", "0", "0.4*sin(theta)"]',
        "mass[0] (north).position",
        "off the surface",
    ),
    (
        "position with two components",
        'longitude = "0"\nlatitude = "theta"',
        'position = ["0.5", "0"]',
        "mass[0] (north).position",
        "three expressions",
    ),
    (
        "complex coordinate",
        'latitude = "theta"',
        'latitude = "sqrt(theta - 0.5)"',
        "mass[0] (north).latitude",
        "not a finite real number at theta=0",
    ),
    (
        "min equal to max",
        "max = 0.7",
        "max = 0.0",
        "shape.theta",
        "min (0.0) must be less than max (0.0)",
    ),
    ("min above max", "max = 0.7", "max = -0.2", "shape.theta", "must be less than max"),
    (
        "limit that is not a number",
        "max = 0.7",
        'max = "big"',
        "shape.theta.max",
        "must be a number",
    ),
    ("unknown surface", 'kind = "sphere"', 'kind = "torus"', "surface.kind", "sphere, cylinder"),
    ("negative radius", "radius = 0.5", "radius = -0.5", "surface.radius", "positive"),
    (
        "unknown motion",
        'name = "good"',
        'name = "good"\nmotion = "wobble"',
        "motion",
        "rotation_z, so3",
    ),
    (
        "two masses with one name",
        'name = "east"',
        'name = "north"',
        "mass[1] (north).name",
        "used twice",
    ),
    (
        "negative body inertia",
        "inertia_zz = 0.01",
        "inertia_zz = -0.01",
        "body[0] (frame).inertia_zz",
        "non-negative",
    ),
    (
        "body without inertia",
        "inertia_zz = 0.01",
        "mass = 1.0",
        "body[0] (frame).inertia_zz",
        "missing",
    ),
    (
        "shape variable named like a function",
        "[shape.theta]",
        "[shape.sin]",
        "shape.sin",
        "reserved",
    ),
    (
        "no masses at all",
        GOOD[GOOD.index("[[mass]]") : GOOD.index("[[body]]")],
        "",
        "mass",
        "missing",
    ),
]


@pytest.mark.parametrize("what,old,new,key,problem", CASES, ids=[case[0] for case in CASES])
def test_bad_layout_gets_one_clear_error(tmp_path, what, old, new, key, problem):
    assert old in GOOD, what
    path = write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(LayoutError) as raised:
        ShapeDynamics(load_layout(path))
    message = str(raised.value)
    assert message.startswith(str(path)), message
    assert raised.value.key == key, message
    assert problem in message, message


def test_empty_mass_array(tmp_path):
    text = "mass = []\n" + GOOD[: GOOD.index("[[mass]]")]
    with pytest.raises(LayoutError, match="mass: at least one"):
        load_layout(write(tmp_path, text))


def test_inertia_that_can_vanish_inside_the_limits(tmp_path):
    # one mass that can climb to the pole and nothing else: I = m R^2 cos^2(theta) = 0 at pi/2
    text = GOOD.replace("max = 0.7", "max = 1.5707963267948966")
    text = text[: text.index('[[mass]]\nname = "east"')]
    with pytest.raises(
        LayoutError, match=r"moment of inertia about the axis reaches .* at theta=1\.571"
    ) as raised:
        ShapeDynamics(load_layout(write(tmp_path, text)))
    assert str(raised.value).startswith(str(tmp_path))
    # the same layout with limits that stop short of the pole is fine
    ShapeDynamics(
        load_layout(write(tmp_path, text.replace("max = 1.5707963267948966", "max = 1.5")))
    )


def test_not_toml(tmp_path):
    path = write(tmp_path, "name = [unclosed\n")
    with pytest.raises(LayoutError, match="not a valid TOML file") as raised:
        load_layout(path)
    assert str(raised.value).startswith(str(path))


def test_missing_file_and_unknown_name(tmp_path):
    with pytest.raises(LayoutError, match="no such file"):
        load_layout(tmp_path / "absent.toml")
    with pytest.raises(LayoutError, match="shipped layouts are .*paper2022"):
        load_layout("paper2033")


def test_cli_reports_bad_layout_with_exit_status_2(tmp_path, capsys):
    path = write(tmp_path, GOOD.replace('latitude = "theta"', 'latitude = "theta_x"', 1))
    assert main(["derive", str(path), "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert str(path) in captured.err and "theta_x" in captured.err
    assert "Traceback" not in captured.err


@pytest.mark.parametrize(
    "arguments,words",
    [
        (["derive"], "LAYOUT"),
        (["derive", "paper2022", "--colour"], "unrecognized arguments: --colour"),
        (["derive", "paper2022", "--json", "--latex"], "not allowed with"),
        (["derive", "paper2022", "--out", "somewhere"], "--out is used with --write"),
        (["simulate-everything"], "invalid choice"),
    ],
)
def test_cli_bad_flags_exit_2(arguments, words, capsys):
    assert main(arguments) == 2
    assert words in capsys.readouterr().err


def test_cli_write_of_an_unshipped_layout_needs_out(tmp_path, capsys):
    assert main(["derive", str(write(tmp_path, GOOD)), "--write"]) == 2
    assert "--out" in capsys.readouterr().err


MOTOR = "[shape.theta]\nmin = 0.0\nmax = 0.7\n"


def test_motor_keys_are_read_and_map_commands_both_ways(tmp_path):
    text = GOOD.replace(
        MOTOR,
        MOTOR + "v_max = 0.3\na_max = 0.2\ncommand_per_rad = 651.9\ncommand_offset = 2048\n"
        "command_min = 0\ncommand_max = 4095\n",
    )
    (theta,) = load_layout(write(tmp_path, text)).shape
    assert (theta.v_max, theta.a_max, theta.command_min, theta.command_max) == (0.3, 0.2, 0, 4095)
    assert theta.command(0.5) == 2048 + 651.9 * 0.5
    assert theta.shape_of(theta.command(0.123)) == pytest.approx(0.123, abs=1e-15)
    (plain,) = load_layout(write(tmp_path, GOOD, "plain.toml")).shape
    assert plain.v_max == plain.a_max == float("inf") and plain.command(0.25) == 0.25


@pytest.mark.parametrize(
    "line, key, problem",
    [
        ("v_max = -0.3", "shape.theta.v_max", "must be positive"),
        ("a_max = 0", "shape.theta.a_max", "must be positive"),
        ('v_max = "fast"', "shape.theta.v_max", "must be a number"),
        ("command_per_rad = 0", "shape.theta.command_per_rad", "must not be 0"),
        ("command_min = 10\ncommand_max = 5", "shape.theta", "command_min (10.0) must be less"),
        ("v_maximum = 1", "shape.theta.v_maximum", "did you mean 'v_max'"),
    ],
)
def test_bad_motor_keys_name_the_key(tmp_path, line, key, problem):
    with pytest.raises(LayoutError) as raised:
        load_layout(write(tmp_path, GOOD.replace(MOTOR, MOTOR + line + "\n")))
    assert key in str(raised.value) and problem in str(raised.value)
