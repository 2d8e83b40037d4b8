"""The averaged theory: its numbers against independent quadratures and closed forms,
then against converged simulations (sharp Coulomb unless stated)."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from conftest import generated_module
from curvedswim import ShapeDynamics, load_layout
from curvedswim.dynamics.environment import Coulomb, Environment, GravityWell, SmoothCoulomb, Viscous
from curvedswim.gaits import Fourier, paper_gait
from curvedswim.model.numeric import NumericModel
from curvedswim.dynamics.simulate import simulate
from curvedswim.theory.averaged import Theory

PERIOD = 10.73
AMPLITUDE = 0.35


@pytest.fixture(scope="module")
def paper_numeric():
    return NumericModel(ShapeDynamics(load_layout("paper2022")))


@pytest.fixture(scope="module")
def well(paper_numeric):
    return GravityWell(1.2e-4, paper_numeric.total_mass, paper_numeric.radius)


@pytest.fixture(scope="module")
def alpha_ddot(paper_numeric):
    """2 m_h R^2 |theta_h_ddot| at theta_h_dot = 0, by hand from the layout's parameters."""
    values = {symbol.name: value for symbol, value in paper_numeric.model.parameters.items()}
    return 2 * values["m_h"] * values["R"] ** 2 * AMPLITUDE * (2 * math.pi / PERIOD) ** 2


def _theory(numeric, environment, phase_offset=math.pi / 2):
    return Theory(numeric, paper_gait(numeric.layout, phase_offset=phase_offset), environment)


# -- the theory's numbers against independent computations ----------------------------------


def test_gait_averages_match_quadrature_of_the_generated_model(paper_numeric, alpha_ddot):
    module = generated_module("paper2022")
    gait = paper_gait(paper_numeric.layout)
    theory = Theory(paper_numeric, gait, Environment())

    def inverse_inertia(t):
        return 1.0 / float(module.inertia_zz(*gait(t)[0]))

    def local_connection(t):
        s, s_dot, _ = gait(t)
        return float(module.local_connection(*s) @ s_dot)

    omega_g = quad(local_connection, 0, PERIOD, epsabs=1e-15, limit=200)[0] / PERIOD
    I0 = PERIOD / quad(inverse_inertia, 0, PERIOD, epsabs=1e-15, limit=200)[0]
    I2 = (
        PERIOD**3
        / quad(lambda t: t * t * inverse_inertia(t), -PERIOD / 2, PERIOD / 2, limit=200)[0]
    )
    assert theory.omega_g == pytest.approx(omega_g, rel=1e-12)
    assert theory.I0 == pytest.approx(I0, rel=1e-12)
    assert theory.I2 == pytest.approx(I2, rel=1e-9)
    assert theory.alpha_ddot == pytest.approx(alpha_ddot, rel=1e-12)
    assert [time for time, _ in theory.zeros] == pytest.approx(
        [PERIOD / 4, 3 * PERIOD / 4], abs=1e-12
    )


def test_averaged_sharp_law_is_the_arcsine_of_a_sinusoidal_alpha_dot(paper_numeric, alpha_ddot):
    # a = A cos(w t) with A = |alpha_ddot| T / (2 pi): (1/T) int sgn(L - a) dt = (2/pi) asin(L/A)
    tau_c = 2e-3
    theory = _theory(paper_numeric, Environment(Coulomb(tau_c)))
    amplitude = alpha_ddot * PERIOD / (2 * math.pi)
    levels = np.array([-0.9, -0.3, 0.0, 1e-3, 0.5, 0.99]) * amplitude
    expected = -tau_c * 2 / math.pi * np.arcsin(levels / amplitude)
    np.testing.assert_allclose(theory.averaged_friction(levels), expected, rtol=1e-10, atol=1e-16)
    assert theory.averaged_friction(1.5 * amplitude)[0] == -tau_c  # always slipping forwards
    assert theory.friction_slope == pytest.approx(-4 * tau_c / (PERIOD * alpha_ddot), rel=1e-12)


def test_averaged_smooth_law_matches_quadrature(paper_numeric):
    law = SmoothCoulomb(3.4e-3, 0.01) + Viscous(2e-3)
    theory = _theory(paper_numeric, Environment(law))
    gait = paper_gait(paper_numeric.layout)
    module = generated_module("paper2022")

    def torque(t, L):
        s, s_dot, _ = gait(t)
        phi_dot = (L - float(module.connection(*s) @ s_dot)) / float(module.inertia_zz(*s))
        return float(law.numpy(phi_dot))

    for L in (-2e-3, 3e-4, 5e-3):
        expected = quad(torque, 0, PERIOD, args=(L,), limit=400, epsabs=1e-14)[0] / PERIOD
        assert theory.averaged_friction(L)[0] == pytest.approx(expected, rel=1e-8)
    step = 1e-6
    finite_difference = (theory.averaged_friction(step)[0] - theory.averaged_friction(-step)[0]) / (
        2 * step
    )
    assert theory.friction_slope == pytest.approx(finite_difference, rel=1e-5)


# -- against simulations ----------------------------------------------------------------------


@pytest.mark.parametrize("degrees", [-120, -90, -60, -30, 30, 60, 90, 120])
def test_force_free_cycles_advance_by_omega_g_T(paper_numeric, degrees):
    phase = math.radians(degrees)
    theory = _theory(paper_numeric, Environment(), phase)
    run = simulate(
        paper_numeric,
        paper_gait(paper_numeric.layout, phase_offset=phase),
        Environment(),
        4 * PERIOD,
        PERIOD / 1000,
        "rk4",
        output_dt=PERIOD,
    )
    assert abs(theory.omega_g * PERIOD) > 1e-3
    np.testing.assert_allclose(np.diff(run.phi), theory.omega_g * PERIOD, rtol=0, atol=1e-9)


def test_the_cylinder_has_no_geometric_phase():
    numeric = NumericModel(ShapeDynamics(load_layout("cylinder2022")))
    assert abs(Theory(numeric, paper_gait(numeric.layout), Environment()).omega_g) < 1e-15


def _steady(numeric, environment, t_end, dt=0.02):
    run = simulate(numeric, paper_gait(numeric.layout), environment, t_end, dt, "rk4")
    steady = run.steady_state()
    assert steady.converged, steady.how
    return steady


# tau_C / |alpha_ddot|, how long to run (the averaged relaxation time is ~T |alpha_ddot| / (2 tau_C))
LINEAR = [(0.01, 6000.0), (0.05, 2000.0)]
MODERATE = [(0.1, 1500.0), (0.2, 1500.0)]


@pytest.mark.parametrize("ratio,t_end", LINEAR + MODERATE)
def test_sharp_coulomb_plateau_L_ss_and_ratio(paper_numeric, well, alpha_ddot, ratio, t_end):
    environment = Environment(Coulomb(ratio * alpha_ddot), well)
    theory = _theory(paper_numeric, environment)
    steady = _steady(paper_numeric, environment, t_end)
    tolerance = 0.02 if ratio <= 0.05 else 0.05
    assert theory.phi_ss == pytest.approx(steady.phi_ss, rel=tolerance)
    assert -steady.phi_ss / steady.L_ss == pytest.approx(theory.ratio, rel=0.05)
    if ratio <= 0.05:  # measured: 0.8 % at 0.01, 1.3 % at 0.1, 7.9 % at 0.2 (see the issue note)
        assert theory.L_ss == pytest.approx(steady.L_ss, rel=0.02)


@pytest.mark.parametrize("ratio", [0.05, 0.2])
def test_smoothed_law_general_prediction_where_the_paper_formula_fails(
    paper_numeric, well, alpha_ddot, ratio
):
    environment = Environment(SmoothCoulomb(ratio * alpha_ddot, 0.01), well)
    theory = _theory(paper_numeric, environment)
    steady = _steady(paper_numeric, environment, 2000.0)
    assert abs(theory.phi_ss / steady.phi_ss - 1) > 0.10  # the paper's sgn formula misses the atan
    assert theory.phi_ss_general == pytest.approx(steady.phi_ss, rel=0.02)


def test_viscous_friction_steady_displacement_and_return(paper_numeric, well):
    # <I0>/eta = 57 s, several periods: the averaging holds (measured 0.09 %; 1 % at eta = 0.01,
    # where <I0>/eta is 1.6 periods)
    eta = 3e-3
    free = Environment(Viscous(eta))
    theory = _theory(paper_numeric, free)
    steady = _steady(paper_numeric, free, 40 * theory.I0 / eta + 20 * PERIOD)
    assert steady.phi_ss == pytest.approx(theory.I0 * theory.omega_g / eta, rel=0.02)
    assert steady.L_ss == pytest.approx(theory.L_ss, rel=0.02)
    in_a_well = _steady(paper_numeric, Environment(Viscous(eta), well), 6000.0)
    assert abs(in_a_well.phi_ss) < 1e-3 * abs(steady.phi_ss)


def test_plateau_is_largest_between_0_4_and_1_5_alpha_ddot(paper_numeric, well, alpha_ddot):
    ratios = [0.2, 0.4, 0.6, 0.8, 1.0, 1.5, 2.0]
    plateaus = [
        abs(_steady(paper_numeric, Environment(Coulomb(r * alpha_ddot), well), 1500.0).phi_ss)
        for r in ratios
    ]
    best = ratios[int(np.argmax(plateaus))]
    assert 0.4 <= best <= 1.5, dict(zip(ratios, plateaus))
    assert plateaus[0] < max(plateaus) and plateaus[-1] < max(plateaus)  # it rises, then falls


@pytest.mark.parametrize("ratio,tolerance", [(0.05, 0.02), (0.2, 0.05)])
def test_averaged_ode_reaches_the_full_models_plateau(
    paper_numeric, well, alpha_ddot, ratio, tolerance
):
    environment = Environment(Coulomb(ratio * alpha_ddot), well)
    theory = _theory(paper_numeric, environment)
    averaged = theory.averaged_trajectory(2000.0)
    assert averaged.steps < 3 * 2000.0 / PERIOD  # the gait's period does not limit its steps
    steady = _steady(paper_numeric, environment, 2000.0)
    assert averaged.phi_bar[-1] == pytest.approx(steady.phi_ss, rel=tolerance)
    assert averaged.L[-1] == pytest.approx(steady.L_ss, rel=0.1 if ratio > 0.05 else 0.02)


def test_a_gait_with_six_zeros_of_alpha_dot(paper_numeric, well):
    # theta_h = 0.25 sin(w t) + 0.08 sin(3 w t): theta_h_dot has six simple zeros, unalike;
    # the linearised law sums 1/|alpha_ddot_i| over them (measured 1.1 % from the simulation)
    gait = Fourier(
        paper_numeric.layout,
        PERIOD,
        {"theta_h": {"sin": [0.25, 0.0, 0.08]}, "theta_v": {"mean": 0.35, "cos": [0.3]}},
    )
    alpha_ddot = Theory(paper_numeric, gait, Environment()).alpha_ddot
    environment = Environment(Coulomb(0.05 * alpha_ddot), well)
    theory = Theory(paper_numeric, gait, environment)
    assert len(theory.zeros) == 6
    assert not theory.assumptions()[1].holds
    run = simulate(paper_numeric, gait, environment, 3000.0, 0.01, "rk4")
    steady = run.steady_state()
    assert steady.converged
    assert theory.phi_ss == pytest.approx(steady.phi_ss, rel=0.02)
    assert theory.phi_ss_general == pytest.approx(steady.phi_ss, rel=0.02)
    assert theory.L_ss == pytest.approx(steady.L_ss, rel=0.02)


def test_a_double_zero_of_alpha_dot_has_no_linear_law(paper_numeric, well):
    # theta_h = 0.3 sin^3(w t) = 0.225 sin(w t) - 0.075 sin(3 w t): theta_h_dot = 0.9 w sin^2 cos has double
    # zeros, where the averaged sgn is not linear in L; the paper's formula has no value there
    gait = Fourier(
        paper_numeric.layout,
        PERIOD,
        {"theta_h": {"sin": [0.225, 0.0, -0.075]}, "theta_v": {"mean": 0.35, "cos": [0.3]}},
    )
    theory = Theory(paper_numeric, gait, Environment(Coulomb(1e-3), well))
    assert theory.alpha_ddot == 0.0 and math.isnan(theory.phi_ss)
    assert math.isfinite(theory.phi_ss_general)
    notes = {note.name: note for note in theory.assumptions()}
    assert not notes["two alike simple zeros of alpha_dot"].holds
    assert "not simple" in notes["two alike simple zeros of alpha_dot"].detail


def test_strokes_that_rest_at_a_zero_give_a_slope_not_a_crash():
    """Square strokes hold each corner, so a = A . s_dot and a_dot vanish together: the
    smoothed law's slope is a finite number, the sharp linearisation's is infinite."""
    from curvedswim import Scenario, Swimmer

    swimmer = Swimmer.from_layout("paper2022")
    smooth, sharp = Scenario(gait="strokes"), Scenario(gait="strokes", friction="coulomb")
    gait = smooth.build_gait(swimmer.layout)
    slope = swimmer.theory(gait, smooth).friction_slope
    step = 1e-9  # the averaged law's slope at L = 0 by a central difference
    theory = swimmer.theory(gait, smooth)
    F = theory.averaged_friction(np.array([-step, step]))
    assert math.isfinite(slope) and slope == pytest.approx((F[1] - F[0]) / (2 * step), rel=1e-4)
    assert swimmer.theory(gait, sharp).friction_slope == -math.inf
