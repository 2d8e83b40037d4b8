"""The objectives, one class each, built from the shared pieces of the path.

* ``displacement`` (:class:`Displacement`): force-free phi per cycle,
  int -A(s).s_dot / I(s) dt (L = 0);
* ``speed`` (:class:`Speed`): displacement / T with T free;
* ``plateau`` (:class:`Plateau`): the plateau of the averaged theory in the gravity
  well, F(L_ss) / tau_g with L_ss = -<I0> omega_g and F the smoothed Coulomb law
  averaged over the period (the general averaged law of ``theory.py``, smooth, so
  IPOPT can use it).  Its part F(0) / tau_g is friction-driven (a ratchet, there
  even without geometric phase); ``allow_ratchet=False`` holds it at 0;
* ``dynamic`` (:class:`Dynamic`): the full dynamics with the smoothed Coulomb law (no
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

from ..body import body_rates, gait_terms
from ..schemes import fixed_step
from .problem import OBJECTIVES, OptimizationError
from .transcriptions import ShapePath, quadratic

__all__ = [
    "DYNAMIC_SUBSTEPS",
    "Displacement",
    "Dynamic",
    "OBJECTIVE_CLASSES",
    "Objective",
    "Plateau",
    "Reach",
    "Speed",
    "Terms",
    "force_free_displacement",
    "friction_environment",
    "objective_for",
]

DYNAMIC_SUBSTEPS = 2  # RK4 steps per interval of the dynamic objective's periodic orbit of L


def force_free_displacement(numeric, path: ShapePath):
    """phi's advance along the path with L = 0: int -A(s).s_dot / I(s) dt (rad)."""
    return path.integral(lambda s, v: -numeric.internal_momentum(s, v) / numeric.inertia_zz(s))


def friction_environment(problem):
    """The smoothed Coulomb law of the dynamic objective, as an Environment (no well)."""
    from ..environment import Environment, SmoothCoulomb

    return Environment(SmoothCoulomb(problem.tau_c, problem.v_s))


@dataclass
class Terms:
    """An objective's contribution: ``value`` (an expression, or T for ``reach``), the
    ``parts`` reported beside it (name -> expression or number) and, for ``dynamic``, the
    node variables of L (``momentum``) to warm-start."""

    value: object
    parts: dict = field(default_factory=dict)
    momentum: object = None


class Objective:
    """The base of the objectives: what :func:`optimize` asks of each."""

    name = ""  # the GaitProblem.objective that picks it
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


class Plateau(Objective):
    """(F(L_ss), F(0)) / tau_g (rad): the smoothed Coulomb law averaged over the period at
    L = L_ss = -<I0> omega_g, and at L = 0.  F(0) is what friction does with no geometric
    phase at all (a ratchet: the gait moves one way faster than the other).

    This is the averaged theory, not a motion: the law is evaluated at the Gauss points on
    phi_dot = (L - A.s_dot) / I for one constant L, so the body's right-hand side and a
    step do not enter.
    """

    name = "plateau"

    def terms(self, opti, path, T, displacement, direction):
        from ..environment import GravityWell

        numeric, problem = self.numeric, self.problem
        inverse_inertia = sum(w / numeric.inertia_zz(s) for s, _, w in path.points) / T  # 1 / <I0>
        omega_g = displacement / T
        # L_ss as a variable of its own: written out, it would couple every point to every other
        # in the terms below and make the exact Hessian dense
        L_ss = opti.variable()
        opti.subject_to(L_ss * inverse_inertia == -omega_g)
        opti.set_initial(L_ss, 0.0)
        law = friction_environment(problem).friction
        tau_g = GravityWell(problem.theta_g, numeric.total_mass, numeric.radius).tau_g

        def averaged(L):
            return path.integral(lambda s, v: law.torque(numeric.phi_dot(s, v, L))) / T / tau_g

        plateau, ratchet = averaged(L_ss), averaged(0.0)
        if not problem.allow_ratchet:
            opti.subject_to(ratchet == 0)
        return Terms(
            direction * plateau,
            {"plateau": plateau, "ratchet": ratchet, "geometric": plateau - ratchet},
        )


class Dynamic(Objective):
    """phi's advance per cycle on a periodic orbit of L with the smoothed Coulomb law: the
    body's right-hand side (:func:`curvedswim.body.body_rates`) stepped by RK4
    (:func:`curvedswim.schemes.fixed_step`) along each interval's exact quadratic path."""

    name = "dynamic"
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
        rates = body_rates(friction_environment(self.problem), ca.SX(0, 1))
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

                state = fixed_step(rhs, state, step, "rk4")
            opti.subject_to(L_nodes[0, k + 1] == state[1])
            total += state[0]
        return total, L_nodes

    def check_warm_start(self, warm):
        """Refuse a smoothing speed v_s that the RK4 steps cannot resolve.

        The law -tau_C (2/pi) atan(phi_dot / v_s) turns over within |phi_dot| ~ v_s, and phi_dot =
        (L - a) / I passes 0 at a rate ~ |a_dot| / I.  One RK4 step of h / DYNAMIC_SUBSTEPS moves
        phi_dot by |a_dot| / I times that step; if v_s is smaller, the law is a step inside one RK4
        step: the NLP's friction impulse is then a property of the grid, not of the law, and its
        derivative in L (~ tau_C / (v_s I)) is huge at one step and zero at the next, which IPOPT
        cannot follow.  The rate is the kinematic optimum's (the warm start), the loop the
        dynamic optimum starts from.
        """
        numeric, problem = self.numeric, self.problem
        t, _ = warm.samples()
        s, s_dot, s_ddot = warm.gait()(t)
        rate = np.asarray(numeric.internal_momentum_rate(s, s_dot, s_ddot)).ravel()
        inertia = np.asarray(numeric.inertia_zz(s)).ravel()
        step = warm.period / (problem.intervals * DYNAMIC_SUBSTEPS)
        floor = float(np.max(np.abs(rate) / inertia)) * step
        if problem.v_s < floor:
            raise OptimizationError(
                f"v_s = {problem.v_s:g} rad/s is below {floor:.3g} rad/s, the change of phi_dot "
                f"over one RK4 step ({step:.3g} s at {problem.intervals} intervals) of the dynamic "
                "objective: the smoothed law is a step the NLP cannot resolve; raise v_s or the "
                "intervals (the floor falls as 1 / intervals), or simulate the sharp law "
                "(--friction coulomb) with the gait"
            )

    def warm_start(self, opti, terms, warm):
        """L at the nodes once the warm start has run long enough with the friction (simulation)."""
        from ..simulate import simulate

        gait = warm.gait()
        cycles = 40
        N = warm.s_ddot.shape[1]
        run = simulate(
            self.numeric,
            gait,
            friction_environment(self.problem),
            cycles * gait.period,
            gait.period / (4 * N),
            "rk4",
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
