"""The body's motion for a prescribed shape path: one right-hand side for every integrator.

With I = I(s(t)) and a = A(s(t)) . s_dot(t), the only way the gait enters (the gait terms),

    phi_dot = (L - a) / I,        dL/dt = tau_friction(phi_dot) + tau_potential(phi),

with, for the gravity law "layout" only, two more gait terms: the mass moment
(M_x, M_y)(s(t)) (kg m) that its tau_potential(phi, s) takes;

and two quadratures ride along, Phi = int phi dt and Lambda = int L dt, so that cycle
averages over exactly one period come from differences.  The fixed-step, adaptive and
identification integrators all build their steps from :func:`body_rates`; the
environment's laws may hold CasADi symbols (a sweep's or a fit's parameters).
"""

from __future__ import annotations

import casadi as ca

__all__ = ["body_rates", "gait_terms", "term_count"]


def gait_terms(numeric, shape_path, parameters, environment=None) -> ca.Function:
    """(t, p) -> (I, a): I(s(t)) (kg m^2) and a = A(s(t)) . s_dot(t) (kg m^2/s) as one SX
    Function.  shape_path(t) gives (s, s_dot, s_ddot), possibly depending on the symbols p
    (a column of SX symbols, possibly empty).  When ``environment`` needs the mass moment
    (the gravity law "layout"), the terms are (I, a, M_x, M_y), M = mass_moment(s(t)) in kg m;
    otherwise the function is the same, to the last operation, as without it."""
    t = ca.SX.sym("t")
    s, s_dot, _ = shape_path(t)
    parts = [numeric.inertia_zz(s), numeric.internal_momentum(s, s_dot)]
    if environment is not None and environment.needs_mass_moment:
        parts.append(numeric.require_mass_moment()(s))
    terms = ca.vertcat(*parts)
    return ca.Function("gait_terms", [t, parameters], [terms], ["t", "p"], ["terms"])


def term_count(environment) -> int:
    """How many gait terms the environment's right-hand side takes: 2 (I, a), or 4 with the
    mass moment (M_x, M_y) of the gravity law "layout"."""
    return 4 if environment.needs_mass_moment else 2


def body_rates(environment, parameters) -> ca.Function:
    """(x, terms, p) -> x_dot for x = (phi, L, Phi, Lambda) and terms = (I, a), or
    (I, a, M_x, M_y) when the environment needs the mass moment (:func:`term_count`), an SX
    Function: terms[2:] is what the well takes (empty for the laws that take none).  p, a
    column of SX symbols (possibly empty), holds what the environment's laws leave open."""
    x, terms = ca.SX.sym("x", 4), ca.SX.sym("terms", term_count(environment))
    phi, L = x[0], x[1]
    phi_dot = (L - terms[1]) / terms[0]
    x_dot = ca.vertcat(phi_dot, environment.torque(phi, phi_dot, terms[2:]), phi, L)
    return ca.Function(
        "body_rates", [x, terms, parameters], [x_dot], ["x", "terms", "p"], ["x_dot"]
    )
