"""The averaged (rotating-wave) theory: from phi_dot = (L - alpha_dot)/I to the plateau.

Paper: main text Eqs. (2)-(4), Methods "Calculating Berry phases and applying the
rotating-wave approximation" and "Two diverging friction models", SI S5 and S7
of the paper.

Every step is derived by curvedswim.model.symbolic.RotatingWave (integrate, solve,
dsolve, series); this derivation walks through them in the paper's order, checks
each against what it should be, and gives the results in LaTeX, rotating_wave.tex, and the
closed forms that :class:`curvedswim.theory.Theory` evaluates as a NumPy module, rotating_wave.py
(``derivations/rotating_wave.py`` in a source checkout writes both into generated/, and the
module also into the package as curvedswim/theory/generated_rotating_wave.py, which the theory
imports: SymPy runs only when deriving).
"""

import sympy as sp

from ..symbolic.rotating_wave import (
    LATEX_NAMES,
    RotatingWave,
    A,
    I0,
    I2,
    I_of,
    L,
    L_ddot,
    L_dot,
    L_of,
    T,
    alpha_ddot,
    alpha_of,
    eta,
    omega_g,
    phi_bar,
    phi_bar0,
    phi_bar_dot,
    phi_bar_of,
    t,
    tau_C,
    tau_g,
)

DERIVATION = "derivations/rotating_wave.py"
FILE_NAME = "rotating_wave.tex"
MODULE_NAME = "rotating_wave.py"
# the package's copy of MODULE_NAME, relative to the package folder (curvedswim/)
PACKAGE_MODULE = "theory/generated_rotating_wave.py"
# the closed forms the theory evaluates: RotatingWave's attribute -> what it is
CLOSED_FORMS = {
    "L_ss": "L_ss = -<I^0> omega_g (kg m^2/s): where phi_bar stops moving.",
    "phi_ss": "The plateau 4 tau_C <I^0> omega_g / (tau_g T |alpha_ddot|) (rad), Eq. 4.",
    "L_ss_over_phi_ss": "L_ss / phi_ss = -tau_g T |alpha_ddot| / (4 tau_C) (kg m^2/s per rad).",
    "cutoff_friction": "tau_C0 = |alpha_ddot| (kg m^2/s^2): above it the body can stick.",
    "envelope_period": "T_env = 2 pi sqrt(<I^0> / tau_g) (s), as tau_C -> 0 (SI S5).",
}


def derive(name=None) -> dict:
    """The generated file: file name -> text (``name`` is not used: the theory holds for
    every layout)."""
    rw = RotatingWave()
    rows = []  # (left-hand side in LaTeX, SymPy result or LaTeX text, comment)

    # -- 1. Moments and the expansion of phi_bar_dot ----------------------------------------------

    # 1a. L = I(t) phi_dot + alpha_dot(t) solved for the body's rate:
    #         phi_dot = (L(t) - alpha_dot(t)) / I(t).
    phi_dot = rw.phi_dot
    assert sp.simplify(I_of(t) * phi_dot + sp.Derivative(alpha_of(t), t) - L_of(t)) == 0

    # 1b. L varies slowly over a period: Taylor about the period's centre t = 0,
    #         L(t) = L + t L_dot + t^2 L_ddot / 2 + t^3 L_3 / 6 + t^4 L_4 / 24 + ...
    momentum_taylor = rw.momentum_taylor
    assert momentum_taylor.coeff(t, 0) == L and momentum_taylor.coeff(t, 2) == L_ddot / 2

    # 1c. Average over one period, phi_bar_dot = (1/T) int_{-T/2}^{T/2} phi_dot dt; by linearity a
    #     sum of the moments int t^n / I dt times L's derivatives, and the shape term
    #     int alpha_dot / I dt.
    period_average = rw.period_average
    moment_integrals = {sp.Integral(t**n / I_of(t), (t, -T / 2, T / 2)) for n in range(5)}
    assert moment_integrals <= period_average.atoms(sp.Integral)

    # 1d. I(t) = I(-t): t -> -t turns int t^n / I dt into (-1)^n times itself, so the odd moments
    #     vanish (the terms in L_dot and L_3 drop out).
    odd_moments = rw.odd_moments
    assert set(odd_moments.values()) == {0} and len(odd_moments) == 2

    # 1e. The even ones are the moments <I^(n)>^-1 = T^-(n+1) int t^n / I dt, and the shape term is
    #     the geometric phase per unit time, omega_g = -(1/T) oint d alpha / I.
    moment_rules = rw.moment_rules
    assert moment_rules[sp.Integral(1 / I_of(t), (t, -T / 2, T / 2))] == T / I0

    # 1f. phi_bar_dot = omega_g + L / <I^0> + T^2 L_ddot / (2 <I^2>) + O(T^4)  (Methods), and to
    #     leading order (the rotating-wave approximation) phi_bar_dot = omega_g + L / <I^0>.
    phi_bar_dot_series = rw.phi_bar_dot_series
    assert sp.expand(phi_bar_dot_series - (omega_g + L / I0 + T**2 * L_ddot / (2 * I2))) == 0
    assert not rw.phi_bar_dot_expansion.has(L_dot)
    rows.append(
        (
            r"\dot{\bar{\phi}}",
            phi_bar_dot_series,
            r"+ O(T^4), \quad \omega_g = -\frac{1}{T}\oint \frac{d\alpha}{I}",
        )
    )

    # -- 2. Averaged friction ---------------------------------------------------------------------

    # 2a. Viscous: -eta phi_dot averages to -eta phi_bar_dot.
    assert rw.viscous_friction_average == -eta * phi_bar_dot
    rows.append((r"\overline{-\eta \dot{\phi}}", rw.viscous_friction_average, ""))

    # 2b. Coulomb: -tau_C sgn(phi_dot) = -tau_C sgn(L - alpha_dot), as I > 0.  For
    #     alpha_dot = A sin(2 pi t/T) the crossings alpha_dot = L are t_1 = T asin(L/A)/(2 pi) and
    #     t_2 = T/2 - t_1; sgn is -1 between them, so
    #     (1/T) int sgn(L - alpha_dot) dt = (2/pi) asin(L/A).
    sign_average = rw.sinusoid_sign_average
    assert sign_average == 2 * sp.asin(L / A) / sp.pi
    rows.append(
        (
            r"\frac{1}{T}\int_0^T \operatorname{sgn}\left(L - A\sin\frac{2\pi t}{T}\right) dt",
            sign_average,
            r"\quad |L| < A",
        )
    )

    # 2c. Its series in L has no L^2 term (asin is odd):  2 L/(pi A) + L^3/(3 pi A^3) + O(L^5).
    sign_series = rw.sinusoid_sign_series
    assert sign_series.coeff(L, 2) == 0
    rows.append((r"", sign_series, r"+ O(L^5)"))

    # 2d. |alpha_ddot| at the zeros of alpha_dot is 2 pi A / T, so A = T |alpha_ddot| / (2 pi) and
    #     the averaged Coulomb torque is -(4 tau_C / (T |alpha_ddot|)) L + O(L^3).
    rows.append((r"A", rw.sinusoid_amplitude, ""))
    coulomb_friction = rw.coulomb_friction_average
    assert sp.simplify(coulomb_friction + 4 * tau_C * L / (T * alpha_ddot)) == 0
    rows.append(
        (r"\overline{-\tau_\mathrm{C} \operatorname{sgn}\dot{\phi}}", coulomb_friction, r"+ O(L^3)")
    )

    # 2e. Any alpha_dot with two simple zeros t_1 (rising), t_2 (falling): from the crossing times
    #     t_i(L), alpha_dot(t_i(L)) = L, implicit differentiation gives the slope at L = 0,
    #         (2/T) (1/|alpha_ddot(t_1)| + 1/|alpha_ddot(t_2)|)  ->  4/(T |alpha_ddot|)
    #     for equal zeros, and a curvature -(2/T) sum_i alpha_dddot(t_i)/|alpha_ddot(t_i)|^3, which
    #     vanishes when alpha_dot is odd about its zeros (alpha_dddot(t_i) = 0 there).
    (rate_1, rate_2), (jerk_1, jerk_2) = rw.zero_symbols(2)
    slope, curvature = rw.sign_average_derivatives(2)
    assert (
        sp.simplify(
            slope.subs({rate_1: alpha_ddot, rate_2: alpha_ddot}) - rw.coulomb_coefficient / tau_C
        )
        == 0
    )
    assert rw.odd_alpha_dot_third_derivative == 0
    assert curvature.subs({jerk_1: 0, jerk_2: 0}) == 0
    zero_names = {
        rate_1: r"|\ddot{\alpha}(t_1)|",
        rate_2: r"|\ddot{\alpha}(t_2)|",
        jerk_1: r"\dddot{\alpha}(t_1)",
        jerk_2: r"\dddot{\alpha}(t_2)",
    }
    rows.append(
        (r"\partial_L \overline{\operatorname{sgn}(L - \dot{\alpha})}\big|_{L=0}", slope, "")
    )
    rows.append(
        (r"\partial_L^2 \overline{\operatorname{sgn}(L - \dot{\alpha})}\big|_{L=0}", curvature, "")
    )

    # -- 3. The averaged equations in (phi_bar, L) ------------------------------------------------

    # 3a. Viscous: phi_bar_dot = omega_g + L/<I^0>, dL/dt = -eta phi_bar_dot - tau_g phi_bar; with L
    #     eliminated <I^0> phi_bar'' = -eta phi_bar' - tau_g phi_bar: the geometric phase drops out.
    viscous = rw.viscous_equations
    viscous_second_order = as_symbols(rw.viscous_second_order)
    assert sp.expand(viscous_second_order.rhs - (-eta * phi_bar_dot - tau_g * phi_bar)) == 0
    rows.append((r"\dot{L}\ \text{(viscous)}", viscous[1], ""))

    # 3b. Coulomb (Eq. 3): dL/dt = -(4 tau_C/(T |alpha_ddot|)) L - tau_g phi_bar; with L eliminated
    #     (Eq. 2)
    #         <I^0> phi_bar'' = -(4 tau_C <I^0>/(T |alpha_ddot|)) (phi_bar' - omega_g)
    #                           - tau_g phi_bar.
    coulomb = rw.coulomb_equations
    second_order = as_symbols(rw.coulomb_second_order)
    coefficient = 4 * tau_C * I0 / (T * alpha_ddot)
    assert (
        sp.expand(second_order.rhs - (-coefficient * (phi_bar_dot - omega_g) - tau_g * phi_bar))
        == 0
    )
    rows.append((r"\dot{L}\ \text{(Coulomb)}", coulomb[1], ""))
    rows.append(
        (
            r"\langle I^{(0)} \rangle \ddot{\bar{\phi}}\ \text{(viscous)}",
            viscous_second_order.rhs,
            "",
        )
    )
    rows.append(
        (r"\langle I^{(0)} \rangle \ddot{\bar{\phi}}\ \text{(Coulomb)}", second_order.rhs, "")
    )

    # -- 4. Steady states, trajectories, cutoff and envelope --------------------------------------

    # 4a. Coulomb in the well at rest: the plateau (Eq. 4) and the opposite momentum (SI S7).
    phi_ss, L_ss = rw.phi_ss, rw.L_ss
    assert sp.simplify(phi_ss - 4 * tau_C * I0 * omega_g / (tau_g * T * alpha_ddot)) == 0
    assert sp.simplify(L_ss + I0 * omega_g) == 0
    rows.append((r"\bar{\phi}_{ss}", phi_ss, ""))
    rows.append((r"L_{ss}", L_ss, ""))
    rows.append((r"L_{ss} / \bar{\phi}_{ss}", rw.L_ss_over_phi_ss, ""))
    # 4b. The well's torque there, tau(phi_ss) = -tau_g phi_ss (the sign of the Methods; the main
    #     text prints it with the opposite sign).
    rows.append(
        (r"\tau(\bar{\phi}_{ss}) = -\tau_g \bar{\phi}_{ss}", rw.gravity_torque_at_plateau, "")
    )

    # 4c. Coulomb without the well: L -> 0 while phi_bar keeps the geometric rate omega_g.
    assert rw.coulomb_free_steady_state == {L: 0, phi_bar_dot: omega_g}
    rows.append(
        (
            r"\tau_g = 0:\ L_{ss}",
            rw.coulomb_free_steady_state[L],
            r"\quad \dot{\bar{\phi}}_{ss} = "
            + sp.latex(rw.coulomb_free_steady_state[phi_bar_dot], symbol_names=LATEX_NAMES),
        )
    )

    # 4d. Viscous without the well, from rest (dsolve): the swimmer stops after <I^0> omega_g / eta,
    #     with the momentum -<I^0> omega_g.
    trajectory_phi, trajectory_L = rw.viscous_trajectory
    assert trajectory_phi.subs(t, 0) == phi_bar0 and trajectory_L.subs(t, 0) == 0
    rows.append((r"\bar{\phi}(t)\ \text{(viscous, } \tau_g = 0)", trajectory_phi, ""))
    rows.append((r"L(t)\ \text{(viscous, } \tau_g = 0)", trajectory_L, ""))
    rows.append(
        (
            r"\bar{\phi}(\infty) - \bar{\phi}_0",
            rw.viscous_displacement,
            r"\quad L(\infty) = " + sp.latex(rw.viscous_L_ss, symbol_names=LATEX_NAMES),
        )
    )

    # 4e. Viscous in the well: back to the bottom, phi_bar -> 0, still with L -> -<I^0> omega_g.
    assert rw.viscous_steady_state == {phi_bar: 0, L: -I0 * omega_g}
    rows.append(
        (
            r"\bar{\phi}_{ss}\ \text{(viscous)}",
            rw.viscous_steady_state[phi_bar],
            r"\quad L_{ss} = " + sp.latex(rw.viscous_steady_state[L], symbol_names=LATEX_NAMES),
        )
    )

    # 4f. Stick cutoff (SI S7): where L = alpha_dot, holding phi_dot = 0 needs dL/dt = alpha_ddot;
    #     static friction supplies it when |alpha_ddot| <= tau_C, so tau_C0 = |alpha_ddot|.
    assert rw.cutoff_friction == alpha_ddot
    rows.append((r"\tau_{\mathrm{C}0}", rw.cutoff_friction, ""))

    # 4g. Envelope: phi_bar - phi_ss ~ exp(r t) with r the roots of
    #     <I^0> r^2 + (4 tau_C <I^0>/(T |alpha_ddot|)) r + tau_g = 0; for small friction the
    #     envelope's period is T_env = 2 pi sqrt(<I^0>/tau_g), and with <I^0> = m_s R^2,
    #     tau_g = m_s g R sin(theta_g) (SI S5) the tilt is theta_g ~ (R/g)(2 pi / T_env)^2.
    roots = rw.characteristic_roots
    rows.append((r"r_\pm", roots[1], r"\ (\pm)"))
    rows.append((r"T_\mathrm{env}\ (\tau_\mathrm{C} \to 0)", rw.envelope_period, ""))
    rows.append(
        (r"\theta_g", rw.theta_g_from_envelope, r"\quad (\langle I^{(0)} \rangle = m_s R^2)")
    )
    rows.append(
        (
            r"\frac{4 \tau_\mathrm{C} \langle I^{(0)} \rangle}{T |\ddot{\alpha}|}"
            r"\ \text{(paper robot)}",
            rw.null_gait_damping,
            r"\quad (|\ddot{\alpha}| = 2 m_h R^2 |\ddot{\theta}_h|)",
        )
    )

    return {
        FILE_NAME: latex_document(rows, {**LATEX_NAMES, **zero_names}),
        MODULE_NAME: closed_forms_module(rw),
    }


def closed_forms_module(rw) -> str:
    """The NumPy module of the closed forms in CLOSED_FORMS: one function each, its arguments
    the expression's symbols in alphabetical order, and ARGUMENTS naming them."""
    from sympy.printing.numpy import NumPyPrinter

    printer = NumPyPrinter({"fully_qualified_modules": True})
    header = [
        "rotating_wave: the closed forms of the averaged (rotating-wave) theory, in NumPy.",
        f"Generated by {DERIVATION} from curvedswim.model.symbolic.RotatingWave.",
        f"Do not edit: regenerate with `python {DERIVATION}`, which writes it as",
        f"generated/{MODULE_NAME} and as src/curvedswim/{PACKAGE_MODULE} (the copy that",
        "curvedswim.theory imports).  Arguments in SI units, floats or NumPy arrays.",
    ]
    arguments, functions = {}, []
    for name, doc in CLOSED_FORMS.items():
        expression = getattr(rw, name)
        names = sorted(symbol.name for symbol in expression.free_symbols)
        arguments[name] = tuple(names)
        functions += [
            "",
            "",
            f"def {name}({', '.join(names)}):",
            f'    """{doc}"""',
            f"    return {printer.doprint(expression)}",
        ]
    table = "".join(f"\n    {name!r}: {names!r}," for name, names in arguments.items())
    lines = [
        '"""' + "\n".join(header) + '\n"""',
        "",
        "import numpy  # noqa: F401 (used by some closed forms)",
        "",
        "# each closed form's arguments, in order",
        "ARGUMENTS = {" + table + "\n}",
        *functions,
    ]
    return "\n".join(lines) + "\n"


def as_symbols(expr):
    """expr with phi_bar(t) and its first derivative written as the symbols phi_bar, phi_bar_dot."""
    return expr.subs(sp.Derivative(phi_bar_of(t), t), phi_bar_dot).subs(phi_bar_of(t), phi_bar)


def latex_document(rows, names) -> str:
    """The results as one align environment, with the header of the generated files."""

    def render(value):
        return value if isinstance(value, str) else sp.latex(value, symbol_names=names)

    body = " \\\\\n".join(
        f"{left} &= {render(value)}" + (f" {comment}" if comment else "")
        for left, value, comment in rows
    )
    header = [
        "% rotating_wave: the averaged (rotating-wave) theory of the curved-space swimmer.",
        f"% Generated by {DERIVATION}.",
        f"% Do not edit: regenerate with `python {DERIVATION}`.",
    ]
    return "\n".join(header + [r"\begin{align}", body, r"\end{align}"]) + "\n"


def default_names() -> list:
    """One derivation, for every layout."""
    return [None]
