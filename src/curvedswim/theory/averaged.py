"""The averaged (rotating-wave) theory evaluated for a layout, a gait and an environment.

Over one period T of a periodic gait, with a(t) = A(s) . s_dot (alpha_dot where A is
exact) and I(t) = I(s(t)):

    omega_g = -(1/T) int a / I dt                     the force-free swimming rate (rad/s)
    <I^0>^-1 = (1/T) int 1 / I dt                     <I^2>^-1 = T^-3 int t^2 / I dt
    phi_bar_dot = omega_g + L / <I^0>  (+ T^2 L_ddot / (2 <I^2>))
    dL/dt = F(L) + tau_potential(phi_bar),            F(L) = (1/T) int f((L - a) / I) dt

F is the friction law f averaged over a period with L held: exact (by quadrature,
or by the crossing times of a = L for a sharp Coulomb law) for any law and any
gait.  Linearised for a sharp law it is -(2 tau_C / T) sum_i 1/|a_dot(t_i)| L over
the zeros t_i of a, which is the paper's -4 tau_C L / (T |alpha_ddot|) for two
equal zeros.  The paper's closed forms (plateau, L_ss, ratio, cutoff, envelope)
are derived by :class:`curvedswim.model.symbolic.RotatingWave` and evaluated from the NumPy module
``curvedswim.theory.generated_rotating_wave`` that ``derivations/rotating_wave.py`` generates from
them (SymPy runs only when deriving); the "general" plateau solves
F(L_ss) + tau_potential(phi) = 0 with the averaged law itself.  The gravity law "layout"
enters averaged over the period (:mod:`curvedswim.theory.well`): a well of
tau_g = g sin(theta_g) |<M>| centred at phi = -atan2(<M_y>, <M_x>), the plateaus measured
from that centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from ..dynamics.environment import GRAVITY_LAWS, Environment, GravityWell
from ..gaits import Sequence
from ..errors import CurvedswimError

__all__ = ["Assumption", "Theory", "TheoryError", "AveragedTrajectory"]

SAMPLES = 8192  # per period: the periodic trapezoid rule is spectrally accurate for smooth gaits
LINEAR_REGIME = (
    0.05  # tau_C / |alpha_ddot| below which the paper's linearisation is expected to hold
)
# A zero of a = alpha_dot where |a_dot| is below SIMPLE_ZERO of the largest |a_dot| over the period
# is not simple.  Near a zero a = r tau + a'' tau^2 / 2 with |a''| <~ max|a_dot| w (w = 2 pi / T),
# so the crossing of a = L moves linearly with L only while
# |L| << r^2 / |a''| ~ (r / max|a_dot|)^2 max|a|: at r = 1e-4 max|a_dot| that is 1e-8 of the gait's
# momentum, below any plateau worth a formula.
SIMPLE_ZERO = 1e-4
# omega_g is a mean of -a/I over the period; below ROUNDING of the mean of |a/I| it is rounding
# error of the quadrature (~ 1e-16 sqrt(SAMPLES) relative) and is reported as 0: the gait has no
# geometric phase
ROUNDING = 1e-12


@lru_cache(maxsize=16)
def _terms_function(numeric, n: int, samples: int):
    """(s; s_dot; s_ddot) (3n x samples) -> (I; a; a_dot) (3 x samples): the model's three
    functions as one SX Function mapped over the samples (one call, shared subexpressions).
    """
    import casadi as ca

    x = ca.SX.sym("x", 3 * n)
    s, s_dot, s_ddot = x[:n], x[n : 2 * n], x[2 * n :]
    terms = ca.vertcat(
        numeric.inertia_zz(s),
        numeric.internal_momentum(s, s_dot),
        numeric.internal_momentum_rate(s, s_dot, s_ddot),
    )
    return ca.Function("theory_gait_terms", [x], [terms]).map(samples)


def _gait_terms(numeric, gait, t: np.ndarray) -> tuple:
    """I, a and a_dot (arrays of shape t.shape) of ``gait`` at the times t: one call of CasADi's
    virtual machine on all of them (~2 ms at 8192 points; three calls on NumPy arrays took
    ~25 ms, most of it CasADi reading the arrays, which it reads ~10x faster from a list).
    """
    import casadi as ca

    stacked = np.vstack(gait(t)[:3])  # (3n, N)
    arguments = ca.DM(ca.Sparsity.dense(*stacked.shape), stacked.ravel(order="F").tolist())
    values = np.asarray(_terms_function(numeric, len(stacked) // 3, t.size)(arguments))
    return values[0].copy(), values[1].copy(), values[2].copy()


class TheoryError(CurvedswimError):
    """A gait or environment the averaged theory cannot describe."""


@dataclass(frozen=True)
class Assumption:
    """One assumption of the averaged theory, whether it holds here, and a sentence why."""

    name: str
    holds: bool
    detail: str


@dataclass
class AveragedTrajectory:
    """The averaged model's (phi_bar, L) at times t (s), arrays of shape (N,)."""

    t: np.ndarray
    phi_bar: np.ndarray
    L: np.ndarray
    steps: int  # right-hand-side evaluations of the ODE solver


class Theory:
    """Averaged theory for one periodic gait and environment on a numeric model.

    Results are cached properties in SI units; ``summary()`` gives them as a dict
    (the keys of ``curvedswim theory --json``) and ``assumptions()`` says which of the
    theory's assumptions hold; a number the theory cannot give is NaN (null in JSON).

    Parameters
    ----------
    numeric : NumericModel
        The body (``Swimmer.numeric`` of a rotation_z layout).
    gait : Gait
        A periodic gait (not a Sequence) of the layout's shape variables.
    environment : Environment
        Friction and the gravity well.
    samples : int
        Points per period of the quadratures.

    Examples
    --------
    >>> from curvedswim import Scenario, Swimmer
    >>> swimmer, scenario = Swimmer.from_layout("paper2022"), Scenario()
    >>> theory = swimmer.theory(scenario.build_gait(swimmer.layout), scenario)
    >>> round(theory.L_ss / (-theory.I0 * theory.omega_g), 12)
    1.0
    """

    def __init__(self, numeric, gait, environment: Environment, samples: int = SAMPLES):
        if isinstance(gait, Sequence):
            raise TheoryError("the averaged theory needs a periodic gait, not a Sequence")
        numeric.check_path(gait)  # LayoutError: I or A not finite somewhere on the gait's path
        self.numeric, self.gait, self.environment = numeric, gait, environment
        self.period = float(gait.period)
        self.samples = int(samples)
        self.t = np.arange(self.samples) * (self.period / self.samples)  # one period, periodic grid
        # I(t) (kg m^2), a(t) (kg m^2/s) and a_dot(t) (kg m^2/s^2) on the grid
        self.inertia, self.momentum, self.momentum_rate = _gait_terms(numeric, gait, self.t)
        self.sharp_tau_c, self.smooth = (
            environment.split()
        )  # the part with stick-slip, and the rest
        friction = environment.friction
        self.tau_c = 0.0 if friction is None else friction.coulomb_torque()  # the paper's tau_C
        self.potential = environment.potential
        if self.potential is not None and self.potential.needs_mass_moment:
            from .well import averaged_well

            self.potential = averaged_well(numeric, gait, self.t, self.potential)

    # -- the gait's averages -------------------------------------------------------------

    @cached_property
    def omega_g(self) -> float:
        """-(1/T) int a / I dt: the geometric phase per unit time (rad/s); exactly 0 when it is
        within rounding of 0 (a null gait, whose loop encloses no area).
        """
        rate = -self.momentum / self.inertia
        omega_g = float(np.mean(rate))
        return 0.0 if abs(omega_g) <= ROUNDING * float(np.mean(np.abs(rate))) else omega_g

    @property
    def geometric(self) -> bool:
        """Whether the gait has a geometric phase (omega_g != 0): without one L_ss = 0 and
        phi_ss = 0, and -phi_ss / L_ss is 0 / 0.
        """
        return self.omega_g != 0.0

    @cached_property
    def I0(self) -> float:
        """<I^0> = 1 / mean(1/I) (kg m^2)."""
        return float(1.0 / np.mean(1.0 / self.inertia))

    @cached_property
    def I2(self) -> float:
        """<I^2> with <I^2>^-1 = T^-3 int_{-T/2}^{T/2} t^2 / I dt, t from the gait's t = 0 (kg m^2).
        t^2 is not periodic, so this one is adaptive quadrature, not the periodic grid.
        """
        from scipy.integrate import quad  # here: only <I^2> needs it

        def weighted(time):
            return time * time / float(self.numeric.inertia_zz(self.gait(time)[0]))

        half = self.period / 2
        return float(
            self.period**3 / quad(weighted, -half, half, limit=200, epsabs=0, epsrel=1e-13)[0]
        )

    @cached_property
    def zeros(self) -> list[tuple[float, float]]:
        """[(t_i, a_dot(t_i))]: the times in [0, T) where a = 0 and the rate there (kg m^2/s^2)."""
        return self._crossings(0.0)

    def _crossings(self, level: float) -> list[tuple[float, float]]:
        """Times where a(t) = level on one period, refined on the gait, with a_dot there."""
        from scipy.optimize import brentq  # here: importing scipy.optimize takes ~0.4 s

        values = self.momentum - level
        following = np.roll(values, -1)
        found = []
        for j in np.flatnonzero(np.sign(values) != np.sign(following)):
            if values[j] == 0.0:
                found.append(self.t[j])
                continue
            start = self.t[j]
            end = start + self.period / self.samples
            found.append(
                brentq(lambda time: self._momentum_at(time) - level, start, end, xtol=1e-14)
            )
        rates = [float(self._momentum_rate_at(time)) for time in found]
        return [(float(time) % self.period, rate) for time, rate in zip(found, rates)]

    def _momentum_at(self, time):
        s, s_dot, _ = self.gait(float(time))
        return float(self.numeric.internal_momentum(s, s_dot))

    def _momentum_rate_at(self, time):
        s, s_dot, s_ddot = self.gait(float(time))
        return float(self.numeric.internal_momentum_rate(s, s_dot, s_ddot))

    @cached_property
    def alpha_ddot(self) -> float:
        """|alpha_ddot| at the zeros of a, as the paper uses it: the value that makes the
        linearised sharp law -4 tau_C L / (T |alpha_ddot|), i.e. 2 / sum_i 1/|a_dot(t_i)|
        (the common value when the two zeros are alike).
        """
        if not self.zeros:
            return math.inf
        if not self._simple_zeros:  # a double zero (or a wobble): no linear law
            return 0.0
        return 2.0 / sum(1.0 / abs(rate) for _, rate in self.zeros)

    @cached_property
    def _simple_zeros(self) -> bool:
        """Whether every zero of a has |a_dot| above SIMPLE_ZERO of the largest |a_dot| over the
        period (the gait's own scale, A w for a sinusoid a = A cos(w t)).
        """
        return all(
            abs(rate) > SIMPLE_ZERO * np.abs(self.momentum_rate).max() for _, rate in self.zeros
        )

    @cached_property
    def _linear_to_plateau(self) -> tuple[bool, str]:
        """(holds, why): whether the linearised law -4 tau_C L / (T |alpha_ddot|) can hold from
        L = 0 to L_ss, as the paper's plateau needs.

        For a sharp law F(L) = -tau_C (1/T) int sgn(L - a) dt; raising L shifts each crossing
        of a = L by L / a_dot(t_i), which is what the linear law adds up.  That needs (i) the
        same number of crossings at L_ss as at 0 (none born or lost in between: a gait whose a
        wobbles about 0 with an amplitude below |L_ss| has many zeros and few crossings), and
        (ii) a linearised mean sign (2/T) sum_i |L_ss| / |a_dot(t_i)| = 4 |L_ss| / (T |alpha_ddot|)
        of at most 1: the mean of a sign cannot exceed 1, so |F| <= tau_C and |phi_ss| <= tau_C /
        tau_g whatever the law; a formula beyond that bound is outside its validity.
        """
        if not 0 < self.alpha_ddot < math.inf:
            return False, "no simple zeros of alpha_dot"
        crossings = len(self._crossings(self.L_ss)) if self.geometric else len(self.zeros)
        if crossings != len(self.zeros):
            return False, (
                f"a = L_ss = {self.L_ss:.3g} kg m^2/s is crossed {crossings} times per period but "
                f"a = 0 {len(self.zeros)} times: the crossings do not move linearly with L up to "
                "L_ss"
            )
        mean_sign = 4 * abs(self.L_ss) / (self.period * self.alpha_ddot)
        detail = (
            f"4 |L_ss| / (T |alpha_ddot|) = {mean_sign:.3g}, the linearised mean of sgn(L_ss - a)"
        )
        if mean_sign > 1:
            return False, detail + (
                " exceeds 1: |alpha_ddot| is too small for the plateau's L_ss and the paper's "
                "phi_ss would pass the bound tau_C / tau_g; use phi_ss_general"
            )
        return True, detail + " (<= 1)"

    # -- averaged friction ----------------------------------------------------------------

    def averaged_friction(self, L) -> np.ndarray:
        """F(L) = (1/T) int f((L - a(t)) / I(t)) dt, the environment's friction averaged.

        Parameters
        ----------
        L : float or array_like
            The angular momentum about z (kg m^2/s), a number or an array of shape (N,).

        Returns
        -------
        numpy.ndarray
            Shape (N,) (a number: (1,)): F at each L (kg m^2/s^2).
        """
        L = np.atleast_1d(np.asarray(L, dtype=float))
        sharp = (
            np.array([-self.sharp_tau_c * self._mean_sign(level) for level in L])
            if self.sharp_tau_c
            else 0.0
        )
        return sharp + self._smooth_friction(L)

    def _smooth_friction(self, L: np.ndarray) -> np.ndarray:
        """The smooth laws' part of F(L), by the periodic trapezoid rule."""
        if self.smooth.friction is None:
            return np.zeros_like(L)
        phi_dot = (L[:, None] - self.momentum[None, :]) / self.inertia[None, :]
        return self.smooth.friction.numpy(phi_dot).mean(axis=1)

    def _tabulated_friction(self, levels: np.ndarray) -> np.ndarray:
        """F on many levels at once, for the averaged ODE's table: the sharp part from the
        time a spends below each level with a linear between samples (error ~ (T/N)^2).
        """
        a, following = self.momentum, np.roll(self.momentum, -1)
        low, high = np.minimum(a, following), np.maximum(a, following)
        span = np.where(high > low, high - low, 1.0)
        sharp = np.zeros_like(levels)
        if self.sharp_tau_c:
            for chunk in np.array_split(np.arange(len(levels)), max(1, len(levels) // 64)):
                below = np.clip((levels[chunk, None] - low[None, :]) / span[None, :], 0.0, 1.0)
                below = np.where(
                    high > low, below, (levels[chunk, None] > low[None, :]).astype(float)
                )
                sharp[chunk] = -self.sharp_tau_c * (2 * below.mean(axis=1) - 1)
        return sharp + self._smooth_friction(levels)

    def _mean_sign(self, level: float) -> float:
        """(1/T) int sgn(level - a(t)) dt, exactly: from the crossing times of a = level."""
        crossings = sorted(time for time, _ in self._crossings(level))
        if not crossings:
            return 1.0 if level > self.momentum.mean() else -1.0
        edges = np.array(crossings + [crossings[0] + self.period])
        middles = (edges[:-1] + edges[1:]) / 2
        signs = np.sign(level - np.array([self._momentum_at(time) for time in middles]))
        return float(np.sum(signs * np.diff(edges)) / self.period)

    @cached_property
    def friction_slope(self) -> float:
        """dF/dL at L = 0 (1/s): for a sharp law the exact linearisation
        -(2 tau_C / T) sum_i 1/|a_dot(t_i)|, plus the smooth laws' slope by quadrature.
        """
        # a zero where a_dot = 0 too (a stroke that rests) makes the sharp slope infinite
        sharp = (
            -2.0
            * self.sharp_tau_c
            / self.period
            * sum(1.0 / abs(rate) if rate else math.inf for _, rate in self.zeros)
            if self.sharp_tau_c
            else 0.0
        )
        step = 1e-7 * max(np.abs(self.momentum).max(), 1e-12)
        smooth = self._smooth_friction(np.array([-step, step]))
        return float(sharp + (smooth[1] - smooth[0]) / (2 * step))

    # -- predictions ----------------------------------------------------------------------

    @property
    def tau_g(self) -> float:
        """The well's tau_g (kg m^2/s^2): m_s g R sin(theta_g), or g sin(theta_g) |<M>| for
        the law "layout"; 0 without a well.
        """
        return self.potential.tau_g if self.potential is not None else 0.0

    @property
    def well_centre(self) -> float:
        """Where the averaged well is centred (rad): -psi for the law "layout", else 0 (the
        plateaus phi_ss and phi_ss_general are measured from it).
        """
        return float(self.potential.phi_well) if self._layout_well else 0.0

    @property
    def _layout_well(self) -> bool:
        return self.potential is not None and not isinstance(self.potential, GravityWell)

    def _formula(self, name: str) -> float:
        """A closed form of the symbolic RotatingWave, evaluated with this gait's numbers: the
        NumPy code derivations/rotating_wave.py generates from it (no SymPy at run time).
        """
        from . import generated_rotating_wave as closed_forms

        arguments = closed_forms.ARGUMENTS[name]
        values = {
            "T": self.period,
            "tau_C": self.tau_c,
            "tau_g": self.tau_g,
            "I0": self.I0,
            "omega_g": self.omega_g,
            "alpha_ddot": self.alpha_ddot,
        }
        if any(values[symbol] == 0 for symbol in ("tau_g", "tau_C") if symbol in arguments):
            return math.nan  # no well, or no Coulomb friction: the formula does not apply
        if "alpha_ddot" in arguments and not 0 < self.alpha_ddot < math.inf:
            return math.nan  # a_dot vanishes at a zero of a (not simple), or a has no zeros
        # + 0.0: a product with omega_g = 0 is 0, as SymPy's exact zero was, not -0.0
        return float(getattr(closed_forms, name)(*(values[symbol] for symbol in arguments))) + 0.0

    @cached_property
    def L_ss(self) -> float:
        """-<I^0> omega_g (kg m^2/s): where phi_bar stops moving."""
        return self._formula("L_ss")

    @cached_property
    def phi_ss(self) -> float:
        """The paper's plateau 4 tau_C <I^0> omega_g / (tau_g T |alpha_ddot|) (rad); NaN where
        its linearised law does not reach L_ss (see the assumption "linear law up to L_ss").
        """
        if not self._linear_to_plateau[0]:
            return math.nan
        return self._formula("phi_ss") + self.well_centre

    @cached_property
    def phi_ss_general(self) -> float:
        """The plateau of the averaged law itself: F(L_ss) + tau_potential(phi) = 0 (rad)."""
        if not self.tau_g:
            return math.nan
        torque = float(self.averaged_friction(self.L_ss)[0])
        # the well's own inverse: the linear well's ratio, asin for a sine well (NaN beyond it)
        return GRAVITY_LAWS[self.potential.law].offset_of(torque / self.tau_g) + self.well_centre

    @cached_property
    def ratio(self) -> float:
        """-phi_ss / L_ss = 4 tau_C / (T |alpha_ddot| tau_g) (rad s / (kg m^2)); NaN where phi_ss
        is, and for a gait without geometric phase (0 / 0).
        """
        if not (self.geometric and self._linear_to_plateau[0]):
            return math.nan
        return -1.0 / self._formula("L_ss_over_phi_ss")

    @property
    def ratio_general(self) -> float:
        """-phi_ss_general / L_ss (rad s / (kg m^2)); NaN without geometric phase (L_ss = 0)."""
        if not self.geometric:
            return math.nan
        return -(self.phi_ss_general - self.well_centre) / self.L_ss

    @cached_property
    def tau_c_cutoff(self) -> float:
        """tau_C0 = |alpha_ddot| (kg m^2/s^2): above it the body can stick at a zero of a."""
        return self._formula("cutoff_friction")

    @cached_property
    def envelope_period(self) -> float:
        """2 pi sqrt(<I^0> / tau_g) (s): the small-friction period of phi_bar in the well."""
        return self._formula("envelope_period")

    def assumptions(self) -> list[Assumption]:
        """Which assumptions of the paper's first-order theory hold here.

        Returns
        -------
        list of Assumption
            One per assumption that applies to this gait and environment: its name, whether it
            holds, and a sentence why (with the numbers, SI units).
        """
        notes = []
        if self.tau_c:
            ratio = self.tau_c / self.alpha_ddot if self.alpha_ddot > 0 else math.inf
            notes.append(
                Assumption(
                    "linear friction regime",
                    ratio <= LINEAR_REGIME,
                    f"tau_C/|alpha_ddot| = {ratio:.3g}: "
                    + ("inside" if ratio <= LINEAR_REGIME else "outside")
                    + f" the linear regime (<= {LINEAR_REGIME:g}); "
                    + (
                        "the body can stick (>= 1)"
                        if ratio >= 1
                        else "it never sticks at a zero of a (< 1)"
                    ),
                )
            )
        count = len(self.zeros)
        rates = [abs(rate) for _, rate in self.zeros]
        alike = count == 2 and math.isclose(rates[0], rates[1], rel_tol=1e-6)
        simple = bool(rates) and self._simple_zeros
        notes.append(
            Assumption(
                "two alike simple zeros of alpha_dot",
                alike,
                f"{count} zeros per period with |alpha_ddot| = "
                + ", ".join(f"{r:.4g}" for r in rates)
                + (
                    ""
                    if alike
                    else "; |alpha_ddot| here is 2 / sum 1/|alpha_ddot_i|, the value "
                    "that keeps the linearised law exact"
                    if simple
                    else "; a zero is not simple: the law is not linear in L, use phi_ss_general"
                ),
            )
        )
        mirrored = np.allclose(self.inertia, np.roll(self.inertia[::-1], 1), rtol=1e-9, atol=0)
        notes.append(
            Assumption(
                "I(t) symmetric about t = 0",
                mirrored,
                "odd moments vanish"
                if mirrored
                else "odd moments do not vanish: <I^2> is approximate",
            )
        )
        if self.smooth.friction is not None:
            notes.append(
                Assumption(
                    "sharp Coulomb law",
                    False,
                    f"the law is {type(self.environment.friction).__name__}: the paper's formula "
                    "assumes sgn; phi_ss_general averages this law itself",
                )
            )
        notes.append(
            Assumption(
                "geometric phase",
                self.geometric,
                f"omega_g = {self.omega_g:.4g} rad/s"
                if self.geometric
                else "omega_g = 0 (a null gait: its loop encloses no area): L_ss = 0 and the "
                "paper's phi_ss = 0; the ratio -phi_ss / L_ss is 0 / 0, undefined (the linear "
                "law's slope is friction_slope); <I0> and the envelope period still hold",
            )
        )
        holds, detail = self._linear_to_plateau
        notes.append(Assumption("linear law up to L_ss", holds, detail))
        if self._layout_well:
            well = self.potential
            notes.append(
                Assumption(
                    "layout well averaged",
                    well.swing < 1,
                    "the gravity law layout's well enters averaged over a period: tau_g = "
                    f"g sin(theta_g) |<M>| = {well.tau_g:.4g} kg m^2/s^2 with <M> = "
                    f"({well.mean_moment[0]:.4g}, {well.mean_moment[1]:.4g}) kg m, centred at "
                    f"phi = {well.phi_well:.3g} rad; M swings by {well.swing:.3g} of |<M>| over "
                    "a cycle, which averages out at first order while it is below 1 (else the "
                    "well's mean does not dominate it)",
                )
            )
        return notes

    def summary(self) -> dict:
        """The results as a dict (the keys of ``curvedswim theory --json``).

        Returns
        -------
        dict
            Name -> float in SI units (omega_g rad/s, phase_per_cycle rad, period s, I0 and I2
            kg m^2, alpha_ddot, tau_c, tau_g and tau_c_cutoff kg m^2/s^2, well_centre, phi_ss
            and phi_ss_general rad, L_ss kg m^2/s, ratio rad s/(kg m^2), envelope_period s,
            friction_slope 1/s; NaN where the theory gives no number),
            ``alpha_ddot_at_zeros`` a list of floats (kg m^2/s^2), and ``assumptions`` a list of
            {name, holds, detail}.
        """
        zero_rates = [abs(rate) for _, rate in self.zeros]
        return {
            "omega_g": self.omega_g,
            "phase_per_cycle": self.omega_g * self.period,
            "period": self.period,
            "I0": self.I0,
            "I2": self.I2,
            "alpha_ddot": self.alpha_ddot,
            "alpha_ddot_at_zeros": zero_rates,
            "tau_c": self.tau_c,
            "tau_g": self.tau_g,
            "well_centre": self.well_centre,
            "initial_velocity": self.omega_g,
            "phi_ss": self.phi_ss,
            "phi_ss_general": self.phi_ss_general,
            "L_ss": self.L_ss,
            "ratio": self.ratio,
            "ratio_general": self.ratio_general,
            "tau_c_cutoff": self.tau_c_cutoff,
            "envelope_period": self.envelope_period,
            "friction_slope": self.friction_slope,
            "assumptions": [
                {"name": a.name, "holds": a.holds, "detail": a.detail} for a in self.assumptions()
            ],
        }

    def comparison_lines(self, averaged) -> dict:
        """The theory's curves to draw beside a simulation (``Trajectory.plot``'s phi_lines and
        L_lines).

        Parameters
        ----------
        averaged : AveragedTrajectory
            What :meth:`averaged_trajectory` returns.

        Returns
        -------
        dict
            ``phi_lines``: (label, t (N,) s or None, value (N,) or float, rad) of the averaged
            model's phi_bar(t) and the predicted plateaus that are numbers; ``L_lines``: the
            same of its L(t) and L_ss (kg m^2/s).  A line with t None is horizontal.
        """
        phi_lines = [
            (r"averaged model $\bar\phi(t)$", averaged.t, averaged.phi_bar),
            (r"paper's $\phi_{ss}$", None, self.phi_ss),
            (r"general $\phi_{ss}$", None, self.phi_ss_general),
        ]
        L_lines = [
            ("averaged model $L(t)$", averaged.t, averaged.L),
            (r"$L_{ss} = -\langle I^0\rangle\omega_g$", None, self.L_ss),
        ]
        return {
            "phi_lines": [line for line in phi_lines if np.all(np.isfinite(line[2]))],
            "L_lines": L_lines,
        }

    # -- the averaged model as an ODE ---------------------------------------------------------

    def averaged_start(self, phi0: float = 0.0) -> float:
        """phi_bar(0) for a run that starts at phi(0) = phi0 at the gait's t = 0.

        It is phi0 minus the zero-mean periodic part of the force-free motion at t = 0 (the
        initial-phase transform).

        Parameters
        ----------
        phi0 : float, optional
            The body's heading phi(0) (rad).

        Returns
        -------
        float
            phi_bar(0) (rad).
        """
        wobble = np.cumsum(-self.momentum / self.inertia - self.omega_g) * (
            self.period / self.samples
        )
        wobble = np.concatenate([[0.0], wobble[:-1]])  # int_0^t (-a/I - omega_g), on the grid
        return float(phi0 + np.mean(wobble))

    def averaged_trajectory(
        self,
        t_end: float,
        phi_bar0: float = 0.0,
        L0: float = 0.0,
        points: int = 400,
        table: int = 41,
        second_order: bool = False,
    ) -> AveragedTrajectory:
        """Integrate phi_bar_dot = omega_g + L / <I^0>, dL/dt = F(L) + tau_potential(phi_bar)
        from t = 0 to t_end (s) with CVODES (Adams, rtol 1e-9), whose steps span many periods.

        second_order adds the paper's T^2 L_ddot / (2 <I^2>) to phi_bar_dot, with L_ddot
        from the model itself.  phi_bar is the average over the period centred at t (a
        cycle average over [t - T, t] of a simulation compares with phi_bar(t - T/2)).
        F is tabulated once on ``table`` levels of L around 0 and L_ss and interpolated by
        a cubic B-spline; beyond the table it continues with the slope at its ends.

        Parameters
        ----------
        t_end : float
            The end of the run (s).
        phi_bar0 : float, optional
            phi_bar(0) (rad); :meth:`averaged_start` gives it for a run that starts at phi0.
        L0 : float, optional
            L(0) (kg m^2/s).
        points : int, optional
            N, the number of samples returned, evenly spaced from 0 to t_end.
        table : int, optional
            The number of levels of L on which F(L) is tabulated.
        second_order : bool, optional
            Add the paper's second-order term T^2 L_ddot / (2 <I^2>) to phi_bar_dot.

        Returns
        -------
        AveragedTrajectory
            t (s), phi_bar (rad) and L (kg m^2/s), each of shape (N,), and the solver's count
            of right-hand-side evaluations.
        """
        import casadi as ca

        # the table spans L0, L_ss and the gait's momentum; for a gait that holds its shape (a = 0,
        # L_ss = 0) started at rest, the momentum of turning at 1e-6 rad/s keeps its levels apart
        reach = 2 * max(abs(L0), abs(self.L_ss), 1e-3 * np.abs(self.momentum).max(), 1e-6 * self.I0)
        levels = np.linspace(-reach, reach, table)
        values = self._tabulated_friction(levels)
        friction = ca.interpolant("averaged_friction", "bspline", [levels], values)
        slopes = np.gradient(values, levels)[[0, -1]]
        phi_bar, L = ca.MX.sym("phi_bar"), ca.MX.sym("L")
        state = ca.vertcat(phi_bar, L)
        inside = ca.fmin(ca.fmax(L, -reach), reach)
        torque = (
            friction(inside)
            + ca.if_else(L > reach, slopes[1] * (L - reach), 0)
            + ca.if_else(L < -reach, slopes[0] * (L + reach), 0)
        )
        friction_torque = torque
        if self.potential is not None:
            torque = torque + self.potential.torque(phi_bar)
        phi_bar_dot = self.omega_g + L / self.I0
        if (
            second_order
        ):  # phi_bar_dot = w + L/I0 + c L_ddot, L_ddot = F'(L) L_dot + d(tau_pot)/dphi phi_bar_dot
            c = self.period**2 / (2 * self.I2)
            L_dot_slope = ca.jacobian(friction_torque, L) * torque
            well = ca.jacobian(torque - friction_torque, phi_bar)
            phi_bar_dot = (phi_bar_dot + c * L_dot_slope) / (1 - c * well)
        times = np.linspace(0.0, t_end, points)
        integrator = ca.integrator(
            "averaged",
            "cvodes",
            {"x": state, "ode": ca.vertcat(phi_bar_dot, torque)},
            0.0,
            times[1:],
            {"reltol": 1e-9, "abstol": 1e-13, "linear_multistep_method": "adams"},
        )
        try:
            result = np.asarray(integrator(x0=[phi_bar0, L0])["xf"])
        except RuntimeError as failure:
            raise TheoryError(f"the averaged ODE failed: {failure}") from None
        samples = np.column_stack([[phi_bar0, L0], result])
        return AveragedTrajectory(
            times, samples[0], samples[1], int(integrator.stats().get("nsteps", 0) or 0)
        )
