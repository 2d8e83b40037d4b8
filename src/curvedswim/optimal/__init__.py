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
    chosen by ``GaitProblem.method``; the winding constraint.
``objectives``
    One class per objective (:data:`OBJECTIVES`: displacement, speed, plateau,
    dynamic, reach), each adding its terms to the Opti problem.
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

# The noqa'd names are not in __all__ (nor were they before optimal became a package) but stay
# importable from curvedswim.optimal, as the module's constants and its agreement check were: the
# tests import MAX_INTERVALS and _check_agreement from here.
from ..model.geometry import curvature_map, stokes_bound
from .objectives import DYNAMIC_SUBSTEPS  # noqa: F401
from .plot import plot_on_curvature_map
from .problem import (
    MAX_INTERVALS,  # noqa: F401
    OBJECTIVES,
    SAMPLES_PER_INTERVAL,  # noqa: F401
    SMALLEST_LOOP,  # noqa: F401
    GaitProblem,
    OptimalGait,
    OptimizationError,
)
from .solve import AGREEMENT, PLATEAU_AGREEMENT, _check_agreement, optimize  # noqa: F401
from .transcriptions import GAUSS_POINTS, GAUSS_WEIGHTS, METHODS  # noqa: F401

__all__ = [
    "OBJECTIVES",
    "METHODS",
    "OptimalGait",
    "OptimizationError",
    "GaitProblem",
    "optimize",
    "curvature_map",
    "plot_on_curvature_map",
    "stokes_bound",
]
