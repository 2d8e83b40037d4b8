"""Optimal gaits against the Stokes bound (an independent area integral), the default
paper gait, re-simulation and each other; infeasible and failed solves are refused."""

import math
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import dblquad

from conftest import generated_module
from curvedswim import ShapeDynamics, load_layout
from curvedswim.model import geometry
from curvedswim.dynamics.environment import Environment, GravityWell, SmoothCoulomb
from curvedswim.gaits import load_gait, paper_gait
from curvedswim.model.numeric import NumericModel
from curvedswim.optimal import GaitProblem, OptimalGait, OptimizationError, loops, optimize, stokes_bound
from curvedswim.paper import PAPER_TAU_C, PAPER_THETA_G, PAPER_V_S
from curvedswim.dynamics.simulate import simulate
from curvedswim.orbits.steady import periodic_orbit

PERIOD = 10.73
PAPER_MOTORS = {"v_max": 0.3, "a_max": 0.3}


@pytest.fixture(scope="module")
def paper_numeric():
    return NumericModel(ShapeDynamics(load_layout("paper2022")))


@pytest.fixture(scope="module")
def bound():
    """The area integral of the paper robot's height function over the box, by dblquad
    on the generated NumPy module (F > 0 in the whole box, so no clipping is needed)."""
    module = generated_module("paper2022")
    return dblquad(lambda theta_v, theta_h: module.height_function(theta_h, theta_v), -0.35, 0.35, 0.0, 0.7,
                   epsabs=1e-13)[0]


def test_stokes_bound_is_the_area_integral(paper_numeric, bound):
    positive, negative = stokes_bound(paper_numeric)
    assert negative == 0.0
    assert positive == pytest.approx(bound, rel=1e-5)


def test_loose_motor_limits_reach_the_stokes_bound(paper_numeric, bound):
    result = optimize(paper_numeric, GaitProblem(v_max=1.0, a_max=2.0))
    assert result.ipopt_status == "Solve_Succeeded"
    assert abs(result.displacement) == pytest.approx(bound, rel=0.005)
    assert abs(result.displacement) <= bound * (1 + 1e-6)
    # the simulation engine, given the saved gait, moves by the same amount per cycle
    assert result.resimulated["displacement_per_cycle"] == pytest.approx(result.displacement, rel=1e-6)


def test_a_shorter_period_gives_less(paper_numeric):
    values = [optimize(paper_numeric, GaitProblem(period=T, **PAPER_MOTORS), resimulate=False).value
              for T in (3.0, 5.0, 8.0, PERIOD)]
    assert all(later > earlier for earlier, later in zip(values, values[1:])), values


def test_the_optimum_beats_the_paper_gait_under_its_own_limits(paper_numeric):
    gait = paper_gait(paper_numeric.layout)
    t = np.linspace(0, PERIOD, 4001)
    _, s_dot, s_ddot = gait(t)
    limits = {"v_max": float(np.abs(s_dot).max()), "a_max": float(np.abs(s_ddot).max())}
    paper = simulate(paper_numeric, gait, Environment(), PERIOD, PERIOD / 2000, "rk4", output_dt=PERIOD).phi[-1]
    result = optimize(paper_numeric, GaitProblem(**limits))
    assert np.sign(result.displacement) == np.sign(paper)  # the same direction by default
    assert abs(result.displacement) > 1.1 * abs(paper)
    assert np.abs(result.s_dot).max() <= limits["v_max"] * (1 + 1e-7)
    assert np.abs(result.s_ddot).max() <= limits["a_max"] * (1 + 1e-7)


def test_shooting_and_collocation_agree(paper_numeric, bound):
    # Measured: the discrete problem (N = 100) has two local optima 2.4e-5 of the value apart
    # (0.0242386 and 0.0242380 rad), and either method lands on either, depending on its iterates
    # and on the winding constraint; both transcriptions of the same path agree to that.
    for winding in (True, False):
        shooting = optimize(paper_numeric, GaitProblem(winding=winding, **PAPER_MOTORS), resimulate=False)
        collocation = optimize(paper_numeric, GaitProblem(method="collocation", winding=winding, **PAPER_MOTORS),
                               resimulate=False)
        assert collocation.value == pytest.approx(shooting.value, rel=5e-5)
        assert bound * 0.995 < collocation.value <= bound


def test_speed_frees_the_period(paper_numeric):
    fixed = optimize(paper_numeric, GaitProblem(**PAPER_MOTORS), resimulate=False)
    speed = optimize(paper_numeric, GaitProblem(objective="speed", period_bounds=(2.0, 30.0), **PAPER_MOTORS),
                     resimulate=False)
    assert 2.0 <= speed.period <= 30.0 and speed.period != pytest.approx(PERIOD, rel=1e-3)
    assert speed.value == pytest.approx(abs(speed.displacement) / speed.period, rel=1e-9)
    assert speed.value > fixed.value / PERIOD


def test_the_saved_gait_loads_and_simulates_the_same(paper_numeric, tmp_path):
    result = optimize(paper_numeric, GaitProblem(**PAPER_MOTORS), resimulate=False)
    path = tmp_path / "optimum.csv"
    result.to_csv(path)
    gait = load_gait(f"file:{path}", paper_numeric.layout)
    run = simulate(paper_numeric, gait, Environment(), 2 * gait.period, gait.period / 2000, "rk4",
                   output_dt=gait.period)
    assert gait.period == pytest.approx(PERIOD, rel=1e-12)
    np.testing.assert_allclose(np.diff(run.phi), result.displacement, rtol=1e-6)


def test_the_winding_constraint_keeps_one_turn(paper_numeric, bound):
    # started from a loop that goes round twice, the optimum without the constraint exceeds the
    # one-loop bound (it still goes round twice); the constraint holds the turns of the start
    loose = {"v_max": 1.0, "a_max": 2.0, "period": 15.0}
    twice = optimize(paper_numeric, GaitProblem(initial_turns=2, winding=False, **loose), resimulate=False)
    once = optimize(paper_numeric, GaitProblem(**loose), resimulate=False)
    assert abs(twice.displacement) > 1.5 * bound
    assert abs(once.displacement) <= bound * (1 + 1e-6)


@pytest.mark.parametrize("allow_ratchet", [True, False])
def test_the_plateau_gait_plateaus_higher_than_the_paper_gait(paper_numeric, allow_ratchet):
    result = optimize(paper_numeric, GaitProblem(objective="plateau", allow_ratchet=allow_ratchet, **PAPER_MOTORS))
    environment = Environment(SmoothCoulomb(3.4e-3, 0.01),
                              GravityWell(1.2e-4, paper_numeric.total_mass, paper_numeric.radius))
    default = simulate(paper_numeric, paper_gait(paper_numeric.layout), environment, 1500.0, 0.01, "rk4")
    assert result.resimulated["steady_converged"]
    assert abs(result.resimulated["phi_ss"]) > abs(default.steady_state().phi_ss)
    # the plateau is exact now: the NLP's phi_bar and periodic_orbit's on the saved gait agree
    assert result.resimulated["claimed"] == result.parts["plateau"]
    assert result.resimulated["relative_gap"] <= 0.01 and result.resimulated["floquet_max"] < 1
    # and the long simulation from rest reaches it too
    run = simulate(paper_numeric, result.gait(), environment, 1500.0, 0.01, "rk4")
    assert run.steady_state().phi_ss == pytest.approx(result.parts["plateau"], rel=0.01)
    if not allow_ratchet:
        assert abs(result.parts["ratchet"]) < 1e-9
    else:  # measured: the averaged theory's ratchet is -1.09 of its -1.16 rad; the exact plateau -2.22 rad
        assert abs(result.parts["ratchet"]) > abs(result.parts["geometric"])


def test_infeasible_and_failed_requests_are_refused(paper_numeric):
    with pytest.raises(OptimizationError, match="allow only loops of radius"):
        optimize(paper_numeric, GaitProblem(v_max=1e-6, a_max=1e-6))
    with pytest.raises(OptimizationError, match="objective must be one of"):
        optimize(paper_numeric, GaitProblem(objective="fastest"))
    with pytest.raises(OptimizationError, match="v_max must be positive"):
        optimize(paper_numeric, GaitProblem(v_max=-1.0))
    with pytest.raises(OptimizationError, match="Maximum_Iterations_Exceeded"):
        optimize(paper_numeric, GaitProblem(max_iterations=2, **PAPER_MOTORS))
    with pytest.raises(OptimizationError, match="free period needs"):
        optimize(paper_numeric, GaitProblem(objective="speed", period=100.0, period_bounds=(1.0, 60.0)))
    assert math.isinf(GaitProblem().v_max)


@pytest.mark.parametrize("allow_ratchet", [False, True])
def test_dynamic_optimum_with_friction(paper_numeric, bound, allow_ratchet):
    result = optimize(paper_numeric, GaitProblem(objective="dynamic", allow_ratchet=allow_ratchet, **PAPER_MOTORS))
    parts = result.parts
    assert parts["displacement_per_cycle"] == pytest.approx(parts["geometric"] + parts["friction_driven"], rel=1e-9)
    # the simulation engine, run with the friction until the orbit is periodic, moves as the NLP says
    assert result.resimulated["friction_displacement_per_cycle"] == pytest.approx(parts["displacement_per_cycle"],
                                                                                 rel=1e-4)
    if not allow_ratchet:
        assert abs(parts["displacement_per_cycle"]) <= bound * (1 + 1e-6)
    else:  # measured: a ratchet, 0.216 rad per cycle, of which 0.0075 geometric (see the issue note)
        assert abs(parts["displacement_per_cycle"]) > 2 * bound
        assert abs(parts["friction_driven"]) > abs(parts["geometric"])


def test_reach_gets_there_and_stops(paper_numeric, bound):
    result = optimize(paper_numeric, GaitProblem(objective="reach", target=-0.05, intervals=200, **PAPER_MOTORS))
    assert result.displacement == pytest.approx(-0.05, rel=1e-9)
    np.testing.assert_allclose(result.s[:, -1], result.s[:, 0], atol=1e-9)  # back in its starting shape
    assert np.abs(result.s_dot[:, [0, -1]]).max() < 1e-9  # from rest, to rest
    assert result.resimulated["phi_end"] == pytest.approx(-0.05, rel=1e-6)
    # faster than repeating the best loop of the paper's period (at most one Stokes bound per 10.73 s)
    assert result.value < 0.05 / bound * PERIOD


def test_few_intervals_cannot_whirl_past_the_bound(paper_numeric, bound):
    # with 40 intervals and no motor limits the path between the nodes had curled round sub-regions
    # (124 % of the bound) while the nodes alone turned once; the turning rate is now held at the Gauss points
    result = optimize(paper_numeric, GaitProblem(intervals=40))
    assert abs(result.displacement) <= bound * (1 + 1e-3)
    assert abs(result.resimulated["displacement_per_cycle"]) <= bound * (1 + 1e-3)


ONE_VARIABLE = """name = "one_track"
motion = "rotation_z"
[surface]
kind = "sphere"
radius = 0.46
[shape.theta_h]
min = -0.35
max = 0.35
[[mass]]
name = "east"
mass = 0.116
longitude = "theta_h"
latitude = "0"
[[body]]
name = "track"
inertia_zz = 0.1
"""


def test_layouts_optimize_cannot_take_are_refused(tmp_path):
    # three_arms (four shape variables) is optimised now (tests/test_optimal_nd.py); one variable
    # encloses nothing
    (tmp_path / "one.toml").write_text(ONE_VARIABLE)
    for name, words in ((tmp_path / "one.toml", "at least two shape variables"),
                        ("cylinder2022", "zero curvature")):
        numeric = NumericModel(ShapeDynamics(load_layout(name)))
        with pytest.raises(OptimizationError, match=words):
            optimize(numeric, GaitProblem(**PAPER_MOTORS))
    with pytest.raises(OptimizationError, match="needs a gravity well"):
        optimize(NumericModel(ShapeDynamics(load_layout("paper2022"))),
                 GaitProblem(objective="plateau", theta_g=0.0, **PAPER_MOTORS))


# -- the plateau objective is exact: the periodic orbit in the well, not the averaged proxy ----------


@pytest.fixture(scope="module")
def paper_limits(paper_numeric):
    """The paper gait's own motor limits: its largest |s_dot| (rad/s) and |s_ddot| (rad/s^2)."""
    gait = paper_gait(paper_numeric.layout)
    _, s_dot, s_ddot = gait(np.linspace(0, gait.period, 4001))
    return {"v_max": float(np.abs(s_dot).max()), "a_max": float(np.abs(s_ddot).max())}


@pytest.fixture(scope="module")
def well_environment(paper_numeric):
    """The Scenario's environment: smoothed Coulomb friction and the small-angle well."""
    return Environment(SmoothCoulomb(PAPER_TAU_C, PAPER_V_S),
                       GravityWell(PAPER_THETA_G, paper_numeric.total_mass, paper_numeric.radius))


@pytest.fixture(scope="module")
def paper_orbit(paper_numeric, well_environment):
    return periodic_orbit(paper_numeric, paper_gait(paper_numeric.layout), well_environment)


@pytest.fixture(scope="module")
def exact_plateaus(paper_numeric, paper_limits):
    """allow_ratchet -> the plateau optimum at N = 100 under the paper gait's limits, solved when
    first asked for (re-simulated by the tests themselves)."""
    solved = {}

    def solve(allow_ratchet):
        if allow_ratchet not in solved:
            problem = GaitProblem(objective="plateau", allow_ratchet=allow_ratchet, **paper_limits)
            solved[allow_ratchet] = optimize(paper_numeric, problem, resimulate=False)
        return solved[allow_ratchet]

    return solve


@pytest.fixture(params=[True, False], ids=["ratchet", "no_ratchet"])
def exact_plateau(request, exact_plateaus):
    return exact_plateaus(request.param)


def test_the_exact_plateau_is_that_of_the_periodic_orbit(paper_numeric, well_environment, exact_plateau):
    orbit = periodic_orbit(paper_numeric, exact_plateau.gait(), well_environment)
    assert exact_plateau.ipopt_status == "Solve_Succeeded"
    assert exact_plateau.parts["plateau"] == pytest.approx(orbit.phi_ss, rel=0.01)
    assert exact_plateau.value == pytest.approx(-exact_plateau.parts["plateau"], rel=1e-12)  # the paper's sign
    # the NLP's orbit starts where periodic_orbit's does (measured: 1e-6 rad, 1e-9 kg m^2/s apart)
    assert exact_plateau.parts["phi0"] == pytest.approx(orbit.phi0, abs=1e-4)
    assert exact_plateau.parts["L0"] == pytest.approx(orbit.L0, rel=1e-3)
    assert orbit.floquet_max < 1
    # the averaged theory's proxy, reported beside it, is far off (measured -0.458 and -0.135 rad)
    assert abs(exact_plateau.parts["plateau_averaged"] - orbit.phi_ss) > 0.1 * abs(orbit.phi_ss)


def test_the_exact_plateau_orbit_is_periodic(paper_numeric, well_environment, exact_plateau):
    states, T = exact_plateau.states, exact_plateau.period
    assert len(states["phi"]) == exact_plateau.problem.intervals + 1
    assert abs(states["phi"][-1] - states["phi"][0]) < 1e-9
    assert abs(states["L"][-1] - states["L"][0]) < 1e-11
    assert states["Phi"][0] == pytest.approx(0.0, abs=1e-12)
    assert states["Phi"][-1] / T == pytest.approx(exact_plateau.parts["plateau"], rel=1e-12)
    # an independent integrator, from the NLP's state at t = 0, comes back to it after one period
    run = simulate(paper_numeric, exact_plateau.gait(), well_environment, T, 0.01, "rk4",
                   phi0=states["phi"][0], L0=states["L"][0], output_dt=T)
    assert run.phi[-1] == pytest.approx(states["phi"][0], abs=1e-5)
    assert run.L[-1] == pytest.approx(states["L"][0], abs=1e-8)


def test_the_exact_plateau_beats_the_paper_gait_under_its_limits(paper_numeric, well_environment, paper_orbit,
                                                                paper_limits, exact_plateau):
    orbit = periodic_orbit(paper_numeric, exact_plateau.gait(), well_environment)
    assert paper_orbit.phi_ss == pytest.approx(-0.0829, abs=5e-4)
    assert np.sign(orbit.phi_ss) == np.sign(paper_orbit.phi_ss)
    # measured: -1.145 rad with the ratchet (13.8 times), -0.290 rad without (3.5 times)
    assert abs(orbit.phi_ss) > 3 * abs(paper_orbit.phi_ss)
    assert np.abs(exact_plateau.s_dot).max() <= paper_limits["v_max"] * (1 + 1e-7)
    assert np.abs(exact_plateau.s_ddot).max() <= paper_limits["a_max"] * (1 + 1e-7)


def test_without_the_ratchet_friction_does_not_help(paper_numeric, exact_plateaus):
    result = exact_plateaus(False)
    parts = result.parts
    assert abs(parts["ratchet"]) < 1e-9  # the averaged theory's F(0), held at 0
    # the exact criterion, checked by periodic_orbit on the gait with the friction alone (no well):
    # phi's drift per cycle is not helped beyond the force-free displacement
    orbit = periodic_orbit(paper_numeric, result.gait(), Environment(SmoothCoulomb(PAPER_TAU_C, PAPER_V_S)))
    friction_part = orbit.drift_per_cycle - result.displacement
    assert friction_part == pytest.approx(parts["friction_driven_per_cycle"], abs=1e-6)
    assert -friction_part <= 1e-6  # direction -1: friction must not push phi further down
    # with the ratchet allowed, friction does push it (measured -0.066 rad per cycle against the
    # force-free -0.0058)
    free = exact_plateaus(True)
    drift = periodic_orbit(paper_numeric, free.gait(), Environment(SmoothCoulomb(PAPER_TAU_C, PAPER_V_S)))
    assert drift.drift_per_cycle - free.displacement < -10 * abs(free.displacement)


def _claimed_plateau(plateau, phi_ss):
    """A plateau result that claims ``plateau`` where its re-simulation gives ``phi_ss`` (rad)."""
    return OptimalGait(problem=GaitProblem(objective="plateau"), names=("theta_h", "theta_v"), period=PERIOD,
                       s=np.zeros((2, 9)), s_dot=np.zeros((2, 9)), s_ddot=np.zeros((2, 8)), value=-plateau,
                       displacement=0.0, ipopt_status="Solve_Succeeded", iterations=1, solve_s=0.0,
                       parts={"plateau": plateau}, resimulated={"phi_ss": phi_ss})


def test_a_plateau_its_orbit_contradicts_is_refused():
    from curvedswim.optimal import _check_agreement
    from curvedswim.optimal.solve import PLATEAU_AGREEMENT

    assert PLATEAU_AGREEMENT <= 0.01
    with pytest.raises(OptimizationError, match=r"the plateau = -0\.13 rad but its re-simulation -0\.1 rad"):
        _check_agreement(_claimed_plateau(-0.13, -0.10))
    with pytest.raises(OptimizationError, match=r"relative gap of 0\.0196"):  # within 2 %, not 1 %
        _check_agreement(_claimed_plateau(-0.102, -0.10))
    close = _claimed_plateau(-0.1005, -0.10)
    _check_agreement(close)
    assert close.resimulated["relative_gap"] == pytest.approx(0.0005 / 0.1005)


# -- timings and the caches kept per layout content ---------------------------------------------


def test_the_split_of_the_time_is_reported(paper_numeric):
    began = time.perf_counter()
    result = optimize(paper_numeric, GaitProblem(**PAPER_MOTORS))
    wall = time.perf_counter() - began
    summary = result.summary()
    for key in ("setup_s", "solve_s", "resimulate_s"):
        assert isinstance(summary[key], float) and summary[key] > 0, key
    assert summary["setup_s"] + summary["solve_s"] + summary["resimulate_s"] <= wall
    assert optimize(paper_numeric, GaitProblem(**PAPER_MOTORS), resimulate=False).resimulate_s is None


def test_two_layouts_of_one_structure_keep_their_own_bounds(tmp_path):
    """The Stokes bound and the region's centre come from the CasADi model (no SymPy), kept per
    layout content: two files both named paper2022, with different motor masses, each get
    SymPy's numbers (geometry's), in either order, and their own optimum."""
    text = (Path(geometry.__file__).parent.parent / "layouts" / "paper2022.toml").read_text()
    heavier = tmp_path / "heavier.toml"
    heavier.write_text(text.replace("m_v = 0.116", "m_v = 0.2"))
    numerics = [NumericModel(ShapeDynamics(load_layout(name))) for name in ("paper2022", heavier)]
    assert numerics[0].layout.name == numerics[1].layout.name
    results = {}
    for index in (0, 1, 0):
        numeric = numerics[index]
        result = optimize(numeric, GaitProblem(**PAPER_MOTORS), resimulate=False)
        positive, negative = geometry.stokes_bound(numeric)
        assert result.stokes_bound == pytest.approx(positive, rel=1e-12)
        plane = result.projection_bounds["planes"]["theta_h,theta_v"]
        assert (plane["positive"], plane["negative"]) == (pytest.approx(positive, rel=1e-12), negative)
        functions = loops.height_functions(numeric)
        assert functions is not None  # the CasADi path, not the fallback
        np.testing.assert_allclose(loops.region_centre(numeric, functions, 1),
                                   geometry.region_centre(numeric, 1), rtol=1e-12, atol=1e-15)
        if index in results:  # the same problem again: the same optimum
            assert result.displacement == pytest.approx(results[index].displacement, rel=1e-9)
        results[index] = result
    assert results[1].stokes_bound != pytest.approx(results[0].stokes_bound, rel=1e-3)
