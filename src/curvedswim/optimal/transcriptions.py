"""The shape path as NLP variables: one base class, one subclass per transcription.

A gait is discretised on N intervals of length h.  The states are s and s_dot at
the nodes, the control s_ddot is constant on each interval, so within an interval
s is exactly quadratic in the time tau into it (:func:`quadratic`).  The
transcriptions differ only in how consecutive nodes are tied together:

    :class:`Shooting` (``shooting``)
        s_{k+1} = s_k + h s_dot_k + h^2 u_k / 2, s_dot_{k+1} = s_dot_k + h u_k
        (the exact flow of the double integrator; multiple shooting);
    :class:`HermiteSimpson` (``collocation``)
        the same path written as Hermite-Simpson defects with the midpoint as an
        extra variable (direct collocation).

Everything else is shared (:meth:`Transcription.transcribe`): integrals over the
path use three Gauss-Legendre points per interval on the quadratic; the layout's
box holds at the nodes and at each interval's Bernstein control point (so on the
whole quadratic); |s_dot_j| <= v_max_j at the nodes, |s_ddot_j| <= a_max_j per interval
(one number for all motors, or one per shape variable).  :func:`constrain_winding` holds a
two-variable loop (or a loop's projection onto a plane) to one turn about a point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = [
    "GAUSS_POINTS",
    "GAUSS_WEIGHTS",
    "HermiteSimpson",
    "METHODS",
    "SAMPLES_PER_INTERVAL",
    "ShapePath",
    "Shooting",
    "TRANSCRIPTIONS",
    "Transcription",
    "constrain_winding",
    "limit_pattern",
    "path_gait",
    "path_samples",
    "quadratic",
    "transcription_for",
]

GAUSS_POINTS = (0.5 - math.sqrt(15) / 10, 0.5, 0.5 + math.sqrt(15) / 10)  # on [0, 1]
GAUSS_WEIGHTS = (5 / 18, 8 / 18, 5 / 18)
SAMPLES_PER_INTERVAL = 4  # of the saved gait: a spline through these stays on the optimum's path


def quadratic(s, s_dot, s_ddot, time):
    """(s, s_dot) at ``time`` into an interval that starts at (s, s_dot) with constant s_ddot;
    works on CasADi expressions and on broadcasting NumPy arrays.

    >>> quadratic(1.0, 2.0, 4.0, 0.5)
    (2.5, 4.0)
    """
    return s + time * s_dot + time**2 / 2 * s_ddot, s_dot + time * s_ddot


def path_samples(period, s, s_dot, s_ddot, per_interval: int = SAMPLES_PER_INTERVAL):
    """(t (M,), s (n, M)): the piecewise-quadratic path from the nodes s, s_dot (n, N + 1)
    with s_ddot (n, N) on each interval at ``per_interval`` points per interval of one period
    (s), t = period not repeated."""
    N = s_ddot.shape[1]
    h = period / N
    fraction = np.arange(per_interval) / per_interval
    values, _ = quadratic(
        s[:, :N, None], s_dot[:, :N, None], s_ddot[:, :, None], (fraction * h)[None, None, :]
    )
    t = (np.arange(N)[:, None] + fraction[None, :]) * h
    return t.ravel(), values.reshape(s.shape[0], -1)


def path_gait(names, period, s, s_dot, s_ddot):
    """The path of :func:`path_samples` as a Sampled gait (a periodic C2 spline)."""
    from ..gaits import Sampled

    t, values = path_samples(period, s, s_dot, s_ddot)
    return Sampled(names, t, values, period=period)


@dataclass
class ShapePath:
    """The path's variables S, V (n, N + 1) and U (n, N) on intervals of length h, with the
    Gauss points of every interval as columns: ``gauss_s``, ``gauss_v`` (n, 3 N), interval k's
    three points in columns 3 k to 3 k + 2, and their ``weights`` (1, 3 N) in s, summing to
    N h.  Whole rows of points go through each CasADi call: the NLP is built from a few large
    expressions, not thousands of small ones (which is what its building time goes on)."""

    S: object
    V: object
    U: object
    h: object
    gauss_s: object = None
    gauss_v: object = None
    weights: object = None

    @classmethod
    def of(cls, S, V, U, h) -> "ShapePath":
        """The path of given nodes (NumPy arrays or CasADi expressions) and its Gauss points:
        the NLP's variables, or a solved path's numbers for the NLP's own quadrature."""
        path = cls(S, V, U, h)
        N = path.intervals
        columns = [path.at(slice(0, N), tau * h) for tau in GAUSS_POINTS]  # each (n, N)
        order = [j * N + k for k in range(N) for j in range(len(GAUSS_POINTS))]
        path.gauss_s = ca.horzcat(*(s for s, _ in columns))[:, order]
        path.gauss_v = ca.horzcat(*(v for _, v in columns))[:, order]
        path.weights = ca.DM([list(GAUSS_WEIGHTS) * N]) * h
        if all(isinstance(value, np.ndarray) for value in (S, V, U)):
            path.gauss_s, path.gauss_v = np.array(path.gauss_s), np.array(path.gauss_v)
            path.weights = np.array(path.weights, dtype=float)
        return path

    @property
    def intervals(self) -> int:
        return self.U.shape[1]

    def at(self, k, time):
        """(s, s_dot) at ``time`` (s) into interval k (an index or a slice of them)."""
        return quadratic(self.S[:, k], self.V[:, k], self.U[:, k], time)

    def integral(self, integrand):
        """int integrand(s, s_dot) dt over the path by the Gauss points; ``integrand`` takes
        the points as columns (n, 3 N) and returns a row (1, 3 N)."""
        return ca.sum2(integrand(self.gauss_s, self.gauss_v) * self.weights)

    def effort(self):
        """int |s_ddot|^2 dt."""
        return self.h * ca.sumsqr(self.U)


class Transcription:
    """How the NLP ties the nodes of the shape path together (a strategy of :func:`optimize`).

    A subclass names itself (``name``, the ``GaitProblem.method`` that picks it) and writes
    the constraints of the intervals (:meth:`link`); the variables, the quadrature, the box
    and the motor limits are the same for all.
    """

    name = ""

    def __init__(self, intervals: int):
        self.intervals = intervals

    def link(self, opti, S, V, U, h):
        """Constrain every node k + 1 to follow from node k under the control U[:, k]."""
        raise NotImplementedError

    def transcribe(
        self, opti, n: int, h, lower, upper, v_max=math.inf, a_max=math.inf, bounds=None
    ) -> ShapePath:
        """The variables of an n-variable path on ``intervals`` intervals of length h, the
        interval constraints, the box [lower, upper] and the motor limits ``v_max`` (rad/s)
        and ``a_max`` (rad/s^2): a number for every motor or n of them (inf: none).

        ``bounds``: the Opti parameters (n, 1) ``lower``, ``upper``, ``v_max``, ``a_max`` to
        hold the path to instead of the numbers, which then only decide which constraints
        exist (the finite limits, one block when all motors share one): the NLP is built
        once for every box and every limit of that pattern (:mod:`curvedswim.optimal.solve`)."""
        N = self.intervals
        S, V, U = opti.variable(n, N + 1), opti.variable(n, N + 1), opti.variable(n, N)
        path = ShapePath.of(S, V, U, h)
        self.link(opti, S, V, U, h)
        # the whole quadratic stays in the box when its Bernstein control point s_k + h v_k / 2
        # and its ends do (convex hull); along a wall these constraints stay independent
        if bounds is None:
            lower, upper = (np.repeat(np.reshape(b, (n, 1)), N, axis=1) for b in (lower, upper))
            ends = lower[:, :1], upper[:, :1]
        else:
            lower, upper = (ca.repmat(bounds[key], 1, N) for key in ("lower", "upper"))
            ends = (ca.repmat(bounds[key], 1, N + 1) for key in ("lower", "upper"))
        opti.subject_to(opti.bounded(lower, S[:, :N] + h / 2 * V[:, :N], upper))
        low, high = ends
        opti.subject_to(opti.bounded(low, S, high))
        _limit(opti, V, v_max, None if bounds is None else bounds["v_max"])
        _limit(opti, U, a_max, None if bounds is None else bounds["a_max"])
        return path


def limit_pattern(limit, n: int) -> tuple:
    """Which motor-limit constraints :meth:`Transcription.transcribe` writes for ``limit`` (a
    number or n): (one block for all?, the rows with a finite limit)."""
    limits = np.broadcast_to(np.asarray(limit, dtype=float), (n,))
    shared = bool(np.all(limits == limits[0]))
    return shared, tuple(bool(finite) for finite in np.isfinite(limits))


def _limit(opti, X, limit, parameter=None):
    """|X_j| <= limit_j on every row j of X with a finite limit (one number: every row); with
    ``parameter`` (n, 1), the bound is its row j (the numbers decide which rows are held)."""
    limits = np.broadcast_to(np.asarray(limit, dtype=float), (X.shape[0],))
    bound = limits if parameter is None else parameter
    if np.all(limits == limits[0]):  # one limit for all: one constraint block, as it always was
        if math.isfinite(limits[0]):
            opti.subject_to(opti.bounded(-bound[0], X, bound[0]))
        return
    for j in np.flatnonzero(np.isfinite(limits)):
        opti.subject_to(opti.bounded(-bound[int(j)], X[int(j), :], bound[int(j)]))


class Shooting(Transcription):
    """Multiple shooting with the exact flow of the double integrator."""

    name = "shooting"

    def link(self, opti, S, V, U, h):
        N = U.shape[1]
        s_next, v_next = quadratic(S[:, :N], V[:, :N], U, h)
        opti.subject_to(S[:, 1:] == s_next)
        opti.subject_to(V[:, 1:] == v_next)


class HermiteSimpson(Transcription):
    """Direct collocation: Hermite-Simpson defects on s and s_dot, the midpoint state a variable."""

    name = "collocation"

    def link(self, opti, S, V, U, h):
        n, N = U.shape
        middle_s, middle_v = opti.variable(n, N), opti.variable(n, N)
        start_s, end_s, start_v, end_v = S[:, :N], S[:, 1:], V[:, :N], V[:, 1:]
        opti.subject_to(middle_s == (start_s + end_s) / 2 + h / 8 * (start_v - end_v))
        opti.subject_to(middle_v == (start_v + end_v) / 2)
        opti.subject_to(end_s - start_s == h / 6 * (start_v + 4 * middle_v + end_v))
        opti.subject_to(end_v - start_v == h * U)


TRANSCRIPTIONS = {cls.name: cls for cls in (Shooting, HermiteSimpson)}
METHODS = tuple(TRANSCRIPTIONS)


def transcription_for(problem) -> Transcription:
    """The transcription ``problem.method`` names, on ``problem.intervals`` intervals."""
    return TRANSCRIPTIONS[problem.method](problem.intervals)


def constrain_winding(
    opti, path: ShapePath, centre, orientation: int, keep_out: float, projection=None
):
    """Hold a two-variable loop to one turn about ``centre``, the way ``orientation`` says
    (+1: counter-clockwise in (s1, s2)); with ``projection`` P (2, n), the loop's projection
    p = P (s - centre) onto a plane, about p = 0 (then ``keep_out`` is in p's units).

    Seen from the fixed point c = ``centre``, the loop turns the chosen way all along, keeps
    out of the disc |s - c|^2 < keep_out, and turns by at most 3 pi in all.  A closed loop
    turns by a whole number of turns, so any feasible loop turns exactly once: the optimiser
    cannot go round twice per period.  (An equality on the total would have a zero gradient,
    being a topological invariant.)  The turning rate about c, cross(s - c, s_dot) / |s - c|^2,
    is held >= 0 at the Gauss points and integrated by their quadrature, so a path that
    whirls between the nodes counts too.
    """
    points = path.gauss_s.shape[1]
    if isinstance(centre, ca.MX):  # an Opti parameter (n, 1): the NLP built once per structure
        a = path.gauss_s - ca.repmat(centre, 1, points)
    else:
        a = path.gauss_s - np.repeat(np.reshape(centre, (-1, 1)), points, axis=1)
    v = path.gauss_v
    if projection is not None:
        a, v = ca.mtimes(ca.DM(projection), a), ca.mtimes(ca.DM(projection), v)
    distance = ca.sum1(a**2)
    rate = orientation * (a[0, :] * v[1, :] - a[1, :] * v[0, :])
    opti.subject_to(rate >= 0)
    opti.subject_to(distance >= keep_out)
    opti.subject_to(ca.sum2(path.weights * rate / distance) <= 3 * math.pi)
