"""The numeric model: CasADi functions of a layout's shape dynamics.

One object feeds the simulator, the theory and the optimiser.  Its functions
take the shape s as an n-vector in the layout's order, with every parameter
substituted:

    inertia_zz(s) -> I                  kg m^2
    connection(s) -> A (n x 1)          kg m^2 per unit of s_j;  L = I phi_dot + A . s_dot
    internal_momentum(s, s_dot) -> a    kg m^2/s, A . s_dot (alpha_dot where A is exact)
    phi_dot(s, s_dot, L) -> phi_dot     rad/s, (L - A . s_dot) / I
"""

from __future__ import annotations

import casadi as ca

from .codegen import to_casadi
from .symbolic import ShapeDynamics

__all__ = ["NumericModel"]


class NumericModel:
    """CasADi functions of a :class:`ShapeDynamics` model (parameters substituted)."""

    def __init__(self, model: ShapeDynamics):
        self.model = model
        self.layout = model.layout
        self.names = tuple(symbol.name for symbol in model.shape)
        n = len(self.names)
        s = ca.SX.sym("s", n)
        s_dot = ca.SX.sym("s_dot", n)
        L = ca.SX.sym("L")
        symbols = dict(zip(model.shape, [s[j] for j in range(n)]))
        inertia = to_casadi(model.evaluate(model.inertia_zz), symbols)
        coupling = ca.vertcat(*[to_casadi(model.evaluate(A_j), symbols) for A_j in model.connection])
        self.inertia_zz = ca.Function("inertia_zz", [s], [inertia], ["s"], ["I"])
        self.connection = ca.Function("connection", [s], [coupling], ["s"], ["A"])
        self.internal_momentum = ca.Function("internal_momentum", [s, s_dot], [ca.dot(coupling, s_dot)],
                                             ["s", "s_dot"], ["alpha_dot"])
        self.phi_dot = ca.Function("phi_dot", [s, s_dot, L], [(L - ca.dot(coupling, s_dot)) / inertia],
                                   ["s", "s_dot", "L"], ["phi_dot"])
        # d(A . s_dot)/dt = (dA/ds s_dot) . s_dot + A . s_ddot: the torque that holds phi_dot = 0
        s_ddot = ca.SX.sym("s_ddot", n)
        internal_rate = ca.dot(ca.jtimes(coupling, s, s_dot), s_dot) + ca.dot(coupling, s_ddot)
        self.internal_momentum_rate = ca.Function(
            "internal_momentum_rate", [s, s_dot, s_ddot], [internal_rate], ["s", "s_dot", "s_ddot"], ["alpha_ddot"])
        self.total_mass = float(model.evaluate(model.total_mass))  # kg
        self.radius = self.layout.surface.radius  # m
