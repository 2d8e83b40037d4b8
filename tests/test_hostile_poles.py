"""Issue 23, item 9: poles found.  A pole that falls between the shape box's samples is refused
when the layout is loaded, and one that only a gait outside the box reaches is refused before
the run, both as one line naming where."""

import hashlib
import math
import re
from importlib import resources

import numpy as np
import pytest

from curvedswim import LayoutError, Scenario, Swimmer, load_layout
from curvedswim.store import model_cache
from curvedswim.cli import main
from curvedswim.dynamics.environment import Environment, SmoothCoulomb
from curvedswim.gaits import paper_gait
from curvedswim.model.layout_box import shape_samples
from curvedswim.dynamics.simulate import simulate
from curvedswim.orbits.steady import periodic_orbit
from curvedswim.theory.averaged import Theory
from curvedswim.model.source import source_digest, source_files

PAPER = (resources.files("curvedswim") / "layouts" / "paper2022.toml").read_text(encoding="utf-8")
EAST = 'longitude = "theta_h + 0.35"'  # mass[2] (horizontal_east)
POLE = 0.12345  # rad of theta_v, inside its box [0, 0.7] and between the box's samples


@pytest.fixture(autouse=True)
def own_cache(tmp_path, monkeypatch):
    """A cache folder of this test's own: no record of another run is read."""
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("CURVEDSWIM_NO_MODEL_CACHE", raising=False)


def paper_with(tmp_path, longitude: str, name: str = "poles.toml"):
    """The shipped paper2022 layout with horizontal_east's longitude replaced."""
    assert EAST in PAPER
    path = tmp_path / name
    path.write_text(PAPER.replace(EAST, f'longitude = "{longitude}"'), encoding="utf-8")
    return path


def test_the_issues_pole_falls_between_the_box_samples():
    """The defect's premise, computed apart from the check: on the box's grid the longitude
    theta_h + 0.35 + 1e-4/(theta_v - 0.12345) is finite at every sample (its largest size there
    is a few tenths of a rad), so sampling alone passed it."""
    layout = load_layout("paper2022")
    theta_h, theta_v = shape_samples(layout)
    longitude = theta_h + 0.35 + 1e-4 / (theta_v - POLE)
    assert np.isfinite(longitude).all()
    assert np.max(np.abs(longitude)) < 1.0
    assert np.min(np.abs(theta_v - POLE)) > 9e-4


def test_the_issues_layout_is_refused_at_load(tmp_path):
    path = paper_with(tmp_path, f"theta_h + 0.35 + 0.0001/(theta_v - {POLE})")
    with pytest.raises(LayoutError) as caught:
        load_layout(path)
    message = str(caught.value)
    assert "\n" not in message
    assert caught.value.key == "mass[2] (horizontal_east).longitude"
    assert "denominator theta_v - 0.12345 vanishes" in message
    found = float(re.search(r"theta_v=([-0-9.e]+)", message).group(1))
    assert found == pytest.approx(POLE, abs=1e-4)  # the point is named, rounded to 4 digits
    # a failed check stores no record, so a second load checks (and refuses) again
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    assert model_cache.checks(digest, code=source_digest()) is None
    with pytest.raises(LayoutError, match="vanishes"):
        load_layout(path)


@pytest.mark.parametrize(
    "longitude, words",
    [
        # a double pole: the denominator touches zero without changing sign
        (f"theta_h + 0.35 + 1e-6/(theta_v - {POLE})**2", "vanishes"),
        (f"theta_h + 0.35 + 1e-4/Abs(theta_v - {POLE})", "vanishes"),
        # expanded, so no factor shows the double root
        (f"theta_h + 0.35 + 1e-6/(theta_v**2 - 2*{POLE}*theta_v + {POLE}**2)", "vanishes"),
        # a point pole in the plane of both shape variables, off every grid line
        (
            f"theta_h + 0.35 + 1e-8/((theta_h - 0.01234)**2 + (theta_v - {POLE})**2)",
            "vanishes",
        ),
        # a root whose argument dips below zero only between two samples (0.129 to 0.131)
        ("theta_h + 0.35 + sqrt((theta_v - 0.13)**2 - 1e-6)", "is negative"),
        # a logarithm whose argument reaches zero between samples
        (f"theta_h + 0.35 + 0.01*log((theta_v - {POLE})**2)", "not positive"),
        # the cosine under a tangent vanishes at theta_v = pi/6 (between samples)
        ("theta_h + 0.35 + 1e-4*tan(3*theta_v)", "vanishes"),
    ],
)
def test_other_poles_and_domain_edges_between_samples_are_refused(tmp_path, longitude, words):
    with pytest.raises(LayoutError) as caught:
        load_layout(paper_with(tmp_path, longitude))
    assert caught.value.key == "mass[2] (horizontal_east).longitude"
    assert words in caught.value.problem
    assert "\n" not in str(caught.value)


def test_a_pole_just_outside_the_box_loads_and_runs(tmp_path):
    layout = load_layout(paper_with(tmp_path, "theta_h + 0.35 + 0.0001/(theta_v - 0.75)"))
    assert layout.upper[1] == 0.7
    swimmer, scenario = Swimmer.from_layout(layout), Scenario(t_end=3 * 10.73)
    run = swimmer.simulate(scenario.build_gait(layout), scenario)
    assert np.isfinite(run.phi).all()


def outside_gait(layout, vertical_amplitude: float):
    """The paper's gait with theta_v = 0.35 + a sin(...): beyond the box's 0.7 when a > 0.35."""
    return paper_gait(
        layout,
        math.pi / 2,
        10.73,
        horizontal_amplitude=0.35,
        vertical_amplitude=vertical_amplitude,
        vertical_centre=0.35,
    )


@pytest.fixture(scope="module")
def pole_outside(tmp_path_factory):
    """A layout with a pole at theta_v = 0.75, 0.05 rad outside its box, and a gait (made in
    Python: the command line refuses gaits outside the box) that reaches 0.8."""
    folder = tmp_path_factory.mktemp("outside")
    swimmer = Swimmer.from_layout(
        load_layout(paper_with(folder, "theta_h + 0.35 + 0.0001/(theta_v - 0.75)"))
    )
    gait = outside_gait(swimmer.layout, 0.45)
    return swimmer, gait


def test_the_code_lets_a_python_gait_leave_the_box(pole_outside):
    """Why the run-time check is needed: a gait made in Python is not held to the box unless it
    is checked (the CLI's gaits are), and on its own samples I and A are finite."""
    swimmer, gait = pole_outside
    with pytest.raises(Exception, match="above its maximum 0.7"):
        gait.check_limits(swimmer.layout)
    times = np.linspace(0.0, gait.period, 4001)
    shape = gait(times)[0]
    assert np.isfinite(np.asarray(swimmer.numeric.connection(shape))).all()
    assert np.min(np.abs(shape[1] - 0.75)) > 1e-6  # no sample sits on the pole


def _pole_time(swimmer, gait, message: str) -> float:
    """The time named in the message, where the gait must be on the pole theta_v = 0.75."""
    time = float(re.search(r"at t = ([-0-9.e]+) s", message).group(1))
    assert abs(gait(time)[0][1] - 0.75) < 1e-4
    return time


def test_a_pole_reached_only_outside_the_box_is_refused_before_the_run(pole_outside):
    swimmer, gait = pole_outside
    environment = Environment(SmoothCoulomb(3.4e-3), None)
    with pytest.raises(LayoutError) as caught:
        simulate(swimmer.numeric, gait, environment, 30.0, 0.01)
    message = str(caught.value)
    assert "\n" not in message and "A[theta_v]" in message and "gait's path" in message
    _pole_time(swimmer, gait, message)
    for verb in (
        lambda: Theory(swimmer.numeric, gait, environment),
        lambda: periodic_orbit(swimmer, gait, environment),
        lambda: simulate(swimmer.numeric, gait, environment, 30.0, 0.01, method="adaptive"),
    ):
        with pytest.raises(LayoutError, match="A\\[theta_v\\]"):
            verb()


def test_a_pole_between_dense_samples_is_found_by_zooming(tmp_path):
    """A pole of A (of order two) that none of the check's evenly spaced samples or
    the gait's own times comes near: the zoom into the peak finds it."""
    swimmer = Swimmer.from_layout(
        load_layout(paper_with(tmp_path, "theta_h + 0.35 + 1e-7/(theta_v - 0.7512345)"))
    )
    gait = outside_gait(swimmer.layout, 0.43)
    times = np.unique(gait._check_times(4097))
    coupling = np.asarray(swimmer.numeric.connection(gait(times)[0]))
    assert np.isfinite(coupling).all()
    with pytest.raises(LayoutError) as caught:
        swimmer.numeric.check_path(gait)
    time = float(re.search(r"at t = ([-0-9.e]+) s", str(caught.value)).group(1))
    assert abs(gait(time)[0][1] - 0.7512345) < 1e-5  # t is printed to 6 digits


def test_shipped_gaits_on_shipped_layouts_pass_the_path_check():
    for name in ("paper2022", "cylinder2022", "cone2022", "three_arms"):
        swimmer = Swimmer.from_layout(name)
        for gait in ("sinusoid", "strokes"):
            scenario = Scenario(gait=gait)
            try:
                built = scenario.build_gait(swimmer.layout)
            except Exception:  # a gait this layout has no sinusoid/strokes for
                continue
            swimmer.numeric.check_path(built)


def test_cli_simulate_of_the_issues_layout_exits_2_with_one_line(tmp_path, capsys):
    path = paper_with(tmp_path, f"theta_h + 0.35 + 0.0001/(theta_v - {POLE})")
    assert main(["simulate", str(path), "--t-end", "20"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "mass[2] (horizontal_east).longitude" in err and "Traceback" not in err


def test_the_pole_check_runs_inside_the_checked_code():
    """A record written by other checking code (before this check) does not match: the box
    check's source is part of the record's key."""
    assert "layout_box.py" in source_files()  # the checks key covers the model layer's source
