"""The NLP of a periodic gait problem, built once per problem structure and kept in this
process: :func:`periodic_nlp` gives the :class:`PeriodicNLP` of a problem's structure
(:func:`structure_key`: the layout's content and model, the objective and the problem fields it
names (``Objective.nlp_fields``: its environment, friction, gravity law, scheme), the
transcription, N and which constraints exist), whose
Opti parameters take the numbers
that vary (the box less the margin, the motor limits, the period or its bounds, the winding
constraint's centre, orientation and keep-out, the direction, the regularisation) and whose
IPOPT solver, built by its first solve, is kept for the next.  A new limit, period or start
solves the same NLP again, as a fresh one would (the same variables, constraints, initial
guess and IPOPT options)."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .loops import constrain_one_turn
from .objectives import OBJECTIVES, force_free_displacement, objective_for
from .problem import IPOPT_OPTIONS, GaitProblem, configure_ipopt
from .transcriptions import ShapePath, constrain_winding, limit_pattern, transcription_for

__all__ = ["NLP_CACHE_SIZE", "PeriodicNLP", "build_periodic_nlp", "periodic_nlp", "structure_key"]


@dataclass
class PeriodicNLP:
    """The Opti problem of one structure of periodic gait problem, its solver built by the
    first solve and kept: the numbers that vary between problems of that structure are Opti
    parameters (``parameters``: the box less the margin ``lower``, ``upper`` (n, 1), the motor
    limits ``v_max``, ``a_max`` (n, 1), the period ``T`` (fixed) or its bounds (free), the
    winding constraint's ``centre`` (n, 1), ``orientation`` and ``keep_out`` (two variables),
    the ``direction`` and the ``regularization``), set before each solve (:meth:`set_values`),
    and the initial guess is the solve's own.  ``key``: the structure (:func:`structure_key`)."""

    key: tuple
    opti: object
    path: ShapePath
    T: object
    terms: object
    displacement: object
    objective: object
    parameters: dict

    def set_values(self, numeric, problem: GaitProblem, start) -> None:
        """Set the parameters to ``problem``'s numbers and ``start``'s."""
        layout = numeric.layout
        margin = problem.margin * (layout.upper - layout.lower)
        v_max, a_max = problem.motor_limits(layout)
        values = {
            "lower": layout.lower + margin,
            "upper": layout.upper - margin,
            # a limit the structure does not hold: any finite number (the parameter is unused)
            "v_max": np.where(np.isfinite(v_max), v_max, 1.0),
            "a_max": np.where(np.isfinite(a_max), a_max, 1.0),
            "direction": start.direction,
            "regularization": problem.regularization,
        }
        if problem.period_is_free:
            values["period_min"], values["period_max"] = problem.period_bounds
        else:
            values["T"] = problem.period
        if "centre" in self.parameters:
            values.update(
                centre=start.centre, orientation=start.orientation, keep_out=start.keep_out
            )
        for name, parameter in self.parameters.items():
            self.opti.set_value(parameter, values[name])


NLP_CACHE_SIZE = 8  # structures kept in this process, the least recently used dropped first
_NLPS: dict = {}  # structure key -> PeriodicNLP


def structure_key(numeric, problem: GaitProblem, start) -> tuple | None:
    """What the NLP of ``problem`` is built from, beyond its parameters: the layout's content
    and the model object, the objective and its environment, the transcription, N, which
    constraints exist (the period free or fixed, the winding constraint, the finite motor
    limits) and IPOPT's options; with more than two shape variables also the winding planes
    (numbers of the start, in the graph).  None (never cached) for a model without a content
    hash."""
    layout = numeric.layout
    if not getattr(layout, "content_hash", None):
        return None
    n = len(numeric.names)
    v_max, a_max = problem.motor_limits(layout)
    key = [
        layout.content_hash,
        id(numeric),  # this model (the NLP keeps it alive, so the id is not reused meanwhile)
        tuple(numeric.names),
        problem.objective,
        problem.method,
        problem.intervals,
        problem.period_is_free,
        problem.winding,
        limit_pattern(v_max, n),
        limit_pattern(a_max, n),
        problem.max_iterations,
        tuple(sorted(IPOPT_OPTIONS.items())),
    ]
    key += OBJECTIVES[problem.objective].nlp_key(problem)  # what the objective's terms read
    if problem.winding and start.planes is not None:
        key += [
            (
                plane.centre.tobytes(),
                plane.basis.tobytes(),
                plane.scale.tobytes(),
                plane.orientation,
                plane.keep_out,
            )
            for plane in start.planes
        ]
    return tuple(key)


def periodic_nlp(numeric, problem: GaitProblem, start) -> PeriodicNLP:
    """The NLP of ``problem``'s structure (:func:`structure_key`): built the first time, then
    the same Opti problem and IPOPT solver with new parameter values (kept for
    :data:`NLP_CACHE_SIZE` structures in this process)."""
    key = structure_key(numeric, problem, start)
    if key is not None and key in _NLPS:
        _NLPS[key] = _NLPS.pop(key)  # the most recently used last
        return _NLPS[key]
    nlp = build_periodic_nlp(numeric, problem, start, key)
    if key is not None:
        _NLPS[key] = nlp
        while len(_NLPS) > NLP_CACHE_SIZE:
            _NLPS.pop(next(iter(_NLPS)))
    return nlp


def build_periodic_nlp(numeric, problem: GaitProblem, start, key=None) -> PeriodicNLP:
    """A fresh :class:`PeriodicNLP` for ``problem`` (what :func:`periodic_nlp` keeps)."""
    N, n = problem.intervals, len(numeric.names)
    objective = objective_for(numeric, problem)
    opti = ca.Opti()
    parameters = {name: opti.parameter(n, 1) for name in ("lower", "upper", "v_max", "a_max")}
    free = problem.period_is_free
    if free:
        T = opti.variable()
        parameters["period_min"], parameters["period_max"] = opti.parameter(), opti.parameter()
    else:
        T = parameters["T"] = opti.parameter()
    parameters["direction"] = opti.parameter()
    parameters["regularization"] = opti.parameter()
    v_max, a_max = problem.motor_limits(numeric.layout)
    path = transcription_for(problem).transcribe(
        opti, n, T / N, None, None, v_max, a_max, bounds=parameters
    )
    opti.subject_to(path.S[:, N] == path.S[:, 0])
    opti.subject_to(path.V[:, N] == path.V[:, 0])
    if free:
        opti.subject_to(opti.bounded(parameters["period_min"], T, parameters["period_max"]))
    displacement = force_free_displacement(numeric, path)
    if problem.winding and start.planes is None:  # two variables, as it always was
        for name, size in (("centre", n), ("orientation", 1), ("keep_out", 1)):
            parameters[name] = opti.parameter(size, 1)
        constrain_winding(
            opti, path, parameters["centre"], parameters["orientation"], parameters["keep_out"]
        )
    elif problem.winding:
        for plane in start.planes:
            constrain_one_turn(opti, path, plane)
    terms = objective.terms(opti, path, T, displacement, parameters["direction"])
    # a tiny cost on s_ddot picks one time-parametrisation of the loop: with loose motor limits
    # the displacement alone does not depend on it, and IPOPT would wander along that valley
    opti.minimize(-terms.value + parameters["regularization"] * path.effort())
    configure_ipopt(opti, problem.max_iterations)
    return PeriodicNLP(key, opti, path, T, terms, displacement, objective, parameters)
