"""One world model in every verb, at its edges: each verb asks the laws themselves.

- whether there is a well: the layout law's own stiffness g sin(theta_g) |M(s)|, not
  m_s g R sin(theta_g) (a body whose centre of mass stays on the axis has none);
- the step check: the layout well's largest torque per radian along the gait, not m_s R (on
  the torus the masses sit near 3 R: the old bound accepted a step that blows up);
- the fit: the layout law is fitted, theta_g recovered from a recording made under it;
- a sharp friction law registered here: steady sweeps and continuation treat it as sharp
  (event-located maps), as the registry says, not as smooth because its name is not coulomb.
"""

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import curvedswim
from curvedswim import Swimmer
from curvedswim.dynamics import simulate as simulate_module
from curvedswim.dynamics.environment import (
    FRICTION_LAWS,
    STANDARD_GRAVITY,
    TAU_C,
    FrictionLaw,
    Parameter,
    Viscous,
    register_friction_law,
)
from curvedswim.dynamics.schemes import SCHEMES
from curvedswim.dynamics.simulate import SimulationError, simulate, step_warnings
from curvedswim.identify import Recording, fit_trajectory
from curvedswim.orbits.continuation import continuable, steady_curve
from curvedswim.orbits.steady import has_well, well_stiffness
from curvedswim.scenario import Scenario
from curvedswim.sweeps.sweep import run_sweep

LAYOUTS = Path(curvedswim.__file__).parent / "layouts"

TWINS = """
[[mass]]
name = "vertical_north_twin"
mass = "m_v"
longitude = "pi"
latitude = "theta_v"

[[mass]]
name = "vertical_south_twin"
mass = "m_v"
longitude = "pi"
latitude = "-theta_v"

[[mass]]
name = "horizontal_east_twin"
mass = "m_h"
longitude = "theta_h + 0.35 + pi"
latitude = "0"

[[mass]]
name = "horizontal_west_twin"
mass = "m_h"
longitude = "theta_h - 0.35 + pi"
latitude = "0"
"""


@pytest.fixture(scope="module")
def balanced(tmp_path_factory):
    """The paper's robot with every motor twinned half a turn round the axis and the track's
    centre of mass on the axis: the centre of mass never leaves the axis."""
    text = (LAYOUTS / "paper2022.toml").read_text()
    text = text.replace('name = "paper2022"', 'name = "balanced"')
    text = text.replace('centre = ["R", "0", "0"]', 'centre = ["0", "0", "0"]')
    path = tmp_path_factory.mktemp("balanced") / "balanced.toml"
    path.write_text(text + TWINS)
    return Swimmer.from_layout(str(path))


def test_a_centre_of_mass_on_the_axis_has_no_well_under_the_layout_law(balanced):
    numeric = balanced.numeric
    scenario = Scenario(gravity_law="layout", theta_g=0.2, tau_c=3.4e-3)
    gait = scenario.build_gait(balanced.layout)
    environment = scenario.build_environment(numeric)
    # the old decision: m_s g R sin(theta_g) is not 0, so it took the orbit to be in a well
    old_tau_g = numeric.total_mass * STANDARD_GRAVITY * numeric.radius * math.sin(0.2)
    assert old_tau_g > 0.1
    # the body itself: a run in this tilt is the run with no tilt at all, to the bit
    runs = [
        simulate(numeric, gait, run.build_environment(numeric), 30.0, 0.01, "rk4", compile=False)
        for run in (scenario, scenario.replace(theta_g=0.0))
    ]
    assert np.array_equal(runs[0].phi, runs[1].phi)
    assert well_stiffness(environment, numeric, gait) == 0.0
    assert not has_well(environment, numeric, gait)
    # so the orbit is one of L alone, phi drifting; the old solve refused it (a neutral phi)
    orbit = balanced.steady(gait, scenario)
    assert orbit.drift_per_cycle is not None and math.isnan(orbit.phi_ss)
    one_period = simulate(
        numeric, gait, environment, gait.period, 0.01, "rk4", L0=orbit.L0, compile=False
    )
    assert one_period.L[-1] == pytest.approx(orbit.L0, rel=1e-9)
    assert one_period.phi[-1] == pytest.approx(orbit.drift_per_cycle, rel=1e-9)
    assert abs(orbit.drift_per_cycle) > 1e-3  # it swims: a drift, not a rest


def test_the_layout_wells_stiffness_is_g_sin_theta_g_times_the_largest_moment():
    torus = Swimmer.from_layout("torus2022")
    scenario = Scenario(gravity_law="layout", theta_g=0.3)
    gait = scenario.build_gait(torus.layout)
    environment = scenario.build_environment(torus.numeric)
    shapes = np.atleast_2d(gait(np.linspace(0.0, gait.period, 2001))[0])
    moment = np.asarray(torus.numeric.mass_moment(shapes))
    expected = STANDARD_GRAVITY * math.sin(0.3) * np.max(np.hypot(*moment))
    assert well_stiffness(environment, torus.numeric, gait) == pytest.approx(expected, rel=1e-4)
    # the masses sit near 3 R: the layout well is stiffer than m_s g R sin(theta_g)
    paper = torus.numeric.total_mass * STANDARD_GRAVITY * torus.numeric.radius * math.sin(0.3)
    assert expected > 2.5 * paper


def test_the_step_check_bounds_the_layout_well_by_its_own_slope_on_the_torus(monkeypatch):
    torus = Swimmer.from_layout("torus2022")
    numeric = torus.numeric
    scenario = Scenario(
        gravity_law="layout", theta_g=math.pi / 2, friction="none", period=20.0, phi0=0.1
    )
    gait = scenario.build_gait(torus.layout)
    environment = scenario.build_environment(numeric)
    shapes = np.atleast_2d(gait(np.linspace(0.0, gait.period, 2001))[0])
    inertia = np.asarray(numeric.inertia_zz(shapes)).ravel()
    moment = np.hypot(*np.asarray(numeric.mass_moment(shapes)))
    # the rates sqrt(k / I), written out: the layout's own and the old bound's (k at m_s R)
    own = float(np.max(np.sqrt(STANDARD_GRAVITY * moment / inertia)))
    old = math.sqrt(STANDARD_GRAVITY * numeric.total_mass * numeric.radius / inertia.min())
    limit = SCHEMES["rk4"].stability_limit
    dt = 1.4  # s
    assert old * dt < 0.85 * limit < limit * 1.2 < own * dt  # the old bound accepted it
    with pytest.raises(SimulationError, match="stab"):
        step_warnings(numeric, gait, environment, dt, "rk4")
    # and rightly: run at that step (the check bypassed), RK4 leaves the well it swings in
    fine = simulate(numeric, gait, environment, 40.0, 0.01, "rk4", phi0=0.1, compile=False)
    monkeypatch.setattr(simulate_module, "step_warnings", lambda *arguments, **options: [])
    coarse = simulate(numeric, gait, environment, 40.0, dt, "rk4", phi0=0.1, compile=False)
    swing = np.max(np.abs(fine.phi))
    assert swing < 1.0  # the swing in the well, from phi0 = 0.1 rad
    assert not np.all(np.isfinite(coarse.phi)) or np.max(np.abs(coarse.phi)) > 10 * swing
    # a step inside the layout's own bound runs and follows the fine run
    monkeypatch.undo()
    safe = 0.8 * limit / own
    inside = simulate(numeric, gait, environment, 40.0, safe, "rk4", phi0=0.1, compile=False)
    assert np.max(np.abs(inside.phi)) < 1.2 * swing


def _sphere_layout(tmp_path):
    """The paper's robot with its track's centre of mass at 0.6 R: M is not m_s R."""
    text = (LAYOUTS / "paper2022.toml").read_text()
    text = text.replace('name = "paper2022"', 'name = "short_boom"')
    text = text.replace('centre = ["R", "0", "0"]', 'centre = ["0.6 * R", "0", "0"]')
    path = tmp_path / "short_boom.toml"
    path.write_text(text)
    return Swimmer.from_layout(str(path))


def test_the_fit_recovers_theta_g_from_a_recording_made_under_the_layout_law(tmp_path):
    swimmer = _sphere_layout(tmp_path)
    numeric = swimmer.numeric
    truth = {"tau_c": 3.4e-3, "theta_g": 1.2e-4}
    scenario = Scenario(gravity_law="layout", v_s=0.01, **truth)
    gait = scenario.build_gait(swimmer.layout)
    run = simulate(
        numeric, gait, scenario.build_environment(numeric), 250.0, 0.005, "rk4",
        output_dt=0.05, compile=False,
    )
    start = {"tau_c": 4.0e-3, "theta_g": 1.0e-4}
    exact = Recording.from_arrays(run.t, run.phi, run.shape, run.names)
    fit = fit_trajectory(numeric, exact, initial=start, gravity_law="layout")
    assert fit.converged
    for name, value in truth.items():  # measured: 3e-10 (tau_c) and 6e-10 (theta_g) off
        assert fit.values[name] == pytest.approx(value, rel=1e-7)
    # with 1 mrad of tracking noise (measured over seeds 1-5: theta_g within 0.1 %, 0.5 to
    # 2.4 of its standard errors)
    noise = np.random.default_rng(1).standard_normal(run.t.size) * 1e-3
    noisy = Recording.from_arrays(run.t, run.phi + noise, run.shape, run.names)
    fit = fit_trajectory(numeric, noisy, initial=start, gravity_law="layout")
    for name, value in truth.items():
        low, high = fit.interval[name]
        assert low <= value <= high, (name, value, low, high)
        assert fit.values[name] == pytest.approx(value, rel=0.01)
    assert fit.residual_rms == pytest.approx(1e-3, rel=0.05)
    # the paper's well takes every mass at R: fitted with it, theta_g comes out scaled by
    # about <|M|> / (m_s R), the stiffness it misses (measured 0.7724 against 0.7718)
    paper = fit_trajectory(numeric, exact, initial=start, gravity_law="small_angle")
    shapes = np.atleast_2d(gait(np.linspace(0.0, gait.period, 2001))[0])
    mean_moment = np.mean(np.hypot(*np.asarray(numeric.mass_moment(shapes))))
    scale = mean_moment / (numeric.total_mass * numeric.radius)
    assert scale < 0.9
    ratio = paper.values["theta_g"] / truth["theta_g"]
    assert ratio == pytest.approx(scale, rel=0.02)
    assert paper.residual_rms > 1e-4  # rad, on exact data (measured 3.1e-4): the wrong well


ETA_S = Parameter(
    "eta_s", "kg m^2/s", 0.0, "viscous part of the sharp test law", r"$\eta_s$",
    non_negative=True,
)


@dataclass(frozen=True)
class SharpViscous(FrictionLaw):
    """Sharp Coulomb friction with a viscous part, a new sharp law: -tau_c sgn - eta_s phi_dot."""

    tau_c: float
    eta_s: float

    name = "sharp_viscous"
    parameters = (TAU_C, ETA_S)
    formula_text = "-tau_C sgn(phi_dot) - eta_s phi_dot, sharp, with stick-slip events"
    words = "sharp Coulomb friction {tau_c} with viscous {eta_s}"
    sharp = True

    def formula(self, phi_dot, ops):
        return -self.tau_c * ops.sign(phi_dot) - self.eta_s * phi_dot

    def split(self):
        return self.tau_c, Viscous(self.eta_s)


@pytest.fixture
def sharp_viscous():
    register_friction_law(SharpViscous)
    yield SharpViscous
    FRICTION_LAWS.unregister("sharp_viscous")


ETA = 2e-3  # kg m^2/s
VALUES = [2.0e-3, 3.4e-3]  # tau_c, kg m^2/s^2


def _reference_orbits(paper):
    """The orbits of the same torque as the built-in coulomb law plus eta (sharp Coulomb and
    a viscous part), each solved alone."""
    scenario = Scenario(friction="coulomb", eta=ETA)
    gait = scenario.build_gait(paper.layout)
    return [paper.steady(gait, scenario.replace(tau_c=value)) for value in VALUES]


def test_a_new_sharp_law_goes_through_continuation_as_sharp(sharp_viscous):
    paper = Swimmer.from_layout("paper2022")
    scenario = Scenario(friction="sharp_viscous", eta_s=ETA)
    assert scenario.sharp_friction and "eta_s" in continuable()
    curve = steady_curve(paper, scenario, "tau_c", VALUES, compile=False)
    assert all(orbit is not None for orbit in curve.orbits), curve.notes
    for orbit, reference in zip(curve.orbits, _reference_orbits(paper)):
        assert "event-located stick-slip" in orbit.how
        assert orbit.phi_ss == pytest.approx(reference.phi_ss, rel=1e-7)
        assert orbit.L_ss == pytest.approx(reference.L_ss, rel=1e-7)


def test_a_new_sharp_law_goes_through_a_steady_sweep_as_sharp(sharp_viscous, tmp_path):
    paper = Swimmer.from_layout("paper2022")
    scenario = Scenario(friction="sharp_viscous", eta_s=ETA)
    result = run_sweep(
        paper.numeric, scenario, "tau_c", VALUES, steady=True, progress=False, compile=False
    )
    for row, reference in zip(result.rows, _reference_orbits(paper)):
        assert row["steady_converged"] == "True"
        assert float(row["phi_ss"]) == pytest.approx(reference.phi_ss, rel=1e-7)
        assert float(row["L_ss"]) == pytest.approx(reference.L_ss, rel=1e-7)
    with pytest.raises(curvedswim.CurvedswimError, match="sharp_viscous is sharp"):
        run_sweep(paper.numeric, scenario, "tau_c", VALUES, progress=False, compile=False)
