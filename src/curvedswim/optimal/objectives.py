"""The objectives, one class each, built from the shared pieces of the path.

* ``displacement`` (:class:`Displacement`): force-free phi per cycle,
  int -A(s).s_dot / I(s) dt (L = 0);
* ``speed`` (:class:`Speed`): displacement / T with T free;
* ``plateau`` (:class:`Plateau`): the exact plateau in the gravity well with the
  problem's friction (the Environment ``simulate`` builds from the same settings, a sharp
  Coulomb law smoothed), under its gravity law (small_angle, full or layout),
  phi_bar = Phi(T) / T on the body's periodic orbit, whose states phi, L and
  Phi = int phi dt are NLP variables at the nodes (RK4 between them, phi(T) = phi(0),
  L(T) = L(0); under full and layout held to the well's own branch and made to
  attract).  ``allow_ratchet=False`` holds the averaged theory's ratchet F(0) at 0 and
  keeps the friction-driven part of the same gait's motion without the well from helping
  (as ``dynamic``).  The averaged theory's plateau F(L_ss) / tau_g and its split into
  F(0) / tau_g (the ratchet) and the rest (:func:`averaged_plateau`) are reported beside
  it (they are not exact);
* ``dynamic`` (:class:`Dynamic`): the full dynamics with the problem's friction (no
  well): a periodic orbit of L (L(T) = L(0)) on which phi advances each cycle by the
  geometric part int -A.s_dot / I dt plus the friction-driven part int L / I dt (both
  reported); ``allow_ratchet=False`` keeps the friction-driven part from helping.
  Warm-started from the kinematic optimum, with L from a simulation of it;
* ``reach`` (:class:`Reach`): from rest, force-free, reach phi = target and stop, back
  in the starting shape, in minimum time (T free; the path is not periodic;
  warm-started from the loop optimum played as many times as the target needs).

Each objective's :meth:`Objective.terms` adds its own variables and constraints to the
Opti problem and returns the number to maximise (or, for ``reach``, minimise) with
the parts reported beside it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..dynamics.body import body_rates, gait_terms
from ..dynamics.schemes import fixed_step
from .problem import OBJECTIVES, SAMPLES_PER_INTERVAL, OptimizationError
from .transcriptions import ShapePath, quadratic

__all__ = [
    "DYNAMIC_SUBSTEPS",
    "Displacement",
    "Dynamic",
    "OBJECTIVE_CLASSES",
    "Objective",
    "PLATEAU_SUBSTEPS",
    "Plateau",
    "Reach",
    "Speed",
    "Terms",
    "averaged_friction",
    "averaged_plateau",
    "check_smoothing",
    "force_free_displacement",
    "friction_environment",
    "objective_for",
]

DYNAMIC_SUBSTEPS = 2  # scheme steps per interval of the dynamic objective's periodic orbit of L
PLATEAU_SUBSTEPS = 2  # scheme steps per interval of the plateau objective's periodic orbit
# the largest Floquet modulus the plateau's orbit may have under the full and layout wells: a
# transient shrinks by at least 5 % per cycle (the supremum of the plateau sits on the fold,
# modulus 1, where the orbit neither attracts nor can be found by Newton)
FLOQUET_LIMIT = 0.95


def force_free_displacement(numeric, path: ShapePath):
    """phi's advance along the path with L = 0: int -A(s).s_dot / I(s) dt (rad)."""
    return path.integral(lambda s, v: -numeric.internal_momentum(s, v) / numeric.inertia_zz(s))


def friction_environment(problem, numeric):
    """The friction of the problem as the NLP solves it (a sharp Coulomb law smoothed), as an
    Environment without the well (:meth:`GaitProblem.nlp_environment`)."""
    return problem.nlp_environment(numeric, well=False)


def check_smoothing(numeric, problem, gait, substeps):
    """Refuse a smoothing speed v_s that the RK4 steps cannot resolve (a law with a Coulomb
    part, smooth or sharp: the NLP solves the smoothed law; viscous friction has no v_s).

    The law -tau_C (2/pi) atan(phi_dot / v_s) turns over within |phi_dot| ~ v_s, and phi_dot =
    (L - a) / I passes 0 at a rate ~ |a_dot| / I.  One RK4 step of h / ``substeps`` moves
    phi_dot by |a_dot| / I times that step; if v_s is smaller, the law is a step inside one RK4
    step: the NLP's friction impulse is then a property of the grid, not of the law, and its
    derivative in L (~ tau_C / (v_s I)) is huge at one step and zero at the next, which IPOPT
    cannot follow.  The rate is that of ``gait``, the loop the optimum starts from, at
    SAMPLES_PER_INTERVAL points per interval.
    """
    samples = problem.intervals * SAMPLES_PER_INTERVAL
    s, s_dot, s_ddot = gait(np.arange(samples) * gait.period / samples)
    rate = np.asarray(numeric.internal_momentum_rate(s, s_dot, s_ddot)).ravel()
    inertia = np.asarray(numeric.inertia_zz(s)).ravel()
    if problem.friction not in ("smooth", "coulomb"):
        return
    step = gait.period / (problem.intervals * substeps)
    floor = float(np.max(np.abs(rate) / inertia)) * step
    if problem.v_s < floor:
        raise OptimizationError(
            f"v_s = {problem.v_s:g} rad/s is below {floor:.3g} rad/s, the change of phi_dot "
            f"over one RK4 step ({step:.3g} s at {problem.intervals} intervals) of the "
            f"{problem.objective} objective: the smoothed law is a step the NLP cannot resolve; "
            "raise v_s or the intervals (the floor falls as 1 / intervals), or simulate the sharp "
            "law (--friction coulomb) with the gait"
        )


@dataclass
class Terms:
    """An objective's contribution: ``value`` (an expression, or T for ``reach``), the
    ``parts`` reported beside it (name -> expression or number), for ``dynamic`` the node
    variables of L (``momentum``) to warm-start, and ``states`` (name -> a row of node
    expressions) kept in the result (``OptimalGait.states``)."""

    value: object
    parts: dict = field(default_factory=dict)
    momentum: object = None
    states: dict = field(default_factory=dict)


class Objective:
    """The base of the objectives: what :func:`optimize` asks of each."""

    name = ""  # the GaitProblem.objective that picks it
    # the GaitProblem's environment settings the objective solves with (the CLI refuses the
    # others' flags set away from their defaults): () is force-free
    environment_settings: tuple = ()
    periodic = True  # the path closes on itself (s and s_dot) and keeps to one turn (winding)
    maximise = True  # False: the value is minimised
    reports_stokes_bound = False  # the result carries the Stokes bound for comparison
    warm_started = False  # solved from the displacement optimum of the same problem

    def __init__(self, numeric, problem):
        self.numeric, self.problem = numeric, problem

    def terms(self, opti, path: ShapePath, T, displacement, direction) -> Terms:
        """Add this objective's variables and constraints; ``displacement`` is the force-free
        one of the path, ``direction`` the sign of phi wanted."""
        raise NotImplementedError

    def check_warm_start(self, warm):
        """Refuse (OptimizationError) a problem the warm start shows cannot be solved."""

    def warm_start(self, opti, terms: Terms, warm):
        """Set the initial values of this objective's own variables from the warm start."""

    def initial_states(self, opti, terms: Terms, s, s_dot, s_ddot, period):
        """Set the initial values of this objective's own variables from the initial path
        (s, s_dot (n, N + 1), s_ddot (n, N) at the nodes, period in s)."""

    def report(self, result) -> dict:
        """Parts computed on the solved result (numbers), added to ``result.parts``."""
        return {}


class Displacement(Objective):
    """Force-free phi per cycle in the wanted direction (T fixed unless ``free_period``)."""

    name = "displacement"
    reports_stokes_bound = True

    def terms(self, opti, path, T, displacement, direction):
        return Terms(direction * displacement)


class Speed(Objective):
    """Force-free phi per cycle over T, in the wanted direction; T free within its bounds."""

    name = "speed"
    reports_stokes_bound = True

    def terms(self, opti, path, T, displacement, direction):
        return Terms(direction * displacement / T)


def averaged_friction(numeric, problem, path: ShapePath, T, L):
    """F(L) / tau_g (rad): the NLP's friction law averaged over the period by the path's
    Gauss points on phi_dot = (L - A.s_dot) / I for one constant L (kg m^2/s), over the
    well's tau_g = m_s g R sin(theta_g) (the small-angle well's stiffness, whatever the law);
    an expression of the path's variables, or a number for a path of numbers."""
    from ..dynamics.environment import GravityWell

    law = friction_environment(problem, numeric).friction
    tau_g = GravityWell(problem.theta_g, numeric.total_mass, numeric.radius).tau_g
    value = path.integral(lambda s, v: law.torque(numeric.phi_dot(s, v, L))) / T / tau_g
    return float(value) if isinstance(value, ca.DM) else value


def averaged_plateau(numeric, problem, path: ShapePath, T, displacement) -> dict:
    """The averaged theory's plateau and its split on a path of numbers (rad): F(L_ss) / tau_g
    (``plateau_averaged``) with L_ss = -<I0> omega_g, F(0) / tau_g (``ratchet``, what friction
    does with the body's momentum held at zero: the gait moves one way faster than the other)
    and their difference (``geometric``); F as in :func:`averaged_friction`."""
    inverse_inertia = float(path.integral(lambda s, v: 1 / numeric.inertia_zz(s))) / T  # 1/<I0>
    L_ss = -displacement / T / inverse_inertia
    plateau = averaged_friction(numeric, problem, path, T, L_ss)
    ratchet = averaged_friction(numeric, problem, path, T, 0.0)
    return {"plateau_averaged": plateau, "ratchet": ratchet, "geometric": plateau - ratchet}


class Plateau(Objective):
    """phi_bar = Phi(T) / T (rad), the exact average of phi over a period on the periodic
    orbit of the body in the gravity well, in the problem's Environment as the NLP solves it
    (:meth:`GaitProblem.nlp_environment`: the one ``simulate`` and ``steady`` build from the
    same settings, a sharp Coulomb law smoothed with v_s), under its gravity law.

    Under ``full`` and ``layout`` the well's torque is bounded (by tau_g) and repeats every
    2 pi: phi and phi + 2 pi are the same orientation, the hill between two wells has
    periodic orbits too (they repel), and past the fold where friction's push exceeds the
    well's largest torque there is no orbit at all.  Left alone, the NLP climbs to the hill's
    top (measured: phi_bar = -pi on paper2022, an orbit no simulation stays on).  So the orbit
    is held to the well's own branch, |phi - phi_well| < pi at the nodes, and made to attract:
    every Floquet multiplier of the NLP's own period map (the product of its interval maps'
    Jacobians in (phi, L)) lies within :data:`FLOQUET_LIMIT` (Jury's conditions on the
    monodromy matrix M: |det M| <= rho^2, |tr M| <= rho + det M / rho).  The plateau is then
    the largest whose orbit attracts at that rate; it lies on that limit when the fold is
    what bounds it.  (The small-angle well has neither fold nor hill: no such constraint.)

    The orbit's states phi (rad), L (kg m^2/s) and the quadrature Phi = int phi dt (rad s)
    are NLP variables at the N + 1 nodes; the body's right-hand side
    (:func:`curvedswim.dynamics.body.body_rates`, friction and well) is stepped by RK4
    (:data:`PLATEAU_SUBSTEPS` steps per interval) along each interval's exact quadratic path
    from node k to node k + 1, with Phi(0) = 0 and the periodicity phi(T) = phi(0),
    L(T) = L(0).  In a well with friction the orbit is a fixed point of the period map, so
    these constraints pick the steady state itself, not a transient.  The states start on
    the periodic orbit of the initial loop (:meth:`initial_states`).

    ``allow_ratchet=False`` forbids friction-driven propulsion twice over.  The averaged
    theory's ratchet F(0) / tau_g is held at 0 as before (played with the body's momentum held
    at zero, the gait draws no net friction torque); alone, it does not stop the exact orbit
    ratcheting (measured at the paper gait's motor limits: -1.10 rad with it, -1.145 rad
    without).  So, as ``dynamic`` does, the friction-driven part of the same gait's motion
    without the well must not help either: on the periodic orbit of L with the friction alone
    (more NLP states, the same steps), phi's advance per cycle minus the force-free one,
    int L / I dt (``friction_driven_per_cycle``), is not in the wanted direction.

    Reported beside the exact ``plateau`` (and the orbit's start ``phi0``, ``L0``), computed
    on the optimum after the solve: the averaged theory's ``plateau_averaged`` and its split
    ``ratchet`` + ``geometric`` (:func:`averaged_plateau`; they sum to ``plateau_averaged``,
    not to ``plateau``: the exact orbit has no such split).
    """

    name = "plateau"
    environment_settings = ("friction", "gravity_law")

    @property
    def scale(self) -> float:
        """I at the box's centre (kg m^2): L / scale (rad/s) is the NLP's state, of the size of
        phi's, so IPOPT sees like-sized variables and residuals."""
        layout = self.numeric.layout
        return float(self.numeric.inertia_zz((layout.lower + layout.upper) / 2))

    def environment(self, which="well"):
        """The NLP's friction and the problem's gravity well (``well``), or the friction alone
        (``free``), as an Environment (:meth:`GaitProblem.nlp_environment`)."""
        return self.problem.nlp_environment(self.numeric, well=which == "well")

    def terms(self, opti, path, T, displacement, direction):
        self.orbits, self.monodromy = {}, None
        well = self._orbit(opti, path, "well")
        opti.subject_to(well[:2, -1] == well[:2, 0])  # phi(T) = phi(0), L(T) = L(0)
        if self.problem.gravity_law != "small_angle":  # the well's own branch (class docstring)
            phi_well = self.environment().potential.phi_well
            opti.subject_to(opti.bounded(phi_well - math.pi, well[0, :], phi_well + math.pi))
            self._attract(opti, path, well)
        plateau = well[2, -1] / T
        parts = {"plateau": plateau, "phi0": well[0, 0], "L0": well[1, 0] * self.scale}
        states = {"phi": well[0, :], "L": well[1, :] * self.scale, "Phi": well[2, :]}
        if not self.problem.allow_ratchet:
            # the averaged ratchet held at 0 as before, and the exact criterion beside it
            opti.subject_to(averaged_friction(self.numeric, self.problem, path, T, 0.0) == 0)
            free = self._orbit(opti, path, "free")
            opti.subject_to(free[1, -1] == free[1, 0])  # L(T) = L(0); phi drifts
            friction_part = free[0, -1] - displacement
            opti.subject_to(direction * friction_part <= 0)
            parts["friction_driven_per_cycle"] = friction_part
            states.update(phi_free=free[0, :], L_free=free[1, :] * self.scale)
        return Terms(direction * plateau, parts, states=states)

    def _attract(self, opti, path, states, limit=FLOQUET_LIMIT):
        """Hold the Floquet multipliers of the orbit ``states`` (3, N + 1) within ``limit``:
        the monodromy matrix M (2, 2) is the product of the interval maps' Jacobians in
        (phi, L / scale) at the nodes (a similarity of (phi, L)'s: the same multipliers),
        carried node to node by NLP variables M_k (M_0 = 1, M_{k+1} = J_k M_k: each
        constraint local, as the orbit's own, so IPOPT's Hessian stays sparse)."""
        N = path.intervals
        interval = self.interval_map("well")
        x, c, h = ca.SX.sym("x", 3), ca.SX.sym("c", interval.size1_in(1)), ca.SX.sym("h")
        carried = ca.SX.sym("M", 4)  # M_k, column by column
        jacobian = ca.jacobian(interval(x, c, h), x)[:2, :2]
        step = ca.Function(
            "plateau_monodromy_step",
            [x, c, h, carried],
            [ca.reshape(jacobian @ ca.reshape(carried, 2, 2), 4, 1)],
        )
        monodromy = opti.variable(4, N + 1)
        coefficients = ca.vertcat(path.S[:, :N], path.V[:, :N], path.U)
        opti.subject_to(monodromy[:, 0] == ca.DM([1, 0, 0, 1]))
        opti.subject_to(
            monodromy[:, 1:] == step.map(N)(states[:, :N], coefficients, path.h, monodromy[:, :N])
        )
        self.monodromy = (monodromy, step)
        end = ca.reshape(monodromy[:, N], 2, 2)
        det, trace = ca.det(end), ca.trace(end)
        opti.subject_to(opti.bounded(-(limit**2), det, limit**2))
        opti.subject_to(trace <= limit + det / limit)
        opti.subject_to(-trace <= limit + det / limit)

    def _orbit(self, opti, path, which):
        """The node states (3, N + 1) of the orbit in the well (``well``) or with the friction
        alone (``free``), tied node to node by the interval map, from Phi(0) = 0 (and
        phi(0) = 0 for ``free``); the periodicity is the caller's."""
        N = path.intervals
        states = opti.variable(3, N + 1)  # phi (rad), L / scale (rad/s), Phi (rad s)
        coefficients = ca.vertcat(path.S[:, :N], path.V[:, :N], path.U)
        ends = self.interval_map(which).map(N)(states[:, :N], coefficients, path.h)
        opti.subject_to(states[:, 1:] == ends)
        opti.subject_to(states[2, 0] == 0)
        if which == "free":
            opti.subject_to(states[0, 0] == 0)
        self.orbits[which] = states
        return states

    def interval_map(self, which="well", substeps=PLATEAU_SUBSTEPS):
        """(x_k (3,), coefficients (3 n,), h) -> x_{k+1}: the problem's scheme (RK4) over one
        interval of the exact quadratic path (coefficients: s, s_dot, s_ddot at its start), an
        SX Function; x = (phi, L / scale, Phi), in :meth:`environment` ``which`` (the gait
        terms carry the mass moment where its well takes it)."""
        n = len(self.numeric.names)
        environment = self.environment(which)
        rates = body_rates(environment, ca.SX(0, 1))
        interval = ca.SX.sym("interval", 3 * n)
        h = ca.SX.sym("h")

        def shape_path(tau):
            s, s_dot = quadratic(interval[:n], interval[n : 2 * n], interval[2 * n :], tau)
            return s, s_dot, interval[2 * n :]

        terms = gait_terms(self.numeric, shape_path, interval, environment)
        scale = np.array([1.0, self.scale, 1.0])
        x = ca.SX.sym("x", 3)
        state, step = x * scale, h / substeps
        for j in range(substeps):

            def rhs(y, fraction, start=j * step):
                at = terms(start + fraction * step, interval)
                return rates(ca.vertcat(y, 0), at, ca.DM(0, 1))[:3]

            state = fixed_step(rhs, state, step, self.problem.scheme)
        return ca.Function(f"plateau_interval_{which}", [x, interval, h], [state / scale])

    def initial_states(self, opti, terms, s, s_dot, s_ddot, period):
        """Start the states on the periodic orbits of the initial path (s, s_dot (n, N + 1),
        s_ddot (n, N)): each orbit's start from :func:`curvedswim.orbits.steady.periodic_orbit` on
        the path as a gait, carried from node to node by the NLP's own interval map (so the
        start is nearly feasible).  A v_s the steps cannot resolve is refused first."""
        from ..orbits.steady import SteadyStateError, periodic_orbit
        from .problem import path_gait

        gait = path_gait(self.numeric.names, period, s, s_dot, s_ddot)
        check_smoothing(self.numeric, self.problem, gait, PLATEAU_SUBSTEPS)
        N = s_ddot.shape[1]
        coefficients = np.vstack([s[:, :N], s_dot[:, :N], s_ddot])
        for which, states in self.orbits.items():
            try:
                orbit = periodic_orbit(self.numeric, gait, self.environment(which))
                start = [orbit.phi0 if which == "well" else 0.0, orbit.L0 / self.scale, 0.0]
            except SteadyStateError:  # from rest IPOPT still converges, if more slowly
                start = [0.0, 0.0, 0.0]
            nodes = self.interval_map(which).mapaccum(N)(
                start, coefficients, np.full((1, N), period / N)
            )
            nodes = np.hstack([np.c_[start], np.asarray(nodes)])
            opti.set_initial(states, nodes)
            if which == "well" and self.monodromy is not None:
                monodromy, step = self.monodromy
                carried = [np.array([1.0, 0.0, 0.0, 1.0])]
                for k in range(N):
                    carried.append(
                        step(nodes[:, k], coefficients[:, k], period / N, carried[-1])
                        .full()
                        .ravel()
                    )
                opti.set_initial(monodromy, np.column_stack(carried))

    def report(self, result) -> dict:
        """The averaged theory's parts on the optimum (:func:`averaged_plateau`)."""
        N = result.s_ddot.shape[1]
        path = ShapePath.of(result.s, result.s_dot, result.s_ddot, result.period / N)
        return averaged_plateau(
            self.numeric, self.problem, path, result.period, result.displacement
        )


class Dynamic(Objective):
    """phi's advance per cycle on a periodic orbit of L with the problem's friction as the NLP
    solves it (a sharp Coulomb law smoothed; no well): the body's right-hand side
    (:func:`curvedswim.dynamics.body.body_rates`) stepped by the problem's scheme (RK4,
    :func:`curvedswim.dynamics.schemes.fixed_step`) along each interval's exact quadratic path."""

    name = "dynamic"
    environment_settings = ("friction",)
    warm_started = True

    def terms(self, opti, path, T, displacement, direction):
        total, L_nodes = self._orbit(opti, path)
        friction_part = total - displacement  # int L / I dt: what friction's momentum adds
        if not self.problem.allow_ratchet:
            opti.subject_to(direction * friction_part <= 0)
        return Terms(
            direction * total,
            {
                "displacement_per_cycle": total,
                "geometric": displacement,
                "friction_driven": friction_part,
            },
            momentum=L_nodes,
        )

    def _orbit(self, opti, path, substeps=DYNAMIC_SUBSTEPS):
        """(phi's advance per cycle, the L node variables (1, N + 1)), with L(T) = L(0)."""
        n, N = len(self.numeric.names), path.intervals
        rates = body_rates(friction_environment(self.problem, self.numeric), ca.SX(0, 1))
        interval = ca.SX.sym("interval", 3 * n)  # s, s_dot and s_ddot of one interval

        def shape_path(tau):  # tau: the time into the interval
            s, s_dot = quadratic(interval[:n], interval[n : 2 * n], interval[2 * n :], tau)
            return s, s_dot, interval[2 * n :]

        terms = gait_terms(self.numeric, shape_path, interval)
        L_nodes = opti.variable(1, N + 1)
        opti.subject_to(L_nodes[0, N] == L_nodes[0, 0])
        total = 0
        step = path.h / substeps
        for k in range(N):
            coefficients = ca.vertcat(path.S[:, k], path.V[:, k], path.U[:, k])
            state = ca.vertcat(0, L_nodes[0, k])  # (phi, L); the quadratures Phi, Lambda left out
            for j in range(substeps):

                def rhs(x, fraction, start=j * step, coefficients=coefficients):
                    at = terms(start + fraction * step, coefficients)
                    return rates(ca.vertcat(x, 0, 0), at, ca.DM(0, 1))[:2]

                state = fixed_step(rhs, state, step, self.problem.scheme)
            opti.subject_to(L_nodes[0, k + 1] == state[1])
            total += state[0]
        return total, L_nodes

    def check_warm_start(self, warm):
        check_smoothing(self.numeric, self.problem, warm.gait(), DYNAMIC_SUBSTEPS)

    def warm_start(self, opti, terms, warm):
        """L at the nodes once the warm start has run long enough with the friction (simulation)."""
        from ..dynamics.simulate import simulate

        gait = warm.gait()
        cycles = 40
        N = warm.s_ddot.shape[1]
        run = simulate(
            self.numeric,
            gait,
            friction_environment(self.problem, self.numeric),
            cycles * gait.period,
            gait.period / (4 * N),
            self.problem.scheme,
            output_dt=gait.period / N,
        )
        opti.set_initial(terms.momentum, run.L[-(N + 1) :])


class Reach(Objective):
    """From rest (s_dot = 0, phi = 0, L = 0) to phi = target at rest (s_dot = 0) and back in the
    starting shape, in minimum time, force-free; the starting shape is free.  Started from the
    optimum loop of the same limits (:meth:`loop_problem`, :meth:`start_from`)."""

    name = "reach"
    periodic = False
    maximise = False

    def loop_problem(self):
        """The displacement problem whose optimum, played a few times, is the initial guess."""
        problem = self.problem
        return dataclasses.replace(
            problem,
            objective="displacement",
            intervals=max(20, problem.intervals // 8),
            direction=1 if problem.target > 0 else -1,
        )

    def start_from(self, loop):
        self.loop = loop
        self.turns = max(1, math.ceil(abs(self.problem.target) / abs(loop.displacement) * 1.2))

    def terms(self, opti, path, T, displacement, direction):
        problem, N = self.problem, path.intervals
        opti.subject_to(path.V[:, 0] == 0)
        opti.subject_to(path.V[:, N] == 0)
        # back to the starting shape: otherwise moving the masses across their tracks once would
        # turn the body without any swimming (phi = -Delta(alpha)/I)
        opti.subject_to(path.S[:, N] == path.S[:, 0])
        opti.subject_to(displacement == problem.target)
        opti.subject_to(
            opti.bounded(problem.period_bounds[0], T, self.turns * problem.period_bounds[1])
        )
        return Terms(T, {"turns_of_the_initial_guess": self.turns})

    def initial_guess(self):
        """(T, s (n, N + 1), s_dot): the loop optimum played ``turns`` times."""
        loop, N = self.loop, self.problem.intervals
        guess_T = self.turns * loop.period
        t = np.linspace(0, guess_T, N + 1)
        times, shape = loop.samples()
        phase = t % loop.period
        s0 = np.vstack(
            [np.interp(phase, times, shape[j], period=loop.period) for j in range(shape.shape[0])]
        )
        return guess_T, s0, np.gradient(s0, t, axis=1)


OBJECTIVE_CLASSES = {cls.name: cls for cls in (Displacement, Speed, Plateau, Dynamic, Reach)}
assert tuple(OBJECTIVE_CLASSES) == OBJECTIVES


def objective_for(numeric, problem) -> Objective:
    """The objective ``problem.objective`` names, on the numeric model of a layout."""
    return OBJECTIVE_CLASSES[problem.objective](numeric, problem)
