"""Optimal gaits: periodic shape trajectories found by CasADi Opti and IPOPT.

A gait is discretised on N intervals of one period T, with s and s_dot at the nodes
and s_ddot constant on each interval; an objective is maximised under the layout's
box, the motor limits (one per motor) and a winding constraint that keeps the loop
to one turn per period (with more than two shape variables, in every coordinate
plane that carries curvature).  Every optimum is re-simulated by the simulation
engine and refused if the two disagree.  The ``plateau`` objective is exact: the
body's periodic orbit in the gravity well (phi, L and the quadrature of phi at the
nodes) is part of the NLP, and its average of phi is checked against
:func:`curvedswim.orbits.steady.periodic_orbit` on the saved gait.

The modules, one concern each:

``problem``
    :class:`GaitProblem` (what to optimise, under which limits) and its validation,
    :class:`OptimalGait` (the result: the path, the value, IPOPT's report, the saved
    gait) and :class:`OptimizationError`.
``transcriptions``
    The path as NLP variables: the :class:`~.transcriptions.Transcription` base (Gauss
    quadrature, Bernstein box constraints, motor limits) and its strategies
    :class:`~.transcriptions.Shooting` and :class:`~.transcriptions.HermiteSimpson`,
    chosen by ``GaitProblem.method`` (``optimize --transcription``); the winding constraint;
    the saved gait's samples of the path.
``objectives``
    One registered class per objective (:data:`OBJECTIVES`: displacement, speed,
    plateau, dynamic, reach, and any registered with :func:`register_objective`), each
    describing itself (free period, environment, validation, NLP key, terms,
    re-simulation, report).
``errors``
    :class:`OptimizationError`.
``solve``
    :func:`optimize`: the Opti problem from a problem, a transcription and an
    objective; IPOPT; the re-simulation and the agreement check.
``loops``
    Loops of more than two shape variables: the initial loop, the coordinate planes
    that hold it to one turn, the turns of its projections and the planes' bounds
    (``projection_bounds``).
``motors``
    Per-motor limits from a number, a mapping or a sequence, the layout's keys as
    the default.
``plot``
    :func:`plot_on_curvature_map` (and the projections, with more than two).

The geometry of the shape space (the curvature map, the Stokes bound) lives in
:mod:`curvedswim.model.geometry` and is re-exported here.
"""

# The names below are imported when first asked for (PEP 562), not with the package: the CLI
# reads the objectives' registry (curvedswim.optimal.objectives) to build its --help, which
# must not load CasADi or NumPy.  MAX_INTERVALS, _check_agreement and the constants are not in
# __all__ but stay importable from here, as they were when optimal was one module.
__all__ = [
    "OBJECTIVES",
    "METHODS",
    "OptimalGait",
    "OptimizationError",
    "GaitProblem",
    "optimize",
    "curvature_map",
    "plot_on_curvature_map",
    "register_objective",
    "stokes_bound",
]

_PROBLEM = ("GaitProblem", "MAX_INTERVALS", "OptimalGait", "SMALLEST_LOOP")
_OBJECTIVES = ("DYNAMIC_SUBSTEPS", "OBJECTIVES", "Objective", "register_objective")
_SOLVE = ("AGREEMENT", "PLATEAU_AGREEMENT", "_check_agreement", "optimize")
_TRANSCRIPTIONS = ("GAUSS_POINTS", "GAUSS_WEIGHTS", "METHODS", "SAMPLES_PER_INTERVAL")


def __getattr__(name):
    if name in _PROBLEM:
        from . import problem as module
    elif name in _OBJECTIVES:
        from . import objectives as module
    elif name in _SOLVE:
        from . import solve as module
    elif name in _TRANSCRIPTIONS:
        from . import transcriptions as module
    elif name == "OptimizationError":
        from . import errors as module
    elif name == "plot_on_curvature_map":
        from . import plot as module
    elif name in ("curvature_map", "stokes_bound"):
        from ..model import geometry as module
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(module, name)
    globals()[name] = value  # asked once
    return value


def __dir__():
    return sorted({*globals(), *_PROBLEM, *_OBJECTIVES, *_SOLVE, *_TRANSCRIPTIONS, *__all__})
