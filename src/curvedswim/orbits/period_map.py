"""The period map of the turning body: (phi, L) at t = 0 -> the state one period later.

P takes z = (phi, L) at t = 0 to (phi, L, Phi, Lambda) at t = T, Phi = int phi dt and
Lambda = int L dt over the period, and gives its Jacobian dP = d(phi, L)(T) / dz.  With
smooth laws it is a fold of the fixed-step scheme (the same step as ``simulate``'s), compiled
by content when asked, dP by CasADi's algorithmic differentiation through the fold; with sharp
Coulomb friction it is the event-located stick-slip scheme over one period, dP by central
finite differences.  :mod:`curvedswim.orbits.steady` solves P(z) = z on it.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..dynamics.body import body_rates, gait_terms
from ..store.compile_cache import compiled_once
from ..limits import check_size
from ..dynamics.march import TimeGrid, whole_steps
from ..dynamics.schemes import DEFAULT_DT, DEFAULT_SCHEME
from ..dynamics.simulate import grid_step

__all__ = [
    "DIFFERENCE_STEP",
    "MULTIPLIER_ACCURACY",
    "PeriodMap",
    "answer",
    "period_map",
    "steps_per_period",
]

# How well the multipliers are known: a modulus within this of 1 is 1 (a family of states,
# not an isolated orbit).  AD through the fold is exact to rounding; central differences over
# the event-located map of a sharp law, with steps of DIFFERENCE_STEP, to about 1e-6.
MULTIPLIER_ACCURACY = {"ad": 1e-9, "differences": 1e-5}
DIFFERENCE_STEP = 1e-6  # rad (and its equivalent in L): the finite differences of a sharp law


class PeriodMap:
    """z = (phi, L) at t = 0 -> (phi, L, Phi, Lambda) at t = T, and its Jacobian d(phi, L)/dz.

    ``end(z, p)`` is the state at T (4,); ``map_(z, p)`` returns (end (4,), jacobian (2, 2)).
    p holds the values of the parameters the map was built with (a continuation's; empty by
    default).  Built by :func:`period_map`; ``how`` says how, in words.
    """

    def __init__(self, end, with_jacobian, period, steps, dt, method, how, sharp):
        self._end, self._with_jacobian = end, with_jacobian
        self._mapped = {}  # (kind, count, threads) -> the mapped Function of batch()
        self.period, self.steps, self.dt, self.method = period, steps, dt, method
        self.how, self.sharp = how, sharp
        self.accuracy = MULTIPLIER_ACCURACY["differences" if sharp else "ad"]

    def end(self, z, p=()) -> np.ndarray:
        return _array(self._end(np.asarray(z, dtype=float), np.asarray(p, dtype=float))).ravel()

    def __call__(self, z, p=()):
        end, jacobian = self._with_jacobian(np.asarray(z, dtype=float), np.asarray(p, dtype=float))
        return _array(end).ravel(), _array(jacobian)

    def batch(self, kind: str, points: list, parameters: list, threads: int) -> list:
        """The answers (see :func:`answer`) of len(points) requests of one ``kind``, "end"
        or "full", evaluated in one call spread over ``threads`` (a sharp law's map, which
        is Python between its events, answers them one by one)."""
        if self.sharp or len(points) == 1:
            return [answer(self, p, kind, z) for z, p in zip(points, parameters)]
        count = len(points)
        key = (kind, count, threads)
        if key not in self._mapped:
            function = self._end if kind == "end" else self._with_jacobian
            self._mapped[key] = function.map(count, "thread", max(1, min(threads, count)))
        Z = np.column_stack(points)
        P = np.column_stack([np.asarray(p, dtype=float).reshape(-1) for p in parameters])
        if kind == "end":
            ends = _array(self._mapped[key](Z, P))
            return [ends[:, j] for j in range(count)]
        ends, jacobians = (_array(value) for value in self._mapped[key](Z, P))
        return [(ends[:, j], jacobians[:, 2 * j : 2 * j + 2]) for j in range(count)]


def _array(value) -> np.ndarray:
    return value.full() if isinstance(value, ca.DM) else np.asarray(value, dtype=float)


def steps_per_period(period: float, dt: float) -> int:
    """The whole number of fixed steps of at most dt (s) that make one period T (s)."""
    return max(8, whole_steps(period, dt))


def period_map(
    numeric,
    shape_path,
    environment,
    period,
    dt: float = DEFAULT_DT,
    method: str = DEFAULT_SCHEME,
    parameters=None,
    compile: bool = False,
    steps: int | None = None,
) -> PeriodMap:
    """The period map of a gait's shape path in an environment.

    Parameters
    ----------
    numeric : NumericModel
        The body.
    shape_path : callable
        t -> (s, s_dot, s_ddot) as CasADi expressions (``Gait.casadi``), possibly in the
        symbols ``parameters``.
    environment : Environment
        Friction and the well; its numbers may be symbols of ``parameters`` (smooth laws only).
    period : float or SX
        T (s), a number or an expression of ``parameters``; the period of a continuation's
        largest T sets the steps.
    dt : float
        The largest step (s): a period is ``steps_per_period(T, dt)`` steps.
    method : str
        A fixed-step scheme of :data:`curvedswim.dynamics.schemes.SCHEMES` (SchemeError for
        another name, or ``adaptive``).
    parameters : SX column, optional
        The symbols left open, set by ``p`` at every call.
    compile : bool
        Compile the map and its Jacobian to C (cached by content): worth it for many solves.
    steps : int, optional
        Steps per period; by default ``steps_per_period(T, dt)``, which a symbolic T needs
        given (from its largest value).
    """
    parameters = ca.SX(0, 1) if parameters is None else parameters
    numbers = isinstance(period, (int, float))
    if steps is None:
        if not numbers:
            raise ValueError("a symbolic period needs the steps per period given")
        steps = steps_per_period(float(period), dt)
    # one evaluation marches a whole period: a period of 1e12 s, or dt = 1e-9 s, is refused
    # here, as a run's steps are (march.check_steps), rather than left to run for days
    check_size("steps", steps, f"one period of {steps:.3g} steps (T / dt)")
    if environment.friction is not None and environment.friction.sharp:
        if parameters.numel():
            raise ValueError("a sharp Coulomb law's period map takes numbers, not symbols")
        return _event_map(numeric, shape_path, environment, float(period), steps, method, compile)
    step = grid_step(
        body_rates(environment, parameters),
        gait_terms(numeric, shape_path, parameters, environment),
        period / steps,
        method,
        parameters,
    )

    def build():
        z, p = ca.MX.sym("z", 2), ca.MX.sym("p", step.size1_in(1))
        end = step.fold(steps)(ca.vertcat(0, z, 0, 0), p)[1:]
        jacobian = ca.jacobian(end[:2], z)  # forward AD through the fold
        return [
            ca.Function("period_end", [z, p], [end], ["z", "p"], ["end"]),
            ca.Function("period_map", [z, p], [end, jacobian], ["z", "p"], ["end", "dP"]),
        ]

    name = f"period_map_{numeric.layout.name}_{method}"
    functions = compiled_once(name, f"{step.serialize()}|{steps}", build, compile)
    how = (
        f"{method} on {steps} steps of {float(period) / steps:.4g} s per period"
        if numbers
        else f"{method} on {steps} steps per period"
    ) + ", the Jacobian by CasADi's algorithmic differentiation through the fold"
    return PeriodMap(
        functions["period_end"],
        functions["period_map"],
        period,
        steps,
        period / steps,
        method,
        how,
        sharp=False,
    )


def _event_map(numeric, shape_path, environment, period, steps, method, compile) -> PeriodMap:
    """The stick-slip scheme over one period, its Jacobian by central differences."""
    from ..dynamics.simulate import SimulationError
    from ..dynamics.stick_slip import StickSlipError, stick_slip_integrator

    one_period = TimeGrid(steps, period / steps, steps)  # sampled only at its end
    integrator = stick_slip_integrator(
        numeric, shape_path, environment, one_period, method, compile
    )
    inertia = float(numeric.inertia_zz(ca.DM(shape_path(0.0)[0])))
    scales = np.array([1.0, inertia / period]) * DIFFERENCE_STEP

    def end_of_period(z):
        try:
            samples, _, _, _ = integrator.march([z[0], z[1], 0.0, 0.0])
        except StickSlipError as problem:
            raise SimulationError(str(problem)) from None
        return samples[-1]

    def evaluate(z, p):
        end = end_of_period(z)
        columns = []
        for j in range(2):
            shift = np.zeros(2)
            shift[j] = scales[j]
            ahead, behind = end_of_period(z + shift), end_of_period(z - shift)
            columns.append((ahead[:2] - behind[:2]) / (2 * scales[j]))
        return end, np.column_stack(columns)

    how = (
        f"the event-located stick-slip scheme ({method}, {steps} steps of "
        f"{period / steps:.4g} s per period; sharp Coulomb makes the map only piecewise smooth), "
        "its Jacobian by central finite differences"
    )
    return PeriodMap(
        lambda z, p: end_of_period(z), evaluate, period, steps, period / steps, method, how, True
    )


def answer(map_, parameters, kind, z):
    """A request's answer: P(z) for ``end``, (P(z), dP(z)) for ``full``."""
    return map_.end(z, parameters) if kind == "end" else map_(z, parameters)
