"""The body's motion for a prescribed shape path: one right-hand side for every integrator.

With I = I(s(t)) and a = A(s(t)) . s_dot(t), the only way the gait enters (the gait terms),

    phi_dot = (L - a) / I,        dL/dt = tau_friction(phi_dot) + tau_potential(phi),

and two quadratures ride along, Phi = int phi dt and Lambda = int L dt, so that cycle
averages over exactly one period come from differences.  The fixed-step, adaptive and
identification integrators all build their steps from :func:`body_rates`; the
environment's laws may hold CasADi symbols (a sweep's or a fit's parameters).
"""

from __future__ import annotations

import casadi as ca

__all__ = ["body_rates", "gait_terms"]


def gait_terms(numeric, shape_path, parameters) -> ca.Function:
    """(t, p) -> (I, a): I(s(t)) (kg m^2) and a = A(s(t)) . s_dot(t) (kg m^2/s) as one SX
    Function.  shape_path(t) gives (s, s_dot, s_ddot), possibly depending on the symbols p
    (a column of SX symbols, possibly empty)."""
    t = ca.SX.sym("t")
    s, s_dot, _ = shape_path(t)
    terms = ca.vertcat(numeric.inertia_zz(s), numeric.internal_momentum(s, s_dot))
    return ca.Function("gait_terms", [t, parameters], [terms], ["t", "p"], ["terms"])


def body_rates(environment, parameters) -> ca.Function:
    """(x, terms, p) -> x_dot for x = (phi, L, Phi, Lambda) and terms = (I, a), an SX Function.
    p, a column of SX symbols (possibly empty), holds what the environment's laws leave open."""
    x, terms = ca.SX.sym("x", 4), ca.SX.sym("terms", 2)
    phi, L = x[0], x[1]
    phi_dot = (L - terms[1]) / terms[0]
    x_dot = ca.vertcat(phi_dot, environment.torque(phi, phi_dot), phi, L)
    return ca.Function(
        "body_rates", [x, terms, parameters], [x_dot], ["x", "terms", "p"], ["x_dot"]
    )
