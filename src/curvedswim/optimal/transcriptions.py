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
whole quadratic); |s_dot| <= v_max at the nodes, |s_ddot| <= a_max per interval.
:func:`constrain_winding` holds a two-variable loop to one turn about a point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

__all__ = [
    "GAUSS_POINTS",
    "GAUSS_WEIGHTS",
    "HermiteSimpson",
    "METHODS",
    "ShapePath",
    "Shooting",
    "TRANSCRIPTIONS",
    "Transcription",
    "constrain_winding",
    "quadratic",
    "transcription_for",
]

GAUSS_POINTS = (0.5 - math.sqrt(15) / 10, 0.5, 0.5 + math.sqrt(15) / 10)  # on [0, 1]
GAUSS_WEIGHTS = (5 / 18, 8 / 18, 5 / 18)


def quadratic(s, s_dot, s_ddot, time):
    """(s, s_dot) at ``time`` into an interval that starts at (s, s_dot) with constant s_ddot;
    works on CasADi expressions and on broadcasting NumPy arrays.

    >>> quadratic(1.0, 2.0, 4.0, 0.5)
    (2.5, 4.0)
    """
    return s + time * s_dot + time**2 / 2 * s_ddot, s_dot + time * s_ddot


@dataclass
class ShapePath:
    """The path's variables S, V (n, N + 1) and U (n, N) on intervals of length h, with
    ``points`` [(s, s_dot, weight)] at the Gauss points (weights in s, summing to N h)."""

    S: object
    V: object
    U: object
    h: object
    points: list

    @property
    def intervals(self) -> int:
        return self.U.shape[1]

    def at(self, k: int, time):
        """(s, s_dot) at ``time`` (s) into interval k."""
        return quadratic(self.S[:, k], self.V[:, k], self.U[:, k], time)

    def integral(self, integrand):
        """int integrand(s, s_dot) dt over the path by the Gauss points."""
        return sum(integrand(s, v) * weight for s, v, weight in self.points)

    def effort(self):
        """int |s_ddot|^2 dt."""
        return sum(self.h * ca.sumsqr(self.U[:, k]) for k in range(self.intervals))


class Transcription:
    """How the NLP ties the nodes of the shape path together (a strategy of :func:`optimize`).

    A subclass names itself (``name``, the ``GaitProblem.method`` that picks it) and writes
    the constraints of one interval (:meth:`link`); the variables, the quadrature, the box
    and the motor limits are the same for all.
    """

    name = ""

    def __init__(self, intervals: int):
        self.intervals = intervals

    def link(self, opti, S, V, U, k: int, h):
        """Constrain node k + 1 to follow from node k under the control U[:, k]."""
        raise NotImplementedError

    def transcribe(
        self, opti, n: int, h, lower, upper, v_max=math.inf, a_max=math.inf
    ) -> ShapePath:
        """The variables of an n-variable path on ``intervals`` intervals of length h, the
        interval constraints, the box [lower, upper] and the motor limits."""
        N = self.intervals
        S, V, U = opti.variable(n, N + 1), opti.variable(n, N + 1), opti.variable(n, N)
        path = ShapePath(S, V, U, h, [])
        for k in range(N):
            self.link(opti, S, V, U, k, h)
            for tau, weight in zip(GAUSS_POINTS, GAUSS_WEIGHTS):
                path.points.append((*path.at(k, tau * h), weight * h))
            # the whole quadratic stays in the box when its Bernstein control point s_k + h v_k / 2
            # and its ends do (convex hull); along a wall these constraints stay independent
            opti.subject_to(opti.bounded(lower, S[:, k] + h / 2 * V[:, k], upper))
        opti.subject_to(opti.bounded(lower, S, upper))
        if math.isfinite(v_max):
            opti.subject_to(opti.bounded(-v_max, V, v_max))
        if math.isfinite(a_max):
            opti.subject_to(opti.bounded(-a_max, U, a_max))
        return path


class Shooting(Transcription):
    """Multiple shooting with the exact flow of the double integrator."""

    name = "shooting"

    def link(self, opti, S, V, U, k, h):
        s_next, v_next = quadratic(S[:, k], V[:, k], U[:, k], h)
        opti.subject_to(S[:, k + 1] == s_next)
        opti.subject_to(V[:, k + 1] == v_next)


class HermiteSimpson(Transcription):
    """Direct collocation: Hermite-Simpson defects on s and s_dot, the midpoint state a variable."""

    name = "collocation"

    def link(self, opti, S, V, U, k, h):
        n = S.shape[0]
        middle_s, middle_v = opti.variable(n), opti.variable(n)
        opti.subject_to(middle_s == (S[:, k] + S[:, k + 1]) / 2 + h / 8 * (V[:, k] - V[:, k + 1]))
        opti.subject_to(middle_v == (V[:, k] + V[:, k + 1]) / 2)
        opti.subject_to(S[:, k + 1] - S[:, k] == h / 6 * (V[:, k] + 4 * middle_v + V[:, k + 1]))
        opti.subject_to(V[:, k + 1] - V[:, k] == h * U[:, k])


TRANSCRIPTIONS = {cls.name: cls for cls in (Shooting, HermiteSimpson)}
METHODS = tuple(TRANSCRIPTIONS)


def transcription_for(problem) -> Transcription:
    """The transcription ``problem.method`` names, on ``problem.intervals`` intervals."""
    return TRANSCRIPTIONS[problem.method](problem.intervals)


def constrain_winding(opti, path: ShapePath, centre, orientation: int, keep_out: float):
    """Hold a two-variable loop to one turn about ``centre``, the way ``orientation`` says
    (+1: counter-clockwise in (s1, s2)).

    Seen from the fixed point c = ``centre``, the loop turns the chosen way all along, keeps
    out of the disc |s - c|^2 < keep_out, and turns by at most 3 pi in all.  A closed loop
    turns by a whole number of turns, so any feasible loop turns exactly once: the optimiser
    cannot go round twice per period.  (An equality on the total would have a zero gradient,
    being a topological invariant.)  The turning rate about c, cross(s - c, s_dot) / |s - c|^2,
    is held >= 0 at the Gauss points and integrated by their quadrature, so a path that
    whirls between the nodes counts too.
    """
    turning = 0
    for s_point, v_point, weight in path.points:
        a = s_point - centre
        distance = ca.sumsqr(a)
        rate = orientation * (a[0] * v_point[1] - a[1] * v_point[0])
        opti.subject_to(rate >= 0)
        opti.subject_to(distance >= keep_out)
        turning += weight * rate / distance
    opti.subject_to(turning <= 3 * math.pi)
