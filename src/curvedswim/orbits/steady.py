"""Steady states found directly: the periodic orbit of the period map.

A steady state of the body under a periodic gait of period T is a periodic orbit of

    phi_dot = (L - a(t)) / I(t),        dL/dt = tau_friction(phi_dot) + tau_potential(phi).

The period map P takes (phi, L) at t = 0 to (phi, L) at t = T (with the quadratures
Phi = int phi dt and Lambda = int L dt over the period riding along).  In a well
(tau_g != 0) the orbit is a fixed point, P(phi, L) = (phi, L); without one nothing depends
on phi, L alone is periodic, P_L(phi, L) = L, and phi advances by the same drift every
cycle.  Then

    phi_ss = Phi(T) / T,    L_ss = Lambda(T) / T        (the exact cycle averages),

and the eigenvalues of dP at the orbit are its Floquet multipliers: the orbit attracts
when every |multiplier| < 1, and the largest modulus is the factor by which a transient
near the plateau shrinks per cycle.  (Without a well, phi's translation has multiplier 1
exactly; it is left out of the multipliers reported.)

:func:`periodic_orbit` solves P(z) = z by Newton's method on the map of
:mod:`curvedswim.orbits.period_map`.  With smooth laws that is a fold of the fixed-step scheme (RK4
by default, dt <= 0.01 s, which gives phi_ss to better than 1e-8 rad), its Jacobian by
CasADi's algorithmic differentiation through the fold; with sharp Coulomb friction the
event-located stick-slip scheme, only piecewise smooth, its Jacobian by central differences.
The Jacobian is reused while chord steps converge fast and evaluated once more near the
orbit.  Newton starts from the averaged theory's prediction; where it fails, a few periods
of simulation from there give it a second start.  Where there is no attracting orbit (a
well without dissipation, no friction and no well, an orbit that repels, a family of states
such as a band where the body stays stuck all period) it says so with a
:class:`SteadyStateError`, never a number.  :func:`solve_orbit` is the same solve as a
generator of the map's evaluations, so that several solves can share calls
(:mod:`curvedswim.orbits.continuation`).

>>> from curvedswim import Scenario, Swimmer
>>> swimmer, scenario = Swimmer.from_layout("paper2022"), Scenario()
>>> orbit = swimmer.steady(scenario.build_gait(swimmer.layout), scenario)
>>> round(orbit.phi_ss, 4), orbit.drift_per_cycle, orbit.floquet_moduli[-1] < 1
(-0.0829, None, True)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..gaits import Sequence
from ..dynamics.environment import GRAVITY_LAWS
from ..dynamics.schemes import DEFAULT_DT, DEFAULT_SCHEME
from ..store.memo import memoized
from .period_map import MULTIPLIER_ACCURACY, PeriodMap, answer, period_map, steps_per_period
from ..errors import CurvedswimError

__all__ = [
    "PeriodicOrbit",
    "SteadyStateError",
    "periodic_orbit",
    "serve",
    "solve_orbit",
    "well_stiffness",
    # the map solved on, from curvedswim.orbits.period_map
    "PeriodMap",
    "period_map",
    "steps_per_period",
]

TOLERANCE = 1e-12  # rad: the residual at which Newton stops (see PeriodicOrbit.residual)
MAX_ITERATIONS = 25
FALLBACK_PERIODS = 40  # periods simulated from the theory's start when Newton fails from it
CHORD_RATE = 0.05  # a reused Jacobian is kept while each step shrinks the residual this much
FAMILY_STEP = 1e-4  # rad: a neighbour that repeats too makes the orbit one of a band
NEAR = 1e-7  # rad: within this of the orbit dP is evaluated once more, for Newton's last steps
WELL_SAMPLES = 257  # shapes over a period at which the layout well's stiffness is taken
ROUNDING = 1e-12  # of m_s R: a mass moment below it is rounding of one that vanishes


class SteadyStateError(CurvedswimError):
    """No attracting periodic orbit: a well without dissipation, no friction and no well, a
    gait that is not periodic, an orbit that repels, or Newton that does not converge."""


@dataclass
class PeriodicOrbit:
    """The steady state as a periodic orbit (SI units).

    phi0, L0: the orbit's state at t = 0 (and at every t = k T); phi_ss, L_ss: the averages of
    phi and L over one period on the orbit (phi_ss is NaN without a well: phi drifts);
    drift_per_cycle: phi(T) - phi(0) without a well (rad), None in a well; multipliers: the
    Floquet multipliers (complex), without phi's neutral 1 when there is no well; residual:
    the largest of |phi(T) - phi(0)| (in a well) and |L(T) - L(0)| T / I(0), in rad (a
    mismatch of L by dL turns the body by about dL T / I over a period); iterations: Newton
    steps; how: the method in words; solve_s: the wall time of the solve, building included;
    period (s), method and dt (s) of the map; inertia: I(s(0)) (kg m^2); jacobian: dP.
    """

    phi0: float
    L0: float
    phi_ss: float
    L_ss: float
    drift_per_cycle: float | None
    multipliers: np.ndarray
    residual: float
    iterations: int
    how: str
    solve_s: float
    period: float
    method: str
    dt: float
    inertia: float = math.nan  # I(s(0)), kg m^2: the scale of the residual in L
    jacobian: np.ndarray | None = None  # dP (2, 2) at the orbit, d(phi, L)(T) / d(phi, L)(0)
    accuracy: float = MULTIPLIER_ACCURACY["ad"]  # of the multipliers' moduli
    warnings: list = field(default_factory=list)

    @property
    def floquet_moduli(self) -> list:
        """|multipliers|, ascending."""
        return sorted(float(abs(value)) for value in self.multipliers)

    @property
    def floquet_max(self) -> float:
        """The largest Floquet modulus: the factor a transient near the orbit shrinks by per
        cycle."""
        return self.floquet_moduli[-1]

    @property
    def stable(self) -> bool:
        """Whether the orbit attracts: every modulus below 1 by more than their accuracy."""
        return self.floquet_max < 1.0 - self.accuracy

    @property
    def neutral(self) -> bool:
        """Whether a modulus is 1 to within its accuracy: a family of states, not an orbit."""
        return abs(self.floquet_max - 1.0) <= self.accuracy

    def summary(self) -> dict:
        """What ``curvedswim steady --json`` prints (NaN becomes null)."""
        return {
            "phi_ss": self.phi_ss,
            "L_ss": self.L_ss,
            "drift_per_cycle": self.drift_per_cycle,
            "floquet_moduli": self.floquet_moduli,
            "floquet_multipliers": [[float(v.real), float(v.imag)] for v in self.multipliers],
            "residual": self.residual,
            "iterations": self.iterations,
            "how": self.how,
            "solve_s": self.solve_s,
            "phi0": self.phi0,
            "L0": self.L0,
            "period": self.period,
            "method": self.method,
            "dt": self.dt,
            "warnings": list(self.warnings),
        }

    def describe(self, name: str) -> str:
        """The orbit in a few lines of text, for the layout called ``name``."""
        moduli = ", ".join(f"{value:.6g}" for value in self.floquet_moduli)
        plateau = (
            f"  phi_ss = {self.phi_ss:.10g} rad (the average over a period on the orbit)"
            if self.drift_per_cycle is None
            else f"  no well: phi drifts by {self.drift_per_cycle:.10g} rad per cycle"
        )
        lines = [
            f"{name}: periodic orbit of period {self.period:g} s ({self.method}, dt = "
            f"{self.dt:.4g} s)",
            plateau,
            f"  L_ss = {self.L_ss:.10g} kg m^2/s",
            f"  orbit at t = 0: phi = {self.phi0:.10g} rad, L = {self.L0:.10g} kg m^2/s",
            f"  Floquet moduli {moduli} ({'attracting' if self.stable else 'NOT attracting'})",
            f"  residual {self.residual:.3g} rad after {self.iterations} Newton iterations, "
            f"{self.solve_s:.3g} s",
            f"  how: {self.how}",
        ]
        return "\n".join(lines + [f"  warning: {warning}" for warning in self.warnings])


def dissipation_problem(environment, well: bool) -> str | None:
    """Why no orbit attracts in ``environment`` (numbers, not symbols), or None: a well
    without friction keeps its energy (the multipliers lie on the unit circle), and with
    neither friction nor a well L is conserved (every L is periodic)."""
    friction = environment.friction
    speeds = np.array([-1.0, -1e-3, 1e-3, 1.0])
    dissipates = friction is not None and bool(np.any(friction.numpy(speeds) * speeds < 0))
    if dissipates:
        return None
    if well:
        return (
            "a well without dissipation has no attracting orbit: nothing damps the swing in "
            "the well (its Floquet multipliers lie on the unit circle); add friction"
        )
    return (
        "with neither friction nor a well L is conserved: every L is a periodic orbit and "
        "none attracts; add friction or a well"
    )


def well_stiffness(environment, numeric=None, gait=None) -> float:
    """The well's largest torque per radian along one period of ``gait`` (kg m^2/s^2 per
    rad): the law's own ``largest_slope`` (tau_g for small_angle and full; for layout
    g sin(theta_g) |M(s)| at the gait's shapes, which needs ``numeric`` and ``gait``);
    0 without a well."""
    potential = environment.potential
    if potential is None:
        return 0.0
    if not potential.needs_mass_moment:
        return float(potential.largest_slope())
    if numeric is None or gait is None:
        raise ValueError(f"the gravity law {potential.law}'s stiffness needs the model and gait")
    shapes = np.atleast_2d(gait(np.linspace(0.0, float(gait.period), WELL_SAMPLES))[0])
    moment = np.asarray(numeric.require_mass_moment()(shapes), dtype=float)  # (2, samples)
    slope = np.max(np.abs(potential.largest_slope(moment)))
    # a mass moment that vanishes by symmetry comes out as rounding: of m_s R, at most
    scale = abs(potential.gravity_sine) * float(numeric.total_mass) * float(numeric.radius)
    return float(slope) if slope > ROUNDING * scale else 0.0


def has_well(environment, numeric=None, gait=None) -> bool:
    """Whether the well exerts a torque that depends on phi along the gait (its own
    :func:`well_stiffness` is not 0): then the orbit is closed in phi.  The law layout
    decides by the layout's mass moment along the gait (``numeric``, ``gait``), not by
    m_s g R sin(theta_g): a body whose centre of mass stays on the axis has no well."""
    return well_stiffness(environment, numeric, gait) != 0.0


def periodic_orbit(
    swimmer,
    gait,
    environment,
    *,
    method: str = DEFAULT_SCHEME,
    dt: float = DEFAULT_DT,
    start=None,
    compile: bool = False,
    require_stable: bool = True,
    tolerance: float = TOLERANCE,
    max_iterations: int = MAX_ITERATIONS,
    map_=None,
    parameters=(),
    jacobian=None,
) -> PeriodicOrbit:
    """The periodic orbit of the body under a periodic ``gait`` in ``environment``.

    Parameters
    ----------
    swimmer : Swimmer or NumericModel
        The body (a rotation_z layout).
    gait : Gait
        A periodic gait (not a Sequence) of its shape variables.
    environment : Environment
        Friction and the well, numbers.
    method, dt : str, float
        The fixed-step scheme and its largest step (s); RK4 at 0.01 s gives phi_ss to
        better than 1e-8 rad.
    start : (phi, L), optional
        Newton's start; by default the averaged theory's prediction.
    compile : bool
        Compile the period map to C (cached by content).
    require_stable : bool
        SteadyStateError for an orbit that does not attract (a continuation passes False
        and flags it instead).
    tolerance : float
        The residual (rad, see :class:`PeriodicOrbit`) at which Newton stops.
    map_, parameters : PeriodMap, sequence of float
        A period map built before (with symbols) and the values of its parameters: a
        continuation builds the map once.
    jacobian : array (2, 2), optional
        dP at a neighbouring orbit, reused by Newton while it converges fast.

    Returns
    -------
    PeriodicOrbit
    """
    return serve(
        solve_orbit(
            swimmer,
            gait,
            environment,
            method=method,
            dt=dt,
            start=start,
            compile=compile,
            require_stable=require_stable,
            tolerance=tolerance,
            max_iterations=max_iterations,
            map_=map_,
            parameters=parameters,
            jacobian=jacobian,
        )
    )


def solve_orbit(
    swimmer,
    gait,
    environment,
    *,
    method=DEFAULT_SCHEME,
    dt=DEFAULT_DT,
    start=None,
    compile=False,
    require_stable=True,
    tolerance=TOLERANCE,
    max_iterations=MAX_ITERATIONS,
    map_=None,
    parameters=(),
    jacobian=None,
):
    """:func:`periodic_orbit` as a generator (the same arguments): it yields the period-map
    evaluations it needs, (map_, parameters, "end" | "full", z), is sent their answers
    (:func:`answer`) and returns the PeriodicOrbit, so that a caller can evaluate the
    requests of several solves together (:mod:`curvedswim.orbits.continuation` runs branches side
    by side on threads); :func:`serve` runs one alone.  SteadyStateError where there is no
    orbit."""
    started = time.perf_counter()
    numeric = turning_model(swimmer)
    well = _solvable(numeric, gait, environment)
    if map_ is None:
        map_ = memoized(  # a study solves the same scenario many times: built once
            "period_map",
            numeric,
            gait,
            environment,
            lambda: period_map(
                numeric, gait.casadi, environment, gait.period, dt, method, None, compile
            ),
            float(dt),
            method,
            compile,
        )
    if start is None:
        start, origin = _theory_start(numeric, gait, environment, well)
        origin = f"from {origin}"
    else:
        origin = "from the start given"
    period = float(gait.period)
    inertia = float(numeric.inertia_zz(np.atleast_1d(gait(0.0)[0])))
    scales = np.array([1.0, period / inertia])  # rad per unit of (phi, L)
    unknowns = [0, 1] if well else [1]

    def residual_of(end, z):
        return float(np.max(np.abs((end[:2] - z)[unknowns] * scales[unknowns])))

    def request(kind, point):
        return map_, parameters, kind, point

    z, end, jacobian, iterations, second = yield from _converged(
        request,
        np.asarray(start, dtype=float),
        unknowns,
        residual_of,
        tolerance,
        max_iterations,
        jacobian,
    )
    how = [f"Newton on the period map ({map_.how})", origin, second]
    orbit = PeriodicOrbit(
        phi0=float(z[0]),
        L0=float(z[1]),
        phi_ss=float(end[2] / period) if well else math.nan,
        L_ss=float(end[3] / period),
        drift_per_cycle=None if well else float(end[0] - z[0]),
        multipliers=np.linalg.eigvals(jacobian[np.ix_(unknowns, unknowns)]),
        residual=residual_of(end, z),
        iterations=iterations,
        how="; ".join(part for part in how if part),
        solve_s=0.0,
        period=period,
        method=map_.method,
        dt=float(map_.dt) if isinstance(map_.dt, (int, float)) else float(period / map_.steps),
        inertia=inertia,
        jacobian=jacobian,
        accuracy=map_.accuracy,
    )
    if map_.sharp and well and not orbit.neutral:
        yield from _refuse_a_band(request, z, residual_of, tolerance)
    _refuse_unusable(orbit, require_stable)
    orbit.solve_s = time.perf_counter() - started
    return orbit


def _solvable(numeric, gait, environment) -> bool:
    """Whether the orbit is closed in phi (a well, :func:`has_well`); SteadyStateError for a
    Sequence or an environment where no orbit attracts, before anything is built."""
    if isinstance(gait, Sequence):
        raise SteadyStateError("a steady state needs a periodic gait, not a Sequence")
    numeric.check_path(gait)  # LayoutError: I or A not finite somewhere on the gait's path
    well = has_well(environment, numeric, gait)
    problem = dissipation_problem(environment, well)
    if problem:
        raise SteadyStateError(problem)
    return well


def _converged(request, z, unknowns, residual_of, tolerance, max_iterations, jacobian):
    """Newton from z and, where it fails, again after FALLBACK_PERIODS periods of simulation
    from there (a generator of map requests, as :func:`_newton`); returns (z, P(z), dP,
    iterations, a sentence on the second start or ''), or SteadyStateError."""
    second = ""
    try:
        z, end, jacobian, iterations, converged = yield from _newton(
            request, z, unknowns, residual_of, tolerance, max_iterations, jacobian
        )
        if not converged:  # a second start: a few periods of simulation from the first one
            for _ in range(FALLBACK_PERIODS):
                end = yield request("end", z)
                z = np.where(np.isin([0, 1], unknowns), end[:2], z)
            z, end, jacobian, more, converged = yield from _newton(
                request, z, unknowns, residual_of, tolerance, max_iterations, None
            )
            second = (
                f"Newton did not converge from there in {iterations} iterations; after "
                f"{FALLBACK_PERIODS} periods of simulation it converged in {more}"
            )
            iterations += more
    except np.linalg.LinAlgError:
        raise SteadyStateError(
            "the period map's Jacobian minus the identity is singular: a Floquet multiplier "
            "is 1 (a fold of the orbit, or a neutral direction)"
        ) from None
    residual = residual_of(end, z)
    if not converged or not math.isfinite(residual):
        raise SteadyStateError(
            f"Newton on the period map did not converge (residual {residual:.3g} rad after "
            f"{iterations} iterations and a second start after {FALLBACK_PERIODS} periods)"
        )
    return z, end, jacobian, iterations, second


def _refuse_a_band(request, z, residual_of, tolerance):
    """SteadyStateError where a neighbour of z in phi repeats too (a generator of map
    requests): on the edge of a band of states that stay stuck all period a sharp law's
    differences give a modulus just below 1, and the neighbour tells the band."""
    for shift in (FAMILY_STEP, -FAMILY_STEP):
        neighbour = z + np.array([shift, 0.0])
        if residual_of((yield request("end", neighbour)), neighbour) <= tolerance:
            raise SteadyStateError(
                f"the steady state is not isolated: the state {shift:+g} rad from it in "
                "phi repeats too, so a family of states repeats (a body that stays stuck "
                "through the whole period: every phi in a band is steady); there is no "
                "single plateau"
            )


def _refuse_unusable(orbit, require_stable: bool):
    """SteadyStateError for an orbit that is not isolated (a modulus 1) or, when
    ``require_stable``, does not attract."""
    if orbit.neutral:  # never an isolated orbit
        raise SteadyStateError(
            f"the steady state is not isolated: a Floquet modulus is 1 to within "
            f"{orbit.accuracy:.0e} ({orbit.floquet_max:.12g}), so a family of states repeats "
            "(a body that stays stuck through the whole period, for one: every phi in a band "
            "is steady); there is no single plateau"
        )
    if require_stable and not orbit.stable:
        raise SteadyStateError(
            f"the periodic orbit found does not attract: its largest Floquet modulus is "
            f"{orbit.floquet_max:.6g} >= 1 (phi_ss = {orbit.phi_ss:.6g} rad); a simulation "
            "would leave it"
        )


def serve(steps):
    """Run a generator of period-map requests (see :func:`orbit_steps`) to its result,
    answering each request by a call of its map."""
    request = next(steps)
    while True:
        try:
            request = steps.send(answer(*request))
        except StopIteration as finished:
            return finished.value


def turning_model(swimmer, what: str = "a steady state"):
    """The NumericModel of a Swimmer (its ``turning_model``: SwimmerError for a free one), or
    the model itself."""
    model_of = getattr(swimmer, "turning_model", None)
    return model_of(what) if model_of else swimmer


def _newton(request, z, unknowns, residual_of, tolerance, max_iterations, jacobian):
    """Newton's method on P(z) - z in the unknowns, with a backtracking line search.

    dP (by AD, or differences for a sharp law) is evaluated only where it pays: a Jacobian
    brought from a neighbouring orbit (a continuation's ``jacobian``) or evaluated before is
    reused (chord steps) while each step shrinks the residual at least CHORD_RATE times;
    it is evaluated afresh where a step does not, and once the residual is below NEAR, so
    that the last steps are Newton's own.  The Floquet multipliers come from dP at the last
    iterate where it was evaluated, at most NEAR (rad) from the orbit.
    A generator of the map's evaluations (``request(kind, z)``, see :func:`solve_orbit`);
    returns (z, P(z), dP, iterations, converged).
    """
    z = np.array(z, dtype=float)

    def near(point) -> bool:
        """Whether dP evaluated at ``point`` serves at z: residual_of measures |P - z|, so
        given point in P's place it is the distance of z from point (rad)."""
        return point is not None and residual_of(np.r_[point, 0.0, 0.0], z) <= NEAR

    if jacobian is None:
        end, jacobian = yield request("full", z)
        evaluated_at = z.copy()  # where jacobian is dP
    else:
        end, evaluated_at = (yield request("end", z)), None
    residual = residual_of(end, z)
    identity = np.eye(len(unknowns))
    iterations, converged = 0, residual <= tolerance
    while not converged and iterations < max_iterations:
        iterations += 1
        fresh = evaluated_at is not None and np.array_equal(evaluated_at, z)
        block = jacobian[np.ix_(unknowns, unknowns)] - identity
        step = np.linalg.solve(block, -(end[:2] - z)[unknowns])
        length = 1.0
        for _ in range(12):  # halve the step until the residual falls
            trial = z.copy()
            trial[unknowns] += length * step
            trial_end = yield request("end", trial)
            trial_residual = residual_of(trial_end, trial)
            if trial_residual < residual:
                break
            length /= 2
        else:
            if fresh:  # no step along a fresh Jacobian lowers the residual: as far as it goes
                converged = residual <= 10 * tolerance
                break
            end, jacobian = yield request("full", z)
            evaluated_at = z.copy()
            continue
        slow = trial_residual > CHORD_RATE * residual
        z, end, residual = trial, trial_end, trial_residual
        converged = residual <= tolerance
        if not converged and (slow or (residual <= NEAR and not near(evaluated_at))):
            end, jacobian = yield request("full", z)
            evaluated_at = z.copy()
    if not near(evaluated_at):
        end, jacobian = yield request("full", z)
    return z, end, jacobian, iterations, converged


def _theory_start(numeric, gait, environment, well):
    """((phi, L) at t = 0, a sentence): the averaged theory's plateau and L_ss, phi shifted by
    the periodic part of the force-free motion at t = 0."""
    from ..theory.averaged import Theory, TheoryError

    try:
        theory = Theory(numeric, gait, environment, samples=256)  # a start, not a result
        L_ss = -theory.I0 * theory.omega_g
        if not well:
            return np.array([0.0, L_ss]), "the averaged theory's L_ss"
        potential = theory.potential  # the law "layout": its well averaged over a period
        torque = float(theory.averaged_friction(L_ss)[0])
        law = GRAVITY_LAWS[potential.law]
        ratio = max(-law.reach, min(law.reach, torque / float(potential.tau_g)))
        phi_bar = law.offset_of(ratio) + float(potential.phi_well)
        phi0 = phi_bar - (theory.averaged_start(0.0) - 0.0)  # phi(0) = phi_bar - <wobble>
        return np.array([phi0, L_ss]), "the averaged theory's plateau and L_ss"
    except (TheoryError, ValueError, ZeroDivisionError):
        return np.array([0.0, 0.0]), "rest (the averaged theory gives no start here)"
