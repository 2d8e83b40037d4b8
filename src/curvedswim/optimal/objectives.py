"""The objectives of the optimiser: one registered class each, in :data:`OBJECTIVES`.

An objective is a subclass of :class:`Objective` that describes itself (its ``name``, a
one-line ``summary``, whether T is free, the environment settings it solves with, the
problem fields its NLP is built from, its validation, its terms in the NLP, its
re-simulation and agreement check, and its report) and is registered with
:func:`register_objective`; the CLI's ``--objective`` choices and help, the validation of
:class:`~curvedswim.optimal.problem.GaitProblem`, the environment of the summary and the
NLP cache's key are all read from the class, so a new objective is one class in one file.
An unknown name is an :class:`UnknownObjectiveError` naming the registered ones.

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

CasADi and NumPy are imported where they are used, not at the top: the registry is read by
``curvedswim --help``, which must not load them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from typing import TYPE_CHECKING

from ..dynamics.environment import FRICTION_LAWS, EnvironmentSettingError, Registry
from ..dynamics.schemes import DEFAULT_DT
from .errors import OptimizationError

if TYPE_CHECKING:
    from .transcriptions import ShapePath

__all__ = [
    "AGREEMENT",
    "DYNAMIC_SUBSTEPS",
    "Displacement",
    "Dynamic",
    "ENVIRONMENT_SETTINGS",
    "OBJECTIVES",
    "Objective",
    "PLATEAU_AGREEMENT",
    "PLATEAU_SUBSTEPS",
    "Plateau",
    "Reach",
    "SMALL_ANGLE_ERROR",
    "Speed",
    "Terms",
    "UnknownObjectiveError",
    "averaged_friction",
    "averaged_plateau",
    "check_smoothing",
    "force_free_displacement",
    "friction_environment",
    "law_range_warnings",
    "objective_for",
    "register_objective",
    "relative_gap",
]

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
# the GaitProblem's environment settings an objective may solve with (the CLI's --friction and
# --gravity-law, refused for an objective that does not name them)
ENVIRONMENT_SETTINGS = ("friction", "gravity_law")
# the speeds (rad/s) at which a friction law must oppose phi_dot to dissipate: about the paper's
# v_s and the body's largest phi_dot
DISSIPATION_SPEEDS = (1e-3, 1e-2, 1.0)
DYNAMIC_SUBSTEPS = 2  # scheme steps per interval of the dynamic objective's periodic orbit of L
PLATEAU_SUBSTEPS = 2  # scheme steps per interval of the plateau objective's periodic orbit
# the largest Floquet modulus the plateau's orbit may have under the full and layout wells: a
# transient shrinks by at least 5 % per cycle (the supremum of the plateau sits on the fold,
# modulus 1, where the orbit neither attracts nor can be found by Newton)
FLOQUET_LIMIT = 0.95


def force_free_displacement(numeric, path: ShapePath):
    """phi's advance along the path with L = 0: int -A(s).s_dot / I(s) dt (rad)."""
    return path.integral(lambda s, v: -numeric.internal_momentum(s, v) / numeric.inertia_zz(s))


def nlp_frictions() -> tuple:
    """The registered friction laws an objective with friction can solve, from the registry:
    the smooth ones, and a sharp one through the smoothed law it names (coulomb: smooth,
    re-evaluated sharp); not a law that exerts no torque at all (none: from_values gives no
    law)."""
    return tuple(
        name
        for name, law in FRICTION_LAWS.items()
        if law.from_values({}) is not None and (not law.sharp or law.smoothed_form is not None)
    )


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
    import numpy as np

    from .transcriptions import SAMPLES_PER_INTERVAL

    samples = problem.intervals * SAMPLES_PER_INTERVAL
    s, s_dot, s_ddot = gait(np.arange(samples) * gait.period / samples)
    rate = np.asarray(numeric.internal_momentum_rate(s, s_dot, s_ddot)).ravel()
    inertia = np.asarray(numeric.inertia_zz(s)).ravel()
    if "v_s" not in (p.name for p in FRICTION_LAWS[problem.solved_with].parameters):
        return  # the law the NLP solves has no smoothing speed (viscous)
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


class UnknownObjectiveError(OptimizationError):
    """A name that no registered objective has (the message names the registered ones)."""


class ObjectiveRegistry(Registry):
    """The registered objectives by name (a read-only mapping name -> :class:`Objective`
    subclass, in the order registered); an unknown name is an :class:`UnknownObjectiveError`."""

    def __getitem__(self, name):
        try:
            return super().__getitem__(name)
        except EnvironmentSettingError as unknown:
            raise UnknownObjectiveError(str(unknown)) from None


def _check_objective(kind, registry):
    """Refuse (TypeError) an objective class that does not describe itself."""
    where = f"objective class {getattr(kind, '__name__', kind)!r}"
    if not (isinstance(kind, type) and issubclass(kind, Objective)):
        raise TypeError(f"{where}: an objective is a subclass of Objective")
    if not (isinstance(kind.summary, str) and kind.summary and "\n" not in kind.summary):
        raise TypeError(f"{where}: summary must be one line (it is the --help text)")
    unknown = set(kind.environment_settings) - set(ENVIRONMENT_SETTINGS)
    if unknown:
        raise TypeError(
            f"{where}: environment_settings may name {', '.join(ENVIRONMENT_SETTINGS)}, not "
            f"{', '.join(sorted(unknown))}"
        )
    if not all(isinstance(name, str) for name in kind.nlp_fields):
        raise TypeError(f"{where}: nlp_fields are the names of GaitProblem fields")
    if kind.terms is Objective.terms:
        raise TypeError(f"{where}: write terms(), the objective's part of the NLP")


OBJECTIVES = ObjectiveRegistry("objective", _check_objective)


def register_objective(kind):
    """Class decorator: register the :class:`Objective` subclass ``kind`` under its
    ``name`` (TypeError for a name taken or a class that does not describe itself);
    ``OBJECTIVES.unregister(name)`` removes it again."""
    return OBJECTIVES.register(kind)


class Objective:
    """The base of the objectives: what :func:`~curvedswim.optimal.solve.optimize` asks of
    each, and what the CLI and :class:`~curvedswim.optimal.problem.GaitProblem` read.

    A subclass sets ``name`` and ``summary`` and writes :meth:`terms`; a periodic objective
    inherits the force-free re-simulation (:meth:`resimulate`) and its agreement check on
    the path's displacement (:meth:`claim`), and overrides them where its number is another.
    """

    name = ""  # the GaitProblem.objective (and --objective) that picks it
    summary = ""  # one line: what is optimised (the --help text)
    free_period = False  # T is always a variable of the NLP (else only with free_period)
    # the GaitProblem's environment settings the objective solves with (of
    # ENVIRONMENT_SETTINGS; the CLI refuses the others' flags set away from their defaults):
    # () is force-free
    environment_settings: tuple = ()
    # the GaitProblem's fields, besides those every NLP has, that its NLP is built from (the
    # cached NLP's key: a change of one builds another)
    nlp_fields: tuple = ()
    periodic = True  # the path closes on itself (s and s_dot) and keeps to one turn (winding)
    maximise = True  # False: the value is minimised
    reports_stokes_bound = False  # the result carries the Stokes bound for comparison
    warm_started = False  # solved from the displacement optimum of the same problem
    agreement = AGREEMENT  # the relative gap to its re-simulation above which it is refused
    refusal_hint = ""  # added to the message of an optimum its re-simulation contradicts

    def __init__(self, numeric, problem):
        self.numeric, self.problem = numeric, problem

    @classmethod
    def validate(cls, problem) -> None:
        """Refuse (OptimizationError) a ``problem`` this objective cannot solve, before any
        work: with friction (``environment_settings``), one that dissipates, with positive,
        finite parameters."""
        if "friction" not in cls.environment_settings:
            return
        if FRICTION_LAWS[problem.friction].sharp and problem.solved_with is None:
            raise OptimizationError(problem.unsolvable_friction())
        solvable = nlp_frictions()
        if problem.friction not in solvable:
            raise OptimizationError(
                f"the {cls.name} objective needs a friction that dissipates, one of "
                f"{', '.join(solvable)}, not {problem.friction!r} (without friction no "
                "periodic orbit attracts)"
            )
        if not 0 <= problem.eta < math.inf:
            raise OptimizationError(f"eta must be finite and not negative, not {problem.eta}")
        cls._validate_law_numbers(problem)

    @classmethod
    def _validate_law_numbers(cls, problem) -> None:
        """Each number of the law finite and of its sign (zero only where the parameter may be
        zero), and the law, as the NLP solves it, opposing phi_dot: else it dissipates nothing,
        and the message names its numbers that are zero."""
        import numpy as np

        law = FRICTION_LAWS[problem.friction]
        values = problem.law_values()
        own = [p.name for p in law.parameters]
        names = own + (["eta"] if law.takes_viscous else [])
        kinds = {p.name: p for p in law.parameters}
        for name in names:
            value, positive = values[name], name in kinds and kinds[name].positive
            if not (0 <= value < math.inf) or (positive and value == 0):
                raise OptimizationError(
                    f"the {cls.name} objective needs a positive, finite {name}, not {value}"
                )
        smoothed = problem.nlp_friction()
        speeds = np.array(DISSIPATION_SPEEDS)
        if np.all(smoothed.numpy(speeds) < 0) and np.all(smoothed.numpy(-speeds) > 0):
            return
        zero = [name for name in own if values[name] == 0] or own
        raise OptimizationError(
            f"the {cls.name} objective needs a positive, finite {', '.join(zero)}: the "
            f"{problem.friction} law with {', '.join(f'{n} = {values[n]:g}' for n in own)} "
            "dissipates nothing"
        )

    @classmethod
    def nlp_key(cls, problem) -> tuple:
        """The values of ``nlp_fields`` in ``problem``: this objective's part of the cached
        NLP's key (:func:`curvedswim.optimal.nlp.structure_key`)."""
        return tuple(getattr(problem, name) for name in cls.nlp_fields)

    @classmethod
    def environment_summary(cls, problem) -> dict | None:
        """The world ``problem`` is solved in, for the summary: the friction (as given and as
        solved), its numbers and the scheme, and the well where the objective has one;
        None for a force-free objective."""
        if not cls.environment_settings:
            return None
        summary = {
            "friction": problem.friction,
            "solved_with": problem.solved_with,
            "tau_c": problem.tau_c,
            "v_s": problem.v_s,
            "eta": problem.eta,
            "scheme": problem.scheme,
            **dict(problem.law_parameters),  # a later law's own numbers (tau_s, ...)
        }
        if "gravity_law" in cls.environment_settings:
            summary.update(gravity_law=problem.gravity_law, theta_g=problem.theta_g)
        return summary

    def terms(self, opti, path, T, displacement, direction) -> Terms:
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

    def warnings(self, result) -> list:
        """Why the solved ``result`` may not mean what it says (str each)."""
        return []

    def resimulate(self, result) -> dict:
        """The optimum (as the Sampled gait a CSV would give) run through the simulation
        engine, force-free, for three cycles: ``displacement_per_cycle`` (rad, the
        simulated) beside ``displacement_nlp`` (the NLP's quadrature)."""
        import numpy as np

        from ..dynamics.environment import Environment
        from ..dynamics.simulate import simulate

        gait = result.gait()
        cycles = 3
        run = simulate(
            self.numeric,
            gait,
            Environment(),
            cycles * gait.period,
            gait.period / 2000,
            "rk4",
            output_dt=gait.period,
        )
        return {
            "displacement_per_cycle": float(np.mean(np.diff(run.phi))),
            "displacement_nlp": result.displacement,
        }

    @classmethod
    def claim(cls, result) -> tuple:
        """(the optimiser's number, its re-simulation's, what they are in words): here the
        force-free phi per cycle of the NLP's quadrature and of the simulated spline."""
        return (
            result.displacement,
            result.resimulated["displacement_per_cycle"],
            "force-free phi per cycle",
        )


@register_objective
class Displacement(Objective):
    """Force-free phi per cycle in the wanted direction (T fixed unless ``free_period``)."""

    name = "displacement"
    summary = "force-free phi per cycle, rad"
    reports_stokes_bound = True

    def terms(self, opti, path, T, displacement, direction):
        return Terms(direction * displacement)


@register_objective
class Speed(Objective):
    """Force-free phi per cycle over T, in the wanted direction; T free within its bounds."""

    name = "speed"
    summary = "force-free phi per second, rad/s, T free in --period-min..--period-max"
    free_period = True
    reports_stokes_bound = True

    def terms(self, opti, path, T, displacement, direction):
        return Terms(direction * displacement / T)


def averaged_friction(numeric, problem, path: ShapePath, T, L):
    """F(L) / tau_g (rad): the NLP's friction law averaged over the period by the path's
    Gauss points on phi_dot = (L - A.s_dot) / I for one constant L (kg m^2/s), over the
    well's tau_g = m_s g R sin(theta_g) (the small-angle well's stiffness, whatever the law);
    an expression of the path's variables, or a number for a path of numbers."""
    import casadi as ca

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


@register_objective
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
    summary = (
        "the exact plateau phi_bar, rad, on the periodic orbit in the gravity well "
        "(--gravity-law) with the friction (--friction)"
    )
    environment_settings = ("friction", "gravity_law")
    nlp_fields = (
        "friction",
        "tau_c",
        "v_s",
        "eta",
        "law_parameters",
        "allow_ratchet",
        "scheme",
        "theta_g",
        "gravity_law",
    )
    agreement = PLATEAU_AGREEMENT
    refusal_hint = UNRESOLVED

    @classmethod
    def validate(cls, problem) -> None:
        """The friction's checks, and a well: theta_g > 0."""
        super().validate(problem)
        if not problem.theta_g > 0:
            raise OptimizationError(
                f"the plateau objective needs a gravity well: theta_g must be positive, not "
                f"{problem.theta_g}"
            )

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
        import casadi as ca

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
        import casadi as ca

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
        import casadi as ca
        import numpy as np

        from ..dynamics.body import body_rates, gait_terms
        from ..dynamics.schemes import fixed_step
        from .transcriptions import quadratic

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
        import numpy as np

        from ..orbits.steady import SteadyStateError, periodic_orbit
        from .transcriptions import path_gait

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
        from .transcriptions import ShapePath

        N = result.s_ddot.shape[1]
        path = ShapePath.of(result.s, result.s_dot, result.s_ddot, result.period / N)
        return averaged_plateau(
            self.numeric, self.problem, path, result.period, result.displacement
        )

    def warnings(self, result) -> list:
        """The small-angle law's range (:func:`law_range_warnings`)."""
        return law_range_warnings(result)

    @classmethod
    def claim(cls, result) -> tuple:
        """The plateau of the NLP's periodic orbit in the well, and that of
        :func:`curvedswim.orbits.steady.periodic_orbit` on the saved spline."""
        return result.parts["plateau"], result.resimulated["phi_ss"], "the plateau"

    def resimulate(self, result) -> dict:
        """The force-free run (:meth:`Objective.resimulate`), and the plateau of the saved
        gait from :func:`curvedswim.orbits.steady.periodic_orbit` (its own period map: RK4 at
        dt = 0.01 s on the Sampled spline, Newton, the Floquet multipliers), which shares
        nothing with the NLP but the body's model and the environment, with the averaged
        theory's plateau of the same gait beside it.  An orbit that does not attract (a
        simulation would leave it) or that Newton cannot find refuses the optimum.

        Keys: ``phi_ss`` (rad, the orbit's average of phi: what the NLP's plateau is checked
        against), ``steady_converged`` (True: periodic_orbit raises otherwise),
        ``phi_ss_general`` (rad, :class:`~curvedswim.theory.Theory`'s averaged plateau of the
        saved gait), ``floquet_max`` (the largest Floquet modulus, < 1), ``orbit_phi0``
        (rad), ``orbit_L0`` (kg m^2/s), the orbit's state at t = 0, ``orbit_residual`` (rad,
        Newton's) and ``gravity_law``; with sharp Coulomb friction also :meth:`_sharp`'s."""
        from ..orbits.steady import SteadyStateError, periodic_orbit
        from ..theory.averaged import Theory

        resimulated = super().resimulate(result)
        numeric, problem, gait = self.numeric, result.problem, result.gait()
        environment = problem.nlp_environment(numeric)  # the NLP's own law and well
        try:
            orbit = periodic_orbit(numeric, gait, environment, method=problem.scheme, dt=DEFAULT_DT)
        except SteadyStateError as why:
            raise OptimizationError(
                f"the plateau optimum is refused: its re-simulation under the "
                f"{problem.gravity_law} well finds no attracting periodic orbit ({why}); IPOPT "
                f"said {result.ipopt_status}"
            ) from None
        resimulated.update(
            phi_ss=orbit.phi_ss,
            steady_converged=True,  # periodic_orbit raises where Newton does not converge
            phi_ss_general=Theory(numeric, gait, environment).phi_ss_general,
            floquet_max=orbit.floquet_max,
            orbit_phi0=orbit.phi0,
            orbit_L0=orbit.L0,
            orbit_residual=orbit.residual,
            gravity_law=problem.gravity_law,
        )
        if problem.sharp:
            resimulated.update(self._sharp(result, gait))
        return resimulated

    def _sharp(self, result, gait) -> dict:
        """The smoothed law's optimum re-evaluated on the sharp Coulomb law's periodic orbit
        (the stick-slip period map): ``phi_ss_sharp`` (rad) and its gap to the NLP's plateau,
        reported, not held to the agreement (the two laws differ by the smoothing); an orbit
        the sharp law does not have is a warning (NaN), never a number."""
        from ..orbits.steady import SteadyStateError, periodic_orbit

        problem = result.problem
        try:
            orbit = periodic_orbit(
                self.numeric, gait, problem.environment(self.numeric), method=problem.scheme
            )
        except SteadyStateError as why:
            result.warnings.append(
                f"the sharp Coulomb law has no attracting orbit for the optimum of the smoothed "
                f"law (v_s = {problem.v_s:g} rad/s): {why}"
            )
            return {"phi_ss_sharp": math.nan, "floquet_max_sharp": math.nan}
        return {
            "phi_ss_sharp": orbit.phi_ss,
            "floquet_max_sharp": orbit.floquet_max,
            "relative_gap_sharp": relative_gap(result.parts["plateau"], orbit.phi_ss),
        }


@register_objective
class Dynamic(Objective):
    """phi's advance per cycle on a periodic orbit of L with the problem's friction as the NLP
    solves it (a sharp Coulomb law smoothed; no well): the body's right-hand side
    (:func:`curvedswim.dynamics.body.body_rates`) stepped by the problem's scheme (RK4,
    :func:`curvedswim.dynamics.schemes.fixed_step`) along each interval's exact quadratic path."""

    name = "dynamic"
    summary = (
        "phi per cycle, rad, on the periodic orbit of L with the friction (--friction), no well"
    )
    environment_settings = ("friction",)
    nlp_fields = ("friction", "tau_c", "v_s", "eta", "law_parameters", "allow_ratchet", "scheme")
    warm_started = True
    refusal_hint = UNRESOLVED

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
        import casadi as ca

        from ..dynamics.body import body_rates, gait_terms
        from ..dynamics.schemes import fixed_step
        from .transcriptions import quadratic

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

    @classmethod
    def claim(cls, result) -> tuple:
        """phi per cycle on the NLP's periodic orbit of L, and in the last cycles of a
        simulation from rest with the same friction."""
        return (
            result.parts["displacement_per_cycle"],
            result.resimulated["friction_displacement_per_cycle"],
            "phi per cycle with friction",
        )

    def resimulate(self, result) -> dict:
        """The force-free run (:meth:`Objective.resimulate`), and 60 cycles from rest with the
        NLP's friction: ``friction_displacement_per_cycle`` (rad, the mean of the last 10); with
        sharp Coulomb friction the same on the sharp law (``..._sharp``, stick-slip events)."""
        import numpy as np

        from ..dynamics.simulate import simulate

        resimulated = super().resimulate(result)
        problem, gait, cycles = result.problem, result.gait(), 60
        laws = {"": friction_environment(problem, self.numeric)}
        if problem.sharp:  # the optimum of the smoothed law on the sharp one
            laws["_sharp"] = problem.environment(self.numeric, well=False)
        for suffix, environment in laws.items():
            run = simulate(
                self.numeric,
                gait,
                environment,
                cycles * gait.period,
                gait.period / 1000,
                problem.scheme,
                output_dt=gait.period,
            )
            key = f"friction_displacement_per_cycle{suffix}"
            resimulated[key] = float(np.mean(np.diff(run.phi)[-10:]))
        return resimulated


@register_objective
class Reach(Objective):
    """From rest (s_dot = 0, phi = 0, L = 0) to phi = target at rest (s_dot = 0) and back in the
    starting shape, in minimum time, force-free; the starting shape is free.  Started from the
    optimum loop of the same limits (:meth:`loop_problem`, :meth:`start_from`)."""

    name = "reach"
    summary = "the least time, s, from rest to phi = --target at rest in the starting shape"
    free_period = True
    periodic = False
    maximise = False

    @classmethod
    def validate(cls, problem) -> None:
        """A finite, non-zero target."""
        if not (math.isfinite(problem.target) and problem.target != 0):
            raise OptimizationError(
                f"the reach objective needs a finite, non-zero target, not {problem.target}"
            )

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
        import numpy as np

        loop, N = self.loop, self.problem.intervals
        guess_T = self.turns * loop.period
        t = np.linspace(0, guess_T, N + 1)
        times, shape = loop.samples()
        phase = t % loop.period
        s0 = np.vstack(
            [np.interp(phase, times, shape[j], period=loop.period) for j in range(shape.shape[0])]
        )
        return guess_T, s0, np.gradient(s0, t, axis=1)

    @classmethod
    def claim(cls, result) -> tuple:
        """phi at the end: the target the NLP reached, and the simulated phi there."""
        return result.displacement, result.resimulated["phi_end"], "phi at the end"

    def resimulate(self, result) -> dict:
        """Run the manoeuvre through the simulation engine: the path, then a hold at its end,
        a smooth return and a hold at its start, as one periodic Sampled gait simulated to T:
        ``phi_end`` (rad), ``phi_dot_end`` (rad/s) and the ``target`` (rad)."""
        import numpy as np

        from ..dynamics.environment import Environment
        from ..dynamics.simulate import simulate
        from ..gaits import Sampled

        times, shape = result.samples()
        T, first, last = result.period, result.s[:, :1], result.s[:, -1:]
        extra = np.linspace(0, 1, 200, endpoint=False)
        blend = (1 - np.cos(np.pi * extra)) / 2
        tail_t = np.concatenate([T + extra * T / 2, 1.5 * T + extra * T / 2, 2 * T + extra * T / 2])
        tail_s = np.hstack(
            [
                np.repeat(last, 200, axis=1),
                last + (first - last) * blend,
                np.repeat(first, 200, axis=1),
            ]
        )
        gait = Sampled(
            result.names,
            np.concatenate([times, tail_t]),
            np.hstack([shape, tail_s]),
            period=2.5 * T,
        )
        run = simulate(self.numeric, gait, Environment(), T, T / 20000, "rk4", output_dt=T / 100)
        return {
            "phi_end": float(run.phi[-1]),
            "phi_dot_end": float(run.phi_dot[-1]),
            "target": result.problem.target,
        }


def objective_for(numeric, problem) -> Objective:
    """The objective ``problem.objective`` names, on the numeric model of a layout
    (UnknownObjectiveError for a name not registered)."""
    return OBJECTIVES[problem.objective](numeric, problem)


def relative_gap(claimed: float, simulated: float) -> float:
    """|claimed - simulated| / max(|claimed|, |simulated|): 0 when they agree, 1 or more when
    one is negligible against the other or their signs differ (0 for two zeros)."""
    scale = max(abs(claimed), abs(simulated))
    return abs(claimed - simulated) / scale if scale > 0 else 0.0


def law_range_warnings(result) -> list:
    """Why a plateau optimum lies outside its gravity law's own range (str each): the
    small-angle well -tau_g (phi - phi_well) stands for the full one -tau_g sin(phi - phi_well)
    only while 1 - sin(x) / x, x the orbit's largest |phi - phi_well| at the NLP's nodes, stays
    below :data:`SMALL_ANGLE_ERROR`.  (Under ``full`` and ``layout`` the NLP holds the orbit to
    the well's branch, and the re-simulation checks that it attracts.)"""
    import numpy as np

    problem = result.problem
    phi = result.states.get("phi")
    if problem.gravity_law != "small_angle" or phi is None:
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
