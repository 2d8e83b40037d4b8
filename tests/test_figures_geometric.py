"""Fig. 1b, 2c and 3b of the reproduction: their CSVs read back and checked against independent
computations (the geometric phase by quadrature, Stokes' theorem over the curvature map, the
robot's mirror symmetry), and no text outside the figures."""

import csv
import math
from collections import defaultdict

import numpy as np
import pytest
from matplotlib.path import Path as Polygon

from curvedswim.dynamics.environment import Environment
from curvedswim.reproduce import Reproduction, reproduce
from curvedswim.reproduce.core import PHASES_DEG
from curvedswim.reproduce.geometric import _half_period_later
from curvedswim.paper import PAPER_AMPLITUDE, PAPER_PERIOD
from curvedswim.theory.averaged import Theory

NAMES = {
    "fig1b": "fig1b_one_cycle",
    "fig2c": "fig2c_curvature_map",
    "fig3b": "fig3b_initial_velocity",
}


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    out = tmp_path_factory.mktemp("geometric")
    return out, reproduce(out, list(NAMES), progress=False)


def _read(path):
    """(the settings line, rows as dicts) of a figure's CSV."""
    with open(path) as stream:
        first = stream.readline()
        return first, list(csv.DictReader(stream))


def _omega_g(degrees, robot="sphere"):
    r = Reproduction(None)
    numeric = r.sphere if robot == "sphere" else r.cylinder
    return Theory(numeric, r.gait(degrees, robot), Environment()).omega_g


def test_no_text_outside_the_figures(made):
    _, r = made
    for name in NAMES.values():
        assert r.clipped[name] == []


def test_fig1b_ends_at_the_geometric_phase_and_its_strokes_cover_the_cycle(made):
    out, _ = made
    first, rows = _read(out / "fig1b_one_cycle.csv")
    assert first.startswith("# fig1b_one_cycle:")
    t = np.array([float(row["t [s]"]) for row in rows])
    phi = np.array([float(row["phi [rad]"]) for row in rows])
    stroke = np.array([int(row["stroke"]) for row in rows])
    T = PAPER_PERIOD
    # independent: -(1/T) int a / I dt by the periodic trapezoid rule on 8192 points
    assert phi[np.argmax(t)] == pytest.approx(_omega_g(90.0) * T, rel=1e-8)
    assert sorted(set(stroke)) == [1, 2, 3, 4]
    for k in (1, 2, 3, 4):
        inside = t[stroke == k]
        assert inside.min() == pytest.approx((k - 1) * T / 4, abs=1e-12)
        assert inside.max() == pytest.approx(k * T / 4, abs=1e-12)
        assert np.all(np.diff(inside) > 0)
    # the gait diagram drawn is the paper's sinusoid at phi_d = 90 deg (closed form)
    w = 2 * math.pi / T
    theta_h = np.array([float(row["theta_h [rad]"]) for row in rows])
    theta_v = np.array([float(row["theta_v [rad]"]) for row in rows])
    assert np.allclose(theta_h, PAPER_AMPLITUDE * np.sin(w * t), atol=1e-12)
    assert np.allclose(theta_v, PAPER_AMPLITUDE * (1 + np.cos(w * t)), atol=1e-12)


def _loops(out):
    _, rows = _read(out / "fig2c_curvature_map.csv")
    loops = defaultdict(list)
    for row in rows:
        loops[float(row["phi_d [deg]"])].append(
            (
                float(row["theta_h [rad]"]),
                float(row["theta_v [rad]"]),
                float(row["omega_g T [rad]"]),
            )
        )
    return {degrees: np.array(points) for degrees, points in loops.items()}


def test_fig2c_loops_turn_the_way_their_phase_says_and_enclose_it(made):
    out, _ = made
    loops = _loops(out)
    assert min(loops) < 0 < max(loops)  # both directions
    first, rows = _read(out / "fig2c_curvature_map_curvature.csv")
    assert "grid" in first
    grid = np.array(
        [
            [float(row[key]) for key in ("theta_h [rad]", "theta_v [rad]", "F [1/rad]")]
            for row in rows
        ]
    )
    steps = [np.diff(np.unique(grid[:, i]))[0] for i in (0, 1)]
    cell = steps[0] * steps[1]
    for degrees, points in loops.items():
        theta_h, theta_v, phase = points[:-1, 0], points[:-1, 1], points[0, 2]
        assert np.all(points[:, 2] == phase)
        assert phase == pytest.approx(_omega_g(degrees) * PAPER_PERIOD, rel=1e-9)
        area = 0.5 * np.sum(
            theta_h * np.roll(theta_v, -1) - np.roll(theta_h, -1) * theta_v
        )  # shoelace
        assert np.sign(area) == np.sign(phase) != 0
        # Stokes: omega_g T = the integral of F over the enclosed cells, counter-clockwise positive;
        # a cell the boundary crosses is misjudged by at most its F times its area
        inside = Polygon(np.column_stack([theta_h, theta_v])).contains_points(grid[:, :2])
        integral = np.sign(area) * np.sum(grid[inside, 2]) * cell
        perimeter = np.sum(np.hypot(np.diff(points[:, 0]), np.diff(points[:, 1])))
        bound = perimeter * math.hypot(*steps) * grid[:, 2].max()
        assert abs(integral - phase) < bound < 0.2 * abs(phase)


def _initial_velocities(out):
    _, rows = _read(out / "fig3b_initial_velocity.csv")
    series = defaultdict(dict)
    for row in rows:
        series[row["series"]][float(row["phi_d [deg]"])] = float(row["omega_i [rad/s]"])
    return series


def test_fig3b_mirrored_start_is_the_mirror_image_of_phi_d_plus_180(made):
    out, _ = made
    series = _initial_velocities(out)
    present = series["after a null gait, theta_h rising first"]
    mirrored = series["after a null gait, theta_h falling first"]
    assert sorted(present) == sorted(mirrored) == sorted(PHASES_DEG)
    scale = max(abs(value) for value in present.values())
    for degrees in PHASES_DEG:
        partner = (degrees + 180 + 180) % 360 - 180  # phi_d + 180 deg in (-180, 180]
        assert mirrored[degrees] == pytest.approx(-present[partner], abs=1e-9 * scale)
    # the mirror image of the +90 deg run is the -90 deg run started half a period later
    assert mirrored[-90] == pytest.approx(-present[90], abs=1e-9 * scale)


def test_the_mirrored_gait_is_the_mirror_image_of_phi_d_plus_180():
    r = Reproduction(None)
    t = np.linspace(0, 2 * PAPER_PERIOD, 333)
    mirror = np.array([[-1.0], [1.0]])
    for degrees in (*PHASES_DEG, 0):
        later = _half_period_later(r.gait(degrees))(t)
        partner = r.gait(degrees + 180)(t)
        for own, other in zip(later, partner):
            assert np.allclose(own, mirror * other, atol=1e-12)
        assert later[1][0, 0] < 0  # theta_h falling first


def test_fig3b_force_free_points_are_omega_g_and_the_cylinder_does_not_swim(made):
    out, r = made
    series = _initial_velocities(out)
    omega_g = {degrees: _omega_g(degrees) for degrees in PHASES_DEG}
    scale = max(abs(value) for value in omega_g.values())
    for degrees in PHASES_DEG:
        # without friction L stays 0: the first cycle's phi(T) / T is omega_g up to the RK4 error
        assert series["force-free, first cycle"][degrees] == pytest.approx(
            omega_g[degrees], abs=1e-9 * scale
        )
        assert abs(_omega_g(degrees, "cylinder")) < 1e-12 * scale
        assert abs(series["cylinder, force-free, first cycle"][degrees]) < 1e-9 * scale
    curve = series["omega_g, formula"]
    for degrees in (-90.0, 30.0, 150.0):
        assert curve[degrees] == pytest.approx(omega_g[degrees], rel=1e-9)


def test_fig3b_a_summary_row_for_every_phi_d_and_start(made):
    out, r = made
    series = _initial_velocities(out)
    rows = {row.claim: row for row in r.rows}
    for start in ("theta_h rising first", "theta_h falling first"):
        for degrees in PHASES_DEG:
            [claim] = [c for c in rows if f"phi_d = {degrees} deg, {start}" in c]
            expected = series[f"after a null gait, {start}"][degrees] / _omega_g(degrees)
            assert rows[claim].ours == pytest.approx(expected, rel=1e-9)
            assert rows[claim].paper is None and "issue" not in rows[claim].note


def test_the_robot_is_its_own_mirror_image_and_an_off_centre_well_breaks_it():
    """The premise of the mirrored start: I(s) even and a(s, s_dot) odd in theta_h; the tilt's
    well keeps the symmetry only because it is centred where the runs start (phi = 0)."""
    import dataclasses

    from curvedswim.reproduce import geometric

    r = Reproduction(None)
    generator = np.random.default_rng(3)
    s = generator.uniform([-0.35, 0.0], [0.35, 0.7], size=(64, 2)).T
    s_dot = generator.normal(size=(2, 64))
    mirror = np.array([[-1.0], [1.0]])
    inertia = np.asarray(r.sphere.inertia_zz(s)).ravel()
    momentum = np.asarray(r.sphere.internal_momentum(s, s_dot)).ravel()
    assert np.allclose(np.asarray(r.sphere.inertia_zz(mirror * s)).ravel(), inertia, rtol=1e-13)
    mirrored = np.asarray(r.sphere.internal_momentum(mirror * s, mirror * s_dot)).ravel()
    assert np.allclose(mirrored, -momentum, rtol=1e-12, atol=1e-15)

    def pair(reproduction):
        states = {m: geometric._before_switch(reproduction, m) for m in (False, True)}
        return (
            geometric._after_null(reproduction, 90.0, False, states[False]),
            geometric._after_null(reproduction, -90.0, True, states[True]),
        )

    present, mirrored_start = pair(r)
    assert mirrored_start == pytest.approx(-present, rel=1e-9)
    centred = r.environment()
    off_centre = dataclasses.replace(
        centred, potential=dataclasses.replace(centred.potential, phi_well=0.05)
    )
    r.environment = lambda *arguments, **keywords: off_centre
    present, mirrored_start = pair(r)
    assert abs(mirrored_start + present) > 1e-3 * abs(present)
