"""Optimal gaits against the Stokes bound (an independent area integral), the default
paper gait, re-simulation and each other; infeasible and failed solves are refused."""

import math

import numpy as np
import pytest
from scipy.integrate import dblquad

from conftest import generated_module
from curvedswim import ShapeDynamics, load_layout
from curvedswim.environment import Environment, GravityWell, SmoothCoulomb
from curvedswim.gaits import load_gait, paper_gait
from curvedswim.numeric import NumericModel
from curvedswim.optimal import GaitProblem, OptimizationError, optimize, stokes_bound
from curvedswim.simulate import simulate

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
    if not allow_ratchet:
        assert abs(result.parts["ratchet"]) < 1e-9
    else:  # measured: friction alone moves the body (-2.26 of the predicted -2.30 rad)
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


def test_layouts_optimize_cannot_take_are_refused():
    for name, words in (("three_arms", "two shape variables"), ("cylinder2022", "zero curvature")):
        numeric = NumericModel(ShapeDynamics(load_layout(name)))
        with pytest.raises(OptimizationError, match=words):
            optimize(numeric, GaitProblem(**PAPER_MOTORS))
    with pytest.raises(OptimizationError, match="needs a gravity well"):
        optimize(NumericModel(ShapeDynamics(load_layout("paper2022"))),
                 GaitProblem(objective="plateau", theta_g=0.0, **PAPER_MOTORS))
