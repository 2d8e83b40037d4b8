"""Physics of the simulator against independent computations: the geometric
phase by quadrature, convergence orders, the cylinder control, cycle averages."""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.interpolate import CubicHermiteSpline

from conftest import generated_module
from curvedswim import ShapeDynamics, load_layout
from curvedswim.dynamics.environment import Environment, GravityWell, SmoothCoulomb
from curvedswim.gaits import paper_gait
from curvedswim.model.numeric import NumericModel
from curvedswim.dynamics.simulate import SimulationError, simulate

PERIOD = 10.73


@pytest.fixture(scope="module")
def paper_numeric():
    return NumericModel(ShapeDynamics(load_layout("paper2022")))


@pytest.fixture(scope="module")
def paper_environment(paper_numeric):
    return Environment(SmoothCoulomb(3.4e-3), GravityWell(1.2e-4, paper_numeric.total_mass, paper_numeric.radius))




def test_force_free_swimmer_advances_by_the_geometric_phase_every_cycle(paper_numeric):
    gait = paper_gait(paper_numeric.layout)
    module = generated_module("paper2022")

    def integrand(t):  # -A(s) . s_dot / I(s), from the generated NumPy functions
        s, s_dot, _ = gait(t)
        return float(module.local_connection(*s) @ s_dot)

    phase = quad(integrand, 0, PERIOD, epsabs=1e-14, limit=200)[0]
    assert phase < -1e-3  # phi_d = +pi/2 swims towards negative phi
    cycles = 5
    run = simulate(paper_numeric, gait, Environment(), cycles * PERIOD, PERIOD / 1000, "rk4",
                   output_dt=PERIOD)
    assert np.all(run.L == 0.0)
    np.testing.assert_allclose(np.diff(run.phi), phase, rtol=0, atol=1e-9)


def test_cylinder_makes_no_net_progress():
    numeric = NumericModel(ShapeDynamics(load_layout("cylinder2022")))
    run = simulate(numeric, paper_gait(numeric.layout), Environment(), 4 * PERIOD, PERIOD / 500, "rk4",
                   output_dt=PERIOD / 50)
    whole_cycles = np.isclose(run.t % PERIOD, 0, atol=1e-9) | np.isclose(run.t % PERIOD, PERIOD, atol=1e-9)
    assert np.abs(run.phi[whole_cycles]).max() < 1e-12
    assert np.abs(run.phi).max() > 0.01  # it does move within a cycle
    assert np.nanmax(np.abs(run.phi_bar)) < 1e-9  # and its cycle average is zero


def _final_phi(numeric, environment, dt, method, t_end=3 * PERIOD):
    return simulate(numeric, paper_gait(numeric.layout), environment, t_end, dt, method).phi[-1]


def test_convergence_orders_on_the_smoothed_law(paper_numeric, paper_environment):
    reference = _final_phi(paper_numeric, paper_environment, PERIOD / 16000, "rk4")
    rk4 = [abs(_final_phi(paper_numeric, paper_environment, PERIOD / n, "rk4") - reference) for n in (250, 500)]
    euler = [abs(_final_phi(paper_numeric, paper_environment, PERIOD / n, "euler") - reference)
             for n in (4000, 8000)]
    assert math.log2(rk4[0] / rk4[1]) == pytest.approx(4, abs=0.3)
    assert math.log2(euler[0] / euler[1]) == pytest.approx(1, abs=0.15)


def test_paper_euler_step_is_close_to_converged(paper_numeric, paper_environment):
    t_end = 200.0
    reference = simulate(paper_numeric, paper_gait(paper_numeric.layout), paper_environment, t_end, 0.002, "rk4")
    euler = simulate(paper_numeric, paper_gait(paper_numeric.layout), paper_environment, t_end, 3.1e-4, "euler")
    reference_phi = CubicHermiteSpline(reference.t, reference.phi, reference.phi_dot)(euler.t)
    relative = np.mean(np.abs(euler.phi[1:] - reference_phi[1:])) / np.mean(np.abs(reference_phi[1:]))
    # Measured 8.8e-5 for this sinusoidal gait at tau_C = 3.4e-3 (the paper reports 1.8 % for its
    # square gait at 8.6e-3 with a pointwise relative metric); it must stay below the paper's number
    # and above RK4's round-off, i.e. the Euler error really is there and really is small.
    assert 1e-6 < relative < 0.018


def test_plateau_and_momentum_have_opposite_signs(paper_numeric, paper_environment):
    run = simulate(paper_numeric, paper_gait(paper_numeric.layout), paper_environment, 600.0, 0.01, "rk4")
    steady = run.steady_state()
    assert steady.converged, steady.how
    assert steady.phi_ss < 0 < steady.L_ss


def test_output_is_decimated(paper_numeric):
    run = simulate(paper_numeric, paper_gait(paper_numeric.layout), Environment(), 100 * PERIOD, PERIOD / 4000,
                   "euler", output_dt=PERIOD / 10)
    assert run.steps == 400_000
    assert len(run.t) == 1001
    assert run.t[-1] == pytest.approx(100 * PERIOD, rel=1e-15)


def test_final_time_is_exact_when_dt_does_not_divide_it(paper_numeric):
    run = simulate(paper_numeric, paper_gait(paper_numeric.layout), Environment(), 1.0, 0.3, "rk4")
    assert run.t[-1] == 1.0 and run.steps == 4 and run.dt == 0.25


@pytest.mark.parametrize("settings,words", [
    ({"method": "leapfrog"}, "method must be one of euler, rk4, rk6"),
    ({"samples": "every"}, "samples must be one of all, end"),
    ({"t_end": -1.0}, "must be positive"),
    ({"dt": float("nan")}, "dt must be finite"),
])
def test_bad_settings(paper_numeric, settings, words):
    arguments = {"t_end": 1.0, "dt": 0.01, "method": "rk4", **settings}
    with pytest.raises(SimulationError, match=words):
        simulate(paper_numeric, paper_gait(paper_numeric.layout), Environment(), **arguments)


def test_csv_and_npz_export(paper_numeric, tmp_path):
    run = simulate(paper_numeric, paper_gait(paper_numeric.layout), Environment(), 2 * PERIOD, 0.01, "rk4")
    run.to_csv(tmp_path / "run.csv")
    table = np.genfromtxt(tmp_path / "run.csv", delimiter=",", names=True)
    np.testing.assert_array_equal(table["phi"], run.phi)
    assert set(table.dtype.names) == {"t", "phi", "phi_bar", "L", "phi_dot", "theta_h", "theta_v"}
    run.to_npz(tmp_path / "run.npz")
    np.testing.assert_array_equal(np.load(tmp_path / "run.npz")["L"], run.L)


def test_rk4_and_adaptive_agree_on_the_paper_scenario(paper_numeric, paper_environment):
    gait = paper_gait(paper_numeric.layout)
    every_10_s = {"output_dt": 10.0}  # the same sample times for both
    rk4 = simulate(paper_numeric, gait, paper_environment, 1000.0, 0.005, "rk4", **every_10_s)
    adaptive = simulate(paper_numeric, gait, paper_environment, 1000.0, 0.005, "adaptive", rtol=1e-11,
                        atol=1e-14, **every_10_s)
    np.testing.assert_array_equal(adaptive.t, rk4.t)
    assert rk4.t[-1] == 1000.0 and len(rk4.t) == 101
    assert np.abs(adaptive.phi - rk4.phi).max() < 1e-8
    assert np.abs(adaptive.L - rk4.L).max() < 1e-10


def test_adaptive_refuses_sharp_coulomb(paper_numeric):
    from curvedswim.dynamics.environment import Coulomb

    with pytest.raises(SimulationError, match="smooth friction laws"):
        simulate(paper_numeric, paper_gait(paper_numeric.layout), Environment(Coulomb(3.4e-3)), 10.0, 0.01,
                 "adaptive")


# -- RK6 (Butcher's seven-stage tableau) and end-state-only runs -----------------------------


def _end_phi(numeric, environment, dt, method, t_end=3 * PERIOD):
    gait = paper_gait(numeric.layout)
    return simulate(numeric, gait, environment, t_end, dt, method, samples="end").phi[-1]


def test_rk6_is_sixth_order(paper_numeric, paper_environment):
    reference = _end_phi(paper_numeric, paper_environment, PERIOD / 3200, "rk6")
    errors = [abs(_end_phi(paper_numeric, paper_environment, PERIOD / n, "rk6") - reference)
              for n in (200, 400)]
    assert errors[0] / errors[1] == pytest.approx(2**6, rel=0.1)  # measured 68.3


def test_rk6_agrees_with_rk4_at_a_fine_step(paper_numeric, paper_environment):
    rk4 = _end_phi(paper_numeric, paper_environment, PERIOD / 4000, "rk4")
    rk6 = _end_phi(paper_numeric, paper_environment, PERIOD / 4000, "rk6")
    assert abs(rk6 - rk4) < 1e-10
    assert rk6 != rk4  # a different scheme, not the same one under another name


def test_rk6_stability_limit_is_its_polynomial_s():
    from curvedswim.dynamics.schemes import scheme

    c, a, b = scheme("rk6").tableau
    matrix = np.array([[*row, *[0.0] * (len(c) - len(row))] for row in a])
    # R(z) = 1 + sum_j z^j b . A^(j-1) . 1
    coefficients = [1.0] + [np.array(b) @ np.linalg.matrix_power(matrix, j - 1) @ np.ones(len(c))
                            for j in range(1, len(c) + 1)]
    z = -np.linspace(0.0, 4.0, 400001)
    first_unstable = z[np.argmax(np.abs(np.polyval(coefficients[::-1], z)) > 1 + 1e-12)]
    assert -first_unstable == pytest.approx(scheme("rk6").stability_limit, abs=2e-4)
    assert sum(b) == pytest.approx(1.0, abs=1e-15)
    assert all(sum(row) == pytest.approx(fraction, abs=1e-15) for row, fraction in zip(a, c))


@pytest.mark.parametrize("method,dt", [("rk4", 0.04), ("rk6", 0.125), ("euler", 0.01)])
def test_end_state_only_is_the_full_run_s_end_to_the_bit(paper_numeric, paper_environment, method, dt):
    gait = paper_gait(paper_numeric.layout)
    t_end = 20 * PERIOD + 1.0  # not whole chunks: the compiled rest is used too
    full = simulate(paper_numeric, gait, paper_environment, t_end, dt, method, output_dt=dt)
    end = simulate(paper_numeric, gait, paper_environment, t_end, dt, method, samples="end")
    assert full.output_steps == 1 and len(full.t) == full.steps + 1
    assert len(end.t) == 2 and end.steps == full.steps and end.dt == full.dt
    assert end.t[-1] == full.t[-1] == t_end
    for name in ("phi", "L", "phi_integral", "L_integral", "phi_dot"):
        assert getattr(end, name)[-1] == getattr(full, name)[-1], name
        assert getattr(end, name)[0] == getattr(full, name)[0], name


def test_sharp_coulomb_takes_rk6_and_its_end_state(paper_numeric):
    from curvedswim.dynamics.environment import Coulomb

    gait, environment = paper_gait(paper_numeric.layout), Environment(Coulomb(3.4e-3))
    rk4 = simulate(paper_numeric, gait, environment, 3 * PERIOD, 0.005, "rk4")
    rk6 = simulate(paper_numeric, gait, environment, 3 * PERIOD, 0.01, "rk6")
    end = simulate(paper_numeric, gait, environment, 3 * PERIOD, 0.01, "rk6", samples="end")
    assert len(rk6.events) == len(rk4.events) > 0
    assert abs(rk6.phi[-1] - rk4.phi[-1]) < 1e-10
    assert end.phi[-1] == rk6.phi[-1] and len(end.t) == 2


def test_so3_swimmers_refuse_rk6():
    from curvedswim import Scenario, Swimmer
    from curvedswim.swimmer import SwimmerError

    swimmer, scenario = Swimmer.from_layout("paper2022_free"), Scenario(method="rk6", t_end=20.0)
    with pytest.raises(SwimmerError, match="euler or rk4 .*not rk6"):
        swimmer.simulate(scenario.build_gait(swimmer.layout), scenario)


@pytest.mark.parametrize(
    "t_end, dt, steps",
    [(1.0, 0.3, 4), (3 * 0.1, 0.1, 3), (10.73, 0.02, 537), (0.5, 0.5, 1), (5.0, 1e-3, 5000)],
)
def test_the_one_grid_rule_counts_the_fewest_steps_of_at_most_dt(t_end, dt, steps):
    from curvedswim.dynamics.march import uniform_grid, whole_steps

    # 3 * 0.1 / 0.1 is 3.0000000000000004 in doubles: still 3 steps, not 4
    assert whole_steps(t_end, dt) == steps
    grid = uniform_grid(t_end, dt, output_dt=2 * t_end / steps)
    assert (grid.steps, grid.dt) == (steps, t_end / steps) and grid.dt <= dt * (1 + 1e-9)
    assert grid.output_steps == min(steps, 2)


@pytest.mark.parametrize("environment", ["smooth", "sharp"])
def test_a_run_computes_its_grid_once_and_the_march_uses_it(paper_numeric, monkeypatch, environment):
    from curvedswim.dynamics import simulate as simulate_module
    from curvedswim.dynamics.environment import Coulomb

    made = []

    def counted(*args, **kwargs):
        made.append(simulate_module.TimeGrid.__name__)
        return uniform_grid(*args, **kwargs)

    uniform_grid = simulate_module.uniform_grid
    monkeypatch.setattr(simulate_module, "uniform_grid", counted)
    laws = Environment(SmoothCoulomb(3.4e-3)) if environment == "smooth" else Environment(Coulomb(3.4e-3))
    run = simulate(paper_numeric, paper_gait(paper_numeric.layout), laws, 2.0, 0.03, "rk4", output_dt=0.3,
                   compile=False)
    assert len(made) == 1
    steps = math.ceil(2.0 / 0.03)  # 66.7: 67 steps of 2/67 s, a sample every round(0.3 / h) = 10
    assert (run.steps, run.output_steps, run.dt) == (steps, 10, 2.0 / steps)
    np.testing.assert_array_equal(run.t, np.append(np.arange(0, steps, 10), steps) / steps * 2.0)


def test_the_march_has_one_name():
    from curvedswim.dynamics import simulate as simulate_module

    assert not hasattr(simulate_module, "FixedStepIntegrator")  # no alias of March
    assert not hasattr(simulate_module, "fixed_step_grid")  # the grid rule lives in dynamics.march
