"""Optimal gaits: periodic shape trajectories found by CasADi Opti and IPOPT.

A gait is discretised on N intervals of one period T.  The states are s and s_dot
at the nodes, the control s_ddot is constant on each interval, so within an
interval s is exactly quadratic in t:

    ``shooting``     s_{k+1} = s_k + h s_dot_k + h^2 u_k / 2, s_dot_{k+1} = s_dot_k + h u_k
                     (the exact flow of the double integrator; multiple shooting);
    ``collocation``  the same path written as Hermite-Simpson defects with the
                     midpoint as an extra variable (direct collocation).

Integrals over the period (the displacement, the averaged friction) use three
Gauss-Legendre points per interval on that quadratic path.  Limits: the layout's
box on s at the nodes and the Gauss points, |s_dot| <= v_max, |s_ddot| <= a_max,
T fixed or free within bounds.  For two shape variables a winding constraint
(the loop turns the same way about its centroid at every step, so it keeps the
initial guess's single turn) keeps an optimum from going round its loop several
times per period.

Objectives (:data:`OBJECTIVES`):

* ``displacement``: force-free phi per cycle, int -A(s).s_dot / I(s) dt (L = 0);
* ``speed``: displacement / T with T free;
* ``dynamic``: the full dynamics with the smoothed Coulomb law (no well): a periodic orbit
  of L (L(T) = L(0)) on which phi advances each cycle by the geometric part
  int -A.s_dot / I dt plus the friction-driven part int L / I dt (both reported);
  ``allow_ratchet=False`` keeps the friction-driven part from helping.  Warm-started
  from the kinematic optimum, with L from a simulation of it;
* ``plateau``: the plateau of the averaged theory in the gravity well,
  F(L_ss) / tau_g with L_ss = -<I0> omega_g and F the smoothed Coulomb law averaged
  over the period (the general averaged law of ``theory.py``, smooth, so IPOPT
  can use it).  Its part F(0) / tau_g is friction-driven (a ratchet, there even
  without geometric phase); ``allow_ratchet=False`` holds it at 0.

* ``reach``: from rest, force-free, reach phi = target and stop, back in the starting
  shape, in minimum time (T free; the path is not periodic; warm-started from
  the loop optimum played as many times as the target needs).

Every result is re-simulated by the simulation engine (``simulate``) and both
numbers are reported with their relative gap; an optimum whose re-simulation
disagrees with the optimiser's number by more than :data:`AGREEMENT` is refused
(the plateau objective excepted: its averaged-theory proxy is known to be off
by tens of percent from the simulation, so its gap is only reported).  An IPOPT
failure raises :class:`OptimizationError` with its status and is never
returned as a result.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

__all__ = ["OBJECTIVES", "METHODS", "OptimalGait", "OptimizationError", "GaitProblem", "optimize",
           "curvature_map", "plot_on_curvature_map", "stokes_bound"]

OBJECTIVES = ("displacement", "speed", "plateau", "dynamic", "reach")
METHODS = ("shooting", "collocation")
GAUSS_POINTS = (0.5 - math.sqrt(15) / 10, 0.5, 0.5 + math.sqrt(15) / 10)  # on [0, 1]
GAUSS_WEIGHTS = (5 / 18, 8 / 18, 5 / 18)
SMALLEST_LOOP = 1e-3  # of the shape box: a loop that the motor limits keep smaller is refused
SAMPLES_PER_INTERVAL = 4  # of the saved gait: a spline through these stays on the optimum's path
MAX_INTERVALS = 2000  # ~12 000 variables and ~1 min of IPOPT (0.5 s at N = 100, roughly linear in N)
AGREEMENT = 0.02  # relative gap between the optimiser's number and its re-simulation above which it is refused
DYNAMIC_SUBSTEPS = 2  # RK4 steps per interval of the dynamic objective's periodic orbit of L


class OptimizationError(ValueError):
    """A request that cannot be solved, or a solve that failed (with IPOPT's status)."""


@dataclass(frozen=True)
class GaitProblem:
    """What to optimise and under which limits.

    period (s): fixed, or the initial guess when ``free_period``; period_bounds (s):
    for a free period.  v_max (rad/s), a_max (rad/s^2): motor limits (inf: none).
    direction: +1 or -1, the sign of phi's displacement wanted (None: the sign of
    the paper's default gait on this layout).  tau_c, v_s, theta_g: the environment
    of the plateau objective (smoothed Coulomb, gravity well).
    """

    objective: str = "displacement"
    period: float = 10.73
    free_period: bool = False
    period_bounds: tuple = (1.0, 60.0)
    v_max: float = math.inf
    a_max: float = math.inf
    intervals: int = 100
    method: str = "shooting"
    direction: int | None = None
    winding: bool = True
    tau_c: float = 3.4e-3
    v_s: float = 0.01
    theta_g: float = 1.2e-4
    max_iterations: int = 3000
    regularization: float = 1e-8  # weight of int |s_ddot|^2 dt (rad^2/s^3) added to the cost
    margin: float = 1e-4  # fraction of the box kept clear at each wall (for the spline of the saved gait)
    allow_ratchet: bool = True  # plateau, dynamic: may friction-driven propulsion help?
    target: float = 0.05  # reach: the phi to reach (rad)
    initial_turns: int = 1  # of the initial guess about its centre (a study of the winding constraint)


@dataclass
class OptimalGait:
    """A solved gait: node values over one period, the objective and how it was found.

    s, s_dot: (n, N + 1) at t_k = k T / N (the last equals the first); s_ddot: (n, N).
    """

    problem: GaitProblem
    names: tuple
    period: float
    s: np.ndarray
    s_dot: np.ndarray
    s_ddot: np.ndarray
    value: float
    displacement: float  # force-free phi per cycle of the discretised path (rad)
    ipopt_status: str
    iterations: int
    solve_s: float
    stokes_bound: float | None = None
    resimulated: dict = field(default_factory=dict)
    parts: dict = field(default_factory=dict)  # plateau: F(L_ss)/tau_g split into ratchet F(0)/tau_g and the rest

    @property
    def times(self) -> np.ndarray:
        return np.linspace(0.0, self.period, self.s.shape[1])

    def samples(self, per_interval: int = SAMPLES_PER_INTERVAL) -> tuple[np.ndarray, np.ndarray]:
        """(t (M,), s (n, M)): the exact piecewise-quadratic path at ``per_interval`` points per
        interval over one period (t = period not repeated)."""
        N = self.s_ddot.shape[1]
        h = self.period / N
        fraction = np.arange(per_interval) / per_interval
        s = (self.s[:, :N, None] + (fraction * h)[None, None, :] * self.s_dot[:, :N, None]
             + (fraction * h)[None, None, :] ** 2 / 2 * self.s_ddot[:, :, None])
        t = (np.arange(N)[:, None] + fraction[None, :]) * h
        return t.ravel(), s.reshape(len(self.names), -1)

    def gait(self):
        """The path as a Sampled gait (a periodic C2 spline through dense samples), which is
        what simulate reads back from the CSV."""
        from .gaits import Sampled

        t, s = self.samples()
        return Sampled(self.names, t, s, period=self.period)

    def to_csv(self, path):
        """t and the shape over one period, the format of ``--gait file:GAIT.csv``."""
        from .files import write_atomic

        times, shape = self.samples()
        rows = [",".join(["t", *self.names])]
        rows += [",".join(f"{value:.17g}" for value in (t, *shape[:, k])) for k, t in enumerate(times)]
        write_atomic(Path(path), "\n".join(rows) + "\n")

    def summary(self) -> dict:
        return {"objective": self.problem.objective, "value": self.value, "displacement": self.displacement,
                "period": self.period, "stokes_bound": self.stokes_bound, "resimulated": self.resimulated,
                "ipopt_status": self.ipopt_status, "iterations": self.iterations, "solve_s": self.solve_s,
                "intervals": self.problem.intervals, "method": self.problem.method, "parts": self.parts,
                "v_max": _none_if_infinite(self.problem.v_max), "a_max": _none_if_infinite(self.problem.a_max)}


def _none_if_infinite(value):
    return value if math.isfinite(value) else None


# -- geometry: the curvature map and the Stokes bound ----------------------------------------------


def _height_function(numeric):
    """F(s1, s2) of a two-variable layout as a NumPy function (the curvature 2-form F_12)."""
    import sympy as sp

    model = numeric.model
    if len(model.shape) != 2:
        raise OptimizationError(f"the curvature map and the Stokes bound need two shape variables, not "
                                f"{len(model.shape)} ({', '.join(numeric.names)})")
    return sp.lambdify(model.shape, model.evaluate(model.height_function), "numpy")


def curvature_map(numeric, resolution: int = 400) -> tuple:
    """(s1 (R,), s2 (R,), F (R, R)) on cell centres of the layout's box; F[j, i] at (s1_i, s2_j)."""
    layout = numeric.layout
    (low1, low2), (high1, high2) = layout.lower, layout.upper
    s1 = low1 + (np.arange(resolution) + 0.5) * (high1 - low1) / resolution
    s2 = low2 + (np.arange(resolution) + 0.5) * (high2 - low2) / resolution
    grid1, grid2 = np.meshgrid(s1, s2)
    F = np.broadcast_to(_height_function(numeric)(grid1, grid2), grid1.shape).astype(float)
    return s1, s2, F


def stokes_bound(numeric, resolution: int = 1200) -> tuple[float, float]:
    """(int F+ ds, int F- ds) over the layout's box (rad), by the midpoint rule.

    A simple loop's force-free displacement is the integral of F over what it
    encloses (counter-clockwise in (s1, s2)), so it lies between the second and
    the first of these.
    """
    s1, s2, F = curvature_map(numeric, resolution)
    cell = (s1[1] - s1[0]) * (s2[1] - s2[0])
    return float(np.sum(np.clip(F, 0, None)) * cell), float(np.sum(np.clip(F, None, 0)) * cell)


# -- the NLP -----------------------------------------------------------------------------------------


def _check(problem: GaitProblem, layout):
    if problem.objective not in OBJECTIVES:
        raise OptimizationError(f"the objective must be one of {', '.join(OBJECTIVES)}, not {problem.objective!r}")
    if problem.method not in METHODS:
        raise OptimizationError(f"the method must be one of {', '.join(METHODS)}, not {problem.method!r}")
    if isinstance(problem.intervals, bool) or not isinstance(problem.intervals, int) or problem.intervals < 8:
        raise OptimizationError(f"intervals must be an integer of at least 8, not {problem.intervals!r}")
    if problem.intervals > MAX_INTERVALS:
        variables = 3 * len(layout.shape) * problem.intervals  # s, s_dot at the nodes and s_ddot per interval
        raise OptimizationError(
            f"intervals = {problem.intervals} is above the limit of {MAX_INTERVALS}: the NLP would have about "
            f"{variables} variables and take about {problem.intervals / 100 * 0.5:.0f} s per IPOPT solve at best "
            f"(0.5 s at 100 intervals); {MAX_INTERVALS} already resolves the loop far beyond the spline of the "
            "saved gait")
    if isinstance(problem.max_iterations, bool) or not isinstance(problem.max_iterations, int) \
            or problem.max_iterations < 1:
        raise OptimizationError(f"max_iterations must be a positive integer, not {problem.max_iterations!r}")
    for name in ("period", "v_max", "a_max"):
        value = getattr(problem, name)
        if not (value > 0) or math.isnan(value):
            raise OptimizationError(f"{name} must be positive, not {value}")
    if not math.isfinite(problem.period):
        raise OptimizationError(f"period must be finite, not {problem.period}")
    try:
        low, high = (float(bound) for bound in problem.period_bounds)
    except (TypeError, ValueError):
        raise OptimizationError(f"period_bounds must be two numbers (min, max) in s, not "
                                f"{problem.period_bounds!r}") from None
    free = problem.free_period or problem.objective in ("speed", "reach")
    if free and not 0 < low <= problem.period <= high < math.inf:
        raise OptimizationError(f"a free period needs 0 < min <= period <= max < inf, not {low} <= "
                                f"{problem.period} <= {high}")
    if problem.objective in ("plateau", "dynamic"):
        for name in ("tau_c", "v_s"):
            value = getattr(problem, name)
            if not 0 < value < math.inf:
                raise OptimizationError(f"the {problem.objective} objective needs a positive, finite {name}, "
                                        f"not {value}")
    if problem.objective == "reach" and not (math.isfinite(problem.target) and problem.target != 0):
        raise OptimizationError(f"the reach objective needs a finite, non-zero target, not {problem.target}")
    if len(layout.shape) != 2:
        raise OptimizationError(f"optimize works on two shape variables (the curvature map, the Stokes bound, the "
                                f"winding), not {len(layout.shape)} ({', '.join(v.name for v in layout.shape)})")
    if problem.objective == "plateau" and not problem.theta_g > 0:
        raise OptimizationError(f"the plateau objective needs a gravity well: theta_g must be positive, not "
                                f"{problem.theta_g}")
    if problem.direction not in (None, 1, -1):
        raise OptimizationError(f"direction must be +1, -1 or None, not {problem.direction!r}")
    # the largest circle the motors can trace in one period: radius r, w = 2 pi / T, r w <= v_max, r w^2 <= a_max
    period = high if free else problem.period
    omega = 2 * math.pi / period
    radius = min(problem.v_max / omega, problem.a_max / omega ** 2)
    box = float(np.min(layout.upper - layout.lower)) / 2
    if radius < SMALLEST_LOOP * box:
        raise OptimizationError(
            f"the motor limits (v_max = {problem.v_max:g} rad/s, a_max = {problem.a_max:g} rad/s^2) allow only "
            f"loops of radius {radius:.3g} rad in T = {period:g} s, below {SMALLEST_LOOP:g} of the shape box "
            f"({box:.3g} rad): nothing to optimise; raise the limits or the period")


def _region_centre(numeric, sign_of_region: int) -> np.ndarray:
    """The centroid of the curvature of the wanted sign, weighted by |F| (the loop goes round it)."""
    s1, s2, F = curvature_map(numeric, 200)
    weight = np.clip(sign_of_region * F, 0, None)
    grid1, grid2 = np.meshgrid(s1, s2)
    return np.array([np.sum(weight * grid1), np.sum(weight * grid2)]) / np.sum(weight)


def _initial_guess(numeric, problem, period, direction, sign_of_region, centre):
    """An ellipse about ``centre``, inside the box and the motor limits, going round the way the
    objective wants."""
    layout = numeric.layout
    half = np.minimum(centre - layout.lower, layout.upper - centre)
    omega = 2 * math.pi / period
    turning = omega * problem.initial_turns
    scale = min(0.8, problem.v_max / (turning * half.max()), problem.a_max / (turning ** 2 * half.max()))
    t = np.linspace(0, period, problem.intervals + 1)
    orientation = direction * sign_of_region  # +1: counter-clockwise in (s1, s2)
    s = np.vstack([centre[0] + scale * half[0] * np.cos(turning * t),
                   centre[1] + orientation * scale * half[1] * np.sin(turning * t)])
    s_dot = np.vstack([-scale * half[0] * turning * np.sin(turning * t),
                       orientation * scale * half[1] * turning * np.cos(turning * t)])
    return s, s_dot, orientation


def _paper_direction(numeric) -> int:
    from .environment import Environment
    from .gaits import paper_gait
    from .theory import Theory

    try:
        omega_g = Theory(numeric, paper_gait(numeric.layout), Environment(), samples=1024).omega_g
    except Exception:  # noqa: BLE001 - a layout where the paper's gait leaves the box: no default
        return 1
    return -1 if omega_g < 0 else 1


def optimize(numeric, problem: GaitProblem, resimulate: bool = True) -> OptimalGait:
    """Solve ``problem`` on the numeric model of a layout; see the module doc.

    The saved gait is a C2 spline through the optimum's path, which rings a little
    where s_ddot jumps; if it leaves the layout's box the problem is solved again
    with the margin at the walls widened by twice the overshoot (up to three times).
    """
    from .gaits import GaitError

    _check(problem, numeric.layout)
    if problem.objective == "reach":
        result = _solve_reach(numeric, problem)
        if resimulate:
            result.resimulated = _resimulate_reach(numeric, result)
        return result
    warm = None
    if problem.objective == "dynamic":
        warm = _solve(numeric, dataclasses.replace(problem, objective="displacement"))
        _check_smoothing(numeric, problem, warm)
    layout = numeric.layout
    for _ in range(4):
        result = _solve(numeric, problem, warm)
        try:
            result.gait().check_limits(layout)
            break
        except GaitError:  # widen the margin by twice what the spline overshoots, and solve again
            gait = result.gait()
            shape = gait(np.linspace(0, gait.period, 20001))[0]
            excess = np.max(np.maximum(layout.lower[:, None] - shape, shape - layout.upper[:, None])
                            / (layout.upper - layout.lower)[:, None])
            problem = dataclasses.replace(problem, margin=problem.margin + 2 * max(excess, 0.0))
    else:
        raise OptimizationError(f"the optimum's spline leaves the layout's limits even with a margin of "
                                f"{problem.margin:g} of the box: use more intervals or a lower a_max")
    if resimulate:
        result.resimulated = _resimulate(numeric, result)
        _check_agreement(result)
    return result


def _check_smoothing(numeric, problem: GaitProblem, warm: OptimalGait):
    """Refuse a smoothing speed v_s that the dynamic objective's RK4 steps cannot resolve.

    The law -tau_C (2/pi) atan(phi_dot / v_s) turns over within |phi_dot| ~ v_s, and phi_dot =
    (L - a) / I passes 0 at a rate ~ |a_dot| / I.  One RK4 step of h / DYNAMIC_SUBSTEPS moves
    phi_dot by |a_dot| / I times that step; if v_s is smaller, the law is a step inside one RK4
    step: the NLP's friction impulse is then a property of the grid, not of the law, and its
    derivative in L (~ tau_C / (v_s I)) is huge at one step and zero at the next, which IPOPT
    cannot follow.  The rate is the kinematic optimum's (the warm start), the loop the
    dynamic optimum starts from.
    """
    t, _ = warm.samples()
    s, s_dot, s_ddot = warm.gait()(t)
    rate = np.asarray(numeric.internal_momentum_rate(s, s_dot, s_ddot)).ravel()
    inertia = np.asarray(numeric.inertia_zz(s)).ravel()
    step = warm.period / (problem.intervals * DYNAMIC_SUBSTEPS)
    floor = float(np.max(np.abs(rate) / inertia)) * step
    if problem.v_s < floor:
        raise OptimizationError(
            f"v_s = {problem.v_s:g} rad/s is below {floor:.3g} rad/s, the change of phi_dot over one RK4 step "
            f"({step:.3g} s at {problem.intervals} intervals) of the dynamic objective: the smoothed law is a step "
            "the NLP cannot resolve; raise v_s or the intervals (the floor falls as 1 / intervals), or simulate "
            "the sharp law (--friction coulomb) with the gait")


def _relative_gap(claimed: float, simulated: float) -> float:
    """|claimed - simulated| / max(|claimed|, |simulated|): 0 when they agree, 1 or more when one is
    negligible against the other or their signs differ (0 for two zeros)."""
    scale = max(abs(claimed), abs(simulated))
    return abs(claimed - simulated) / scale if scale > 0 else 0.0


def _check_agreement(result: OptimalGait):
    """Add the optimiser's number, the re-simulation's and their relative gap to
    ``result.resimulated`` (keys claimed, simulated, relative_gap), and refuse the optimum
    (OptimizationError) when the gap exceeds AGREEMENT.

    Compared: displacement and speed, the force-free phi per cycle of the NLP's quadrature
    with that of the simulated spline; dynamic, phi per cycle on the NLP's periodic orbit of L
    with the last cycles of a simulation from rest; reach, phi at the end (the target) with the
    simulated phi there.  Plateau: the averaged theory's F(L_ss) / tau_g with the simulated
    plateau, reported only (the proxy is known to be off by tens of percent).
    """
    problem, simulated_numbers = result.problem, result.resimulated
    if problem.objective == "reach":
        claimed, simulated, what = result.displacement, simulated_numbers["phi_end"], "phi at the end"
    elif problem.objective == "dynamic":
        claimed, simulated = result.parts["displacement_per_cycle"], simulated_numbers["friction_displacement_per_cycle"]
        what = "phi per cycle with friction"
    elif problem.objective == "plateau":
        claimed, simulated, what = result.parts["plateau"], simulated_numbers["phi_ss"], "the plateau"
    else:
        claimed, simulated = result.displacement, simulated_numbers["displacement_per_cycle"]
        what = "force-free phi per cycle"
    gap = _relative_gap(claimed, simulated) if math.isfinite(simulated) else math.nan
    simulated_numbers.update(claimed=claimed, simulated=simulated, relative_gap=gap)
    if problem.objective != "plateau" and not gap <= AGREEMENT:
        raise OptimizationError(
            f"the {problem.objective} optimum is refused: the optimiser gives {what} = {claimed:.6g} rad but its "
            f"re-simulation {simulated:.6g} rad, a relative gap of {gap:.3g} (above {AGREEMENT:g}); IPOPT said "
            f"{result.ipopt_status}")


def _solve_reach(numeric, problem: GaitProblem) -> OptimalGait:
    """From rest (s_dot = 0, phi = 0, L = 0) to phi = target at rest (s_dot = 0) and back in the
    starting shape, in minimum time, force-free; the starting shape is free."""
    layout = numeric.layout
    n, N = len(numeric.names), problem.intervals
    margin = problem.margin * (layout.upper - layout.lower)
    lower, upper = layout.lower + margin, layout.upper - margin
    loop = _solve(numeric, dataclasses.replace(problem, objective="displacement", intervals=max(20, N // 8),
                                                direction=1 if problem.target > 0 else -1))
    turns = max(1, math.ceil(abs(problem.target) / abs(loop.displacement) * 1.2))
    opti = ca.Opti()
    T = opti.variable()
    S, V, U, points = _path(opti, problem, n, N, T / N, lower, upper)
    displacement = sum(-numeric.internal_momentum(s, v) / numeric.inertia_zz(s) * w for s, v, w in points)
    opti.subject_to(V[:, 0] == 0)
    opti.subject_to(V[:, N] == 0)
    # back to the starting shape: otherwise moving the masses across their tracks once would
    # turn the body without any swimming (phi = -Delta(alpha)/I)
    opti.subject_to(S[:, N] == S[:, 0])
    opti.subject_to(displacement == problem.target)
    opti.subject_to(opti.bounded(problem.period_bounds[0], T, turns * problem.period_bounds[1]))
    opti.minimize(T + problem.regularization * sum(T / N * ca.sumsqr(U[:, k]) for k in range(N)))
    # initial guess: the loop optimum played `turns` times, slowing to rest at both ends
    guess_T = turns * loop.period
    t = np.linspace(0, guess_T, N + 1)
    times, shape = loop.samples()
    phase = (t % loop.period)
    s0 = np.vstack([np.interp(phase, times, shape[j], period=loop.period) for j in range(n)])
    opti.set_initial(S, s0)
    opti.set_initial(V, np.gradient(s0, t, axis=1))
    opti.set_initial(T, guess_T)
    opti.solver("ipopt", {"print_time": False, "expand": True},
                {"print_level": 0, "max_iter": problem.max_iterations, "tol": 1e-10, "acceptable_tol": 1e-8,
                 "sb": "yes"})
    start = time.perf_counter()
    try:
        solution = opti.solve()
    except RuntimeError:
        stats = opti.stats()
        raise OptimizationError(f"IPOPT did not solve the reach problem: {stats.get('return_status', 'unknown')} "
                                f"after {stats.get('iter_count', '?')} iterations") from None
    stats = solution.stats()
    return OptimalGait(
        problem=problem, names=numeric.names, period=float(solution.value(T)), s=np.atleast_2d(solution.value(S)),
        s_dot=np.atleast_2d(solution.value(V)), s_ddot=np.atleast_2d(solution.value(U)),
        value=float(solution.value(T)), displacement=float(solution.value(displacement)),
        ipopt_status=stats["return_status"], iterations=int(stats["iter_count"]),
        solve_s=time.perf_counter() - start, parts={"turns_of_the_initial_guess": turns})


def _solve(numeric, problem: GaitProblem, warm: OptimalGait | None = None) -> OptimalGait:
    layout = numeric.layout
    n, N = len(numeric.names), problem.intervals
    free = problem.free_period or problem.objective == "speed"
    bound = None
    sign_of_region = 1
    if n == 2:
        positive, negative = stokes_bound(numeric)
        if positive == 0 and negative == 0:
            raise OptimizationError(f"{layout.name} has zero curvature everywhere in its box: no loop has a "
                                    "geometric phase to optimise")
        sign_of_region = 1 if positive >= -negative else -1
    direction = problem.direction or (_paper_direction(numeric) if n == 2 else 1)
    if n == 2:
        bound = max(positive, -negative)  # the largest |displacement| of one simple loop

    margin = problem.margin * (layout.upper - layout.lower)  # keeps the spline through the nodes inside
    lower, upper = layout.lower + margin, layout.upper - margin
    opti = ca.Opti()
    T = opti.variable() if free else problem.period
    S, V, U, points = _path(opti, problem, n, N, T / N, lower, upper)
    h = T / N
    opti.subject_to(S[:, N] == S[:, 0])
    opti.subject_to(V[:, N] == V[:, 0])
    if free:
        opti.subject_to(opti.bounded(problem.period_bounds[0], T, problem.period_bounds[1]))

    # force-free displacement per cycle, int -A(s).s_dot / I(s) dt
    displacement = sum(-numeric.internal_momentum(s, v) / numeric.inertia_zz(s) * w for s, v, w in points)
    centre = _region_centre(numeric, sign_of_region) if n == 2 else (layout.lower + layout.upper) / 2
    s0, v0, orientation = _initial_guess(numeric, problem, problem.period, direction, sign_of_region, centre)
    if n == 2 and problem.winding:
        # Seen from a fixed point c inside the wanted region, the loop turns the chosen way all along,
        # keeps out of a small disc around c, and turns by at most 3 pi in all.  A closed loop turns by a whole number of turns, so any feasible loop
        # turns exactly once: the optimiser cannot go round twice per period.  (An equality on the
        # total would have a zero gradient, being a topological invariant.)
        # The turning rate about c, cross(s - c, s_dot) / |s - c|^2, is held >= 0 at the Gauss points
        # and integrated by their quadrature, so a path that whirls between the nodes counts too.
        keep_out = (SMALLEST_LOOP * 10 * float(np.min(layout.upper - layout.lower))) ** 2
        turning = 0
        for s_point, v_point, weight in points:
            a = s_point - centre
            distance = ca.sumsqr(a)
            rate = orientation * (a[0] * v_point[1] - a[1] * v_point[0])
            opti.subject_to(rate >= 0)
            opti.subject_to(distance >= keep_out)
            turning += weight * rate / distance
        opti.subject_to(turning <= 3 * math.pi)
    if problem.objective == "displacement":
        value = direction * displacement
    elif problem.objective == "speed":
        value = direction * displacement / T
    elif problem.objective == "plateau":
        plateau, ratchet = _plateau_expressions(opti, numeric, problem, points, T)
        value = direction * plateau
        if not problem.allow_ratchet:
            opti.subject_to(ratchet == 0)
    else:  # dynamic: a periodic orbit of L with friction; phi advances by the total each cycle
        total, L_nodes = _dynamic_expressions(opti, numeric, problem, S, V, U, h, N)
        friction_part = total - displacement  # int L / I dt: what friction's momentum adds
        value = direction * total
        if not problem.allow_ratchet:
            opti.subject_to(direction * friction_part <= 0)
    # a tiny cost on s_ddot picks one time-parametrisation of the loop: with loose motor limits
    # the displacement alone does not depend on it, and IPOPT would wander along that valley
    effort = sum(h * ca.sumsqr(U[:, k]) for k in range(N))
    opti.minimize(-value + problem.regularization * effort)

    if warm is not None:  # the kinematic optimum (the zero gait is a stationary point of the others)
        s0, v0 = warm.s, warm.s_dot
        if problem.objective == "dynamic":
            opti.set_initial(L_nodes, _periodic_momentum(numeric, problem, warm))
    opti.set_initial(S, s0)
    opti.set_initial(V, v0)
    opti.set_initial(U, np.diff(v0, axis=1) / (problem.period / N))
    if free:
        opti.set_initial(T, problem.period)
    options = {"print_level": 0, "max_iter": problem.max_iterations, "tol": 1e-10, "acceptable_tol": 1e-8,
               "sb": "yes"}
    opti.solver("ipopt", {"print_time": False, "expand": True}, options)
    start = time.perf_counter()
    try:
        solution = opti.solve()
    except RuntimeError:
        status = opti.stats().get("return_status", "unknown")
        raise OptimizationError(f"IPOPT did not solve the {problem.objective} problem: {status} after "
                                f"{opti.stats().get('iter_count', '?')} iterations") from None
    solve_s = time.perf_counter() - start
    stats = solution.stats()
    result = OptimalGait(
        problem=problem, names=numeric.names, period=float(solution.value(T)) if free else problem.period,
        s=np.atleast_2d(solution.value(S)), s_dot=np.atleast_2d(solution.value(V)),
        s_ddot=np.atleast_2d(solution.value(U)), value=float(solution.value(value)),
        displacement=float(solution.value(displacement)), ipopt_status=stats["return_status"],
        iterations=int(stats["iter_count"]), solve_s=solve_s,
        stokes_bound=bound if problem.objective in ("displacement", "speed") else None)
    if problem.objective == "plateau":
        result.parts = {"plateau": float(solution.value(plateau)), "ratchet": float(solution.value(ratchet)),
                        "geometric": float(solution.value(plateau - ratchet))}
    elif problem.objective == "dynamic":
        result.parts = {"displacement_per_cycle": float(solution.value(total)),
                        "geometric": float(solution.value(displacement)),
                        "friction_driven": float(solution.value(friction_part))}
    return result


def _environment(problem):
    """The smoothed Coulomb law of the dynamic objective, as an Environment (no well)."""
    from .environment import Environment, SmoothCoulomb

    return Environment(SmoothCoulomb(problem.tau_c, problem.v_s))


def _dynamic_expressions(opti, numeric, problem, S, V, U, h, N, substeps=DYNAMIC_SUBSTEPS):
    """(phi's advance per cycle, the L node variables) on a periodic orbit of L with the
    smoothed Coulomb law: RK4 on (phi, L) along each interval's exact quadratic path."""
    from .schemes import fixed_step

    law = _environment(problem).friction
    L_nodes = opti.variable(1, N + 1)
    opti.subject_to(L_nodes[0, N] == L_nodes[0, 0])
    total = 0
    step = h / substeps
    for k in range(N):
        state = ca.vertcat(0, L_nodes[0, k])
        for j in range(substeps):
            start = j * step

            def rhs(x, fraction, start=start):
                tau = start + fraction * step  # time into the interval
                s = S[:, k] + tau * V[:, k] + tau ** 2 / 2 * U[:, k]
                s_dot = V[:, k] + tau * U[:, k]
                phi_dot = numeric.phi_dot(s, s_dot, x[1])
                return ca.vertcat(phi_dot, law.torque(phi_dot))

            state = fixed_step(rhs, state, step, "rk4")
        opti.subject_to(L_nodes[0, k + 1] == state[1])
        total += state[0]
    return total, L_nodes


def _periodic_momentum(numeric, problem, gait_result: OptimalGait) -> np.ndarray:
    """L at the nodes once the gait has run long enough with the friction (simulation)."""
    from .simulate import simulate

    gait = gait_result.gait()
    cycles = 40
    N = gait_result.s_ddot.shape[1]
    run = simulate(numeric, gait, _environment(problem), cycles * gait.period, gait.period / (4 * N),
                   "rk4", output_dt=gait.period / N)
    return run.L[-(N + 1):]


def _path(opti, problem: GaitProblem, n: int, N: int, h, lower, upper):
    """The shape path on N intervals of length h: variables S, V (n, N + 1) and U (n, N),
    the interval constraints of the chosen method, the box and the motor limits.  Returns
    (S, V, U, points) with points [(s, s_dot, weight)] at the Gauss points (weight in s).
    Inside interval k at fraction tau: s = s_k + tau h v_k + (tau h)^2 u_k / 2."""
    S, V, U = opti.variable(n, N + 1), opti.variable(n, N + 1), opti.variable(n, N)
    points = []
    for k in range(N):
        if problem.method == "shooting":
            opti.subject_to(S[:, k + 1] == S[:, k] + h * V[:, k] + h ** 2 / 2 * U[:, k])
            opti.subject_to(V[:, k + 1] == V[:, k] + h * U[:, k])
        else:  # Hermite-Simpson: the midpoint state as a variable, defects on s and s_dot
            middle_s, middle_v = opti.variable(n), opti.variable(n)
            opti.subject_to(middle_s == (S[:, k] + S[:, k + 1]) / 2 + h / 8 * (V[:, k] - V[:, k + 1]))
            opti.subject_to(middle_v == (V[:, k] + V[:, k + 1]) / 2)
            opti.subject_to(S[:, k + 1] - S[:, k] == h / 6 * (V[:, k] + 4 * middle_v + V[:, k + 1]))
            opti.subject_to(V[:, k + 1] - V[:, k] == h * U[:, k])
        for tau, weight in zip(GAUSS_POINTS, GAUSS_WEIGHTS):
            s_point = S[:, k] + tau * h * V[:, k] + (tau * h) ** 2 / 2 * U[:, k]
            points.append((s_point, V[:, k] + tau * h * U[:, k], weight * h))
        # the whole quadratic stays in the box when its Bernstein control point s_k + h v_k / 2
        # and its ends do (convex hull); along a wall these constraints stay independent
        opti.subject_to(opti.bounded(lower, S[:, k] + h / 2 * V[:, k], upper))
    opti.subject_to(opti.bounded(lower, S, upper))
    if math.isfinite(problem.v_max):
        opti.subject_to(opti.bounded(-problem.v_max, V, problem.v_max))
    if math.isfinite(problem.a_max):
        opti.subject_to(opti.bounded(-problem.a_max, U, problem.a_max))
    return S, V, U, points


def _plateau_expressions(opti, numeric, problem, points, T):
    """(F(L_ss), F(0)) / tau_g (rad): the smoothed Coulomb law averaged over the period at
    L = L_ss = -<I0> omega_g, and at L = 0.  F(0) is what friction does with no geometric
    phase at all (a ratchet: the gait moves one way faster than the other)."""
    from .environment import GravityWell, SmoothCoulomb

    inverse_inertia = sum(w / numeric.inertia_zz(s) for s, _, w in points) / T  # 1 / <I0>
    omega_g = sum(-numeric.internal_momentum(s, v) / numeric.inertia_zz(s) * w for s, v, w in points) / T
    # L_ss as a variable of its own: written out, it would couple every point to every other
    # in the terms below and make the exact Hessian dense
    L_ss = opti.variable()
    opti.subject_to(L_ss * inverse_inertia == -omega_g)
    opti.set_initial(L_ss, 0.0)
    law = SmoothCoulomb(problem.tau_c, problem.v_s)
    tau_g = GravityWell(problem.theta_g, numeric.total_mass, numeric.radius).tau_g

    def averaged(L):
        return sum(law.torque(numeric.phi_dot(s, v, L)) * w
                   for s, v, w in points) / T / tau_g

    return averaged(L_ss), averaged(0.0)


def _resimulate(numeric, result: OptimalGait) -> dict:
    """Run the optimum (as the Sampled gait a CSV would give) through the simulation engine."""
    from .environment import Environment, GravityWell, SmoothCoulomb
    from .simulate import simulate
    from .theory import Theory

    gait = result.gait()
    cycles = 3
    run = simulate(numeric, gait, Environment(), cycles * gait.period, gait.period / 2000, "rk4",
                   output_dt=gait.period)
    resimulated = {"displacement_per_cycle": float(np.mean(np.diff(run.phi))),
                   "displacement_nlp": result.displacement}
    if result.problem.objective == "dynamic":
        cycles = 60
        run = simulate(numeric, gait, _environment(result.problem), cycles * gait.period,
                       gait.period / 1000, "rk4", output_dt=gait.period)
        resimulated["friction_displacement_per_cycle"] = float(np.mean(np.diff(run.phi)[-10:]))
    if result.problem.objective == "plateau":
        problem = result.problem
        environment = Environment(SmoothCoulomb(problem.tau_c, problem.v_s),
                                  GravityWell(problem.theta_g, numeric.total_mass, numeric.radius))
        run = simulate(numeric, gait, environment, 1500.0, gait.period / 1000, "rk4")
        steady = run.steady_state()
        resimulated.update(phi_ss=steady.phi_ss, steady_converged=steady.converged,
                           phi_ss_general=Theory(numeric, gait, environment).phi_ss_general)
    return resimulated


def plot_on_curvature_map(numeric, result: OptimalGait, path, compare=()):
    """The optimum's loop on the curvature (height function) map of the shape box, with the
    Stokes bound, next to other gaits ``compare`` = [(label, gait)], written atomically."""
    from .files import new_figure, save_figure

    s1, s2, F = curvature_map(numeric, 300)
    figure, axis = new_figure(figsize=(6.5, 5.5))
    limit = float(np.max(np.abs(F))) or 1.0
    mesh = axis.pcolormesh(s1, s2, F, cmap="RdBu_r", vmin=-limit, vmax=limit, shading="auto")
    figure.colorbar(mesh, ax=axis, label="curvature $F$ (rad per rad$^2$)")
    _, path_s = result.samples()
    closed = np.concatenate([path_s, path_s[:, :1]], axis=1)
    label = f"optimum: |Δφ| = {abs(result.displacement):.4g} rad per cycle"
    if result.stokes_bound:
        label += f" ({abs(result.displacement) / result.stokes_bound:.1%} of the Stokes bound)"
    axis.plot(closed[0], closed[1], "k-", lw=2, label=label)
    for (name, gait), style in zip(compare, ("--", ":", "-.")):
        t = np.linspace(0, gait.period, 400)
        shape = gait(t)[0]
        axis.plot(shape[0], shape[1], style, color="tab:green", lw=1.6, label=name)
    names = numeric.names
    axis.set_xlabel(f"${_latex_name(names[0])}$ (rad)")
    axis.set_ylabel(f"${_latex_name(names[1])}$ (rad)")
    problem = result.problem
    title = f"{numeric.layout.name}: {problem.objective}, T = {result.period:.4g} s"
    if result.stokes_bound:
        title += f", Stokes bound {result.stokes_bound:.4g} rad"
    axis.set_title(title, fontsize=10)
    axis.legend(loc="lower center", fontsize=7, framealpha=0.9)
    figure.tight_layout()
    save_figure(figure, path)


def _latex_name(name: str) -> str:
    head, _, tail = name.partition("_")
    greek = {"theta": r"\theta", "phi": r"\phi", "alpha": r"\alpha"}.get(head, head)
    return f"{greek}_{{{tail}}}" if tail else greek


def _resimulate_reach(numeric, result: OptimalGait) -> dict:
    """Run the manoeuvre through the simulation engine: the path, then a hold at its end, a
    smooth return and a hold at its start, as one periodic Sampled gait simulated to T."""
    from .environment import Environment
    from .gaits import Sampled
    from .simulate import simulate

    times, shape = result.samples()
    T, first, last = result.period, result.s[:, :1], result.s[:, -1:]
    extra = np.linspace(0, 1, 200, endpoint=False)
    blend = (1 - np.cos(np.pi * extra)) / 2
    tail_t = np.concatenate([T + extra * T / 2, 1.5 * T + extra * T / 2, 2 * T + extra * T / 2])
    tail_s = np.hstack([np.repeat(last, 200, axis=1), last + (first - last) * blend, np.repeat(first, 200, axis=1)])
    gait = Sampled(result.names, np.concatenate([times, tail_t]), np.hstack([shape, tail_s]), period=2.5 * T)
    run = simulate(numeric, gait, Environment(), T, T / 20000, "rk4", output_dt=T / 100)
    return {"phi_end": float(run.phi[-1]), "phi_dot_end": float(run.phi_dot[-1]), "target": result.problem.target}
