"""optimize(): the Opti problem from a problem, a transcription and an objective; IPOPT;
the re-simulation of the optimum and the agreement check.

Every result is re-simulated by the simulation engine (``simulate``; the plateau
by :func:`curvedswim.orbits.steady.periodic_orbit`, the exact steady state of the saved
gait), in the Environment the NLP solved (the problem's, as ``simulate`` builds it, a sharp
Coulomb law smoothed), and both numbers are reported with their relative gap; an optimum whose
re-simulation disagrees with the optimiser's number by more than :data:`AGREEMENT`
(:data:`PLATEAU_AGREEMENT` for the plateau) is refused.  With sharp Coulomb friction the
optimum of the smoothed law is re-evaluated on the sharp law too (reported, ``*_sharp``), and
a small-angle plateau is checked against the law's own range
(:func:`curvedswim.optimal.objectives.law_range_warnings`).  What each objective re-simulates
and compares is its own (:meth:`curvedswim.optimal.objectives.Objective.resimulate`, ``claim``).
An IPOPT failure raises :class:`OptimizationError` with its status and is never returned as a
result.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model import geometry
from ..model.geometry import pair_name
from . import loops
from .loops import (
    WindingPlane,
    initial_loop,
    coordinate_planes,
    leading_plane,
    projection_report,
    winding_report,
)
from .objectives import (
    AGREEMENT,
    OBJECTIVES,
    PLATEAU_AGREEMENT,
    force_free_displacement,
    objective_for,
    relative_gap,
)
from .nlp import periodic_nlp
from .problem import (
    SMALLEST_LOOP,
    GaitProblem,
    OptimalGait,
    OptimizationError,
    run_ipopt,
    solve_timed,
)
from .transcriptions import ShapePath, transcription_for

__all__ = ["AGREEMENT", "PLATEAU_AGREEMENT", "optimize"]


def optimize(numeric, problem: GaitProblem, resimulate: bool = True) -> OptimalGait:
    """Solve ``problem`` on the numeric model of a layout.

    The saved gait is a C2 spline through the optimum's path, which rings a little
    where s_ddot jumps; if it leaves the layout's box the problem is solved again
    with the margin at the walls widened by twice the overshoot (up to three times).

    Parameters
    ----------
    numeric : curvedswim.model.numeric.NumericModel
        The numeric model of a layout with two shape variables.
    problem : GaitProblem
        The objective, the transcription (``problem.method``) and the limits.
    resimulate : bool
        Run the optimum through the simulation engine, report both numbers in
        ``result.resimulated`` and refuse an optimum they contradict (by more than
        :data:`AGREEMENT`, relative; :data:`PLATEAU_AGREEMENT` for the plateau).

    Returns
    -------
    OptimalGait
        The optimum's path, its value and displacement, IPOPT's status and iterations,
        the objective's parts and (when asked) the re-simulated numbers.

    Raises
    ------
    OptimizationError
        A problem that cannot be solved (checked before any work), an IPOPT failure, a
        spline that leaves the box, or an optimum its re-simulation contradicts.
    """
    began = time.perf_counter()
    problem.validate(numeric.layout)
    objective = objective_for(numeric, problem)
    if not objective.periodic:
        result = _solve_reach(numeric, problem)
        if resimulate:
            _timed_resimulation(result, objective)
        result.setup_s = _setup_seconds(result, began)
        return result
    warm = None
    if objective.warm_started:
        warm = _solve(numeric, dataclasses.replace(problem, objective="displacement"))
        objective.check_warm_start(warm)
    result = _solve_saved(numeric, problem, warm)
    N = result.s_ddot.shape[1]
    path = ShapePath.of(result.s, result.s_dot, result.s_ddot, result.period / N)
    # the cone's apex: the winding constraint's centre, about which each plane is star-shaped
    centre = result.winding.get("centre") if result.winding else None
    apex = None if centre is None else np.array([centre[name] for name in numeric.names])
    functions = loops.height_functions(numeric)  # two variables: without SymPy
    if functions is None:
        box = geometry.projection_bounds(numeric)
    else:
        positive, negative = loops.stokes_bound(numeric, functions)
        box = {pair_name(numeric.names, 0, 1): {"positive": positive, "negative": negative}}
    result.projection_bounds = projection_report(numeric, box, path, apex, functions)
    result.warnings.extend(objective.warnings(result))
    if resimulate:
        _timed_resimulation(result, objective)
        _check_agreement(result)
    result.setup_s = _setup_seconds(result, began)
    return result


def _timed_resimulation(result: OptimalGait, objective) -> None:
    """``result.resimulated`` from the objective's re-simulation and its seconds in
    ``result.resimulate_s``."""
    start = time.perf_counter()
    result.resimulated = objective.resimulate(result)
    result.resimulate_s = time.perf_counter() - start


def _setup_seconds(result: OptimalGait, began: float) -> float:
    """The seconds since ``began`` neither in the last IPOPT solve nor in the re-simulation."""
    return time.perf_counter() - began - result.solve_s - (result.resimulate_s or 0.0)


SAVED_SOLVES = 6  # solves in all while the saved spline leaves the box or the motor limits
SAVED_SAMPLES = 20001  # of one period, where the saved spline is checked (its knots among them)
SAVED_TOLERANCE = 1e-7  # relative: how far above a motor limit the saved spline may go
TIGHTEN = 1 - 1e-6  # the NLP's limit is set this much below what the spline's overshoot asks


def _solve_saved(numeric, problem: GaitProblem, warm) -> OptimalGait:
    """Solve until the saved gait (the C2 spline through the optimum's path, which rings where
    s_ddot jumps) keeps to the layout's box and (``problem.saved_limits``) to every motor's
    limits at :data:`SAVED_SAMPLES` points: a spline that leaves the box widens the margin at
    the walls by twice its overshoot and is solved again from the same start; one that
    exceeds a motor's limit lowers that motor's limit in the NLP by the ratio of its excess
    and is solved again from the optimum (up to :data:`SAVED_SOLVES` solves in all)."""
    layout = numeric.layout
    v_max, a_max = problem.motor_limits(layout)
    nlp = (v_max.copy(), a_max.copy())
    solving, start = problem, warm
    for _ in range(SAVED_SOLVES):
        result = _solve(numeric, solving, start)
        box, speed, acceleration = _saved_maxima(result, layout)
        ratios = (speed / v_max, acceleration / a_max)
        over = [ratio > 1 + SAVED_TOLERANCE for ratio in ratios]
        if not problem.saved_limits:
            over = [np.zeros_like(mask) for mask in over]
        if box is None and not any(np.any(mask) for mask in over):
            break
        if box is not None:  # widen the margin by twice what the spline overshoots, solve again
            solving = dataclasses.replace(solving, margin=solving.margin + 2 * max(box, 0.0))
        else:
            start = result
        for limits, ratio, mask in zip(nlp, ratios, over):
            limits[mask] *= TIGHTEN / ratio[mask]
        solving = dataclasses.replace(solving, v_max=tuple(nlp[0]), a_max=tuple(nlp[1]))
    else:
        raise OptimizationError(
            f"the optimum's spline leaves the layout's limits or the motors' even with a margin "
            f"of {solving.margin:g} of the box and the NLP's limits lowered "
            f"{SAVED_SOLVES - 1} times: use more intervals or a lower a_max"
        )
    result.problem = dataclasses.replace(problem, margin=solving.margin)
    result.v_max, result.a_max = v_max, a_max
    result.saved = {
        "limits_checked": bool(problem.saved_limits),
        "v_max_nlp": nlp[0],
        "a_max_nlp": nlp[1],
        "v_saved": speed,
        "a_saved": acceleration,
    }
    return result


def _saved_maxima(result: OptimalGait, layout):
    """(box, speed, acceleration) of the saved spline: None if it keeps to the box
    (Gait.check_limits), else its largest excursion beyond it (a fraction of the box); its
    largest |s_dot_j| (n,) and |s_ddot_j| (n,) at SAVED_SAMPLES points of one period and at
    its knots (rad/s, rad/s^2)."""
    from ..gaits import GaitError

    gait = result.gait()
    # np.union1d's sorted unique times, without np.unique (which imports numpy.ma, ~40 ms)
    grid = np.linspace(0, gait.period, SAVED_SAMPLES)
    times = np.sort(np.concatenate([grid, gait.breakpoints[:-1]]))
    times = times[np.concatenate([[True], np.diff(times) > 0])]
    shape, speed, acceleration = gait(times)
    box = None
    try:
        gait.check_limits(layout)
    except GaitError:
        box = float(
            np.max(
                np.maximum(layout.lower[:, None] - shape, shape - layout.upper[:, None])
                / (layout.upper - layout.lower)[:, None]
            )
        )
    return box, np.max(np.abs(speed), axis=1), np.max(np.abs(acceleration), axis=1)


@dataclass
class _Start:
    """What a periodic solve starts from: the sign wanted, the one-loop bound (two variables),
    the initial loop (s, s_dot (n, N + 1)) and the winding constraint's centre, orientation
    and keep-out (two variables) or its planes (more: the coordinate planes with curvature;
    ``plane``, the initial loop's)."""

    direction: int
    bound: float | None
    s0: np.ndarray
    v0: np.ndarray
    centre: np.ndarray | None = None
    orientation: int = 1
    keep_out: float = 0.0
    plane: WindingPlane | None = None
    planes: list | None = None

    @property
    def winding_planes(self) -> list:
        """The planes the winding constraint holds (two variables: the (s1, s2) plane about
        the region's centre, in s's own units)."""
        if self.planes is not None:
            return self.planes
        plane = WindingPlane(self.centre, np.eye(2), np.ones(2), self.orientation, self.keep_out)
        return [dataclasses.replace(plane, name="")]


def _solve(numeric, problem: GaitProblem, warm: OptimalGait | None = None) -> OptimalGait:
    """One solve of a periodic objective (``warm``: the kinematic optimum to start from)."""
    return _solve_from(numeric, problem, _start(numeric, problem), warm)


def _start(numeric, problem: GaitProblem) -> _Start:
    """The direction, the bound and the initial loop with its winding constraint."""
    layout = numeric.layout
    direction = problem.direction or _paper_direction(numeric)
    v_max, a_max = problem.motor_limits(layout)
    if len(numeric.names) > 2:
        turning = 2 * math.pi / problem.period * problem.initial_turns
        plane = leading_plane(numeric, v_max, a_max, turning)
        if plane is None:
            raise _flat(layout)
        t = np.linspace(0, problem.period, problem.intervals + 1)
        s0, v0 = initial_loop(plane, t, turning, direction)
        planes = coordinate_planes(numeric, plane, s0)
        return _Start(direction, None, s0, v0, plane=plane, planes=planes)
    functions = loops.height_functions(numeric)  # the CasADi model's F_12, else SymPy's
    if functions is None:
        positive, negative = geometry.stokes_bound(numeric)
    else:
        positive, negative = loops.stokes_bound(numeric, functions)
    if positive == 0 and negative == 0:
        raise _flat(layout)
    sign_of_region = 1 if positive >= -negative else -1
    if functions is None:
        centre = geometry.region_centre(numeric, sign_of_region)
    else:
        centre = loops.region_centre(numeric, functions, sign_of_region)
    s0, v0, orientation = _initial_guess(
        numeric, problem, problem.period, direction, sign_of_region, centre, v_max, a_max
    )
    keep_out = (SMALLEST_LOOP * 10 * float(np.min(layout.upper - layout.lower))) ** 2
    bound = max(positive, -negative)  # the largest |displacement| of one simple loop
    return _Start(direction, bound, s0, v0, centre, orientation, keep_out)


def _flat(layout) -> OptimizationError:
    return OptimizationError(
        f"{layout.name} has zero curvature everywhere in its box: no loop has a "
        "geometric phase to optimise"
    )


def _solve_from(numeric, problem, start: _Start, warm=None) -> OptimalGait:
    """Solve the NLP of ``problem``'s structure (built once, :func:`periodic_nlp`) from
    ``start`` (and ``warm``, a solved gait to start from)."""
    N = problem.intervals
    nlp = periodic_nlp(numeric, problem, start)
    opti, path, T, terms, objective = nlp.opti, nlp.path, nlp.T, nlp.terms, nlp.objective
    objective.problem = problem  # the numbers of this solve (the structure's are the same)
    nlp.set_values(numeric, problem, start)

    s0, v0 = start.s0, start.v0
    if warm is not None:  # the kinematic optimum (the zero gait is a stationary point of some)
        s0, v0 = warm.s, warm.s_dot
        objective.warm_start(opti, terms, warm)
    u0 = np.diff(v0, axis=1) / (problem.period / N)
    objective.initial_states(opti, terms, s0, v0, u0, problem.period)
    opti.set_initial(path.S, s0)
    opti.set_initial(path.V, v0)
    opti.set_initial(path.U, u0)
    if problem.period_is_free:
        opti.set_initial(T, problem.period)
    solution, solve_s = solve_timed(opti, _failure(problem))
    result = _result(
        numeric,
        problem,
        solution,
        path,
        T,
        terms,
        nlp.displacement,
        solve_s,
        start.bound if objective.reports_stokes_bound else None,
    )
    result.parts.update(objective.report(result))
    planes = start.winding_planes if problem.winding else []
    if len(numeric.names) == 2 and planes:
        planes[0].name = ",".join(numeric.names)
    active = any(_winding_active(result, plane) for plane in planes) if planes else None
    widths = numeric.layout.upper - numeric.layout.lower
    result.winding = winding_report(numeric.names, widths, result.samples()[1], planes, active)
    if start.plane is not None:
        result.winding["initial_plane"] = start.plane.summary(numeric.names)
    return result


def _winding_active(result: OptimalGait, plane: WindingPlane, tolerance=1e-6) -> bool:
    """Does the optimum touch its winding constraint: the projection's turning rate about the
    centre at 0 somewhere (at the Gauss points), or the keep-out disc?"""
    N = result.s_ddot.shape[1]
    path = ShapePath.of(result.s, result.s_dot, result.s_ddot, result.period / N)
    P = plane.projection
    a = P @ (path.gauss_s - plane.centre[:, None])
    v = P @ path.gauss_v
    rate = plane.orientation * (a[0] * v[1] - a[1] * v[0])
    return bool(
        np.min(rate) <= tolerance * np.max(np.abs(rate))
        or np.min(np.sum(a**2, axis=0)) <= plane.keep_out * (1 + tolerance)
    )


def _solve_reach(numeric, problem: GaitProblem) -> OptimalGait:
    """The reach manoeuvre (not periodic, minimum time), started from the loop optimum."""
    objective = objective_for(numeric, problem)
    objective.start_from(_solve(numeric, objective.loop_problem()))
    opti = ca.Opti()
    T = opti.variable()
    path = _transcribe(opti, numeric, problem, T)
    displacement = force_free_displacement(numeric, path)
    terms = objective.terms(opti, path, T, displacement, None)
    opti.minimize(terms.value + problem.regularization * path.effort())
    guess_T, s0, v0 = objective.initial_guess()
    opti.set_initial(path.S, s0)
    opti.set_initial(path.V, v0)
    opti.set_initial(T, guess_T)
    solution, solve_s = _run_ipopt(opti, problem)
    return _result(numeric, problem, solution, path, T, terms, displacement, solve_s, None)


def _transcribe(opti, numeric, problem: GaitProblem, T):
    """The shape path of ``problem.method`` inside the layout's box less the margin at each wall."""
    layout = numeric.layout
    margin = problem.margin * (
        layout.upper - layout.lower
    )  # keeps the spline through the nodes inside
    v_max, a_max = problem.motor_limits(layout)
    return transcription_for(problem).transcribe(
        opti,
        len(numeric.names),
        T / problem.intervals,
        layout.lower + margin,
        layout.upper - margin,
        v_max,
        a_max,
    )


def _run_ipopt(opti, problem: GaitProblem):
    """(solution, seconds in IPOPT); an unsuccessful solve raises OptimizationError with its
    status."""
    return run_ipopt(opti, problem.max_iterations, _failure(problem))


def _failure(problem: GaitProblem):
    """The error of an unsuccessful IPOPT solve of ``problem``, from its status and iterations."""
    return lambda status, iterations: OptimizationError(
        f"IPOPT did not solve the {problem.objective} problem: {status} after {iterations} "
        "iterations"
    )


def _result(
    numeric, problem, solution, path, T, terms, displacement, solve_s, bound
) -> OptimalGait:
    stats = solution.stats()
    v_max, a_max = problem.motor_limits(numeric.layout)
    parts = {
        name: part if isinstance(part, (int, float)) else float(solution.value(part))
        for name, part in terms.parts.items()
    }
    return OptimalGait(
        problem=problem,
        names=numeric.names,
        period=float(solution.value(T)) if isinstance(T, ca.MX) else problem.period,
        s=np.atleast_2d(solution.value(path.S)),
        s_dot=np.atleast_2d(solution.value(path.V)),
        s_ddot=np.atleast_2d(solution.value(path.U)),
        value=float(solution.value(terms.value)),
        displacement=float(solution.value(displacement)),
        ipopt_status=stats["return_status"],
        iterations=int(stats["iter_count"]),
        solve_s=solve_s,
        stokes_bound=bound,
        parts=parts,
        states={name: np.ravel(solution.value(row)) for name, row in terms.states.items()},
        v_max=v_max,
        a_max=a_max,
    )


_DIRECTIONS: dict = {}  # layout content hash -> the sign of the paper gait's omega_g (this process)


def _paper_direction(numeric) -> int:
    """The sign of the paper gait's omega_g on the layout (1 where the gait leaves the box),
    kept per layout content in this process."""
    key = numeric.layout.content_hash
    if key and key in _DIRECTIONS:
        return _DIRECTIONS[key]
    saved = loops.layout_file(numeric, "paper_direction", _direction_sources())
    numbers = loops.read_numbers(saved, ("direction",))
    if numbers is not None and numbers[0] in (1.0, -1.0):
        direction = int(numbers[0])
    else:
        direction = _paper_gait_direction(numeric)
        loops.write_numbers(saved, {"direction": direction})
    if key:
        _DIRECTIONS[key] = direction
    return direction


def _direction_sources() -> str:
    """The SHA-256 of the code the default direction comes from (the averaged theory, the
    paper's gait), so that a changed theory never reads a stale direction."""
    import hashlib
    from importlib.util import find_spec
    from pathlib import Path

    digest = hashlib.sha256()
    for module in ("curvedswim.theory.averaged", "curvedswim.gaits.paper"):  # found, not imported
        digest.update(Path(find_spec(module).origin).read_bytes())
    return digest.hexdigest()


def _paper_gait_direction(numeric) -> int:
    from ..dynamics.environment import Environment
    from ..gaits import paper_gait
    from ..theory.averaged import Theory

    try:
        omega_g = Theory(numeric, paper_gait(numeric.layout), Environment(), samples=1024).omega_g
    except Exception:  # noqa: BLE001 - a layout where the paper's gait leaves the box: no default
        return 1
    return -1 if omega_g < 0 else 1


def _initial_guess(numeric, problem, period, direction, sign_of_region, centre, v_max, a_max):
    """An ellipse about ``centre``, inside the box and the motor limits v_max, a_max (n,),
    going round the way the objective wants (two shape variables)."""
    layout = numeric.layout
    half = np.minimum(centre - layout.lower, layout.upper - centre)
    omega = 2 * math.pi / period
    turning = omega * problem.initial_turns
    # one limit for all: the widest axis binds, min(v / (turning * max(half)), ...) as before
    scale = min(
        0.8, float(np.min(v_max / (turning * half))), float(np.min(a_max / (turning**2 * half)))
    )
    t = np.linspace(0, period, problem.intervals + 1)
    orientation = direction * sign_of_region  # +1: counter-clockwise in (s1, s2)
    s = np.vstack(
        [
            centre[0] + scale * half[0] * np.cos(turning * t),
            centre[1] + orientation * scale * half[1] * np.sin(turning * t),
        ]
    )
    s_dot = np.vstack(
        [
            -scale * half[0] * turning * np.sin(turning * t),
            orientation * scale * half[1] * turning * np.cos(turning * t),
        ]
    )
    return s, s_dot, orientation


def _check_agreement(result: OptimalGait):
    """Add the optimiser's number, the re-simulation's and their relative gap to
    ``result.resimulated`` (keys claimed, simulated, relative_gap), and refuse the optimum
    (OptimizationError) when the gap exceeds the objective's ``agreement`` (AGREEMENT,
    PLATEAU_AGREEMENT for the plateau).

    What is compared is the objective's :meth:`~curvedswim.optimal.objectives.Objective.claim`:
    displacement and speed, the force-free phi per cycle of the NLP's quadrature with that of
    the simulated spline; dynamic, phi per cycle on the NLP's periodic orbit of L with the
    last cycles of a simulation from rest; plateau, phi_bar = Phi(T) / T on the NLP's periodic
    orbit in the well with the plateau of :func:`curvedswim.orbits.steady.periodic_orbit` on
    the saved spline; reach, phi at the end (the target) with the simulated phi there.
    """
    problem, simulated_numbers = result.problem, result.resimulated
    kind = OBJECTIVES[problem.objective]
    claimed, simulated, what = kind.claim(result)
    tolerance = kind.agreement
    gap = relative_gap(claimed, simulated) if math.isfinite(simulated) else math.nan
    simulated_numbers.update(claimed=claimed, simulated=simulated, relative_gap=gap)
    if not gap <= tolerance:
        raise OptimizationError(
            f"the {problem.objective} optimum is refused: the optimiser gives {what} = "
            f"{claimed:.6g} rad but its re-simulation {simulated:.6g} rad, a relative gap of "
            f"{gap:.3g} (above {tolerance:g}); IPOPT said {result.ipopt_status}" + kind.refusal_hint
        )
