"""optimize(): the Opti problem from a problem, a transcription and an objective; IPOPT;
the re-simulation of the optimum and the agreement check.

Every result is re-simulated by the simulation engine (``simulate``; the plateau
by :func:`curvedswim.orbits.steady.periodic_orbit`, the exact steady state of the saved
gait), in the Environment the NLP solved (the problem's, as ``simulate`` builds it, a sharp
Coulomb law smoothed), and both numbers are reported with their relative gap; an optimum whose
re-simulation disagrees with the optimiser's number by more than :data:`AGREEMENT`
(:data:`PLATEAU_AGREEMENT` for the plateau) is refused.  With sharp Coulomb friction the
optimum of the smoothed law is re-evaluated on the sharp law too (reported, ``*_sharp``), and
a small-angle plateau is checked against the law's own range (:func:`law_range_warnings`).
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
from .objectives import force_free_displacement, friction_environment, objective_for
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

__all__ = ["AGREEMENT", "PLATEAU_AGREEMENT", "SMALL_ANGLE_ERROR", "law_range_warnings", "optimize"]

# relative gap between the optimiser's number and its re-simulation above which it is refused
AGREEMENT = 0.02
# the plateau's, held to 1 %: the NLP's orbit and periodic_orbit share only the model (measured
# gaps ~1e-6 at N = 100, from the Sampled spline through the path and the steps)
PLATEAU_AGREEMENT = 0.01
# the small-angle well's relative error, 1 - sin(x) / x at the orbit's largest |phi - phi_well|,
# above which the optimum is warned to lie outside that law's range (1 % at x = 0.245 rad)
SMALL_ANGLE_ERROR = 0.01
# why an orbit's optimum is most often refused: its steps (PLATEAU_SUBSTEPS per interval) do not
# resolve the path, which without motor limits sharpens as N grows (paper2022, full well: 33 rad/s^2
# at N = 100, 97 at N = 300, a gap of 14 % and 3 %)
UNRESOLVED = (
    "; the NLP's steps do not resolve a path this fast: set motor limits (--v-max, --a-max) or "
    "more --intervals"
)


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
            _timed_resimulation(result, _resimulate_reach, numeric)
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
    result.warnings.extend(law_range_warnings(result))
    if resimulate:
        _timed_resimulation(result, _resimulate, numeric)
        _check_agreement(result)
    result.setup_s = _setup_seconds(result, began)
    return result


def _timed_resimulation(result: OptimalGait, resimulation, numeric) -> None:
    """``result.resimulated`` from ``resimulation`` and its seconds in ``result.resimulate_s``."""
    start = time.perf_counter()
    result.resimulated = resimulation(numeric, result)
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


def _relative_gap(claimed: float, simulated: float) -> float:
    """|claimed - simulated| / max(|claimed|, |simulated|): 0 when they agree, 1 or more when one is
    negligible against the other or their signs differ (0 for two zeros)."""
    scale = max(abs(claimed), abs(simulated))
    return abs(claimed - simulated) / scale if scale > 0 else 0.0


def _check_agreement(result: OptimalGait):
    """Add the optimiser's number, the re-simulation's and their relative gap to
    ``result.resimulated`` (keys claimed, simulated, relative_gap), and refuse the optimum
    (OptimizationError) when the gap exceeds AGREEMENT (PLATEAU_AGREEMENT for the plateau).

    Compared: displacement and speed, the force-free phi per cycle of the NLP's quadrature
    with that of the simulated spline; dynamic, phi per cycle on the NLP's periodic orbit of L
    with the last cycles of a simulation from rest; plateau, phi_bar = Phi(T) / T on the NLP's
    periodic orbit in the well with the plateau of :func:`curvedswim.orbits.steady.periodic_orbit`
    on the saved spline; reach, phi at the end (the target) with the simulated phi there.
    """
    problem, simulated_numbers = result.problem, result.resimulated
    tolerance = AGREEMENT
    if problem.objective == "reach":
        claimed, simulated, what = (
            result.displacement,
            simulated_numbers["phi_end"],
            "phi at the end",
        )
    elif problem.objective == "dynamic":
        claimed, simulated = (
            result.parts["displacement_per_cycle"],
            simulated_numbers["friction_displacement_per_cycle"],
        )
        what = "phi per cycle with friction"
    elif problem.objective == "plateau":
        claimed, simulated = result.parts["plateau"], simulated_numbers["phi_ss"]
        what, tolerance = "the plateau", PLATEAU_AGREEMENT
    else:
        claimed, simulated = result.displacement, simulated_numbers["displacement_per_cycle"]
        what = "force-free phi per cycle"
    gap = _relative_gap(claimed, simulated) if math.isfinite(simulated) else math.nan
    simulated_numbers.update(claimed=claimed, simulated=simulated, relative_gap=gap)
    if not gap <= tolerance:
        raise OptimizationError(
            f"the {problem.objective} optimum is refused: the optimiser gives {what} = "
            f"{claimed:.6g} rad but its re-simulation {simulated:.6g} rad, a relative gap of "
            f"{gap:.3g} (above {tolerance:g}); IPOPT said {result.ipopt_status}"
            + (UNRESOLVED if problem.objective in ("plateau", "dynamic") else "")
        )


def _resimulate(numeric, result: OptimalGait) -> dict:
    """Run the optimum (as the Sampled gait a CSV would give) through the simulation engine."""
    from ..dynamics.environment import Environment
    from ..dynamics.simulate import simulate

    gait = result.gait()
    cycles = 3
    run = simulate(
        numeric,
        gait,
        Environment(),
        cycles * gait.period,
        gait.period / 2000,
        "rk4",
        output_dt=gait.period,
    )
    resimulated = {
        "displacement_per_cycle": float(np.mean(np.diff(run.phi))),
        "displacement_nlp": result.displacement,
    }
    if result.problem.objective == "dynamic":
        cycles = 60
        problem = result.problem
        run = simulate(
            numeric,
            gait,
            friction_environment(problem, numeric),
            cycles * gait.period,
            gait.period / 1000,
            problem.scheme,
            output_dt=gait.period,
        )
        resimulated["friction_displacement_per_cycle"] = float(np.mean(np.diff(run.phi)[-10:]))
        if problem.sharp:  # the optimum of the smoothed law on the sharp one (stick-slip events)
            sharp = simulate(
                numeric,
                gait,
                problem.environment(numeric, well=False),
                cycles * gait.period,
                gait.period / 1000,
                problem.scheme,
                output_dt=gait.period,
            )
            resimulated["friction_displacement_per_cycle_sharp"] = float(
                np.mean(np.diff(sharp.phi)[-10:])
            )
    if result.problem.objective == "plateau":
        resimulated.update(_resimulate_plateau(numeric, result, gait))
    return resimulated


def _resimulate_plateau(numeric, result: OptimalGait, gait) -> dict:
    """The plateau of the saved gait from :func:`curvedswim.orbits.steady.periodic_orbit` (its own
    period map: RK4 at dt = 0.01 s on the Sampled spline, Newton, the Floquet multipliers),
    which shares nothing with the NLP but the body's model and the environment, and the
    averaged theory's plateau of the same gait beside it.  An orbit that does not attract (a
    simulation would leave it) or that Newton cannot find refuses the optimum.

    Keys: ``phi_ss`` (rad, the orbit's average of phi: what the NLP's plateau is checked
    against), ``steady_converged`` (True: periodic_orbit raises otherwise), ``phi_ss_general``
    (rad, :class:`~curvedswim.theory.Theory`'s averaged plateau of the saved gait),
    ``floquet_max`` (the largest Floquet modulus, < 1), ``orbit_phi0`` (rad), ``orbit_L0``
    (kg m^2/s), the orbit's state at t = 0, and ``orbit_residual`` (rad, Newton's)."""
    from ..orbits.steady import SteadyStateError, periodic_orbit
    from ..theory.averaged import Theory

    problem = result.problem
    environment = problem.nlp_environment(numeric)  # the NLP's own law and well
    try:
        orbit = periodic_orbit(numeric, gait, environment, method=problem.scheme, dt=0.01)
    except SteadyStateError as why:
        raise OptimizationError(
            f"the plateau optimum is refused: its re-simulation under the {problem.gravity_law} "
            f"well finds no attracting periodic orbit ({why}); IPOPT said {result.ipopt_status}"
        ) from None
    resimulated = {
        "phi_ss": orbit.phi_ss,
        "steady_converged": True,  # periodic_orbit raises where Newton does not converge
        "phi_ss_general": Theory(numeric, gait, environment).phi_ss_general,
        "floquet_max": orbit.floquet_max,
        "orbit_phi0": orbit.phi0,
        "orbit_L0": orbit.L0,
        "orbit_residual": orbit.residual,
        "gravity_law": problem.gravity_law,
    }
    if problem.sharp:
        resimulated.update(_sharp_plateau(numeric, result, gait))
    return resimulated


def _sharp_plateau(numeric, result: OptimalGait, gait) -> dict:
    """The smoothed law's optimum re-evaluated on the sharp Coulomb law's periodic orbit (the
    stick-slip period map): ``phi_ss_sharp`` (rad) and its gap to the NLP's plateau, reported,
    not held to the agreement (the two laws differ by the smoothing); an orbit the sharp law
    does not have is a warning (NaN), never a number."""
    from ..orbits.steady import SteadyStateError, periodic_orbit

    problem = result.problem
    try:
        orbit = periodic_orbit(numeric, gait, problem.environment(numeric), method=problem.scheme)
    except SteadyStateError as why:
        result.warnings.append(
            f"the sharp Coulomb law has no attracting orbit for the optimum of the smoothed law "
            f"(v_s = {problem.v_s:g} rad/s): {why}"
        )
        return {"phi_ss_sharp": math.nan, "floquet_max_sharp": math.nan}
    gap = _relative_gap(result.parts["plateau"], orbit.phi_ss)
    return {
        "phi_ss_sharp": orbit.phi_ss,
        "floquet_max_sharp": orbit.floquet_max,
        "relative_gap_sharp": gap,
    }


def law_range_warnings(result: OptimalGait) -> list:
    """Why the optimum lies outside its gravity law's own range (str each): the small-angle
    well -tau_g (phi - phi_well) stands for the full one -tau_g sin(phi - phi_well) only while
    1 - sin(x) / x, x the orbit's largest |phi - phi_well| at the NLP's nodes, stays below
    :data:`SMALL_ANGLE_ERROR`.  (Under ``full`` and ``layout`` the NLP holds the orbit to
    the well's branch, and the re-simulation checks that it attracts.)"""
    problem = result.problem
    phi = result.states.get("phi")
    if problem.objective != "plateau" or problem.gravity_law != "small_angle" or phi is None:
        return []
    reach = float(np.max(np.abs(np.asarray(phi))))  # phi_well = 0: the Scenario's well
    error = 1 - math.sin(reach) / reach if reach > 0 else 0.0
    if error <= SMALL_ANGLE_ERROR:
        return []
    return [
        f"the orbit reaches |phi| = {reach:.3g} rad, where the well's torque -tau_g sin(phi) is "
        f"{100 * error:.3g} % weaker than the small-angle law's -tau_g phi (more than "
        f"{100 * SMALL_ANGLE_ERROR:g} %): this plateau lies outside the small-angle law's range; "
        "--gravity-law full or layout solves the well itself"
    ]


def _resimulate_reach(numeric, result: OptimalGait) -> dict:
    """Run the manoeuvre through the simulation engine: the path, then a hold at its end, a
    smooth return and a hold at its start, as one periodic Sampled gait simulated to T."""
    from ..dynamics.environment import Environment
    from ..gaits import Sampled
    from ..dynamics.simulate import simulate

    times, shape = result.samples()
    T, first, last = result.period, result.s[:, :1], result.s[:, -1:]
    extra = np.linspace(0, 1, 200, endpoint=False)
    blend = (1 - np.cos(np.pi * extra)) / 2
    tail_t = np.concatenate([T + extra * T / 2, 1.5 * T + extra * T / 2, 2 * T + extra * T / 2])
    tail_s = np.hstack(
        [np.repeat(last, 200, axis=1), last + (first - last) * blend, np.repeat(first, 200, axis=1)]
    )
    gait = Sampled(
        result.names, np.concatenate([times, tail_t]), np.hstack([shape, tail_s]), period=2.5 * T
    )
    run = simulate(numeric, gait, Environment(), T, T / 20000, "rk4", output_dt=T / 100)
    return {
        "phi_end": float(run.phi[-1]),
        "phi_dot_end": float(run.phi_dot[-1]),
        "target": result.problem.target,
    }
