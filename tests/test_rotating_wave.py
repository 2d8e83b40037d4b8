"""Structure: the derived averaged (rotating-wave) theory against the paper's
expressions (typed in here) and against independent numerical averages."""

import math
import runpy
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad
from scipy.optimize import brentq

from curvedswim.model.symbolic import RotatingWave
from curvedswim.model.symbolic.rotating_wave import (
    A, I0, I2, I4, L, L_ddot, L_dot, L_of, R, T, T_env, alpha_ddot, eta, g, m_h, m_s, omega_g, phi_bar,
    phi_bar0, phi_bar_dot, phi_bar_of, t, tau_C, tau_g, theta_g, theta_h_ddot,
)

ROOT = Path(__file__).resolve().parent.parent
oint_dalpha_over_I = -T * omega_g  # the paper writes omega_g = -(1/T) oint d alpha / I


@pytest.fixture(scope="module")
def rw():
    return RotatingWave()


def vanishes(expr) -> bool:
    return sp.simplify(expr) == 0


# -- numerical averages over one period, independent of the symbolic derivation -----------------

def crossings(rate, level, period, samples=2048):
    """Times in [0, period) where rate(t) = level, bracketed on a grid and refined by brentq."""
    grid = np.linspace(0.0, period, samples + 1)
    values = rate(grid) - level
    found = []
    for j in np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:])):
        found.append(brentq(lambda time: rate(time) - level, grid[j], grid[j + 1], xtol=1e-15, rtol=1e-15))
    return found


def mean_sign(rate, level, period):
    """(1/T) int_0^T sgn(level - rate(t)) dt by quadrature between the crossings."""
    edges = [0.0, *crossings(rate, level, period), period]
    total = 0.0
    for start, end in zip(edges[:-1], edges[1:]):
        total += quad(lambda time: np.sign(level - rate(time)), start, end)[0]
    return total / period


def derivative(f, x, step=1e-5):
    return (f(x + step) - f(x - step)) / (2 * step)


PERIOD, AMPLITUDE = 2.7, 1.3


def sinusoid(time):
    return AMPLITUDE * np.sin(2 * np.pi * time / PERIOD)


# -- 1. moments and the expansion -----------------------------------------------------------------

def test_odd_moments_vanish_and_the_expansion_is_the_papers(rw):
    assert set(rw.odd_moments.values()) == {0}
    paper = omega_g + L / I0 + T**2 * L_ddot / (2 * I2)  # Methods, Eq. (phibardot), to O(T^4)
    assert vanishes(rw.phi_bar_dot_series - paper)
    assert vanishes(rw.phi_bar_dot_leading - (omega_g + L / I0))
    next_term = rw.phi_bar_dot_expansion - rw.phi_bar_dot_series
    assert not next_term.has(L_dot) and sp.degree(next_term, T) == 4 and next_term.has(I4)


def test_geometric_term_is_minus_the_loop_integral_over_T(rw):
    shape_term = rw.period_average.subs(L, 0).subs({s: 0 for s in rw.momentum_taylor.free_symbols - {t}})
    assert vanishes(shape_term.xreplace(rw.moment_rules) - (-oint_dalpha_over_I / T))


def _direct_average(inertia, rate, momentum, period):
    """(1/T) int_{-T/2}^{T/2} (L(t) - alpha_dot(t)) / I(t) dt by quadrature."""
    return quad(lambda s: (momentum(s) - rate(s)) / inertia(s), -period / 2, period / 2, limit=200)[0] / period


def _moments(inertia, rate, period):
    def integral(f):
        return quad(f, -period / 2, period / 2, limit=200)[0]
    return {omega_g: -integral(lambda s: rate(s) / inertia(s)) / period,
            I0: period / integral(lambda s: 1 / inertia(s)),
            I2: period**3 / integral(lambda s: s**2 / inertia(s)),
            I4: period**5 / integral(lambda s: s**4 / inertia(s))}


@pytest.mark.parametrize("even", [True, False])
def test_expansion_is_exact_for_a_polynomial_momentum_when_I_is_even(rw, even):
    period = 3.1
    w = 2 * np.pi / period
    if even:
        def inertia(s):
            return 1.0 + 0.4 * np.cos(w * s) ** 2 + 0.1 * np.cos(2 * w * s)
    else:  # the control: I not symmetric about the period's centre, so the L_dot term survives
        def inertia(s):
            return 1.0 + 0.4 * np.cos(w * s) ** 2 + 0.3 * np.sin(w * s)

    def rate(s):
        return 0.3 * np.sin(w * s) + 0.2 * np.cos(2 * w * s + 0.4)

    values = {L: 0.05, L_dot: 0.02, L_ddot: -0.03, sp.Symbol("L_3", real=True): 0.07,
              sp.Symbol("L_4", real=True): 0.11, T: period}
    coefficients = [values[L], values[L_dot], values[L_ddot] / 2, values[sp.Symbol("L_3", real=True)] / 6,
                    values[sp.Symbol("L_4", real=True)] / 24]

    def momentum(s):
        return sum(c * s**k for k, c in enumerate(coefficients))

    predicted = float(rw.phi_bar_dot_expansion.subs(values).subs(_moments(inertia, rate, period)))
    direct = _direct_average(inertia, rate, momentum, period)
    if even:
        assert predicted == pytest.approx(direct, rel=1e-10, abs=1e-13)
    else:
        assert abs(predicted - direct) > 1e-4


# -- 2. averaged friction --------------------------------------------------------------------------

def test_sinusoid_sign_average_is_the_asin_law(rw):
    assert vanishes(rw.sinusoid_sign_average - 2 * sp.asin(L / A) / sp.pi)
    assert vanishes(rw.sinusoid_coulomb_average + tau_C * 2 * sp.asin(L / A) / sp.pi)


@pytest.mark.parametrize("fraction", [-0.7, -0.2, 0.0, 0.3, 0.9])
def test_sinusoid_sign_average_matches_quadrature(rw, fraction):
    level = fraction * AMPLITUDE
    exact = float(rw.sinusoid_sign_average.subs({L: level, A: AMPLITUDE}))
    assert exact == pytest.approx(mean_sign(sinusoid, level, PERIOD), abs=1e-10)


def test_coulomb_coefficient_is_the_finite_difference_slope_of_the_numerical_average(rw):
    assert vanishes(rw.coulomb_coefficient - 4 * tau_C / (T * alpha_ddot))
    assert vanishes(rw.sinusoid_amplitude - T * alpha_ddot / (2 * sp.pi))
    h, friction = 1e-3 * AMPLITUDE, 0.0034
    slope = -friction * (mean_sign(sinusoid, h, PERIOD) - mean_sign(sinusoid, -h, PERIOD)) / (2 * h)
    rate_at_zero = abs(derivative(sinusoid, 0.0))  # |alpha_ddot| where alpha_dot = 0, numerically
    expected = float(rw.coulomb_coefficient.subs({tau_C: friction, T: PERIOD, alpha_ddot: rate_at_zero}))
    assert -slope == pytest.approx(expected, rel=1e-6)


def test_general_slope_is_the_sum_over_zeros_and_four_over_T_alpha_ddot_for_equal_zeros(rw):
    (a_1, a_2), _ = rw.zero_symbols(2)
    slope, _ = rw.sign_average_derivatives(2)
    assert vanishes(slope - 2 / T * (1 / a_1 + 1 / a_2))
    assert vanishes(slope.subs({a_1: alpha_ddot, a_2: alpha_ddot}) - 4 / (T * alpha_ddot))
    rates, _ = rw.zero_symbols(4)
    assert vanishes(rw.sign_average_derivatives(4)[0] - 2 / T * sum(1 / a for a in rates))
    with pytest.raises(ValueError):
        rw.sign_average_derivatives(3)


@pytest.mark.parametrize("kind", ["odd, unequal zeros", "not odd"])
def test_slope_and_curvature_match_numerical_differences(rw, kind):
    w = 2 * np.pi / PERIOD
    if kind == "odd, unequal zeros":
        def rate(time):  # odd about t = 0 (and T/2); |alpha_ddot| 1.8 w and 0.2 w at the zeros
            return AMPLITUDE * (np.sin(w * time) + 0.4 * np.sin(2 * w * time))
    else:
        def rate(time):  # = A sin x (1 - 0.4 sin x): zeros at 0 and T/2, alpha_dddot = -0.8 A w^2 at both
            return AMPLITUDE * (np.sin(w * time) + 0.2 * (np.cos(2 * w * time) - 1))
    zeros = sorted(crossings(rate, 0.0, PERIOD, samples=1000))
    assert len(zeros) == 2 and derivative(rate, zeros[0]) > 0 > derivative(rate, zeros[1])
    (a_1, a_2), (j_1, j_2) = rw.zero_symbols(2)
    values = {T: PERIOD, a_1: abs(derivative(rate, zeros[0])), a_2: abs(derivative(rate, zeros[1])),
              j_1: derivative(lambda x: derivative(rate, x, 1e-4), zeros[0], 1e-4),
              j_2: derivative(lambda x: derivative(rate, x, 1e-4), zeros[1], 1e-4)}
    slope, curvature = (float(d.subs(values)) for d in rw.sign_average_derivatives(2))
    h = 2e-4 * AMPLITUDE  # small against the slower zero: |alpha_ddot| = 0.2 A w there
    above, middle, below = (mean_sign(rate, level, PERIOD) for level in (h, 0.0, -h))
    assert (above - below) / (2 * h) == pytest.approx(slope, rel=1e-5)
    numerical_curvature = (above - 2 * middle + below) / h**2
    if kind == "not odd":
        assert curvature == pytest.approx(8 * 0.2 / (math.pi * AMPLITUDE**2), rel=1e-4)
        assert numerical_curvature == pytest.approx(curvature, rel=1e-3)
    else:
        assert abs(curvature) < 1e-6 and abs(numerical_curvature) < 1e-4 * abs(slope) / h


def test_no_L_squared_term_when_alpha_dot_is_odd_about_its_zeros(rw):
    assert rw.odd_alpha_dot_third_derivative == 0
    _, (j_1, j_2) = rw.zero_symbols(2)
    curvature = rw.sign_average_derivatives(2)[1]
    assert curvature != 0 and curvature.subs({j_1: 0, j_2: 0}) == 0
    series = sp.series(rw.sinusoid_sign_average, L, 0, 7).removeO()
    assert [series.coeff(L, k) for k in (0, 2, 4, 6)] == [0, 0, 0, 0] and series.coeff(L, 3) != 0


def test_viscous_friction_averages_to_minus_eta_phi_bar_dot(rw):
    assert rw.viscous_friction_average == -eta * phi_bar_dot


# -- 3. averaged equations --------------------------------------------------------------------------

def test_coulomb_equations_are_the_papers_eqs_2_and_3(rw):
    k = 4 * tau_C / (T * alpha_ddot)
    rate, torque = rw.coulomb_equations
    assert vanishes(rate - (omega_g + L / I0))
    assert vanishes(torque - (-k * L - tau_g * phi_bar))  # Eq. 3
    equation = rw.coulomb_second_order  # Eq. 2 (and SI S5)
    phi, phi_dot, phi_ddot = phi_bar_of(t), sp.Derivative(phi_bar_of(t), t), sp.Derivative(phi_bar_of(t), (t, 2))
    assert equation.lhs == I0 * phi_ddot
    assert vanishes(equation.rhs - (-(4 * tau_C * I0 / (T * alpha_ddot)) * (phi_dot - omega_g) - tau_g * phi))
    methods = -(4 * tau_C * I0 / (T * alpha_ddot)) * (phi_dot + oint_dalpha_over_I / T) - tau_g * phi
    assert vanishes(equation.rhs - methods)


def test_viscous_equations_lose_the_geometric_phase(rw):
    rate, torque = rw.viscous_equations
    assert vanishes(torque - (-eta * (omega_g + L / I0) - tau_g * phi_bar))
    phi, phi_dot = phi_bar_of(t), sp.Derivative(phi_bar_of(t), t)
    assert vanishes(rw.viscous_second_order.rhs - (-eta * phi_dot - tau_g * phi))


# -- 4. steady states, trajectory, cutoff, envelope ----------------------------------------------------

def test_plateau_momentum_and_ratio_are_the_papers(rw):
    assert vanishes(rw.phi_ss - 4 * tau_C * I0 * omega_g / (tau_g * T * alpha_ddot))  # Eq. 4
    assert vanishes(rw.L_ss + I0 * omega_g)
    assert vanishes(rw.L_ss_over_phi_ss + tau_g * T * alpha_ddot / (4 * tau_C))  # SI S7
    assert vanishes(-rw.phi_ss / rw.L_ss - 4 * tau_C / (T * alpha_ddot * tau_g))  # Fig. 4 caption
    rate, torque = rw.coulomb_equations
    assert rate.subs(rw.coulomb_steady_state) == 0 and vanishes(torque.subs(rw.coulomb_steady_state))


def test_gravity_torque_at_the_plateau_has_the_methods_sign_not_the_main_texts(rw):
    methods = 4 * tau_C * I0 / (T**2 * alpha_ddot) * oint_dalpha_over_I
    main_text = 4 * tau_C * I0 / (T * alpha_ddot) * omega_g
    assert vanishes(rw.gravity_torque_at_plateau - methods)
    assert vanishes(rw.gravity_torque_at_plateau + main_text)  # the main text's sign is flipped


def test_paper_s7_forms_of_the_ratio(rw):
    a_C = sp.Symbol("a_C", positive=True)  # SI S4: tau_C = a_C I_0 with I_0 = m_s R^2
    in_accelerations = rw.L_ss_over_phi_ss.subs({tau_g: rw.paper_robot[tau_g], tau_C: a_C * m_s * R**2})
    assert vanishes(in_accelerations + g * sp.sin(theta_g) * T * alpha_ddot / (4 * R * a_C))
    in_motor_terms = in_accelerations.subs(alpha_ddot, rw.paper_robot[alpha_ddot])
    assert vanishes(in_motor_terms + g * R * sp.sin(theta_g) * T * m_h * theta_h_ddot / (2 * a_C))


def test_viscous_trajectory_solves_the_odes_with_its_initial_conditions(rw):
    phi_t, L_t = rw.viscous_trajectory
    rate, torque = (e.subs(tau_g, 0) for e in rw.viscous_equations)
    assert vanishes(sp.diff(phi_t, t) - rate.subs({L: L_t, phi_bar: phi_t}))
    assert vanishes(sp.diff(L_t, t) - torque.subs({L: L_t, phi_bar: phi_t}))
    assert phi_t.subs(t, 0) == phi_bar0 and vanishes(L_t.subs(t, 0))
    paper = phi_bar0 + (I0 / eta) * (-oint_dalpha_over_I / T) * (1 - sp.exp(-eta * t / I0))  # Methods
    assert vanishes(phi_t - paper)
    assert vanishes(rw.viscous_displacement - I0 * omega_g / eta)
    assert vanishes(rw.viscous_L_ss - I0 * oint_dalpha_over_I / T) and vanishes(rw.viscous_L_ss + I0 * omega_g)


def test_other_steady_states(rw):
    assert rw.viscous_steady_state == {phi_bar: 0, L: -I0 * omega_g}  # the well wins
    assert rw.coulomb_free_steady_state == {L: 0, phi_bar_dot: omega_g}  # swims forever at omega_g


def test_cutoff_is_alpha_ddot_from_the_stick_condition(rw):
    assert rw.stick_torque == sp.Derivative(sp.Function("alpha", real=True)(t), (t, 2))
    assert rw.cutoff_friction == alpha_ddot
    condition = rw.stick_condition
    assert condition.subs({alpha_ddot: 1.0, tau_C: 1.5}) == sp.true
    assert condition.subs({alpha_ddot: 1.0, tau_C: 0.5}) == sp.false
    # SI S7's number for the paper: 2 m_h R^2 |theta_h_ddot| with |theta_h_ddot| = 0.12 rad/s^2
    value = float(rw.cutoff_friction.subs(rw.paper_robot).subs({m_h: 0.116, R: 0.46, theta_h_ddot: 0.12}))
    assert value == pytest.approx(2 * 0.116 * 0.46**2 * 0.12)


def test_envelope_roots_period_and_tilt(rw):
    k = 4 * tau_C / (T * alpha_ddot)
    r_1, r_2 = rw.characteristic_roots
    for r in (r_1, r_2):
        assert vanishes(I0 * r**2 + k * I0 * r + tau_g)
    assert vanishes(r_1 + r_2 + k) and vanishes(r_1 * r_2 - tau_g / I0)  # Vieta
    assert vanishes(rw.envelope_period - 2 * sp.pi * sp.sqrt(I0 / tau_g))
    numbers = {I0: 0.18, tau_g: 4e-4, T: 10.73, alpha_ddot: 5.9e-3}
    small, larger = (float(rw.envelope_period_with_friction.subs(numbers).subs(tau_C, c)) for c in (1e-6, 1e-3))
    assert small == pytest.approx(float(rw.envelope_period.subs(numbers)), rel=1e-6) and larger > small
    # SI S5: theta_g ~ sin(theta_g) = (R/g)(2 pi / T_env)^2, and back to the period
    assert vanishes(rw.theta_g_from_envelope - R / g * (2 * sp.pi / T_env) ** 2)
    back = rw.envelope_period.subs(rw.paper_robot).subs(sp.sin(theta_g), rw.sin_theta_g_from_envelope)
    assert vanishes(back - T_env)
    tilt = float(rw.theta_g_from_envelope.subs({R: 0.46, g: 9.81, T_env: 120.0}))
    assert tilt == pytest.approx(1.29e-4, rel=1e-2)  # the paper rounds this to 1.2e-4 ("about 120 s")
    assert vanishes(rw.null_gait_damping - 2 * tau_C * m_s / (T * m_h * theta_h_ddot))  # SI S5 (m_v = m_h)


def test_results_lambdify_over_the_exported_symbols(rw):
    plateau = sp.lambdify((tau_C, I0, omega_g, tau_g, T, alpha_ddot), rw.phi_ss, "math")
    assert plateau(3.4e-3, 0.18, 0.01, 4.6e-4, 10.73, 5.9e-3) == pytest.approx(
        4 * 3.4e-3 * 0.18 * 0.01 / (4.6e-4 * 10.73 * 5.9e-3))
    rates = sp.lambdify((phi_bar, L, omega_g, I0, tau_C, T, alpha_ddot, tau_g), rw.coulomb_equations, "math")
    assert rates(0.0, 0.0, 0.01, 0.18, 3.4e-3, 10.73, 5.9e-3, 4.6e-4) == pytest.approx((0.01, 0.0))
    assert all(symbol.is_positive for symbol in (T, tau_C, tau_g, eta, I0, I2, alpha_ddot))
    assert omega_g.is_real and not omega_g.is_positive and L_of(t).is_real


# -- the derivation script -------------------------------------------------------------------------------

def test_derivation_script_writes_atomically_and_checks(tmp_path):
    script = runpy.run_path(str(ROOT / "derivations" / "rotating_wave.py"), run_name="test")
    files = script["derive"]()
    assert list(files) == ["rotating_wave.tex", "rotating_wave.py"]
    files = {"rotating_wave.tex": files["rotating_wave.tex"]}
    text = files["rotating_wave.tex"]
    assert text.splitlines()[1] == "% Generated by derivations/rotating_wave.py."
    assert r"\begin{align}" in text and r"\bar{\phi}_{ss}" in text
    assert script["stale"](tmp_path, files) == ["rotating_wave.tex"]
    script["write"](tmp_path, files)
    assert script["stale"](tmp_path, files) == []
    assert [p.name for p in tmp_path.iterdir()] == ["rotating_wave.tex"]  # no temporary file left
    (tmp_path / "rotating_wave.tex").write_text(text.replace("4", "5"), encoding="utf-8")
    assert script["stale"](tmp_path, files) == ["rotating_wave.tex"]


# -- the closed forms the theory evaluates, generated from the derivation ---------------------------

PACKAGE_COPY = ROOT / "src" / "curvedswim" / "theory" / "generated_rotating_wave.py"


@pytest.fixture(scope="module")
def derived():
    return runpy.run_path(str(ROOT / "derivations" / "rotating_wave.py"), run_name="drift_check")


def test_package_closed_forms_match_a_fresh_derivation(derived):
    """curvedswim/theory/generated_rotating_wave.py (what the theory imports, in a wheel too) and
    generated/rotating_wave.py are the derivation's module, character for character."""
    text = derived["derive"]()["rotating_wave.py"]
    assert PACKAGE_COPY.read_text(encoding="utf-8") == text, (
        "src/curvedswim/theory/generated_rotating_wave.py differs from a fresh derivation: run "
        "`python derivations/rotating_wave.py`, never edit it by hand")
    assert (ROOT / "generated" / "rotating_wave.py").read_text(encoding="utf-8") == text
    assert not derived["package_copy_is_stale"]({"rotating_wave.py": text})
    assert derived["package_copy_is_stale"]({"rotating_wave.py": text + "# edited\n"})


def test_generated_closed_forms_evaluate_the_symbolic_ones(rw):
    from curvedswim.theory import generated_rotating_wave as closed_forms
    from curvedswim.model.derivations.rotating_wave import CLOSED_FORMS

    assert list(closed_forms.ARGUMENTS) == list(CLOSED_FORMS)
    values = {"T": 10.73, "tau_C": 3.4e-3, "tau_g": 4.6e-4, "I0": 0.18, "omega_g": -1.8e-3,
              "alpha_ddot": 5.9e-3}
    for name, arguments in closed_forms.ARGUMENTS.items():
        expression = getattr(rw, name)
        assert arguments == tuple(sorted(symbol.name for symbol in expression.free_symbols))
        exact = float(expression.subs({symbol: values[symbol.name] for symbol in expression.free_symbols}))
        generated = getattr(closed_forms, name)(*(values[argument] for argument in arguments))
        assert generated == pytest.approx(exact, rel=1e-14, abs=0), name
        grid = getattr(closed_forms, name)(*(np.full(3, values[argument]) for argument in arguments))
        assert np.allclose(grid, exact, rtol=1e-14, atol=0), name  # NumPy arrays too


def test_the_theory_runs_without_the_symbolic_derivation():
    """`curvedswim theory` evaluates the generated closed forms: SymPy's RotatingWave is not
    loaded (it derives them in ~2 s)."""
    import subprocess
    import sys

    program = ("import sys\nfrom curvedswim import Scenario, Swimmer\n"
               "swimmer, scenario = Swimmer.from_layout('paper2022'), Scenario()\n"
               "swimmer.theory(scenario.build_gait(swimmer.layout), scenario).summary()\n"
               "print(sorted(m for m in sys.modules if m.startswith('curvedswim.model.symbolic')))")
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]", done.stdout + done.stderr
