"""What to optimise (:class:`GaitProblem`, checked before any work), what comes back
(:class:`OptimalGait`) and the error either raises (:class:`OptimizationError`)."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..checks import whole_number
from ..dynamics.schemes import DEFAULT_SCHEME, fixed_step_schemes, scheme
from ..paper import PAPER_PERIOD, PAPER_TAU_C, PAPER_THETA_G, PAPER_V_S
from .errors import OptimizationError
from .motors import MotorLimitError, limits_summary, motor_limits
from .objectives import OBJECTIVES
from .transcriptions import METHODS, SAMPLES_PER_INTERVAL, path_gait, path_samples

__all__ = [
    "IPOPT_OPTIONS",
    "run_ipopt",
    "GaitProblem",
    "MAX_INTERVALS",
    "OBJECTIVES",
    "OptimalGait",
    "OptimizationError",
    "SMALLEST_LOOP",
]

SMALLEST_LOOP = 1e-3  # of the shape box: a loop that the motor limits keep smaller is refused
MAX_INTERVALS = (
    2000  # ~12 000 variables and ~1 min of IPOPT (0.5 s at N = 100, roughly linear in N)
)


IPOPT_OPTIONS = {"print_level": 0, "tol": 1e-10, "acceptable_tol": 1e-8, "sb": "yes"}


def run_ipopt(opti, max_iterations: int, failure, expand: bool = True, **options):
    """Solve ``opti`` with IPOPT (:data:`IPOPT_OPTIONS`, ``max_iterations`` and ``options``);
    (solution, seconds in IPOPT).  An unsuccessful solve raises the error that
    ``failure(status, iterations)`` makes of IPOPT's return status and iteration count."""
    configure_ipopt(opti, max_iterations, expand, **options)
    return solve_timed(opti, failure)


def configure_ipopt(opti, max_iterations: int, expand: bool = True, **options):
    """Give ``opti`` IPOPT with :data:`IPOPT_OPTIONS`, ``max_iterations`` and ``options`` (the
    solver is built by its first solve and kept for the next while the problem is unchanged)."""
    settings = {**IPOPT_OPTIONS, "max_iter": max_iterations, **options}
    opti.solver("ipopt", {"print_time": False, "expand": expand}, settings)


def solve_timed(opti, failure):
    """(solution, seconds) of ``opti.solve()``, its solver already chosen; an unsuccessful solve
    raises ``failure(status, iterations)``."""
    start = time.perf_counter()
    try:
        solution = opti.solve()
    except RuntimeError:
        stats = opti.stats()
        raise failure(stats.get("return_status", "unknown"), stats.get("iter_count", "?")) from None
    return solution, time.perf_counter() - start


@dataclass(frozen=True)
class GaitProblem:
    """What to optimise and under which limits.

    Parameters
    ----------
    objective : str
        The name of a registered objective (:data:`OBJECTIVES`, a registry of
        :class:`~curvedswim.optimal.objectives.Objective` classes): ``displacement``,
        ``speed``, ``plateau``, ``dynamic``, ``reach`` or one registered since; another name
        is refused (:class:`~curvedswim.optimal.objectives.UnknownObjectiveError`).
    period : float
        The period T (s): fixed, or the initial guess when the period is free.
    free_period : bool
        Let T vary within ``period_bounds`` (always so for an objective whose class says
        ``free_period``: ``speed`` and ``reach``).
    period_bounds : tuple of float
        (min, max) of a free period (s); ``reach`` may take several times max.
    v_max, a_max : float, mapping, sequence or None
        Motor limits |s_dot_j| <= v_max_j (rad/s) and |s_ddot_j| <= a_max_j (rad/s^2): one
        number for every motor (inf: none, the default), a mapping shape variable -> number
        (the others keep the layout's own), n numbers in the layout's order, or None: the
        layout's own ``[shape.NAME]`` ``v_max`` / ``a_max`` keys (inf where absent); see
        :func:`~curvedswim.optimal.motors.motor_limits` and :meth:`motor_limits`.
    intervals : int
        N, the intervals of the period (8 to :data:`MAX_INTERVALS`).
    method : str
        The transcription (``optimize --transcription``), one of :data:`METHODS`:
        ``shooting`` (the exact flow of the double integrator) or ``collocation``
        (Hermite-Simpson).
    direction : int or None
        +1 or -1, the sign of phi's displacement wanted; None: the sign of the paper's
        default gait on this layout.
    winding : bool
        Hold the loop to a single turn about the centre of the wanted curvature (two shape
        variables), or, with more, its projection onto one plane to a single turn about the
        loop's centre (:mod:`curvedswim.optimal.loops`).
    friction, tau_c, v_s, eta, theta_g, gravity_law : str, float
        The environment of the ``dynamic`` and ``plateau`` objectives, the Scenario's fields of
        the same names (:meth:`scenario`; what ``simulate`` and ``steady`` are given):
        ``friction`` smooth (the atan law of tau_c (kg m^2/s^2) and v_s (rad/s)), coulomb (the
        sharp law: the NLP solves the smoothed one, and the optimum is re-evaluated on the
        sharp law's orbit) or viscous (eta, kg m^2/s; added to a Coulomb law when non-zero);
        and (``plateau``) the well of tilt theta_g (rad) under ``gravity_law``
        (``small_angle``, ``full`` or ``layout``; :mod:`curvedswim.dynamics.environment`).
        Any registered friction law is taken: a smooth one as it is, a sharp one through the
        smoothed law it names (``FrictionLaw.smoothed_form``; refused if it names none).
    law_parameters : mapping or tuple of (name, value)
        The numbers of a friction law registered after the Scenario was made (``tau_s`` of
        a law of one's own), as the Scenario's ``law_parameters``; the others at their
        defaults.
    scheme : str
        The fixed-step scheme of the objectives' orbits and of the re-simulation (``rk4``).
    max_iterations : int
        IPOPT's iteration limit.
    regularization : float
        Weight of int |s_ddot|^2 dt (rad^2/s^3) added to the cost.
    margin : float
        Fraction of the box kept clear at each wall (for the spline of the saved gait).
    allow_ratchet : bool
        ``plateau``, ``dynamic``: may friction-driven propulsion help?  If not, ``dynamic``
        keeps the friction-driven part of phi's advance per cycle from helping; ``plateau``
        does the same on the gait's orbit without the well and holds the averaged theory's
        ratchet F(0) at 0 (see :class:`~curvedswim.optimal.objectives.Plateau`).
    target : float
        ``reach``: the phi to reach (rad).
    initial_turns : int
        Turns of the initial guess about its centre (a study of the winding constraint).
    saved_limits : bool
        Hold the saved gait (the C2 spline through the optimum's path, what ``--save``
        writes and simulate reads back) to the motor limits too, not only the NLP's nodes:
        where the spline's ringing exceeds a motor's limit, that limit is lowered in the NLP
        and the problem solved again (``reach`` keeps its limits at the nodes only).  Off by
        default: the spline overshoots a binding a_max by up to 13 % where s_ddot jumps (and
        v_max by ~0.1 %), and holding it costs displacement (0.13 % at v_max = a_max = 0.3,
        2 % at the paper gait's own limits) and two or three more solves.

    Examples
    --------
    >>> GaitProblem(v_max=0.3, a_max=0.3).period_is_free
    False
    >>> GaitProblem(objective="speed").period_is_free
    True
    """

    objective: str = "displacement"
    period: float = PAPER_PERIOD
    free_period: bool = False
    period_bounds: tuple = (1.0, 60.0)
    v_max: float | Mapping | Sequence | None = math.inf
    a_max: float | Mapping | Sequence | None = math.inf
    intervals: int = 100
    method: str = "shooting"
    direction: int | None = None
    winding: bool = True
    tau_c: float = PAPER_TAU_C
    v_s: float = PAPER_V_S
    theta_g: float = PAPER_THETA_G
    friction: str = "smooth"
    eta: float = 0.0
    gravity_law: str = "small_angle"
    scheme: str = DEFAULT_SCHEME
    max_iterations: int = 3000
    regularization: float = 1e-8
    margin: float = 1e-4
    allow_ratchet: bool = True
    target: float = 0.05
    initial_turns: int = 1
    saved_limits: bool = False
    law_parameters: tuple = ()

    def __post_init__(self):
        pairs = dict(self.law_parameters)  # a mapping or pairs: sorted pairs, hashable
        object.__setattr__(self, "law_parameters", tuple(sorted(pairs.items())))

    def scenario(self):
        """The Scenario of this problem's environment (friction, tau_c, v_s, eta, theta_g,
        gravity_law), from which :meth:`environment` is built as ``simulate`` builds it."""
        from ..scenario import Scenario

        return Scenario(
            friction=self.friction,
            tau_c=self.tau_c,
            v_s=self.v_s,
            eta=self.eta,
            theta_g=self.theta_g,
            gravity_law=self.gravity_law,
            method=self.scheme,
            law_parameters=self.law_parameters,
        )

    def law_values(self) -> dict:
        """name -> value of every registered friction law's parameters in this problem
        (tau_c, v_s, eta and those of ``law_parameters``, the rest at their defaults)."""
        from ..dynamics.environment import environment_parameters

        scenario = self.scenario()
        return {name: getattr(scenario, name) for name in environment_parameters()}

    def environment(self, numeric, well: bool = True):
        """The Environment ``simulate`` and ``steady`` use for this problem on ``numeric``
        (:meth:`curvedswim.scenario.Scenario.build_environment`); without the well if not
        ``well`` (the dynamic objective's, and the plateau's criterion of the ratchet)."""
        from ..dynamics.environment import Environment

        environment = self.scenario().build_environment(numeric)
        return environment if well else Environment(environment.friction)

    def nlp_environment(self, numeric, well: bool = True):
        """:meth:`environment` as the NLP solves it (an NLP needs a differentiable law): a
        sharp law replaced by the smoothed law it names (``FrictionLaw.smoothed`` with this
        problem's numbers: coulomb by smooth of the same tau_c and v_s)."""
        from ..dynamics.environment import Environment

        environment = self.environment(numeric, well)
        if environment.friction is None or not environment.friction.sharp:
            return environment
        smoothed = environment.friction.smoothed(self.law_values())
        if smoothed is None:  # refused by the objective's validate before any work
            raise OptimizationError(self.unsolvable_friction())
        return Environment(smoothed, environment.potential)

    def nlp_friction(self):
        """The friction law the NLP solves (no body needed): :meth:`nlp_environment`'s."""
        from ..dynamics.environment import friction_from

        values = self.law_values()
        friction = friction_from(self.friction, values, viscous=self.eta != 0)
        return None if friction is None else friction.smoothed(values)

    @property
    def sharp(self) -> bool:
        """Does the problem's friction law jump at phi_dot = 0 (solved smoothed)?"""
        from ..dynamics.environment import FRICTION_LAWS

        return FRICTION_LAWS[self.friction].sharp

    @property
    def solved_with(self) -> str | None:
        """The name of the friction law the NLP solves: the problem's own if smooth, else the
        smoothed form it names (None: it names none)."""
        from ..dynamics.environment import FRICTION_LAWS

        law = FRICTION_LAWS[self.friction]
        return law.smoothed_form if law.sharp else law.name

    def unsolvable_friction(self) -> str:
        """Why a sharp friction law without a smoothed form cannot be optimised (one line)."""
        return (
            f"the {self.objective} objective cannot solve the sharp friction law "
            f"{self.friction!r}: an NLP needs a differentiable torque, and the law names no "
            "smoothed form (FrictionLaw.smoothed_form) to solve in its place"
        )

    def environment_summary(self) -> dict | None:
        """The world the optimum was solved in, for the summary (None: force-free): what the
        objective says it uses (``Objective.environment_summary``)."""
        return OBJECTIVES[self.objective].environment_summary(self)

    @property
    def period_is_free(self) -> bool:
        """Is T a variable of the NLP?"""
        kind = OBJECTIVES.get(self.objective)  # an unknown one is refused by validate()
        return self.free_period or (kind is not None and kind.free_period)

    def motor_limits(self, layout) -> tuple[np.ndarray, np.ndarray]:
        """(v_max (n,) in rad/s, a_max (n,) in rad/s^2): the limit of each of ``layout``'s
        motors, inf where none (OptimizationError for a limit that cannot be used)."""
        try:
            return (
                motor_limits(layout, "v_max", self.v_max),
                motor_limits(layout, "a_max", self.a_max),
            )
        except MotorLimitError as problem:
            raise OptimizationError(str(problem)) from None

    def validate(self, layout):
        """Refuse (:class:`OptimizationError`) what cannot be solved on ``layout``, before any
        work."""
        self._validate_sizes(layout)
        self._validate_environment()
        if len(layout.shape) < 2:
            raise OptimizationError(
                f"optimize needs at least two shape variables (a loop of one encloses nothing: "
                f"no geometric phase), not {len(layout.shape)} "
                f"({', '.join(v.name for v in layout.shape)})"
            )
        if len(layout.shape) > 2 and self.winding and self.initial_turns != 1:
            raise OptimizationError(
                f"initial_turns = {self.initial_turns} with the winding constraint on "
                f"{len(layout.shape)} shape variables: the constraint admits one turn in each "
                "plane with curvature, and a loop cannot unwind through the centre it keeps out "
                "of (IPOPT finds the start infeasible); start from one turn, or drop the winding"
            )
        if self.direction not in (None, 1, -1):
            raise OptimizationError(f"direction must be +1, -1 or None, not {self.direction!r}")
        self._validate_motors(layout)

    def _validate_sizes(self, layout):
        OBJECTIVES[self.objective]  # an unknown one: UnknownObjectiveError naming the known
        if self.method not in METHODS:
            raise OptimizationError(
                f"the method must be one of {', '.join(METHODS)}, not {self.method!r}"
            )
        if scheme(self.scheme, OptimizationError).adaptive:  # an unknown one: named, refused
            raise OptimizationError(
                f"the objectives march fixed steps: the scheme must be one of "
                f"{', '.join(fixed_step_schemes())}, not {self.scheme!r}"
            )
        whole_number(self.intervals, "intervals", OptimizationError, minimum=8)
        if self.intervals > MAX_INTERVALS:
            variables = (
                3 * len(layout.shape) * self.intervals
            )  # s, s_dot at the nodes and s_ddot per interval
            raise OptimizationError(
                f"intervals = {self.intervals} is above the limit of {MAX_INTERVALS}: the NLP "
                f"would have about {variables} variables and take about "
                f"{self.intervals / 100 * 0.5:.0f} s per IPOPT solve at best (0.5 s at 100 "
                f"intervals); {MAX_INTERVALS} already resolves the loop far beyond the spline of "
                "the saved gait"
            )
        whole_number(self.max_iterations, "max_iterations", OptimizationError)
        if not (self.period > 0) or math.isnan(self.period):
            raise OptimizationError(f"period must be positive, not {self.period}")
        self.motor_limits(layout)  # refuses a limit that is not positive or names no variable
        if not math.isfinite(self.period):
            raise OptimizationError(f"period must be finite, not {self.period}")
        low, high = self._period_range()
        if self.period_is_free and not 0 < low <= self.period <= high < math.inf:
            raise OptimizationError(
                f"a free period needs 0 < min <= period <= max < inf, not {low} <= "
                f"{self.period} <= {high}"
            )

    def _period_range(self) -> tuple[float, float]:
        try:
            low, high = (float(bound) for bound in self.period_bounds)
        except (TypeError, ValueError):
            raise OptimizationError(
                f"period_bounds must be two numbers (min, max) in s, not {self.period_bounds!r}"
            ) from None
        return low, high

    def _validate_environment(self):
        from ..dynamics.environment import GRAVITY_LAWS

        OBJECTIVES[self.objective].validate(self)  # what the objective itself needs
        if self.gravity_law not in GRAVITY_LAWS:
            raise OptimizationError(
                f"the gravity law must be one of {', '.join(GRAVITY_LAWS)}, not "
                f"{self.gravity_law!r}"
            )

    def _validate_motors(self, layout):
        # the largest circle the motors can trace in one period: radius r, w = 2 pi / T,
        # r w <= v_max, r w^2 <= a_max, per motor; a loop needs two motors, so the second
        # largest radius is the loop's (with one limit for all, every motor's)
        period = self._period_range()[1] if self.period_is_free else self.period
        omega = 2 * math.pi / period
        v_max, a_max = self.motor_limits(layout)
        radius = float(np.sort(np.minimum(v_max / omega, a_max / omega**2))[-2])
        box = float(np.min(layout.upper - layout.lower)) / 2
        if radius < SMALLEST_LOOP * box:
            raise OptimizationError(
                f"the motor limits (v_max = {_limits_text(layout, v_max)} rad/s, a_max = "
                f"{_limits_text(layout, a_max)} rad/s^2) allow only loops of radius "
                f"{radius:.3g} rad in T = {period:g} s, below {SMALLEST_LOOP:g} of the shape box "
                f"({box:.3g} rad): nothing to optimise; raise the limits or the period"
            )


@dataclass
class OptimalGait:
    """A solved gait: node values over one period, the objective and how it was found.

    s, s_dot: (n, N + 1) at t_k = k T / N (the last equals the first, but for ``reach``);
    s_ddot: (n, N), constant on each interval.  ``v_max``, ``a_max``: (n,) the per-motor
    limits the optimum was solved under (rad/s, rad/s^2; inf: none).  ``projection_bounds``:
    the bound of every coordinate plane and the loop's part in it
    (:func:`curvedswim.optimal.loops.projection_report`); ``winding``: the plane the winding
    constraint held and the turns of the loop's projections
    (:func:`curvedswim.optimal.loops.winding_report`).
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
    # the objective's parts (plateau: the exact plateau, the orbit's start, the averaged
    # theory's plateau, ratchet and geometric parts; dynamic: geometric and friction-driven ...)
    parts: dict = field(default_factory=dict)
    # node values (N + 1,) of the objective's own states (plateau: the orbit's phi (rad), L
    # (kg m^2/s) and Phi (rad s) in the well; without the ratchet also phi_free, L_free)
    states: dict = field(default_factory=dict)
    v_max: np.ndarray | None = None
    a_max: np.ndarray | None = None
    projection_bounds: dict | None = None
    winding: dict | None = None
    # the saved spline against the motor limits: the NLP's limits that kept it within them
    # (v_max_nlp, a_max_nlp) and its own largest |s_dot_j|, |s_ddot_j| (v_saved, a_saved), (n,)
    saved: dict | None = None
    # seconds of the optimize() call besides solve_s (the last IPOPT solve): setup_s, the rest
    # (the start, building the NLPs, earlier solves, the saved spline's checks, the planes'
    # report) and resimulate_s (the re-simulation; None: not re-simulated)
    setup_s: float | None = None
    resimulate_s: float | None = None
    # why the optimum may not mean what it says (str each): outside its gravity law's range, no
    # orbit of the sharp law (solve.law_range_warnings, the re-simulation)
    warnings: list = field(default_factory=list)

    @property
    def times(self) -> np.ndarray:
        return np.linspace(0.0, self.period, self.s.shape[1])

    def samples(self, per_interval: int = SAMPLES_PER_INTERVAL) -> tuple[np.ndarray, np.ndarray]:
        """(t (M,), s (n, M)): the exact piecewise-quadratic path at ``per_interval`` points per
        interval over one period (t = period not repeated)."""
        return path_samples(self.period, self.s, self.s_dot, self.s_ddot, per_interval)

    def gait(self):
        """The path as a Sampled gait (a periodic C2 spline through dense samples), which is
        what simulate reads back from the CSV."""
        return path_gait(self.names, self.period, self.s, self.s_dot, self.s_ddot)

    def to_csv(self, path):
        """t and the shape over one period, the format of ``--gait file:GAIT.csv``."""
        from ..files import write_columns_csv

        times, shape = self.samples()
        write_columns_csv(path, {"t": times, **dict(zip(self.names, shape))})

    def summary(self) -> dict:
        return {
            "objective": self.problem.objective,
            "value": self.value,
            "displacement": self.displacement,
            "period": self.period,
            "stokes_bound": self.stokes_bound,
            "resimulated": self.resimulated,
            "ipopt_status": self.ipopt_status,
            "iterations": self.iterations,
            "solve_s": self.solve_s,
            "setup_s": self.setup_s,
            "resimulate_s": self.resimulate_s,
            "intervals": self.problem.intervals,
            "method": self.problem.method,  # the transcription, under its first key
            "transcription": self.problem.method,
            "parts": self.parts,
            **self._limits_summary(),
            "projection_bounds": self.projection_bounds,
            "winding": self.winding,
            "saved_limits": self._saved_summary(),
            "environment": self.problem.environment_summary(),
            "warnings": list(self.warnings),
        }

    def _saved_summary(self) -> dict | None:
        if self.saved is None:
            return None
        summary = {"checked": self.saved["limits_checked"]}
        for key in ("v_max_nlp", "a_max_nlp", "v_saved", "a_saved"):
            summary[key] = {
                name: float(value) if math.isfinite(value) else None
                for name, value in zip(self.names, self.saved[key])
            }
        return summary

    def _limits_summary(self) -> dict:
        if self.v_max is None or self.a_max is None:  # a result built by hand: the problem's
            n = len(self.names)
            v_max, a_max = (
                np.full(n, value) if isinstance(value, (int, float)) else np.full(n, math.inf)
                for value in (self.problem.v_max, self.problem.a_max)
            )
        else:
            v_max, a_max = self.v_max, self.a_max
        return limits_summary(self.names, v_max, a_max)


def _limits_text(layout, limits) -> str:
    """One number when every motor has it, else name=number pairs."""
    if np.all(limits == limits[0]):
        return f"{limits[0]:g}"
    return ", ".join(f"{v.name}={limit:g}" for v, limit in zip(layout.shape, limits))
