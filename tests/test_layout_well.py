"""The tilt well derived from the layout (gravity law "layout"): its symbolic form against the
paper's V = -m_s g R sin(theta_g) cos(phi), its torque against a finite difference of U
evaluated from NumPy positions, runs against the small_angle and full laws, the averaged
theory's tau_g against a NumPy average, the tabulated sweep against single runs, and the old
laws' integrators unchanged to the operation."""

import json
import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from curvedswim import Swimmer
from curvedswim import swimmer as swimmer_module
from curvedswim.dynamics.body import body_rates, gait_terms
from curvedswim.dynamics.environment import STANDARD_GRAVITY, GravityWell
from curvedswim.model.layout import load_layout
from curvedswim.model.layout_schema import LayoutError
from curvedswim.model.numeric import NumericModel
from curvedswim.scenario import Scenario
from curvedswim.dynamics.simulate import grid_step, simulate
from curvedswim.model.symbolic import ShapeDynamics
from curvedswim.model.symbolic.potential import g, phi, theta_g
from curvedswim.sweeps.sweep import run_sweep

R_AXIS = 0.5  # m
MASSES_AXIS = (0.2, 0.3)  # kg
AXIS = f"""name = "axis_well"
description = "two masses sliding along the line x = R, y = 0 of a cylinder"
motion = "rotation_z"

[surface]
kind = "cylinder"
radius = {R_AXIS}

[parameters]
m_a = {MASSES_AXIS[0]}
m_b = {MASSES_AXIS[1]}

[shape.h_a]
min = -0.5
max = 0.8

[shape.h_b]
min = -0.5
max = 0.8

[[mass]]
name = "a"
mass = "m_a"
angle = "0"
height = "h_a"

[[mass]]
name = "b"
mass = "m_b"
angle = "0"
height = "h_b"

[[body]]
name = "frame"
inertia_zz = "0.05"
"""

R_SPHERE = 0.46  # m
M_V, M_H, M_TRACK = 0.116, 0.116, 0.388  # kg
EAST, WEST = 0.5, -0.2  # rad, the horizontal motors' longitudes beside theta_h: <M_y> != 0
SPHERE = f"""name = "lopsided"
description = "the paper's motors, the horizontal pair off-centre, the track a point mass"
motion = "rotation_z"

[surface]
kind = "sphere"
radius = {R_SPHERE}

[parameters]
m_v = {M_V}
m_h = {M_H}
m_track = {M_TRACK}

[shape.theta_h]
min = -0.35
max = 0.35

[shape.theta_v]
min = 0.0
max = 0.7

[[mass]]
name = "vertical_north"
mass = "m_v"
longitude = "0"
latitude = "theta_v"

[[mass]]
name = "vertical_south"
mass = "m_v"
longitude = "0"
latitude = "-theta_v"

[[mass]]
name = "horizontal_east"
mass = "m_h"
longitude = "theta_h + {EAST}"
latitude = "0"

[[mass]]
name = "horizontal_west"
mass = "m_h"
longitude = "theta_h + ({WEST})"
latitude = "0"

[[mass]]
name = "track"
mass = "m_track"
position = ["R", "0", "0"]
"""


def _swimmer(tmp_path, text, name):
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return Swimmer.from_layout(str(path))


@pytest.fixture
def axis(tmp_path):
    return _swimmer(tmp_path, AXIS, "axis_well")


@pytest.fixture
def sphere(tmp_path):
    return _swimmer(tmp_path, SPHERE, "lopsided")


def _sphere_moment(theta_h, theta_v):
    """(M_x, M_y) (kg m) of the SPHERE layout from its masses' positions, in NumPy."""
    longitudes = [0.0, 0.0, theta_h + EAST, theta_h + WEST]
    latitudes = [theta_v, -theta_v, 0.0 * theta_h, 0.0 * theta_h]
    masses = [M_V, M_V, M_H, M_H]
    M_x = M_TRACK * R_SPHERE + sum(
        m * R_SPHERE * np.cos(b) * np.cos(lon) for m, lon, b in zip(masses, longitudes, latitudes)
    )
    M_y = sum(
        m * R_SPHERE * np.cos(b) * np.sin(lon) for m, lon, b in zip(masses, longitudes, latitudes)
    )
    return M_x, M_y


def test_the_axis_well_is_the_papers_well(axis):
    well = axis.symbolic.well
    m_s = sum(MASSES_AXIS)
    values = axis.symbolic.parameters
    U = sp.sympify(axis.symbolic.evaluate(well.potential))
    paper = -m_s * g * R_AXIS * sp.sin(theta_g) * sp.cos(phi)
    assert sp.simplify(U - paper) == 0
    torque = axis.symbolic.evaluate(well.torque)
    series = sp.series(torque, phi, 0, 3).removeO()
    assert sp.simplify(series + m_s * g * R_AXIS * sp.sin(theta_g) * phi) == 0
    assert values  # the parameters were substituted, not absent


def test_the_torque_is_minus_the_phi_derivative_of_U_from_positions(sphere):
    numeric = sphere.numeric
    well = GravityWell(0.03, numeric.total_mass, numeric.radius, law="layout")
    rng = np.random.default_rng(3)
    for _ in range(5):
        theta_h, theta_v = rng.uniform(-0.35, 0.35), rng.uniform(0.0, 0.7)
        angle = rng.uniform(-3.0, 3.0)
        M_x, M_y = _sphere_moment(theta_h, theta_v)

        def U(turn):  # -g sin(theta_g) sum_i m_i x_i^lab
            return (
                -STANDARD_GRAVITY * math.sin(0.03) * (math.cos(turn) * M_x - math.sin(turn) * M_y)
            )

        h = 1e-5
        difference = -(U(angle + h) - U(angle - h)) / (2 * h)
        moment = np.asarray(numeric.mass_moment([theta_h, theta_v])).ravel()
        assert moment == pytest.approx([M_x, M_y], rel=1e-13, abs=1e-15)
        assert float(well.torque(angle, moment)) == pytest.approx(difference, rel=1e-8, abs=1e-12)


def _run(swimmer, **settings):
    scenario = Scenario(**{"t_end": 30.0, "dt": 0.01, "friction": "none", **settings})
    gait = scenario.build_gait(swimmer.layout)
    return simulate(
        swimmer.numeric,
        gait,
        scenario.build_environment(swimmer.numeric),
        scenario.t_end,
        scenario.dt,
        scenario.method,
        phi0=scenario.phi0,
        compile=False,
    )


def test_on_the_axis_the_layout_law_is_full_and_small_angle_to_third_order(axis):
    differences = []
    for phi0 in (0.1, 0.05):
        runs = {
            law: _run(axis, gravity_law=law, theta_g=0.01, phi0=phi0)
            for law in ("layout", "full", "small_angle")
        }
        np.testing.assert_allclose(runs["layout"].phi, runs["full"].phi, rtol=1e-11, atol=1e-14)
        np.testing.assert_allclose(runs["layout"].L, runs["full"].L, rtol=1e-11, atol=1e-15)
        differences.append(np.max(np.abs(runs["layout"].phi - runs["small_angle"].phi)))
        assert 0 < differences[-1] < 0.05 * phi0  # a correction, not another motion
    assert differences[0] / differences[1] == pytest.approx(8.0, rel=0.1)  # halving phi0: 1/8


def _head_gait_terms(numeric, shape_path, parameters):
    """gait_terms as the code before the layout law built it."""
    t = ca.SX.sym("t")
    s, s_dot, _ = shape_path(t)
    terms = ca.vertcat(numeric.inertia_zz(s), numeric.internal_momentum(s, s_dot))
    return ca.Function("gait_terms", [t, parameters], [terms], ["t", "p"], ["terms"])


def _head_body_rates(environment, parameters):
    """body_rates as the code before the layout law built it, with the old laws written out."""
    x, terms = ca.SX.sym("x", 4), ca.SX.sym("terms", 2)
    phi_value, L = x[0], x[1]
    phi_dot = (L - terms[1]) / terms[0]
    well = environment.potential
    total = 0.0
    total = total + environment.friction.torque(phi_dot)
    total = total + -well.tau_g * (phi_value if well.law == "small_angle" else ca.sin(phi_value))
    x_dot = ca.vertcat(phi_dot, total, phi_value, L)
    return ca.Function(
        "body_rates", [x, terms, parameters], [x_dot], ["x", "terms", "p"], ["x_dot"]
    )


@pytest.mark.parametrize("law", ["small_angle", "full"])
def test_the_old_laws_build_the_same_step_to_the_operation(law):
    swimmer = Swimmer.from_layout("paper2022")
    numeric, scenario = swimmer.numeric, Scenario(gravity_law=law)
    environment = scenario.build_environment(numeric)
    gait = scenario.build_gait(swimmer.layout)
    none = ca.SX(0, 1)
    new = grid_step(
        body_rates(environment, none),
        gait_terms(numeric, gait.casadi, none, environment),
        0.01,
        "rk4",
    )
    old = grid_step(
        _head_body_rates(environment, none),
        _head_gait_terms(numeric, gait.casadi, none),
        0.01,
        "rk4",
    )
    assert new.serialize() == old.serialize()
    start = ca.DM([0, 0.02, -1e-3, 0, 0])
    assert np.array_equal(
        np.asarray(new.fold(500)(start, [])), np.asarray(old.fold(500)(start, []))
    )


def test_the_averaged_theorys_well_is_the_mean_mass_moment(sphere):
    scenario = Scenario(gravity_law="layout", theta_g=2e-4)
    gait = scenario.build_gait(sphere.layout)
    theory = sphere.theory(gait, scenario)
    t = np.arange(4096) * (gait.period / 4096)
    theta_h, theta_v = np.atleast_2d(gait(t)[0])
    M_x, M_y = (np.mean(M) for M in _sphere_moment(theta_h, theta_v))
    assert abs(M_y) > 1e-3 * abs(M_x)  # the horizontal pair is off-centre
    expected = STANDARD_GRAVITY * math.sin(2e-4) * math.hypot(M_x, M_y)
    assert theory.tau_g == pytest.approx(expected, rel=1e-9)
    assert theory.well_centre == pytest.approx(-math.atan2(M_y, M_x), rel=1e-9)
    assert "layout well averaged" in [a.name for a in theory.assumptions()]
    small = sphere.theory(gait, Scenario(theta_g=2e-4))
    assert small.tau_g == pytest.approx(
        (4 * 0.116 + 0.388) * STANDARD_GRAVITY * R_SPHERE * math.sin(2e-4), rel=1e-12
    )


def test_steady_orbit_with_the_layout_law_returns_to_its_start(sphere):
    scenario = Scenario(gravity_law="layout", tau_c=3.4e-3)
    gait = scenario.build_gait(sphere.layout)
    orbit = sphere.steady(gait, scenario)
    assert orbit.residual < 1e-9 and orbit.stable
    run = simulate(
        sphere.numeric,
        gait,
        scenario.build_environment(sphere.numeric),
        gait.period,
        scenario.dt,
        "rk4",
        phi0=orbit.phi0,
        L0=orbit.L0,
        compile=False,
    )
    assert run.phi[-1] == pytest.approx(orbit.phi0, abs=1e-8)
    assert run.L[-1] == pytest.approx(orbit.L0, abs=1e-9)
    small = sphere.steady(gait, Scenario(tau_c=3.4e-3))
    assert abs(orbit.phi_ss - small.phi_ss) > 1e-3 * abs(small.phi_ss)  # the well did change


def test_the_tabulated_sweep_takes_the_mass_moment(sphere):
    scenario = Scenario(gravity_law="layout", method="rk4", dt=0.02, t_end=40.0, theta_g=1e-3)
    values = [1e-3, 3.4e-3]
    result = run_sweep(sphere.numeric, scenario, "tau_c", values, workers=1, progress=False)
    for row, value in zip(result.rows, values):
        run = scenario.replace(tau_c=value)
        alone = simulate(
            sphere.numeric,
            run.build_gait(sphere.layout),
            run.build_environment(sphere.numeric),
            run.t_end,
            run.dt,
            run.method,
        )
        assert float(row["phi_end"]) == pytest.approx(alone.phi[-1], rel=1e-12, abs=1e-15)
        assert float(row["L_end"]) == pytest.approx(alone.L[-1], rel=1e-12, abs=1e-17)


def test_sharp_coulomb_with_the_layout_law_on_the_axis_is_full(axis):
    runs = [
        _run(axis, gravity_law=law, theta_g=0.02, phi0=0.1, friction="coulomb", tau_c=1e-3)
        for law in ("layout", "full")
    ]
    np.testing.assert_allclose(runs[0].phi, runs[1].phi, rtol=1e-9, atol=1e-12)


def test_a_body_with_a_mass_and_no_centre_is_named(tmp_path):
    text = AXIS.replace('inertia_zz = "0.05"', 'inertia_zz = "0.05"\nmass = "0.1"')
    swimmer = _swimmer(tmp_path, text, "no_centre")
    with pytest.raises(LayoutError, match=r"body\[0\] \(frame\)\.centre.*add centre"):
        Scenario(gravity_law="layout").build_environment(swimmer.numeric)
    Scenario(gravity_law="full").build_environment(swimmer.numeric)  # the old laws need none
    assert swimmer.summary()["well"] is None


def test_derive_prints_the_well(axis):
    summary = axis.summary()
    assert set(summary["well"]) == {"M_x", "M_y", "U"}
    M_x = sp.sympify(summary["well"]["M_x"])
    assert float(M_x) == pytest.approx(sum(MASSES_AXIS) * R_AXIS, rel=1e-14)
    assert sp.sympify(summary["symbolic"]["well"]["M_y"]) == 0
    assert r"U(\phi) &=" in axis.latex() and "U = " in axis.describe()


def test_a_cached_model_without_the_mass_moment_is_derived_again(tmp_path, monkeypatch):
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("CURVEDSWIM_NO_MODEL_CACHE", raising=False)
    monkeypatch.setattr(swimmer_module, "_SWIMMERS", {})
    layout_path = tmp_path / "axis_well.toml"
    layout_path.write_text(AXIS)
    first = Swimmer.from_layout(str(layout_path))
    expected = np.asarray(first.numeric.mass_moment([0.1, 0.2]))
    (path,) = (tmp_path / "cache" / "models").glob("*.json")
    entry = json.loads(path.read_text())
    del entry["numeric"]["functions"]["mass_moment"]  # an entry written before the layout law
    del entry["numeric"]["mass_moment_problem"]
    from curvedswim.store import model_cache

    path.unlink()  # written again by this user's process: its tag is good, the entry is old
    model_cache.MODELS.put(path.stem.rsplit("_", 1)[0], json.dumps(entry).encode())
    swimmer_module._SWIMMERS.clear()
    with pytest.warns(RuntimeWarning, match="mass_moment"):
        again = Swimmer.from_layout(str(layout_path)).numeric
    assert np.array_equal(np.asarray(again.mass_moment([0.1, 0.2])), expected)


def test_a_fit_refuses_an_unknown_gravity_law_naming_the_laws():
    # the layout law is fitted (tests/test_world_edges.py recovers theta_g under it)
    from curvedswim.identify.fit import IdentificationError, RecordingModel

    numeric = NumericModel(ShapeDynamics(load_layout("paper2022")))
    with pytest.raises(IdentificationError, match="small_angle, full, layout, not 'tilted'"):
        RecordingModel(numeric, None, gravity_law="tilted")


def test_the_adaptive_path_takes_the_mass_moment(axis):
    runs = [
        _run(axis, gravity_law=law, theta_g=0.01, phi0=0.2, method="adaptive", t_end=20.0)
        for law in ("layout", "full")
    ]
    np.testing.assert_allclose(runs[0].phi, runs[1].phi, rtol=1e-8, atol=1e-11)
    assert np.max(np.abs(runs[0].phi)) > 0.1  # it swings in the well


def test_the_papers_well_on_a_surface_of_revolution_is_warned_about():
    """small_angle and full take every mass at R; on the outer torus the masses sit near 3R,
    so a run says so and points to the layout law (which it then does not say)."""
    from curvedswim import Scenario, Swimmer

    torus, sphere = Swimmer.from_layout("torus2022"), Swimmer.from_layout("paper2022")
    short = Scenario(method="rk4", t_end=30.0)
    for law in ("small_angle", "full"):
        warned = torus.simulate(short.replace(gravity_law=law).build_gait(torus.layout), short.replace(gravity_law=law)).warnings
        assert any("--gravity-law layout" in text for text in warned), law
    quiet = [
        torus.simulate(short.replace(gravity_law="layout").build_gait(torus.layout), short.replace(gravity_law="layout")).warnings,
        torus.simulate(short.replace(theta_g=0.0).build_gait(torus.layout), short.replace(theta_g=0.0)).warnings,
        sphere.simulate(short.build_gait(sphere.layout), short).warnings,
    ]
    assert not any("--gravity-law layout" in text for warned in quiet for text in warned)
