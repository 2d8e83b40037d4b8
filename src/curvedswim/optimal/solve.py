"""optimize(): the Opti problem from a problem, a transcription and an objective; IPOPT;
the re-simulation of the optimum and the agreement check.

Every result is re-simulated by the simulation engine (``simulate``; the plateau
by :func:`curvedswim.steady.periodic_orbit`, the exact steady state of the saved
gait) and both numbers are reported with their relative gap; an optimum whose
re-simulation disagrees with the optimiser's number by more than :data:`AGREEMENT`
(:data:`PLATEAU_AGREEMENT` for the plateau) is refused.  An IPOPT failure raises
:class:`OptimizationError` with its status and is never returned as a result.
"""

from __future__ import annotations

import dataclasses
import math
import time

import casadi as ca
import numpy as np

from ..geometry import region_centre, stokes_bound
from .objectives import force_free_displacement, friction_environment, objective_for
from .problem import SMALLEST_LOOP, GaitProblem, OptimalGait, OptimizationError
from .transcriptions import constrain_winding, transcription_for

__all__ = ["AGREEMENT", "PLATEAU_AGREEMENT", "optimize"]

# relative gap between the optimiser's number and its re-simulation above which it is refused
AGREEMENT = 0.02
# the plateau's, held to 1 %: the NLP's orbit and periodic_orbit share only the model (measured
# gaps ~1e-6 at N = 100, from the Sampled spline through the path and the steps)
PLATEAU_AGREEMENT = 0.01


def optimize(numeric, problem: GaitProblem, resimulate: bool = True) -> OptimalGait:
    """Solve ``problem`` on the numeric model of a layout.

    The saved gait is a C2 spline through the optimum's path, which rings a little
    where s_ddot jumps; if it leaves the layout's box the problem is solved again
    with the margin at the walls widened by twice the overshoot (up to three times).

    Parameters
    ----------
    numeric : curvedswim.numeric.NumericModel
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
    from ..gaits import GaitError

    problem.validate(numeric.layout)
    objective = objective_for(numeric, problem)
    if not objective.periodic:
        result = _solve_reach(numeric, problem)
        if resimulate:
            result.resimulated = _resimulate_reach(numeric, result)
        return result
    warm = None
    if objective.warm_started:
        warm = _solve(numeric, dataclasses.replace(problem, objective="displacement"))
        objective.check_warm_start(warm)
    layout = numeric.layout
    for _ in range(4):
        result = _solve(numeric, problem, warm)
        try:
            result.gait().check_limits(layout)
            break
        except GaitError:  # widen the margin by twice what the spline overshoots, and solve again
            gait = result.gait()
            shape = gait(np.linspace(0, gait.period, 20001))[0]
            excess = np.max(
                np.maximum(layout.lower[:, None] - shape, shape - layout.upper[:, None])
                / (layout.upper - layout.lower)[:, None]
            )
            problem = dataclasses.replace(problem, margin=problem.margin + 2 * max(excess, 0.0))
    else:
        raise OptimizationError(
            f"the optimum's spline leaves the layout's limits even with a margin of "
            f"{problem.margin:g} of the box: use more intervals or a lower a_max"
        )
    if resimulate:
        result.resimulated = _resimulate(numeric, result)
        _check_agreement(result)
    return result


def _solve(numeric, problem: GaitProblem, warm: OptimalGait | None = None) -> OptimalGait:
    """One solve of a periodic objective (``warm``: the kinematic optimum to start from)."""
    layout = numeric.layout
    N = problem.intervals
    objective = objective_for(numeric, problem)
    positive, negative = stokes_bound(numeric)
    if positive == 0 and negative == 0:
        raise OptimizationError(
            f"{layout.name} has zero curvature everywhere in its box: no loop has a "
            "geometric phase to optimise"
        )
    sign_of_region = 1 if positive >= -negative else -1
    direction = problem.direction or _paper_direction(numeric)
    bound = max(positive, -negative)  # the largest |displacement| of one simple loop

    opti = ca.Opti()
    free = problem.period_is_free
    T = opti.variable() if free else problem.period
    path = _transcribe(opti, numeric, problem, T)
    opti.subject_to(path.S[:, N] == path.S[:, 0])
    opti.subject_to(path.V[:, N] == path.V[:, 0])
    if free:
        opti.subject_to(opti.bounded(problem.period_bounds[0], T, problem.period_bounds[1]))
    displacement = force_free_displacement(numeric, path)
    centre = region_centre(numeric, sign_of_region)
    s0, v0, orientation = _initial_guess(
        numeric, problem, problem.period, direction, sign_of_region, centre
    )
    if problem.winding:
        keep_out = (SMALLEST_LOOP * 10 * float(np.min(layout.upper - layout.lower))) ** 2
        constrain_winding(opti, path, centre, orientation, keep_out)
    terms = objective.terms(opti, path, T, displacement, direction)
    # a tiny cost on s_ddot picks one time-parametrisation of the loop: with loose motor limits
    # the displacement alone does not depend on it, and IPOPT would wander along that valley
    opti.minimize(-terms.value + problem.regularization * path.effort())

    if warm is not None:  # the kinematic optimum (the zero gait is a stationary point of some)
        s0, v0 = warm.s, warm.s_dot
        objective.warm_start(opti, terms, warm)
    u0 = np.diff(v0, axis=1) / (problem.period / N)
    objective.initial_states(opti, terms, s0, v0, u0, problem.period)
    opti.set_initial(path.S, s0)
    opti.set_initial(path.V, v0)
    opti.set_initial(path.U, u0)
    if free:
        opti.set_initial(T, problem.period)
    solution, solve_s = _run_ipopt(opti, problem)
    result = _result(
        numeric,
        problem,
        solution,
        path,
        T,
        terms,
        displacement,
        solve_s,
        bound if objective.reports_stokes_bound else None,
    )
    result.parts.update(objective.report(result))
    return result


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
    return transcription_for(problem).transcribe(
        opti,
        len(numeric.names),
        T / problem.intervals,
        layout.lower + margin,
        layout.upper - margin,
        problem.v_max,
        problem.a_max,
    )


def _run_ipopt(opti, problem: GaitProblem):
    """(solution, seconds in IPOPT); an unsuccessful solve raises OptimizationError with its
    status."""
    options = {
        "print_level": 0,
        "max_iter": problem.max_iterations,
        "tol": 1e-10,
        "acceptable_tol": 1e-8,
        "sb": "yes",
    }
    opti.solver("ipopt", {"print_time": False, "expand": True}, options)
    start = time.perf_counter()
    try:
        solution = opti.solve()
    except RuntimeError:
        stats = opti.stats()
        raise OptimizationError(
            f"IPOPT did not solve the {problem.objective} problem: "
            f"{stats.get('return_status', 'unknown')} after {stats.get('iter_count', '?')} "
            "iterations"
        ) from None
    return solution, time.perf_counter() - start


def _result(
    numeric, problem, solution, path, T, terms, displacement, solve_s, bound
) -> OptimalGait:
    stats = solution.stats()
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
    )


def _paper_direction(numeric) -> int:
    from ..environment import Environment
    from ..gaits import paper_gait
    from ..theory import Theory

    try:
        omega_g = Theory(numeric, paper_gait(numeric.layout), Environment(), samples=1024).omega_g
    except Exception:  # noqa: BLE001 - a layout where the paper's gait leaves the box: no default
        return 1
    return -1 if omega_g < 0 else 1


def _initial_guess(numeric, problem, period, direction, sign_of_region, centre):
    """An ellipse about ``centre``, inside the box and the motor limits, going round the way the
    objective wants."""
    layout = numeric.layout
    half = np.minimum(centre - layout.lower, layout.upper - centre)
    omega = 2 * math.pi / period
    turning = omega * problem.initial_turns
    scale = min(
        0.8, problem.v_max / (turning * half.max()), problem.a_max / (turning**2 * half.max())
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
    periodic orbit in the well with the plateau of :func:`curvedswim.steady.periodic_orbit`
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
        )


def _resimulate(numeric, result: OptimalGait) -> dict:
    """Run the optimum (as the Sampled gait a CSV would give) through the simulation engine."""
    from ..environment import Environment
    from ..simulate import simulate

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
        run = simulate(
            numeric,
            gait,
            friction_environment(result.problem),
            cycles * gait.period,
            gait.period / 1000,
            "rk4",
            output_dt=gait.period,
        )
        resimulated["friction_displacement_per_cycle"] = float(np.mean(np.diff(run.phi)[-10:]))
    if result.problem.objective == "plateau":
        resimulated.update(_resimulate_plateau(numeric, result, gait))
    return resimulated


def _resimulate_plateau(numeric, result: OptimalGait, gait) -> dict:
    """The plateau of the saved gait from :func:`curvedswim.steady.periodic_orbit` (its own
    period map: RK4 at dt = 0.01 s on the Sampled spline, Newton, the Floquet multipliers),
    which shares nothing with the NLP but the body's model and the environment, and the
    averaged theory's plateau of the same gait beside it.  An orbit that does not attract (a
    simulation would leave it) or that Newton cannot find refuses the optimum.

    Keys: ``phi_ss`` (rad, the orbit's average of phi: what the NLP's plateau is checked
    against), ``steady_converged`` (True: periodic_orbit raises otherwise), ``phi_ss_general``
    (rad, :class:`~curvedswim.theory.Theory`'s averaged plateau of the saved gait),
    ``floquet_max`` (the largest Floquet modulus, < 1), ``orbit_phi0`` (rad), ``orbit_L0``
    (kg m^2/s), the orbit's state at t = 0, and ``orbit_residual`` (rad, Newton's)."""
    from ..steady import SteadyStateError, periodic_orbit
    from ..theory import Theory
    from .objectives import objective_for

    environment = objective_for(numeric, result.problem).environment()
    try:
        orbit = periodic_orbit(numeric, gait, environment, method="rk4", dt=0.01)
    except SteadyStateError as problem:
        raise OptimizationError(
            f"the plateau optimum is refused: its re-simulation finds no attracting periodic "
            f"orbit ({problem}); IPOPT said {result.ipopt_status}"
        ) from None
    return {
        "phi_ss": orbit.phi_ss,
        "steady_converged": True,  # periodic_orbit raises where Newton does not converge
        "phi_ss_general": Theory(numeric, gait, environment).phi_ss_general,
        "floquet_max": orbit.floquet_max,
        "orbit_phi0": orbit.phi0,
        "orbit_L0": orbit.L0,
        "orbit_residual": orbit.residual,
    }


def _resimulate_reach(numeric, result: OptimalGait) -> dict:
    """Run the manoeuvre through the simulation engine: the path, then a hold at its end, a
    smooth return and a hold at its start, as one periodic Sampled gait simulated to T."""
    from ..environment import Environment
    from ..gaits import Sampled
    from ..simulate import simulate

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
