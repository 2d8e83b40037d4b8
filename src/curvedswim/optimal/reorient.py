"""Reorientation of a free swimmer: from rest to a target orientation in SO(3) and back to
the starting shape at rest, in minimum time or with minimum effort.

A free (``motion = "so3"``) body with zero angular momentum turns with the body angular
velocity Omega = A(s) s_dot, A = -I_locked(s)^-1 M(s), so a closed shape path turns it by a
geometric phase (the falling cat).  :func:`reorient` finds s(t), 0 <= t <= T, from rest at
the start shape to rest there with R(T) = exp(hat(target_rotation)), R(0) = 1, minimising T
(``cost="time"``) or int |s_ddot|^2 dt over a fixed T (``cost="effort"``).  Transcribed as
the group's other problems are:

* the shape path is the double integrator of :class:`.transcriptions.Shooting` (s, s_dot at
  N + 1 nodes, s_ddot constant per interval: s is exactly quadratic between nodes) in the box,
  with |s_dot_j| <= v_max_j at the nodes and |s_ddot_j| <= a_max_j, per shape variable;
* the orientation is a unit quaternion at every node (multiple shooting), carried over each
  interval by :data:`SUBSTEPS` steps of :func:`curvedswim.dynamics.so3.munthe_kaas_step`, the RKMK4
  step simulate_so3 takes (|q| divided out after each), along the interval's quadratic;
* the end condition is the log map: q_err = q_target^* q(T) has zero vector part and
  w >= 0, i.e. log(R_target^T R(T)) = 0 (or |log| <= tolerance: |v(q_err)| <= sin(tol/2)).

The optimum is re-simulated by simulate_so3 on the Sampled spline of its CSV (what
``simulate LAYOUT --gait file:PATH`` replays), with steps 8 times shorter, and refused if it
ends more than :data:`AGREEMENT` of the angle from the target (it misses by the RKMK4 error,
~3e-8 rad at N = 100 on three_tracks_free).  The optimum is local: another initial path may
give another time.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..dynamics import so3
from ..paper import PAPER_PERIOD
from .problem import MAX_INTERVALS, OptimizationError, run_ipopt
from .transcriptions import path_samples
from .transcriptions import Shooting, quadratic

__all__ = ["Reorientation", "ReorientationError", "check_reachable", "interval_map", "reorient"]

COSTS = ("time", "effort")
PATH = ("s", "s_dot", "s_ddot")
SUBSTEPS = 2  # RKMK4 steps per interval in the NLP (its error ~ (T / (N SUBSTEPS))^4)
# samples per interval of the saved spline: twice the other optimal gaits', so that its ringing
# where s_ddot jumps (~ spacing^2) stays inside the margin at the walls
SAMPLES_PER_INTERVAL = 8
RESIMULATION_STEPS_PER_SAMPLE = 2  # simulate_so3's steps per sample of the saved spline
AGREEMENT = 1e-4  # of |target|: the largest re-simulated |log(R_target^T R(T))| (+ tolerance)
EFFORT_PERIODS = 3  # the default duration of the effort problem, in paper gait periods
REGULARIZATION = 1e-8  # weight of int |s_ddot|^2 dt beside T (picks one of equal-time paths)
MARGIN = 1e-4  # of the box kept clear at each wall, for the spline through the path
LOOP_SAMPLES = 128  # points of each candidate loop of the initial guess
# a given initial path is an optimum's: a small barrier keeps IPOPT in its basin (the default
# 0.1 pushes it to the interior and on to another of the many local optima of minimum time)
WARM_START = {"mu_init": 1e-6}


class ReorientationError(OptimizationError):
    """A reorientation that cannot be solved (refused before any work) or whose solve failed."""


def interval_map(model, substeps: int = SUBSTEPS) -> ca.Function:
    """(q (4,), coefficients (3 n,), h) -> q_next (SX): ``substeps`` RKMK4 steps of so3's
    munthe_kaas_step (|q| divided out after each, as simulate_so3 does) at L_s = 0 over h (s)
    of the quadratic path from coefficients = (s, s_dot, s_ddot) (rad, rad/s, rad/s^2)."""
    n = model.n
    q, coefficients, h = ca.SX.sym("q", 4), ca.SX.sym("coefficients", 3 * n), ca.SX.sym("h")
    s0, v0, u = coefficients[:n], coefficients[n : 2 * n], coefficients[2 * n :]
    zero = ca.SX.zeros(3)

    def rates(t, q_stage, L):  # Omega = I^-1 (R^T L_s - J s_dot) at L_s = 0, no torque
        s, s_dot = quadratic(s0, v0, u, t)
        return model.body_velocity(s, s_dot, zero), zero

    step, state = h / substeps, q
    for j in range(substeps):
        following, _ = so3.munthe_kaas_step(
            rates, state, zero, step, lambda fraction, j=j: (j + fraction) * step
        )
        state = following / ca.norm_2(following)
    return ca.Function("reorient_interval", [q, coefficients, h], [state], {"cse": True})


@dataclass
class Reorientation:
    """A shape path from rest at its start back to rest there that turns the body from R = 1
    to exp(hat(target_rotation)).  s, s_dot: (n, N + 1) at t_k = k T / N (rad, rad/s); s_ddot:
    (n, N) per interval (rad/s^2); period: T (s); target_rotation, resimulated_rotation
    (simulate_so3's log R(T)): (3,) rad; mismatch: the re-simulation's |log(R_target^T R(T))|
    (rad); effort: int |s_ddot|^2 dt (rad^2/s^3); quaternion: (N + 1, 4), the NLP's nodes."""

    layout: str
    names: tuple
    cost: str
    target_rotation: np.ndarray
    period: float
    s: np.ndarray
    s_dot: np.ndarray
    s_ddot: np.ndarray
    quaternion: np.ndarray
    v_max: np.ndarray
    a_max: np.ndarray
    effort: float
    ipopt_status: str
    iterations: int
    solve_s: float
    resimulated_rotation: np.ndarray | None = None
    mismatch: float | None = None
    resimulation: dict = field(default_factory=dict)

    @property
    def intervals(self) -> int:
        return self.s_ddot.shape[1]

    @property
    def times(self) -> np.ndarray:
        """The node times t_k = k T / N, (N + 1,), s."""
        return np.linspace(0.0, self.period, self.intervals + 1)

    @property
    def nlp_rotation(self) -> np.ndarray:
        """log R(T) of the NLP's final quaternion, (3,), rad."""
        return so3.rotation_vector(so3.quaternion_to_matrix(self.quaternion[-1]))

    def samples(self, per_interval: int = SAMPLES_PER_INTERVAL):
        """(t (M,), s (n, M)): the exact piecewise-quadratic path at ``per_interval`` points
        per interval, t = T not repeated (the CSV's rows)."""
        return path_samples(self.period, self.s, self.s_dot, self.s_ddot, per_interval)

    def gait(self):
        """The path as the Sampled gait (a periodic C2 spline) its CSV gives back; it starts
        and ends at rest in the start shape, so it closes with s and s_dot continuous."""
        from ..gaits import Sampled

        times, shape = self.samples()
        return Sampled(self.names, times, shape, period=self.period)

    def to_csv(self, path):
        """t (s) and the shape (rad) over the manoeuvre, written atomically, in the columns of
        the other optimal gaits (t and one per shape variable; t = T not repeated), which
        ``--gait file:PATH`` reads."""
        from ..files import write_columns_csv

        times, shape = self.samples()
        write_columns_csv(path, {"t": times, **dict(zip(self.names, shape))})

    def summary(self) -> dict:
        """The result as JSON-able numbers (rad, s); ``times`` and ``values`` (name -> list)
        are the path at the nodes, v_max and a_max None where unlimited."""
        plain = ("layout", "cost", "mismatch", "period", "effort", "intervals")
        plain += ("ipopt_status", "iterations", "solve_s", "resimulation")
        vectors = ("target_rotation", "resimulated_rotation", "nlp_rotation", "times")
        return {
            "objective": "reorient",
            **{key: getattr(self, key) for key in plain},
            **{key: _floats(getattr(self, key)) for key in vectors},
            "values": {name: _floats(row) for name, row in zip(self.names, self.s)},
            "start": _floats(self.s[:, 0]),
            "nlp_mismatch": _mismatch(self.target_rotation, so3.rotation_matrix(self.nlp_rotation)),
            "substeps": SUBSTEPS,
            "method": "shooting",
            **{key: [v if math.isfinite(v) else None for v in _floats(getattr(self, key))]
               for key in ("v_max", "a_max")},
        }  # fmt: skip


def reorient(
    swimmer,
    target_rotation,
    *,
    cost: str = "time",
    intervals: int = 100,
    v_max=None,
    a_max=None,
    period: float | None = None,
    start=None,
    tolerance: float = 0.0,
    max_iterations: int = 3000,
    guess=None,
    resimulate: bool = True,
) -> Reorientation:
    """Turn a free swimmer from R = 1 at rest to R_target = exp(hat(target_rotation)) at rest,
    back in its starting shape, in minimum time or with minimum effort.

    Parameters
    ----------
    swimmer : FreeSwimmer, or a layout name, path or Layout
        A ``motion = "so3"`` swimmer (a rotation_z one is refused: see reach).
    target_rotation : sequence of 3 floats
        The rotation vector of R_target (rad, 0 < |v| < pi), in the frame of R(0) = 1.
    cost : str
        ``"time"``: minimise the duration T (a variable); ``"effort"``: minimise
        int |s_ddot|^2 dt (rad^2/s^3) over the fixed duration ``period``.
    intervals : int
        N, the intervals of the path (8 to MAX_INTERVALS).
    v_max, a_max : float, sequence of n floats, or None
        |s_dot_j| <= v_max_j (rad/s), |s_ddot_j| <= a_max_j (rad/s^2): one number for every
        shape variable or one per variable, in the layout's order (inf: none); None: the
        layout's per-variable ``v_max`` / ``a_max`` keys (inf where absent).  ``time`` needs
        a limit on all shape variables but one, or loops would take no time.
    period : float or None
        ``effort``: the fixed duration T (s), by default EFFORT_PERIODS paper gait periods;
        ``time``: the initial guess's T (default: the planned loops' at the motor limits).
    start : None, ``"free"`` or sequence of n floats
        The start (and end) shape (rad): None, the centre of the layout's box; ``"free"``,
        chosen by the optimiser (as the ``reach`` objective does).
    tolerance : float
        The end condition |log(R_target^T R(T))| <= tolerance (rad); 0: equality.
    max_iterations : int
        IPOPT's iteration limit.
    guess : None, or an object with ``period`` (s), ``s`` and ``s_dot`` (n, M + 1)
        The initial path at M + 1 even node times (a Reorientation, or a reach OptimalGait
        of the same shape variables), resampled onto N intervals (for ``effort``, stretched
        to ``period``) and solved from with a small barrier (WARM_START); None: loops planned
        from the connection (:func:`_initial_path`).
    resimulate : bool
        Re-simulate the saved spline with simulate_so3; refuse it ending more than
        AGREEMENT |target| + tolerance (rad) from the target.

    Returns
    -------
    Reorientation
        ``summary()`` for the numbers, ``to_csv(path)`` for the path.

    Raises
    ------
    ReorientationError
        (an OptimizationError) for a request that cannot be solved, an unreachable target,
        an IPOPT failure (with its status) or a re-simulation that misses the target.
    """
    swimmer = _free_swimmer(swimmer)
    model, layout = swimmer.numeric, swimmer.layout
    target = _target(target_rotation)
    if cost not in COSTS:
        raise ReorientationError(f"cost must be one of {', '.join(COSTS)}, not {cost!r}")
    _check("intervals", intervals, 8, MAX_INTERVALS, int)
    _check("max_iterations", max_iterations, 1, 1e9, int)
    _check("tolerance (rad)", tolerance, 0, np.linalg.norm(target) / 2)
    speeds, accelerations = _limits(layout, "v_max", v_max), _limits(layout, "a_max", a_max)
    unlimited = [n for n, *both in zip(model.names, speeds, accelerations) if min(both) == math.inf]
    if cost == "time" and len(unlimited) >= 2:
        raise ReorientationError(
            f"minimum time needs a speed or acceleration limit (v_max, a_max) on all shape "
            f"variables but one; {', '.join(unlimited)} have none, so loops in their plane "
            "would take no time (the minimum is T -> 0): give limits or use cost='effort'"
        )
    if period is None:
        period = EFFORT_PERIODS * PAPER_PERIOD if cost == "effort" else None
    else:
        _check("period (s)", period, 1e-6, 1e9)
    free_start = isinstance(start, str) and start == "free"
    problem = _Problem(
        model, target, cost, intervals, speeds, accelerations, period,
        _start(layout, None if free_start else start), free_start, tolerance,
        max_iterations, warm=guess is not None,
    )  # fmt: skip
    check_reachable(model, target)
    if guess is None:
        initial = _initial_path(problem)
    else:
        initial = _resampled(guess, intervals, period)
    lower, upper, margin = layout.lower, layout.upper, MARGIN
    for _ in range(4):
        result = _solve(problem, margin, initial)
        shape = result.gait()(np.linspace(0, result.period, 20001))[0]
        excess = np.max(np.maximum(lower - shape.T, shape.T - upper) / (upper - lower))
        if excess <= 0:
            break
        margin += 2 * float(excess)  # the spline rang out of the box: keep further from the walls
    else:
        raise ReorientationError(
            f"the optimum's spline leaves the layout's box even with a margin of {margin:g} of "
            "it at each wall: use more intervals or a lower a_max"
        )
    if resimulate:
        _resimulate(model, result, AGREEMENT * float(np.linalg.norm(target)) + tolerance)
    return result


# a checked request: target (3,) rad, speeds and accelerations (n,), start (n,) rad, period s
_Problem = namedtuple(
    "_Problem", "model target cost intervals speeds accelerations period start free_start "
    "tolerance max_iterations warm",
)  # fmt: skip


def check_reachable(model, target):
    """Refuse (ReorientationError) a target no shape path can reach, from the connection A
    and the curvature F of the SO3Model ``model`` sampled over the box.

    * The body turns only with Omega = A(s) s_dot: when every column A_j(s) lies along one
      axis e, R(t) is a rotation about e, so a target across e is unreachable (the paper
      robot on its own: its z axis decouples).
    * Zero curvature F_ij = d_i A_j - d_j A_i + A_i x A_j everywhere (or fewer than two shape
      variables): the connection is flat and every closed path's holonomy is the identity.
    """
    from ..model.layout_box import shape_samples

    layout, n = model.layout, model.n
    samples = shape_samples(layout)
    count = samples.shape[1]
    columns = np.asarray(model.connection.map(count)(samples))  # (3, count n)
    scale = float(np.max(np.abs(columns)))
    curvature = np.asarray(model.curvature.map(count)(samples)) if model.pairs else np.zeros(1)
    largest = float(np.max(np.abs(curvature)))
    # F ~ A / (box width) + A^2 where it is not zero: rounding sits ~1e-16 of that
    if largest <= 1e-9 * (scale / float(np.min(layout.upper - layout.lower)) + scale**2):
        raise ReorientationError(
            f"{layout.name} cannot reach the target rotation {_vector(target)} rad: its "
            f"curvature is zero over the box (largest |F| {largest:.2g} rad per unit area"
            + ("; one shape variable encloses no area" if n < 2 else "")
            + "): every closed shape path brings the body back to its orientation"
        )
    left, values, _ = np.linalg.svd(columns, full_matrices=False)
    if values[1] <= 1e-9 * values[0]:
        axis = left[:, 0]
        across = target - axis * float(axis @ target)
        if np.linalg.norm(across) > 1e-9 * np.linalg.norm(target):
            raise ReorientationError(
                f"{layout.name} can only turn about {_vector(axis, 4)} (its angular velocity "
                f"A(s) s_dot always lies along it); the target rotation {_vector(target)} rad "
                f"has a part {_vector(across)} rad across that axis, which no path reaches"
            )


# -- the NLP and its re-simulation -----------------------------------------------------------


def _solve(problem: _Problem, margin: float, initial) -> Reorientation:
    """One IPOPT solve in the box less ``margin`` of it at each wall, from ``initial`` =
    (T, s, s_dot (n, N + 1)); a warm one with the small barrier of WARM_START."""
    model, target, cost, N = problem.model, problem.target, problem.cost, problem.intervals
    layout, n, speeds, accelerations = model.layout, model.n, problem.speeds, problem.accelerations
    period, start_shape, tolerance = problem.period, problem.start, problem.tolerance
    guess_T, s0, v0 = initial
    opti = ca.Opti()
    T = opti.variable() if cost == "time" else period
    h = T / N
    box = margin * (layout.upper - layout.lower)
    path = Shooting(N).transcribe(opti, n, h, layout.lower + box, layout.upper - box)
    for j in range(n):  # per motor: ShapePath's limits are one number for all
        if math.isfinite(speeds[j]):
            opti.subject_to(opti.bounded(-speeds[j], path.V[j, :], speeds[j]))
        if math.isfinite(accelerations[j]):
            opti.subject_to(opti.bounded(-accelerations[j], path.U[j, :], accelerations[j]))
    opti.subject_to(path.V[:, 0] == 0)
    opti.subject_to(path.V[:, N] == 0)
    # back in the starting shape: a path that ends elsewhere turns the body without any loop
    # (and could not be replayed as a gait)
    opti.subject_to(path.S[:, N] == path.S[:, 0])
    if not problem.free_start:
        opti.subject_to(path.S[:, 0] == start_shape)
    identity = np.array([1.0, 0.0, 0.0, 0.0])
    Q = opti.variable(4, N + 1)
    opti.subject_to(Q[:, 0] == identity)
    step = interval_map(model)
    coefficients = ca.vertcat(path.S[:, :N], path.V[:, :N], path.U)
    opti.subject_to(Q[:, 1:] == step.map(N)(Q[:, :N], coefficients, h))
    # the log map: log(R_target^T R(T)) = 0 <=> q_target^* q(T) = (+-1, 0, 0, 0); w >= 0: +1
    conjugate = so3.matrix_to_quaternion(so3.rotation_matrix(target)) * [1, -1, -1, -1]
    error = so3._quaternion_product(ca.DM(conjugate), Q[:, N])
    if tolerance > 0:  # |log| = 2 asin(|v|) for w >= 0; scaled to 1: IPOPT relaxes by 1e-8
        opti.subject_to(ca.sumsqr(error[1:] / math.sin(tolerance / 2)) <= 1)
    else:
        opti.subject_to(error[1:] == 0)
    opti.subject_to(error[0] >= 0)
    effort = path.effort()
    if cost == "time":
        opti.subject_to(opti.bounded(1e-3 * guess_T, T, 1e3 * guess_T))
        opti.minimize(T + REGULARIZATION * effort)
        opti.set_initial(T, guess_T)
    else:
        opti.minimize(effort)
    u0 = np.diff(v0, axis=1) / (guess_T / N)
    for variable, value in ((path.S, s0), (path.V, v0), (path.U, u0)):
        opti.set_initial(variable, value)
    nodes = step.mapaccum(N)(identity, np.vstack([s0[:, :N], v0[:, :N], u0]), guess_T / N)
    opti.set_initial(Q, np.hstack([identity[:, None], np.asarray(nodes)]))
    # not expanded: the map keeps one interval's derivatives, which build in a fraction of
    # the time the expanded NLP's take and evaluate about as fast
    solution, solve_s = run_ipopt(
        opti,
        problem.max_iterations,
        lambda status, iterations: ReorientationError(
            f"IPOPT did not solve the reorientation of {layout.name} to {_vector(target)} rad "
            f"(cost {cost}): {status} after {iterations} iterations; the target may be too far "
            "for the box, the limits or the duration"
        ),
        expand=False,
        **(WARM_START if problem.warm else {}),
    )
    stats = solution.stats()
    return Reorientation(
        layout=layout.name,
        names=model.names,
        cost=cost,
        target_rotation=target,
        period=float(solution.value(T)) if cost == "time" else float(period),
        **{key: np.atleast_2d(solution.value(x)) for key, x in zip(PATH, (path.S, path.V, path.U))},
        quaternion=np.asarray(solution.value(Q)).T,
        v_max=speeds,
        a_max=accelerations,
        effort=float(solution.value(effort)),
        ipopt_status=stats["return_status"],
        iterations=int(stats["iter_count"]),
        solve_s=solve_s,
    )


def _resimulate(model, result: Reorientation, agreement: float):
    """simulate_so3 on the saved spline from R = 1, L_s = 0 over T; refuse a final orientation
    more than ``agreement`` rad from the target."""
    from ..dynamics.so3 import simulate_so3

    dt = result.period / (result.intervals * SAMPLES_PER_INTERVAL * RESIMULATION_STEPS_PER_SAMPLE)
    # uncompiled and sampled every few steps: compiling a new spline's steps to C takes longer
    # than the run, and a fold of the whole run per sample minutes to build
    run = simulate_so3(
        model, result.gait(), result.period, dt, output_dt=RESIMULATION_STEPS_PER_SAMPLE * dt,
        compile=False,
    )  # fmt: skip
    result.resimulated_rotation = so3.rotation_vector(run.R[-1])
    result.mismatch = _mismatch(result.target_rotation, run.R[-1])
    keys = ("dt", "steps", "method", "orthogonality_error")
    result.resimulation = {key: getattr(run, key) for key in keys}
    if not result.mismatch <= agreement:
        raise ReorientationError(
            f"the reorientation is refused: its re-simulation ends {result.mismatch:.3g} rad "
            f"from the target (above {agreement:g} rad), at "
            f"{_vector(result.resimulated_rotation)} rad "
            f"for {_vector(result.target_rotation)} rad; IPOPT said {result.ipopt_status}: "
            "use more intervals"
        )


# -- the initial guess: loops reached by spokes from the start, combined by least time ------


def _duration(curve, problem: _Problem) -> float:
    """The duration (s) of a path sigma -> (x, dx/dsigma), sigma in [0, 1], run from rest to
    rest on the cycloid sigma(tau) = tau - sin(2 pi tau) / (2 pi), as short as the motor
    limits allow (sigma' <= 2, |sigma''| <= 2 pi per unit tau); 1 s without limits."""
    sigma = np.linspace(0.0, 1.0, LOOP_SAMPLES + 1)
    dx = curve(sigma)[1]
    rate, bend = np.abs(dx).max(axis=1), np.abs(np.gradient(dx, sigma, axis=1)).max(axis=1)
    need = [
        2 * rate / problem.speeds,
        ((4 * bend + 2 * np.pi * rate) / problem.accelerations) ** 0.5,
    ]
    return float(np.max(need)) if np.max(need) > 0 else 1.0


def _ellipse(centre, a, b, radii, turns):
    """sigma -> (x, dx/dsigma) (n, M) of ``turns`` (signed) turns on the ellipse about
    ``centre`` (n,) in the (s_a, s_b) plane from its entry point centre - radii[0] e_a."""

    def curve(sigma):
        theta = 2 * np.pi * turns * np.atleast_1d(sigma)
        x = np.repeat(np.reshape(centre, (-1, 1)), theta.size, axis=1)
        dx = np.zeros_like(x)
        x[a], x[b] = x[a] - radii[0] * np.cos(theta), x[b] + radii[1] * np.sin(theta)
        dx[a], dx[b] = radii[0] * np.sin(theta), radii[1] * np.cos(theta)
        return x, 2 * np.pi * turns * dx

    return curve


def _spoke(start, end):
    """sigma -> (x, dx/dsigma) (n, M) of the straight line from ``start`` to ``end`` (n,)."""
    start, end = np.reshape(start, (-1, 1)), np.reshape(end, (-1, 1))
    return lambda sigma: (start + (end - start) * sigma, np.repeat(end - start, np.size(sigma), 1))


def _loops(problem: _Problem):
    """[(a, b, centre (n,), radii (2,), holonomy (3,), seconds per turn)]: ellipses in each
    plane (s_a, s_b) about the start and a 3 x 3 grid, 0.9 of the room to the walls; holonomy:
    one turn's rotation log R (rad), the product of exp(hat(A(s) ds)) along it."""
    model, start = problem.model, problem.start
    layout, n = model.layout, model.n
    middle, half = (layout.upper + layout.lower) / 2, (layout.upper - layout.lower) / 2
    sigma = (np.arange(LOOP_SAMPLES) + 0.5) / LOOP_SAMPLES
    grid = [(u, w) for u in (-0.5, 0.0, 0.5) for w in (-0.5, 0.0, 0.5)]
    loops = []
    for a in range(n):
        for b in range(a + 1, n):
            own = tuple((start[[a, b]] - middle[[a, b]]) / half[[a, b]])
            for point in {own, *grid}:
                rho = 0.9 * (1 - np.max(np.abs(point)))
                if rho < 0.05:
                    continue
                centre = start.copy()
                centre[[a, b]] = middle[[a, b]] + np.asarray(point) * half[[a, b]]
                radii = rho * half[[a, b]]
                curve = _ellipse(centre, a, b, radii, 1)
                x, dx = curve(sigma)
                # the map's output is (3, samples n): A(s_k) is columns k n to k n + n - 1
                A = np.asarray(model.connection.map(LOOP_SAMPLES)(x)).reshape(3, LOOP_SAMPLES, n)
                # R = prod exp(hat(A ds)) at the midpoints: with the bracket terms, which for
                # loops across the box are as large as the line integral's differences
                R = np.eye(3)
                for turn in so3.rotation_matrix(np.einsum("akj,jk->ka", A, dx) / LOOP_SAMPLES):
                    R = R @ turn
                holonomy = so3.rotation_vector(R)
                loops.append((a, b, centre, radii, holonomy, _duration(curve, problem)))
    return loops


def _initial_path(problem: _Problem):
    """(T, s (n, N + 1), s_dot) at the node times of the initial guess: the loops of
    :func:`_loops` whose first-order rotations sum to the target in the least time (a linear
    programme; each run whole turns, shrunk to the area it needs), each reached from rest at
    the start by a spoke out and back (no rotation to first order); T is the plan's, or the
    problem's period, every segment stretched to fill it."""
    from scipy.optimize import linprog

    start, N, duration = problem.start, problem.intervals, problem.period
    loops = _loops(problem)
    if not loops:
        raise ReorientationError("the box leaves no room for a loop: nothing to start from")
    H = np.column_stack([loop[4] for loop in loops])
    seconds = np.array([loop[5] for loop in loops])
    plan = linprog(np.concatenate([seconds, seconds]), A_eq=np.hstack([H, -H]), b_eq=problem.target)
    if plan.success:
        amounts = plan.x[: len(loops)] - plan.x[len(loops) :]
    else:  # the loops' first-order rotations do not span the target: the nearest
        amounts = np.linalg.lstsq(H, problem.target, rcond=None)[0]
    segments = []
    for (a, b, centre, radii, _, _), amount in zip(loops, amounts):
        if abs(amount) <= 1e-6 * np.abs(amounts).max():
            continue
        turns = math.ceil(abs(amount))
        radii = radii * math.sqrt(abs(amount) / turns)  # the area each turn needs
        entry = centre.copy()
        entry[a] -= radii[0]
        loop = _ellipse(centre, a, b, radii, int(np.sign(amount)) * turns)
        segments += [_spoke(start, entry), loop, _spoke(entry, start)]
    seconds = [_duration(curve, problem) for curve in segments]
    total = sum(seconds)
    stretch = 1.0 if duration is None else duration / total
    t = np.linspace(0.0, total * stretch, N + 1)
    s = np.repeat(np.reshape(start, (-1, 1)), N + 1, axis=1)
    v = np.zeros_like(s)
    begins = 0.0
    for curve, D in zip(segments, np.multiply(seconds, stretch)):
        inside = (t >= begins) & (t <= begins + D)
        tau = (t[inside] - begins) / D
        s[:, inside], rate = curve(tau - np.sin(2 * np.pi * tau) / (2 * np.pi))
        v[:, inside] = rate * (1 - np.cos(2 * np.pi * tau)) / D
        begins += D
    return total * stretch, s, v


def _resampled(guess, N, duration=None):
    """(T, s, s_dot (n, N + 1)) of a given path (``period`` (s), ``s``, ``s_dot`` at even node
    times) at N + 1 even node times, stretched in time to ``duration`` (s) when given."""
    s, s_dot = np.atleast_2d(guess.s), np.atleast_2d(guess.s_dot)
    old, new = np.linspace(0, 1, s.shape[1]), np.linspace(0, 1, N + 1)
    stretch = 1.0 if duration is None else guess.period / duration  # s_dot scales by 1 / it
    resample = lambda rows: np.vstack([np.interp(new, old, row) for row in rows])  # noqa: E731
    return guess.period / stretch, resample(s), resample(s_dot) * stretch


# -- small helpers ---------------------------------------------------------------------------


def _free_swimmer(swimmer):
    from ..swimmer import Swimmer

    swimmer = Swimmer.from_layout(swimmer)
    if swimmer.motion != "so3":
        raise ReorientationError(
            f"reorient is for free (so3) layouts, turning in SO(3); {swimmer.name} is a "
            f"{swimmer.motion} layout: use optimize's reach objective to turn it about z"
        )
    return swimmer


def _numbers(value, count=None):
    """``value`` as a flat float array (of ``count`` numbers when given), or None."""
    try:
        array = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return None
    return array if count is None or array.shape == (count,) else None


def _target(target_rotation) -> np.ndarray:
    target = _numbers(target_rotation, 3)
    if target is None or not 0 < np.linalg.norm(target) < math.pi:  # nan and inf fail too
        raise ReorientationError(
            "target_rotation must be a rotation vector of three numbers (rad), its angle above "
            f"0 and below pi (the log map's range), not {target_rotation!r}"
        )
    return target


def _limits(layout, key: str, value) -> np.ndarray:
    """One limit per shape variable: the layout's own (None), one number or n numbers."""
    n = len(layout.shape)
    if value is None:
        return np.array([float(getattr(variable, key)) for variable in layout.shape])
    limits = _numbers(value)
    if limits is not None and limits.size == 1:
        limits = np.full(n, limits[0])
    if limits is None or limits.shape != (n,) or not np.all(limits > 0):
        raise ReorientationError(
            f"{key} must be a positive number or {n} of them, one per shape variable "
            f"({', '.join(v.name for v in layout.shape)}; inf: none), not {value!r}"
        )
    return limits


def _start(layout, start) -> np.ndarray:
    if start is None:
        return (layout.lower + layout.upper) / 2
    shape, wall = _numbers(start, len(layout.shape)), MARGIN * (layout.upper - layout.lower)
    if shape is None or not np.all((layout.lower + wall <= shape) & (shape <= layout.upper - wall)):
        raise ReorientationError(
            f"start must be None (the box's centre), 'free' or {len(layout.shape)} numbers "
            f"(rad) inside the box of {layout.name}, {MARGIN:g} of it from the walls, not "
            f"{start!r}"
        )
    return shape


def _check(name, value, low, high, kind=(int, float)):
    """Refuse ``value`` unless it is a number of ``kind`` (not a bool) in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, kind) or not low <= value <= high:
        whole = "a whole number" if kind is int else "a number"
        raise ReorientationError(f"{name} must be {whole} from {low:g} to {high:g}, not {value!r}")


def _mismatch(target, R) -> float:
    """|log(R_target^T R)| (rad)."""
    return float(np.linalg.norm(so3.rotation_vector(so3.rotation_matrix(target).T @ R)))


def _vector(values, digits: int = 6) -> str:
    return "(" + ", ".join(f"{v:.{digits}g}" for v in values) + ")"


def _floats(values):
    return None if values is None else [float(v) for v in np.ravel(values)]
