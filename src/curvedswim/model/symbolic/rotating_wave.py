"""The averaged (rotating-wave) theory, derived in SymPy.

Paper: main text Eqs. (2)-(4), Methods "Calculating Berry phases and applying
the rotating-wave approximation" and "Two diverging friction models", SI S5
and S7 of the paper (Li, Wang, …, Goldman, Rocklin; see the README).

The body turns by phi about the axis with

    L = I(t) phi_dot + alpha_dot(t),     dL/dt = tau_friction(phi_dot) + tau(phi),

I(t) > 0 and alpha_dot(t) periodic with the gait's period T.  Averaged over a
period the fast oscillation drops out and (phi_bar, L) obey slow equations:

1. Moments.  With <I^(n)>^-1 = T^-(n+1) int_{-T/2}^{T/2} t^n / I(t) dt, a Taylor
   expansion of L(t) about the period's centre and I(t) = I(-t),
       phi_bar_dot = omega_g + L/<I^0> + T^2 L_ddot / (2 <I^2>) + O(T^4),
   omega_g = -(1/T) oint d alpha / I.
2. Friction.  Viscous -eta phi_dot averages to -eta phi_bar_dot; Coulomb
   -tau_C sgn(phi_dot) = -tau_C sgn(L - alpha_dot) (I > 0) averages, for an
   alpha_dot with two simple zeros per period, to -(4 tau_C / (T |alpha_ddot|)) L + O(L^3).
3. The averaged equations  dL/dt = F(L) - tau_g phi_bar,  phi_bar_dot = omega_g + L/<I^0>.
4. Their steady states, the viscous trajectory, the stick cutoff and the envelope.

Every result is derived here (integrate, solve, dsolve, series, diff); none is
typed in.  The symbols below are plain SymPy symbols with the paper's names so
that numeric code can ``lambdify`` the results.

>>> rw = RotatingWave()
>>> rw.phi_ss
4*I0*omega_g*tau_C/(T*alpha_ddot*tau_g)
>>> rw.L_ss
-I0*omega_g
"""

from __future__ import annotations

from functools import cached_property

import sympy as sp

__all__ = [
    "RotatingWave",
    "LATEX_NAMES",
    "T",
    "tau_C",
    "tau_g",
    "eta",
    "I0",
    "I2",
    "I4",
    "omega_g",
    "alpha_ddot",
    "A",
    "L",
    "L_dot",
    "L_ddot",
    "phi_bar",
    "phi_bar_dot",
    "phi_bar0",
    "t",
    "m_s",
    "m_h",
    "g",
    "R",
    "theta_g",
    "theta_h_ddot",
    "T_env",
    "I_of",
    "alpha_of",
    "L_of",
    "phi_of",
    "phi_bar_of",
]

# -- symbols (SI units) -----------------------------------------------------------------

t = sp.Symbol("t", real=True)  # time, s
T = sp.Symbol("T", positive=True)  # gait period, s
tau_C = sp.Symbol("tau_C", positive=True)  # Coulomb friction torque, kg m^2/s^2
tau_g = sp.Symbol("tau_g", positive=True)  # gravity torque scale m_s g R sin(theta_g), kg m^2/s^2
eta = sp.Symbol("eta", positive=True)  # viscous coefficient, kg m^2/s
I0 = sp.Symbol("I0", positive=True)  # <I^0>, kg m^2
I2 = sp.Symbol("I2", positive=True)  # <I^2>, kg m^2 (t^2/I >= 0, so positive)
I4 = sp.Symbol("I4", positive=True)  # <I^4>, kg m^2: only in the first neglected term
omega_g = sp.Symbol("omega_g", real=True)  # geometric phase rate -(1/T) oint d alpha / I, rad/s
alpha_ddot = sp.Symbol(
    "alpha_ddot", positive=True
)  # |alpha_ddot| at the zeros of alpha_dot, kg m^2/s^2
A = sp.Symbol("A", positive=True)  # amplitude of a sinusoidal alpha_dot, kg m^2/s
L = sp.Symbol("L", real=True)  # angular momentum (averaged), kg m^2/s
L_dot = sp.Symbol("L_dot", real=True)  # dL/dt at the period's centre, kg m^2/s^2
L_ddot = sp.Symbol("L_ddot", real=True)  # d^2L/dt^2 at the period's centre, kg m^2/s^3
phi_bar = sp.Symbol("phi_bar", real=True)  # averaged position, rad
phi_bar_dot = sp.Symbol("phi_bar_dot", real=True)  # averaged rate, rad/s
phi_bar0 = sp.Symbol("phi_bar0", real=True)  # phi_bar(0), rad
m_s = sp.Symbol("m_s", positive=True)  # total mass, kg
m_h = sp.Symbol("m_h", positive=True)  # one horizontal motor, kg
g = sp.Symbol("g", positive=True)  # gravitational acceleration, m/s^2
R = sp.Symbol("R", positive=True)  # sphere radius, m
theta_g = sp.Symbol("theta_g", positive=True)  # tilt of the equator, rad
theta_h_ddot = sp.Symbol(
    "theta_h_ddot", positive=True
)  # |theta_h_ddot| where theta_h_dot = 0, rad/s^2
T_env = sp.Symbol("T_env", positive=True)  # period of the envelope phi_bar(t), s

# undefined functions of time for the steps that need them
I_of = sp.Function("I", positive=True)  # I(t), kg m^2
alpha_of = sp.Function("alpha", real=True)  # alpha(t), kg m^2
L_of = sp.Function("L", real=True)  # L(t), kg m^2/s
phi_of = sp.Function("phi", real=True)  # phi(t), rad
phi_bar_of = sp.Function("phi_bar", real=True)  # phi_bar(t), rad

LATEX_NAMES = {
    T: "T",
    tau_C: r"\tau_\mathrm{C}",
    tau_g: r"\tau_g",
    eta: r"\eta",
    I0: r"\langle I^{(0)} \rangle",
    I2: r"\langle I^{(2)} \rangle",
    I4: r"\langle I^{(4)} \rangle",
    omega_g: r"\omega_g",
    alpha_ddot: r"|\ddot{\alpha}|",
    A: "A",
    L: "L",
    L_dot: r"\dot{L}",
    L_ddot: r"\ddot{L}",
    phi_bar: r"\bar{\phi}",
    phi_bar_dot: r"\dot{\bar{\phi}}",
    phi_bar0: r"\bar{\phi}_0",
    m_s: "m_s",
    m_h: "m_h",
    g: "g",
    R: "R",
    theta_g: r"\theta_g",
    theta_h_ddot: r"|\ddot{\theta}_h|",
    T_env: r"T_\mathrm{env}",
}
"""Symbol -> LaTeX, for ``sympy.latex(expr, symbol_names=LATEX_NAMES)``."""

_TAYLOR_ORDER = 4  # L(t) to t^4: the t^3 term drops out, so the t^4 term is the first neglected one


def _over_period(expr) -> sp.Integral:
    """The unevaluated integral of expr over one period centred on t = 0."""
    return sp.Integral(expr, (t, -T / 2, T / 2))


def _pull_constants(expr):
    """Each Integral in expr with its t-independent factor taken outside (linearity)."""

    def pull(integral):
        ((variable, *bounds),) = integral.limits
        constant, rest = sp.expand(integral.function).as_independent(variable, as_Add=False)
        return constant * sp.Integral(rest, (variable, *bounds))

    return sp.expand(expr).replace(lambda e: isinstance(e, sp.Integral), pull)


def _reflected(integral: sp.Integral) -> sp.Integral:
    """The same integral after t -> -t: int_a^b f(t) dt = int_{-b}^{-a} f(-t) dt."""
    ((variable, a, b),) = integral.limits
    return sp.Integral(integral.function.subs(variable, -variable), (variable, -b, -a))


def _sign_average_by_crossings(rate, crossings_at_zero, period=T):
    """(1/period) int sgn(L - rate(t)) dt over one period, from the crossing times.

    ``crossings_at_zero``: the solutions t_i(L) of rate(t) = L, each continuous in
    L; they are ordered by their value at L = 0, and the sign on each interval
    between consecutive crossings is read at its midpoint for L = 0 (it cannot
    change while the crossings stay distinct)."""
    ordered = sorted(crossings_at_zero, key=lambda c: float(c.subs(L, 0) / period))
    edges = ordered + [ordered[0] + period]
    total = sp.Integer(0)
    for start, end in zip(edges[:-1], edges[1:]):
        middle = ((start + end) / 2).subs(L, 0)
        sign = sp.sign(sp.simplify((L - rate).subs(t, middle).subs(L, 0)))
        total += sp.integrate(sign, (t, start, end))
    return sp.simplify(total / period)


class RotatingWave:
    """The averaged (rotating-wave) theory of the paper, each result derived on first use.

    All results are SymPy expressions in the module's symbols (SI units:
    T s; tau_C, tau_g, alpha_ddot kg m^2/s^2; eta kg m^2/s; I0, I2 kg m^2;
    omega_g rad/s; L kg m^2/s; phi_bar rad).  Steps are exposed as well as
    results, so that a derivation script can show them in order.

    Moments and the expansion of phi_bar_dot:

    - ``phi_dot``: (L(t) - alpha_dot(t)) / I(t), rad/s
    - ``momentum_taylor``: L(t) = L + t L_dot + t^2 L_ddot/2 + ... (to t^4), kg m^2/s
    - ``period_average``: (1/T) int_{-T/2}^{T/2} phi_dot dt with L(t) expanded, as integrals
    - ``odd_moments``: {int t^n/I dt: 0} for odd n, from I(-t) = I(t)
    - ``moment_rules``: every integral replaced by its moment (and omega_g)
    - ``phi_bar_dot_expansion``: omega_g + L/I0 + T^2 L_ddot/(2 I2) + T^4 L''''/(24 I4), rad/s
    - ``phi_bar_dot_series``: the same through T^2 (the paper's expansion), rad/s
    - ``phi_bar_dot_leading``: omega_g + L/I0, rad/s (the rotating-wave approximation)

    Averaged friction (kg m^2/s^2):

    - ``viscous_friction_average``: -eta phi_bar_dot
    - ``sinusoid_sign_average``: (1/T) int sgn(L - A sin(2 pi t/T)) dt = (2/pi) asin(L/A), |L| < A
    - ``sinusoid_coulomb_average``: -tau_C times that
    - ``sinusoid_sign_series``: its series in L through L^3 (no L^2 term)
    - ``sinusoid_amplitude``: A = T |alpha_ddot| / (2 pi), from alpha_ddot at the zeros
    - ``coulomb_coefficient``: 4 tau_C / (T |alpha_ddot|), 1/s
    - ``coulomb_friction_average``: -4 tau_C L / (T |alpha_ddot|)
    - :meth:`sign_average_derivatives`: slope and curvature at L = 0 for any even number of zeros
    - ``odd_alpha_dot_third_derivative``: alpha_dddot at a zero about which alpha_dot is odd (0)

    Averaged equations, steady states, cutoff and envelope:

    - ``viscous_equations``, ``coulomb_equations``: (phi_bar_dot, L_dot) as functions of (phi_bar,
      L)
    - ``viscous_second_order``, ``coulomb_second_order``: Eq(I0 phi_bar'', ...) with L eliminated
    - ``coulomb_steady_state``, ``phi_ss`` (rad), ``L_ss`` (kg m^2/s), ``L_ss_over_phi_ss``,
      ``gravity_torque_at_plateau``; ``coulomb_free_steady_state``
    - ``viscous_trajectory``, ``viscous_displacement`` (rad), ``viscous_L_ss``,
      ``viscous_steady_state``
    - ``stick_torque``, ``stick_condition``, ``cutoff_friction`` (tau_C0 = |alpha_ddot|)
    - ``characteristic_roots`` (1/s), ``envelope_period_with_friction``, ``envelope_period`` (s)
    - ``paper_robot``, ``sin_theta_g_from_envelope``, ``theta_g_from_envelope`` (rad),
      ``null_gait_damping``

    >>> rw = RotatingWave()
    >>> rw.coulomb_coefficient
    4*tau_C/(T*alpha_ddot)
    >>> rw.envelope_period
    2*pi*sqrt(I0)/sqrt(tau_g)
    """

    # -- 1. moments and the expansion of phi_bar_dot ---------------------------------------

    @cached_property
    def phi_dot(self) -> sp.Expr:
        """phi_dot = (L(t) - alpha_dot(t)) / I(t) (rad/s): L = I phi_dot + alpha_dot solved for
        phi_dot."""
        phi_dot = sp.Derivative(phi_of(t), t)
        momentum = sp.Eq(L_of(t), I_of(t) * phi_dot + sp.Derivative(alpha_of(t), t))
        return sp.solve(momentum, phi_dot)[0]

    @cached_property
    def momentum_taylor(self) -> sp.Expr:
        """L(t) about the period's centre t = 0, to t^4 (kg m^2/s); L, L_dot, L_ddot are its
        value and derivatives there."""
        derivatives = [L, L_dot, L_ddot] + [
            sp.Symbol(f"L_{k}", real=True) for k in range(3, _TAYLOR_ORDER + 1)
        ]
        taylor = sp.series(
            L_of(t), t, 0, _TAYLOR_ORDER + 1
        ).removeO()  # L(0) + t Subs(L'(x), x, 0) + ...

        def is_derivative_at_centre(e):
            return (
                isinstance(e, sp.Subs)
                and isinstance(e.expr, sp.Derivative)
                and e.expr.expr.func == L_of
            )

        taylor = taylor.replace(
            is_derivative_at_centre, lambda e: derivatives[e.expr.derivative_count]
        )
        return taylor.subs(L_of(0), L)

    @cached_property
    def period_average(self) -> sp.Expr:
        """(1/T) int_{-T/2}^{T/2} phi_dot dt with L(t) expanded: a sum of constants times the
        integrals int t^n / I(t) dt and int alpha_dot / I dt (rad/s)."""
        return _pull_constants(_over_period(self.phi_dot.subs(L_of(t), self.momentum_taylor)) / T)

    @cached_property
    def odd_moments(self) -> dict:
        """{int_{-T/2}^{T/2} t^n / I dt: 0} for odd n up to the expansion's order: with I(-t) = I(t)
        the substitution t -> -t turns the integral J into -J, so J = 0."""
        vanishing = {}
        for n in range(1, _TAYLOR_ORDER + 1, 2):
            J = _over_period(t**n / I_of(t))
            reflected = _pull_constants(_reflected(J).xreplace({I_of(-t): I_of(t)}))
            unknown = sp.Dummy("J")
            (value,) = sp.solve(sp.Eq(unknown, reflected.xreplace({J: unknown})), unknown)
            vanishing[J] = value
        return vanishing

    @cached_property
    def moment_rules(self) -> dict:
        """Integral -> value: the odd moments (0), the even ones from the definition
        <I^(n)>^-1 = T^-(n+1) int t^n / I dt, and int alpha_dot / I dt = oint d alpha / I =
        -T omega_g."""
        moments = {0: I0, 2: I2, 4: I4}
        rules = dict(self.odd_moments)
        for n, moment in moments.items():
            inverse = sp.Symbol("inverse_moment")
            definition = sp.Eq(1 / moment, T ** -(n + 1) * inverse)
            rules[_over_period(t**n / I_of(t))] = sp.solve(definition, inverse)[0]
        geometric = sp.Symbol("oint_dalpha_over_I")
        rules[_over_period(sp.Derivative(alpha_of(t), t) / I_of(t))] = sp.solve(
            sp.Eq(omega_g, -geometric / T), geometric
        )[0]
        return rules

    @cached_property
    def phi_bar_dot_expansion(self) -> sp.Expr:
        """phi_bar_dot = omega_g + L/I0 + T^2 L_ddot/(2 I2) + T^4 L_4/(24 I4) (rad/s), the last term
        the first one neglected (the T L_dot and T^3 L_3 terms vanish with the odd moments)."""
        averaged = self.period_average.xreplace(self.moment_rules)
        leftover = averaged.atoms(sp.Integral)
        if leftover:
            raise AssertionError(f"integrals without a moment: {leftover}")
        return sp.expand(averaged)

    @cached_property
    def phi_bar_dot_series(self) -> sp.Expr:
        """phi_bar_dot = omega_g + L/I0 + T^2 L_ddot / (2 I2), rad/s (paper, Methods; error
        O(T^4))."""
        return sp.series(self.phi_bar_dot_expansion, T, 0, 4).removeO()

    @cached_property
    def phi_bar_dot_leading(self) -> sp.Expr:
        """phi_bar_dot = omega_g + L/I0 (rad/s): the expansion at L_ddot = 0, the rotating-wave
        approximation."""
        return self.phi_bar_dot_series.subs(L_ddot, 0)

    # -- 2. averaged friction ----------------------------------------------------------------------

    @cached_property
    def viscous_friction_average(self) -> sp.Expr:
        """-eta phi_bar_dot (kg m^2/s^2): (1/T) int -eta phi_dot dt =
        -eta [phi(T/2) - phi(-T/2)] / T, and phi_bar_dot is that mean rate."""
        mean = sp.integrate(-eta * sp.Derivative(phi_of(t), t), (t, -T / 2, T / 2)) / T
        end = sp.solve(sp.Eq(phi_bar_dot, (phi_of(T / 2) - phi_of(-T / 2)) / T), phi_of(T / 2))[0]
        return sp.expand(mean.subs(phi_of(T / 2), end))

    @cached_property
    def sinusoid_alpha_dot(self) -> sp.Expr:
        """alpha_dot(t) = A sin(2 pi t / T) (kg m^2/s), the worked example: odd about its zeros."""
        return A * sp.sin(2 * sp.pi * t / T)

    @cached_property
    def sinusoid_crossings(self) -> list:
        """The times in a period where alpha_dot(t) = L, |L| < A (s)."""
        return sp.solve(sp.Eq(self.sinusoid_alpha_dot, L), t)

    @cached_property
    def sinusoid_sign_average(self) -> sp.Expr:
        """(1/T) int sgn(L - A sin(2 pi t/T)) dt = (2/pi) asin(L/A), exact for |L| < A
        (dimensionless); +1 for L >= A and -1 for L <= -A."""
        return _sign_average_by_crossings(self.sinusoid_alpha_dot, self.sinusoid_crossings)

    @cached_property
    def sinusoid_coulomb_average(self) -> sp.Expr:
        """(1/T) int -tau_C sgn(phi_dot) dt = -tau_C (2/pi) asin(L/A) (kg m^2/s^2), |L| < A;
        sgn(phi_dot) = sgn(L - alpha_dot) since I > 0."""
        return -tau_C * self.sinusoid_sign_average

    @cached_property
    def sinusoid_sign_series(self) -> sp.Expr:
        """The sinusoid's sign average through L^3: 2 L/(pi A) + L^3/(3 pi A^3) (no L^2 term)."""
        return sp.series(self.sinusoid_sign_average, L, 0, 4).removeO()

    @cached_property
    def sinusoid_amplitude(self) -> sp.Expr:
        """A = T |alpha_ddot| / (2 pi) (kg m^2/s): |d alpha_dot/dt| at the zeros of
        A sin(2 pi t/T)."""
        zeros = sp.solve(self.sinusoid_alpha_dot, t)
        rates = {sp.Abs(sp.diff(self.sinusoid_alpha_dot, t).subs(t, zero)) for zero in zeros}
        (rate,) = rates  # both zeros alike
        return sp.solve(sp.Eq(alpha_ddot, rate), A)[0]

    @cached_property
    def coulomb_coefficient(self) -> sp.Expr:
        """4 tau_C / (T |alpha_ddot|) (1/s): minus the slope in L of the averaged Coulomb torque."""
        linear = self.sinusoid_sign_series.coeff(L, 1)
        return sp.simplify(tau_C * linear.subs(A, self.sinusoid_amplitude))

    @cached_property
    def coulomb_friction_average(self) -> sp.Expr:
        """-4 tau_C L / (T |alpha_ddot|) (kg m^2/s^2): the averaged Coulomb torque to first order in
        L."""
        return -self.coulomb_coefficient * L

    @staticmethod
    def zero_symbols(n_zeros: int) -> tuple:
        """(|alpha_ddot(t_i)|, alpha_dddot(t_i)) symbols for the zeros t_1 < ... < t_n of alpha_dot;
        alpha_dot rises through odd-numbered zeros and falls through even-numbered ones."""
        rates = sp.symbols(f"alpha_ddot_1:{n_zeros + 1}", positive=True)
        jerks = sp.symbols(f"alpha_dddot_1:{n_zeros + 1}", real=True)
        return rates, jerks

    def sign_average_derivatives(self, n_zeros: int = 2) -> tuple:
        """(slope, curvature): the first and second L-derivatives at L = 0 of
        (1/T) int sgn(L - alpha_dot) dt, for an alpha_dot with ``n_zeros`` (even) simple zeros
        per period, in the symbols of :meth:`zero_symbols`.  The slope is (2/T) sum_i
        1/|alpha_ddot(t_i)|.

        The crossing times t_i(L) solve alpha_dot(t_i(L)) = L; sgn(L - alpha_dot) is -1 from a
        rising crossing to the next falling one and +1 elsewhere, so the average is
        1 - (2/T) sum_k (t_2k - t_2k-1); dt_i/dL follows by implicit differentiation."""
        if n_zeros < 2 or n_zeros % 2:
            raise ValueError(
                "a periodic alpha_dot with simple zeros has an even number of them per period"
            )
        rate = sp.Function("alpha_dot")
        crossings = [sp.Function(f"t_{i}")(L) for i in range(1, n_zeros + 1)]
        average = 1 - 2 * sum(crossings[k + 1] - crossings[k] for k in range(0, n_zeros, 2)) / T
        conditions = [rate(c) - L for c in crossings]
        first = sp.solve(
            [sp.diff(c, L) for c in conditions], [sp.diff(c, L) for c in crossings], dict=True
        )[0]
        second = sp.solve(
            [sp.diff(c, L, 2) for c in conditions], [sp.diff(c, L, 2) for c in crossings], dict=True
        )[0]
        rates, jerks = self.zero_symbols(n_zeros)
        at_zeros = {}
        for i, c in enumerate(crossings):
            direction = 1 if i % 2 == 0 else -1
            at_zeros[sp.Derivative(rate(c), (c, 2))] = jerks[i]
            at_zeros[sp.Derivative(rate(c), c)] = direction * rates[i]
        slope = sp.diff(average, L).subs(first).xreplace(at_zeros)
        curvature = sp.diff(average, L, 2).subs(second).subs(first).xreplace(at_zeros)
        return sp.simplify(slope), sp.simplify(curvature)

    @cached_property
    def odd_alpha_dot_third_derivative(self) -> sp.Expr:
        """alpha_dddot at a zero t_i about which alpha_dot is odd: 0.  With alpha_dot(t_i + s) =
        c_1 s + c_2 s^2 + c_3 s^3 + ..., oddness (p(s) + p(-s) = 0) forces c_2 = 0 and
        alpha_dddot(t_i) = 2 c_2."""
        s = sp.Symbol("s", real=True)
        c = sp.symbols("c_1:4", real=True)
        local = sum(c_k * s ** (k + 1) for k, c_k in enumerate(c))
        odd = sp.solve(sp.Poly(local + local.subs(s, -s), s).coeffs(), c, dict=True)[0]
        return sp.diff(local, s, 2).subs(s, 0).subs(odd)

    # -- 3. the averaged equations ----------------------------------------------------------------

    @cached_property
    def viscous_equations(self) -> tuple:
        """(phi_bar_dot, L_dot) as functions of (phi_bar, L) for viscous friction in the well:
        (omega_g + L/I0, -eta (omega_g + L/I0) - tau_g phi_bar), rad/s and kg m^2/s^2."""
        rate = self.phi_bar_dot_leading
        return rate, self.viscous_friction_average.subs(phi_bar_dot, rate) - tau_g * phi_bar

    @cached_property
    def coulomb_equations(self) -> tuple:
        """(phi_bar_dot, L_dot) for Coulomb friction in the well (paper Eq. 3):
        (omega_g + L/I0, -4 tau_C L / (T |alpha_ddot|) - tau_g phi_bar)."""
        return self.phi_bar_dot_leading, self.coulomb_friction_average - tau_g * phi_bar

    @staticmethod
    def _second_order(equations) -> sp.Eq:
        """Eq(I0 phi_bar'', ...): L from the phi_bar_dot equation, differentiated into the L_dot
        one."""
        rate, torque = (e.subs({phi_bar: phi_bar_of(t), L: L_of(t)}) for e in equations)
        momentum = sp.solve(sp.Eq(sp.Derivative(phi_bar_of(t), t), rate), L_of(t))[0]
        torque = torque.subs(L_of(t), momentum)
        return sp.Eq(
            I0 * sp.Derivative(phi_bar_of(t), (t, 2)),
            sp.expand(
                I0
                * sp.solve(
                    sp.Eq(sp.diff(momentum, t), torque), sp.Derivative(phi_bar_of(t), (t, 2))
                )[0]
            ),
        )

    @cached_property
    def viscous_second_order(self) -> sp.Eq:
        """<I^0> phi_bar'' = -eta phi_bar' - tau_g phi_bar (kg m^2/s^2): the geometric phase drops
        out."""
        return self._second_order(self.viscous_equations)

    @cached_property
    def coulomb_second_order(self) -> sp.Eq:
        """<I^0> phi_bar'' = -(4 tau_C <I^0> / (T |alpha_ddot|)) (phi_bar' - omega_g)
        - tau_g phi_bar (Eq. 2)."""
        return self._second_order(self.coulomb_equations)

    # -- 4. steady states, trajectories, cutoff, envelope ----------------------------------------

    @cached_property
    def coulomb_steady_state(self) -> dict:
        """{phi_bar: phi_ss, L: L_ss}: both Coulomb equations at rest, in the well."""
        (solution,) = sp.solve(self.coulomb_equations, [phi_bar, L], dict=True)
        return solution

    @property
    def phi_ss(self) -> sp.Expr:
        """Plateau 4 tau_C <I^0> omega_g / (tau_g T |alpha_ddot|) (rad), Eq. 4."""
        return self.coulomb_steady_state[phi_bar]

    @property
    def L_ss(self) -> sp.Expr:
        """L_ss = -<I^0> omega_g (kg m^2/s): opposite to the swimming direction."""
        return self.coulomb_steady_state[L]

    @cached_property
    def L_ss_over_phi_ss(self) -> sp.Expr:
        """L_ss / phi_ss = -tau_g T |alpha_ddot| / (4 tau_C) (kg m^2/s per rad), SI S7."""
        return sp.simplify(self.L_ss / self.phi_ss)

    @cached_property
    def gravity_torque_at_plateau(self) -> sp.Expr:
        """tau(phi_ss) = -tau_g phi_ss = -4 tau_C <I^0> omega_g / (T |alpha_ddot|) (kg m^2/s^2)."""
        return -tau_g * self.phi_ss

    @cached_property
    def coulomb_free_steady_state(self) -> dict:
        """{L: 0, phi_bar_dot: omega_g}: Coulomb friction without the well (tau_g = 0) stops L, not
        phi_bar."""
        rate, torque = (e.subs(tau_g, 0) for e in self.coulomb_equations)
        (momentum,) = sp.solve(torque, L)
        return {L: momentum, phi_bar_dot: rate.subs(L, momentum)}

    @cached_property
    def viscous_trajectory(self) -> tuple:
        """(phi_bar(t), L(t)) for viscous friction without the well from phi_bar(0) = phi_bar0,
        L(0) = 0: phi_bar0 + (<I^0> omega_g / eta)(1 - exp(-eta t / <I^0>)) and
        -<I^0> omega_g (1 - exp(-eta t / <I^0>))."""
        rate, torque = (
            e.subs(tau_g, 0).subs({phi_bar: phi_bar_of(t), L: L_of(t)})
            for e in self.viscous_equations
        )
        equations = [
            sp.Eq(sp.Derivative(phi_bar_of(t), t), rate),
            sp.Eq(sp.Derivative(L_of(t), t), torque),
        ]
        solution = sp.dsolve(
            equations, [phi_bar_of(t), L_of(t)], ics={phi_bar_of(0): phi_bar0, L_of(0): 0}
        )
        found = {s.lhs: s.rhs for s in solution}
        return found[phi_bar_of(t)], found[L_of(t)]

    @cached_property
    def viscous_displacement(self) -> sp.Expr:
        """phi_bar(oo) - phi_bar0 = <I^0> omega_g / eta (rad): viscous friction stops the
        swimmer."""
        return sp.simplify(sp.limit(self.viscous_trajectory[0], t, sp.oo) - phi_bar0)

    @cached_property
    def viscous_L_ss(self) -> sp.Expr:
        """L(oo) = -<I^0> omega_g (kg m^2/s)."""
        return sp.limit(self.viscous_trajectory[1], t, sp.oo)

    @cached_property
    def viscous_steady_state(self) -> dict:
        """{phi_bar: 0, L: -<I^0> omega_g}: viscous friction in the well, back at the bottom."""
        (solution,) = sp.solve(self.viscous_equations, [phi_bar, L], dict=True)
        return solution

    @cached_property
    def stick_torque(self) -> sp.Expr:
        """The torque dL/dt that holds phi_dot = 0 at a moment where L = alpha_dot (kg m^2/s^2):
        from I phi_dot = L - alpha_dot, d(I phi_dot)/dt = dL/dt - alpha_ddot, which stays zero
        (phi_dot = phi_ddot = 0) only if dL/dt = alpha_ddot(t) there (SI S7)."""
        phi_dot, phi_ddot = sp.Derivative(phi_of(t), t), sp.Derivative(phi_of(t), (t, 2))
        balance = sp.diff(I_of(t) * phi_dot - (L_of(t) - sp.Derivative(alpha_of(t), t)), t)
        held = balance.subs(phi_ddot, 0).subs(phi_dot, 0)
        return sp.solve(held, sp.Derivative(L_of(t), t))[0]

    @cached_property
    def stick_condition(self) -> sp.Rel:
        """|alpha_ddot| <= tau_C: static friction (at most tau_C, tau_g neglected) can supply the
        stick torque at a zero of alpha_dot (where L = alpha_dot for L ~ 0), so the body sticks
        there."""
        at_zero = {sp.Abs(sp.Derivative(alpha_of(t), (t, 2))): alpha_ddot}
        return sp.Le(sp.Abs(self.stick_torque).xreplace(at_zero), tau_C)

    @cached_property
    def cutoff_friction(self) -> sp.Expr:
        """tau_C0 = |alpha_ddot| (kg m^2/s^2): the friction at which the stick condition starts to
        hold."""
        return sp.solve(sp.Eq(self.stick_condition.lhs, self.stick_condition.rhs), tau_C)[0]

    @cached_property
    def characteristic_roots(self) -> list:
        """The two roots r of <I^0> r^2 + (4 tau_C <I^0>/(T |alpha_ddot|)) r + tau_g = 0 (1/s):
        phi_bar - phi_ss ~ exp(r t) for the linear averaged Coulomb equation."""
        equation = self.coulomb_second_order
        homogeneous = (equation.lhs - equation.rhs).subs(omega_g, 0)
        r = sp.Symbol("r")
        polynomial = sp.expand(
            sp.simplify(homogeneous.subs(phi_bar_of(t), sp.exp(r * t)).doit() / sp.exp(r * t))
        )
        return sp.solve(polynomial, r)

    @cached_property
    def envelope_angular_frequency_squared(self) -> sp.Expr:
        """omega_env^2 = tau_g/<I^0> - (2 tau_C/(T |alpha_ddot|))^2 (1/s^2): minus the square of
        half the roots' difference (positive when the envelope oscillates)."""
        r_1, r_2 = self.characteristic_roots
        return sp.expand(-(((r_1 - r_2) / 2) ** 2))

    @cached_property
    def envelope_period_with_friction(self) -> sp.Expr:
        """2 pi / omega_env (s), underdamped."""
        return 2 * sp.pi / sp.sqrt(self.envelope_angular_frequency_squared)

    @cached_property
    def envelope_period(self) -> sp.Expr:
        """T_env = 2 pi sqrt(<I^0> / tau_g) (s): the envelope period as tau_C -> 0 (SI S5)."""
        return sp.limit(self.envelope_period_with_friction, tau_C, 0)

    @cached_property
    def paper_robot(self) -> dict:
        """The paper robot's values (SI S3-S5, S7): <I^0> = m_s R^2 (with theta_v = 0,
        I_track = m_track R^2), tau_g = m_s g R sin(theta_g),
        |alpha_ddot| = 2 m_h R^2 |theta_h_ddot|."""
        return {
            I0: m_s * R**2,
            tau_g: m_s * g * R * sp.sin(theta_g),
            alpha_ddot: 2 * m_h * R**2 * theta_h_ddot,
        }

    @cached_property
    def sin_theta_g_from_envelope(self) -> sp.Expr:
        """sin(theta_g) = (R/g) (2 pi / T_env)^2: the small-friction envelope period solved for the
        tilt."""
        sine = sp.Symbol("sin_theta_g", positive=True)
        period = self.envelope_period.subs(self.paper_robot).subs(sp.sin(theta_g), sine)
        return sp.solve(sp.Eq(T_env, period), sine)[0]

    @cached_property
    def theta_g_from_envelope(self) -> sp.Expr:
        """theta_g ~ (R/g) (2 pi / T_env)^2 (rad): asin to first order in its (small) argument."""
        x = sp.Symbol("x")
        small_angle = sp.series(sp.asin(x), x, 0, 2).removeO()
        return small_angle.subs(x, self.sin_theta_g_from_envelope)

    @cached_property
    def null_gait_damping(self) -> sp.Expr:
        """4 tau_C <I^0> / (T |alpha_ddot|) for the paper robot:
        2 tau_C m_s / (T m_h |theta_h_ddot|) (kg m^2/s), the coefficient of phi_bar_dot in SI S5's
        envelope equation."""
        return sp.simplify((self.coulomb_coefficient * I0).subs(self.paper_robot))
